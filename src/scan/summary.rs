//! The pass's summaries: the deviation summary over the band (and the one
//! merge of partitions' summaries), and what the pass did.

use crate::math::Real;
use crate::monitor::UnrolledMap;
use crate::rings::RingBuffers;
use crate::section::{PointResult, SlabBuckets};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Summary of the deviation stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeviationSummary {
    /// Points read (and written); with a station range, the points in it.
    pub points: u64,
    /// Points read and left out by the station range (0 without one).
    pub outside_range: u64,
    /// Points flagged (NaN values): outside the stations or too far.
    pub flagged: u64,
    /// Located points within the band, a circle profile's track-bed zone
    /// left out (the ones the statistics count).
    pub in_band: u64,
    /// Mean deviation of the counted points, metres.
    pub mean: Option<Real>,
    /// RMS deviation of the counted points, metres.
    pub rms: Option<Real>,
    /// `max(0, largest deviation)`, metres.
    pub max_outward: Option<Real>,
    /// `min(0, smallest deviation)`, metres.
    pub max_inward: Option<Real>,
    /// Whether records were read raw from the file.
    pub raw_path: bool,
    /// Points the reader skipped as invalid ([`PassSummary::skipped`]).
    pub skipped_invalid: u64,
}

impl DeviationSummary {
    /// The summary of a whole scan from the summaries of its station
    /// partitions (module doc, "Station partitions"), as one pass over the
    /// scan gives it: the counts added (`outside_range` is then the scan's
    /// points no part kept), the extremes folded, the mean and RMS weighted
    /// by `in_band` (equal to the one pass's to rounding: sums of another
    /// grouping). The parts' order does not matter.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) when `parts` is empty, or when they are
    /// not the partitions of one scan: their `points + outside_range`
    /// differ, or they keep more points than the scan has.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::scan::DeviationSummary;
    /// let part = |points, outside_range, mean: f64, hi: f64| DeviationSummary {
    ///     points, outside_range, flagged: 0, in_band: points, mean: Some(mean), rms: Some(mean.abs()),
    ///     max_outward: Some(hi), max_inward: Some(0.0), raw_path: true, skipped_invalid: 0,
    /// };
    /// let m = DeviationSummary::merge(&[part(1, 3, 0.4, 0.4), part(3, 1, 0.2, 0.3)]).unwrap();
    /// assert_eq!((m.points, m.outside_range, m.in_band, m.max_outward), (4, 0, 4, Some(0.4)));
    /// assert!((m.mean.unwrap() - 0.25).abs() < 1e-15);
    /// ```
    pub fn merge(parts: &[DeviationSummary]) -> Result<DeviationSummary> {
        let first = parts.first().ok_or_else(|| Error::invalid("deviation summaries", "none", "give at least one to merge"))?;
        let read = |p: &DeviationSummary| p.points.checked_add(p.outside_range);
        let scanned = read(first).unwrap_or(u64::MAX);
        let mut acc = Acc::EMPTY;
        for (k, p) in parts.iter().enumerate() {
            let value = || format!("{} points + {} outside the range, {} flagged, {} in the band", p.points, p.outside_range, p.flagged, p.in_band);
            if read(p) != Some(scanned) {
                return Err(Error::invalid(format!("deviation summary {k}"), value(), format!("must be a partition of the scan of summary 0 ({scanned} points)")));
            }
            // Flagged and counted points are disjoint sets of the part's
            // points (so no sum below overflows).
            if p.flagged.checked_add(p.in_band).map_or(true, |n| n > p.points) {
                return Err(Error::invalid(format!("deviation summary {k}"), value(), "must have flagged + in_band ≤ points"));
            }
            acc = acc.merge(Acc::of(p));
        }
        let points = parts.iter().try_fold(0u64, |n, p| n.checked_add(p.points)).filter(|&n| n <= scanned);
        let points = points.ok_or_else(|| Error::invalid("deviation summaries", "their points", format!("must not overlap: they keep more than the scan's {scanned}")))?;
        acc.outside = scanned - points;
        let raw_path = parts.iter().all(|p| p.raw_path);
        // Every part read the whole scan: the same points skipped.
        let skipped_invalid = parts.iter().map(|p| p.skipped_invalid).max().unwrap_or(0);
        Ok(DeviationSummary { skipped_invalid, ..acc.summary(scanned, raw_path) })
    }
}

/// What a pass read, computed and wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct PassSummary {
    /// Points read.
    pub points: u64,
    /// Points written (0 without an output).
    pub written: u64,
    /// The deviation stage's summary.
    pub deviation: Option<DeviationSummary>,
    /// The sections' slab points, in scan order per section.
    pub slabs: Option<SlabBuckets>,
    /// The map stage's grid with every located point of the scan counted.
    pub map: Option<UnrolledMap>,
    /// The ring stage's points per ring, and the points it left out.
    pub rings: Option<RingBuffers>,
    /// Whether records were read raw from the file.
    pub raw_read: bool,
    /// Whether the output records were copied byte for byte (raw writer).
    pub raw_write: bool,
    /// Bytes read from the scan file, where counted (the raw path, COPC).
    pub bytes_read: Option<u64>,
    /// Records decoded from the scan file: all of them, except for a COPC
    /// file read by region (module doc).
    pub decoded: u64,
    /// Point records in the scan file (its header's count).
    pub file_points: u64,
    /// `(nodes read, nodes with points)` for a COPC file.
    pub copc_nodes: Option<(usize, usize)>,
    /// Points a foreign format's reader skipped as invalid (E57's invalid
    /// flags, PCD's NaN points; module doc, "Reading").
    pub skipped: u64,
    /// The output's scale and offset per axis.
    pub output_transforms: Option<las::Vector<las::Transform>>,
}

/// Running sums of the deviation summary.
#[derive(Debug, Clone, Copy)]
pub(super) struct Acc {
    pub(super) outside: u64,
    flagged: u64,
    n: u64,
    sum: Real,
    sq: Real,
    hi: Real,
    lo: Real,
}

impl Acc {
    pub(super) const EMPTY: Acc = Acc { outside: 0, flagged: 0, n: 0, sum: 0.0, sq: 0.0, hi: Real::NEG_INFINITY, lo: Real::INFINITY };

    /// Counts `r`; `bed`: it lies in a circle's track-bed zone (located, not
    /// lining: left out of the statistics, as the sections' are).
    pub(super) fn add(&mut self, r: &PointResult, band: Real, bed: bool) {
        if !r.is_located() {
            self.flagged += 1;
        } else if r.deviation.abs() <= band && !bed {
            self.n += 1;
            self.sum += r.deviation;
            self.sq += r.deviation * r.deviation;
            self.hi = self.hi.max(r.deviation);
            self.lo = self.lo.min(r.deviation);
        }
    }

    /// The sums behind `s` (mean × n, RMS² × n), for merging summaries.
    fn of(s: &DeviationSummary) -> Acc {
        let n = s.in_band as Real;
        Acc {
            outside: s.outside_range,
            flagged: s.flagged,
            n: s.in_band,
            sum: s.mean.map_or(0.0, |m| m * n),
            sq: s.rms.map_or(0.0, |r| r * r * n),
            hi: s.max_outward.unwrap_or(Real::NEG_INFINITY),
            lo: s.max_inward.unwrap_or(Real::INFINITY),
        }
    }

    pub(super) fn merge(self, o: Acc) -> Acc {
        Acc {
            outside: self.outside + o.outside,
            flagged: self.flagged + o.flagged,
            n: self.n + o.n,
            sum: self.sum + o.sum,
            sq: self.sq + o.sq,
            hi: self.hi.max(o.hi),
            lo: self.lo.min(o.lo),
        }
    }

    pub(super) fn summary(&self, points: u64, raw_path: bool) -> DeviationSummary {
        let some = |v: Real| (self.n > 0).then_some(v);
        DeviationSummary {
            points: points - self.outside,
            outside_range: self.outside,
            flagged: self.flagged,
            in_band: self.n,
            mean: some(self.sum / self.n as Real),
            rms: some((self.sq / self.n as Real).sqrt()),
            max_outward: some(self.hi.max(0.0)),
            max_inward: some(self.lo.min(0.0)),
            raw_path,
            skipped_invalid: 0,
        }
    }
}
