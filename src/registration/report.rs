//! The JSON reports of a registration: the one builder of the objects that
//! `tunnelscan register` prints (README, "register") and the Python
//! bindings' `register` returns, so both carry the same keys and values.

use super::{DirectionKind, IcpReport, Registration, Transform, Verdict};
use crate::math::{Point3, Vector3};
use serde_json::{json, Value};

fn v3(v: &Vector3) -> Value {
    json!([v.x, v.y, v.z])
}

fn p3(p: &Point3) -> Value {
    json!([p.x, p.y, p.z])
}

/// `base`'s fields followed by `extra`'s (both objects).
fn merged(mut base: Value, extra: Value) -> Value {
    if let (Value::Object(o), Value::Object(e)) = (&mut base, extra) {
        o.extend(e);
    }
    base
}

impl Transform {
    /// `matrix` (4×4, row-major: PDAL's `filters.transformation` layout),
    /// `pdal_matrix` (the same as PDAL's string), `rotation` (3×3 rows),
    /// `translation` and `scale`.
    pub fn report_json(&self) -> Value {
        let r = &self.rotation;
        json!({
            "matrix": self.to_pdal_matrix(),
            "pdal_matrix": self.to_pdal_string(),
            "rotation": [[r[(0, 0)], r[(0, 1)], r[(0, 2)]], [r[(1, 0)], r[(1, 1)], r[(1, 2)]], [r[(2, 0)], r[(2, 1)], r[(2, 2)]]],
            "translation": v3(&self.translation),
            "scale": self.scale,
        })
    }
}

impl Registration {
    /// The transform's fields ([`Transform::report_json`]) and the fit's:
    /// `det`, `reflection_corrected`, `rms`, `max_residual`, `sigma0`, `dof`,
    /// `residuals` (`id`, `residual` vector, `norm`, `inlier` per pair),
    /// `rejected` ids and `rejected_reasons`, `singular_values`,
    /// `conditioning`, `centroids` (`scan`, `bim`) and `warnings`.
    pub fn report_json(&self) -> Value {
        let c = &self.conditioning;
        merged(
            self.transform.report_json(),
            json!({
                "det": self.det,
                "reflection_corrected": self.reflection_corrected,
                "rms": self.rms,
                "max_residual": self.max_residual,
                "sigma0": self.sigma0,
                "dof": self.dof,
                "residuals": self.residuals.iter().map(|r| json!({
                    "id": r.id, "residual": v3(&r.residual), "norm": r.norm, "inlier": r.inlier,
                })).collect::<Vec<_>>(),
                "rejected": self.rejected.iter().map(|r| r.id.clone()).collect::<Vec<_>>(),
                "rejected_reasons": self.rejected.iter().map(|r| json!({
                    "id": r.id, "residual": r.residual, "threshold": r.threshold, "reason": r.reason,
                })).collect::<Vec<_>>(),
                "singular_values": self.singular_values,
                "conditioning": {
                    "verdict": match c.verdict { Verdict::Good => "good", Verdict::WeakRoll => "weak_roll" },
                    "principal_axis": v3(&c.principal_axis),
                    "ratio": c.ratio,
                    "perpendicular_spread": c.perpendicular_spread,
                    "roll_std_dev": c.roll_std_dev,
                },
                "centroids": { "scan": p3(&self.source_centroid), "bim": p3(&self.target_centroid) },
                "warnings": self.warnings,
            }),
        )
    }
}

impl IcpReport {
    /// The refined transform's fields ([`Transform::report_json`]) and the
    /// refinement's, over `scan_points` sampled scan points: `iterations`,
    /// `correspondences`, `initial_rms`, `rms`, `increment` (a transform),
    /// `eigenvalues`, `lever_arm`, `unobservable` directions and `warnings`.
    pub fn report_json(&self, scan_points: usize) -> Value {
        merged(
            self.transform.report_json(),
            json!({
                "iterations": self.iterations,
                "scan_points": scan_points,
                "correspondences": self.correspondences,
                "initial_rms": self.initial_rms,
                "rms": self.rms,
                "increment": self.increment.report_json(),
                "eigenvalues": self.eigenvalues,
                "lever_arm": self.lever_arm,
                "unobservable": self.unobservable.iter().map(|u| json!({
                    "kind": match u.kind {
                        DirectionKind::Translation => "translation",
                        DirectionKind::Rotation => "rotation",
                        DirectionKind::Screw => "screw",
                    },
                    "rotation": v3(&u.rotation),
                    "translation": v3(&u.translation),
                    "centre": p3(&u.centre),
                    "relative_eigenvalue": u.relative_eigenvalue,
                    "description": u.describe(),
                })).collect::<Vec<_>>(),
                "warnings": self.warnings,
            }),
        )
    }
}
