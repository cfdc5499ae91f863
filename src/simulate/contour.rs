//! Section-plane geometry of a design contour that the simulator needs beyond
//! [`Contour::signed_distance`]: the closest point together with the outward
//! unit normal there, and the first crossing of a ray from inside.
//!
//! Frame: section coordinates `(u, v)`, metres, `u` positive left, `v` up;
//! contours are counter-clockwise, so the outward normal of a piece whose
//! direction of travel is `e` is `(e_v, −e_u)` (away from the tunnel axis).

use crate::math::{Point2, Real, Vector2};
use crate::profile::{Contour, Profile, Seg};
use std::f64::consts::TAU;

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
    let mut best = (Real::INFINITY, 0usize, 0.0, *p);
    for (i, s) in segs.iter().enumerate() {
        let (q, t) = s.closest(p);
        let d2 = (p - q).norm_squared();
        if d2 < best.0 {
            best = (d2, i, t, q);
        }
    }
    let (d2, i, t, q) = best;
    let normal = if t <= 0.0 {
        (outward(&segs[i], 0.0) + outward(&segs[(i + n - 1) % n], 1.0)).try_normalize(0.0)
    } else if t >= 1.0 {
        (outward(&segs[i], 1.0) + outward(&segs[(i + 1) % n], 0.0)).try_normalize(0.0)
    } else {
        Some(outward(&segs[i], t))
    }
    .unwrap_or_else(|| outward(&segs[i], t));
    let d = d2.sqrt();
    let deviation = if (p - q).dot(&normal) >= 0.0 { d } else { -d };
    Foot { point: q, normal, deviation }
}

/// The first point where the ray `origin + λ dir` (`λ > 0`) crosses `contour`.
pub(crate) fn ray_exit(contour: &Contour, origin: &Point2, dir: &Vector2) -> Option<Point2> {
    let mut best: Option<Real> = None;
    let mut keep = |l: Real| {
        if l > 1e-12 && best.map_or(true, |b| l < b) {
            best = Some(l);
        }
    };
    for seg in &contour.segments {
        match *seg {
            Seg::Line { a, b } => {
                // origin + λ dir = a + μ (b − a): Cramer's rule on the 2×2 system.
                let e = b - a;
                let den = dir.perp(&e);
                if den.abs() < 1e-15 {
                    continue;
                }
                let w = a - origin;
                let lambda = w.perp(&e) / den;
                let mu = w.perp(dir) / den;
                if (-1e-12..=1.0 + 1e-12).contains(&mu) {
                    keep(lambda);
                }
            }
            Seg::Arc { center, radius, start, sweep } => {
                // |origin + λ dir − c|² = r²: λ² |dir|² + 2λ (w·dir) + |w|² − r² = 0.
                let w = origin - center;
                let (a2, b, c) = (dir.norm_squared(), w.dot(dir), w.norm_squared() - radius * radius);
                let disc = b * b - a2 * c;
                if disc < 0.0 || a2 == 0.0 {
                    continue;
                }
                for lambda in [(-b - disc.sqrt()) / a2, (-b + disc.sqrt()) / a2] {
                    let q = w + dir * lambda;
                    let rel = ((q.y.atan2(q.x) - start) * sweep.signum()).rem_euclid(TAU);
                    if rel <= sweep.abs() + 1e-12 || rel >= TAU - 1e-12 {
                        keep(lambda);
                    }
                }
            }
        }
    }
    best.map(|l| origin + dir * l)
}

/// The profile's centre for placing features by direction: the arch centre
/// `(0, h)` of the template, the centre of the bounding box of a drawn
/// intrados.
pub(crate) fn centre(profile: &Profile) -> Point2 {
    match profile {
        Profile::Arch(a) => Point2::new(0.0, a.wall_height),
        Profile::Polyline(p) => {
            let v = p.intrados_vertices();
            let (lo, hi) = v.iter().fold((v[0], v[0]), |(lo, hi), q| (lo.inf(q), hi.sup(q)));
            Point2::from((lo.coords + hi.coords) / 2.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ArchParams, PolylineProfile};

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
        let (c, o) = (prof.intrados(), centre(&prof));
        let hit = |d: Vector2| ray_exit(&c, &o, &d).unwrap();
        assert!((hit(Vector2::new(0.0, 1.0)) - Point2::new(0.0, 5.56)).norm() < 1e-12);
        assert!((hit(Vector2::new(1.0, 0.0)) - Point2::new(4.0, 1.56)).norm() < 1e-12);
        assert!((hit(Vector2::new(-1.0, 0.0)) - Point2::new(-4.0, 1.56)).norm() < 1e-12);
        assert!((hit(Vector2::new(0.0, -1.0)) - Point2::new(0.0, 0.0)).norm() < 1e-12);
        let diag = hit(Vector2::new(1.0, 1.0));
        assert!(prof.deviation(&diag).abs() < 1e-12);
    }

    #[test]
    fn polyline_centre_and_ray() {
        let square = vec![Point2::new(-2.0, 0.0), Point2::new(2.0, 0.0), Point2::new(2.0, 4.0), Point2::new(-2.0, 4.0)];
        let prof = Profile::Polyline(PolylineProfile::new(square, 0.3).unwrap());
        let o = centre(&prof);
        assert_eq!(o, Point2::new(0.0, 2.0));
        let top = ray_exit(&prof.intrados(), &o, &Vector2::new(0.0, 1.0)).unwrap();
        assert!((top - Point2::new(0.0, 4.0)).norm() < 1e-12);
        let outside = Point2::new(10.0, 2.0);
        assert!(ray_exit(&prof.intrados(), &outside, &Vector2::new(1.0, 0.0)).is_none());
    }
}
