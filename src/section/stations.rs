//! Which stations to cut: explicit stations (`at`) and a regular grid
//! (`every` metres `from` … `to`), with one rule for every front end (the CLI,
//! the project file, the C ABI and PDAL's `filters.tunnelsection`).
//!
//! # Rules
//! - `every` must be finite and > 0; `from` and `to` default to the
//!   alignment's ends and must satisfy `start ≤ from ≤ to ≤ end`.
//! - The grid is `from + k·every` for `k = 0, 1, …` while the station is at
//!   most `to + END_TOLERANCE` (so `to` itself is cut when the grid reaches
//!   it up to rounding).
//! - Every station, listed or on the grid, must lie within the alignment up to
//!   [`END_TOLERANCE`]; one just outside is moved onto the end, one farther
//!   out is an error naming it.
//! - The result is sorted, and stations closer than [`MERGE_DISTANCE`] to the
//!   previous one are dropped (sections are named by station to the mm).
//! - At most [`MAX_SECTIONS`] stations: a larger count is an error before
//!   anything is allocated.
//! - A command that draws each section into files (`section`, `run`) draws
//!   at most [`MAX_DRAWN_SECTIONS`] ([`check_drawn`]).

use crate::math::Real;
use crate::{Error, Result};

/// How far outside the alignment's ends a station may be and still be cut
/// (at the end), metres.
pub const END_TOLERANCE: Real = 1e-6;
/// Stations closer than this to the previous one are the same section, metres.
pub const MERGE_DISTANCE: Real = 1e-3;
/// The most sections one station list may give.
pub const MAX_SECTIONS: usize = 1_000_000;
/// The most sections one command draws into files: each is two or three
/// files (SVG, CSV, DXF) and is held with its points until drawn, so 10 000
/// (a 50 km tunnel every 5 m) is some 30 000 files in one directory. A
/// longer job is cut more coarsely or split into station ranges.
pub const MAX_DRAWN_SECTIONS: usize = 10_000;

/// Checks that `count` sections, drawn into `files_each` files each, stay
/// within [`MAX_DRAWN_SECTIONS`]; call it before cutting them.
///
/// # Errors
/// [`Error::InvalidParameter`] naming the count, the files it gives and the limit.
pub fn check_drawn(count: usize, files_each: usize) -> Result<()> {
    if count > MAX_DRAWN_SECTIONS {
        return Err(Error::invalid(
            "sections",
            count,
            format!(
                "{count} sections × {files_each} files = {} files, more than the limit of {MAX_DRAWN_SECTIONS} sections drawn at once (choose a larger spacing, or split the job into station ranges)",
                count.saturating_mul(files_each)
            ),
        ));
    }
    Ok(())
}

/// Stations to cut (module doc).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StationList {
    /// Explicit stations, metres.
    pub at: Vec<Real>,
    /// Spacing of the regular grid, metres (`None`: no grid).
    pub every: Option<Real>,
    /// First grid station (`None`: the alignment's start).
    pub from: Option<Real>,
    /// Last grid station (`None`: the alignment's end).
    pub to: Option<Real>,
}

impl StationList {
    /// Explicit stations only.
    pub fn at(stations: Vec<Real>) -> StationList {
        StationList { at: stations, ..StationList::default() }
    }

    /// Parses a comma-separated list of stations (`--at 12.5,250`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the entry that is not a finite number.
    pub fn parse_at(text: &str) -> Result<Vec<Real>> {
        text.split(',')
            .map(|s| {
                s.trim()
                    .parse::<Real>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| Error::invalid("at", format!("`{text}`"), format!("`{}` is not a finite station", s.trim())))
            })
            .collect()
    }

    /// Whether the list names no station at all.
    pub fn is_empty(&self) -> bool {
        self.at.is_empty() && self.every.is_none()
    }

    /// The stations on an alignment from `start` to `end` (module doc).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `every`, `from`, `to` or the
    /// station that breaks a rule, or the count when it exceeds
    /// [`MAX_SECTIONS`].
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::section::StationList;
    /// let list = StationList { at: vec![255.0], every: Some(100.0), from: None, to: None };
    /// assert_eq!(list.resolve(0.0, 250.0 + 1e-9).unwrap_err().to_string().contains("255"), true);
    /// let list = StationList { at: vec![25.0], every: Some(100.0), from: None, to: None };
    /// assert_eq!(list.resolve(0.0, 250.0).unwrap(), vec![0.0, 25.0, 100.0, 200.0]);
    /// ```
    pub fn resolve(&self, start: Real, end: Real) -> Result<Vec<Real>> {
        let inside = |name: &str, s: Real| -> Result<Real> {
            if s.is_finite() && s >= start - END_TOLERANCE && s <= end + END_TOLERANCE {
                Ok(s.clamp(start, end))
            } else {
                Err(Error::invalid(name, s, format!("is outside the alignment's stations {start} .. {end}")))
            }
        };
        let mut out = Vec::new();
        if let Some(every) = self.every {
            if !(every.is_finite() && every > 0.0) {
                return Err(Error::invalid("every", every, "must be a finite spacing > 0 metres"));
            }
            let from = inside("from", self.from.unwrap_or(start))?;
            let to = inside("to", self.to.unwrap_or(end))?;
            if from > to {
                return Err(Error::invalid("from", from, format!("must not be after `to` ({to})")));
            }
            let steps = ((to - from + END_TOLERANCE) / every).floor();
            if !(steps < MAX_SECTIONS as Real) {
                return Err(Error::invalid(
                    "every",
                    every,
                    format!("gives more than {MAX_SECTIONS} sections from {from} to {to}; choose a larger spacing"),
                ));
            }
            out.extend((0..=steps as usize).map(|k| (from + every * k as Real).min(to)));
        } else if self.from.is_some() || self.to.is_some() {
            return Err(Error::invalid("from/to", "given", "go with `every`, a grid spacing in metres"));
        }
        if out.len() + self.at.len() > MAX_SECTIONS {
            return Err(Error::invalid("stations", out.len() + self.at.len(), format!("more than {MAX_SECTIONS} sections")));
        }
        for &s in &self.at {
            out.push(inside("station", s)?);
        }
        out.sort_by(Real::total_cmp);
        let mut merged: Vec<Real> = Vec::with_capacity(out.len());
        for s in out {
            if merged.last().map_or(true, |&prev| s - prev >= MERGE_DISTANCE) {
                merged.push(s);
            }
        }
        Ok(merged)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_reaches_to_within_the_end_tolerance() {
        let l = StationList { every: Some(0.1), from: Some(0.0), to: Some(0.3), ..StationList::default() };
        assert_eq!(l.resolve(0.0, 1.0).unwrap().len(), 4);
    }

    #[test]
    fn a_station_just_past_the_end_is_cut_at_the_end() {
        assert_eq!(StationList::at(vec![100.0 + 5e-7]).resolve(0.0, 100.0).unwrap(), vec![100.0]);
        let e = StationList::at(vec![100.01]).resolve(0.0, 100.0).unwrap_err().to_string();
        assert!(e.contains("100.01") && e.contains("outside"), "{e}");
    }

    #[test]
    fn grid_ends_outside_the_alignment_are_named() {
        let l = StationList { every: Some(10.0), from: Some(-5.0), ..StationList::default() };
        assert!(l.resolve(0.0, 100.0).unwrap_err().to_string().contains("from"));
        let l = StationList { every: Some(10.0), to: Some(120.0), ..StationList::default() };
        assert!(l.resolve(0.0, 100.0).unwrap_err().to_string().contains("to"));
        let l = StationList { every: Some(10.0), from: Some(60.0), to: Some(50.0), ..StationList::default() };
        assert!(l.resolve(0.0, 100.0).is_err());
    }

    #[test]
    fn huge_counts_and_bad_spacings_fail_before_allocating() {
        for every in [1e-9, 0.0, -1.0, Real::NAN, Real::INFINITY] {
            let l = StationList { every: Some(every), ..StationList::default() };
            let e = l.resolve(0.0, 100.0).unwrap_err().to_string();
            assert!(e.contains("every"), "{every}: {e}");
        }
    }

    #[test]
    fn stations_are_sorted_and_near_duplicates_merged() {
        let l = StationList::at(vec![30.0, 10.0, 30.0004, 20.0]);
        assert_eq!(l.resolve(0.0, 100.0).unwrap(), vec![10.0, 20.0, 30.0]);
    }

    #[test]
    fn parse_names_the_bad_entry() {
        assert_eq!(StationList::parse_at("1, 2.5,-3").unwrap(), vec![1.0, 2.5, -3.0]);
        let e = StationList::parse_at("1,x").unwrap_err().to_string();
        assert!(e.contains("`x`"), "{e}");
        assert!(StationList::parse_at("1,inf").is_err());
    }
}
