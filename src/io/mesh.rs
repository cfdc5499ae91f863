//! Triangle meshes in and out: Wavefront OBJ and PLY (ASCII and binary
//! little-endian on input; binary little-endian on output).
//!
//! Vertices are written in `f64` (PLY `double`, OBJ with 17 significant
//! digits) so georeferenced models lose no precision. A swept model writes one
//! OBJ group per unit (`g unit_0007`, with its station range in a comment) and
//! a PLY face property `int unit`; a segment-ring model one OBJ group per
//! segment (`g ring_12_segment_3`, its stations and joint angles in a
//! comment) and PLY face properties `int ring`, `int segment`.

use crate::math::Point3;
use crate::mesh::TriMesh;
use crate::io::formats::ply::Scalar as PlyType;
use crate::model::segments::SegmentModel;
use crate::model::Model;
use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Mesh file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
}

impl MeshFormat {
    /// The format named by `path`'s extension (`.obj`, `.ply`, any case).
    ///
    /// # Errors
    /// Any other extension.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("obj") => Ok(MeshFormat::Obj),
            Some("ply") => Ok(MeshFormat::Ply),
            _ => Err(Error::invalid("mesh file", path.display(), "the extension must be .obj or .ply")),
        }
    }
}

/// Writes the swept model, format by extension, atomically.
///
/// # Errors
/// Unknown extension or I/O failure (nothing is left behind).
pub fn write_model(path: &Path, model: &Model) -> Result<()> {
    let mut face_unit = vec![0i32; model.mesh.triangles.len()];
    for u in &model.units {
        face_unit[u.triangles.clone()].fill(u.index as i32);
    }
    let groups: Vec<(String, std::ops::Range<usize>)> = model
        .units
        .iter()
        .map(|u| (format!("unit_{:04} stations {} .. {}", u.index, u.start, u.end), u.triangles.clone()))
        .collect();
    match MeshFormat::from_path(path)? {
        MeshFormat::Obj => write_obj(path, &model.mesh, &groups),
        MeshFormat::Ply => write_ply(path, &model.mesh, &[("unit", &face_unit)]),
    }
}

/// Writes the segment-ring model (module doc), format by extension,
/// atomically.
///
/// # Errors
/// Unknown extension, a ring number beyond a PLY `int`, or I/O failure
/// (nothing is left behind).
pub fn write_segment_model(path: &Path, model: &SegmentModel) -> Result<()> {
    let format = MeshFormat::from_path(path)?;
    let n = model.mesh.triangles.len();
    let (mut ring, mut segment) = (vec![0i32; n], vec![0i32; n]);
    for s in &model.segments {
        let number = i32::try_from(s.ring).map_err(|_| Error::invalid("ring number", s.ring, "a PLY face property `int ring` holds at most 2^31 − 1"))?;
        ring[s.triangles.clone()].fill(number);
        segment[s.triangles.clone()].fill(s.segment as i32);
    }
    let groups: Vec<(String, std::ops::Range<usize>)> = model
        .segments
        .iter()
        .map(|s| (format!("ring_{}_segment_{} stations {} .. {}, angles {} .. {} deg", s.ring, s.segment, s.start, s.end, s.from_deg, s.to_deg), s.triangles.clone()))
        .collect();
    match format {
        MeshFormat::Obj => write_obj(path, &model.mesh, &groups),
        MeshFormat::Ply => write_ply(path, &model.mesh, &[("ring", &ring), ("segment", &segment)]),
    }
}

/// Writes a mesh, format by extension, atomically.
///
/// # Errors
/// Unknown extension or I/O failure.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    match MeshFormat::from_path(path)? {
        MeshFormat::Obj => write_obj(path, mesh, &[]),
        MeshFormat::Ply => write_ply(path, mesh, &[]),
    }
}

fn write_obj(path: &Path, mesh: &TriMesh, groups: &[(String, std::ops::Range<usize>)]) -> Result<()> {
    let io = |e| Error::io(path, e);
    super::write_atomic(path, |w| {
        writeln!(w, "# tunnelscan {}: {} vertices, {} triangles", env!("CARGO_PKG_VERSION"), mesh.vertices.len(), mesh.triangles.len()).map_err(io)?;
        for v in &mesh.vertices {
            writeln!(w, "v {} {} {}", v.x, v.y, v.z).map_err(io)?;
        }
        let face = |w: &mut dyn Write, t: &[u32; 3]| writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        if groups.is_empty() {
            for t in &mesh.triangles {
                face(w, t).map_err(io)?;
            }
        } else {
            for (name, range) in groups {
                let (group, comment) = name.split_once(' ').unwrap_or((name, ""));
                writeln!(w, "# {comment}\ng {group}").map_err(io)?;
                for t in &mesh.triangles[range.clone()] {
                    face(w, t).map_err(io)?;
                }
            }
        }
        Ok(())
    })
}

/// Writes `mesh` as binary PLY with the `int` face properties `face_props`
/// (name, one value per triangle).
fn write_ply(path: &Path, mesh: &TriMesh, face_props: &[(&str, &[i32])]) -> Result<()> {
    let io = |e| Error::io(path, e);
    super::write_atomic(path, |w| {
        let props: String = face_props.iter().map(|(name, _)| format!("property int {name}\n")).collect();
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment tunnelscan {}\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar int vertex_indices\n{props}end_header\n",
            env!("CARGO_PKG_VERSION"),
            mesh.vertices.len(),
            mesh.triangles.len(),
        )
        .map_err(io)?;
        for v in &mesh.vertices {
            for c in [v.x, v.y, v.z] {
                w.write_all(&c.to_le_bytes()).map_err(io)?;
            }
        }
        for (i, t) in mesh.triangles.iter().enumerate() {
            w.write_all(&[3u8]).map_err(io)?;
            for k in t {
                w.write_all(&(*k as i32).to_le_bytes()).map_err(io)?;
            }
            for (_, values) in face_props {
                w.write_all(&values[i].to_le_bytes()).map_err(io)?;
            }
        }
        Ok(())
    })
}

/// Reads an OBJ or PLY mesh (by extension). Polygons are fan-triangulated.
///
/// # Errors
/// Unreadable file, unknown extension, malformed content (named by line for
/// OBJ), out-of-range indices, or a mesh with no triangles.
pub fn read_mesh(path: &Path) -> Result<TriMesh> {
    let mesh = match MeshFormat::from_path(path)? {
        MeshFormat::Obj => parse_obj(&super::read_text(path)?, path)?,
        MeshFormat::Ply => parse_ply(&super::read_input(path)?, path)?,
    };
    if mesh.triangles.is_empty() {
        return Err(Error::parse(path, None, "the mesh has no faces"));
    }
    Ok(mesh)
}

/// Parses OBJ text (`v` and `f` records; other records are ignored).
///
/// # Errors
/// As [`read_mesh`].
pub fn parse_obj(text: &str, path: &Path) -> Result<TriMesh> {
    let mut mesh = TriMesh::default();
    for (i, line) in text.lines().enumerate() {
        let line_no = Some(i as u64 + 1);
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|s| s.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| {
                    Error::parse(path, line_no, format!("bad vertex `{line}`"))
                })?;
                if c.len() != 3 || !c.iter().all(|x| x.is_finite()) {
                    return Err(Error::parse(path, line_no, format!("a vertex needs three finite coordinates: `{line}`")));
                }
                mesh.vertices.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let n = mesh.vertices.len() as i64;
                let idx: Vec<u32> = it
                    .map(|s| {
                        let first = s.split('/').next().unwrap_or("");
                        let k: i64 = first.parse().map_err(|_| Error::parse(path, line_no, format!("bad face index `{s}`")))?;
                        let k = if k < 0 { n + k } else { k - 1 };
                        if k < 0 || k >= n {
                            return Err(Error::parse(path, line_no, format!("face index `{s}` is out of range (1..={n})")));
                        }
                        Ok(k as u32)
                    })
                    .collect::<Result<_>>()?;
                if idx.len() < 3 {
                    return Err(Error::parse(path, line_no, "a face needs at least 3 vertices"));
                }
                for k in 1..idx.len() - 1 {
                    mesh.triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(mesh)
}

#[derive(Debug)]
enum PlyProp {
    Scalar(String, PlyType),
    List(String, PlyType, PlyType),
}

#[derive(Debug)]
struct PlyElement {
    name: String,
    count: usize,
    props: Vec<PlyProp>,
}

/// Parses a PLY file (ASCII or binary little-endian) into its `vertex` x/y/z
/// and `face` vertex index lists; other elements and properties are skipped.
///
/// # Errors
/// As [`read_mesh`].
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<TriMesh> {
    let bad = |m: String| Error::parse(path, None, m);
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .map(|p| p + 11)
        .or_else(|| bytes.windows(12).position(|w| w == b"end_header\r\n").map(|p| p + 12))
        .ok_or_else(|| bad("not a PLY file (no end_header)".into()))?;
    let header = String::from_utf8_lossy(&bytes[..end]);
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(bad("not a PLY file (first line is not `ply`)".into()));
    }
    let mut format = "";
    let mut elements: Vec<PlyElement> = Vec::new();
    for line in lines {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, _] => format = if *f == "ascii" { "ascii" } else if *f == "binary_little_endian" { "le" } else { "other" },
            ["element", name, count] => elements.push(PlyElement {
                name: name.to_string(),
                count: count.parse().map_err(|_| bad(format!("bad element count `{line}`")))?,
                props: Vec::new(),
            }),
            ["property", "list", c, t, name] => {
                let (c, t) = (PlyType::parse(c), PlyType::parse(t));
                let el = elements.last_mut().ok_or_else(|| bad("property before element".into()))?;
                el.props.push(PlyProp::List(name.to_string(), c.ok_or_else(|| bad(format!("bad type in `{line}`")))?, t.ok_or_else(|| bad(format!("bad type in `{line}`")))?));
            }
            ["property", t, name] => {
                let el = elements.last_mut().ok_or_else(|| bad("property before element".into()))?;
                el.props.push(PlyProp::Scalar(name.to_string(), PlyType::parse(t).ok_or_else(|| bad(format!("bad type in `{line}`")))?));
            }
            _ => {}
        }
    }
    if format == "other" || format.is_empty() {
        return Err(bad("only ascii and binary_little_endian PLY are supported".into()));
    }
    let mut mesh = TriMesh::default();
    let mut faces: Vec<Vec<f64>> = Vec::new();
    let body = &bytes[end..];
    let mut ascii = std::str::from_utf8(body).unwrap_or("").split_ascii_whitespace();
    let mut pos = 0usize;
    // Every list entry takes at least one byte (binary) or two (ASCII: a
    // digit and a separator), so a count beyond this is a lie of the header
    // and is refused before anything is allocated.
    let max_entries = if format == "ascii" { body.len() / 2 + 1 } else { body.len() };
    let mut next = |t: PlyType| -> Result<f64> {
        if format == "ascii" {
            ascii.next().and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| bad("truncated or malformed ASCII PLY body".into()))
        } else {
            let n = t.size();
            let b = body.get(pos..pos + n).ok_or_else(|| bad("truncated binary PLY body".into()))?;
            pos += n;
            Ok(t.decode(b, true))
        }
    };
    for el in &elements {
        if el.props.is_empty() {
            if el.name == "vertex" && el.count > 0 {
                return Err(bad("element `vertex` has no x, y, z properties".into()));
            }
            continue;
        }
        for i in 0..el.count {
            let mut xyz = [f64::NAN; 3];
            for prop in &el.props {
                match prop {
                    PlyProp::Scalar(name, t) => {
                        let v = next(*t)?;
                        if el.name == "vertex" {
                            match name.as_str() {
                                "x" => xyz[0] = v,
                                "y" => xyz[1] = v,
                                "z" => xyz[2] = v,
                                _ => {}
                            }
                        }
                    }
                    PlyProp::List(name, ct, it) => {
                        let c = next(*ct)?;
                        if !(c >= 0.0 && c.fract() == 0.0 && c <= max_entries as f64) {
                            return Err(bad(format!(
                                "{} {i}: list `{name}` claims {c} entries, more than the file holds",
                                el.name
                            )));
                        }
                        let count = c as usize;
                        let mut list = Vec::with_capacity(count);
                        for _ in 0..count {
                            list.push(next(*it)?);
                        }
                        if el.name == "face" && (name == "vertex_indices" || name == "vertex_index") {
                            faces.push(list);
                        }
                    }
                }
            }
            if el.name == "vertex" {
                if !xyz.iter().all(|c| c.is_finite()) {
                    return Err(bad(format!("vertex {} lacks finite x, y, z", mesh.vertices.len())));
                }
                mesh.vertices.push(Point3::new(xyz[0], xyz[1], xyz[2]));
            }
        }
    }
    let n = mesh.vertices.len();
    if u32::try_from(n).is_err() {
        return Err(bad(format!("{n} vertices: more than a u32 index can address")));
    }
    for (i, f) in faces.iter().enumerate() {
        if f.len() < 3 {
            return Err(bad(format!("face {i} has fewer than 3 vertices")));
        }
        if let Some(k) = f.iter().find(|&&k| !(k >= 0.0 && k.fract() == 0.0 && k < n as f64)) {
            return Err(bad(format!("face {i}: vertex index {k} is not in 0..{n}")));
        }
        let f: Vec<u32> = f.iter().map(|&k| k as u32).collect();
        for k in 1..f.len() - 1 {
            mesh.triangles.push([f[0], f[k], f[k + 1]]);
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> TriMesh {
        TriMesh {
            vertices: vec![
                Point3::new(500_000.125, 4_000_000.5, 300.25),
                Point3::new(500_001.125, 4_000_000.5, 300.25),
                Point3::new(500_000.125, 4_000_001.5, 300.25),
                Point3::new(500_000.125, 4_000_000.5, 301.25),
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
        }
    }

    #[test]
    fn obj_and_ply_round_trip_exactly() {
        let d = tempfile::tempdir().unwrap();
        for name in ["t.obj", "t.ply"] {
            let p = d.path().join(name);
            write_mesh(&p, &tetra()).unwrap();
            let back = read_mesh(&p).unwrap();
            assert_eq!(back, tetra(), "{name}");
            assert!(back.is_watertight());
        }
    }

    #[test]
    fn ascii_ply_with_quads_and_obj_with_slashes() {
        let ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        let m = parse_ply(ply, Path::new("q.ply")).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        let m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 -1//1\n", Path::new("a.obj")).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn lying_counts_and_negative_indices_are_refused() {
        let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
        let mut b = head.as_bytes().to_vec();
        for _ in 0..9 {
            b.extend_from_slice(&0f32.to_le_bytes());
        }
        let mut huge = b.clone();
        huge.extend_from_slice(&u32::MAX.to_le_bytes());
        let e = parse_ply(&huge, Path::new("h.ply")).unwrap_err().to_string();
        assert!(e.contains("h.ply") && e.contains("face 0") && e.contains("4294967295"), "{e}");
        b.extend_from_slice(&3u32.to_le_bytes());
        for k in [0i32, 1, -1] {
            b.extend_from_slice(&k.to_le_bytes());
        }
        let e = parse_ply(&b, Path::new("n.ply")).unwrap_err().to_string();
        assert!(e.contains("face 0") && e.contains("index -1"), "{e}");
        let none = b"ply\nformat ascii 1.0\nelement junk 18446744073709551615\nend_header\n";
        assert_eq!(parse_ply(none, Path::new("j.ply")).unwrap().vertices.len(), 0);
    }

    #[test]
    fn malformed_files_are_named() {
        let e = parse_obj("v 0 0 0\nf 1 2 3\n", Path::new("a.obj")).unwrap_err().to_string();
        assert!(e.contains("a.obj") && e.contains("line 2"), "{e}");
        let e = parse_ply(b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\nend_header\n\x00", Path::new("b.ply"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.ply") && e.contains("truncated"), "{e}");
        assert!(MeshFormat::from_path(Path::new("m.stl")).is_err());
    }
}
