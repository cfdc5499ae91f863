//! The ring stage of the scan pass ([`crate::scan::Stages::rings`]): each
//! located point near the design intrados kept in its ring's buffer, as
//! compact offsets (`f32`: station from the ring's start face, `u`, `v`;
//! sub-micrometre for rings of a few metres), so that the fits and the joint
//! steps run after the pass on the rings' points only.
//!
//! # Selection
//! Collected: located points in a ring of the layout, within
//! [`Selection::band`] of the design intrados (radially) and not on the
//! track bed (`v < invert + bed_margin`). Counted, not kept: points beyond the
//! layout, outside the band, on the bed. A ring's *fit* further leaves out
//! its points within [`Selection::face_margin`] of its faces and within
//! [`Selection::joint_margin`] (arc length on the intrados) of its segment
//! joints ([`RingCollector::fit_points`]).

use super::layout::{Ring, RingLayout};
use super::DesignCircle;
use crate::math::{Point2, Real};
use crate::section::PointResult;
use crate::{Error, Result};
use serde::Serialize;

/// Which points take part (module doc, "Selection"); metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// Half-width of the radial band around the design intrados (default
    /// 0.1: a lining deformed by more is not measured as a ring, and cables,
    /// pipes and niches beyond it are clutter).
    pub band: Real,
    /// Height above the track bed left out (default 0.05).
    pub bed_margin: Real,
    /// Distance from a ring's faces left out of its fit (default 0.05: the
    /// chamfers and the circumferential joint gap).
    pub face_margin: Real,
    /// Arc length either side of a segment joint left out of the fit
    /// (default 0.05).
    pub joint_margin: Real,
}

impl Default for Selection {
    fn default() -> Self {
        Selection { band: 0.1, bed_margin: 0.05, face_margin: 0.05, joint_margin: 0.05 }
    }
}

impl Selection {
    /// Checks every field is finite, the band > 0 and the margins ≥ 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.band.is_finite() && self.band > 0.0) {
            return Err(Error::invalid("ring band", self.band, "must be > 0 metres"));
        }
        for (name, v) in [("bed margin", self.bed_margin), ("face margin", self.face_margin), ("joint margin", self.joint_margin)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(name, v, "must be ≥ 0 metres"));
            }
        }
        Ok(())
    }
}

/// A collected point: station from its ring's start face, `u`, `v` (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingPoint {
    /// Station minus the ring's start-face station.
    pub ds: f32,
    /// Lateral `u`.
    pub u: f32,
    /// Vertical `v`.
    pub v: f32,
}

impl RingPoint {
    /// Its section coordinates.
    pub fn uv(&self) -> Point2 {
        Point2::new(self.u as Real, self.v as Real)
    }
}

/// The rings' points and the counts of the points left out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RingBuffers {
    /// Per ring of the layout, in its order.
    pub rings: Vec<Vec<RingPoint>>,
    /// Counts of the points left out.
    pub counts: RingCounts,
}

/// Points left out by the ring stage (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RingCounts {
    /// Points kept in a ring.
    pub kept: u64,
    /// Located points beyond the layout's stations.
    pub outside_layout: u64,
    /// Points outside the band around the intrados.
    pub outside_band: u64,
    /// Points on the track bed.
    pub on_bed: u64,
    /// Points not located (flagged).
    pub flagged: u64,
}

/// One block's collected points in the block's order, as runs of points of
/// one ring (a scan sweeps ring by ring), and counts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RingBatch {
    /// The points.
    pub points: Vec<RingPoint>,
    /// `(ring index, count)` of each run of `points`, in order.
    pub runs: Vec<(usize, usize)>,
    /// Counts of the block's points.
    pub counts: RingCounts,
}

impl RingBatch {
    fn push(&mut self, ring: usize, p: RingPoint) {
        match self.runs.last_mut() {
            Some((i, n)) if *i == ring => *n += 1,
            _ => self.runs.push((ring, 1)),
        }
        self.points.push(p);
    }
}

/// Why a point is not collected (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Left {
    Flagged,
    OutsideLayout,
    OutsideBand,
    OnBed,
}

impl RingCounts {
    fn count(&mut self, placed: &Result<(usize, RingPoint), Left>) {
        match placed {
            Ok(_) => self.kept += 1,
            Err(Left::Flagged) => self.flagged += 1,
            Err(Left::OutsideLayout) => self.outside_layout += 1,
            Err(Left::OutsideBand) => self.outside_band += 1,
            Err(Left::OnBed) => self.on_bed += 1,
        }
    }

    fn add(&mut self, o: &RingCounts) {
        self.kept += o.kept;
        self.outside_layout += o.outside_layout;
        self.outside_band += o.outside_band;
        self.on_bed += o.on_bed;
        self.flagged += o.flagged;
    }
}

impl RingBuffers {
    /// Appends a block's points (of the same layout), in order.
    pub fn append(&mut self, batch: RingBatch) {
        let mut rest = batch.points.as_slice();
        for &(i, n) in &batch.runs {
            let (run, after) = rest.split_at(n.min(rest.len()));
            if let Some(buf) = self.rings.get_mut(i) {
                buf.extend_from_slice(run);
            }
            rest = after;
        }
        self.counts.add(&batch.counts);
    }
}

/// The ring stage: a layout, the design circle and the selection.
#[derive(Debug, Clone, PartialEq)]
pub struct RingCollector {
    /// The rings.
    pub layout: RingLayout,
    /// The design circle (the same along the drive).
    pub design: DesignCircle,
    /// Which points take part.
    pub selection: Selection,
}

impl RingCollector {
    /// The stage, its selection checked.
    ///
    /// # Errors
    /// As [`Selection::validate`].
    pub fn new(layout: RingLayout, design: DesignCircle, selection: Selection) -> Result<RingCollector> {
        selection.validate()?;
        Ok(RingCollector { layout, design, selection })
    }

    /// Empty buffers, one per ring.
    pub fn buffers(&self) -> RingBuffers {
        RingBuffers { rings: vec![Vec::new(); self.layout.rings().len()], counts: RingCounts::default() }
    }

    /// Why the section point `uv` is not on the lining: outside the band of
    /// the design intrados, or on the track bed; `None` when it is.
    fn off_lining(&self, uv: &Point2) -> Option<Left> {
        if (self.design.radial(uv) - self.design.radius).abs() > self.selection.band {
            Some(Left::OutsideBand)
        } else if self.design.on_bed(uv, self.selection.bed_margin) {
            Some(Left::OnBed)
        } else {
            None
        }
    }

    /// Whether the section point `uv` is on the lining: within the band of
    /// the design intrados and not on the track bed.
    pub fn on_lining(&self, uv: &Point2) -> bool {
        self.off_lining(uv).is_none()
    }

    /// The ring index and compact form of a point at `station`, `uv`, or
    /// why it is left out. `hint` is the ring of the point before (points
    /// come ring by ring): tried first, then [`RingLayout::index_at`]; the
    /// rings are contiguous, so a station within the hinted ring's faces is
    /// in no other.
    fn place(&self, station: Real, uv: Point2, hint: &mut usize) -> Result<(usize, RingPoint), Left> {
        if !(station.is_finite() && uv.x.is_finite() && uv.y.is_finite()) {
            return Err(Left::Flagged);
        }
        let rings = self.layout.rings();
        let i = match rings.get(*hint) {
            Some(r) if r.start <= station && station < r.end => *hint,
            _ => self.layout.index_at(station).ok_or(Left::OutsideLayout)?,
        };
        let ring = rings.get(i).ok_or(Left::OutsideLayout)?;
        *hint = i;
        if let Some(left) = self.off_lining(&uv) {
            return Err(left);
        }
        Ok((i, RingPoint { ds: (station - ring.start) as f32, u: uv.x as f32, v: uv.y as f32 }))
    }

    /// Collects one point given by its station and section coordinates.
    pub fn add(&self, station: Real, uv: Point2, out: &mut RingBuffers) {
        let placed = self.place(station, uv, &mut 0);
        out.counts.count(&placed);
        if let Ok((i, p)) = placed {
            if let Some(buf) = out.rings.get_mut(i) {
                buf.push(p);
            }
        }
    }

    /// Collects the points of a block of the pass.
    pub fn collect(&self, results: &[PointResult]) -> RingBatch {
        let mut batch = RingBatch::default();
        let mut hint = 0;
        for r in results {
            let placed = self.place(r.station, Point2::new(r.lateral, r.vertical), &mut hint);
            batch.counts.count(&placed);
            if let Ok((i, p)) = placed {
                batch.push(i, p);
            }
        }
        batch
    }

    /// Collects points given by their coordinates, located by `deviator`
    /// in the scan pass's blocks ([`crate::section::BLOCK_POINTS`], each
    /// warm-started from its own first point, in parallel) and appended in
    /// order: the buffers a pass over a file of these points, in this
    /// order, collects.
    pub fn collect_points(&self, deviator: &crate::section::Deviator<'_>, points: &[crate::math::Point3]) -> RingBuffers {
        use rayon::prelude::*;
        let batches: Vec<RingBatch> = points
            .par_chunks(crate::section::BLOCK_POINTS)
            .map(|block| {
                let mut results = Vec::new();
                deviator.batch(block, &mut results);
                self.collect(&results)
            })
            .collect();
        let mut buffers = self.buffers();
        for b in batches {
            buffers.append(b);
        }
        buffers
    }

    /// Whether the angle `deg` is within the joint margin of one of `joints`
    /// (crown-based degrees).
    pub fn near_joint(&self, deg: Real, joints: &[Real]) -> bool {
        let margin = (self.selection.joint_margin / self.design.radius).to_degrees();
        joints.iter().any(|j| super::wrap_deg(deg - j).abs() <= margin)
    }

    /// The points of `ring` (its buffer `points`) that its fit takes
    /// (module doc, "Selection"). The joint margin is [`Self::near_joint`]'s,
    /// tested without an angle per point: `p` is within the angle `m` of the
    /// joint direction `d` exactly when `(p − c)·d ≥ |p − c| cos m`.
    pub fn fit_points(&self, ring: &Ring, points: &[RingPoint]) -> Vec<Point2> {
        let cos_m = (self.selection.joint_margin / self.design.radius).min(std::f64::consts::PI).cos();
        let dirs: Vec<_> = self.layout.ring_joints_deg(ring).into_iter().map(crate::profile::angle_direction).collect();
        let (lo, hi) = (self.selection.face_margin, ring.width() - self.selection.face_margin);
        let c = self.design.centre;
        points
            .iter()
            .filter(|p| (p.ds as Real) >= lo && (p.ds as Real) <= hi)
            .map(RingPoint::uv)
            .filter(|p| {
                let q = p - c;
                let n = q.norm();
                !dirs.iter().any(|d| q.dot(d) >= n * cos_m)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_kept_in_their_ring_or_counted() {
        let layout = RingLayout::regular(1.0, 1, 0.0, 2.5, &[0.0]).unwrap();
        let design = DesignCircle::new(Point2::origin(), 2.75, Some(-2.0)).unwrap();
        let c = RingCollector::new(layout, design, Selection::default()).unwrap();
        let mut b = c.buffers();
        c.add(0.5, Point2::new(2.75, 0.0), &mut b);
        c.add(1.5, Point2::new(0.0, 2.76), &mut b);
        c.add(3.5, Point2::new(0.0, 2.75), &mut b);
        c.add(0.5, Point2::new(0.0, 2.0), &mut b);
        c.add(0.5, Point2::new(1.0, -2.0), &mut b);
        c.add(Real::NAN, Point2::new(1.0, 0.0), &mut b);
        assert_eq!(b.rings.iter().map(Vec::len).collect::<Vec<_>>(), vec![1, 1, 0]);
        assert_eq!((b.counts.outside_layout, b.counts.outside_band, b.counts.flagged), (1, 2, 1));
        // The crown point of ring 2 is on its joint at 0°: not fitted.
        let ring = c.layout.rings()[1];
        assert!(c.fit_points(&ring, &b.rings[1]).is_empty());
        let ring = c.layout.rings()[0];
        assert_eq!(c.fit_points(&ring, &b.rings[0]).len(), 1);
    }
}
