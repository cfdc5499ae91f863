//! Property tests of design profiles: the closed-form deviation from the arch
//! template equals the distance along the outward normal for points moved off
//! the intrados, with the DESIGN.md sign (positive outside).

use proptest::prelude::*;
use tunnelscan::math::{Point2, Vector2};
use tunnelscan::profile::{ArchParams, Profile};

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
