//! Design cross-sections in section coordinates `(u, v)` (metres; origin at the
//! road-surface centre, `u` positive left, `v` up): the straight-wall arch
//! template of the paper's Fig. 8, user-drawn polyline profiles, and profiles
//! whose parameters vary along the tunnel.
//!
//! A profile is two closed, counter-clockwise contours made of line and arc
//! [`Seg`]ments: the **intrados** (inner lining surface) and the **extrados**
//! (outer surface); the lining is the region between them. The signed distance
//! of a point from the intrados is positive outside it (overbreak, outward
//! displacement) and negative inside (DESIGN.md).
//!
//! The template (DESIGN.md, our reading of Fig. 8) with `a = r − d`: intrados =
//! floor `v = 0` for `|u| ≤ a`, walls `u = ±a` for `0 ≤ v ≤ h`, semicircular arch
//! centred `(0, h)` of radius `a`; extrados = invert underside `v = −d`, walls
//! `u = ±r` for `−d ≤ v ≤ h`, arch of radius `r`. The extrados is exactly the
//! intrados offset outward by `d`, which gives the two rings a vertex-by-vertex
//! correspondence for lofting.
//!
//! # Angles around the profile, the centre, crown and springline
//! One convention for every angle around a profile (DESIGN.md "Monitoring
//! conventions"), owned here: measured at the profile's **centre**
//! ([`Profile::centre`]) from the **crown direction** (`+v`, straight up), in
//! degrees, **positive to the left** (`+u`), within `(−180°, 180°]`: 0° is the
//! crown, +90° the left springline, −90° the right one, ±180° the floor.
//! Direction `φ` is the unit vector `(sin φ, cos φ)`.
//!
//! The centre is the template's arch centre `(0, h)` (so the springline is the
//! springing line `v = h` and the arch's polar angle is the angle around the
//! profile) and, for a drawn profile, the area **centroid** of its intrados:
//! unlike the bounding-box centre it depends on the whole contour rather than
//! on its two extreme vertices in each axis (a sump or niche drawn in the
//! floor moves the box centre by half its depth, the centroid by its share of
//! the area), and it lies inside every convex profile.
//!
//! [`Radial`] answers the queries about the design along rays from the centre
//! (the ray–contour intersection [`Contour::ray_exit`]): the design radius at
//! an angle, the design crown (the ray at 0°) and the design clear width (the
//! springline chord, the rays at ±90°), and the same two figures measured on
//! points. [`Developed`] unrolls the intrados from the left wall foot over the
//! crown to the right wall foot (arc length, [`Contour::arc_position`]).

use crate::math::{Point2, Real, Vector2};
use crate::{Error, Result};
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
    fn push_points(&self, n: usize, out: &mut Vec<Point2>) {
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

/// The straight-wall arch template's parameters (paper Fig. 8), metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ArchParams {
    /// Side-wall height `h` above the road surface.
    pub wall_height: Real,
    /// Outer arch radius `r` (extrados).
    pub arch_radius: Real,
    /// Road width `l`.
    pub road_width: Real,
    /// Lining thickness `d`.
    pub lining_thickness: Real,
}

/// A named control ("adaptive") point of a profile (paper Fig. 2).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AdaptivePoint {
    /// Name, e.g. `intrados crown`.
    pub name: String,
    /// Which part of the unit model it shapes: `upper` (arch) or `lower` (walls, invert, road).
    pub part: &'static str,
    /// Lateral coordinate.
    pub u: Real,
    /// Vertical coordinate.
    pub v: Real,
}

impl ArchParams {
    /// The paper's example (§4.3): `h = 1.56`, `r = 4.2`, `d = 0.2`, and a road
    /// width of 7.0 m (the paper leaves `l` unspecified).
    pub const PAPER: ArchParams = ArchParams { wall_height: 1.56, arch_radius: 4.2, road_width: 7.0, lining_thickness: 0.2 };

    /// The paper's "restrictive condition validation": all finite, `h ≥ 0`,
    /// `0 < d < r`, `0 < l ≤ 2(r − d)`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first parameter that breaks a rule.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::profile::ArchParams;
    /// assert!(ArchParams::PAPER.validate().is_ok());
    /// let bad = ArchParams { lining_thickness: 5.0, ..ArchParams::PAPER };
    /// assert!(bad.validate().unwrap_err().to_string().contains("lining_thickness"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        let ArchParams { wall_height: h, arch_radius: r, road_width: l, lining_thickness: d } = *self;
        for (name, v) in [("wall_height", h), ("arch_radius", r), ("road_width", l), ("lining_thickness", d)] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be a finite number of metres"));
            }
        }
        if h < 0.0 {
            return Err(Error::invalid("wall_height", h, "must be ≥ 0"));
        }
        if r <= 0.0 {
            return Err(Error::invalid("arch_radius", r, "must be > 0"));
        }
        if d <= 0.0 || d >= r {
            return Err(Error::invalid("lining_thickness", d, format!("must satisfy 0 < d < arch_radius = {r}")));
        }
        if l <= 0.0 || l > 2.0 * (r - d) {
            return Err(Error::invalid(
                "road_width",
                l,
                format!("must satisfy 0 < l ≤ 2(arch_radius − lining_thickness) = {}", 2.0 * (r - d)),
            ));
        }
        Ok(())
    }

    /// Inner (intrados) arch radius `a = r − d`.
    pub fn inner_radius(&self) -> Real {
        self.arch_radius - self.lining_thickness
    }

    /// The contour at radius `rad` and floor level `floor` (intrados: `a`, 0;
    /// extrados: `r`, `−d`), counter-clockwise from the bottom of the `+u` wall.
    fn contour(&self, rad: Real, floor: Real) -> Contour {
        let h = self.wall_height;
        let p = Point2::new;
        Contour {
            segments: vec![
                Seg::Line { a: p(rad, floor), b: p(rad, h) },
                Seg::Arc { center: p(0.0, h), radius: rad, start: 0.0, sweep: PI },
                Seg::Line { a: p(-rad, h), b: p(-rad, floor) },
                Seg::Line { a: p(-rad, floor), b: p(rad, floor) },
            ],
        }
    }

    /// The intrados contour.
    pub fn intrados(&self) -> Contour {
        self.contour(self.inner_radius(), 0.0)
    }

    /// The extrados contour.
    pub fn extrados(&self) -> Contour {
        self.contour(self.arch_radius, -self.lining_thickness)
    }

    /// Exact lining area: `2r(h + d) + πr²/2 − (2ah + πa²/2)`.
    pub fn lining_area(&self) -> Real {
        self.extrados().area() - self.intrados().area()
    }

    /// The adaptive points of one section: 6 on the arch (upper part) and 11 on
    /// the walls, invert and road (lower part), as in the paper's Fig. 2.
    pub fn adaptive_points(&self) -> Vec<AdaptivePoint> {
        let (h, r, a, d, l) = (self.wall_height, self.arch_radius, self.inner_radius(), self.lining_thickness, self.road_width);
        let pt = |name: &str, part, u, v| AdaptivePoint { name: name.to_string(), part, u, v };
        vec![
            pt("intrados springing left", "upper", a, h),
            pt("intrados crown", "upper", 0.0, h + a),
            pt("intrados springing right", "upper", -a, h),
            pt("extrados springing left", "upper", r, h),
            pt("extrados crown", "upper", 0.0, h + r),
            pt("extrados springing right", "upper", -r, h),
            pt("intrados wall foot left", "lower", a, 0.0),
            pt("intrados wall top left", "lower", a, h),
            pt("intrados wall top right", "lower", -a, h),
            pt("intrados wall foot right", "lower", -a, 0.0),
            pt("extrados wall foot left", "lower", r, -d),
            pt("extrados wall top left", "lower", r, h),
            pt("extrados wall top right", "lower", -r, h),
            pt("extrados wall foot right", "lower", -r, -d),
            pt("road edge left", "lower", l / 2.0, 0.0),
            pt("road centre", "lower", 0.0, 0.0),
            pt("road edge right", "lower", -l / 2.0, 0.0),
        ]
    }

    /// Linear interpolation `self + (other − self)·t` of every parameter.
    pub fn lerp(&self, other: &ArchParams, t: Real) -> ArchParams {
        let f = |x: Real, y: Real| x + (y - x) * t;
        ArchParams {
            wall_height: f(self.wall_height, other.wall_height),
            arch_radius: f(self.arch_radius, other.arch_radius),
            road_width: f(self.road_width, other.road_width),
            lining_thickness: f(self.lining_thickness, other.lining_thickness),
        }
    }
}

/// A circular lining (a shield tunnel's segment rings, DESIGN.md "Shield
/// tunnels"), metres, in section coordinates: intrados radius `R`, segment
/// thickness `d`, centre `(0, centre_height)`, and an optional flat track bed
/// at `v = invert`.
///
/// The lining is the full annulus `R ≤ |p − c| ≤ R + d`; the track bed is
/// fill laid inside it, drawn but no part of the intrados contour (the
/// deviation is the distance from the circle everywhere, in closed form
/// `|p − c| − R`). Points of the bed zone ([`CircleParams::in_track_bed`])
/// are left out of lining statistics and ring fits.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CircleParams {
    /// Intrados radius `R` (the design diameter is `D = 2R`).
    pub radius: Real,
    /// Lining (segment) thickness `d`; the extrados radius is `R + d`.
    pub lining_thickness: Real,
    /// Height `v` of the circle's centre above the alignment (0: the design
    /// alignment is the tunnel axis, as usual for a shield tunnel).
    pub centre_height: Real,
    /// Height `v` of a flat track bed inside the circle, if any: strictly
    /// between the invert of the circle (`centre_height − R`) and its centre.
    pub invert: Option<Real>,
}

/// Height above the track bed, metres, within which a point of a circle
/// profile belongs to the bed zone ([`CircleParams::in_track_bed`]): the bed
/// surface, rails, sleepers and the walkway edges standing on it.
pub const TRACK_BED_MARGIN: Real = 0.25;

impl CircleParams {
    /// All finite, `R > 0`, `d > 0`, and a track bed strictly inside the lower
    /// half of the circle: `centre_height − R < invert < centre_height`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first parameter that breaks a rule.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::profile::CircleParams;
    /// let c = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: Some(-2.0) };
    /// assert!(c.validate().is_ok());
    /// let bad = CircleParams { radius: 0.0, ..c };
    /// assert!(bad.validate().unwrap_err().to_string().contains("radius"));
    /// ```
    pub fn validate(&self) -> Result<()> {
        let CircleParams { radius: r, lining_thickness: d, centre_height: c, invert } = *self;
        for (name, v) in [("radius", Some(r)), ("lining_thickness", Some(d)), ("centre_height", Some(c)), ("invert", invert)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(Error::invalid(name, v, "must be a finite number of metres"));
            }
        }
        if r <= 0.0 {
            return Err(Error::invalid("radius", r, "must be > 0"));
        }
        if d <= 0.0 {
            return Err(Error::invalid("lining_thickness", d, "must be > 0"));
        }
        if let Some(i) = invert.filter(|&i| !(c - r < i && i < c)) {
            return Err(Error::invalid(
                "invert",
                i,
                format!("the track bed must lie strictly inside the lower half of the circle: {} < invert < centre_height = {c}", c - r),
            ));
        }
        Ok(())
    }

    /// The centre `(0, centre_height)`.
    pub fn centre(&self) -> Point2 {
        Point2::new(0.0, self.centre_height)
    }

    /// Extrados radius `R + d`.
    pub fn outer_radius(&self) -> Real {
        self.radius + self.lining_thickness
    }

    /// The circle of radius `rad` about the centre as one counter-clockwise
    /// arc from its lowest point, up the `+u` side first.
    fn contour(&self, rad: Real) -> Contour {
        Contour { segments: vec![Seg::Arc { center: self.centre(), radius: rad, start: -PI / 2.0, sweep: TAU }] }
    }

    /// The intrados contour (the circle of radius `R`; the track bed is not
    /// part of it).
    pub fn intrados(&self) -> Contour {
        self.contour(self.radius)
    }

    /// The extrados contour (radius `R + d`).
    pub fn extrados(&self) -> Contour {
        self.contour(self.outer_radius())
    }

    /// Exact lining area `π((R + d)² − R²)`.
    pub fn lining_area(&self) -> Real {
        PI * (self.outer_radius().powi(2) - self.radius.powi(2))
    }

    /// Exact signed distance from the intrados, `|p − c| − R` (positive outside).
    pub fn signed_distance(&self, p: &Point2) -> Real {
        let (du, dv) = (p.x, p.y - self.centre_height);
        (du * du + dv * dv).sqrt() - self.radius
    }

    /// The ends of the track bed, where the line `v = invert` meets the
    /// intrados: left (`+u`) then right; `None` without a bed.
    pub fn track_bed(&self) -> Option<(Point2, Point2)> {
        let i = self.invert?;
        let dv = i - self.centre_height;
        let w = (self.radius * self.radius - dv * dv).max(0.0).sqrt();
        Some((Point2::new(w, i), Point2::new(-w, i)))
    }

    /// Whether `p` lies in the track bed zone: below `invert + margin` (the bed
    /// surface and what stands on it, [`TRACK_BED_MARGIN`] by default), at any
    /// `u`. Always false without a bed. Lining statistics and ring fits leave
    /// these points out.
    pub fn in_track_bed(&self, p: &Point2, margin: Real) -> bool {
        self.invert.is_some_and(|i| p.y < i + margin)
    }

    /// The adaptive points: the centre, the intrados and extrados crown and
    /// springlines (upper part), their lowest points and, with a bed, its
    /// ends and centre (lower part).
    pub fn adaptive_points(&self) -> Vec<AdaptivePoint> {
        let (c, r, o) = (self.centre_height, self.radius, self.outer_radius());
        let pt = |name: &str, part, u, v| AdaptivePoint { name: name.to_string(), part, u, v };
        let mut out = vec![
            pt("centre", "upper", 0.0, c),
            pt("intrados crown", "upper", 0.0, c + r),
            pt("intrados springline left", "upper", r, c),
            pt("intrados springline right", "upper", -r, c),
            pt("extrados crown", "upper", 0.0, c + o),
            pt("extrados springline left", "upper", o, c),
            pt("extrados springline right", "upper", -o, c),
            pt("intrados invert", "lower", 0.0, c - r),
            pt("extrados invert", "lower", 0.0, c - o),
        ];
        if let (Some(i), Some((left, right))) = (self.invert, self.track_bed()) {
            out.extend([
                pt("track bed left", "lower", left.x, i),
                pt("track bed centre", "lower", 0.0, i),
                pt("track bed right", "lower", right.x, i),
            ]);
        }
        out
    }

    /// Linear interpolation `self + (other − self)·t` of every parameter (the
    /// track bed only when both have one; else `self`'s). Valid circles give
    /// valid circles: each rule is linear in the parameters.
    pub fn lerp(&self, other: &CircleParams, t: Real) -> CircleParams {
        let f = |x: Real, y: Real| x + (y - x) * t;
        CircleParams {
            radius: f(self.radius, other.radius),
            lining_thickness: f(self.lining_thickness, other.lining_thickness),
            centre_height: f(self.centre_height, other.centre_height),
            invert: match (self.invert, other.invert) {
                (Some(a), Some(b)) => Some(f(a, b)),
                _ => self.invert,
            },
        }
    }
}

/// A user-drawn profile: an intrados polygon and an extrados with one vertex
/// per intrados vertex (the intrados offset outward by the lining thickness).
#[derive(Debug, Clone, PartialEq)]
pub struct PolylineProfile {
    intrados: Vec<Point2>,
    extrados: Vec<Point2>,
    thickness: Real,
}

impl PolylineProfile {
    /// Builds a profile from intrados vertices (`u v`, any orientation; a closed
    /// ring, the last vertex joining the first) and a lining thickness; the
    /// extrados is the mitred outward offset by `thickness`.
    ///
    /// # Errors
    /// Fewer than 3 distinct vertices, non-finite values, zero area, a
    /// non-positive thickness, or an offset that folds over itself (thickness
    /// too large for the contour's tightest bend).
    pub fn new(vertices: Vec<Point2>, thickness: Real) -> Result<Self> {
        if !(thickness.is_finite() && thickness > 0.0) {
            return Err(Error::invalid("lining_thickness", thickness, "must be > 0"));
        }
        let mut ring: Vec<Point2> = Vec::with_capacity(vertices.len());
        for (i, p) in vertices.into_iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(Error::invalid(format!("profile vertex {}", i + 1), format!("({}, {})", p.x, p.y), "must be finite"));
            }
            if ring.last().map_or(true, |q| (p - q).norm() > 1e-9) {
                ring.push(p);
            }
        }
        while ring.len() > 1 && (ring[0] - ring[ring.len() - 1]).norm() <= 1e-9 {
            ring.pop();
        }
        if ring.len() < 3 {
            return Err(Error::invalid("profile", format!("{} distinct vertices", ring.len()), "needs at least 3"));
        }
        let area = Contour::polygon(&ring).area();
        if area.abs() < 1e-9 {
            return Err(Error::invalid("profile", "zero area", "the vertices must enclose the tunnel's clear section"));
        }
        if !is_simple_polygon(&ring) {
            return Err(Error::invalid("profile", format!("{} vertices", ring.len()), "the intrados polyline crosses itself"));
        }
        if area < 0.0 {
            ring.reverse();
        }
        let n = ring.len();
        let mut extrados = Vec::with_capacity(n);
        for i in 0..n {
            let prev = ring[(i + n - 1) % n];
            let next = ring[(i + 1) % n];
            let e0 = (ring[i] - prev).normalize();
            let e1 = (next - ring[i]).normalize();
            let n0 = Vector2::new(e0.y, -e0.x);
            let n1 = Vector2::new(e1.y, -e1.x);
            let bis = n0 + n1;
            let cos_half = (bis.norm() / 2.0).max(0.25);
            let dir = bis.try_normalize(1e-12).unwrap_or(n0);
            extrados.push(ring[i] + dir * (thickness / cos_half));
        }
        let outer = Contour::polygon(&extrados);
        if (outer.area() - area.abs()) <= 0.0 || !is_simple_polygon(&extrados) {
            return Err(Error::invalid(
                "lining_thickness",
                thickness,
                "the outward offset of the drawn intrados folds over itself; use a smaller thickness or a smoother profile",
            ));
        }
        Ok(PolylineProfile { intrados: ring, extrados, thickness })
    }

    /// Intrados vertices, counter-clockwise.
    pub fn intrados_vertices(&self) -> &[Point2] {
        &self.intrados
    }

    /// Extrados vertices, one per intrados vertex.
    pub fn extrados_vertices(&self) -> &[Point2] {
        &self.extrados
    }

    /// Lining thickness used for the offset.
    pub fn thickness(&self) -> Real {
        self.thickness
    }
}

/// True if the closed polygon `ring` (the last vertex joining the first) is
/// simple: no two edges share a point other than the common vertex of
/// adjacent edges. A proper crossing, a vertex on another edge, a vertex
/// visited twice and an edge doubling back over the one before it (collinear
/// overlap) all make it non-simple; repeated consecutive vertices
/// (zero-length edges) are read as one. Fewer than 3 distinct vertices is not
/// a polygon (false).
///
/// O(n log n): the Shamos–Hoey sweep (M. I. Shamos and D. Hoey, *Geometric
/// intersection problems*, 17th FOCS (1976); de Berg et al., *Computational
/// Geometry*, 3rd ed., §2.1), which decides whether any two of n segments
/// intersect by testing only segments that become neighbours in the
/// sweep-line order: the leftmost intersection is between two neighbours
/// before the sweep passes it. Endpoints are swept in lexicographic `(u, v)`
/// order (a vertical edge is read as turned infinitesimally), removals before
/// insertions at the same point; with distinct vertices (checked first, by
/// sorting) two edges sharing an endpoint are adjacent, whose only allowed
/// common point is that vertex (their overlap is checked first, in O(n)).
/// The order of two edges in the sweep is the side of the one inserted later's
/// left endpoint from the other's line, which does not change while they are
/// both in it unless they cross. Orientations are f64 cross products, exact
/// for coordinates on a common grid; an edge touching another within rounding
/// may read as touching (not simple).
pub fn is_simple_polygon(ring: &[Point2]) -> bool {
    let mut v: Vec<Point2> = Vec::with_capacity(ring.len());
    for &p in ring {
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    let n = v.len();
    if n < 3 || !vertices_distinct(&v) {
        return false;
    }
    // Adjacent edges overlap where the second doubles back along the first.
    let doubles_back = (0..n).any(|i| {
        let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        orient(a, b, c) == 0.0 && (b - a).dot(&(c - b)) < 0.0
    });
    if doubles_back {
        return false;
    }
    let edges: Vec<SweepEdge> = (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            if lex_less(a, b) {
                SweepEdge { l: a, r: b }
            } else {
                SweepEdge { l: b, r: a }
            }
        })
        .collect();
    let mut events: Vec<(Point2, bool, usize)> = Vec::with_capacity(2 * n);
    for (i, e) in edges.iter().enumerate() {
        events.push((e.l, true, i));
        events.push((e.r, false, i));
    }
    // Lexicographic points; at one point removals (false) before insertions.
    events.sort_by(|a, b| a.0.x.total_cmp(&b.0.x).then(a.0.y.total_cmp(&b.0.y)).then(a.1.cmp(&b.1)));
    let sweep = Sweep { edges: &edges, n, touched: std::cell::Cell::new(false) };
    // The keys' `Cell` is the touch flag, not part of their order.
    #[allow(clippy::mutable_key_type)]
    let mut status = std::collections::BTreeSet::new();
    let neighbours = |status: &std::collections::BTreeSet<SweepKey>, key: SweepKey| {
        use std::ops::Bound::{Excluded, Unbounded};
        (status.range(..key).next_back().map(|k| k.edge), status.range((Excluded(key), Unbounded)).next().map(|k| k.edge))
    };
    for (_, insert, i) in events {
        let key = SweepKey { edge: i, sweep: &sweep };
        if insert {
            status.insert(key);
            let (below, above) = neighbours(&status, key);
            if sweep.touched.get() || [below, above].into_iter().flatten().any(|j| sweep.meet(i, j)) {
                return false;
            }
        } else {
            let (below, above) = neighbours(&status, key);
            // An edge not found again: the order broke, i.e. edges crossed
            // within rounding.
            if !status.remove(&key) || sweep.touched.get() {
                return false;
            }
            if let (Some(a), Some(b)) = (below, above) {
                if sweep.meet(a, b) {
                    return false;
                }
            }
        }
    }
    true
}

/// `(b − a) × (c − a)`: positive when `c` is left of `a → b`.
fn orient(a: Point2, b: Point2, c: Point2) -> Real {
    (b - a).perp(&(c - a))
}

fn lex_less(a: Point2, b: Point2) -> bool {
    a.x < b.x || (a.x == b.x && a.y < b.y)
}

/// No vertex twice (by sorting, O(n log n)).
fn vertices_distinct(v: &[Point2]) -> bool {
    let mut sorted: Vec<(Real, Real)> = v.iter().map(|p| (p.x, p.y)).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    sorted.windows(2).all(|w| w[0] != w[1])
}

/// An edge with its endpoints in sweep order (`l` lexicographically first).
struct SweepEdge {
    l: Point2,
    r: Point2,
}

/// The edges of the sweep of [`is_simple_polygon`] and whether two of them
/// were found touching while ordering them.
struct Sweep<'a> {
    edges: &'a [SweepEdge],
    n: usize,
    touched: std::cell::Cell<bool>,
}

impl Sweep<'_> {
    /// Whether edges `i` and `j` (not adjacent) share a point: closed
    /// segments by orientations, collinear overlaps included.
    fn meet(&self, i: usize, j: usize) -> bool {
        if (i + 1) % self.n == j || (j + 1) % self.n == i {
            return false;
        }
        let (a, b) = (&self.edges[i], &self.edges[j]);
        let (o1, o2) = (orient(a.l, a.r, b.l), orient(a.l, a.r, b.r));
        let (o3, o4) = (orient(b.l, b.r, a.l), orient(b.l, b.r, a.r));
        if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
            return true;
        }
        let within = |e: &SweepEdge, p: Point2| !lex_less(p, e.l) && !lex_less(e.r, p);
        (o1 == 0.0 && within(a, b.l)) || (o2 == 0.0 && within(a, b.r)) || (o3 == 0.0 && within(b, a.l)) || (o4 == 0.0 && within(b, a.r))
    }

    /// The sweep order of edges `i` and `j` (below = Less), from the side of
    /// the later-starting edge's left endpoint; a tie that is no shared start
    /// vertex is a touch (recorded, and ordered by index to stay total).
    fn order(&self, i: usize, j: usize) -> std::cmp::Ordering {
        use std::cmp::Ordering;
        if i == j {
            return Ordering::Equal;
        }
        let (a, b) = (&self.edges[i], &self.edges[j]);
        // `later` is above `earlier` when `side` > 0.
        let (earlier, later, flip) = if lex_less(b.l, a.l) || b.l == a.l { (b, a, false) } else { (a, b, true) };
        let mut side = orient(earlier.l, earlier.r, later.l);
        if side == 0.0 && later.l == earlier.l {
            side = orient(earlier.l, earlier.r, later.r);
        }
        if side == 0.0 {
            self.touched.set(true);
            return i.cmp(&j);
        }
        let above = if side > 0.0 { Ordering::Greater } else { Ordering::Less };
        if flip {
            above.reverse()
        } else {
            above
        }
    }
}

/// An edge in the sweep status, ordered by [`Sweep::order`].
#[derive(Clone, Copy)]
struct SweepKey<'a> {
    edge: usize,
    sweep: &'a Sweep<'a>,
}

impl PartialEq for SweepKey<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.edge == other.edge
    }
}

impl Eq for SweepKey<'_> {}

impl PartialOrd for SweepKey<'_> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for SweepKey<'_> {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.sweep.order(self.edge, other.edge)
    }
}

/// A design cross-section.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// The straight-wall arch template.
    Arch(ArchParams),
    /// A user-drawn polygon.
    Polyline(PolylineProfile),
    /// A circular (shield tunnel) lining.
    Circle(CircleParams),
}

impl Profile {
    /// The intrados contour.
    pub fn intrados(&self) -> Contour {
        match self {
            Profile::Arch(p) => p.intrados(),
            Profile::Polyline(p) => Contour::polygon(&p.intrados),
            Profile::Circle(c) => c.intrados(),
        }
    }

    /// The extrados contour.
    pub fn extrados(&self) -> Contour {
        match self {
            Profile::Arch(p) => p.extrados(),
            Profile::Polyline(p) => Contour::polygon(&p.extrados),
            Profile::Circle(c) => c.extrados(),
        }
    }

    /// Signed distance from the intrados: positive outside, negative inside.
    pub fn deviation(&self, p: &Point2) -> Real {
        match self {
            Profile::Arch(a) => arch_signed_distance(a, p),
            Profile::Polyline(_) => self.intrados().signed_distance(p),
            Profile::Circle(c) => c.signed_distance(p),
        }
    }

    /// Lining cross-section area (extrados area − intrados area; closed form
    /// for a circle).
    pub fn lining_area(&self) -> Real {
        match self {
            Profile::Circle(c) => c.lining_area(),
            _ => self.extrados().area() - self.intrados().area(),
        }
    }

    /// The height `v` the tunnel's floor is at, where a scanner or a gauge
    /// stands: the road level 0 of the template and of drawn profiles, a
    /// circle's track bed, or the circle's lowest point without one.
    pub fn floor_level(&self) -> Real {
        match self {
            Profile::Circle(c) => c.invert.unwrap_or(c.centre_height - c.radius),
            _ => 0.0,
        }
    }

    /// The ends of a circle profile's track bed on the intrados, left (`+u`)
    /// then right ([`CircleParams::track_bed`]); `None` for every other
    /// profile and a circle without a bed.
    pub fn track_bed(&self) -> Option<(Point2, Point2)> {
        match self {
            Profile::Circle(c) => c.track_bed(),
            _ => None,
        }
    }

    /// Whether `p` lies in a circle profile's track bed zone
    /// ([`CircleParams::in_track_bed`] with [`TRACK_BED_MARGIN`]); false for
    /// every other profile.
    pub fn in_track_bed(&self, p: &Point2) -> bool {
        match self {
            Profile::Circle(c) => c.in_track_bed(p, TRACK_BED_MARGIN),
            _ => false,
        }
    }

    /// The control points: the template's or the circle's adaptive points, or
    /// a polyline's vertices.
    pub fn adaptive_points(&self) -> Vec<AdaptivePoint> {
        match self {
            Profile::Arch(p) => p.adaptive_points(),
            Profile::Polyline(p) => p
                .intrados
                .iter()
                .enumerate()
                .map(|(i, q)| AdaptivePoint { name: format!("vertex {}", i + 1), part: "intrados", u: q.x, v: q.y })
                .collect(),
            Profile::Circle(c) => c.adaptive_points(),
        }
    }

    /// Corresponding intrados and extrados rings for lofting: same length,
    /// vertex `k` of one facing vertex `k` of the other, counter-clockwise.
    /// `arc_segments` chords are used on the template's arch and around the
    /// circle.
    pub fn rings(&self, arc_segments: usize) -> (Vec<Point2>, Vec<Point2>) {
        match self {
            Profile::Arch(p) => {
                let ring = |c: Contour| {
                    let mut out = Vec::with_capacity(arc_segments + 3);
                    for s in &c.segments {
                        let n = if matches!(s, Seg::Arc { .. }) { arc_segments.max(1) } else { 1 };
                        s.push_points(n, &mut out);
                    }
                    out
                };
                (ring(p.intrados()), ring(p.extrados()))
            }
            Profile::Polyline(p) => (p.intrados.clone(), p.extrados.clone()),
            Profile::Circle(c) => {
                let n = arc_segments.max(1);
                let ring = |c: Contour| {
                    let mut out = Vec::with_capacity(n);
                    for s in &c.segments {
                        s.push_points(n, &mut out);
                    }
                    out
                };
                (ring(c.intrados()), ring(c.extrados()))
            }
        }
    }
}

impl Profile {
    /// The centre angles around the profile are measured at (module doc): the
    /// template's arch centre `(0, h)`, a drawn intrados' area centroid, a
    /// circle's centre `(0, centre_height)`.
    pub fn centre(&self) -> Point2 {
        match self {
            Profile::Arch(a) => Point2::new(0.0, a.wall_height),
            Profile::Polyline(_) => self.intrados().centroid(),
            Profile::Circle(c) => c.centre(),
        }
    }

    /// The design intrados prepared for queries along rays from the centre.
    pub fn radial(&self) -> Radial {
        Radial { centre: self.centre(), intrados: self.intrados() }
    }
}

/// The angle of direction `d` around the profile (module doc): degrees from
/// the crown direction `+v`, positive towards `+u`, in `(−180, 180]`.
pub fn direction_angle_deg(d: &Vector2) -> Real {
    d.x.atan2(d.y).to_degrees()
}

/// The unit vector of the angle `deg` around the profile (module doc):
/// `(sin φ, cos φ)`.
pub fn angle_direction(deg: Real) -> Vector2 {
    // Exact on the axes: the rays to the crown, the springings and the floor.
    const AXES: [(Real, Real); 4] = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0)];
    let turn = deg.rem_euclid(360.0);
    if turn % 90.0 == 0.0 {
        let (s, c) = AXES[(turn / 90.0) as usize % 4];
        return Vector2::new(s, c);
    }
    let (s, c) = deg.to_radians().sin_cos();
    Vector2::new(s, c)
}

/// A profile's intrados seen from its centre (module doc): angles of points,
/// the design radius along a ray, the design crown and clear width, and the
/// measured crown height and springline chord of lining points.
#[derive(Debug, Clone)]
pub struct Radial {
    centre: Point2,
    intrados: Contour,
}

impl Radial {
    /// The centre, `(u, v)`.
    pub fn centre(&self) -> Point2 {
        self.centre
    }

    /// The angle of `p` around the profile, degrees in `(−180, 180]` (module doc).
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::math::Point2;
    /// use tunnelscan::profile::{ArchParams, Profile};
    /// let r = Profile::Arch(ArchParams::PAPER).radial();
    /// assert_eq!(r.angle_deg(&Point2::new(0.0, 5.56)), 0.0);
    /// assert_eq!(r.angle_deg(&Point2::new(4.0, 1.56)), 90.0);
    /// assert_eq!(r.angle_deg(&Point2::new(-4.0, 1.56)), -90.0);
    /// ```
    pub fn angle_deg(&self, p: &Point2) -> Real {
        direction_angle_deg(&(p - self.centre))
    }

    /// The design intrados point on the ray at `deg` from the centre (its
    /// first crossing), or `None` if the ray misses.
    pub fn design_point(&self, deg: Real) -> Option<Point2> {
        self.intrados.ray_exit(&self.centre, &angle_direction(deg))
    }

    /// Distance from the centre to the design intrados along the ray at `deg`.
    pub fn radius(&self, deg: Real) -> Option<Real> {
        self.design_point(deg).map(|q| (q - self.centre).norm())
    }

    /// The design crown: the intrados point straight above the centre.
    pub fn crown(&self) -> Option<Point2> {
        self.design_point(0.0)
    }

    /// The design clear width at springline height: the chord between the
    /// intrados points level with the centre, left (+90°) and right (−90°).
    pub fn clear_width(&self) -> Option<Real> {
        Some(self.radius(90.0)? + self.radius(-90.0)?)
    }

    /// The measured springline chord of lining points `pts`: the median `u` of
    /// the points within `strip` of the springline height (`|v − c_v| ≤
    /// strip`) left of the centre minus that of those right of it; `None` if a
    /// side has none.
    pub fn measured_chord(&self, pts: impl Iterator<Item = Point2>, strip: Real) -> Option<Real> {
        let (mut left, mut right) = self.springline_walls(pts, strip);
        Some(median(&mut left)? - median(&mut right)?)
    }

    /// The `u` of the points of `pts` within `strip` of the springline height,
    /// left of the centre and right of it ([`Radial::measured_chord`]).
    pub fn springline_walls(&self, pts: impl Iterator<Item = Point2>, strip: Real) -> (Vec<Real>, Vec<Real>) {
        let c = self.centre;
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for p in pts.filter(|p| (p.y - c.y).abs() <= strip) {
            if p.x > c.x {
                left.push(p.x);
            } else if p.x < c.x {
                right.push(p.x);
            }
        }
        (left, right)
    }

    /// The measured crown height of lining points `pts`: the median `v` of the
    /// points above the centre within `strip` of the crown's `u`; `None`
    /// without any.
    pub fn measured_crown(&self, pts: impl Iterator<Item = Point2>, strip: Real) -> Option<Real> {
        median(&mut self.crown_strip(pts, strip))
    }

    /// The `v` of the points of `pts` above the centre within `strip` of the
    /// crown's `u` ([`Radial::measured_crown`]).
    pub fn crown_strip(&self, pts: impl Iterator<Item = Point2>, strip: Real) -> Vec<Real> {
        let c = self.centre;
        pts.filter(|p| (p.x - c.x).abs() <= strip && p.y > c.y).map(|p| p.y).collect()
    }
}

/// The median of `v` (reordered in place; the mean of the middle two for an
/// even count), `None` when empty.
pub fn median(v: &mut [Real]) -> Option<Real> {
    if v.is_empty() {
        return None;
    }
    // Selection, not a sort (O(n)): the upper middle, then for an even count
    // the largest of the values below it.
    let n = v.len();
    let (below, &mut upper, _) = v.select_nth_unstable_by(n / 2, Real::total_cmp);
    let lower = below.iter().copied().max_by(Real::total_cmp);
    Some(match lower {
        Some(lower) if n % 2 == 0 => 0.5 * (lower + upper),
        _ => upper,
    })
}

/// The intrados unrolled (developed) from the left wall foot over the crown to
/// the right wall foot (DESIGN.md "Unrolled map"): a point's position is the
/// arc length of its foot on the intrados from the left wall foot, metres.
///
/// The wall feet are where the intrados meets the road level `v = 0`
/// (the section frame's origin height) left and right of the centre: the
/// template's `(±a, 0)`. Points whose foot lies on the floor between the
/// right and the left foot have no position.
///
/// A circle's feet are the ends of its track bed (`v = invert`): the
/// development runs from the left end over the crown to the right end, and
/// points whose foot is on the circle below the bed have none. Without a bed
/// it runs around the whole circle, from its lowest point (±180°) up the
/// left (`+u`) side first, over the crown and back down to the lowest point,
/// and every point has a position. In closed form, with `θ` the angle of a
/// point around the profile (radians) and `θ_e` that of the left bed end (π
/// without a bed), the position is `R (θ_e − θ)` for `|θ| ≤ θ_e`, of a
/// development `2 R θ_e` long.
#[derive(Debug, Clone, PartialEq)]
pub struct Developed {
    how: Development,
    length: Real,
}

/// How [`Developed::position`] finds a point's foot.
#[derive(Debug, Clone, PartialEq)]
enum Development {
    /// The template in closed form (inner radius `a`, wall height `h`).
    Arch { a: Real, h: Real },
    /// A circle in closed form: centre height `c`, radius `r`, angle `end` of
    /// the left foot around the profile (radians; π without a track bed).
    Circle { c: Real, r: Real, end: Real },
    /// Any intrados: the closest point of its contour.
    Contour {
        intrados: Contour,
        /// The intrados' [`Contour::arc_starts`].
        starts: Vec<Real>,
        /// The left wall foot's arc position along the contour.
        start: Real,
    },
}

impl Developed {
    /// The development of `profile`'s intrados.
    ///
    /// # Errors
    /// [`Error::Degenerate`] if the intrados does not meet the road level on
    /// both sides of the centre.
    pub fn new(profile: &Profile) -> Result<Developed> {
        match profile {
            Profile::Arch(p) => {
                let (a, h) = (p.inner_radius(), p.wall_height);
                Ok(Developed { how: Development::Arch { a, h }, length: 2.0 * h + PI * a })
            }
            Profile::Circle(p) => {
                let (c, r) = (p.centre_height, p.radius);
                let end = p.track_bed().map_or(PI, |(left, _)| left.x.atan2(left.y - c));
                Ok(Developed { how: Development::Circle { c, r, end }, length: 2.0 * r * end })
            }
            Profile::Polyline(_) => Developed::along_contour(profile),
        }
    }

    /// The development by the closest point of `profile`'s intrados contour
    /// (any profile; [`Developed::new`] takes it for the drawn ones). The feet
    /// are where the intrados meets the road level (a circle's track bed),
    /// both the intrados' lowest point below the centre for a circle without
    /// a bed (the development is then the whole contour).
    fn along_contour(profile: &Profile) -> Result<Developed> {
        let intrados = profile.intrados();
        let c = profile.centre();
        let level = match profile {
            Profile::Circle(p) => p.invert,
            _ => Some(0.0),
        };
        let foot = |side: Real| match level {
            Some(level) => intrados.ray_exit(&Point2::new(c.x, level), &Vector2::new(side, 0.0)).ok_or_else(|| {
                Error::Degenerate(format!(
                    "the intrados does not meet the road level v = {level} {} of its centre u = {}",
                    if side > 0.0 { "left" } else { "right" },
                    c.x
                ))
            }),
            None => intrados.ray_exit(&c, &Vector2::new(0.0, -1.0)).ok_or_else(|| Error::Degenerate("the intrados has no point below its centre".into())),
        };
        let (left, right) = (foot(1.0)?, foot(-1.0)?);
        let starts = intrados.arc_starts();
        let total = starts[starts.len() - 1];
        let start = intrados.arc_position_along(&left, &starts);
        let length = if level.is_none() { total } else { (intrados.arc_position_along(&right, &starts) - start).rem_euclid(total) };
        Ok(Developed { how: Development::Contour { intrados, starts, start }, length })
    }

    /// Arc length from the left wall foot over the crown to the right wall
    /// foot, metres.
    pub fn length(&self) -> Real {
        self.length
    }

    /// The arc position of `p`'s foot from the left wall foot, metres in
    /// `[0, length]`, or `None` if the foot is on the floor.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::math::Point2;
    /// use tunnelscan::profile::{ArchParams, Developed, Profile};
    /// let d = Developed::new(&Profile::Arch(ArchParams::PAPER)).unwrap();
    /// let half = 1.56 + std::f64::consts::PI * 4.0 / 2.0; // wall + quarter arch
    /// assert!((d.position(&Point2::new(0.0, 5.6)).unwrap() - half).abs() < 1e-12);
    /// assert!((d.length() - 2.0 * half).abs() < 1e-12);
    /// assert!(d.position(&Point2::new(1.0, 0.1)).is_none());
    /// ```
    pub fn position(&self, p: &Point2) -> Option<Real> {
        match &self.how {
            Development::Arch { a, h } => arch_position(*a, *h, p),
            Development::Circle { c, r, end } => {
                let theta = p.x.atan2(p.y - c);
                (theta.abs() <= *end).then(|| (r * (end - theta)).clamp(0.0, self.length))
            }
            Development::Contour { intrados, starts, start } => {
                let total = starts[starts.len() - 1];
                // The difference lies in (−total, total): one add replaces rem_euclid.
                let x = intrados.arc_position_along(p, starts) - start;
                let x = if x < 0.0 { x + total } else { x };
                if x <= self.length + 1e-9 {
                    Some(x.min(self.length))
                } else if total - x <= 1e-9 {
                    Some(0.0)
                } else {
                    None
                }
            }
        }
    }
}

/// The template's [`Developed::position`] in closed form: the piece holding
/// `q`'s closest intrados point (the regions of [`arch_signed_distance`];
/// on a tie a wall or the arch wins over the floor, as the contour's order
/// gives), then the arc length to it from the left foot `(a, 0)`: up the
/// `+u` wall (`v`), over the arch (`h + aφ`, `φ` the angle from `+u` about
/// `(0, h)`), down the `−u` wall (`2h + πa − v`).
fn arch_position(a: Real, h: Real, q: &Point2) -> Option<Real> {
    let (u, v) = (q.x, q.y);
    let wall = |v: Real| if u >= 0.0 { v.clamp(0.0, h) } else { 2.0 * h + PI * a - v.clamp(0.0, h) };
    if v >= h {
        let (du, dv) = (u, v - h);
        let rho = (du * du + dv * dv).sqrt();
        // Inside the half-disc, the floor is nearer only below `a − ρ`.
        if rho < a && v < a - rho {
            return None;
        }
        Some(h + a * dv.atan2(du))
    } else if u.abs() <= a {
        // Inside the rectangle (or below the floor under it): the wall when
        // no farther than the floor.
        if (v >= 0.0 && a - u.abs() <= v) || u.abs() == a {
            Some(wall(v))
        } else {
            None
        }
    } else {
        // Beside the walls: the wall's point at that height, or its foot.
        Some(wall(v))
    }
}

/// Exact signed distance from the template's intrados, in closed form. The
/// clear section is the rectangle `|u| ≤ a, 0 ≤ v ≤ h` united with the half-disc
/// of radius `a` about `(0, h)`; with `ρ = |(u, v − h)|`:
/// - above the springing line (`v ≥ h`) the nearest boundary is the arch
///   (`ρ − a`) or, inside, possibly the floor (`v`): `−min(a − ρ, v)`;
/// - below it, inside the rectangle, the nearer of wall (`a − |u|`) and floor
///   (`v`) — the arch's nearest point there is a springing point, never nearer
///   than the wall; outside, the distance to the rectangle.
fn arch_signed_distance(p: &ArchParams, q: &Point2) -> Real {
    let a = p.inner_radius();
    let h = p.wall_height;
    let (u, v) = (q.x.abs(), q.y);
    // Plain sqrt rather than `hypot`: section coordinates are metres, far from
    // overflow, and this runs once per scan point.
    if v >= h {
        let rho = (u * u + (v - h) * (v - h)).sqrt();
        if rho >= a { rho - a } else { -(a - rho).min(v) }
    } else if u <= a && v >= 0.0 {
        -(a - u).min(v)
    } else {
        let (du, dv) = ((u - a).max(0.0), (-v).max(0.0));
        (du * du + dv * dv).sqrt()
    }
}

/// Profiles keyed by station, interpolated linearly between keys (paper: variable
/// cross-section modelling). Before the first key and after the last, the
/// nearest key's profile holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileTable {
    keys: Vec<(Real, Profile)>,
}

impl ProfileTable {
    /// A constant profile.
    pub fn constant(profile: Profile) -> Self {
        ProfileTable { keys: vec![(Real::NEG_INFINITY, profile)] }
    }

    /// Profiles at stations. Interpolation needs the same kind at adjacent keys;
    /// polyline profiles do not interpolate (each holds from its station on).
    /// Adjacent circles interpolate every parameter, so both or neither must
    /// have a track bed.
    ///
    /// # Errors
    /// No keys, a non-finite or non-increasing station, adjacent circles of
    /// which only one has a track bed.
    pub fn keyed(keys: Vec<(Real, Profile)>) -> Result<Self> {
        if keys.is_empty() {
            return Err(Error::invalid("profile", "no sections", "at least one profile is needed"));
        }
        for (i, (s, _)) in keys.iter().enumerate() {
            if !s.is_finite() {
                return Err(Error::invalid(format!("at[{}].station", i + 1), s, "must be finite"));
            }
            if i > 0 && *s <= keys[i - 1].0 {
                return Err(Error::invalid(format!("at[{}].station", i + 1), s, "stations must be strictly increasing"));
            }
            if let (Some((_, Profile::Circle(a))), (_, Profile::Circle(b))) = (i.checked_sub(1).and_then(|j| keys.get(j)), &keys[i]) {
                if a.invert.is_some() != b.invert.is_some() {
                    return Err(Error::invalid(
                        format!("at[{}].invert", i + 1),
                        b.invert.map_or("none".to_string(), |v| v.to_string()),
                        "adjacent circle profiles must both have a track bed or both have none",
                    ));
                }
            }
        }
        Ok(ProfileTable { keys })
    }

    /// The profile at station `s`.
    pub fn at(&self, s: Real) -> Profile {
        let i = self.keys.partition_point(|(k, _)| *k <= s);
        if i == 0 {
            return self.keys[0].1.clone();
        }
        if i == self.keys.len() {
            return self.keys[i - 1].1.clone();
        }
        let ((s0, p0), (s1, p1)) = (&self.keys[i - 1], &self.keys[i]);
        match (p0, p1) {
            (Profile::Arch(a), Profile::Arch(b)) => Profile::Arch(a.lerp(b, (s - s0) / (s1 - s0))),
            (Profile::Circle(a), Profile::Circle(b)) => Profile::Circle(a.lerp(b, (s - s0) / (s1 - s0))),
            _ => p0.clone(),
        }
    }

    /// Every keyed profile (for sizing the tessellation).
    pub fn profiles(&self) -> impl Iterator<Item = &Profile> {
        self.keys.iter().map(|(_, p)| p)
    }

    /// Arc chords that keep the chord error within `tolerance` on every keyed
    /// profile's largest arc.
    pub fn arc_segments(&self, tolerance: Real) -> usize {
        self.profiles()
            .map(|p| match p {
                Profile::Arch(a) => arc_segments(a.arch_radius, PI, tolerance),
                Profile::Polyline(_) => 1,
                Profile::Circle(c) => arc_segments(c.outer_radius(), TAU, tolerance),
            })
            .max()
            .unwrap_or(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXACT_LINING_AREA: Real = 4.880_105_975_943_628;

    #[test]
    fn paper_template_lining_area_is_closed_form() {
        let p = ArchParams::PAPER;
        let (h, r, d) = (p.wall_height, p.arch_radius, p.lining_thickness);
        let a = r - d;
        let exact = 2.0 * r * (h + d) + PI * r * r / 2.0 - (2.0 * a * h + PI * a * a / 2.0);
        assert!((p.lining_area() - exact).abs() < 1e-12);
        assert!((exact - EXACT_LINING_AREA).abs() < 1e-9);
        assert!((p.intrados().area() - (2.0 * a * h + PI * a * a / 2.0)).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_parameter() {
        let cases = [
            (ArchParams { lining_thickness: 4.2, ..ArchParams::PAPER }, "lining_thickness"),
            (ArchParams { lining_thickness: 0.0, ..ArchParams::PAPER }, "lining_thickness"),
            (ArchParams { road_width: 8.01, ..ArchParams::PAPER }, "road_width"),
            (ArchParams { wall_height: -1.0, ..ArchParams::PAPER }, "wall_height"),
            (ArchParams { arch_radius: Real::NAN, ..ArchParams::PAPER }, "arch_radius"),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        assert!(ArchParams { road_width: 8.0, ..ArchParams::PAPER }.validate().is_ok());
    }

    #[test]
    fn arch_distance_matches_generic_contour_distance() {
        let p = ArchParams::PAPER;
        let c = p.intrados();
        for i in -60..=60 {
            for j in -20..=80 {
                let q = Point2::new(i as Real * 0.1, j as Real * 0.1);
                let fast = arch_signed_distance(&p, &q);
                let generic = c.signed_distance(&q);
                assert!((fast - generic).abs() < 1e-12, "at {q:?}: {fast} vs {generic}");
            }
        }
    }

    #[test]
    fn deviation_sign_and_value_on_known_points() {
        let prof = Profile::Arch(ArchParams::PAPER);
        let (h, a) = (1.56, 4.0);
        assert!((prof.deviation(&Point2::new(0.0, h + a + 0.05)) - 0.05).abs() < 1e-12);
        assert!((prof.deviation(&Point2::new(0.0, h + a - 0.03)) + 0.03).abs() < 1e-12);
        assert!((prof.deviation(&Point2::new(a + 0.1, 1.0)) - 0.1).abs() < 1e-12);
        assert!((prof.deviation(&Point2::new(-a + 0.2, 1.0)) + 0.2).abs() < 1e-12);
        assert!(prof.deviation(&Point2::new(1.0, 0.0)).abs() < 1e-12);
        let th: Real = 0.7;
        let on_arch = Point2::new(a * th.cos(), h + a * th.sin());
        assert!(prof.deviation(&on_arch).abs() < 1e-12);
    }

    #[test]
    fn rings_correspond_and_offset_by_thickness() {
        let p = ArchParams::PAPER;
        let (i, e) = Profile::Arch(p).rings(72);
        assert_eq!(i.len(), e.len());
        assert_eq!(i.len(), 72 + 3);
        for (a, b) in i.iter().zip(&e) {
            let d = (b - a).norm();
            assert!(d >= 0.2 - 1e-12 && d <= 0.2 * 2f64.sqrt() + 1e-12);
        }
        let n = arc_segments(4.2, PI, 1e-3);
        let pts = p.extrados().points(1e-3);
        let max_sag = 4.2 * (1.0 - (PI / n as Real / 2.0).cos());
        assert!(max_sag <= 1e-3 && pts.len() == n + 3);
    }

    #[test]
    fn polyline_profile_is_oriented_and_offset() {
        let square = vec![Point2::new(-2.0, 0.0), Point2::new(-2.0, 4.0), Point2::new(2.0, 4.0), Point2::new(2.0, 0.0)];
        let p = PolylineProfile::new(square, 0.3).unwrap();
        let prof = Profile::Polyline(p);
        assert!((prof.intrados().area() - 16.0).abs() < 1e-12);
        assert!((prof.extrados().area() - 4.6 * 4.6).abs() < 1e-9);
        assert!((prof.deviation(&Point2::new(0.0, 4.5)) - 0.5).abs() < 1e-12);
        assert!((prof.deviation(&Point2::new(0.0, 1.0)) + 1.0).abs() < 1e-12);
        let e = PolylineProfile::new(vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0)], 0.1).unwrap_err();
        assert!(e.to_string().contains("at least 3"));
    }

    #[test]
    fn table_interpolates_between_keys_and_clamps_outside() {
        let a = ArchParams::PAPER;
        let b = ArchParams { wall_height: 2.56, ..a };
        let t = ProfileTable::keyed(vec![(100.0, Profile::Arch(a)), (200.0, Profile::Arch(b))]).unwrap();
        let Profile::Arch(mid) = t.at(150.0) else { panic!() };
        assert!((mid.wall_height - 2.06).abs() < 1e-12);
        assert_eq!(t.at(0.0), Profile::Arch(a));
        assert_eq!(t.at(500.0), Profile::Arch(b));
        assert!(ProfileTable::keyed(vec![(1.0, Profile::Arch(a)), (1.0, Profile::Arch(b))]).is_err());
    }

    #[test]
    fn angles_count_from_the_crown_positive_left() {
        let r = Profile::Arch(ArchParams::PAPER).radial();
        let (h, a) = (1.56, 4.0);
        for deg in [-179.0, -135.0, -90.0, -30.0, 0.0, 30.0, 90.0, 135.0, 180.0] {
            let d = angle_direction(deg);
            let q = Point2::new(0.0, h) + d * 2.0;
            assert!((r.angle_deg(&q) - deg).abs() < 1e-12, "{deg}");
            assert!((direction_angle_deg(&d) - deg).abs() < 1e-12, "{deg}");
        }
        assert_eq!(angle_direction(90.0), Vector2::new(1.0, 0.0));
        assert_eq!(angle_direction(-180.0), Vector2::new(0.0, -1.0));
        // On the arch the design radius is a; on the wall 10° below the
        // springing (angle 100°) a / sin 100°; on the floor straight down h.
        assert!((r.radius(37.0).unwrap() - a).abs() < 1e-12);
        assert!((r.radius(100.0).unwrap() - a / 100f64.to_radians().sin()).abs() < 1e-12);
        assert!((r.radius(180.0).unwrap() - h).abs() < 1e-12);
        assert_eq!(r.crown().unwrap(), Point2::new(0.0, h + a));
        assert!((r.clear_width().unwrap() - 2.0 * a).abs() < 1e-12);
    }

    proptest::proptest! {
        /// The template's closed-form development is the contour's: the same
        /// piece (floor or not) and arc position, for points anywhere in and
        /// around templates of any proportions.
        #[test]
        fn the_template_development_equals_the_contours(
            h in 0.0..4.0f64, a in 0.5..8.0f64, x in -1.5..1.5f64, y in -0.3..1.5f64,
        ) {
            let p = Profile::Arch(ArchParams { wall_height: h, arch_radius: a + 0.3, road_width: 1.5 * a, lining_thickness: 0.3 });
            let (fast, slow) = (Developed::new(&p).unwrap(), Developed::along_contour(&p).unwrap());
            proptest::prop_assert!((fast.length() - slow.length()).abs() < 1e-9);
            let q = Point2::new(x * a * 1.2, y * (h + a));
            match (fast.position(&q), slow.position(&q)) {
                (Some(f), Some(s)) => proptest::prop_assert!((f - s).abs() < 1e-9, "{q:?}: {f} vs {s}"),
                (f, s) => proptest::prop_assert_eq!(f.is_some(), s.is_some(), "{:?}: {:?} vs {:?}", q, f, s),
            }
        }
    }

    #[test]
    fn arc_positions_run_from_the_left_wall_foot_over_the_crown() {
        let p = Profile::Arch(ArchParams::PAPER);
        let (h, a) = (1.56, 4.0);
        let d = Developed::new(&p).unwrap();
        assert!((d.length() - (2.0 * h + PI * a)).abs() < 1e-12);
        // Left wall 1 m up (a point 5 cm outside it), the arch at 30° from
        // the crown on the left (arc h + a(π/2 − π/6)), the right wall foot.
        assert!((d.position(&Point2::new(a + 0.05, 1.0)).unwrap() - 1.0).abs() < 1e-12);
        let q = Point2::new(a * (PI / 6.0).sin(), h + a * (PI / 6.0).cos());
        assert!((d.position(&q).unwrap() - (h + a * (PI / 2.0 - PI / 6.0))).abs() < 1e-12);
        assert!((d.position(&Point2::new(-a, 0.0)).unwrap() - d.length()).abs() < 1e-12);
        assert!(d.position(&Point2::new(0.0, -0.1)).is_none());
        // The contour's own arc position is its length fraction, on any piece.
        let c = p.intrados();
        assert!((c.arc_position(&Point2::new(0.0, -0.1)) - (2.0 * h + PI * a + a)).abs() < 1e-12);
        // A drawn profile standing above the road has no wall feet.
        let high = vec![Point2::new(-2.0, 1.0), Point2::new(2.0, 1.0), Point2::new(2.0, 4.0), Point2::new(-2.0, 4.0)];
        let e = Developed::new(&Profile::Polyline(PolylineProfile::new(high, 0.3).unwrap())).unwrap_err();
        assert!(e.to_string().contains("road level"), "{e}");
    }

    #[test]
    fn foot_matches_signed_distance_and_normals_point_outward() {
        let prof = Profile::Arch(ArchParams::PAPER);
        let c = prof.intrados();
        for i in -50..=50 {
            for j in -10..=70 {
                let p = Point2::new(i as Real * 0.1 + 0.013, j as Real * 0.1 + 0.007);
                let f = c.foot(&p);
                assert!((f.deviation - prof.deviation(&p)).abs() < 1e-12, "{p:?}");
                assert!((f.normal.norm() - 1.0).abs() < 1e-12);
            }
        }
        let (h, a) = (1.56, 4.0);
        let crown = c.foot(&Point2::new(0.0, h + a - 0.1));
        assert!((crown.normal - Vector2::new(0.0, 1.0)).norm() < 1e-12);
        let wall = c.foot(&Point2::new(-a + 0.2, 0.8));
        assert!((wall.normal - Vector2::new(-1.0, 0.0)).norm() < 1e-12);
        let floor = c.foot(&Point2::new(1.0, 0.3));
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

    const METRO: CircleParams = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.4, invert: Some(-1.6) };

    #[test]
    fn circle_validation_names_the_parameter() {
        let cases = [
            (CircleParams { radius: 0.0, ..METRO }, "radius"),
            (CircleParams { radius: Real::NAN, ..METRO }, "radius"),
            (CircleParams { lining_thickness: 0.0, ..METRO }, "lining_thickness"),
            (CircleParams { centre_height: Real::INFINITY, ..METRO }, "centre_height"),
            (CircleParams { invert: Some(0.4), ..METRO }, "invert"),
            (CircleParams { invert: Some(-2.35), ..METRO }, "invert"),
            (CircleParams { invert: Some(Real::NAN), ..METRO }, "invert"),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        assert!(METRO.validate().is_ok());
        assert!(CircleParams { invert: None, ..METRO }.validate().is_ok());
        assert!(CircleParams { invert: Some(-2.3499), ..METRO }.validate().is_ok());
    }

    #[test]
    fn circle_deviation_area_and_rays_are_closed_form() {
        let (r, d, c) = (2.75, 0.3, 0.4);
        let prof = Profile::Circle(METRO);
        let contour = prof.intrados();
        for i in -40..=40 {
            for j in -40..=40 {
                let q = Point2::new(i as Real * 0.1 + 0.003, j as Real * 0.1 + 0.007);
                let exact = (q.x * q.x + (q.y - c) * (q.y - c)).sqrt() - r;
                assert!((prof.deviation(&q) - exact).abs() < 1e-12, "{q:?}");
                assert!((contour.signed_distance(&q) - exact).abs() < 1e-12, "{q:?}");
            }
        }
        // The bed is not part of the intrados: a point on it is R − (c − invert) inside.
        assert!((prof.deviation(&Point2::new(0.0, -1.6)) + (r - 2.0)).abs() < 1e-12);
        assert!((prof.lining_area() - PI * ((r + d) * (r + d) - r * r)).abs() < 1e-12);
        assert!((prof.extrados().area() - prof.intrados().area() - prof.lining_area()).abs() < 1e-9);
        assert!((contour.length() - TAU * r).abs() < 1e-12);
        let radial = prof.radial();
        assert_eq!(radial.centre(), Point2::new(0.0, c));
        for deg in [0.0, 33.0, 90.0, -90.0, 135.0, 180.0, -179.0] {
            assert!((radial.radius(deg).unwrap() - r).abs() < 1e-12, "{deg}");
        }
        assert!((radial.crown().unwrap() - Point2::new(0.0, c + r)).norm() < 1e-12);
        assert!((radial.clear_width().unwrap() - 2.0 * r).abs() < 1e-12);
        assert!((radial.angle_deg(&Point2::new(r, c)) - 90.0).abs() < 1e-12);
        // The rings correspond: one vertex per chord, `d` apart radially.
        let (i, e) = prof.rings(64);
        assert_eq!((i.len(), e.len()), (64, 64));
        assert!(i.iter().zip(&e).all(|(a, b)| ((b - a).norm() - d).abs() < 1e-12));
    }

    #[test]
    fn track_bed_ends_zone_and_adaptive_points() {
        let (r, c, inv): (Real, Real, Real) = (2.75, 0.4, -1.6);
        let w = (r * r - (inv - c) * (inv - c)).sqrt();
        let (left, right) = METRO.track_bed().unwrap();
        assert!((left - Point2::new(w, inv)).norm() < 1e-12 && (right - Point2::new(-w, inv)).norm() < 1e-12);
        let prof = Profile::Circle(METRO);
        assert!(prof.in_track_bed(&Point2::new(0.5, inv + TRACK_BED_MARGIN - 0.01)));
        assert!(!prof.in_track_bed(&Point2::new(0.5, inv + TRACK_BED_MARGIN + 0.01)));
        assert!(!Profile::Circle(CircleParams { invert: None, ..METRO }).in_track_bed(&Point2::new(0.0, -2.7)));
        assert!(!Profile::Arch(ArchParams::PAPER).in_track_bed(&Point2::new(0.0, 0.0)));
        let names: Vec<String> = prof.adaptive_points().into_iter().map(|a| a.name).collect();
        assert!(names.contains(&"track bed left".to_string()) && names.contains(&"intrados crown".to_string()), "{names:?}");
        for ap in prof.adaptive_points() {
            let q = Point2::new(ap.u, ap.v);
            if ap.name.starts_with("intrados") || ap.name == "track bed left" || ap.name == "track bed right" {
                assert!(prof.deviation(&q).abs() < 1e-12, "{}", ap.name);
            }
        }
    }

    #[test]
    fn circle_development_runs_from_the_bed_over_the_crown() {
        let (r, c, inv): (Real, Real, Real) = (2.75, 0.4, -1.6);
        let end = PI - ((c - inv) / r).acos();
        let d = Developed::new(&Profile::Circle(METRO)).unwrap();
        assert!((d.length() - 2.0 * r * end).abs() < 1e-12);
        // The left springline is R(θ_e − π/2) from the left bed end, the crown R θ_e.
        assert!((d.position(&Point2::new(r + 0.1, c)).unwrap() - r * (end - PI / 2.0)).abs() < 1e-12);
        assert!((d.position(&Point2::new(0.0, c + r - 0.2)).unwrap() - r * end).abs() < 1e-12);
        assert!(d.position(&Point2::new(0.3, inv)).is_none());
        // Without a bed, the whole circle from its lowest point, up the left side first.
        let full = Developed::new(&Profile::Circle(CircleParams { invert: None, ..METRO })).unwrap();
        assert!((full.length() - TAU * r).abs() < 1e-12);
        assert!((full.position(&Point2::new(1e-9, c - r)).unwrap()).abs() < 1e-6);
        assert!((full.position(&Point2::new(r, c)).unwrap() - PI * r / 2.0).abs() < 1e-12);
        assert!((full.position(&Point2::new(-r, c)).unwrap() - 1.5 * PI * r).abs() < 1e-12);
    }

    proptest::proptest! {
        /// The circle's closed-form development is the contour's, with a
        /// track bed at any height and without one.
        #[test]
        fn the_circle_development_equals_the_contours(
            r in 0.5..8.0f64, c in -2.0..2.0f64, bed in 0.02..0.98f64, has_bed: bool, x in -1.5..1.5f64, y in -1.5..1.5f64,
        ) {
            let p = Profile::Circle(CircleParams { radius: r, lining_thickness: 0.3, centre_height: c, invert: has_bed.then_some(c - bed * r) });
            let (fast, slow) = (Developed::new(&p).unwrap(), Developed::along_contour(&p).unwrap());
            proptest::prop_assert!((fast.length() - slow.length()).abs() < 1e-9);
            let q = Point2::new(x * r, c + y * r);
            // The lowest point is both ends of a bed-less development.
            proptest::prop_assume!(has_bed || x.abs() > 1e-6 || y > 0.0);
            match (fast.position(&q), slow.position(&q)) {
                (Some(f), Some(s)) => proptest::prop_assert!((f - s).abs() < 1e-9, "{q:?}: {f} vs {s}"),
                (f, s) => proptest::prop_assert_eq!(f.is_some(), s.is_some(), "{:?}: {:?} vs {:?}", q, f, s),
            }
        }
    }

    #[test]
    fn circle_tables_interpolate_and_refuse_a_bed_on_one_side_only() {
        let b = CircleParams { radius: 3.0, lining_thickness: 0.4, centre_height: 0.0, invert: Some(-2.0) };
        let t = ProfileTable::keyed(vec![(0.0, Profile::Circle(METRO)), (100.0, Profile::Circle(b))]).unwrap();
        let Profile::Circle(mid) = t.at(25.0) else { panic!() };
        assert!((mid.radius - 2.8125).abs() < 1e-12 && (mid.lining_thickness - 0.325).abs() < 1e-12);
        assert!((mid.centre_height - 0.3).abs() < 1e-12 && (mid.invert.unwrap() + 1.7).abs() < 1e-12);
        assert!(mid.validate().is_ok());
        assert_eq!(t.arc_segments(1e-3), arc_segments(3.4, TAU, 1e-3));
        let e = ProfileTable::keyed(vec![(0.0, Profile::Circle(METRO)), (100.0, Profile::Circle(CircleParams { invert: None, ..b }))]).unwrap_err();
        assert!(e.to_string().contains("at[2].invert"), "{e}");
    }
}
