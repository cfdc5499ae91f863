//! Exact closest points on a triangle mesh (the BIM surface), found through a
//! k-d tree of surface samples.
//!
//! Every triangle is sampled on a barycentric grid whose cells are no longer
//! than the spacing `h`, so each point of a triangle lies within `h` of one of
//! its own samples (a point of a triangle is never farther from its nearest
//! vertex than the longest edge). For a query `p` whose nearest sample is at
//! distance `d_s`, the exact distance `d_1 ≤ d_s` to that sample's own triangle
//! bounds the closest surface point's distance `d* ≤ d_1`, and the triangle of
//! that point has a sample within `d* + h ≤ d_1 + h`: the triangles of all
//! samples within `d_1 + h` are candidates, and the exact closest point on each (Ericson,
//! *Real-Time Collision Detection*, §5.1.5) decides. The result is exact, not an
//! approximation by samples. Coordinates are stored relative to the mesh's first
//! vertex, so georeferenced meshes lose no precision.
//!
//! **Internal faces.** Two triangles with the same three corners (to 0.1 µm)
//! and opposite orientation are the shared face of two touching solids — the
//! ring faces between consecutive lining units of a swept BIM model — which no
//! scanner can see. Both are dropped: a scan point slightly off the intrados
//! near a unit joint would otherwise match such a face, whose normal lies
//! along the tunnel axis, and pull the fit along it.

use crate::math::{Point3, Real, Vector3};
use crate::mesh::TriMesh;
use crate::{Error, Result};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::collections::HashMap;

/// Grid of the corner comparison that finds internal faces, metres.
const COINCIDENT: Real = 1e-7;

/// Largest number of samples [`MeshSurface::new`] builds (about 1.3 GB of tree).
const MAX_SAMPLES: usize = 50_000_000;

/// The closest surface point to a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The closest point on the mesh, world coordinates.
    pub point: Point3,
    /// Unit normal of its triangle (orientation as the mesh's winding).
    pub normal: Vector3,
    /// Index of the triangle in the mesh.
    pub triangle: usize,
    /// Distance from the query, metres.
    pub distance: Real,
}

/// A triangle mesh prepared for closest-point queries.
pub struct MeshSurface {
    origin: Vector3,
    corners: Vec<[Vector3; 3]>,
    normals: Vec<Vector3>,
    mesh_index: Vec<usize>,
    sample_triangle: Vec<u32>,
    tree: ImmutableKdTree<Real, 3>,
    spacing: Real,
    internal: usize,
}

impl std::fmt::Debug for MeshSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshSurface")
            .field("triangles", &self.corners.len())
            .field("samples", &self.sample_triangle.len())
            .field("spacing", &self.spacing)
            .field("internal", &self.internal)
            .finish()
    }
}

impl MeshSurface {
    /// Samples `mesh` every `spacing` metres and builds the k-d tree.
    /// Degenerate (zero-area) triangles and internal faces (module docs) are
    /// skipped. A smaller spacing means a
    /// bigger tree and fewer candidate triangles per query; 0.2–1 m suits a
    /// tunnel lining.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a spacing that is not finite and `> 0`, a
    /// triangle index out of range, a non-finite vertex, or more than 50 million
    /// samples (raise the spacing); [`Error::Degenerate`] for a mesh without any
    /// triangle of positive area.
    pub fn new(mesh: &TriMesh, spacing: Real) -> Result<MeshSurface> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::invalid("sample spacing", spacing, "must be finite and > 0 (metres)"));
        }
        let origin = mesh.vertices.first().map(|p| p.coords).unwrap_or_else(Vector3::zeros);
        let nv = mesh.vertices.len();
        let mut corners = Vec::with_capacity(mesh.triangles.len());
        let mut normals = Vec::with_capacity(mesh.triangles.len());
        let mut mesh_index = Vec::with_capacity(mesh.triangles.len());
        let mut steps = Vec::with_capacity(mesh.triangles.len());
        let mut total = 0usize;
        let internal = internal_faces(mesh, &origin);
        for (i, t) in mesh.triangles.iter().enumerate() {
            if let Some(&bad) = t.iter().find(|&&v| v as usize >= nv) {
                return Err(Error::invalid(
                    format!("vertex index of triangle {i}"),
                    bad,
                    format!("the mesh has {nv} vertices"),
                ));
            }
            let c = t.map(|v| mesh.vertices[v as usize].coords - origin);
            if !c.iter().all(|v| crate::math::all_finite(v.as_slice())) {
                return Err(Error::invalid(format!("vertex of triangle {i}"), format!("{:?}", t), "must be finite"));
            }
            let n = (c[1] - c[0]).cross(&(c[2] - c[0]));
            let Some(normal) = n.try_normalize(0.0) else { continue };
            if internal.get(i).copied().unwrap_or(false) {
                continue;
            }
            let longest = (c[1] - c[0]).norm().max((c[2] - c[1]).norm()).max((c[0] - c[2]).norm());
            let m = ((longest / spacing).ceil() as usize).max(1);
            total = total.saturating_add((m + 1) * (m + 2) / 2);
            if total > MAX_SAMPLES {
                return Err(Error::invalid(
                    "sample spacing",
                    spacing,
                    format!("the mesh would need more than {MAX_SAMPLES} samples; use a larger spacing"),
                ));
            }
            corners.push(c);
            normals.push(normal);
            mesh_index.push(i);
            steps.push(m);
        }
        if corners.is_empty() {
            return Err(Error::Degenerate("the mesh has no triangle of positive area".to_string()));
        }
        let mut samples = Vec::with_capacity(total);
        let mut sample_triangle = Vec::with_capacity(total);
        for (k, (c, &m)) in corners.iter().zip(&steps).enumerate() {
            let (e1, e2) = ((c[1] - c[0]) / m as Real, (c[2] - c[0]) / m as Real);
            for i in 0..=m {
                for j in 0..=m - i {
                    let p = c[0] + e1 * i as Real + e2 * j as Real;
                    samples.push([p.x, p.y, p.z]);
                    sample_triangle.push(k as u32);
                }
            }
        }
        let tree = ImmutableKdTree::new_from_slice(&samples)
            .map_err(|e| Error::Degenerate(format!("cannot build the k-d tree of mesh samples: {e:?}")))?;
        let internal = internal.iter().filter(|&&b| b).count();
        Ok(MeshSurface { origin, corners, normals, mesh_index, sample_triangle, tree, spacing, internal })
    }

    /// Number of internal faces dropped (module docs).
    pub fn internal_face_count(&self) -> usize {
        self.internal
    }

    /// Number of triangles of positive area.
    pub fn triangle_count(&self) -> usize {
        self.corners.len()
    }

    /// Number of samples in the tree.
    pub fn sample_count(&self) -> usize {
        self.sample_triangle.len()
    }

    /// The sample spacing, metres.
    pub fn spacing(&self) -> Real {
        self.spacing
    }

    /// The exact closest point of the mesh to `p`, or `None` when it is farther
    /// than `max_distance` (or `p` is not finite).
    pub fn closest_point(&self, p: &Point3, max_distance: Real) -> Option<SurfacePoint> {
        let q = p.coords - self.origin;
        if !crate::math::all_finite(q.as_slice()) {
            return None;
        }
        let key = [q.x, q.y, q.z];
        let nearest = self.tree.query(&key).nearest_one::<SquaredEuclidean<Real>>().execute();
        let ds = nearest.distance.sqrt();
        if ds - self.spacing > max_distance {
            return None;
        }
        // The nearest sample's own triangle gives an upper bound d1 ≤ ds on the
        // distance, which tightens the search radius to d1 + h.
        let first = self.sample_triangle[nearest.item as usize];
        let x1 = closest_on_triangle(&q, &self.corners[first as usize]);
        let d1 = (x1 - q).norm();
        let mut best = Some((d1 * d1, first as usize, x1));
        let radius = (d1 + self.spacing) * (1.0 + 1e-12) + 1e-12;
        let mut candidates: Vec<u32> = self
            .tree
            .query(&key)
            .within::<SquaredEuclidean<Real>>(radius * radius)
            .unsorted()
            .execute()
            .iter()
            .map(|r| self.sample_triangle[r.item as usize])
            .filter(|&k| k != first)
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
        for &k in &candidates {
            let c = &self.corners[k as usize];
            let x = closest_on_triangle(&q, c);
            let d2 = (x - q).norm_squared();
            if best.map_or(true, |(b, _, _)| d2 < b) {
                best = Some((d2, k as usize, x));
            }
        }
        let (d2, k, x) = best?;
        let distance = d2.sqrt();
        (distance <= max_distance).then(|| SurfacePoint {
            point: Point3::from(x + self.origin),
            normal: self.normals[k],
            triangle: self.mesh_index[k],
            distance,
        })
    }
}

/// Flags the triangles that are internal faces: paired with another triangle
/// on the same corners (to [`COINCIDENT`]) of opposite orientation. Triangles
/// with bad indices or non-finite corners are left to the caller's checks.
fn internal_faces(mesh: &TriMesh, origin: &Vector3) -> Vec<bool> {
    let nv = mesh.vertices.len();
    let mut by_corners: HashMap<[i64; 9], Vec<usize>> = HashMap::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        if t.iter().any(|&v| v as usize >= nv) {
            continue;
        }
        let mut key = [[0i64; 3]; 3];
        for (slot, &v) in key.iter_mut().zip(t) {
            let c = mesh.vertices[v as usize].coords - origin;
            *slot = [c.x, c.y, c.z].map(|x| (x / COINCIDENT).round() as i64);
        }
        key.sort_unstable();
        by_corners.entry(std::array::from_fn(|k| key[k / 3][k % 3])).or_default().push(i);
    }
    let normal = |i: usize| {
        let [a, b, c] = mesh.triangle(i);
        (b - a).cross(&(c - a))
    };
    let mut internal = vec![false; mesh.triangles.len()];
    for group in by_corners.values().filter(|g| g.len() >= 2) {
        for (k, &i) in group.iter().enumerate() {
            for &j in &group[k + 1..] {
                if !internal[i] && !internal[j] && normal(i).dot(&normal(j)) < 0.0 {
                    internal[i] = true;
                    internal[j] = true;
                }
            }
        }
    }
    internal
}

/// Closest point to `p` on triangle `abc` (Ericson 2005, §5.1.5): classify `p`
/// against the Voronoi regions of the vertices, edges and face.
fn closest_on_triangle(p: &Vector3, [a, b, c]: &[Vector3; 3]) -> Vector3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vector3; 3] {
        [Vector3::new(0.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0), Vector3::new(0.0, 2.0, 0.0)]
    }

    #[test]
    fn closest_point_regions() {
        let t = tri();
        let cases = [
            (Vector3::new(0.5, 0.5, 3.0), Vector3::new(0.5, 0.5, 0.0)),
            (Vector3::new(-1.0, -1.0, 0.0), Vector3::new(0.0, 0.0, 0.0)),
            (Vector3::new(3.0, -1.0, 1.0), Vector3::new(2.0, 0.0, 0.0)),
            (Vector3::new(-1.0, 3.0, 0.0), Vector3::new(0.0, 2.0, 0.0)),
            (Vector3::new(1.0, -1.0, 0.0), Vector3::new(1.0, 0.0, 0.0)),
            (Vector3::new(-1.0, 1.0, 0.0), Vector3::new(0.0, 1.0, 0.0)),
            (Vector3::new(2.0, 2.0, 0.0), Vector3::new(1.0, 1.0, 0.0)),
        ];
        for (p, want) in cases {
            assert!((closest_on_triangle(&p, &t) - want).norm() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn surface_queries_respect_the_cut_off() {
        let mesh = TriMesh {
            vertices: vec![Point3::new(0.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.0), Point3::new(0.0, 2.0, 0.0)],
            triangles: vec![[0, 1, 2]],
        };
        let s = MeshSurface::new(&mesh, 0.5).unwrap();
        let hit = s.closest_point(&Point3::new(0.5, 0.5, 0.3), 1.0).unwrap();
        assert!((hit.distance - 0.3).abs() < 1e-12);
        assert!((hit.normal - Vector3::z()).norm() < 1e-12);
        assert!(s.closest_point(&Point3::new(0.5, 0.5, 3.0), 1.0).is_none());
        assert!(s.closest_point(&Point3::new(Real::NAN, 0.0, 0.0), 1.0).is_none());
    }

    #[test]
    fn coincident_opposite_faces_are_dropped_as_internal() {
        // Triangle 0 and 1 share corners with opposite winding (the joint of
        // two solids); triangle 2 is the same face again with the first's
        // winding, one unit up, and stays.
        let v = |x: Real, y: Real, z: Real| Point3::new(x, y, z);
        let mesh = TriMesh {
            vertices: vec![v(0., 0., 0.), v(2., 0., 0.), v(0., 2., 0.), v(2., 0., 0.), v(0., 0., 0.), v(0., 2., 0.), v(0., 0., 1.), v(2., 0., 1.), v(0., 2., 1.)],
            triangles: vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]],
        };
        let s = MeshSurface::new(&mesh, 0.5).unwrap();
        assert_eq!(s.internal_face_count(), 2);
        assert_eq!(s.triangle_count(), 1);
        let hit = s.closest_point(&Point3::new(0.5, 0.5, 0.1), 2.0).unwrap();
        assert_eq!(hit.triangle, 2);
        assert!((hit.distance - 0.9).abs() < 1e-12);
    }

    #[test]
    fn bad_meshes_and_spacings_are_refused() {
        let flat = TriMesh { vertices: vec![Point3::origin(); 3], triangles: vec![[0, 1, 2]] };
        assert!(matches!(MeshSurface::new(&flat, 0.5), Err(Error::Degenerate(_))));
        let bad = TriMesh { vertices: vec![Point3::origin(); 3], triangles: vec![[0, 1, 7]] };
        assert!(MeshSurface::new(&bad, 0.5).unwrap_err().to_string().contains("triangle 0"));
        assert!(MeshSurface::new(&flat, 0.0).unwrap_err().to_string().contains("spacing"));
        let big = TriMesh {
            vertices: vec![Point3::origin(), Point3::new(1e4, 0.0, 0.0), Point3::new(0.0, 1e4, 0.0)],
            triangles: vec![[0, 1, 2]],
        };
        assert!(MeshSurface::new(&big, 0.1).unwrap_err().to_string().contains("samples"));
    }
}
