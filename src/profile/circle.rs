//! A circular lining (a shield tunnel's segment rings): radius, lining
//! thickness, centre height and the optional flat track bed.

use super::{AdaptivePoint, Contour, Seg};
use crate::math::{Point2, Real};
use crate::{Error, Result};
use std::f64::consts::{PI, TAU};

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
