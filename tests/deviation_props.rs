//! Per-point deviation on a curved, graded alignment (R = 500 m, grade 2 %):
//! points placed on the design intrados, and displaced from it by known
//! amounts, return those amounts with their sign, for both cutting planes.

use proptest::prelude::*;
use std::f64::consts::PI;
use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::section::{point_deviation, Deviator, PointOutcome};

const R: Real = 500.0;
const GRADE: Real = 0.02;

fn curved_graded() -> Alignment {
    let piles = (0..=50)
        .map(|i| {
            let s = i as Real * 20.0;
            Pile { station: s, point: Point3::new(R * (s / R).sin(), R * (1.0 - (s / R).cos()), GRADE * s) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

fn table() -> ProfileTable {
    ProfileTable::constant(Profile::Arch(ArchParams::PAPER))
}

/// A point on the template's intrados displaced by `delta` along its outward
/// normal, in section coordinates: `phi ∈ [0, π]` on the arch, or a wall
/// point at height `wall_v`.
fn displaced(part: u8, phi: Real, wall_v: Real, delta: Real) -> (Real, Real) {
    let p = ArchParams::PAPER;
    let (a, h) = (p.inner_radius(), p.wall_height);
    match part {
        0 => ((a + delta) * phi.cos(), h + (a + delta) * phi.sin()),
        1 => (a + delta, wall_v),
        _ => (-(a + delta), wall_v),
    }
}

fn plane_of(k: u8) -> Plane {
    if k == 0 { Plane::Normal } else { Plane::Vertical }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn points_on_the_design_intrados_have_zero_deviation(
        s in 20.0f64..980.0, part in 0u8..3, phi in 0.0f64..PI, wall_v in 0.1f64..1.46, k in 0u8..2,
    ) {
        let a = curved_graded();
        let plane = plane_of(k);
        let (u, v) = displaced(part, phi, wall_v, 0.0);
        let p = a.frame(s, plane).unwrap().to_world(u, v);
        let r = point_deviation(&a, &table(), plane, &p, None).unwrap();
        prop_assert!(r.deviation.abs() < 1e-6, "deviation {} at s={s} ({u}, {v})", r.deviation);
        prop_assert!((r.station - s).abs() < 1e-6 && (r.lateral - u).abs() < 1e-6 && (r.vertical - v).abs() < 1e-6);
    }

    #[test]
    fn displaced_points_return_the_displacement_with_its_sign(
        s in 20.0f64..980.0, phi in 0.05f64..(PI - 0.05), wall_v in 0.2f64..1.36, part in 0u8..3,
        out in 0.0f64..0.5, inward in 0.0f64..0.09, outward in proptest::bool::ANY, k in 0u8..2,
    ) {
        let a = curved_graded();
        let plane = plane_of(k);
        let delta = if outward { out } else { -inward };
        let (u, v) = displaced(part, phi, wall_v, delta);
        let p = a.frame(s, plane).unwrap().to_world(u, v);
        let r = point_deviation(&a, &table(), plane, &p, Some(s + 3.0)).unwrap();
        prop_assert!((r.deviation - delta).abs() < 1e-6, "deviation {} vs {delta}", r.deviation);
    }
}

#[test]
fn warm_started_batch_equals_cold_point_by_point() {
    let a = curved_graded();
    let t = table();
    let dev = Deviator::new(&a, &t, Plane::Normal);
    let pts: Vec<Point3> = (0..2000)
        .map(|i| {
            let s = 30.0 + i as Real * 0.37;
            let th = i as Real * 0.7;
            a.frame(s, Plane::Normal).unwrap().to_world(4.1 * th.cos(), 1.56 + 4.1 * th.sin().abs())
        })
        .collect();
    let mut out = Vec::new();
    assert_eq!(dev.batch(&pts, &mut out), 0);
    for (p, r) in pts.iter().zip(&out) {
        let cold = point_deviation(&a, &t, Plane::Normal, p, None).unwrap();
        assert!((r.station - cold.station).abs() < 1e-7 && (r.deviation - cold.deviation).abs() < 1e-7);
    }
}

#[test]
fn points_beyond_the_ends_or_too_far_are_flagged_not_errors() {
    let a = curved_graded();
    let t = table();
    let dev = Deviator::new(&a, &t, Plane::Normal).with_max_distance(20.0).unwrap();
    let before = a.frame(0.0, Plane::Normal).unwrap();
    let p = before.origin - before.tangent * 5.0;
    assert_eq!(dev.classify(&p, None), PointOutcome::OutsideRange);
    let far = a.frame(500.0, Plane::Normal).unwrap().to_world(30.0, 0.0);
    assert!(matches!(dev.classify(&far, Some(500.0)), PointOutcome::TooFar { distance, .. } if (distance - 30.0).abs() < 1e-6));
    let nan = Point3::new(Real::NAN, 0.0, 0.0);
    assert_eq!(dev.classify(&nan, Some(10.0)), PointOutcome::OutsideRange);
    let mut out = Vec::new();
    assert_eq!(dev.batch(&[p, far, nan], &mut out), 3);
    assert!(out.iter().all(|r| !r.is_located() && r.deviation.is_nan()));
    assert!(Deviator::new(&a, &t, Plane::Normal).with_max_distance(Real::NAN).is_err());
}
