//! The ring workflow that every front end calls (`tunnelscan rings`, `run`,
//! `compare`, and the C ABI and Python on top of them): the settings of a
//! ring measurement in one place ([`RingSettings`]: which points, the fit,
//! the joint steps, the tolerances; one `Default`, one `validate`), and the
//! measurement itself, from the scan pass's ring buffers ([`measure`]) or
//! from a wriggle survey ([`measure_survey`]), to one serialisable [`RingsResult`]
//! (the ring table, the joint steps and the pass's counts).
//!
//! # Tolerances
//! A ring is *beyond tolerance* when `|offset_u|` or `|offset_v|` exceeds
//! [`Tolerances::offset`] or its ovality exceeds [`Tolerances::ovality`]; a
//! joint (ring or segment) when `|max_step|` exceeds [`Tolerances::step`].
//! A value that was not measured (null) is never beyond tolerance.

use super::collect::{RingCounts, Selection};
use super::{fit_rings, ring_joint_steps, segment_joint_steps, survey_ring, DesignCircle, FitOptions, JointOptions, JointStep, RingBuffers, RingCollector, RingReport};
use crate::alignment::{Alignment, Plane};
use crate::math::{Point3, Real};
use crate::{Error, Result};
use serde::Serialize;

/// Default tolerance of a ring's centre offset (`|offset_u|`, `|offset_v|`),
/// metres. The three default tolerances are of the order of the acceptance
/// limits of metro shield tunnels during ring assembly (GB 50446, Code for
/// construction and acceptance of shield tunnelling method: axis position
/// ±50 mm, ring ellipticity ±5 ‰ of D, radial step between adjacent
/// segments and rings 5–6 mm); they are defaults only, to be set per project
/// from its own specification.
pub const DEFAULT_OFFSET_TOLERANCE: Real = 0.05;
/// Default ovality tolerance, dimensionless (5 ‰; see
/// [`DEFAULT_OFFSET_TOLERANCE`] for where the figures come from).
pub const DEFAULT_OVALITY_TOLERANCE: Real = 0.005;
/// Default tolerance of a joint's `|max_step|`, metres (see
/// [`DEFAULT_OFFSET_TOLERANCE`] for where the figures come from).
pub const DEFAULT_STEP_TOLERANCE: Real = 0.005;

/// The tolerances a ring and a joint are checked against (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Largest `|offset_u|` and `|offset_v|`, metres.
    pub offset: Real,
    /// Largest ovality, dimensionless.
    pub ovality: Real,
    /// Largest `|max_step|` of a joint, metres.
    pub step: Real,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances { offset: DEFAULT_OFFSET_TOLERANCE, ovality: DEFAULT_OVALITY_TOLERANCE, step: DEFAULT_STEP_TOLERANCE }
    }
}

impl Tolerances {
    /// Checks each tolerance is a finite number > 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the tolerance.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("offset tolerance", self.offset), ("ovality tolerance", self.ovality), ("step tolerance", self.step)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be a finite number > 0"));
            }
        }
        Ok(())
    }

    /// Whether `ring`'s centre offset or ovality is beyond tolerance.
    pub fn ring_beyond(&self, ring: &RingReport) -> bool {
        let off = |v: Option<Real>| v.is_some_and(|v| v.abs() > self.offset);
        off(ring.offset_u) || off(ring.offset_v) || ring.ovality.is_some_and(|o| o > self.ovality)
    }

    /// Whether `joint`'s largest step is beyond tolerance.
    pub fn joint_beyond(&self, joint: &JointStep) -> bool {
        joint.max_step.is_some_and(|s| s.abs() > self.step)
    }
}

/// Everything a ring measurement is set by (one default each: the owning
/// module's).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RingSettings {
    /// Which points the ring stage keeps and each fit takes.
    pub selection: Selection,
    /// The per-ring fit.
    pub fit: FitOptions,
    /// The joint steps.
    pub joints: JointOptions,
    /// What is beyond tolerance.
    pub tolerances: Tolerances,
}

impl RingSettings {
    /// Checks every part.
    ///
    /// # Errors
    /// As [`Selection::validate`], [`FitOptions::validate`],
    /// [`JointOptions::validate`] and [`Tolerances::validate`].
    pub fn validate(&self) -> Result<()> {
        self.selection.validate()?;
        self.fit.validate()?;
        self.joints.validate()?;
        self.tolerances.validate()
    }

    /// The scan pass's ring stage for `layout` against `design`, with these
    /// settings' selection.
    ///
    /// # Errors
    /// As [`RingSettings::validate`].
    pub fn collector(&self, layout: super::RingLayout, design: DesignCircle) -> Result<RingCollector> {
        self.validate()?;
        RingCollector::new(layout, design, self.selection)
    }
}

/// What a ring measurement gives: the ring table, the joint steps (none from
/// a survey) and the ring stage's counts (none from a survey).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RingsResult {
    /// One row per ring, in the layout's (or the survey file's) order.
    pub rings: Vec<RingReport>,
    /// The circumferential joints, then the segment joints.
    pub joints: Vec<JointStep>,
    /// The points the ring stage kept and left out.
    pub counts: Option<RingCounts>,
}

/// How many rings and joints are beyond tolerance, and which.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BeyondTolerance {
    /// Ring numbers beyond tolerance (module doc).
    pub rings: Vec<i64>,
    /// Circumferential joints beyond tolerance, by their earlier ring.
    pub ring_joints: Vec<i64>,
    /// Segment joints beyond tolerance: `[ring, angle_deg]`.
    pub segment_joints: Vec<(i64, Real)>,
}

impl RingsResult {
    /// The rings and joints beyond `tolerances` (module doc).
    pub fn beyond(&self, tolerances: &Tolerances) -> BeyondTolerance {
        let beyond = self.joints.iter().filter(|j| tolerances.joint_beyond(j));
        BeyondTolerance {
            rings: self.rings.iter().filter(|r| tolerances.ring_beyond(r)).map(|r| r.ring).collect(),
            ring_joints: beyond.clone().filter(|j| j.kind == super::JointKind::Ring).map(|j| j.ring).collect(),
            segment_joints: beyond.filter(|j| j.kind == super::JointKind::Segment).map(|j| (j.ring, j.angle_deg.unwrap_or(Real::NAN))).collect(),
        }
    }
}

/// Measures every ring of `collector`'s layout from the pass's `buffers`:
/// the fits ([`fit_rings`]), the circumferential and then the segment joint
/// steps, and the counts.
///
/// # Errors
/// As [`RingSettings::validate`].
pub fn measure(collector: &RingCollector, buffers: &RingBuffers, settings: &RingSettings) -> Result<RingsResult> {
    settings.validate()?;
    let rings = fit_rings(collector, buffers, &settings.fit);
    let mut joints = ring_joint_steps(collector, buffers, &settings.joints)?;
    joints.extend(segment_joint_steps(collector, buffers, &settings.joints)?);
    Ok(RingsResult { rings, joints, counts: Some(buffers.counts) })
}

/// Measures the rings of a wriggle survey (`(ring, points)` in the file's
/// order, world coordinates) on `alignment` ([`survey_ring`]): no joints, no
/// counts.
///
/// # Errors
/// As [`FitOptions::validate`].
pub fn measure_survey(alignment: &Alignment, plane: Plane, surveyed: &[(i64, Vec<Point3>)], design: &DesignCircle, fit: &FitOptions) -> Result<RingsResult> {
    fit.validate()?;
    let rings = surveyed
        .iter()
        .map(|(ring, pts)| {
            let s = survey_ring(alignment, plane, *ring, pts, design, fit);
            RingReport::new(s.ring, s.station, &s.fit)
        })
        .collect();
    Ok(RingsResult { rings, joints: Vec::new(), counts: None })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rings::{JointKind, Sector};

    fn ring(n: i64, off: Real, ovality: Option<Real>) -> RingReport {
        RingReport {
            ring: n,
            station: Some(0.0),
            points: 10,
            offset_u: Some(off),
            offset_v: Some(0.0),
            diameter_h: Some(5.5),
            diameter_v: Some(5.5),
            major: Some(5.5),
            minor: Some(5.5),
            major_axis_deg: None,
            ovality,
            rms: Some(0.001),
            coverage_deg: 360.0,
            fit: Some("ellipse"),
            reason: None,
        }
    }

    #[test]
    fn beyond_tolerance_counts_offsets_ovality_and_steps() {
        let joint = |kind, step: Option<Real>| JointStep {
            kind,
            ring: 2,
            next_ring: None,
            station: 0.0,
            angle_deg: Some(10.0),
            max_step: step,
            max_step_deg: None,
            sectors: Vec::<Sector>::new(),
        };
        let r = RingsResult {
            rings: vec![ring(1, 0.01, Some(0.001)), ring(2, -0.06, None), ring(3, 0.0, Some(0.006)), ring(4, 0.0, None)],
            joints: vec![joint(JointKind::Ring, Some(-0.006)), joint(JointKind::Segment, Some(0.004)), joint(JointKind::Segment, Some(0.0051)), joint(JointKind::Ring, None)],
            counts: None,
        };
        let b = r.beyond(&Tolerances::default());
        assert_eq!(b.rings, vec![2, 3]);
        assert_eq!(b.ring_joints, vec![2]);
        assert_eq!(b.segment_joints, vec![(2, 10.0)]);
        assert!(Tolerances { ovality: -1.0, ..Tolerances::default() }.validate().unwrap_err().to_string().contains("ovality tolerance"));
        assert!(RingSettings::default().validate().is_ok());
    }
}
