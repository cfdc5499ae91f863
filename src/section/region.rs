//! The part of space a pass needs, as a union of convex pieces: the sections'
//! slabs (a box cut to the band around the section plane), or boxes holding
//! the points whose foot on the centreline lies in a station interval. A spatially indexed scan (COPC,
//! [`crate::io::las::copc`]) then reads only the octree nodes that meet the region;
//! the pass still tests every point it reads exactly, so a box only has to
//! contain what the stages keep (conservative), never to equal it.
//!
//! # Slab box
//! The slab at station `s` (module [`super`]) is the set of
//! `P = O + u·l + v·a + w·n` with `u² + v² ≤ R²` and `|w| ≤ h`, where `O = C(s)`,
//! `l`, `a`, `n` are the frame's lateral, up and normal unit vectors, `R` the
//! extent and `h` half the thickness. Along world axis `i`, the largest
//! `|P_i − O_i|` is the maximum of the linear form `u·l_i + v·a_i` over the
//! disc — `R·√(l_i² + a_i²)` by Cauchy–Schwarz — plus `h·|n_i|`: the box is
//! the slab's exact bounding box. The slab also keeps its plane, `|n·P − n·O| ≤ h`,
//! so a box meets it only if it straddles the plane: a box of centre `c` and
//! half-widths `e` does iff `|n·c − n·O| ≤ h + Σ |n_i| e_i` (the box's
//! support along `n`). On a tunnel that runs diagonally to the axes this
//! leaves out the boxes the slab's bounding box covers but its plane misses.
//!
//! # Station-interval box
//! A point located at station `s ∈ [from, to]` within distance `r` of `C(s)`
//! lies within `r` of the curve piece over `[from, to]`. The interval is cut
//! into pieces `[s_k, s_{k+1}]` of arc length `L_k`; every `C(s)` on a piece is
//! within `L_k / 2` of one of its two ends (the arc lengths to the ends add up
//! to `L_k`), so the points of the piece lie in the box of its two end points
//! grown by `r + L_k / 2`. Pieces are at most `r` long (unless that takes
//! more than [`MAX_PIECES`]), so a box reaches at most `1.5 r` beyond its
//! piece's ends.
//!
//! # Rounding
//! Every box and slab is grown by [`MARGIN`] so that rounding in the pass (the
//! routing's plane distances, a transform and its inverse, the arc length's
//! quadrature) never leaves a kept point outside.

use super::SectionCutter;
use crate::alignment::{Alignment, Frame};
use crate::math::{Point3, Real, Vector3};
use crate::registration::Transform;
use crate::{Error, Result};

/// Growth of every region box beyond its exact extent, metres (1 mm).
pub const MARGIN: Real = 1e-3;

/// Most pieces a station interval is cut into by
/// [`Region::from_station_range`].
pub const MAX_PIECES: usize = 4096;

/// An axis-aligned box `[min, max]` (world metres; empty when any
/// `min > max`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3,
    /// Upper corner.
    pub max: Point3,
}

impl Aabb {
    /// The box `[min, max]`.
    pub fn new(min: Point3, max: Point3) -> Aabb {
        Aabb { min, max }
    }

    /// The box centred at `c` with half-widths `h`.
    pub fn centred(c: Point3, h: Vector3) -> Aabb {
        Aabb { min: c - h, max: c + h }
    }

    /// The box grown by `d` on every side.
    pub fn grown(&self, d: Real) -> Aabb {
        let g = Vector3::from_element(d);
        Aabb { min: self.min - g, max: self.max + g }
    }

    /// Whether the two closed boxes share a point.
    pub fn intersects(&self, o: &Aabb) -> bool {
        (0..3).all(|i| self.min[i] <= o.max[i] && o.min[i] <= self.max[i])
    }

    /// Whether `p` is in the closed box.
    pub fn contains(&self, p: &Point3) -> bool {
        (0..3).all(|i| self.min[i] <= p[i] && p[i] <= self.max[i])
    }

    /// The bounding box of the image under `t` (`x' = s R x + t`): centre
    /// `t(c)`, half-widths `s·|R|·h` — the box of the eight moved corners.
    pub fn transformed(&self, t: &Transform) -> Aabb {
        let c = Point3::from((self.min.coords + self.max.coords) / 2.0);
        let h = (self.max - self.min) / 2.0;
        Aabb::centred(t.apply(&c), t.rotation.abs() * h * t.scale.abs())
    }

    /// The exact bounding box of a slab (module doc, "Slab box"): the disc of
    /// radius `extent` around `frame.origin` in the frame's plane, thickened
    /// by `half` along its normal.
    pub fn of_slab(frame: &Frame, half: Real, extent: Real) -> Aabb {
        let h = Vector3::from_fn(|i, _| {
            extent * frame.lateral[i].hypot(frame.up[i]) + half * frame.normal[i].abs()
        });
        Aabb::centred(frame.origin, h)
    }
}

/// The plane band `|n·P − offset| ≤ half` of a slab (module doc, "Slab box").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Unit normal `n`.
    pub normal: Vector3,
    /// `n·O` for a point `O` of the plane, metres.
    pub offset: Real,
    /// Half-width, metres.
    pub half: Real,
}

impl Band {
    /// Whether the closed box `b` meets the band: its support along `n`
    /// reaches the plane within `half`.
    pub fn meets(&self, b: &Aabb) -> bool {
        let c = (b.min.coords + b.max.coords) / 2.0;
        let e = (b.max - b.min) / 2.0;
        (self.normal.dot(&c) - self.offset).abs() <= self.half + self.normal.abs().dot(&e)
    }

    /// The image under `t` (`x' = s R x + t`): normal `R n`, offset
    /// `s·offset + (R n)·t`, half-width `s·half`.
    pub fn transformed(&self, t: &Transform) -> Band {
        let normal = t.rotation * self.normal;
        Band { normal, offset: t.scale * self.offset + normal.dot(&t.translation), half: t.scale.abs() * self.half }
    }
}

/// One convex piece of a [`Region`]: a box, cut to a slab's band for a slab.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// The piece's bounding box.
    pub bounds: Aabb,
    /// The band of a slab's plane, if the piece is a slab.
    pub band: Option<Band>,
}

impl Part {
    /// Whether the closed box `b` may hold a point of the piece.
    pub fn meets(&self, b: &Aabb) -> bool {
        self.bounds.intersects(b) && self.band.map_or(true, |band| band.meets(b))
    }

    /// Whether `p` is in the piece.
    pub fn contains(&self, p: &Point3) -> bool {
        self.bounds.contains(p) && self.band.map_or(true, |band| (band.normal.dot(&p.coords) - band.offset).abs() <= band.half)
    }

    fn grown(&self, d: Real) -> Part {
        Part { bounds: self.bounds.grown(d), band: self.band.map(|b| Band { half: b.half + d, ..b }) }
    }
}

/// A union of convex pieces (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    parts: Vec<Part>,
}

impl Region {
    /// The union of `parts`, each grown by [`MARGIN`].
    pub fn from_parts(parts: impl IntoIterator<Item = Part>) -> Region {
        Region { parts: parts.into_iter().map(|p| p.grown(MARGIN)).collect() }
    }

    /// The slabs of `cutter` (module doc, "Slab box").
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::alignment::{Alignment, Pile};
    /// use tunnelscan::math::Point3;
    /// use tunnelscan::section::{Region, SectionCutter, SliceOptions};
    /// let a = Alignment::new(vec![
    ///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
    ///     Pile { station: 100.0, point: Point3::new(100.0, 0.0, 0.0) },
    /// ]).unwrap();
    /// let opts = SliceOptions { thickness: 0.5, extent: 10.0, ..SliceOptions::default() };
    /// let r = Region::from_slabs(&SectionCutter::new(&a, &[40.0], &opts).unwrap());
    /// // Along the straight axis the slab is 0.5 m thick, across it 20 m wide
    /// // (and 1 mm of margin on each side).
    /// let b = r.parts()[0].bounds;
    /// assert!((b.max.x - b.min.x - 0.502).abs() < 1e-9 && (b.max.y - b.min.y - 20.002).abs() < 1e-9);
    /// assert!(r.contains(&Point3::new(40.2, 9.0, 0.0)) && !r.contains(&Point3::new(40.3, 0.0, 0.0)));
    /// ```
    pub fn from_slabs(cutter: &SectionCutter) -> Region {
        let (half, extent) = (cutter.half_thickness(), cutter.extent());
        Region::from_parts(cutter.frames().iter().map(|f| Part {
            bounds: Aabb::of_slab(f, half, extent),
            band: Some(Band { normal: f.normal, offset: f.normal.dot(&f.origin.coords), half }),
        }))
    }

    /// The boxes of every point located at a station in `[from, to]` within
    /// `radius` of the centreline point there (module doc,
    /// "Station-interval box").
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `radius` is not finite and > 0 or
    /// `from > to`; [`Error::StationOutOfRange`] if either station is outside
    /// the alignment.
    pub fn from_station_range(alignment: &Alignment, from: Real, to: Real, radius: Real) -> Result<Region> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Error::invalid("radius", radius, "must be finite and > 0 metres"));
        }
        if from > to {
            return Err(Error::invalid("station range", format!("{from} .. {to}"), "the first station must not exceed the last"));
        }
        let length = alignment.arc_length(from, to)?;
        let pieces = ((length / radius).ceil() as usize).clamp(1, MAX_PIECES);
        let at = |k: usize| if k == pieces { to } else { from + (to - from) * k as Real / pieces as Real };
        let mut parts = Vec::with_capacity(pieces);
        let mut a = alignment.position(from)?;
        for k in 0..pieces {
            let (s0, s1) = (at(k), at(k + 1));
            let b = alignment.position(s1)?;
            // The quadrature is exact far beyond a micrometre; 1e-6 relative
            // covers it.
            let half_arc = alignment.arc_length(s0, s1)? * (0.5 + 1e-6);
            parts.push(Part { bounds: Aabb::new(a.inf(&b), a.sup(&b)).grown(radius + half_arc), band: None });
            a = b;
        }
        Ok(Region::from_parts(parts))
    }

    /// The region's pieces.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// Whether the closed box `b` may hold a point of the region.
    pub fn meets(&self, b: &Aabb) -> bool {
        self.parts.iter().any(|p| p.meets(b))
    }

    /// Whether `p` is in the region.
    pub fn contains(&self, p: &Point3) -> bool {
        self.parts.iter().any(|part| part.contains(p))
    }

    /// A region holding the image of this one under `t` (boxes of the
    /// moved boxes, moved bands), grown by [`MARGIN`] for the rounding of `t`.
    /// With `t` the inverse of a pass's scan→BIM transform, it is the
    /// scan-frame region of a BIM-frame one.
    pub fn transformed(&self, t: &Transform) -> Region {
        Region::from_parts(self.parts.iter().map(|p| Part { bounds: p.bounds.transformed(t), band: p.band.map(|b| b.transformed(t)) }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::section::test_support::{arc, Lcg};
    use crate::alignment::{Pile, Plane};
    use crate::section::SliceOptions;

    #[test]
    fn slab_box_holds_the_slab_and_touches_its_extreme_points() {
        let a = arc(150.0, 200.0, 0.02);
        for plane in [Plane::Normal, Plane::Vertical] {
            let f = a.frame(77.0, plane).unwrap();
            let (half, extent) = (0.25, 12.0);
            let b = Aabb::of_slab(&f, half, extent);
            let mut rng = Lcg(9);
            for _ in 0..20000 {
                let (t, rho, w) = (rng.next() * std::f64::consts::TAU, extent * rng.next().sqrt(), half * (2.0 * rng.next() - 1.0));
                let p = f.origin + f.lateral * (rho * t.cos()) + f.up * (rho * t.sin()) + f.normal * w;
                assert!(b.grown(1e-9).contains(&p));
            }
            // The box is tight: along each axis the slab point with
            // (u, v) = R (l_i, a_i) / √(l_i² + a_i²) and w = ±h reaches its face.
            for i in 0..3 {
                let r = f.lateral[i].hypot(f.up[i]);
                let (u, v) = if r > 0.0 { (extent * f.lateral[i] / r, extent * f.up[i] / r) } else { (0.0, 0.0) };
                let p = f.origin + f.lateral * u + f.up * v + f.normal * half.copysign(f.normal[i]);
                assert!((p[i] - b.max[i]).abs() < 1e-9, "axis {i}: {} vs {}", p[i], b.max[i]);
            }
        }
    }

    #[test]
    fn slab_region_meets_every_cube_holding_a_slab_point_and_prunes_by_its_plane() {
        // A straight alignment at 30° to the x axis: the slab's bounding box
        // spans 25 m of x, its plane only a few metres of it near the axis.
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let a = Alignment::new(vec![
            Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
            Pile { station: 400.0, point: Point3::new(400.0 * c, 400.0 * s, 0.0) },
        ])
        .unwrap();
        let opts = SliceOptions { thickness: 0.5, extent: 50.0, ..SliceOptions::default() };
        let cutter = SectionCutter::new(&a, &[100.0, 250.0], &opts).unwrap();
        let r = Region::from_slabs(&cutter);
        let side = 4.0;
        let cube = |p: &Point3| {
            let lo = Point3::from(p.coords.map(|x| (x / side).floor() * side));
            Aabb::new(lo, lo + Vector3::from_element(side))
        };
        let mut rng = Lcg(11);
        for f in cutter.frames() {
            for _ in 0..20000 {
                let (t, rho, w) = (rng.next() * std::f64::consts::TAU, 50.0 * rng.next().sqrt(), 0.25 * (2.0 * rng.next() - 1.0));
                let p = f.origin + f.lateral * (rho * t.cos()) + f.up * (rho * t.sin()) + f.normal * w;
                assert!(r.meets(&cube(&p)), "{p}");
            }
        }
        // Cubes along the tunnel (the axis ± 5 m): the bands keep only those
        // the planes cross.
        let (mut by_box, mut by_part) = (0, 0);
        for k in 0..(400.0 / 0.5) as usize {
            let p = a.position(k as Real * 0.5).unwrap();
            let b = cube(&p);
            by_box += usize::from(r.parts().iter().any(|q| q.bounds.intersects(&b)));
            by_part += usize::from(r.meets(&b));
        }
        assert!(by_part * 4 < by_box, "{by_part} of {by_box}");
    }

    #[test]
    fn station_range_region_holds_every_located_point_in_the_range() {
        let a = arc(120.0, 300.0, 0.02);
        let r = Region::from_station_range(&a, 40.0, 230.0, 8.0).unwrap();
        let mut rng = Lcg(3);
        for _ in 0..20000 {
            let s = 40.0 + 190.0 * rng.next();
            let f = a.frame(s, Plane::Normal).unwrap();
            let (t, rho) = (rng.next() * std::f64::consts::TAU, 8.0 * rng.next().sqrt());
            let p = f.to_world(rho * t.cos(), rho * t.sin());
            assert!(r.contains(&p), "station {s}");
        }
        // A point of the tunnel far from the range is left out.
        assert!(!r.contains(&a.position(290.0).unwrap()));
        assert!(Region::from_station_range(&a, 50.0, 40.0, 8.0).is_err());
        assert!(Region::from_station_range(&a, 40.0, 50.0, Real::INFINITY).is_err());
        assert!(Region::from_station_range(&a, 40.0, 500.0, 8.0).is_err());
    }

    #[test]
    fn transformed_region_holds_the_preimage_of_the_slabs() {
        let a = arc(200.0, 200.0, 0.02);
        let cutter = SectionCutter::new(&a, &[30.0, 120.0], &SliceOptions { thickness: 0.5, extent: 15.0, ..SliceOptions::default() }).unwrap();
        let bim = Region::from_slabs(&cutter);
        let rot = nalgebra::Rotation3::from_euler_angles(0.1, -0.2, 2.3);
        let t = Transform { rotation: *rot.matrix(), translation: Vector3::new(5e5, 4.1e6, 300.0), scale: 1.0 };
        // Scan frame = inverse image: a scan point p is needed iff t(p) is.
        let scan = bim.transformed(&t.inverse());
        let mut rng = Lcg(5);
        for f in cutter.frames() {
            for _ in 0..5000 {
                let (th, rho, w) = (rng.next() * std::f64::consts::TAU, 15.0 * rng.next().sqrt(), 0.25 * (2.0 * rng.next() - 1.0));
                let q = f.origin + f.lateral * (rho * th.cos()) + f.up * (rho * th.sin()) + f.normal * w;
                assert!(scan.contains(&t.inverse().apply(&q)));
            }
        }
    }
}
