//! Point-to-plane ICP against the BIM surface (issue 6): synthetic scans
//! sampled from tunnel meshes built here from first principles, moved by a
//! known scanner→BIM transform, refined from a known start.

mod registration_common;

use nalgebra::{Rotation3, Unit};
use registration_common::{arc_frames, arch_contour, sample_surface, straight_frames, sweep, Rng};
use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::mesh::TriMesh;
use tunnelscan::registration::{refine_icp, DirectionKind, IcpOptions, MeshSurface, Transform};

/// The scanner's own frame → BIM (the truth the pairs would have found).
fn scanner_to_bim() -> Transform {
    let rotation = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.1, 0.2, 1.0)), 1.1).matrix();
    Transform { rotation, translation: Vector3::new(1200.0, 1900.0, 305.0), scale: 1.0 }
}

/// A small rigid motion in the BIM frame: `angle_deg` about `axis` through
/// `centre`, then `shift`.
fn misalignment(axis: Vector3, angle_deg: Real, centre: Point3, shift: Vector3) -> Transform {
    let r = *Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle_deg.to_radians()).matrix();
    Transform { rotation: r, translation: centre.coords - r * centre.coords + shift, scale: 1.0 }
}

fn centroid(points: &[Point3]) -> Point3 {
    Point3::from(points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / points.len() as Real)
}

/// Scan points in the scanner frame from BIM-frame surface points, with
/// isotropic Gaussian noise of `sigma` metres per axis.
fn scan_of(surface: &[Point3], truth: &Transform, sigma: Real, rng: &mut Rng) -> Vec<Point3> {
    let inverse = truth.inverse();
    surface.iter().map(|q| inverse.apply(&(q + rng.normal3(sigma)))).collect()
}

/// A straight-wall arch (inner radius 4 m, walls 1.56 m) swept along a left
/// curve of radius 250 m over 80 m, both portal faces closed.
fn curved_tunnel_with_portals() -> TriMesh {
    let frames = arc_frames(Point3::new(1000.0, 2000.0, 300.0), 250.0, 80.0, 2.0);
    sweep(&arch_contour(4.0, 1.56, 24), &frames, true)
}

#[test]
fn icp_recovers_a_5cm_0_2deg_misalignment_on_a_curved_tunnel_with_portals() {
    let mesh = curved_tunnel_with_portals();
    let mut rng = Rng::new(11);
    let surface = sample_surface(&mesh, 15_000, &mut rng);
    let truth = scanner_to_bim();
    let scan = scan_of(&surface, &truth, 0.002, &mut rng);
    let c = centroid(&surface);
    let delta = misalignment(Vector3::new(0.3, 0.5, 0.8), 0.2, c, Vector3::new(1.0, -1.0, 0.5).normalize() * 0.05);
    let initial = truth.then(&delta);
    let worst_initial = scan.iter().map(|p| (initial.apply(p) - truth.apply(p)).norm()).fold(0.0, Real::max);
    assert!(worst_initial > 0.1, "the start is off by up to {worst_initial} m");

    let rep = refine_icp(&scan, &mesh, &initial, &IcpOptions::default()).unwrap();
    let worst = scan.iter().map(|p| (rep.transform.apply(p) - truth.apply(p)).norm()).fold(0.0, Real::max);
    assert!(worst < 1e-3, "worst point off by {worst} m after {} iterations", rep.iterations);
    assert!(rep.unobservable.is_empty(), "{:?}", rep.unobservable);
    assert!(rep.iterations >= 2);
    // Point-to-plane RMS of N(0, (2 mm)²) noise is 2 mm; the start was worse.
    assert!((rep.rms - 0.002).abs() < 2e-4, "rms {}", rep.rms);
    assert!(rep.initial_rms > 0.02, "initial rms {}", rep.initial_rms);
    assert_eq!(rep.correspondences, scan.len());
    // The composed transform is the increment applied after the start.
    let composed = initial.then(&rep.increment);
    for p in scan.iter().step_by(997) {
        assert!((composed.apply(p) - rep.transform.apply(p)).norm() < 1e-9);
    }
    assert!((rep.transform.rotation.determinant() - 1.0).abs() < 1e-12);
}

/// The same curve without portal faces can slide along its own arc (a
/// rotation about the curve's vertical axis): ICP reports that motion as
/// unobservable instead of inventing a value for it.
#[test]
fn icp_reports_the_slide_along_an_open_circular_tunnel() {
    let frames = arc_frames(Point3::new(1000.0, 2000.0, 300.0), 250.0, 80.0, 2.0);
    let mesh = sweep(&arch_contour(4.0, 1.56, 24), &frames, false);
    let mut rng = Rng::new(5);
    let surface: Vec<Point3> = sample_surface(&mesh, 8000, &mut rng);
    let truth = scanner_to_bim();
    let scan = scan_of(&surface, &truth, 0.0, &mut rng);
    let rep = refine_icp(&scan, &mesh, &truth, &IcpOptions::default()).unwrap();
    assert_eq!(rep.unobservable.len(), 1, "{:?}", rep.unobservable);
    let u = &rep.unobservable[0];
    assert!(u.rotation.normalize().z.abs() > 0.999, "{u:?}");
    assert!(u.describe().contains("not fixed by the surface"));
    assert!(!rep.warnings.is_empty());
}

#[test]
fn straight_tunnel_keeps_the_pair_based_offset_along_its_axis() {
    let axis = Vector3::new(1.0, 0.5, 0.0).normalize();
    let start = Point3::new(1000.0, 2000.0, 300.0);
    let mesh = sweep(&arch_contour(4.0, 1.56, 24), &straight_frames(start, axis, 60.0, 2.0), false);
    let mut rng = Rng::new(3);
    // Scan points away from the open ends, so the shifted scan stays on the mesh.
    let surface: Vec<Point3> =
        sample_surface(&mesh, 12_000, &mut rng).into_iter().filter(|q| (2.0..58.0).contains(&(q - start).dot(&axis))).collect();
    let truth = scanner_to_bim();
    let scan = scan_of(&surface, &truth, 0.0, &mut rng);
    let c = centroid(&surface);
    // The pairs left 0.3 m along the axis, 2 cm sideways and 0.1° of yaw/tilt.
    let lateral = Vector3::z().cross(&axis);
    let along_offset = 0.3;
    let delta = misalignment(Vector3::new(0.2, 0.3, 1.0), 0.1, c, axis * along_offset + lateral * 0.02);
    let initial = truth.then(&delta);

    let rep = refine_icp(&scan, &mesh, &initial, &IcpOptions::default()).unwrap();
    assert_eq!(rep.unobservable.len(), 1, "{:?}", rep.unobservable);
    let u = &rep.unobservable[0];
    assert_eq!(u.kind, DirectionKind::Translation);
    assert!(u.translation.normalize().dot(&axis).abs() > 0.9999, "{u:?}");
    assert!(u.relative_eigenvalue < 1e-8);
    assert!(rep.warnings.iter().any(|w| w.contains("translation along")), "{:?}", rep.warnings);
    // The smallest eigenvalue of the normal equations is the one reported.
    assert!(rep.eigenvalues[0] <= 1e-8 * rep.eigenvalues[5]);
    assert!(rep.eigenvalues[1] > 1e-4 * rep.eigenvalues[5]);

    // Everything observable is corrected; along the axis the start is kept.
    for p in &scan {
        let d = rep.transform.apply(p) - truth.apply(p);
        let along = d.dot(&axis);
        assert!((d - axis * along).norm() < 1e-3, "cross-axis error {}", (d - axis * along).norm());
        assert!((along - along_offset).abs() < 1e-3, "along-axis offset {along}, started at {along_offset}");
    }
    assert!(rep.rms < 1e-4);
}

#[test]
fn closest_points_of_the_surface_are_exact() {
    let mesh = curved_tunnel_with_portals();
    let surface = MeshSurface::new(&mesh, 0.5).unwrap();
    let mut rng = Rng::new(17);
    let near = sample_surface(&mesh, 200, &mut rng);
    for q in near {
        let p = q + rng.normal3(0.1);
        let want = registration_common::brute_force_distance(&mesh, &p);
        let got = surface.closest_point(&p, 1.0).unwrap();
        assert!((got.distance - want).abs() < 1e-9, "{} vs {want}", got.distance);
        assert!(((got.point - p).norm() - got.distance).abs() < 1e-9);
    }
}

/// The project's own BIM model (paper arch swept in 5 m units along a
/// straight alignment) used whole, as `tunnelscan model` writes it: extrados,
/// intrados and the ring faces between units. A scan of the intrados still
/// leaves the along-axis translation unobservable, and ICP keeps it.
#[test]
fn whole_lining_model_of_a_straight_tunnel_reports_the_axis_and_keeps_it() {
    use tunnelscan::alignment::{Alignment, Pile};
    use tunnelscan::model::{sweep as model_sweep, SweepOptions};
    use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
    let start = Point3::new(500_000.0, 4_100_000.0, 300.0);
    let axis = Vector3::new(0.6, 0.8, 0.0);
    let piles = (0..=3).map(|i| Pile { station: 20.0 * i as Real, point: start + axis * (20.0 * i as Real) }).collect();
    let alignment = Alignment::new(piles).unwrap();
    let model = model_sweep(&alignment, &ProfileTable::constant(Profile::Arch(ArchParams::PAPER)), &SweepOptions::default()).unwrap();
    let mut rng = Rng::new(21);
    let surface: Vec<Point3> = sample_surface(&model.intrados_mesh(), 10_000, &mut rng)
        .into_iter()
        .filter(|q| (2.0..58.0).contains(&(q - start).dot(&axis)))
        .collect();
    let truth = scanner_to_bim();
    let scan = scan_of(&surface, &truth, 0.0, &mut rng);
    let c = centroid(&surface);
    let delta = misalignment(Vector3::new(0.1, -0.3, 1.0), 0.1, c, axis * 0.2 + Vector3::new(0.0, 0.0, 0.03));
    let rep = refine_icp(&scan, &model.mesh, &truth.then(&delta), &IcpOptions::default()).unwrap();
    // The ring faces between units are internal and left out of the surface.
    assert!(MeshSurface::new(&model.mesh, 0.5).unwrap().internal_face_count() >= 2 * 11 * model.ring_len);
    assert_eq!(rep.unobservable.len(), 1, "{:?}", rep.unobservable);
    assert!(rep.unobservable[0].translation.normalize().dot(&axis).abs() > 0.9999);
    for p in scan.iter().step_by(10) {
        let d = rep.transform.apply(p) - truth.apply(p);
        let along = d.dot(&axis);
        assert!((d - axis * along).norm() < 1e-3 && (along - 0.2).abs() < 1e-3, "error {d:?}");
    }
}
