//! The paper's straight-wall arch template (Fig. 8): its parameters, its
//! contours, its adaptive points, and its distance and arc position in
//! closed form.

use super::{Contour, Seg};
use crate::math::{Point2, Real};
use crate::{Error, Result};
use std::f64::consts::{PI};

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

/// The template's [`Developed::position`] in closed form: the piece holding
/// `q`'s closest intrados point (the regions of [`arch_signed_distance`];
/// on a tie a wall or the arch wins over the floor, as the contour's order
/// gives), then the arc length to it from the left foot `(a, 0)`: up the
/// `+u` wall (`v`), over the arch (`h + aφ`, `φ` the angle from `+u` about
/// `(0, h)`), down the `−u` wall (`2h + πa − v`).
pub(super) fn arch_position(a: Real, h: Real, q: &Point2) -> Option<Real> {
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
pub(super) fn arch_signed_distance(p: &ArchParams, q: &Point2) -> Real {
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
