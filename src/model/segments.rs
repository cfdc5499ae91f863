//! The segment-ring model of a shield tunnel (issue #21 item 7; DESIGN.md
//! "Shield tunnels"): one closed solid per segment per ring of a
//! [`RingLayout`], for a circle profile.
//!
//! # Geometry
//! Segment `k` of a ring (numbered from 1 as [`RingLayout::segment_at`]
//! numbers them) is the annulus sector between its two joints, from the
//! joint `jₖ₋₁ + key` to `jₖ + key` in increasing crown-based angle (the
//! last one wraps round to `j₀ + 360° + key`; `key` is the ring's
//! [`Ring::key_deg`]), from the intrados radius `R` to the extrados `R + d`
//! about the circle's centre `(0, centre_height)`, between the ring's start
//! and end faces. With no joints a ring is one segment, the whole annulus.
//! The circle is the profile's at the ring's mid station; the track bed is
//! not part of a ring.
//!
//! The sector is placed in the section frames ([`Plane::Normal`]) of stations
//! spaced evenly over the ring, as many as keep the chord through the swept
//! surface within the chord tolerance at the joints' corners and around the
//! extrados (checked at each piece's mid station, doubling the count up to
//! [`MAX_STATION_PIECES`]); its arcs get [`arc_segments`] chords of the
//! extrados at the tolerance. Each solid is closed and outward-facing:
//! extrados, intrados, the two joint faces and the two ring faces, with no
//! vertex shared with another solid.
//!
//! A ring of the layout that does not lie within the alignment's stations is
//! left out and named in [`SegmentModel::outside`].

use crate::alignment::{Alignment, Frame, Plane};
use crate::math::{Point2, Point3, Real};
use crate::mesh::TriMesh;
use crate::profile::{angle_direction, arc_segments, CircleParams, Profile, ProfileTable};
use crate::rings::{Ring, RingLayout};
use crate::{Error, Result};
use std::ops::Range;

/// The most station pieces of one ring (a bound on memory for absurd
/// curvature or tolerance; the tolerance is then not reached).
pub const MAX_STATION_PIECES: usize = 1024;

/// One segment's solid in [`SegmentModel::mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentSolid {
    /// The ring's number.
    pub ring: i64,
    /// The segment's number in its ring, from 1.
    pub segment: u32,
    /// Station of the ring's start face, metres.
    pub start: Real,
    /// Station of the ring's end face, metres.
    pub end: Real,
    /// Crown-based angle of the joint it starts at (key-rotated), degrees.
    pub from_deg: Real,
    /// Crown-based angle of the joint it ends at, degrees: `from_deg` plus
    /// its sweep (so possibly beyond 180°).
    pub to_deg: Real,
    /// The ring's key rotation, degrees.
    pub key_deg: Real,
    /// The circle it is cut from.
    pub circle: CircleParams,
    /// Its vertices in [`SegmentModel::mesh`].
    pub vertices: Range<usize>,
    /// Its triangles in [`SegmentModel::mesh`].
    pub triangles: Range<usize>,
}

impl SegmentSolid {
    /// Its angular sweep, degrees.
    pub fn sweep_deg(&self) -> Real {
        self.to_deg - self.from_deg
    }

    /// The closed-form volume of its annulus sector on a straight alignment,
    /// `Δ/2 · ((R + d)² − R²) · w` (Δ the sweep in radians, `w` the ring
    /// width), cubic metres.
    pub fn sector_volume(&self) -> Real {
        let c = &self.circle;
        0.5 * self.sweep_deg().to_radians() * (c.outer_radius().powi(2) - c.radius.powi(2)) * (self.end - self.start)
    }
}

/// The segment-ring model: every segment's solid, in ring then segment order.
#[derive(Debug, Clone, Default)]
pub struct SegmentModel {
    /// All solids' triangles, world coordinates, outward-facing.
    pub mesh: TriMesh,
    /// The solids, ring by ring, each ring's segments in order.
    pub segments: Vec<SegmentSolid>,
    /// Numbers of the layout's rings left out because they do not lie within
    /// the alignment's stations.
    pub outside: Vec<i64>,
}

impl SegmentModel {
    /// The mesh of one solid alone (vertices re-indexed from 0).
    pub fn segment_mesh(&self, s: &SegmentSolid) -> TriMesh {
        let base = s.vertices.start as u32;
        TriMesh {
            vertices: self.mesh.vertices[s.vertices.clone()].to_vec(),
            triangles: self.mesh.triangles[s.triangles.clone()].iter().map(|t| [t[0] - base, t[1] - base, t[2] - base]).collect(),
        }
    }

    /// The number of rings modelled.
    pub fn rings(&self) -> usize {
        let mut n = 0;
        let mut last = None;
        for s in &self.segments {
            if last != Some(s.ring) {
                n += 1;
                last = Some(s.ring);
            }
        }
        n
    }

    /// Stations from the first modelled ring's start face to the last one's end face.
    pub fn length(&self) -> Real {
        match (self.segments.first(), self.segments.last()) {
            (Some(a), Some(b)) => b.end - a.start,
            _ => 0.0,
        }
    }
}

/// The angular spans `(segment number, from, to)` of `ring`'s segments,
/// crown-based degrees (module doc): one whole turn without joints.
pub fn segment_spans(layout: &RingLayout, ring: &Ring) -> Vec<(u32, Real, Real)> {
    let joints = layout.joints_deg();
    if joints.is_empty() {
        return vec![(1, ring.key_deg, ring.key_deg + 360.0)];
    }
    (0..joints.len())
        .map(|k| {
            let from = joints[k];
            let to = joints.get(k + 1).copied().unwrap_or(joints[0] + 360.0);
            (k as u32 + 1, from + ring.key_deg, to + ring.key_deg)
        })
        .collect()
}

/// Sweeps one solid per segment per ring of `layout` along `alignment`
/// (module doc); the profiles must be circles where the rings are.
///
/// # Errors
/// [`Error::InvalidParameter`] for a chord tolerance not > 0, a profile
/// that is not a valid circle at a ring (named with the ring and its
/// station), or no ring within the alignment; a frame's error (a vertical
/// tangent).
///
/// # Examples
/// ```
/// use tunnelscan::alignment::{Alignment, Pile};
/// use tunnelscan::math::Point3;
/// use tunnelscan::model::segments::sweep_segments;
/// use tunnelscan::profile::{CircleParams, Profile, ProfileTable};
/// use tunnelscan::rings::RingLayout;
/// let a = Alignment::new(vec![
///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
///     Pile { station: 12.0, point: Point3::new(12.0, 0.0, 0.0) },
/// ]).unwrap();
/// let c = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: None };
/// let layout = RingLayout::regular(1.2, 1, 0.0, 10.0, &[0.0, 120.0, 240.0]).unwrap();
/// let m = sweep_segments(&a, &ProfileTable::constant(Profile::Circle(c)), &layout, 1e-3).unwrap();
/// assert_eq!(m.segments.len(), 9 * 3);
/// assert!(m.mesh.is_watertight());
/// ```
pub fn sweep_segments(alignment: &Alignment, profiles: &ProfileTable, layout: &RingLayout, chord_tolerance: Real) -> Result<SegmentModel> {
    if !(chord_tolerance.is_finite() && chord_tolerance > 0.0) {
        return Err(Error::invalid("chord_tolerance", chord_tolerance, "must be > 0 metres"));
    }
    let mut model = SegmentModel::default();
    for ring in layout.rings() {
        if !(ring.start >= alignment.start() && ring.end <= alignment.end()) {
            model.outside.push(ring.number);
            continue;
        }
        let circle = match profiles.at(ring.mid()) {
            Profile::Circle(c) => c.validate().map(|()| c),
            _ => Err(Error::invalid("profile", "not a circle", "a segment-ring model needs kind = \"circle\"")),
        }
        .map_err(|e| Error::invalid(format!("profile at ring {} (station {})", ring.number, ring.mid()), "", e.to_string()))?;
        let spans = segment_spans(layout, ring);
        // The joints' corners and the extrados every 30°, where the swept
        // surface bends most.
        let corners: Vec<Point2> = spans
            .iter()
            .flat_map(|&(_, from, _)| [circle.radius, circle.outer_radius()].map(|r| circle.centre() + angle_direction(from) * r))
            .chain((0..12).map(|k| circle.centre() + angle_direction(30.0 * k as Real) * circle.outer_radius()))
            .collect();
        let frames = ring_frames(alignment, ring, &corners, chord_tolerance)?;
        for (segment, from, to) in spans {
            let v0 = model.mesh.vertices.len();
            let t0 = model.mesh.triangles.len();
            model.mesh.append(&sector_solid(&frames, &circle, from, to, chord_tolerance));
            model.segments.push(SegmentSolid {
                ring: ring.number,
                segment,
                start: ring.start,
                end: ring.end,
                from_deg: from,
                to_deg: to,
                key_deg: ring.key_deg,
                circle,
                vertices: v0..model.mesh.vertices.len(),
                triangles: t0..model.mesh.triangles.len(),
            });
        }
    }
    if model.segments.is_empty() {
        let (from, to) = layout.span();
        return Err(Error::invalid(
            "ring layout",
            format!("stations {from} .. {to}"),
            format!("no ring lies within the alignment's stations {} .. {}", alignment.start(), alignment.end()),
        ));
    }
    Ok(model)
}

/// The section frames of `ring` at evenly spaced stations, as many pieces
/// as keep every point of `corners` (section coordinates) within `tol` of
/// the chord between neighbouring frames at each piece's mid station.
fn ring_frames(alignment: &Alignment, ring: &Ring, corners: &[Point2], tol: Real) -> Result<Vec<Frame>> {
    let at = |k: usize, m: usize| ring.start + (ring.end - ring.start) * k as Real / m as Real;
    let mut m = 1;
    let mut frames = vec![alignment.frame(ring.start, Plane::Normal)?, alignment.frame(ring.end, Plane::Normal)?];
    while m < MAX_STATION_PIECES {
        let mids: Vec<Frame> = (0..m).map(|k| alignment.frame(0.5 * (at(k, m) + at(k + 1, m)), Plane::Normal)).collect::<Result<_>>()?;
        let within = mids.iter().enumerate().all(|(k, mid)| {
            corners.iter().all(|c| {
                let chord = Point3::from(0.5 * (frames[k].to_world(c.x, c.y).coords + frames[k + 1].to_world(c.x, c.y).coords));
                (mid.to_world(c.x, c.y) - chord).norm() <= tol
            })
        });
        if within {
            break;
        }
        // Interleave the mid frames: the pieces halve.
        let mut finer = Vec::with_capacity(2 * m + 1);
        for (k, mid) in mids.into_iter().enumerate() {
            finer.push(frames[k]);
            finer.push(mid);
        }
        finer.push(frames[m]);
        frames = finer;
        m *= 2;
    }
    Ok(frames)
}

/// The closed solid of the annulus sector `from .. to` (crown-based degrees;
/// a whole turn gives the closed annulus) of `circle`, swept through
/// `frames`. Vertex `(i, j, r)`: frame `i`, angle `j`, `r` = 0 intrados, 1
/// extrados. With `ê` the direction of increasing angle, `r̂` the outward
/// radial direction and `t` the tangent, `(ê, r̂, t)` is right-handed (the
/// crown-based angle turns from `+v` to `+u`, and `(u, v, t)` is
/// right-handed), so `t × ê = r̂`, `ê × r̂ = t` and `r̂ × t = ê`; each face
/// below is wound so that its normal is the outward one.
fn sector_solid(frames: &[Frame], circle: &CircleParams, from: Real, to: Real, tol: Real) -> TriMesh {
    let sweep = to - from;
    let closed = sweep >= 360.0;
    let k = arc_segments(circle.outer_radius(), sweep.to_radians(), tol).max(if closed { 3 } else { 1 });
    let na = if closed { k } else { k + 1 };
    let dirs: Vec<_> = (0..na).map(|j| angle_direction(from + sweep * j as Real / k as Real)).collect();
    let c = circle.centre();
    let mut vertices = Vec::with_capacity(frames.len() * na * 2);
    for f in frames {
        for d in &dirs {
            for r in [circle.radius, circle.outer_radius()] {
                let p = c + d * r;
                vertices.push(f.to_world(p.x, p.y));
            }
        }
    }
    let id = |i: usize, j: usize, r: usize| ((i * na + j % na) * 2 + r) as u32;
    let mut triangles = Vec::new();
    let last = frames.len() - 1;
    for i in 0..last {
        for j in 0..k {
            // Quad a (j, i), b (j + 1, i), c (j + 1, i + 1), d (j, i + 1):
            // b − a ≈ ê, d − a ≈ t; (d − a) × (b − a) = t × ê = r̂.
            let q = |r| (id(i, j, r), id(i, j + 1, r), id(i + 1, j + 1, r), id(i + 1, j, r));
            let (a, b, cc, d) = q(1);
            triangles.extend([[a, d, cc], [a, cc, b]]);
            let (a, b, cc, d) = q(0);
            triangles.extend([[a, cc, d], [a, b, cc]]);
        }
    }
    for j in 0..k {
        // Ring faces, a (j, in), b (j + 1, in), c (j + 1, out), d (j, out):
        // (d − a) × (c − a) = r̂ × ê = −t at the start face.
        let q = |i| (id(i, j, 0), id(i, j + 1, 0), id(i, j + 1, 1), id(i, j, 1));
        let (a, b, cc, d) = q(0);
        triangles.extend([[a, d, cc], [a, cc, b]]);
        let (a, b, cc, d) = q(last);
        triangles.extend([[a, b, cc], [a, cc, d]]);
    }
    if !closed {
        for i in 0..last {
            // Joint faces, a (i, in), b (i + 1, in), c (i + 1, out), d (i, out):
            // (b − a) × (c − a) = t × r̂ = −ê at the first joint.
            let q = |j| (id(i, j, 0), id(i + 1, j, 0), id(i + 1, j, 1), id(i, j, 1));
            let (a, b, cc, d) = q(0);
            triangles.extend([[a, b, cc], [a, cc, d]]);
            let (a, b, cc, d) = q(k);
            triangles.extend([[a, cc, b], [a, d, cc]]);
        }
    }
    TriMesh { vertices, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;

    #[test]
    fn spans_follow_the_layouts_segment_numbers() {
        let l = RingLayout::regular(1.0, 1, 0.0, 0.5, &[0.0, 120.0, 240.0]).unwrap();
        let r = Ring { key_deg: 15.0, ..l.rings()[0] };
        let spans = segment_spans(&l, &r);
        assert_eq!(spans, vec![(1, 15.0, 135.0), (2, 135.0, 255.0), (3, 255.0, 375.0)]);
        for (k, from, to) in spans {
            let mid = crate::rings::wrap_deg(0.5 * (from + to));
            assert_eq!(l.segment_at(&r, mid), Some(k));
        }
        let none = RingLayout::regular(1.0, 1, 0.0, 0.5, &[]).unwrap();
        assert_eq!(segment_spans(&none, &none.rings()[0]), vec![(1, 0.0, 360.0)]);
    }

    #[test]
    fn a_whole_ring_without_joints_is_one_closed_annulus() {
        let a = Alignment::new(vec![
            Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
            Pile { station: 3.0, point: Point3::new(3.0, 0.0, 0.0) },
        ])
        .unwrap();
        let c = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: None };
        let l = RingLayout::regular(1.5, 1, 0.0, 1.5, &[]).unwrap();
        let m = sweep_segments(&a, &ProfileTable::constant(Profile::Circle(c)), &l, 1e-3).unwrap();
        assert_eq!(m.segments.len(), 2);
        assert!(m.outside.is_empty() && m.mesh.is_watertight());
        let exact = c.lining_area() * 1.5;
        let v = m.segment_mesh(&m.segments[0]).volume();
        assert!(v > 0.0 && (v - exact).abs() < 1e-3 * exact, "{v} vs {exact}");
        assert!(sweep_segments(&a, &ProfileTable::constant(Profile::Circle(c)), &l, 0.0).is_err());
    }
}
