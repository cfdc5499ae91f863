//! The ring layout: which segment ring holds a station, and where its
//! segment joints are (DESIGN.md "Shield tunnels").
//!
//! Ring `i` occupies `[start_i, start_{i+1})`. The last ring ends one width
//! after its start: the regular width, or for a ring build log the width
//! given as `nominal_width`, and without one the last width the log gives
//! (`start_n − start_{n−1}`). A log's rings need not be of one width
//! (tapered rings, as built).
//!
//! Segment joints (longitudinal joints) are given once as crown-based angles
//! `joints_deg` (DESIGN.md "Monitoring conventions") and rotated per ring by
//! its `key_deg` (the key's position as built). Segments are numbered from 1:
//! segment `k` spans from the `k`-th joint (in increasing angle from the
//! crown, `[0°, 360°)`) to the next.

use crate::math::Real;
use crate::{Error, Result};

/// The most rings a layout may hold (a 2 000 km drive of 1 m rings).
pub const MAX_RINGS: usize = 2_000_000;

/// One ring of a layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ring {
    /// The project's ring number.
    pub number: i64,
    /// Station of its start face, metres.
    pub start: Real,
    /// Station of its end face (the next ring's start), metres.
    pub end: Real,
    /// Rotation of the segment joints (the key's position), degrees,
    /// positive to `+u`.
    pub key_deg: Real,
}

impl Ring {
    /// The ring's mid station, where it is measured.
    pub fn mid(&self) -> Real {
        0.5 * (self.start + self.end)
    }

    /// Its width, metres.
    pub fn width(&self) -> Real {
        self.end - self.start
    }
}

/// One row of a ring build log: a ring's number, the station of its start
/// face and optionally its key rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRing {
    /// The ring number.
    pub number: i64,
    /// Start-face station, metres.
    pub station: Real,
    /// Key rotation, degrees (0 when not given).
    pub key_deg: Option<Real>,
}

/// The rings of a drive, in station order, and the segment joints.
#[derive(Debug, Clone, PartialEq)]
pub struct RingLayout {
    rings: Vec<Ring>,
    joints_deg: Vec<Real>,
}

/// The index of the first station not greater than the one before it
/// (stations must be strictly increasing), if any.
pub fn first_unordered(stations: impl IntoIterator<Item = Real>) -> Option<usize> {
    let mut prev = Real::NEG_INFINITY;
    for (i, s) in stations.into_iter().enumerate() {
        if s.is_nan() || s <= prev {
            return Some(i);
        }
        prev = s;
    }
    None
}

fn check_joints(joints_deg: &[Real]) -> Result<Vec<Real>> {
    if let Some(j) = joints_deg.iter().find(|j| !j.is_finite()) {
        return Err(Error::invalid("joints_deg", j, "must be finite angles (degrees)"));
    }
    let mut j: Vec<Real> = joints_deg.iter().map(|j| j.rem_euclid(360.0)).collect();
    j.sort_by(Real::total_cmp);
    if j.windows(2).any(|w| w[1] - w[0] < 1e-9) {
        return Err(Error::invalid("joints_deg", format!("{joints_deg:?}"), "must be distinct angles (modulo 360°)"));
    }
    Ok(j)
}

/// The number of a regular layout's first ring when none is given
/// (`--first-ring`, the project file's `[rings] first_ring`).
pub const DEFAULT_FIRST_RING: i64 = 1;

/// How a drive's rings are given (module doc): a regular layout, or a ring
/// build log.
#[derive(Debug, Clone, PartialEq)]
pub enum LayoutSpec {
    /// Rings of one width from the start face of the first.
    Regular {
        /// Ring width, metres.
        width: Real,
        /// Number of the first ring.
        first_ring: i64,
        /// Station of the first ring's start face, metres.
        first_station: Real,
    },
    /// The ring build log's rows, and the last ring's width when given.
    Log {
        /// The log, in station order.
        rings: Vec<LogRing>,
        /// The last ring's width, metres (`None`: as long as the one before it).
        last_width: Option<Real>,
    },
}

impl LayoutSpec {
    /// The layout with segment joints `joints_deg`; a regular layout runs to
    /// `end` (the alignment's end station: its last ring holds it).
    ///
    /// # Errors
    /// As [`RingLayout::regular`] and [`RingLayout::from_log`].
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::rings::LayoutSpec;
    /// let spec = LayoutSpec::Regular { width: 1.5, first_ring: 1, first_station: 0.0 };
    /// assert_eq!(spec.layout(6.0, &[]).unwrap().rings().len(), 5);
    /// ```
    pub fn layout(&self, end: Real, joints_deg: &[Real]) -> Result<RingLayout> {
        match self {
            LayoutSpec::Regular { width, first_ring, first_station } => RingLayout::regular(*width, *first_ring, *first_station, end.max(*first_station), joints_deg),
            LayoutSpec::Log { rings, last_width } => RingLayout::from_log(rings, *last_width, joints_deg),
        }
    }
}

impl RingLayout {
    /// Rings of one `width` from `first_station` (the start face of ring
    /// `first_ring`), as many as reach `last_station` (the last ring holds
    /// it; at least one ring).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a width not > 0, stations not finite,
    /// `last_station < first_station`, more than [`MAX_RINGS`] rings, or bad
    /// joints (not finite, repeated).
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::rings::RingLayout;
    /// let l = RingLayout::regular(1.2, 100, 10.0, 20.0, &[0.0, 90.0]).unwrap();
    /// assert_eq!(l.rings().len(), 9);
    /// let r = l.ring_at(11.3).unwrap();
    /// assert_eq!((r.number, r.start), (101, 11.2));
    /// assert!(l.ring_at(9.9).is_none());
    /// ```
    pub fn regular(width: Real, first_ring: i64, first_station: Real, last_station: Real, joints_deg: &[Real]) -> Result<RingLayout> {
        if !(width.is_finite() && width > 0.0) {
            return Err(Error::invalid("ring width", width, "must be a finite number > 0 (metres)"));
        }
        for (name, s) in [("first station", first_station), ("last station", last_station)] {
            if !s.is_finite() {
                return Err(Error::invalid(name, s, "must be finite (metres)"));
            }
        }
        if last_station < first_station {
            return Err(Error::invalid("last station", last_station, format!("must not be before the first ring's start face {first_station}")));
        }
        // The last ring holds `last_station`: ⌊(last − first)/w⌋ + 1 rings,
        // corrected by one where the division rounds across a face.
        let mut count = (((last_station - first_station) / width).floor() + 1.0).max(1.0);
        if first_station + (count - 1.0) * width > last_station {
            count -= 1.0;
        } else if first_station + count * width <= last_station {
            count += 1.0;
        }
        if count > MAX_RINGS as Real {
            return Err(Error::invalid("ring width", width, format!("gives {count} rings from {first_station} to {last_station}, more than {MAX_RINGS}")));
        }
        let rings = (0..count as usize)
            .map(|k| {
                let start = first_station + k as Real * width;
                Ring { number: first_ring + k as i64, start, end: first_station + (k + 1) as Real * width, key_deg: 0.0 }
            })
            .collect();
        Ok(RingLayout { rings, joints_deg: check_joints(joints_deg)? })
    }

    /// Rings from a ring build log (module doc): each row's start face, the
    /// last ring `nominal_width` long (or as long as the one before it).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the ring for a station that is not
    /// finite or not greater than the previous ring's, a key not finite, a
    /// repeated ring number, an empty log, a single ring without
    /// `nominal_width`, a `nominal_width` not > 0, or bad joints.
    pub fn from_log(log: &[LogRing], nominal_width: Option<Real>, joints_deg: &[Real]) -> Result<RingLayout> {
        if let Some(w) = nominal_width.filter(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(Error::invalid("ring width", w, "must be a finite number > 0 (metres)"));
        }
        if log.is_empty() {
            return Err(Error::invalid("ring log", "empty", "must list at least one ring"));
        }
        for r in log {
            if !r.station.is_finite() || r.station.abs() > crate::math::MAX_COORDINATE {
                return Err(Error::invalid(format!("station of ring {}", r.number), r.station, "must be a finite station (metres)"));
            }
            if let Some(k) = r.key_deg.filter(|k| !k.is_finite()) {
                return Err(Error::invalid(format!("key_deg of ring {}", r.number), k, "must be finite (degrees)"));
            }
        }
        if let Some(i) = first_unordered(log.iter().map(|r| r.station)) {
            let (prev, this) = (log[i - 1], log[i]);
            return Err(Error::invalid(
                format!("station of ring {}", this.number),
                this.station,
                format!("must be greater than the start station {} of the ring before it ({}): stations strictly increasing", prev.station, prev.number),
            ));
        }
        let mut numbers: Vec<i64> = log.iter().map(|r| r.number).collect();
        numbers.sort_unstable();
        if let Some(w) = numbers.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::invalid("ring number", w[0], "appears twice in the ring log"));
        }
        let last_width = match (nominal_width, log) {
            (Some(w), _) => w,
            (None, [.., a, b]) => b.station - a.station,
            (None, _) => return Err(Error::invalid("ring width", "not given", "a ring log of one ring needs the nominal width for its end face")),
        };
        let rings = log
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let end = log.get(i + 1).map_or(r.station + last_width, |n| n.station);
                Ring { number: r.number, start: r.station, end, key_deg: r.key_deg.unwrap_or(0.0) }
            })
            .collect();
        Ok(RingLayout { rings, joints_deg: check_joints(joints_deg)? })
    }

    /// The rings, in station order.
    pub fn rings(&self) -> &[Ring] {
        &self.rings
    }

    /// The segment joints before any key rotation, degrees in `[0, 360)`,
    /// sorted.
    pub fn joints_deg(&self) -> &[Real] {
        &self.joints_deg
    }

    /// The index of the ring holding station `s` (binary search), if any.
    pub fn index_at(&self, s: Real) -> Option<usize> {
        let i = self.rings.partition_point(|r| r.start <= s).checked_sub(1)?;
        self.rings.get(i).filter(|r| s < r.end).map(|_| i)
    }

    /// The ring holding station `s`, if any.
    pub fn ring_at(&self, s: Real) -> Option<&Ring> {
        self.index_at(s).and_then(|i| self.rings.get(i))
    }

    /// The stations the layout covers, `[first start, last end)`.
    pub fn span(&self) -> (Real, Real) {
        (self.rings.first().map_or(0.0, |r| r.start), self.rings.last().map_or(0.0, |r| r.end))
    }

    /// The segment joints of `ring`: `joints_deg` rotated by its key,
    /// crown-based degrees in `(−180, 180]`, in the segments' order.
    pub fn ring_joints_deg(&self, ring: &Ring) -> Vec<Real> {
        self.joints_deg.iter().map(|j| super::wrap_deg(j + ring.key_deg)).collect()
    }

    /// The segment (numbered from 1, module doc) of `ring` holding the
    /// crown-based angle `deg`; `None` without joints.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::rings::RingLayout;
    /// let l = RingLayout::regular(1.0, 1, 0.0, 0.5, &[0.0, 120.0, 240.0]).unwrap();
    /// let r = l.rings()[0];
    /// assert_eq!(l.segment_at(&r, 10.0), Some(1));
    /// assert_eq!(l.segment_at(&r, -10.0), Some(3));
    /// assert_eq!(l.segment_at(&r, 130.0), Some(2));
    /// ```
    pub fn segment_at(&self, ring: &Ring, deg: Real) -> Option<u32> {
        if self.joints_deg.is_empty() {
            return None;
        }
        // Relative to the key-rotated first joint, the segments follow in increasing angle.
        let first = self.joints_deg[0];
        let rel = (deg - ring.key_deg - first).rem_euclid(360.0);
        let k = self.joints_deg.partition_point(|j| j - first <= rel);
        Some(k.max(1) as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(rows: &[(i64, Real)]) -> Vec<LogRing> {
        rows.iter().map(|&(number, station)| LogRing { number, station, key_deg: None }).collect()
    }

    #[test]
    fn log_rings_end_at_the_next_start_and_the_last_at_the_last_width() {
        let l = RingLayout::from_log(&log(&[(7, 0.0), (8, 1.2), (9, 2.39)]), None, &[]).unwrap();
        let ends: Vec<Real> = l.rings().iter().map(|r| r.end).collect();
        assert_eq!(ends[0], 1.2);
        assert_eq!(ends[1], 2.39);
        assert!((ends[2] - (2.39 + 1.19)).abs() < 1e-12);
        let l = RingLayout::from_log(&log(&[(7, 0.0), (8, 1.2)]), Some(1.5), &[]).unwrap();
        assert_eq!(l.rings()[1].end, 2.7);
        assert_eq!(l.ring_at(2.0).unwrap().number, 8);
        assert!(l.ring_at(2.7).is_none());
    }

    #[test]
    fn decreasing_stations_name_the_ring() {
        let e = RingLayout::from_log(&log(&[(1, 0.0), (2, 1.2), (3, 1.1)]), None, &[]).unwrap_err().to_string();
        assert!(e.contains("ring 3") && e.contains("1.1") && e.contains("strictly increasing"), "{e}");
        assert!(RingLayout::from_log(&log(&[(1, 0.0)]), None, &[]).is_err());
        assert!(RingLayout::from_log(&log(&[(1, 0.0), (1, 2.0)]), None, &[]).is_err());
        assert_eq!(first_unordered([0.0, 1.0, 1.0]), Some(2));
    }

    #[test]
    fn key_rotates_the_segments() {
        let l = RingLayout::from_log(&[LogRing { number: 1, station: 0.0, key_deg: Some(30.0) }], Some(1.0), &[0.0, 180.0]).unwrap();
        let r = l.rings()[0];
        assert_eq!(l.ring_joints_deg(&r), vec![30.0, -150.0]);
        assert_eq!(l.segment_at(&r, 20.0), Some(2));
        assert_eq!(l.segment_at(&r, 40.0), Some(1));
        assert_eq!(l.segment_at(&r, -160.0), Some(1));
    }

    #[test]
    fn regular_layout_checks_its_parameters() {
        assert!(RingLayout::regular(0.0, 1, 0.0, 1.0, &[]).is_err());
        assert!(RingLayout::regular(1e-9, 1, 0.0, 1e6, &[]).is_err());
        assert!(RingLayout::regular(1.0, 1, 0.0, 1.0, &[0.0, 360.0]).is_err());
        let l = RingLayout::regular(1.0, 1, 0.0, 0.0, &[]).unwrap();
        assert_eq!(l.rings().len(), 1);
        // 3.6 / 1.2 rounds below 3: the last ring still holds 3.6.
        let l = RingLayout::regular(1.2, 1, 0.0, 3.6, &[]).unwrap();
        assert_eq!(l.rings().len(), 4);
        assert!(l.ring_at(3.6).is_some());
    }
}
