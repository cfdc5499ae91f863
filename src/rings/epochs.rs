//! Epochs per ring (DESIGN.md "Monitoring conventions" and "Shield
//! tunnels"): how each ring and each joint step changed between the first
//! epoch and every later one, from each epoch's [`RingsResult`].
//!
//! - **Rings**: every ring of the first epoch, matched by its number in each
//!   later epoch: the change later − first of `diameter_h`, `diameter_v`,
//!   `ovality`, `offset_u` and `offset_v` (metres; ovality dimensionless;
//!   positive = wider / more oval / moved left / moved up). Where either
//!   epoch has no value (no fit, a circle fit's ovality, the ring not
//!   measured), the change is null and the reason says which epoch and why.
//! - **Joints**: every joint of the first epoch, matched in each later epoch
//!   by its kind, ring and next ring (circumferential) or angle (segment),
//!   and each of its sectors by its angles: the step change later − first
//!   (positive = the later side, DESIGN.md "Joint step", stands farther
//!   outward than it did); null with the reason where either epoch has too
//!   few points beside the joint. Per joint and later epoch the change of
//!   largest magnitude, signed, and the middle angle of its sector (a segment
//!   joint's angle).
//!
//! Every epoch must be measured with the same layout and joint options (the
//! same rings and sectors), each in the BIM frame.

use super::{JointKind, JointStep, RingReport, RingsResult, Sector};
use crate::math::Real;
use crate::monitor::Change;
use crate::{Error, Result};
use serde::Serialize;
use std::collections::HashMap;

/// The changes of every ring and joint (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RingEpochs {
    /// The epochs' labels, the first (the reference) included.
    pub labels: Vec<String>,
    /// One per ring of the first epoch, in its order.
    pub rings: Vec<RingChanges>,
    /// One per joint of the first epoch, in its order.
    pub joints: Vec<JointChanges>,
}

/// One ring's changes, one per later epoch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RingChanges {
    /// The ring number.
    pub ring: i64,
    /// Its station in the first epoch, metres.
    pub station: Option<Real>,
    /// Per later epoch, in order.
    pub changes: Vec<RingChange>,
}

/// One later epoch's change of a ring (later − first).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RingChange {
    /// The later epoch's label.
    pub epoch: String,
    /// Change of `diameter_h`, metres.
    pub diameter_h: Change,
    /// Change of `diameter_v`, metres.
    pub diameter_v: Change,
    /// Change of the ovality, dimensionless.
    pub ovality: Change,
    /// Change of `offset_u`, metres.
    pub offset_u: Change,
    /// Change of `offset_v`, metres.
    pub offset_v: Change,
}

impl RingChange {
    /// The five changes with their column names, in the table's order.
    pub fn values(&self) -> [(&'static str, &Change); 5] {
        [
            ("diameter_h", &self.diameter_h),
            ("diameter_v", &self.diameter_v),
            ("ovality", &self.ovality),
            ("offset_u", &self.offset_u),
            ("offset_v", &self.offset_v),
        ]
    }
}

/// One joint's step changes, one per later epoch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointChanges {
    /// Which joint.
    pub kind: JointKind,
    /// The ring (the earlier of a circumferential joint).
    pub ring: i64,
    /// The later ring of a circumferential joint.
    pub next_ring: Option<i64>,
    /// The joint's station in the first epoch, metres.
    pub station: Real,
    /// A segment joint's angle, crown-based degrees.
    pub angle_deg: Option<Real>,
    /// Per later epoch, in order.
    pub changes: Vec<JointChange>,
}

/// One later epoch's change of a joint's steps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointChange {
    /// The later epoch's label.
    pub epoch: String,
    /// The sector change of largest magnitude, signed, metres.
    pub max_change: Option<Real>,
    /// The middle angle of its sector (a segment joint's angle), degrees.
    pub max_change_deg: Option<Real>,
    /// Per sector of the first epoch's joint.
    pub sectors: Vec<SectorChange>,
}

/// The step change of one sector.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectorChange {
    /// Start angle, crown-based degrees.
    pub from_deg: Real,
    /// End angle, crown-based degrees.
    pub to_deg: Real,
    /// Later step − first step, metres.
    pub step: Change,
}

/// A joint's identity across epochs: kind, ring, next ring, angle's bits.
type JointKey = (&'static str, i64, Option<i64>, Option<u64>);

fn joint_key(j: &JointStep) -> JointKey {
    (j.kind.name(), j.ring, j.next_ring, j.angle_deg.map(Real::to_bits))
}

/// The changes of each later epoch of `epochs` against the first (module
/// doc); `labels` name them, in order.
///
/// # Errors
/// [`Error::InvalidParameter`] for fewer than two epochs or a label count
/// that is not the epoch count.
pub fn compare_rings(labels: &[String], epochs: &[RingsResult]) -> Result<RingEpochs> {
    if epochs.len() < 2 {
        return Err(Error::invalid("ring epochs", epochs.len(), "need at least two epochs to compare"));
    }
    if labels.len() != epochs.len() {
        return Err(Error::invalid("epoch labels", labels.len(), format!("must be one per epoch ({})", epochs.len())));
    }
    let (first, later) = (&epochs[0], &epochs[1..]);
    let first_label = &labels[0];
    let ring_maps: Vec<HashMap<i64, &RingReport>> = later.iter().map(|e| e.rings.iter().map(|r| (r.ring, r)).collect()).collect();
    let joint_maps: Vec<HashMap<JointKey, &JointStep>> = later.iter().map(|e| e.joints.iter().map(|j| (joint_key(j), j)).collect()).collect();
    let rings = first
        .rings
        .iter()
        .map(|r| RingChanges {
            ring: r.ring,
            station: r.station,
            changes: ring_maps.iter().zip(&labels[1..]).map(|(m, label)| ring_change(first_label, r, label, m.get(&r.ring).copied())).collect(),
        })
        .collect();
    let joints = first
        .joints
        .iter()
        .map(|j| JointChanges {
            kind: j.kind,
            ring: j.ring,
            next_ring: j.next_ring,
            station: j.station,
            angle_deg: j.angle_deg,
            changes: joint_maps.iter().zip(&labels[1..]).map(|(m, label)| joint_change(first_label, j, label, m.get(&joint_key(j)).copied())).collect(),
        })
        .collect();
    Ok(RingEpochs { labels: labels.to_vec(), rings, joints })
}

fn ring_change(first_label: &str, first: &RingReport, label: &str, later: Option<&RingReport>) -> RingChange {
    let change = |name: &str, pick: fn(&RingReport) -> Option<Real>| -> Change {
        let Some(later) = later else {
            return Change::insufficient(format!("ring {} is not in epoch {label}", first.ring));
        };
        let missing = |epoch: &str, r: &RingReport| Change::insufficient(format!("no {name} in epoch {epoch}: {}", r.reason.as_deref().unwrap_or("not fitted")));
        match (pick(first), pick(later)) {
            (Some(a), Some(b)) => Change::measured(b - a),
            (None, _) => missing(first_label, first),
            (_, None) => missing(label, later),
        }
    };
    RingChange {
        epoch: label.to_string(),
        diameter_h: change("diameter_h", |r| r.diameter_h),
        diameter_v: change("diameter_v", |r| r.diameter_v),
        ovality: change("ovality", |r| r.ovality),
        offset_u: change("offset_u", |r| r.offset_u),
        offset_v: change("offset_v", |r| r.offset_v),
    }
}

fn joint_change(first_label: &str, first: &JointStep, label: &str, later: Option<&JointStep>) -> JointChange {
    let sector_change = |s: &Sector| -> Change {
        let Some(later) = later else {
            return Change::insufficient(format!("the joint is not in epoch {label}"));
        };
        let Some(ls) = later.sectors.iter().find(|l| l.from_deg == s.from_deg && l.to_deg == s.to_deg) else {
            return Change::insufficient(format!("the sector is not in epoch {label} (other joint options)"));
        };
        let few = |epoch: &str, points: usize| Change::insufficient(format!("too few points beside the joint in epoch {epoch} ({points})"));
        match (s.step, ls.step) {
            (Some(a), Some(b)) => Change::measured(b - a),
            (None, _) => few(first_label, s.points),
            (_, None) => few(label, ls.points),
        }
    };
    let sectors: Vec<SectorChange> = first.sectors.iter().map(|s| SectorChange { from_deg: s.from_deg, to_deg: s.to_deg, step: sector_change(s) }).collect();
    let best = sectors.iter().filter_map(|s| s.step.value.map(|v| (v, s))).max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
    let mid = |s: &SectorChange| first.angle_deg.unwrap_or(0.5 * (s.from_deg + s.to_deg));
    JointChange { epoch: label.to_string(), max_change: best.map(|b| b.0), max_change_deg: best.map(|b| mid(b.1)), sectors }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: i64, d: Option<Real>, ovality: Option<Real>) -> RingReport {
        RingReport {
            ring: n,
            station: Some(n as Real),
            points: 100,
            offset_u: d.map(|_| 0.001),
            offset_v: d.map(|_| -0.002),
            diameter_h: d,
            diameter_v: d,
            major: d,
            minor: d,
            major_axis_deg: None,
            ovality,
            rms: d.map(|_| 0.001),
            coverage_deg: 300.0,
            fit: d.map(|_| "ellipse"),
            reason: if d.is_none() { Some("no points".into()) } else { None },
        }
    }

    fn joint(steps: &[Option<Real>]) -> JointStep {
        let sectors: Vec<Sector> = steps.iter().enumerate().map(|(k, s)| Sector { from_deg: k as Real * 10.0, to_deg: (k + 1) as Real * 10.0, step: *s, points: 40 }).collect();
        JointStep { kind: JointKind::Ring, ring: 1, next_ring: Some(2), station: 1.0, angle_deg: None, max_step: None, max_step_deg: None, sectors }
    }

    #[test]
    fn changes_are_later_minus_first_with_reasons_for_nulls() {
        let a = RingsResult { rings: vec![ring(1, Some(5.5), Some(0.001)), ring(2, Some(5.5), None), ring(3, None, None)], joints: vec![joint(&[Some(0.001), Some(0.002), None])], counts: None };
        let b = RingsResult { rings: vec![ring(1, Some(5.503), Some(0.0025)), ring(2, Some(5.49), Some(0.002))], joints: vec![joint(&[Some(0.004), Some(0.0), Some(0.0)])], counts: None };
        let labels = vec!["2025".to_string(), "2026".to_string()];
        let e = compare_rings(&labels, &[a, b]).unwrap();
        let c = &e.rings[0].changes[0];
        assert!((c.diameter_h.value.unwrap() - 0.003).abs() < 1e-12);
        assert!((c.ovality.value.unwrap() - 0.0015).abs() < 1e-12);
        assert_eq!(c.offset_u.value, Some(0.0));
        let c = &e.rings[1].changes[0];
        assert!(c.ovality.value.is_none() && c.ovality.reason.as_deref().unwrap().contains("epoch 2025"), "{c:?}");
        assert!((c.diameter_v.value.unwrap() + 0.01).abs() < 1e-12);
        let c = &e.rings[2].changes[0];
        assert!(c.diameter_h.reason.as_deref().unwrap().contains("not in epoch 2026"), "{c:?}");
        let j = &e.joints[0].changes[0];
        assert!((j.max_change.unwrap() - 0.003).abs() < 1e-12);
        assert_eq!(j.max_change_deg, Some(5.0));
        assert!((j.sectors[1].step.value.unwrap() + 0.002).abs() < 1e-12);
        assert!(j.sectors[2].step.reason.as_deref().unwrap().contains("epoch 2025"));
        assert!(compare_rings(&labels[..1], &[e_rings()]).is_err());
    }

    #[test]
    fn an_epoch_against_itself_changed_nothing() {
        let a = RingsResult { rings: vec![ring(1, Some(5.5), Some(0.001)), ring(2, Some(5.51), None)], joints: vec![joint(&[Some(0.001), None])], counts: None };
        let labels = vec!["a".to_string(), "b".to_string(), "c".to_string()];
        let e = compare_rings(&labels, &[a.clone(), a.clone(), a]).unwrap();
        for r in &e.rings {
            assert_eq!(r.changes.len(), 2);
            for c in &r.changes {
                for (name, v) in c.values() {
                    assert!(v.value == Some(0.0) || (v.value.is_none() && v.reason.is_some()), "ring {} {name}: {v:?}", r.ring);
                }
            }
        }
        assert_eq!(e.joints[0].changes[1].max_change, Some(0.0));
    }

    fn e_rings() -> RingsResult {
        RingsResult { rings: Vec::new(), joints: Vec::new(), counts: None }
    }
}
