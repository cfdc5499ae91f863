//! Control-pair registration (issue 6) against independent truth: known
//! transforms built from axis–angle or quaternion, PCL's own test case on real
//! data (bun4), the χ² law of residuals under Gaussian noise, and the optimality
//! of the reflection-corrected rotation (Umeyama 1991, Lemma).

mod registration_common;
mod support;

use nalgebra::{Rotation3, Unit, UnitQuaternion, SVD};
use proptest::prelude::*;
use support::shared_data;
use registration_common::{arc_frames, arch_contour, read_pcd_xyz, Frame, Rng};
use tunnelscan::math::{Matrix3, Point3, Real, Vector3};
use tunnelscan::registration::{
    register, register_robust, ControlPair, RegistrationOptions, RobustOptions, Transform, Verdict,
};
use tunnelscan::Error;

fn pairs_from(scan: &[Point3], truth: &Transform) -> Vec<ControlPair> {
    scan.iter().enumerate().map(|(i, p)| ControlPair::new(format!("P{i}"), *p, truth.apply(p))).collect()
}

fn rigid(rotation: Matrix3, translation: Vector3) -> Transform {
    Transform { rotation, translation, scale: 1.0 }
}

/// Singular values of the centred points (one per row), computed here from
/// the raw points.
fn centred_singular_values(points: &[Point3]) -> Vector3 {
    let n = points.len() as Real;
    let c = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let m = nalgebra::DMatrix::from_fn(points.len(), 3, |i, k| points[i][k] - c[k]);
    let s = m.singular_values();
    Vector3::new(s[0], s[1], s[2])
}

fn angle_strategy() -> impl Strategy<Value = Real> {
    use std::f64::consts::PI;
    prop_oneof![
        0.0..PI,
        // Near and at a half turn, where the quaternion and trace formulas degrade.
        (PI - 1e-3)..PI,
        Just(PI),
        Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Exact pairs in general position give back the transform to 1e-9,
    /// whatever the rotation (half turns included) and translation.
    #[test]
    fn random_rigid_transforms_are_recovered_from_exact_pairs(
        axis in prop::array::uniform3(-1.0..1.0f64),
        angle in angle_strategy(),
        t in prop::array::uniform3(-1000.0..1000.0f64),
        raw in prop::collection::vec(prop::array::uniform3(-50.0..50.0f64), 3..16),
    ) {
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 0.1);
        let scan: Vec<Point3> = raw.iter().map(|p| Point3::from(*p)).collect();
        let sv = centred_singular_values(&scan);
        let (hi, mid) = (sv.max(), {
            let mut v = [sv[0], sv[1], sv[2]];
            v.sort_by(Real::total_cmp);
            v[1]
        });
        prop_assume!(mid / hi > 0.05);
        let rotation = *Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).matrix();
        let truth = rigid(rotation, Vector3::from(t));
        let reg = register(&pairs_from(&scan, &truth), &RegistrationOptions::default()).unwrap();
        let dr = (reg.transform.rotation - truth.rotation).abs().max();
        let dt = (reg.transform.translation - truth.translation).abs().max();
        prop_assert!(dr < 1e-9, "rotation error {dr:e} at angle {angle}");
        prop_assert!(dt < 1e-9, "translation error {dt:e} at angle {angle}");
        prop_assert!((reg.det - 1.0).abs() < 1e-12);
        prop_assert_eq!(reg.transform.scale, 1.0);
        prop_assert!(reg.max_residual < 1e-9);
    }

    /// The recovered transform carries every scan point onto its BIM point and
    /// its PDAL matrix round-trips: the output is one consistent transform.
    #[test]
    fn pdal_matrix_of_a_registration_maps_scan_onto_bim(
        q in prop::array::uniform4(-1.0..1.0f64),
        t in prop::array::uniform3(-1e4..1e4f64),
    ) {
        let q = nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]);
        prop_assume!(q.norm() > 0.1);
        let rotation = *UnitQuaternion::from_quaternion(q).to_rotation_matrix().matrix();
        let scan = [
            Point3::new(0.0, 0.0, 0.0), Point3::new(40.0, 1.0, 0.0),
            Point3::new(3.0, 25.0, 2.0), Point3::new(5.0, 6.0, 18.0),
        ];
        let truth = rigid(rotation, Vector3::from(t));
        let pairs = pairs_from(&scan, &truth);
        let m = register(&pairs, &RegistrationOptions::default()).unwrap().transform.to_pdal_matrix();
        for p in &pairs {
            // Row-major: x' = m0 x + m1 y + m2 z + m3, and so on.
            let x = m[0] * p.scan.x + m[1] * p.scan.y + m[2] * p.scan.z + m[3];
            let y = m[4] * p.scan.x + m[5] * p.scan.y + m[6] * p.scan.z + m[7];
            let z = m[8] * p.scan.x + m[9] * p.scan.y + m[10] * p.scan.z + m[11];
            prop_assert!((Point3::new(x, y, z) - p.bim).norm() < 1e-8);
        }
        prop_assert_eq!(&m[12..], &[0.0, 0.0, 0.0, 1.0]);
    }
}

/// Five pairs on a plane (road surface marks) whose BIM side is the mirror
/// image through that plane, up to 1 mm of out-of-plane scatter: the
/// uncorrected `V Uᵀ` of eq. 7 is a reflection here (checked independently
/// below), and the fit must still return the best *proper* rotation.
#[test]
fn coplanar_pairs_whose_plain_svd_is_a_reflection_give_a_proper_rotation() {
    let scatter = [0.001, -0.001, 0.0005, -0.0007, 0.0002];
    let scan: Vec<Point3> = [(0.0, 0.0), (12.0, 0.5), (3.0, 7.0), (11.0, 9.0), (6.0, 4.0)]
        .iter()
        .zip(scatter)
        .map(|(&(x, y), z)| Point3::new(x, y, z))
        .collect();
    let rotation = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.2, -0.4, 1.0)), 0.8).matrix();
    let truth = rigid(rotation, Vector3::new(100.0, -50.0, 7.0));
    let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    let pairs: Vec<ControlPair> = scan
        .iter()
        .enumerate()
        .map(|(i, p)| ControlPair::new(format!("road-{i}"), *p, truth.apply(&Point3::from(mirror * p.coords))))
        .collect();

    // The paper's eq. 7 done by hand: H = Σ ΔJ ΔKᵀ, R = V Uᵀ.
    let n = pairs.len() as Real;
    let js = pairs.iter().fold(Vector3::zeros(), |s, p| s + p.scan.coords) / n;
    let ks = pairs.iter().fold(Vector3::zeros(), |s, p| s + p.bim.coords) / n;
    let h = pairs.iter().fold(Matrix3::zeros(), |s, p| s + (p.scan.coords - js) * (p.bim.coords - ks).transpose());
    let svd = SVD::new(h, true, true);
    let plain = svd.v_t.unwrap().transpose() * svd.u.unwrap().transpose();
    assert!(plain.determinant() < -0.999, "the case must exercise the fix: det V Uᵀ = {}", plain.determinant());

    let reg = register(&pairs, &RegistrationOptions::default()).unwrap();
    let r = reg.transform.rotation;
    assert!((reg.det - 1.0).abs() < 1e-12, "det = {}", reg.det);
    assert!((r.determinant() - 1.0).abs() < 1e-12);
    assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-12);
    assert!(reg.reflection_corrected);
    assert!(reg.warnings.iter().any(|w| w.contains("reflection")), "{:?}", reg.warnings);
    // Optimality among proper rotations: no worse than the true rotation with
    // its own best translation.
    let sse = |t: &Transform| pairs.iter().map(|p| (t.apply(&p.scan) - p.bim).norm_squared()).sum::<Real>();
    let truth_best = rigid(rotation, ks - rotation * js);
    assert!(sse(&reg.transform) <= sse(&truth_best) * (1.0 + 1e-9));
    // The points lie in a plane, so the mirror changes them by only the scatter:
    // the proper rotation is the truth, to the millimetre scale of that scatter.
    assert!((r - rotation).abs().max() < 1e-3);
    assert!(reg.max_residual < 0.005);
}

/// PCL's `TransformationEstimationSVD` test case on its own data: the bun4
/// scan against itself moved by the quaternion (0.9, 0.1, −0.25, 0.15)
/// (w, x, y, z; normalised) and translation (0.5, −2, 1).
#[test]
fn pcl_bun4_transform_is_recovered() {
    let Some(path) = shared_data("pcl/bun4.pcd") else { return };
    let scan = read_pcd_xyz(&path);
    assert_eq!(scan.len(), 361);
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.9, 0.1, -0.25, 0.15));
    let truth = rigid(*q.to_rotation_matrix().matrix(), Vector3::new(0.5, -2.0, 1.0));
    let reg = register(&pairs_from(&scan, &truth), &RegistrationOptions::default()).unwrap();
    assert!((reg.transform.rotation - truth.rotation).abs().max() < 1e-9);
    assert!((reg.transform.translation - truth.translation).abs().max() < 1e-9);
    let m = reg.transform.to_pdal_matrix();
    let want = truth.to_pdal_matrix();
    for k in 0..16 {
        assert!((m[k] - want[k]).abs() < 1e-9, "matrix[{k}] = {} want {}", m[k], want[k]);
    }
    assert!(reg.rms < 1e-12 && reg.max_residual < 1e-12);
    assert!((reg.det - 1.0).abs() < 1e-12 && !reg.reflection_corrected);
    // A compact object is not a tunnel: no weak-roll warning for its size.
    assert_eq!(reg.conditioning.verdict, Verdict::Good);
    assert!(reg.warnings.is_empty(), "{:?}", reg.warnings);
}

const SIGMA: Real = 0.002;
const TUNNEL_LENGTH: Real = 515.0;

/// Nine BIM control points along a 515 m tunnel (curve radius 1500 m, a
/// georeferenced start), alternating left wall, crown and right wall of a
/// straight-wall arch (inner radius 4 m, walls 1.56 m).
fn tunnel_control_points() -> Vec<Point3> {
    let frames = arc_frames(Point3::new(512_000.0, 4_113_000.0, 312.0), 1500.0, TUNNEL_LENGTH, TUNNEL_LENGTH / 8.0);
    let spots = [(-4.0, 1.0), (0.0, 5.56), (4.0, 1.0)];
    frames
        .iter()
        .enumerate()
        .map(|(i, f): (usize, &Frame)| {
            let (u, v) = spots[i % 3];
            f.origin + f.u * u + f.v * v
        })
        .collect()
}

/// A scanner-frame → BIM transform: the scanner's local frame is rotated by
/// a large angle and far from the georeferenced BIM.
fn scanner_to_bim() -> Transform {
    let rotation = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.05, -0.02, 1.0)), 2.4).matrix();
    rigid(rotation, Vector3::new(512_250.0, 4_113_020.0, 310.0))
}

/// Pairs whose BIM coordinates carry N(0, σ² I) noise (σ = 2 mm per axis).
fn noisy_tunnel_pairs(seed: u64) -> Vec<ControlPair> {
    let truth = scanner_to_bim();
    let inverse = truth.inverse();
    let mut rng = Rng::new(seed);
    tunnel_control_points()
        .iter()
        .enumerate()
        .map(|(i, b)| ControlPair::new(format!("P{i}"), inverse.apply(b), b + rng.normal3(SIGMA)))
        .collect()
}

/// With per-axis noise σ, `Σ|r|²/σ²` follows χ² with `3n − 6` degrees of
/// freedom (linearised least squares), so over many seeds
/// `E[σ0²] = σ²`, `Var[σ0²/σ²] = 2/(3n − 6)` and `E[RMS²] = σ² (3n − 6)/n`.
#[test]
fn tunnel_pair_residuals_follow_the_noise_statistics() {
    let seeds = 400;
    let mut s0 = Vec::with_capacity(seeds);
    let mut rms2 = Vec::with_capacity(seeds);
    for seed in 0..seeds as u64 {
        let reg = register(&noisy_tunnel_pairs(seed), &RegistrationOptions::default()).unwrap();
        assert_eq!(reg.dof, 21);
        assert_eq!(reg.conditioning.verdict, Verdict::Good, "{:?}", reg.warnings);
        assert!(reg.rejected.is_empty());
        // Every residual is "transformed scan − BIM", as reported.
        let pairs = noisy_tunnel_pairs(seed);
        for (r, p) in reg.residuals.iter().zip(&pairs) {
            assert!((r.residual - (reg.transform.apply(&p.scan) - p.bim)).norm() < 1e-9);
            assert!((r.norm - r.residual.norm()).abs() < 1e-15);
        }
        s0.push((reg.sigma0 / SIGMA).powi(2));
        rms2.push((reg.rms / SIGMA).powi(2));
    }
    let n = seeds as Real;
    let mean = s0.iter().sum::<Real>() / n;
    let var = s0.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1.0);
    let mean_rms2 = rms2.iter().sum::<Real>() / n;
    // Standard error of the mean: sqrt(2/21/400) = 1.5 %; allow ~5 of them.
    assert!((mean - 1.0).abs() < 0.08, "mean σ0²/σ² = {mean}");
    assert!((var / (2.0 / 21.0) - 1.0).abs() < 0.35, "var σ0²/σ² = {var}, want {}", 2.0 / 21.0);
    assert!((mean_rms2 / (21.0 / 9.0) - 1.0).abs() < 0.08, "mean RMS²/σ² = {mean_rms2}");
}

/// Each of the nine pairs in turn is moved 0.5 m (a mis-picked feature):
/// robust mode rejects exactly that pair, names it with a reason, and the
/// fit on the rest matches the noise; the plain fit warns about it.
#[test]
fn a_pair_moved_half_a_metre_is_rejected_and_named_in_robust_mode() {
    let truth = scanner_to_bim();
    for (k, seed) in (0..9).zip(100u64..) {
        let mut pairs = noisy_tunnel_pairs(seed);
        pairs[k].bim += Vector3::new(0.3, -0.3, 0.2).normalize() * 0.5;
        let bad = pairs[k].id.clone();

        let plain = register(&pairs, &RegistrationOptions::default()).unwrap();
        assert!(plain.warnings.iter().any(|w| w.contains(&format!("'{bad}'"))), "{:?}", plain.warnings);

        let reg = register_robust(&pairs, &RegistrationOptions::default(), &RobustOptions::default()).unwrap();
        let ids: Vec<&str> = reg.rejected.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, [bad.as_str()]);
        let rej = &reg.rejected[0];
        assert!(rej.residual > 0.4 && rej.residual > rej.threshold);
        assert!(rej.reason.contains("threshold"), "{}", rej.reason);
        assert!(reg.warnings.iter().any(|w| w.contains(&bad)), "{:?}", reg.warnings);
        assert!(!reg.residuals[k].inlier);
        assert_eq!(reg.residuals.iter().filter(|r| r.inlier).count(), 8);
        assert_eq!(reg.dof, 3 * 8 - 6);
        assert!(reg.sigma0 < 4.0 * SIGMA && reg.max_residual < 8.0 * SIGMA, "σ0 {} max {}", reg.sigma0, reg.max_residual);
        for p in &pairs {
            let err = (reg.transform.apply(&p.scan) - truth.apply(&p.scan)).norm();
            assert!(err < 0.01, "pair {} off by {err} m from the truth", p.id);
        }
    }
}

#[test]
fn robust_mode_on_clean_pairs_rejects_nothing_and_equals_the_plain_fit() {
    let pairs = noisy_tunnel_pairs(7);
    let plain = register(&pairs, &RegistrationOptions::default()).unwrap();
    let robust = register_robust(&pairs, &RegistrationOptions::default(), &RobustOptions::default()).unwrap();
    assert!(robust.rejected.is_empty());
    assert!((plain.transform.rotation - robust.transform.rotation).abs().max() < 1e-15);
    assert!((plain.transform.translation - robust.transform.translation).abs().max() < 1e-9);
}

#[test]
fn many_pairs_use_random_triples_and_still_reject_blunders() {
    let truth = scanner_to_bim();
    let inverse = truth.inverse();
    let mut rng = Rng::new(99);
    let frames = arc_frames(Point3::new(512_000.0, 4_113_000.0, 312.0), 1500.0, TUNNEL_LENGTH, 5.0);
    let contour = arch_contour(4.0, 1.56, 12);
    let mut pairs: Vec<ControlPair> = frames
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let (u, v) = contour[i % contour.len()];
            let b = f.origin + f.u * u + f.v * v;
            ControlPair::new(format!("T{i:03}"), inverse.apply(&b), b + rng.normal3(SIGMA))
        })
        .collect();
    assert!(pairs.len() > RobustOptions::default().exhaustive_max_pairs);
    let blunders = [3usize, 40, 41, 77];
    for &k in &blunders {
        pairs[k].bim.z += 0.5;
    }
    let reg = register_robust(&pairs, &RegistrationOptions::default(), &RobustOptions::default()).unwrap();
    let mut ids: Vec<&str> = reg.rejected.iter().map(|r| r.id.as_str()).collect();
    ids.sort_unstable();
    let want: Vec<String> = blunders.iter().map(|k| format!("T{k:03}")).collect();
    assert_eq!(ids, want.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(reg.sigma0 < 2.0 * SIGMA);
}

#[test]
fn scale_is_one_by_default_and_estimated_on_request() {
    let mut truth = scanner_to_bim();
    truth.scale = 1.0 + 150e-6;
    let pairs = pairs_from(&tunnel_control_points(), &truth);
    let rigid_fit = register(&pairs, &RegistrationOptions::default()).unwrap();
    assert_eq!(rigid_fit.transform.scale, 1.0);
    assert!(rigid_fit.max_residual > 0.01);
    let sim = register(&pairs, &RegistrationOptions { estimate_scale: true, ..Default::default() }).unwrap();
    assert!((sim.transform.scale - truth.scale).abs() < 1e-12, "scale {}", sim.transform.scale);
    assert!(sim.max_residual < 1e-6);
    assert_eq!(sim.dof, 3 * 9 - 7);
}

/// Pairs along a 515 m centreline with a given RMS spread off it.
fn centreline_pairs(spread: Real) -> Vec<ControlPair> {
    let truth = scanner_to_bim();
    (0..9)
        .map(|i| {
            let s = TUNNEL_LENGTH * i as Real / 8.0;
            let off = if i % 2 == 0 { spread } else { -spread };
            let b = Point3::new(512_000.0 + s, 4_113_000.0 + 0.01 * s, 312.0 + off);
            ControlPair::new(format!("C{i}"), truth.inverse().apply(&b), b)
        })
        .collect()
}

#[test]
fn collinear_and_nearly_collinear_pairs_are_refused() {
    for spread in [0.0, 1e-6, 0.01, 0.1] {
        let err = register(&centreline_pairs(spread), &RegistrationOptions::default()).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::Degenerate(_)), "{msg}");
        assert!(msg.contains("collinear") && msg.contains("rotation about their line"), "spread {spread}: {msg}");
        let err = register_robust(&centreline_pairs(spread), &RegistrationOptions::default(), &RobustOptions::default());
        assert!(err.unwrap_err().to_string().contains("collinear"));
    }
}

#[test]
fn pairs_close_to_the_tunnel_axis_warn_that_the_roll_is_weak() {
    let reg = register(&centreline_pairs(0.5), &RegistrationOptions::default()).unwrap();
    assert_eq!(reg.conditioning.verdict, Verdict::WeakRoll);
    // The principal axis is in the scan frame: the BIM line direction carried back.
    let axis = reg.conditioning.principal_axis;
    let line = scanner_to_bim().rotation.transpose() * Vector3::new(1.0, 0.01, 0.0).normalize();
    assert!(axis.dot(&line).abs() > 0.9999, "axis {axis:?}, line {line:?}");
    assert!(reg.warnings.iter().any(|w| w.contains("roll") && w.contains("weakly determined")), "{:?}", reg.warnings);
    // The singular values are those of the centred scan points, as computed here.
    let scan: Vec<Point3> = centreline_pairs(0.5).iter().map(|p| p.scan).collect();
    let mut want = centred_singular_values(&scan);
    want.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    for k in 0..3 {
        assert!((reg.singular_values[k] - want[k]).abs() < 1e-9 * want[0], "{:?} vs {want:?}", reg.singular_values);
    }
    // A 20 m stretch with all pairs within 0.2 m of its axis warns on the spread.
    let short: Vec<ControlPair> = (0..6)
        .map(|i| {
            let b = Point3::new(4.0 * i as Real, 0.2 * (i % 2) as Real, 0.2 * ((i / 2) % 2) as Real);
            ControlPair::new(format!("S{i}"), b, b)
        })
        .collect();
    let reg = register(&short, &RegistrationOptions::default()).unwrap();
    assert!(reg.conditioning.ratio > RegistrationOptions::default().weak_roll_ratio);
    assert_eq!(reg.conditioning.verdict, Verdict::WeakRoll, "{:?}", reg.conditioning);
    // Well spread pairs do not warn.
    let good = register(&pairs_from(&tunnel_control_points(), &scanner_to_bim()), &RegistrationOptions::default()).unwrap();
    assert_eq!(good.conditioning.verdict, Verdict::Good);
    assert!(good.warnings.is_empty(), "{:?}", good.warnings);
}

#[test]
fn too_few_duplicated_or_non_finite_pairs_are_refused_by_name() {
    let pairs = pairs_from(&tunnel_control_points(), &scanner_to_bim());
    let opts = RegistrationOptions::default();
    for n in 0..3 {
        let msg = register(&pairs[..n], &opts).unwrap_err().to_string();
        assert!(msg.contains("number of pairs") && msg.contains("at least 3"), "{msg}");
    }
    let mut dup = pairs.clone();
    dup[5].id = "P2".to_string();
    let msg = register(&dup, &opts).unwrap_err().to_string();
    assert!(msg.contains("'P2'") && msg.contains("unique"), "{msg}");
    for (field, value) in [("scan", Real::NAN), ("bim", Real::INFINITY)] {
        let mut bad = pairs.clone();
        if field == "scan" {
            bad[4].scan.y = value;
        } else {
            bad[4].bim.z = value;
        }
        let msg = register(&bad, &opts).unwrap_err().to_string();
        assert!(msg.contains(&format!("{field} coordinates of pair 'P4'")) && msg.contains("finite"), "{msg}");
        let msg = register_robust(&bad, &opts, &RobustOptions::default()).unwrap_err().to_string();
        assert!(msg.contains("'P4'"), "{msg}");
    }
}

/// Pairs 0.3–1 m off a 515 m line (σ2/σ1 ≈ 1e-3, just accepted): the nearly
/// rank-one cross-covariance where a plain 3×3 SVD loses digits; the rotation
/// must still be exact to 1e-9 (PCL's Jacobi SVD is; see the ctest
/// `pcl_svd_agreement_ill_conditioned`).
#[test]
fn nearly_collinear_exact_pairs_are_recovered_to_full_precision() {
    let truth = scanner_to_bim();
    for spread in [0.3, 0.5, 1.0] {
        let pairs: Vec<ControlPair> = (0..12)
            .map(|i| {
                let s = TUNNEL_LENGTH * i as Real / 11.0;
                let (du, dv) = [(spread, 0.0), (0.0, spread), (-spread, 0.0), (0.0, -spread)][i % 4];
                let b = Point3::new(512_000.0 + s, 4_113_000.0 + 0.01 * s + du, 312.0 + dv);
                ControlPair::new(format!("C{i}"), truth.inverse().apply(&b), b)
            })
            .collect();
        let reg = register(&pairs, &RegistrationOptions::default()).unwrap();
        let err = (reg.transform.rotation - truth.rotation).amax();
        assert!(err < 1e-9, "spread {spread}: rotation error {err:e}");
        for p in &pairs {
            assert!((reg.transform.apply(&p.scan) - p.bim).norm() < 1e-7, "spread {spread}");
        }
    }
}
