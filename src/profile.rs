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

use crate::math::{Point2, Real, Vector2};
use crate::{Error, Result};
use std::f64::consts::PI;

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
    fn tangent_at(&self, t: Real) -> Vector2 {
        match *self {
            Seg::Line { a, b } => (b - a).try_normalize(0.0).unwrap_or_else(Vector2::zeros),
            Seg::Arc { start, sweep, .. } => {
                let th = start + sweep * t;
                Vector2::new(-th.sin(), th.cos()) * sweep.signum()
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
            Seg::Arc { center, start, sweep, .. } => {
                let d = p - center;
                let th = d.y.atan2(d.x);
                // Parameter of the point's angle, unwrapped into the sweep's direction.
                let mut rel = (th - start) * sweep.signum();
                rel = rel.rem_euclid(2.0 * PI);
                let span = sweep.abs();
                let t = if rel <= span {
                    rel / span
                } else {
                    // Outside the arc's angular range: the nearer endpoint.
                    let (e0, e1) = (self.point_at(0.0), self.point_at(1.0));
                    if (p - e0).norm_squared() <= (p - e1).norm_squared() { 0.0 } else { 1.0 }
                };
                (self.point_at(t), t)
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

    /// Signed distance from `p`: positive outside, negative inside.
    ///
    /// The sign comes from the outward normal at the closest point; where that
    /// point is a vertex shared by two pieces, from the sum of both pieces'
    /// outward normals there (the 2D angle-weighted pseudo-normal), which is
    /// exact for any simple closed contour.
    pub fn signed_distance(&self, p: &Point2) -> Real {
        let n = self.segments.len();
        let mut best = (Real::INFINITY, 0usize, 0.0, Point2::origin());
        for (i, s) in self.segments.iter().enumerate() {
            let (q, t) = s.closest(p);
            let d2 = (p - q).norm_squared();
            if d2 < best.0 {
                best = (d2, i, t, q);
            }
        }
        let (d2, i, t, q) = best;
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
        let d = d2.sqrt();
        if (p - q).dot(&normal) >= 0.0 { d } else { -d }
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
            if ring.last().is_none_or(|q| (p - q).norm() > 1e-9) {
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

/// True if no two non-adjacent edges of the closed polygon cross (O(n²); run
/// once per profile).
pub fn is_simple_polygon(ring: &[Point2]) -> bool {
    let n = ring.len();
    let cross = |o: Point2, a: Point2, b: Point2| (a - o).perp(&(b - o));
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let (c, d) = (ring[j], ring[(j + 1) % n]);
            let d1 = cross(a, b, c);
            let d2 = cross(a, b, d);
            let d3 = cross(c, d, a);
            let d4 = cross(c, d, b);
            if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                return false;
            }
        }
    }
    true
}

/// A design cross-section.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// The straight-wall arch template.
    Arch(ArchParams),
    /// A user-drawn polygon.
    Polyline(PolylineProfile),
}

impl Profile {
    /// The intrados contour.
    pub fn intrados(&self) -> Contour {
        match self {
            Profile::Arch(p) => p.intrados(),
            Profile::Polyline(p) => Contour::polygon(&p.intrados),
        }
    }

    /// The extrados contour.
    pub fn extrados(&self) -> Contour {
        match self {
            Profile::Arch(p) => p.extrados(),
            Profile::Polyline(p) => Contour::polygon(&p.extrados),
        }
    }

    /// Signed distance from the intrados: positive outside, negative inside.
    pub fn deviation(&self, p: &Point2) -> Real {
        match self {
            Profile::Arch(a) => arch_signed_distance(a, p),
            Profile::Polyline(_) => self.intrados().signed_distance(p),
        }
    }

    /// Lining cross-section area (extrados area − intrados area).
    pub fn lining_area(&self) -> Real {
        self.extrados().area() - self.intrados().area()
    }

    /// The control points: the template's adaptive points, or a polyline's
    /// vertices.
    pub fn adaptive_points(&self) -> Vec<AdaptivePoint> {
        match self {
            Profile::Arch(p) => p.adaptive_points(),
            Profile::Polyline(p) => p
                .intrados
                .iter()
                .enumerate()
                .map(|(i, q)| AdaptivePoint { name: format!("vertex {}", i + 1), part: "intrados", u: q.x, v: q.y })
                .collect(),
        }
    }

    /// Corresponding intrados and extrados rings for lofting: same length,
    /// vertex `k` of one facing vertex `k` of the other, counter-clockwise.
    /// `arc_segments` chords are used on the template's arch.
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
        }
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
    ///
    /// # Errors
    /// No keys, a non-finite or non-increasing station.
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
}
