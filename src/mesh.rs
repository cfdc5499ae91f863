//! Triangle meshes: the swept BIM lining, terrain TINs, and their closed-form
//! checks (enclosed volume by the divergence theorem, watertightness by edge
//! pairing). Vertices are world coordinates in `f64`.

use crate::math::{Point3, Vector3};
use std::collections::HashMap;

/// An indexed triangle mesh. Triangles are counter-clockwise seen from outside
/// (outward normals by the right-hand rule) when the mesh bounds a solid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Appends `other`, re-indexing its triangles.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }

    /// The three corners of triangle `i`.
    pub fn triangle(&self, i: usize) -> [Point3; 3] {
        let t = self.triangles[i];
        [self.vertices[t[0] as usize], self.vertices[t[1] as usize], self.vertices[t[2] as usize]]
    }

    /// Signed enclosed volume, Σ (a · (b × c)) / 6 over triangles, taken about the
    /// first vertex so that large (georeferenced) coordinates do not cancel.
    /// Positive for a closed mesh with outward-facing triangles.
    pub fn volume(&self) -> f64 {
        let Some(o) = self.vertices.first() else { return 0.0 };
        self.triangles
            .iter()
            .map(|t| {
                let a = self.vertices[t[0] as usize] - o;
                let b = self.vertices[t[1] as usize] - o;
                let c = self.vertices[t[2] as usize] - o;
                a.dot(&b.cross(&c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|i| {
                let [a, b, c] = self.triangle(i);
                (b - a).cross(&(c - a)).norm() * 0.5
            })
            .sum()
    }

    /// Unit normal of triangle `i` (zero for a degenerate triangle).
    pub fn normal(&self, i: usize) -> Vector3 {
        let [a, b, c] = self.triangle(i);
        (b - a).cross(&(c - a)).try_normalize(0.0).unwrap_or_else(Vector3::zeros)
    }

    /// True if every directed edge is matched by exactly one opposite edge: the
    /// mesh is closed and consistently oriented (a 2-manifold without border).
    pub fn is_watertight(&self) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let mut edges: HashMap<(u32, u32), i32> = HashMap::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a == b {
                    return false;
                }
                *edges.entry((a, b)).or_insert(0) += 1;
            }
        }
        edges.iter().all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
    }

    /// Axis-aligned bounding box `(min, max)`, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Point3, Point3)> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), p| {
            (lo.inf(p), hi.sup(p))
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> TriMesh {
        let v = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
        TriMesh {
            vertices: vec![
                v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.),
                v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.),
            ],
            triangles: vec![
                [0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
            ],
        }
    }

    #[test]
    fn cube_volume_area_and_closure() {
        let m = unit_cube();
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert!(m.is_watertight());
    }

    #[test]
    fn open_or_flipped_mesh_is_not_watertight() {
        let mut m = unit_cube();
        m.triangles.pop();
        assert!(!m.is_watertight());
        let mut f = unit_cube();
        f.triangles[0].swap(1, 2);
        assert!(!f.is_watertight());
    }

    #[test]
    fn volume_is_translation_invariant_at_georeferenced_offsets() {
        let mut m = unit_cube();
        for p in &mut m.vertices {
            *p += Vector3::new(500_000.0, 4_000_000.0, 300.0);
        }
        assert!((m.volume() - 1.0).abs() < 1e-9);
    }
}
