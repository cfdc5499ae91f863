//! A closed contour of line and arc segments ([`Seg`]): length, closest
//! point and signed distance, arc position along it, ray exits; and how finely
//! an arc is split into chords.

use crate::math::{Point2, Real, Vector2};
use std::f64::consts::{PI, TAU};

/// One piece of a contour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seg {
    /// Straight segment from `a` to `b`.
    Line {
        /// Start.
        a: Point2,
        /// End.
        b: Point2,
    },
    /// Circular arc from angle `start` through signed `sweep` (radians,
    /// positive counter-clockwise) about `center`.
    Arc {
        /// Centre.
        center: Point2,
        /// Radius (> 0).
        radius: Real,
        /// Start angle, radians from +u.
        start: Real,
        /// Signed sweep, radians.
        sweep: Real,
    },
}

impl Seg {
    /// The point at parameter `t ∈ [0, 1]`.
    pub fn point_at(&self, t: Real) -> Point2 {
        match *self {
            Seg::Line { a, b } => a + (b - a) * t,
            Seg::Arc { center, radius, start, sweep } => {
                let th = start + sweep * t;
                center + Vector2::new(th.cos(), th.sin()) * radius
            }
        }
    }

    /// Start point.
    pub fn start_point(&self) -> Point2 {
        self.point_at(0.0)
    }

    /// End point.
    pub fn end_point(&self) -> Point2 {
        self.point_at(1.0)
    }

    /// Length.
    pub fn length(&self) -> Real {
        match *self {
            Seg::Line { a, b } => (b - a).norm(),
            Seg::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Unit tangent (direction of travel) at parameter `t`.
    pub fn tangent_at(&self, t: Real) -> Vector2 {
        match *self {
            Seg::Line { a, b } => (b - a).try_normalize(0.0).unwrap_or_else(Vector2::zeros),
            Seg::Arc { start, sweep, .. } => {
                let th = start + sweep * t;
                Vector2::new(-th.sin(), th.cos()) * sweep.signum()
            }
        }
    }

    /// Outward unit normal at parameter `t` of a piece of a counter-clockwise
    /// contour: the direction of travel `e` turned clockwise, `(e_v, −e_u)`.
    fn outward(&self, t: Real) -> Vector2 {
        match *self {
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

    /// Closest point to `p` and its parameter `t ∈ [0, 1]`.
    pub fn closest(&self, p: &Point2) -> (Point2, Real) {
        match *self {
            Seg::Line { a, b } => {
                let ab = b - a;
                let l2 = ab.norm_squared();
                let t = if l2 > 0.0 { ((p - a).dot(&ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
                (a + ab * t, t)
            }
            Seg::Arc { center, radius, start, sweep } => {
                let d = p - center;
                let th = d.y.atan2(d.x);
                // Parameter of the point's angle, unwrapped into the sweep's direction.
                let mut rel = (th - start) * sweep.signum();
                rel = rel.rem_euclid(2.0 * PI);
                let span = sweep.abs();
                if rel <= span {
                    // Within the angular range: the radial projection (no
                    // sine or cosine needed), except from the centre itself.
                    let t = rel / span;
                    let n = d.norm();
                    let q = if n > 0.0 { center + d * (radius / n) } else { self.point_at(t) };
                    (q, t)
                } else {
                    // Outside the arc's angular range: the nearer endpoint.
                    let (e0, e1) = (self.point_at(0.0), self.point_at(1.0));
                    if (p - e0).norm_squared() <= (p - e1).norm_squared() { (e0, 0.0) } else { (e1, 1.0) }
                }
            }
        }
    }

    /// Splits into `n ≥ 1` chords' worth of points (start included, end excluded).
    pub(super) fn push_points(&self, n: usize, out: &mut Vec<Point2>) {
        out.extend((0..n).map(|k| self.point_at(k as Real / n as Real)));
    }

    /// Twice the signed area contribution `∮ (u dv − v du)` of this piece
    /// (Green's theorem; exact for arcs).
    fn twice_area(&self) -> Real {
        match *self {
            Seg::Line { a, b } => a.x * b.y - b.x * a.y,
            Seg::Arc { center, radius: r, start, sweep } => {
                let (t0, t1) = (start, start + sweep);
                r * center.x * (t1.sin() - t0.sin()) - r * center.y * (t1.cos() - t0.cos()) + r * r * sweep
            }
        }
    }
}

/// The closest point of a contour to a query point ([`Contour::foot`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// The closest contour point.
    pub point: Point2,
    /// Outward unit normal there.
    pub normal: Vector2,
    /// Signed distance of the query point, positive outside.
    pub deviation: Real,
}

/// A closed contour of [`Seg`]ments, counter-clockwise, each starting where the
/// previous one ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour {
    /// The pieces, in order.
    pub segments: Vec<Seg>,
}

impl Contour {
    /// A closed polygon through `points` (the last joins the first).
    pub fn polygon(points: &[Point2]) -> Self {
        let n = points.len();
        Contour { segments: (0..n).map(|i| Seg::Line { a: points[i], b: points[(i + 1) % n] }).collect() }
    }

    /// Enclosed area (exact for arcs); positive for counter-clockwise contours.
    pub fn area(&self) -> Real {
        self.segments.iter().map(Seg::twice_area).sum::<Real>() / 2.0
    }

    /// Perimeter.
    pub fn length(&self) -> Real {
        self.segments.iter().map(Seg::length).sum()
    }

    /// The piece nearest `p`: its index, the parameter `t ∈ [0, 1]` of the
    /// closest point on it, and that point.
    pub fn closest(&self, p: &Point2) -> (usize, Real, Point2) {
        let mut best = (Real::INFINITY, 0usize, 0.0, Point2::origin());
        for (i, s) in self.segments.iter().enumerate() {
            // No point of an arc is nearer than `| |p − c| − r |`: skip the
            // arcs that cannot win (the same answer, without their angle).
            if let Seg::Arc { center, radius, .. } = *s {
                let gap = (p - center).norm() - radius;
                if gap * gap >= best.0 {
                    continue;
                }
            }
            let (q, t) = s.closest(p);
            let d2 = (p - q).norm_squared();
            if d2 < best.0 {
                best = (d2, i, t, q);
            }
        }
        (best.1, best.2, best.3)
    }

    /// Signed distance from `p`: positive outside, negative inside.
    ///
    /// The sign comes from the outward normal at the closest point; where that
    /// point is a vertex shared by two pieces, from the sum of both pieces'
    /// outward normals there (the 2D angle-weighted pseudo-normal), which is
    /// exact for any simple closed contour.
    pub fn signed_distance(&self, p: &Point2) -> Real {
        let n = self.segments.len();
        let (i, t, q) = self.closest(p);
        let outward = |seg: &Seg, t: Real| {
            let tg = seg.tangent_at(t);
            Vector2::new(tg.y, -tg.x)
        };
        let seg = &self.segments[i];
        let normal = if t <= 0.0 {
            outward(seg, 0.0) + outward(&self.segments[(i + n - 1) % n], 1.0)
        } else if t >= 1.0 {
            outward(seg, 1.0) + outward(&self.segments[(i + 1) % n], 0.0)
        } else {
            outward(seg, t)
        };
        let d = (p - q).norm();
        if (p - q).dot(&normal) >= 0.0 { d } else { -d }
    }

    /// The closest point of the contour to `p`, the outward unit normal there
    /// (at a vertex, the normalised sum of both pieces' normals) and the
    /// signed distance of `p` (positive outside).
    pub fn foot(&self, p: &Point2) -> Foot {
        let segs = &self.segments;
        let n = segs.len();
        let (i, t, q) = self.closest(p);
        let normal = if t <= 0.0 {
            (segs[i].outward(0.0) + segs[(i + n - 1) % n].outward(1.0)).try_normalize(0.0)
        } else if t >= 1.0 {
            (segs[i].outward(1.0) + segs[(i + 1) % n].outward(0.0)).try_normalize(0.0)
        } else {
            Some(segs[i].outward(t))
        }
        .unwrap_or_else(|| segs[i].outward(t));
        let d = (p - q).norm();
        let deviation = if (p - q).dot(&normal) >= 0.0 { d } else { -d };
        Foot { point: q, normal, deviation }
    }

    /// Arc length along the contour from its first point to the foot of `p`
    /// (the closest contour point), metres, in `[0, length)`.
    pub fn arc_position(&self, p: &Point2) -> Real {
        self.arc_position_along(p, &self.arc_starts())
    }

    /// The arc length from the contour's first point to the start of each
    /// piece, then the perimeter: what [`Contour::arc_position_along`] needs,
    /// computed once for many queries.
    pub fn arc_starts(&self) -> Vec<Real> {
        let mut starts = Vec::with_capacity(self.segments.len() + 1);
        let mut at = 0.0;
        starts.push(at);
        for s in &self.segments {
            at += s.length();
            starts.push(at);
        }
        starts
    }

    /// [`Contour::arc_position`] with the contour's [`Contour::arc_starts`].
    pub fn arc_position_along(&self, p: &Point2, starts: &[Real]) -> Real {
        let (i, t, _) = self.closest(p);
        // Lines and arcs are both parameterised proportionally to arc length.
        let x = starts[i] + t * (starts[i + 1] - starts[i]);
        let total = starts[self.segments.len()];
        if x >= total { x - total } else { x }
    }

    /// The first point where the ray `origin + λ dir` (`λ > 0`) crosses the
    /// contour: the exit of a ray cast from inside. Exact on lines (Cramer's
    /// rule) and arcs (the quadratic `|origin + λ dir − c|² = r²`).
    pub fn ray_exit(&self, origin: &Point2, dir: &Vector2) -> Option<Point2> {
        let mut best: Option<Real> = None;
        let mut keep = |l: Real| {
            if l > 1e-12 && best.map_or(true, |b| l < b) {
                best = Some(l);
            }
        };
        for seg in &self.segments {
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

    /// Area centroid of the polygon through [`Contour::points`] at 1 mm chord
    /// error (the vertices themselves for a polygon).
    pub fn centroid(&self) -> Point2 {
        let pts = self.points(1e-3);
        let n = pts.len();
        let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            let cross = p.x * q.y - q.x * p.y;
            a += cross;
            cx += (p.x + q.x) * cross;
            cy += (p.y + q.y) * cross;
        }
        if a.abs() < 1e-300 {
            return pts.first().copied().unwrap_or_else(Point2::origin);
        }
        Point2::new(cx / (3.0 * a), cy / (3.0 * a))
    }

    /// Points along the contour with chord error at most `tolerance` on arcs
    /// (lines contribute their start point only). Closed: the first point is
    /// not repeated.
    pub fn points(&self, tolerance: Real) -> Vec<Point2> {
        let mut out = Vec::new();
        for s in &self.segments {
            let n = match *s {
                Seg::Line { .. } => 1,
                Seg::Arc { radius, sweep, .. } => arc_segments(radius, sweep.abs(), tolerance),
            };
            s.push_points(n, &mut out);
        }
        out
    }
}

/// Chords needed on an arc of `radius` and `sweep` so that the sagitta
/// `r (1 − cos(Δθ/2))` stays within `tolerance`.
pub fn arc_segments(radius: Real, sweep: Real, tolerance: Real) -> usize {
    let tol = tolerance.clamp(1e-9, radius);
    let max_step = 2.0 * (1.0 - tol / radius).acos();
    // A radius so large that `1 − tol/r` rounds to 1 gives a zero step.
    (sweep / max_step).ceil().clamp(1.0, MAX_ARC_SEGMENTS as Real) as usize
}

/// The most chords [`arc_segments`] returns (bounds memory for absurd radii).
pub const MAX_ARC_SEGMENTS: usize = 4096;
