//! Joint steps (dislocations; DESIGN.md "Shield tunnels"): the radial
//! offset between the lining on either side of a joint, from the points
//! beside it, the joint gap itself left out.
//!
//! - **Circumferential joint** between rings `i` and `i+1` (at the start
//!   face of ring `i+1`), per angular sector `[from, to)` of
//!   [`JointOptions::sector_deg`] from −180°: the median radial distance
//!   (from the design centre) of ring `i+1`'s points with stations in
//!   `[face + gap, face + gap + window)` minus that of ring `i`'s in
//!   `[face − gap − window, face − gap)`; positive when the later ring
//!   stands outward.
//! - **Longitudinal (segment) joint** at the crown-based angle `θ` inside a
//!   ring, over the ring's width less the face margins: the median radial
//!   distance of the points at angles in `(θ + g, θ + g + w]` (the segment on
//!   the side of the larger angle) minus that of the points in
//!   `[θ − g − w, θ − g)`, with the gap `g` and window `w` given as arc
//!   lengths on the intrados and turned into angles by the design radius. A
//!   segment joint has one sector: its whole window.
//!
//! A side with fewer than [`JointOptions::min_points`] points gives no step.
//! Points within the joint margin of a ring's own segment joints are left out
//! of its circumferential-joint sectors (as from its fit).

use super::collect::{RingBuffers, RingCollector, RingPoint};
use super::Ring;
use super::wrap_deg;
use crate::math::Real;
use crate::profile::median;
use crate::{Error, Result};
use serde::Serialize;

/// Options of the joint steps (module doc); metres unless stated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointOptions {
    /// Angular sectors of a circumferential joint, degrees (default 10).
    pub sector_deg: Real,
    /// Width of the window beside a joint (default 0.15).
    pub window: Real,
    /// Distance from the joint left out on each side: the gap and its
    /// chamfers (default 0.02).
    pub gap: Real,
    /// Fewest points on each side for a step (default 10).
    pub min_points: usize,
}

impl Default for JointOptions {
    fn default() -> Self {
        JointOptions { sector_deg: 10.0, window: 0.15, gap: 0.02, min_points: 10 }
    }
}

impl JointOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a sector not in `(0, 360]`, a window
    /// not > 0 or a gap not ≥ 0.
    pub fn validate(&self) -> Result<()> {
        if !(self.sector_deg > 0.0 && self.sector_deg <= 360.0) {
            return Err(Error::invalid("joint sector", self.sector_deg, "must be in (0, 360] degrees"));
        }
        if !(self.window.is_finite() && self.window > 0.0) {
            return Err(Error::invalid("joint window", self.window, "must be > 0 metres"));
        }
        if !(self.gap.is_finite() && self.gap >= 0.0) {
            return Err(Error::invalid("joint gap", self.gap, "must be ≥ 0 metres"));
        }
        Ok(())
    }
}

/// Which joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Circumferential, between two rings.
    Ring,
    /// Longitudinal, between two segments of a ring.
    Segment,
}

impl JointKind {
    /// The name printed (`ring`, `segment`).
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Ring => "ring",
            JointKind::Segment => "segment",
        }
    }
}

/// One sector of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sector {
    /// Start angle, crown-based degrees.
    pub from_deg: Real,
    /// End angle, crown-based degrees.
    pub to_deg: Real,
    /// The step, metres (module doc); `None` with too few points.
    pub step: Option<Real>,
    /// Points on both sides.
    pub points: usize,
}

/// The steps across one joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointStep {
    /// Which joint.
    pub kind: JointKind,
    /// The ring (the earlier one of a circumferential joint).
    pub ring: i64,
    /// The later ring of a circumferential joint.
    pub next_ring: Option<i64>,
    /// The joint's station (a segment joint's: its ring's mid station).
    pub station: Real,
    /// A segment joint's angle, crown-based degrees.
    pub angle_deg: Option<Real>,
    /// The step of largest magnitude, signed, metres.
    pub max_step: Option<Real>,
    /// The middle angle of its sector (a segment joint's angle), degrees.
    pub max_step_deg: Option<Real>,
    /// The sectors.
    pub sectors: Vec<Sector>,
}

fn step_of(later: &mut [Real], earlier: &mut [Real], min_points: usize) -> Option<Real> {
    if later.len() < min_points.max(1) || earlier.len() < min_points.max(1) {
        return None;
    }
    Some(median(later)? - median(earlier)?)
}

fn largest(sectors: &[Sector], mid: impl Fn(&Sector) -> Real) -> (Option<Real>, Option<Real>) {
    let best = sectors.iter().filter_map(|s| s.step.map(|v| (v, s))).max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
    (best.map(|b| b.0), best.map(|b| mid(b.1)))
}

/// The circumferential joints' steps between consecutive rings of the
/// collector's layout (module doc).
///
/// # Errors
/// As [`JointOptions::validate`].
pub fn ring_joint_steps(c: &RingCollector, buffers: &RingBuffers, opts: &JointOptions) -> Result<Vec<JointStep>> {
    opts.validate()?;
    let n_sec = (360.0 / opts.sector_deg).ceil() as usize;
    let sector_of = |deg: Real| (((deg + 180.0) / opts.sector_deg).floor() as usize).min(n_sec - 1);
    let rings = c.layout.rings();
    let side = |i: usize, later: bool| -> Vec<Vec<Real>> {
        let mut bins = vec![Vec::new(); n_sec];
        let (Some(ring), Some(points)) = (rings.get(i), buffers.rings.get(i)) else { return bins };
        let joints = c.layout.ring_joints_deg(ring);
        let w = ring.width();
        let (lo, hi) = if later { (opts.gap, opts.gap + opts.window) } else { (w - opts.gap - opts.window, w - opts.gap) };
        for p in points.iter().filter(|p| (p.ds as Real) >= lo && (p.ds as Real) < hi) {
            let uv = p.uv();
            let deg = c.design.angle_deg(&uv);
            if !c.near_joint(deg, &joints) {
                if let Some(b) = bins.get_mut(sector_of(deg)) {
                    b.push(c.design.radial(&uv));
                }
            }
        }
        bins
    };
    let mut out = Vec::new();
    for (i, pair) in rings.windows(2).enumerate() {
        let (mut a, mut b) = (side(i, false), side(i + 1, true));
        let sectors: Vec<Sector> = a
            .iter_mut()
            .zip(b.iter_mut())
            .enumerate()
            .map(|(k, (ea, lb))| Sector {
                from_deg: -180.0 + k as Real * opts.sector_deg,
                to_deg: (-180.0 + (k + 1) as Real * opts.sector_deg).min(180.0),
                points: ea.len() + lb.len(),
                step: step_of(lb, ea, opts.min_points),
            })
            .collect();
        let (max_step, max_step_deg) = largest(&sectors, |s| 0.5 * (s.from_deg + s.to_deg));
        out.push(JointStep {
            kind: JointKind::Ring,
            ring: pair[0].number,
            next_ring: Some(pair[1].number),
            station: pair[1].start,
            angle_deg: None,
            max_step,
            max_step_deg,
            sectors,
        });
    }
    Ok(out)
}

/// The segment joints' steps of every ring of the collector's layout
/// (module doc).
///
/// # Errors
/// As [`JointOptions::validate`].
pub fn segment_joint_steps(c: &RingCollector, buffers: &RingBuffers, opts: &JointOptions) -> Result<Vec<JointStep>> {
    opts.validate()?;
    let deg = |metres: Real| (metres / c.design.radius).to_degrees();
    let (g, w) = (deg(opts.gap), deg(opts.window));
    // A point's angle and radial distance only when its direction `q` is
    // within the windows' reach of a joint's `d` (`q·d ≥ |q| cos reach`, as
    // in [`RingCollector::fit_points`]; squared below a quarter turn), the
    // reach widened beyond rounding so that the test in degrees decides
    // alone; all points past a half turn.
    let reach = (g + w).to_radians() * (1.0 + 1e-6) + 1e-6;
    let cos_reach = if reach < std::f64::consts::PI { reach.cos() } else { -2.0 };
    let near = |q: &crate::math::Vector2, d: &crate::math::Vector2| {
        let dot = q.dot(d);
        if cos_reach >= 0.0 {
            dot >= 0.0 && dot * dot >= q.norm_squared() * cos_reach * cos_reach
        } else {
            dot >= q.norm() * cos_reach
        }
    };
    let per_ring = |(ring, points): (&Ring, &Vec<RingPoint>)| -> Vec<JointStep> {
        let (lo, hi) = (c.selection.face_margin, ring.width() - c.selection.face_margin);
        let joints = c.layout.ring_joints_deg(ring);
        let dirs: Vec<_> = joints.iter().map(|&j| crate::profile::angle_direction(j)).collect();
        // Per joint the radial distances beside it: (larger angle, smaller angle).
        let mut sides: Vec<(Vec<Real>, Vec<Real>)> = vec![(Vec::new(), Vec::new()); joints.len()];
        for p in points.iter().filter(|p| (p.ds as Real) >= lo && (p.ds as Real) <= hi) {
            let uv = p.uv();
            let q = uv - c.design.centre;
            let mut angle = None;
            for ((&theta, d), (larger, smaller)) in joints.iter().zip(&dirs).zip(sides.iter_mut()) {
                if !near(&q, d) {
                    continue;
                }
                let off = wrap_deg(*angle.get_or_insert_with(|| c.design.angle_deg(&uv)) - theta);
                if off > g && off <= g + w {
                    larger.push(c.design.radial(&uv));
                } else if off < -g && off >= -g - w {
                    smaller.push(c.design.radial(&uv));
                }
            }
        }
        let mut out = Vec::new();
        for (theta, (mut larger, mut smaller)) in joints.into_iter().zip(sides) {
            let sector = Sector {
                from_deg: wrap_deg(theta - g - w),
                to_deg: wrap_deg(theta + g + w),
                points: larger.len() + smaller.len(),
                step: step_of(&mut larger, &mut smaller, opts.min_points),
            };
            out.push(JointStep {
                kind: JointKind::Segment,
                ring: ring.number,
                next_ring: None,
                station: ring.mid(),
                angle_deg: Some(theta),
                max_step: sector.step,
                max_step_deg: sector.step.map(|_| theta),
                sectors: vec![sector],
            });
        }
        out
    };
    use rayon::prelude::*;
    let out = c.layout.rings().par_iter().zip(buffers.rings.par_iter()).flat_map_iter(per_ring).collect();
    Ok(out)
}
