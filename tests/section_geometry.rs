//! Sections against closed-form geometry: the normal and vertical planes on a
//! straight graded alignment, and the BIM cut against the design contour.

use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point2, Point3, Real, Vector3};
use tunnelscan::model::{sweep, SweepOptions};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::section::{cut_model, cut_scan, slab_points, Polyline2, SliceOptions};

/// Straight line at grade angle `theta`, stations = arc length, georeferenced.
fn straight(theta: Real) -> (Alignment, Point3, Vector3) {
    let o = Point3::new(512_000.0, 3_456_000.0, 300.0);
    let dir = Vector3::new(theta.cos(), 0.0, theta.sin());
    let a = Alignment::new(vec![Pile { station: 0.0, point: o }, Pile { station: 100.0, point: o + dir * 100.0 }]).unwrap();
    (a, o, dir)
}

#[test]
fn vertical_plane_v_is_normal_plane_v_over_cos_grade() {
    // A line parallel to the axis at normal-plane offsets (u, v_n):
    // L(σ) = C(σ) + u·ŷ + v_n·up, up = (−sin θ, 0, cos θ). It crosses the
    // vertical plane at s where σ = s + v_n tan θ, at height v_n / cos θ.
    let theta: Real = 0.05;
    let (a, o, dir) = straight(theta);
    let up = Vector3::new(-theta.sin(), 0.0, theta.cos());
    let s = 43.7; // between the piles
    let cases = [(3.0, 4.0), (-2.5, 1.0), (0.0, 5.56), (4.0, 0.3)];
    let mut pts = Vec::new();
    for &(u, vn) in &cases {
        let sigma = s + vn * theta.tan();
        pts.push(o + dir * sigma + Vector3::y() * u + up * vn);
    }
    // A point 0.1 m off the vertical plane is not in a 5 cm slab.
    pts.push(o + dir * s + Vector3::new(0.1, 0.0, 0.0));
    let vert = slab_points(&a, s, Plane::Vertical, 0.05, 50.0, &pts).unwrap();
    assert_eq!(vert.len(), cases.len());
    for (sp, &(u, vn)) in vert.iter().zip(&cases) {
        assert!((sp.u - u).abs() < 1e-9, "u {} vs {u}", sp.u);
        assert!((sp.v - vn / theta.cos()).abs() < 1e-9, "v {} vs {}", sp.v, vn / theta.cos());
        assert!(sp.w.abs() < 1e-9);
    }
    // Each point lies in the normal plane at its own σ with (u, v_n).
    for (p, &(u, vn)) in pts.iter().zip(&cases) {
        let sigma = s + vn * theta.tan();
        let normal = slab_points(&a, sigma, Plane::Normal, 0.01, 50.0, std::slice::from_ref(p)).unwrap();
        assert_eq!(normal.len(), 1);
        assert!((normal[0].u - u).abs() < 1e-9 && (normal[0].v - vn).abs() < 1e-9 && normal[0].w.abs() < 1e-9);
    }
}

#[test]
fn slab_keeps_exactly_the_points_within_half_thickness_and_extent() {
    let (a, _, _) = straight(0.02);
    let s = 60.0;
    let f = a.frame(s, Plane::Normal).unwrap();
    let mut pts = Vec::new();
    for w in [-0.026, -0.024, 0.0, 0.024, 0.026] {
        pts.push(f.to_world(1.0, 2.0) + f.normal * w);
    }
    pts.push(f.to_world(49.0, 0.0));
    pts.push(f.to_world(0.0, 51.0));
    let got: Vec<u64> = slab_points(&a, s, Plane::Normal, 0.05, 50.0, &pts).unwrap().iter().map(|p| p.index).collect();
    assert_eq!(got, vec![1, 2, 3, 5]);
    assert!(slab_points(&a, 101.0, Plane::Normal, 0.05, 50.0, &pts).is_err());
    assert!(slab_points(&a, 50.0, Plane::Normal, 0.0, 50.0, &pts).unwrap_err().to_string().contains("thickness"));
}

fn curved() -> Alignment {
    let r = 300.0;
    let piles = (0..=10)
        .map(|i| {
            let s = i as Real * 10.0;
            Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.02 * s) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

fn ring_distance(lines: &[Polyline2], q: &Point2) -> Real {
    lines.iter().map(|l| l.distance(q)).fold(Real::INFINITY, Real::min)
}

#[test]
fn section_through_unit_boundary_matches_model_cut() {
    let a = curved();
    let p = Profile::Arch(ArchParams::PAPER);
    let table = ProfileTable::constant(p.clone());
    let tol = 1e-3;
    let model = sweep(&a, &table, &SweepOptions { unit_length: 5.0, chord_tolerance: tol }).unwrap();
    let f = a.frame(25.0, Plane::Normal).unwrap();
    let cut = cut_model(&model, &f, 50.0, 10.0);
    assert_eq!(cut.len(), 2, "intrados and extrados rings: {:?}", cut.iter().map(|c| c.points.len()).collect::<Vec<_>>());
    assert!(cut.iter().all(|c| c.closed));
    // Every cut vertex lies on a design contour (it is a ring vertex).
    let (intr, extr) = (p.intrados(), p.extrados());
    for c in &cut {
        for q in &c.points {
            let d = intr.signed_distance(q).abs().min(extr.signed_distance(q).abs());
            assert!(d < 1e-9, "cut vertex {q:?} is {d} m off the design");
        }
    }
    // Every design contour point is within the chord tolerance of the cut.
    for q in intr.points(tol / 4.0).iter().chain(extr.points(tol / 4.0).iter()) {
        let d = ring_distance(&cut, q);
        assert!(d <= tol + 1e-9, "design point {q:?} is {d} m from the BIM cut");
    }
}

#[test]
fn section_between_unit_boundaries_is_the_lofted_chord_of_the_rings() {
    // Each unit lofts straight edges between its end rings, so on a curve of
    // radius R a section at angle β from the unit's middle cuts every edge at
    // horizontal distance ρ cos(Δθ/2) / cos β from the centre of curvature,
    // ρ = R − u the ring vertex's distance (u positive left, towards the
    // centre), Δθ = S/R: the design shifted towards the centre by up to the
    // sagitta S²/8R (≈ 1 cm here). The vertical plane also stretches v by
    // 1/cos(grade) (test above).
    let (r, g): (Real, Real) = (300.0, 0.02);
    let a = curved();
    let p = Profile::Arch(ArchParams::PAPER);
    let table = ProfileTable::constant(p.clone());
    let tol = 1e-3;
    let model = sweep(&a, &table, &SweepOptions { unit_length: 5.0, chord_tolerance: tol }).unwrap();
    let (ring_i, ring_e) = p.rings(table.arc_segments(tol));
    let s = 47.3;
    let half = 2.5 / r;
    for plane in [Plane::Normal, Plane::Vertical] {
        let f = a.frame(s, plane).unwrap();
        let cut = cut_model(&model, &f, 50.0, 10.0);
        assert_eq!(cut.len(), 2, "{plane:?}");
        let stretch = if plane == Plane::Vertical { (1.0 + g * g).sqrt() } else { 1.0 };
        for q in ring_i.iter().chain(&ring_e) {
            let sigma = s + if plane == Plane::Vertical { q.y * g } else { 0.0 };
            let beta = (sigma - 47.5) / r;
            let rho = (r - q.x) * half.cos() / beta.cos();
            let expected = Point2::new(r - rho, q.y * stretch);
            let d = ring_distance(&cut, &expected);
            assert!(d < 2e-4, "{plane:?}: ring vertex {q:?} expected at {expected:?}, {d} m from the cut");
        }
    }
}

#[test]
fn many_sections_in_one_pass_equal_single_slabs() {
    let a = curved();
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let mut pts = Vec::new();
    for i in 0..20_000 {
        let s = 0.5 + i as Real * 0.0049;
        let th = i as Real * 0.61;
        let f = a.frame(s, Plane::Normal).unwrap();
        pts.push(f.to_world(4.0 * th.cos(), 1.56 + 4.0 * th.sin().abs()));
    }
    let stations: Vec<Real> = (1..99).map(|k| k as Real).collect();
    let opts = SliceOptions { plane: Plane::Vertical, thickness: 0.05, extent: 50.0 };
    let secs = cut_scan(&a, &table, &stations, &opts, &pts).unwrap();
    for (sec, &s) in secs.iter().zip(&stations) {
        let single = slab_points(&a, s, Plane::Vertical, 0.05, 50.0, &pts).unwrap();
        assert_eq!(sec.points, single, "station {s}");
        assert!(!single.is_empty());
    }
}
