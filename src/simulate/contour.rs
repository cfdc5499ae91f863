//! Section-plane geometry of a design contour that the simulator needs beyond
//! [`Contour::signed_distance`]: the closest point together with the outward
//! unit normal there.
//!
//! Frame: section coordinates `(u, v)`, metres, `u` positive left, `v` up;
//! contours are counter-clockwise, so the outward normal of a piece whose
//! direction of travel is `e` is `(e_v, −e_u)` (away from the tunnel axis).

use crate::math::{Point2, Real, Vector2};
use crate::profile::{Contour, Seg};

/// The closest point of a contour and the outward unit normal there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foot {
    /// The closest contour point.
    pub(crate) point: Point2,
    /// Outward unit normal at it (at a vertex, the normalised sum of both
    /// pieces' normals).
    pub(crate) normal: Vector2,
    /// Signed distance of the query point: positive outside.
    pub(crate) deviation: Real,
}

/// Outward unit normal of `seg` at parameter `t`.
fn outward(seg: &Seg, t: Real) -> Vector2 {
    match *seg {
        Seg::Line { a, b } => {
            let e = (b - a).try_normalize(0.0).unwrap_or_else(Vector2::zeros);
            Vector2::new(e.y, -e.x)
        }
        Seg::Arc { start, sweep, .. } => {
            // Travel direction (−sin θ, cos θ)·sgn(sweep) → outward (cos θ, sin θ)·sgn(sweep).
            let th = start + sweep * t;
            Vector2::new(th.cos(), th.sin()) * sweep.signum()
        }
    }
}

/// The closest point of `contour` to `p`, with the outward normal there.
pub(crate) fn foot(contour: &Contour, p: &Point2) -> Foot {
    let segs = &contour.segments;
    let n = segs.len();
    let (i, t, q) = contour.closest(p);
    let normal = if t <= 0.0 {
        (outward(&segs[i], 0.0) + outward(&segs[(i + n - 1) % n], 1.0)).try_normalize(0.0)
    } else if t >= 1.0 {
        (outward(&segs[i], 1.0) + outward(&segs[(i + 1) % n], 0.0)).try_normalize(0.0)
    } else {
        Some(outward(&segs[i], t))
    }
    .unwrap_or_else(|| outward(&segs[i], t));
    let d = (p - q).norm();
    let deviation = if (p - q).dot(&normal) >= 0.0 { d } else { -d };
    Foot { point: q, normal, deviation }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ArchParams, PolylineProfile, Profile};

    #[test]
    fn foot_matches_signed_distance_and_normals_point_outward() {
        let prof = Profile::Arch(ArchParams::PAPER);
        let c = prof.intrados();
        for i in -50..=50 {
            for j in -10..=70 {
                let p = Point2::new(i as Real * 0.1 + 0.013, j as Real * 0.1 + 0.007);
                let f = foot(&c, &p);
                assert!((f.deviation - prof.deviation(&p)).abs() < 1e-12, "{p:?}");
                assert!((f.normal.norm() - 1.0).abs() < 1e-12);
            }
        }
        let (h, a) = (1.56, 4.0);
        let crown = foot(&c, &Point2::new(0.0, h + a - 0.1));
        assert!((crown.normal - Vector2::new(0.0, 1.0)).norm() < 1e-12);
        let wall = foot(&c, &Point2::new(-a + 0.2, 0.8));
        assert!((wall.normal - Vector2::new(-1.0, 0.0)).norm() < 1e-12);
        let floor = foot(&c, &Point2::new(1.0, 0.3));
        assert!((floor.normal - Vector2::new(0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn rays_from_the_arch_centre_find_crown_springings_and_road_centre() {
        let prof = Profile::Arch(ArchParams::PAPER);
        let r = prof.radial();
        let hit = |deg: Real| r.design_point(deg).unwrap();
        assert!((hit(0.0) - Point2::new(0.0, 5.56)).norm() < 1e-12);
        assert!((hit(90.0) - Point2::new(4.0, 1.56)).norm() < 1e-12);
        assert!((hit(-90.0) - Point2::new(-4.0, 1.56)).norm() < 1e-12);
        assert!((hit(180.0) - Point2::new(0.0, 0.0)).norm() < 1e-12);
        assert!(prof.deviation(&hit(45.0)).abs() < 1e-12);
        assert!((r.clear_width().unwrap() - 8.0).abs() < 1e-12);
    }

    #[test]
    fn polyline_centre_is_the_centroid_and_rays_leave_from_it() {
        // A square 4 m wide, 4 m high with a 1 m × 1 m sump under its right half:
        // area 17, centroid v = (16·2 − 1·0.5)/17; the box centre would be 1.5.
        let ring = vec![
            Point2::new(-2.0, 0.0),
            Point2::new(-1.0, 0.0),
            Point2::new(-1.0, -1.0),
            Point2::new(0.0, -1.0),
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 4.0),
            Point2::new(-2.0, 4.0),
        ];
        let prof = Profile::Polyline(PolylineProfile::new(ring, 0.3).unwrap());
        let c = prof.centre();
        let (cu, cv) = ((16.0 * 0.0 + 1.0 * -0.5) / 17.0, (16.0 * 2.0 - 0.5) / 17.0);
        assert!((c - Point2::new(cu, cv)).norm() < 1e-12, "{c:?}");
        let r = prof.radial();
        assert!((r.crown().unwrap() - Point2::new(cu, 4.0)).norm() < 1e-12);
        assert!((r.clear_width().unwrap() - 4.0).abs() < 1e-12);
        let outside = Point2::new(10.0, 2.0);
        assert!(prof.intrados().ray_exit(&outside, &Vector2::new(1.0, 0.0)).is_none());
    }
}
