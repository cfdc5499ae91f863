//! A station partition of a scan (`--range`): the points whose station
//! lies in `[from, to)`, the unit of work of `tunnelscan.dask`.

use crate::math::Real;
use crate::section::PointResult;
use crate::{Error, Result};

/// A station range of a partitioned job (module doc, "Station partitions"):
/// `[from, to)` on an alignment from `start` to `end`, closed at `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationRange {
    pub(super) from: Real,
    pub(super) to: Real,
    flagged: bool,
}

impl StationRange {
    /// The range `[from, to)` (an end not given is the alignment's) on an
    /// alignment from `start` to `end`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) when an end is not finite or `from ≥ to`.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::scan::StationRange;
    /// let (a, b) = (StationRange::new(None, Some(100.0), 0.0, 250.0).unwrap(), StationRange::new(Some(100.0), None, 0.0, 250.0).unwrap());
    /// assert!(a.contains(99.999) && !a.contains(100.0) && b.contains(100.0) && b.contains(250.0));
    /// assert!(a.keeps_flagged() && !b.keeps_flagged());
    /// ```
    pub fn new(from: Option<Real>, to: Option<Real>, start: Real, end: Real) -> Result<StationRange> {
        for (name, v) in [("range from", from), ("range to", to)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(Error::invalid(name, v, "must be a finite station (metres)"));
            }
        }
        let lo = from.unwrap_or(Real::NEG_INFINITY);
        let hi = to.unwrap_or(Real::INFINITY);
        if lo >= hi {
            return Err(Error::invalid("range", format!("{lo}..{hi}"), "must have from < to (stations, metres)"));
        }
        // Closed at the alignment's end: a `to` at or past it takes everything up to it.
        let to = if hi >= end { Real::INFINITY } else { hi };
        Ok(StationRange { from: lo, to, flagged: lo <= start && start < to })
    }

    /// Parses `FROM..TO`, either end optional (`100..200`, `..200`, `100..`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) naming the text when it has no `..` or an
    /// end is not a number.
    pub fn parse(text: &str) -> Result<(Option<Real>, Option<Real>)> {
        let bad = |why: &str| Error::invalid("range", format!("`{text}`"), why.to_string());
        let (a, b) = text.split_once("..").ok_or_else(|| bad("must be FROM..TO (stations in metres, either end may be left out)"))?;
        let end = |s: &str| -> Result<Option<Real>> {
            let s = s.trim();
            if s.is_empty() {
                return Ok(None);
            }
            s.parse::<Real>().map(Some).map_err(|_| bad(&format!("`{s}` is not a station")))
        };
        Ok((end(a)?, end(b)?))
    }

    /// Whether station `s` (of a located point or a section) is in the range.
    pub fn contains(&self, s: Real) -> bool {
        s >= self.from && s < self.to
    }

    /// Whether the flagged points (no station) belong to this range: the
    /// range holding the alignment's start.
    pub fn keeps_flagged(&self) -> bool {
        self.flagged
    }

    /// Whether a point with this result belongs to the range.
    pub fn keeps(&self, r: &PointResult) -> bool {
        if r.is_located() {
            self.contains(r.station)
        } else {
            self.flagged
        }
    }
}
