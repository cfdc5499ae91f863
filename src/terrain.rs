//! The terrain: the external mountain surface as a TIN (paper §2.1, Fig. 11),
//! read from OBJ/PLY by [`crate::io::mesh::read_mesh`], its cut by a section
//! plane (a line in the section's `(u, v)`, drawn with the scan and the BIM
//! cut), and the **cover** at a section: the vertical distance from the
//! extrados crown up to the terrain surface.

use crate::alignment::Frame;
use crate::math::{Point2, Point3, Real};
use crate::mesh::TriMesh;
use crate::profile::Profile;
use crate::section::{cut_mesh_within, Polyline2};
use crate::{Error, Result};

/// A terrain TIN (world coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    mesh: TriMesh,
}

/// The cover above a section's crown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cover {
    /// Terrain found on the vertical through the extrados crown: its height
    /// above the crown (negative if the crown is above the ground), metres.
    Depth(Real),
    /// No terrain triangle lies above or below the crown (off the TIN).
    OffTerrain,
}

impl Cover {
    /// The depth, if terrain was found.
    pub fn depth(&self) -> Option<Real> {
        match self {
            Cover::Depth(d) => Some(*d),
            Cover::OffTerrain => None,
        }
    }
}

impl Terrain {
    /// A terrain from a mesh.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a mesh without triangles or with a
    /// non-finite vertex.
    pub fn new(mesh: TriMesh) -> Result<Terrain> {
        if mesh.triangles.is_empty() {
            return Err(Error::invalid("terrain", "empty mesh", "needs at least one triangle"));
        }
        if let Some((i, _)) = mesh.vertices.iter().enumerate().find(|(_, v)| !v.iter().all(|c| c.is_finite())) {
            return Err(Error::invalid(format!("terrain vertex {}", i + 1), "non-finite", "coordinates must be finite"));
        }
        Ok(Terrain { mesh })
    }

    /// The TIN.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The terrain line in the section: plane ∩ TIN within `extent` of `C(s)`.
    pub fn cut(&self, frame: &Frame, extent: Real) -> Vec<Polyline2> {
        cut_mesh_within(&self.mesh, frame, extent)
    }

    /// The highest terrain height on the vertical through `(x, y)`, if the TIN
    /// covers it (each triangle's plane evaluated by barycentric coordinates in
    /// plan; vertical triangles are skipped).
    pub fn height_at(&self, x: Real, y: Real) -> Option<Real> {
        let mut best: Option<Real> = None;
        for t in 0..self.mesh.triangles.len() {
            let [a, b, c] = self.mesh.triangle(t);
            let (minx, maxx) = (a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x));
            let (miny, maxy) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
            if x < minx || x > maxx || y < miny || y > maxy {
                continue;
            }
            let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            if det.abs() < 1e-12 {
                continue;
            }
            let l1 = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / det;
            let l2 = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / det;
            let eps = -1e-12;
            if l1 < eps || l2 < eps || l1 + l2 > 1.0 - eps {
                continue;
            }
            let z = a.z + l1 * (b.z - a.z) + l2 * (c.z - a.z);
            best = Some(best.map_or(z, |h: Real| h.max(z)));
        }
        best
    }

    /// The cover at a section: terrain height above the extrados crown (the
    /// extrados point straight above the profile centre, `u = 0` for the
    /// template), measured along the world vertical.
    pub fn cover(&self, frame: &Frame, profile: &Profile) -> Cover {
        let crown = extrados_crown(profile);
        let p: Point3 = frame.to_world(crown.x, crown.y);
        match self.height_at(p.x, p.y) {
            Some(z) => Cover::Depth(z - p.z),
            None => Cover::OffTerrain,
        }
    }
}

/// The extrados crown in `(u, v)`: the highest extrados point above the
/// profile's centre (`(0, h + r)` for the template, `(0, c + R + d)` for a
/// circle).
pub fn extrados_crown(profile: &Profile) -> Point2 {
    match profile {
        Profile::Arch(a) => return Point2::new(0.0, a.wall_height + a.arch_radius),
        Profile::Circle(c) => return Point2::new(0.0, c.centre_height + c.outer_radius()),
        Profile::Polyline(_) => {}
    }
    let c = profile.centre();
    let ring = profile.extrados().points(1e-3);
    let n = ring.len();
    let mut best = Point2::new(c.x, Real::NEG_INFINITY);
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if (a.x - c.x) * (b.x - c.x) <= 0.0 && a.x != b.x {
            let t = (c.x - a.x) / (b.x - a.x);
            let v = a.y + t * (b.y - a.y);
            if v > best.y {
                best.y = v;
            }
        }
    }
    if best.y.is_finite() { best } else { c }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_of_a_tilted_triangle_is_its_plane() {
        let mesh = TriMesh {
            vertices: vec![Point3::new(0.0, 0.0, 1.0), Point3::new(10.0, 0.0, 2.0), Point3::new(0.0, 10.0, 3.0)],
            triangles: vec![[0, 1, 2]],
        };
        let t = Terrain::new(mesh).unwrap();
        assert!((t.height_at(2.0, 3.0).unwrap() - (1.0 + 0.2 + 0.6)).abs() < 1e-12);
        assert_eq!(t.height_at(9.0, 9.0), None);
    }

    #[test]
    fn empty_terrain_is_refused() {
        assert!(Terrain::new(TriMesh::default()).unwrap_err().to_string().contains("terrain"));
    }
}
