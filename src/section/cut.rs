//! Plane ∩ triangle mesh → polylines in section coordinates: the BIM model's
//! cut at a station (so the drawn profile is the model actually built) and the
//! terrain line.
//!
//! # Method
//! With `d_i = (P_i − O) · n` the signed distance of each vertex from the plane
//! `(P − O) · n = 0`, a vertex is *below* when `d_i < 0` and *above* otherwise;
//! distances within [`ON_PLANE`] of zero are snapped to zero first (symbolic
//! perturbation: a vertex on the plane counts as above). A triangle with
//! vertices on both sides crosses the plane along exactly one segment, whose
//! ends lie on its two crossing edges at `P_a + (P_b − P_a) · d_a / (d_a − d_b)`
//! (an end with `d_b = 0` is the vertex `P_b` itself). Each edge is interpolated
//! in a canonical order (lower vertex index first), so the triangles sharing it
//! compute bit-identical ends, and segments are chained into polylines by
//! matching ends exactly. A cut through a ring of vertices (a unit boundary of
//! the swept model) yields that ring, and faces lying in the plane are skipped
//! rather than producing slivers.

use crate::alignment::Frame;
use crate::math::{Point2, Point3, Real};
use crate::mesh::TriMesh;
use crate::model::Model;
use std::collections::HashMap;

/// Vertex distances from the plane below this (metres) count as on it.
pub const ON_PLANE: Real = 1e-9;

/// A polyline in section coordinates `(u, v)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline2 {
    /// Vertices in order (a closed polyline does not repeat the first).
    pub points: Vec<Point2>,
    /// Whether the last vertex joins the first.
    pub closed: bool,
}

impl Polyline2 {
    /// Length, metres.
    pub fn length(&self) -> Real {
        let n = self.points.len();
        let open: Real = self.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        if self.closed && n > 1 { open + (self.points[0] - self.points[n - 1]).norm() } else { open }
    }

    /// Distance from `p` to the polyline (its segments).
    pub fn distance(&self, p: &Point2) -> Real {
        let n = self.points.len();
        let seg = |a: &Point2, b: &Point2| {
            let ab = b - a;
            let l2 = ab.norm_squared();
            let t = if l2 > 0.0 { ((p - a).dot(&ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
            (p - (a + ab * t)).norm()
        };
        let mut d = match n {
            0 => Real::INFINITY,
            1 => (p - self.points[0]).norm(),
            _ => self.points.windows(2).map(|w| seg(&w[0], &w[1])).fold(Real::INFINITY, Real::min),
        };
        if self.closed && n > 2 {
            d = d.min(seg(&self.points[n - 1], &self.points[0]));
        }
        d
    }
}

/// The cut of the whole mesh by the frame's plane.
pub fn cut_mesh(mesh: &TriMesh, frame: &Frame) -> Vec<Polyline2> {
    cut_mesh_within(mesh, frame, Real::INFINITY)
}

/// The cut by the frame's plane, keeping only segments with an end within
/// `extent` of the frame origin (a plane on a curve meets the tunnel again
/// far away; those pieces are dropped).
pub fn cut_mesh_within(mesh: &TriMesh, frame: &Frame, extent: Real) -> Vec<Polyline2> {
    cut_triangles(mesh, 0..mesh.triangles.len(), frame, extent)
}

/// The cut of the swept model, looking only at units whose station range is
/// within `margin` metres of the frame's station (the model's units are
/// ordered by station).
pub fn cut_model(model: &Model, frame: &Frame, extent: Real, margin: Real) -> Vec<Polyline2> {
    let s = frame.station;
    let near: Vec<_> = model.units.iter().filter(|u| u.start - margin <= s && s <= u.end + margin).collect();
    match (near.first(), near.last()) {
        (Some(a), Some(b)) => cut_triangles(&model.mesh, a.triangles.start..b.triangles.end, frame, extent),
        _ => Vec::new(),
    }
}

fn cut_triangles(mesh: &TriMesh, range: std::ops::Range<usize>, frame: &Frame, extent: Real) -> Vec<Polyline2> {
    let dist: Vec<Real> = mesh
        .vertices
        .iter()
        .map(|p| {
            let d = (p - frame.origin).dot(&frame.normal);
            if d.abs() < ON_PLANE { 0.0 } else { d }
        })
        .collect();
    let crossing = |a: u32, b: u32| -> Point3 {
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        let (da, db) = (dist[a as usize], dist[b as usize]);
        let (pa, pb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        if da == 0.0 {
            pa
        } else if db == 0.0 {
            pb
        } else {
            pa + (pb - pa) * (da / (da - db))
        }
    };
    let extent2 = extent * extent;
    let near = |p: &Point3| extent.is_infinite() || (p - frame.origin).norm_squared() <= extent2;
    let mut segments: Vec<[Point3; 2]> = Vec::new();
    for t in &mesh.triangles[range] {
        let below = t.map(|i| dist[i as usize] < 0.0);
        let n_below = below.iter().filter(|&&b| b).count();
        if n_below == 0 || n_below == 3 {
            continue;
        }
        // The lone vertex on one side; its two edges cross the plane.
        let lone = (0..3).find(|&k| below[k] == (n_below == 1)).unwrap_or(0);
        let (o1, o2) = (t[(lone + 1) % 3], t[(lone + 2) % 3]);
        let (p, q) = (crossing(t[lone], o1), crossing(t[lone], o2));
        if p != q && (near(&p) || near(&q)) {
            segments.push([p, q]);
        }
    }
    chain(&segments)
        .into_iter()
        .map(|(pts, closed)| Polyline2 {
            points: pts
                .iter()
                .map(|p| {
                    let (u, v, _) = frame.to_section(p);
                    Point2::new(u, v)
                })
                .collect(),
            closed,
        })
        .collect()
}

fn key(p: &Point3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// Chains segments sharing exact ends into polylines (closed when the chain
/// returns to its start).
fn chain(segments: &[[Point3; 2]]) -> Vec<(Vec<Point3>, bool)> {
    let mut at: HashMap<[u64; 3], Vec<usize>> = HashMap::with_capacity(segments.len() * 2);
    for (i, s) in segments.iter().enumerate() {
        at.entry(key(&s[0])).or_default().push(i);
        at.entry(key(&s[1])).or_default().push(i);
    }
    let mut used = vec![false; segments.len()];
    let mut out = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = vec![segments[start][0], segments[start][1]];
        // Extend forward from the last point, then backward from the first.
        for backward in [false, true] {
            loop {
                let end = if backward { line[0] } else { line[line.len() - 1] };
                let next = at.get(&key(&end)).and_then(|c| c.iter().copied().find(|&j| !used[j]));
                let Some(j) = next else { break };
                used[j] = true;
                let s = segments[j];
                let other = if key(&s[0]) == key(&end) { s[1] } else { s[0] };
                if backward {
                    line.insert(0, other);
                } else {
                    line.push(other);
                }
            }
        }
        let closed = line.len() > 3 && key(&line[0]) == key(&line[line.len() - 1]);
        if closed {
            line.pop();
        }
        out.push((line, closed));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::{Alignment, Pile, Plane};
    use crate::math::Vector3;

    fn cube() -> TriMesh {
        let v = |x: Real, y: Real, z: Real| Point3::new(x, y, z);
        let vertices = vec![v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.), v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.)];
        let q = |a: u32, b: u32, c: u32, d: u32| [[a, b, c], [a, c, d]];
        let mut triangles = Vec::new();
        for f in [q(0, 3, 2, 1), q(4, 5, 6, 7), q(0, 1, 5, 4), q(1, 2, 6, 5), q(2, 3, 7, 6), q(3, 0, 4, 7)] {
            triangles.extend(f);
        }
        TriMesh { vertices, triangles }
    }

    fn frame_x(x: Real) -> Frame {
        Frame {
            station: x,
            origin: Point3::new(x, 0.0, 0.0),
            tangent: Vector3::x(),
            lateral: Vector3::y(),
            up: Vector3::z(),
            normal: Vector3::x(),
        }
    }

    #[test]
    fn cube_cut_is_one_closed_unit_square() {
        let cut = cut_mesh(&cube(), &frame_x(0.3));
        assert_eq!(cut.len(), 1);
        assert!(cut[0].closed);
        assert!((cut[0].length() - 4.0).abs() < 1e-12);
        for p in &cut[0].points {
            assert!((p.x.min(1.0 - p.x)).abs() < 1e-12 || (p.y.min(1.0 - p.y)).abs() < 1e-12);
        }
    }

    #[test]
    fn cut_through_a_face_or_missing_gives_nothing_spurious() {
        assert!(cut_mesh(&cube(), &frame_x(2.0)).is_empty());
        // The plane holding a face: that face is skipped, the square outline remains once.
        let cut = cut_mesh(&cube(), &frame_x(1.0));
        let total: Real = cut.iter().map(Polyline2::length).sum();
        assert!((total - 4.0).abs() < 1e-12, "{cut:?}");
    }

    #[test]
    fn extent_drops_far_pieces() {
        let mut m = cube();
        let mut far = cube();
        for v in &mut far.vertices {
            *v += Vector3::new(0.0, 100.0, 0.0);
        }
        m.append(&far);
        assert_eq!(cut_mesh(&m, &frame_x(0.5)).len(), 2);
        assert_eq!(cut_mesh_within(&m, &frame_x(0.5), 10.0).len(), 1);
    }

    #[test]
    fn alignment_frame_cuts_like_an_axis_frame() {
        let a = Alignment::new(vec![
            Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
            Pile { station: 10.0, point: Point3::new(10.0, 0.0, 0.0) },
        ])
        .unwrap();
        let f = a.frame(0.5, Plane::Normal).unwrap();
        assert_eq!(cut_mesh(&cube(), &f).len(), 1);
    }
}
