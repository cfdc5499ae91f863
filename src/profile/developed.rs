//! The intrados unrolled (developed) from the left wall foot over the crown
//! to the right wall foot: arc length positions.

use super::arch::arch_position;
use super::{Contour, Profile};
use crate::math::{Point2, Real, Vector2};
use crate::{Error, Result};
use std::f64::consts::{PI};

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
    pub(super) fn along_contour(profile: &Profile) -> Result<Developed> {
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
