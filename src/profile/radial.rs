//! The design seen from the profile's centre along rays (module doc of
//! [`super`]): radius at an angle, crown, clear width; and the median.

use super::{angle_direction, direction_angle_deg, Contour};
use crate::math::{Point2, Real};

/// A profile's intrados seen from its centre (module doc): angles of points,
/// the design radius along a ray, the design crown and clear width, and the
/// measured crown height and springline chord of lining points.
#[derive(Debug, Clone)]
pub struct Radial {
    pub(super) centre: Point2,
    pub(super) intrados: Contour,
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
