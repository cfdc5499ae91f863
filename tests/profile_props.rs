//! Property tests of design profiles: the closed-form deviation from the arch
//! template equals the distance along the outward normal for points moved off
//! the intrados, with the DESIGN.md sign (positive outside); the circle's is
//! the radial distance `|p − c| − R`, its lining area the annulus.

use proptest::prelude::*;
use tunnelscan::math::{Point2, Vector2};
use tunnelscan::profile::{ArchParams, CircleParams, Profile};

fn params() -> impl Strategy<Value = ArchParams> {
    (0.0f64..3.0, 3.0f64..7.0, 0.1f64..0.6, 0.3f64..1.0).prop_map(|(h, r, d, lf)| ArchParams {
        wall_height: h,
        arch_radius: r,
        lining_thickness: d,
        road_width: lf * 2.0 * (r - d),
    })
}

proptest! {
    #[test]
    fn displacement_along_the_arch_normal_is_the_deviation(p in params(), th in 0.0f64..std::f64::consts::PI, delta in -0.5f64..0.5) {
        let a = p.inner_radius();
        let n = Vector2::new(th.cos(), th.sin());
        let q = Point2::new(0.0, p.wall_height) + n * (a + delta);
        let dev = Profile::Arch(p).deviation(&q);
        prop_assume!(delta > -p.wall_height.min(a));
        // Inside, the floor may be nearer than the arch when the point is low.
        let expected = if delta >= 0.0 { delta } else { delta.max(-q.y) };
        prop_assert!((dev - expected).abs() < 1e-9, "{dev} vs {expected}");
    }

    #[test]
    fn displacement_off_a_wall_is_the_deviation(p in params(), t in 0.01f64..0.99, delta in -0.3f64..0.5, left in any::<bool>()) {
        prop_assume!(p.wall_height > 0.1);
        let a = p.inner_radius();
        let v = p.wall_height * t;
        let side = if left { 1.0 } else { -1.0 };
        let q = Point2::new(side * (a + delta), v);
        let dev = Profile::Arch(p).deviation(&q);
        let expected = if delta >= 0.0 { delta } else { delta.max(-v) };
        prop_assert!((dev - expected).abs() < 1e-9, "{dev} vs {expected}");
    }

    #[test]
    fn lining_area_is_extrados_minus_intrados(p in params()) {
        let (h, r, d) = (p.wall_height, p.arch_radius, p.lining_thickness);
        let a = r - d;
        let pi = std::f64::consts::PI;
        let exact = 2.0 * r * (h + d) + pi * r * r / 2.0 - 2.0 * a * h - pi * a * a / 2.0;
        prop_assert!((Profile::Arch(p).lining_area() - exact).abs() < 1e-9);
    }
}

fn circles() -> impl Strategy<Value = CircleParams> {
    (0.5f64..8.0, 0.05f64..0.8, -3.0f64..3.0, proptest::option::of(0.02f64..0.98)).prop_map(|(r, d, c, bed)| CircleParams {
        radius: r,
        lining_thickness: d,
        centre_height: c,
        invert: bed.map(|b| c - b * r),
    })
}

proptest! {
    /// A circle's deviation is `|p − c| − R` (the track bed is no part of the
    /// intrados), equal to its contour's signed distance, for points anywhere
    /// and for points moved along the radial normal by `delta`.
    #[test]
    fn circle_deviation_is_the_radial_distance(p in circles(), th in -3.2f64..3.2, delta in -0.45f64..2.0, x in -2.0f64..2.0, y in -2.0f64..2.0) {
        prop_assert!(p.validate().is_ok());
        let prof = Profile::Circle(p);
        let c = Point2::new(0.0, p.centre_height);
        let q = c + Vector2::new(th.sin(), th.cos()) * (p.radius + delta * p.radius.min(1.0));
        prop_assert!((prof.deviation(&q) - delta * p.radius.min(1.0)).abs() < 1e-9);
        let anywhere = c + Vector2::new(x, y) * p.radius;
        let exact = (anywhere - c).norm() - p.radius;
        prop_assert!((prof.deviation(&anywhere) - exact).abs() < 1e-9);
        prop_assert!((prof.intrados().signed_distance(&anywhere) - exact).abs() < 1e-9);
        // Rays from the centre meet the design at R in every direction.
        prop_assert!((prof.radial().radius(th.to_degrees()).unwrap() - p.radius).abs() < 1e-9);
    }

    /// The lining area is the annulus' closed form and the contours' areas differ by it.
    #[test]
    fn circle_lining_area_is_the_annulus(p in circles()) {
        let prof = Profile::Circle(p);
        let exact = std::f64::consts::PI * ((p.radius + p.lining_thickness).powi(2) - p.radius.powi(2));
        prop_assert!((prof.lining_area() - exact).abs() < 1e-9 * exact.max(1.0));
        prop_assert!((prof.extrados().area() - prof.intrados().area() - exact).abs() < 1e-9 * exact.max(1.0));
    }
}
