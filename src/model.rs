//! The BIM sweep (paper §2.3, the four steps of Fig. 3):
//! 1. *information input* — an [`Alignment`], a [`ProfileTable`] and the unit
//!    length `S` ([`SweepOptions`]);
//! 2. *centreline segmentation* — stations `s_k = start + kS`, the last unit
//!    shorter; each section is placed in its local frame (the tangent as the
//!    local Z axis, [`Plane::Normal`]) and its parameters validated;
//! 3. *unit model construction* — each unit lofts its front and rear sections
//!    into a closed, outward-oriented lining solid: extrados, intrados and the
//!    two end caps (the annulus between the rings);
//! 4. *whole model assembly* — the units in order, each keeping its index and
//!    station range.
//!
//! Each unit is its own closed triangle mesh (no vertex is shared between
//! units), so the whole model is watertight exactly when every unit is.
//!
//! A shield tunnel's lining is modelled ring by ring instead, one solid per
//! segment ([`segments`]).

pub mod segments;

use crate::alignment::{Alignment, Plane};
use crate::math::{Point2, Point3, Real};
use crate::mesh::TriMesh;
use crate::profile::{Profile, ProfileTable};
use crate::{Error, Result};
use std::ops::Range;

/// Parameters of [`sweep`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOptions {
    /// Unit length `S` along the stations, metres (paper: 5 m).
    pub unit_length: Real,
    /// Maximum chord error of the tessellated arcs, metres (default 1 mm).
    pub chord_tolerance: Real,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions { unit_length: 5.0, chord_tolerance: 1e-3 }
    }
}

/// One tunnel unit: a closed lining solid between two stations.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    /// 0-based position along the tunnel.
    pub index: usize,
    /// Front section's station.
    pub start: Real,
    /// Rear section's station.
    pub end: Real,
    /// This unit's vertices in [`Model::mesh`].
    pub vertices: Range<usize>,
    /// This unit's triangles in [`Model::mesh`].
    pub triangles: Range<usize>,
}

/// The assembled BIM model.
#[derive(Debug, Clone)]
pub struct Model {
    /// All units' triangles, world coordinates, outward-facing.
    pub mesh: TriMesh,
    /// The units in station order.
    pub units: Vec<Unit>,
    /// Vertices per ring (the same on every section).
    pub ring_len: usize,
}

impl Model {
    /// Total length along the stations.
    pub fn length(&self) -> Real {
        match (self.units.first(), self.units.last()) {
            (Some(a), Some(b)) => b.end - a.start,
            _ => 0.0,
        }
    }

    /// The mesh of one unit alone (vertices re-indexed from 0).
    pub fn unit_mesh(&self, unit: &Unit) -> TriMesh {
        let base = unit.vertices.start as u32;
        TriMesh {
            vertices: self.mesh.vertices[unit.vertices.clone()].to_vec(),
            triangles: self.mesh.triangles[unit.triangles.clone()]
                .iter()
                .map(|t| [t[0] - base, t[1] - base, t[2] - base])
                .collect(),
        }
    }

    /// Triangle ranges of the intrados surface, one per unit (the surface scans
    /// see and registration refines against).
    pub fn intrados_triangles(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        let n = self.ring_len;
        // Per unit the triangles are laid out: extrados (2n), intrados (2n), caps (4n).
        self.units.iter().map(move |u| u.triangles.start + 2 * n..u.triangles.start + 4 * n)
    }

    /// The intrados surface alone, as one mesh holding only its own vertices.
    pub fn intrados_mesh(&self) -> TriMesh {
        let n = self.ring_len;
        let mut out = TriMesh::default();
        for (unit, tris) in self.units.iter().zip(self.intrados_triangles()) {
            // Unit vertex layout: front intrados, front extrados, rear intrados, rear extrados.
            let v0 = unit.vertices.start;
            let base = out.vertices.len() as u32;
            out.vertices.extend_from_slice(&self.mesh.vertices[v0..v0 + n]);
            out.vertices.extend_from_slice(&self.mesh.vertices[v0 + 2 * n..v0 + 3 * n]);
            let remap = |k: u32| {
                let local = k as usize - v0;
                base + if local < n { local as u32 } else { (local - n) as u32 }
            };
            out.triangles.extend(self.mesh.triangles[tris].iter().map(|t| [remap(t[0]), remap(t[1]), remap(t[2])]));
        }
        out
    }
}

/// The most units one model may have (500 km of tunnel in 5 m units): a
/// bound on memory checked before anything is allocated.
pub const MAX_UNITS: usize = 100_000;

/// Unit boundaries `start, start + S, …, end` (the last unit shorter; a final
/// sliver under 1 mm is merged into the previous unit).
///
/// # Errors
/// `S` not finite or ≤ 0, or more than [`MAX_UNITS`] units.
pub fn unit_stations(start: Real, end: Real, unit_length: Real) -> Result<Vec<Real>> {
    if !(unit_length.is_finite() && unit_length > 0.0) {
        return Err(Error::invalid("unit_length", unit_length, "must be > 0 metres"));
    }
    let count = ((end - start) / unit_length).ceil().max(1.0);
    if count.is_nan() || count > MAX_UNITS as Real {
        return Err(Error::invalid(
            "unit_length",
            unit_length,
            format!("gives {count:.3e} units over {:.3e} m of station, more than the limit of {MAX_UNITS}", end - start),
        ));
    }
    let count = count as usize;
    let mut stations: Vec<Real> = (0..count).map(|k| start + k as Real * unit_length).collect();
    if stations.len() > 1 && end - stations[stations.len() - 1] < 1e-3 {
        stations.pop();
    }
    stations.push(end);
    Ok(stations)
}

/// Sweeps `profiles` along `alignment` into the BIM model (module doc).
///
/// # Errors
/// Invalid unit length or chord tolerance; an invalid profile at any unit
/// station (named with the station); a section whose rings change vertex count
/// along the tunnel; a vertical tangent.
///
/// # Examples
/// ```
/// use tunnelscan::alignment::{Alignment, Pile};
/// use tunnelscan::math::Point3;
/// use tunnelscan::model::{sweep, SweepOptions};
/// use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
/// let a = Alignment::new(vec![
///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
///     Pile { station: 12.0, point: Point3::new(12.0, 0.0, 0.0) },
/// ]).unwrap();
/// let m = sweep(&a, &ProfileTable::constant(Profile::Arch(ArchParams::PAPER)), &SweepOptions::default()).unwrap();
/// assert_eq!(m.units.len(), 3);
/// assert!(m.mesh.is_watertight());
/// ```
pub fn sweep(alignment: &Alignment, profiles: &ProfileTable, opts: &SweepOptions) -> Result<Model> {
    if !(opts.chord_tolerance.is_finite() && opts.chord_tolerance > 0.0) {
        return Err(Error::invalid("chord_tolerance", opts.chord_tolerance, "must be > 0 metres"));
    }
    let stations = unit_stations(alignment.start(), alignment.end(), opts.unit_length)?;
    let arc_segments = profiles.arc_segments(opts.chord_tolerance);
    // Step 2: the sections at every unit station, validated.
    let sections: Vec<(Vec<Point3>, Vec<Point3>)> = stations
        .iter()
        .map(|&s| {
            let profile = profiles.at(s);
            let valid = match &profile {
                Profile::Arch(p) => p.validate(),
                Profile::Circle(p) => p.validate(),
                Profile::Polyline(_) => Ok(()),
            };
            valid.map_err(|e| Error::invalid(format!("profile at station {s}"), "", e.to_string()))?;
            let frame = alignment.frame(s, Plane::Normal)?;
            let (inner, outer) = profile.rings(arc_segments);
            let place = |ring: &[Point2]| ring.iter().map(|q| frame.to_world(q.x, q.y)).collect::<Vec<_>>();
            Ok((place(&inner), place(&outer)))
        })
        .collect::<Result<_>>()?;
    let ring_len = sections[0].0.len();
    if let Some((k, _)) = sections.iter().enumerate().find(|(_, s)| s.0.len() != ring_len || s.1.len() != ring_len) {
        return Err(Error::Degenerate(format!(
            "the profile at station {} has a different vertex count from the first section; profiles along one tunnel must share their topology",
            stations[k]
        )));
    }
    // Steps 3 and 4: loft each unit, append in order.
    let mut mesh = TriMesh::default();
    let mut units = Vec::with_capacity(stations.len() - 1);
    for k in 0..stations.len() - 1 {
        let v0 = mesh.vertices.len();
        let t0 = mesh.triangles.len();
        mesh.append(&loft_unit(&sections[k], &sections[k + 1]));
        units.push(Unit {
            index: k,
            start: stations[k],
            end: stations[k + 1],
            vertices: v0..mesh.vertices.len(),
            triangles: t0..mesh.triangles.len(),
        });
    }
    Ok(Model { mesh, units, ring_len })
}

/// Lofts one unit between its front `(intrados, extrados)` rings and its rear
/// rings. Vertex layout: front intrados, front extrados, rear intrados, rear
/// extrados (`n` each). Rings run counter-clockwise in `(u, v)`, and `(u, v, t)`
/// is right-handed, so with `e` the ring direction the outward normal of the
/// extrados is `e × t`, of the intrados `t × e`, of the front cap `−t` and of the
/// rear cap `+t`; every triangle below is wound to match.
fn loft_unit(front: &(Vec<Point3>, Vec<Point3>), rear: &(Vec<Point3>, Vec<Point3>)) -> TriMesh {
    let n = front.0.len();
    let mut vertices = Vec::with_capacity(4 * n);
    vertices.extend_from_slice(&front.0);
    vertices.extend_from_slice(&front.1);
    vertices.extend_from_slice(&rear.0);
    vertices.extend_from_slice(&rear.1);
    let (fi, fe, ri, re) = (0u32, n as u32, 2 * n as u32, 3 * n as u32);
    let mut triangles = Vec::with_capacity(8 * n);
    let next = |k: u32| (k + 1) % n as u32;
    for k in 0..n as u32 {
        let j = next(k);
        triangles.push([fe + k, fe + j, re + j]);
        triangles.push([fe + k, re + j, re + k]);
    }
    for k in 0..n as u32 {
        let j = next(k);
        triangles.push([fi + k, ri + j, fi + j]);
        triangles.push([fi + k, ri + k, ri + j]);
    }
    for k in 0..n as u32 {
        let j = next(k);
        triangles.push([fe + k, fi + j, fe + j]);
        triangles.push([fe + k, fi + k, fi + j]);
    }
    for k in 0..n as u32 {
        let j = next(k);
        triangles.push([re + k, re + j, ri + j]);
        triangles.push([re + k, ri + j, ri + k]);
    }
    TriMesh { vertices, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::profile::ArchParams;

    fn straight(length: Real) -> Alignment {
        Alignment::new(vec![
            Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
            Pile { station: length, point: Point3::new(length, 0.0, 0.0) },
        ])
        .unwrap()
    }

    #[test]
    fn straight_515m_paper_tunnel_has_103_watertight_units_and_exact_volume() {
        let a = straight(515.0);
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let m = sweep(&a, &table, &SweepOptions::default()).unwrap();
        assert_eq!(m.units.len(), 103);
        assert!(m.mesh.is_watertight());
        for u in &m.units {
            assert!(m.unit_mesh(u).is_watertight(), "unit {}", u.index);
            assert!((u.end - u.start - 5.0).abs() < 1e-12);
        }
        let exact = ArchParams::PAPER.lining_area() * 515.0;
        let rel = (m.mesh.volume() - exact).abs() / exact;
        assert!(rel < 0.005, "volume {} vs {exact} ({rel})", m.mesh.volume());
        assert!(m.mesh.volume() > 0.0, "outward orientation");
    }

    #[test]
    fn last_unit_is_shorter() {
        assert_eq!(unit_stations(0.0, 12.0, 5.0).unwrap(), vec![0.0, 5.0, 10.0, 12.0]);
        assert_eq!(unit_stations(0.0, 10.0, 5.0).unwrap(), vec![0.0, 5.0, 10.0]);
        assert_eq!(unit_stations(0.0, 10.0005, 5.0).unwrap(), vec![0.0, 5.0, 10.0005]);
        assert!(unit_stations(0.0, 10.0, 0.0).unwrap_err().to_string().contains("unit_length"));
        assert!(unit_stations(0.0, 10.0, -1.0).is_err());
        let e = unit_stations(0.0, 500.0, 1e-12).unwrap_err().to_string();
        assert!(e.contains("unit_length") && e.contains("100000"), "{e}");
        assert_eq!(unit_stations(0.0, 500_000.0, 5.0).unwrap().len(), MAX_UNITS + 1);
    }

    #[test]
    fn intrados_mesh_lies_on_the_design_intrados() {
        let a = straight(20.0);
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let m = sweep(&a, &table, &SweepOptions::default()).unwrap();
        let intr = m.intrados_mesh();
        assert_eq!(intr.triangles.len(), m.units.len() * 2 * m.ring_len);
        let p = Profile::Arch(ArchParams::PAPER);
        for v in &intr.vertices {
            // Straight along +x: u = y, v = z.
            let dev = p.deviation(&Point2::new(v.y, v.z));
            assert!(dev.abs() < 1e-12, "{v:?} {dev}");
        }
    }

    #[test]
    fn invalid_profile_is_named_with_its_station() {
        let a = straight(20.0);
        let bad = ArchParams { road_width: 9.0, ..ArchParams::PAPER };
        let table = ProfileTable::keyed(vec![(0.0, Profile::Arch(ArchParams::PAPER)), (20.0, Profile::Arch(bad))]).unwrap();
        let e = sweep(&a, &table, &SweepOptions::default()).unwrap_err().to_string();
        assert!(e.contains("station") && e.contains("road_width"), "{e}");
    }

    #[test]
    fn circle_tunnel_units_are_closed_annuli_of_the_closed_form_volume() {
        use crate::profile::{arc_segments, CircleParams};
        use std::f64::consts::{PI, TAU};
        let c = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.2, invert: Some(-1.9) };
        let (r, e, len, tol) = (c.radius, c.outer_radius(), 30.0, 1e-3);
        let table = ProfileTable::constant(Profile::Circle(c));
        let m = sweep(&straight(len), &table, &SweepOptions { unit_length: 5.0, chord_tolerance: tol }).unwrap();
        assert_eq!(m.units.len(), 6);
        assert!(m.mesh.is_watertight());
        assert!(m.units.iter().all(|u| m.unit_mesh(u).is_watertight()));
        // The rings are regular n-gons inscribed in both circles: each encloses
        // (n/2) ρ² sin(2π/n), within 2πρ·tol of πρ² (the chord tolerance).
        let n = arc_segments(e, TAU, tol);
        assert_eq!(m.ring_len, n);
        let polygons = 0.5 * n as Real * (2.0 * PI / n as Real).sin() * (e * e - r * r) * len;
        assert!((m.mesh.volume() - polygons).abs() < 1e-9 * polygons, "{} vs {polygons}", m.mesh.volume());
        let exact = c.lining_area() * len;
        assert!((m.mesh.volume() - exact).abs() <= TAU * (r + e) * tol * len, "{} vs {exact}", m.mesh.volume());
        assert!(m.mesh.volume() > 0.0, "outward orientation");
        for v in &m.intrados_mesh().vertices {
            assert!(Profile::Circle(c).deviation(&Point2::new(v.y, v.z)).abs() < 1e-12, "{v:?}");
        }
    }
}
