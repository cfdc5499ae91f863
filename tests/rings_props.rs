//! Invariants of the ring fit: rotating and translating the points (with the
//! design) rotates and translates the fitted ellipse and leaves its axes,
//! ovality and residuals unchanged.

mod rings_common;

use proptest::prelude::*;
use rings_common::{Gen, Planted};
use tunnelscan::math::Point2;
use tunnelscan::rings::{fit_ring, DesignCircle, FitKind, FitOptions};

fn points(p: &Planted, seed: u64) -> Vec<Point2> {
    let mut g = Gen::new(seed);
    (0..400)
        .filter_map(|_| {
            let deg = g.range(-180.0, 180.0);
            // An occluded floor.
            (deg.abs() < 140.0).then(|| {
                let (u, v) = p.at(deg);
                Point2::new(u + 0.001 * g.normal(), v + 0.001 * g.normal())
            })
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn the_fit_moves_with_the_points(
        cu in -0.03f64..0.03, cv in -0.03f64..0.03, ov in 0.0f64..0.01, angle in -89.0f64..90.0,
        rot in -180.0f64..180.0, tu in -50.0f64..50.0, tv in -50.0f64..50.0, seed in 0u64..1000,
    ) {
        let d = 5.5;
        let p = Planted { cu, cv, major: d * (1.0 + ov / 2.0), minor: d * (1.0 - ov / 2.0), angle_deg: angle };
        let pts = points(&p, seed);
        let design = DesignCircle::new(Point2::new(0.0, 0.0), d / 2.0, None).unwrap();
        let f = fit_ring(&pts, &design, &FitOptions::default());
        prop_assert_eq!(f.kind, Some(FitKind::Ellipse));
        let (s, c) = rot.to_radians().sin_cos();
        let move_point = |q: &Point2| Point2::new(c * q.x - s * q.y + tu, s * q.x + c * q.y + tv);
        let moved: Vec<Point2> = pts.iter().map(move_point).collect();
        let design2 = DesignCircle::new(Point2::new(tu, tv), d / 2.0, None).unwrap();
        let g = fit_ring(&moved, &design2, &FitOptions::default());
        let (e, e2) = (f.shape.unwrap(), g.shape.unwrap());
        let (m, m2) = (f.measures.unwrap(), g.measures.unwrap());
        prop_assert!((move_point(&e.centre) - e2.centre).norm() < 1e-7, "{:?} vs {:?}", e, e2);
        prop_assert!((e.semi_major - e2.semi_major).abs() < 1e-7 && (e.semi_minor - e2.semi_minor).abs() < 1e-7);
        prop_assert!((m.ovality.unwrap() - m2.ovality.unwrap()).abs() < 1e-9 && (m.rms - m2.rms).abs() < 1e-9);
        prop_assert_eq!(f.points, g.points);
        // Coverage counts dense 5° sectors, fixed in the frame: invariant to a sector.
        prop_assert!((f.coverage_deg - g.coverage_deg).abs() <= 10.0, "{} vs {}", f.coverage_deg, g.coverage_deg);
        // The axis turns with the points (modulo 180°) where it is defined.
        if ov > 2e-3 {
            let turned = (e.angle.to_degrees() + rot - e2.angle.to_degrees()).rem_euclid(180.0);
            prop_assert!(turned.min(180.0 - turned) < 1e-4, "{} + {} vs {}", e.angle.to_degrees(), rot, e2.angle.to_degrees());
        }
    }
}
