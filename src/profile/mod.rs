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


mod arch;
mod circle;
mod contour;
mod developed;
mod polyline;
mod radial;
mod table;

use arch::arch_signed_distance;
pub use arch::{AdaptivePoint, ArchParams};
pub use circle::{CircleParams, TRACK_BED_MARGIN};
pub use contour::{arc_segments, Contour, Foot, Seg, MAX_ARC_SEGMENTS};
pub use developed::Developed;
pub use polyline::{is_simple_polygon, PolylineProfile};
pub use radial::{median, Radial};
pub use table::ProfileTable;

use crate::math::{Point2, Real, Vector2};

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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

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
