//! Profile files: `PROFILE.toml` and the `u v` vertex files it may point to.
//!
//! ```toml
//! kind = "straight-wall-arch"   # the default
//! wall_height = 1.56            # h, metres (defaults: the paper's values)
//! arch_radius = 4.2             # r
//! road_width = 7.0              # l
//! lining_thickness = 0.2        # d
//!
//! [[at]]                        # optional: parameters keyed by station,
//! station = 250.0               # interpolated linearly between keys;
//! wall_height = 1.8             # unnamed keys take the top-level values
//! ```
//!
//! or a user-drawn intrados:
//!
//! ```toml
//! kind = "polyline"
//! file = "design_curve.txt"     # `u v` per line, '#' comments; relative to this file
//! lining_thickness = 0.3        # extrados = intrados offset outward by this
//! origin = [10.99, 0.52]        # file coordinates of the road centre (subtracted)
//! order = "auto"                # "as-is", "angle" (sort about the centroid) or "auto"
//! ```
//!
//! or a circular shield-tunnel lining (DESIGN.md "Shield tunnels"):
//!
//! ```toml
//! kind = "circle"
//! radius = 2.75                 # R, intrados radius, metres (required)
//! lining_thickness = 0.3        # d, segment thickness (required)
//! centre_height = 0.0           # v of the circle's centre above the alignment (default 0)
//! invert = -2.0                 # optional: v of a flat track bed inside the circle
//!
//! [[at]]                        # optional, as for the arch: keyed by station,
//! station = 250.0               # interpolated linearly; unnamed keys take the
//! radius = 2.8                  # top-level values
//! ```
//!
//! Every profile read must surround the centreline (`surrounds_centreline`):
//! the section origin (0, 0) and the profile's centre inside the intrados or
//! within [`CENTRELINE_TOLERANCE`] of it.

use crate::math::{Point2, Real};
use crate::profile::{ArchParams, CircleParams, PolylineProfile, Profile, ProfileTable};
use crate::{Error, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    kind: Option<String>,
    wall_height: Option<Real>,
    arch_radius: Option<Real>,
    road_width: Option<Real>,
    lining_thickness: Option<Real>,
    radius: Option<Real>,
    centre_height: Option<Real>,
    invert: Option<Real>,
    file: Option<PathBuf>,
    origin: Option<[Real; 2]>,
    order: Option<String>,
    #[serde(default)]
    at: Vec<AtTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AtTable {
    station: Real,
    wall_height: Option<Real>,
    arch_radius: Option<Real>,
    road_width: Option<Real>,
    lining_thickness: Option<Real>,
    radius: Option<Real>,
    centre_height: Option<Real>,
    invert: Option<Real>,
}

/// How the vertices of a drawn profile are ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexOrder {
    /// Use the file's order.
    AsIs,
    /// Sort by polar angle about the centroid (digitised point sets).
    Angle,
    /// The file's order if it makes a simple polygon, else by angle.
    Auto,
}

/// The profile table of a profile file ([`read_profile`]), or the paper's
/// straight-wall arch ([`ArchParams::PAPER`]) when none is given: how every
/// command and the project file read `profile`.
///
/// # Errors
/// Those of [`read_profile`].
pub fn read_profiles(path: Option<&Path>) -> Result<ProfileTable> {
    match path {
        Some(p) => read_profile(p),
        None => Ok(ProfileTable::constant(Profile::Arch(ArchParams::PAPER))),
    }
}

/// Reads a profile TOML file into a table of profiles by station, each of
/// which must surround the centreline ([`CENTRELINE_TOLERANCE`]).
///
/// # Errors
/// Unreadable file, TOML syntax, an unknown key or kind, invalid parameters
/// (named, with the `[[at]]` entry when it is one), a bad vertex file, or a
/// profile lying beside the centreline (the message says how far and where).
pub fn read_profile(path: &Path) -> Result<ProfileTable> {
    let table = parse_profile(path)?;
    for p in table.profiles() {
        surrounds_centreline(p).map_err(|m| Error::parse(path, None, m))?;
    }
    Ok(table)
}

/// How far outside the intrados the centreline point (0, 0) and the
/// profile's centre may lie, metres: the section origin is the road centre
/// on the road surface, which for the arch (and a drawn profile whose
/// `origin` is its road centre) is on the intrados floor, so "on it" must
/// pass, with room for a digitised floor.
pub const CENTRELINE_TOLERANCE: Real = 1e-3;

/// The rule that a design profile surrounds the centreline: the section
/// origin (0, 0) — the centreline point — and the profile's centre (the
/// point angles are measured about: the arch's `(0, h)`, a drawn profile's
/// centroid) both lie inside the intrados or within
/// [`CENTRELINE_TOLERANCE`] of it. A profile failing it lies beside the
/// alignment (typically a drawn profile whose `origin` was not set to the
/// road centre, or was set in other units); `Err` says which point is how
/// far outside and where the intrados is.
fn surrounds_centreline(p: &Profile) -> std::result::Result<(), String> {
    let intrados = p.intrados();
    let centre = p.centre();
    for (what, q) in [("the centreline point (0, 0) of the section", Point2::origin()), ("the profile's centre", centre)] {
        let d = p.deviation(&q);
        if d.is_nan() || d > CENTRELINE_TOLERANCE {
            let (mut lo, mut hi) = (Point2::new(Real::INFINITY, Real::INFINITY), Point2::new(Real::NEG_INFINITY, Real::NEG_INFINITY));
            for v in intrados.points(0.01) {
                lo = lo.inf(&v);
                hi = hi.sup(&v);
            }
            return Err(format!(
                "the design intrados does not surround the centreline: {what}, ({:.3}, {:.3}), is {d:.3} m outside it \
                 (the intrados spans u {:.3} .. {:.3}, v {:.3} .. {:.3}); a drawn profile's `origin` must be the file \
                 coordinates of the road centre",
                q.x, q.y, lo.x, hi.x, lo.y, hi.y
            ));
        }
    }
    Ok(())
}

/// [`read_profile`] without the centreline rule.
fn parse_profile(path: &Path) -> Result<ProfileTable> {
    let text = super::read_text(path)?;
    let file: ProfileFile = toml::from_str(&text).map_err(|e| Error::parse(path, line_of(&text, e.span()), e.message().to_string()))?;
    let named = |e: Error| Error::parse(path, None, e.to_string());
    match file.kind.as_deref().unwrap_or("straight-wall-arch") {
        "straight-wall-arch" => {
            only_for(path, &file, "straight-wall-arch")?;
            let d = ArchParams::PAPER;
            let base = ArchParams {
                wall_height: file.wall_height.unwrap_or(d.wall_height),
                arch_radius: file.arch_radius.unwrap_or(d.arch_radius),
                road_width: file.road_width.unwrap_or(d.road_width),
                lining_thickness: file.lining_thickness.unwrap_or(d.lining_thickness),
            };
            base.validate().map_err(named)?;
            plausible(&base).map_err(|m| Error::parse(path, None, m))?;
            if file.at.is_empty() {
                return Ok(ProfileTable::constant(Profile::Arch(base)));
            }
            let keys = file
                .at
                .iter()
                .enumerate()
                .map(|(i, at)| {
                    let p = ArchParams {
                        wall_height: at.wall_height.unwrap_or(base.wall_height),
                        arch_radius: at.arch_radius.unwrap_or(base.arch_radius),
                        road_width: at.road_width.unwrap_or(base.road_width),
                        lining_thickness: at.lining_thickness.unwrap_or(base.lining_thickness),
                    };
                    p.validate().map_err(|e| e.to_string()).and_then(|()| plausible(&p)).map_err(|e| {
                        Error::parse(path, None, format!("[[at]] entry {} (station {}): {e}", i + 1, at.station))
                    })?;
                    Ok((at.station, Profile::Arch(p)))
                })
                .collect::<Result<Vec<_>>>()?;
            ProfileTable::keyed(keys).map_err(named)
        }
        "polyline" => {
            only_for(path, &file, "polyline")?;
            let rel = file.file.ok_or_else(|| Error::parse(path, None, "kind = \"polyline\" needs `file = \"…\"` (u v vertices)"))?;
            let vertex_path = path.parent().map(|d| d.join(&rel)).unwrap_or(rel);
            let order = match file.order.as_deref().unwrap_or("auto") {
                "as-is" => VertexOrder::AsIs,
                "angle" => VertexOrder::Angle,
                "auto" => VertexOrder::Auto,
                other => return Err(Error::parse(path, None, format!("order = \"{other}\": expected \"as-is\", \"angle\" or \"auto\""))),
            };
            let [u0, v0] = file.origin.unwrap_or([0.0, 0.0]);
            let mut vertices = read_vertices(&vertex_path)?;
            for p in &mut vertices {
                *p -= crate::math::Vector2::new(u0, v0);
            }
            let vertices = order_vertices(vertices, order);
            let thickness = file.lining_thickness.unwrap_or(ArchParams::PAPER.lining_thickness);
            let p = PolylineProfile::new(vertices, thickness).map_err(|e| Error::parse(&vertex_path, None, e.to_string()))?;
            Ok(ProfileTable::constant(Profile::Polyline(p)))
        }
        "circle" => {
            only_for(path, &file, "circle")?;
            let need = |key: &str, v: Option<Real>| v.ok_or_else(|| Error::parse(path, None, format!("kind = \"circle\" needs `{key} = …` (metres)")));
            let base = CircleParams {
                radius: need("radius", file.radius)?,
                lining_thickness: need("lining_thickness", file.lining_thickness)?,
                centre_height: file.centre_height.unwrap_or(0.0),
                invert: file.invert,
            };
            base.validate().map_err(named)?;
            plausible_circle(&base).map_err(|m| Error::parse(path, None, m))?;
            if file.at.is_empty() {
                return Ok(ProfileTable::constant(Profile::Circle(base)));
            }
            let keys = file
                .at
                .iter()
                .enumerate()
                .map(|(i, at)| {
                    let entry = |m: String| Error::parse(path, None, format!("[[at]] entry {} (station {}): {m}", i + 1, at.station));
                    let p = CircleParams {
                        radius: at.radius.unwrap_or(base.radius),
                        lining_thickness: at.lining_thickness.unwrap_or(base.lining_thickness),
                        centre_height: at.centre_height.unwrap_or(base.centre_height),
                        invert: at.invert.or(base.invert),
                    };
                    p.validate().map_err(|e| e.to_string()).and_then(|()| plausible_circle(&p)).map_err(entry)?;
                    Ok((at.station, Profile::Circle(p)))
                })
                .collect::<Result<Vec<_>>>()?;
            ProfileTable::keyed(keys).map_err(named)
        }
        other => Err(Error::parse(path, None, format!("kind = \"{other}\": expected \"straight-wall-arch\", \"polyline\" or \"circle\""))),
    }
}

/// Refuses the keys (top level and `[[at]]`) that belong to another kind
/// than `kind`, naming the key and the kind it is for.
fn only_for(path: &Path, f: &ProfileFile, kind: &str) -> Result<()> {
    const ARCH: &str = "straight-wall-arch";
    const CIRCLE: &str = "circle";
    let at = |pick: fn(&AtTable) -> bool| f.at.iter().any(pick);
    let keys = [
        ("wall_height", f.wall_height.is_some(), ARCH),
        ("arch_radius", f.arch_radius.is_some(), ARCH),
        ("road_width", f.road_width.is_some(), ARCH),
        ("radius", f.radius.is_some(), CIRCLE),
        ("centre_height", f.centre_height.is_some(), CIRCLE),
        ("invert", f.invert.is_some(), CIRCLE),
        ("file", f.file.is_some(), "polyline"),
        ("origin", f.origin.is_some(), "polyline"),
        ("order", f.order.is_some(), "polyline"),
        ("[[at]] wall_height", at(|a| a.wall_height.is_some()), ARCH),
        ("[[at]] arch_radius", at(|a| a.arch_radius.is_some()), ARCH),
        ("[[at]] road_width", at(|a| a.road_width.is_some()), ARCH),
        ("[[at]] radius", at(|a| a.radius.is_some()), CIRCLE),
        ("[[at]] centre_height", at(|a| a.centre_height.is_some()), CIRCLE),
        ("[[at]] invert", at(|a| a.invert.is_some()), CIRCLE),
    ];
    if let Some((key, _, owner)) = keys.iter().find(|(_, set, owner)| *set && *owner != kind) {
        return Err(Error::parse(path, None, format!("`{key}` is only for kind = \"{owner}\"")));
    }
    if kind == "polyline" && !f.at.is_empty() {
        return Err(Error::parse(path, None, "`[[at]]` is only for kind = \"straight-wall-arch\" or \"circle\" (a drawn profile does not interpolate)"));
    }
    Ok(())
}

fn line_of(text: &str, span: Option<std::ops::Range<usize>>) -> Option<u64> {
    span.map(|s| text[..s.start.min(text.len())].matches('\n').count() as u64 + 1)
}

/// The largest arch dimension accepted, metres (ten times the widest
/// caverns): beyond it a value is a unit slip, and its tessellation would
/// not hold the chord tolerance.
pub const MAX_ARCH_DIMENSION: Real = 1000.0;

fn plausible(p: &ArchParams) -> std::result::Result<(), String> {
    let dims = [("wall_height", p.wall_height), ("arch_radius", p.arch_radius), ("road_width", p.road_width), ("lining_thickness", p.lining_thickness)];
    match dims.iter().find(|(_, v)| *v > MAX_ARCH_DIMENSION) {
        Some((name, v)) => Err(format!("{name} = {v} m is more than {MAX_ARCH_DIMENSION} m (not a plausible tunnel dimension)")),
        None => Ok(()),
    }
}

fn plausible_circle(p: &CircleParams) -> std::result::Result<(), String> {
    let dims = [("radius", p.radius), ("lining_thickness", p.lining_thickness), ("centre_height", p.centre_height.abs())];
    match dims.iter().find(|(_, v)| *v > MAX_ARCH_DIMENSION) {
        Some((name, v)) => Err(format!("{name} = {v} m is more than {MAX_ARCH_DIMENSION} m (not a plausible tunnel dimension)")),
        None => Ok(()),
    }
}

/// The most vertices a profile polyline may have: 2.5 times a 100 000-vertex
/// CAD export. Its checks are O(n log n), but each deviation query is O(n),
/// and `tunnelscan profile` at 100 000 takes 0.7 s of CPU and 190 MB (its
/// JSON and SVG list every vertex).
pub const MAX_VERTICES: usize = 250_000;

/// Reads `u v` vertices (whitespace- or comma-separated), skipping blank lines
/// and `#` comments (which may be in any encoding).
///
/// # Errors
/// Unreadable file, a line that is not two finite numbers (named by line), or
/// more than [`MAX_VERTICES`] vertices.
pub fn read_vertices(path: &Path) -> Result<Vec<Point2>> {
    let text = super::read_text(path)?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let nums: Vec<&str> = line.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()).collect();
        let parse = |s: &str| s.parse::<Real>().ok().filter(|v| v.is_finite());
        match nums.as_slice() {
            [u, v] => match (parse(u), parse(v)) {
                _ if out.len() == MAX_VERTICES => {
                    return Err(Error::parse(path, Some(i as u64 + 1), format!("more than {MAX_VERTICES} vertices (the limit of a profile polyline)")))
                }
                (Some(u), Some(v)) => out.push(Point2::new(u, v)),
                _ => return Err(Error::parse(path, Some(i as u64 + 1), format!("`{line}` is not two finite numbers `u v`"))),
            },
            _ => return Err(Error::parse(path, Some(i as u64 + 1), format!("expected `u v`, found `{line}`"))),
        }
    }
    Ok(out)
}

/// Orders vertices as asked (see [`VertexOrder`]).
pub fn order_vertices(mut vertices: Vec<Point2>, order: VertexOrder) -> Vec<Point2> {
    let sort = match order {
        VertexOrder::AsIs => false,
        VertexOrder::Angle => true,
        VertexOrder::Auto => !crate::profile::is_simple_polygon(&vertices),
    };
    if sort && !vertices.is_empty() {
        let n = vertices.len() as Real;
        let c = vertices.iter().fold(crate::math::Vector2::zeros(), |acc, p| acc + p.coords) / n;
        vertices.sort_by(|a, b| {
            let ta = (a.y - c.y).atan2(a.x - c.x);
            let tb = (b.y - c.y).atan2(b.x - c.x);
            ta.total_cmp(&tb).then((a - Point2::from(c)).norm_squared().total_cmp(&(b - Point2::from(c)).norm_squared()))
        });
    }
    vertices
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn defaults_are_the_paper_template() {
        let d = tempfile::tempdir().unwrap();
        let t = read_profile(&write(d.path(), "p.toml", "")).unwrap();
        assert_eq!(t.at(0.0), Profile::Arch(ArchParams::PAPER));
    }

    #[test]
    fn at_tables_override_and_interpolate() {
        let d = tempfile::tempdir().unwrap();
        let t = read_profile(&write(
            d.path(),
            "p.toml",
            "wall_height = 1.5\n[[at]]\nstation = 0\n[[at]]\nstation = 100\nwall_height = 2.5\n",
        ))
        .unwrap();
        let Profile::Arch(p) = t.at(50.0) else { panic!() };
        assert!((p.wall_height - 2.0).abs() < 1e-12 && p.arch_radius == 4.2);
    }

    #[test]
    fn bad_keys_and_values_are_named() {
        let d = tempfile::tempdir().unwrap();
        let e = read_profile(&write(d.path(), "a.toml", "arch_radius = 4.2\nlining_thickness = 4.2\n")).unwrap_err().to_string();
        assert!(e.contains("a.toml") && e.contains("lining_thickness"), "{e}");
        let e = read_profile(&write(d.path(), "b.toml", "wall_hieght = 1\n")).unwrap_err().to_string();
        assert!(e.contains("b.toml") && e.contains("wall_hieght"), "{e}");
        let e = read_profile(&write(d.path(), "c.toml", "kind = \"ellipse\"\n")).unwrap_err().to_string();
        assert!(e.contains("ellipse") && e.contains("circle"), "{e}");
        let e = read_profile(&write(d.path(), "e.toml", "road_width = 9\n")).unwrap_err().to_string();
        assert!(e.contains("road_width"), "{e}");
    }

    #[test]
    fn polyline_profile_reads_vertices_relative_to_the_toml() {
        let d = tempfile::tempdir().unwrap();
        write(d.path(), "v.txt", "# a square, unordered\n12 0\n8 0\n12 4\n8 4\n");
        let t = read_profile(&write(d.path(), "p.toml", "kind = \"polyline\"\nfile = \"v.txt\"\norigin = [10, 0]\nlining_thickness = 0.5\n"))
            .unwrap();
        let p = t.at(0.0);
        assert!((p.intrados().area() - 16.0).abs() < 1e-12);
        assert!((p.deviation(&Point2::new(0.0, 4.25)) - 0.25).abs() < 1e-12);
        let e = read_vertices(&write(d.path(), "bad.txt", "1 2\n3\n")).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
    }

    #[test]
    fn circle_profile_reads_defaults_and_interpolates_at_tables() {
        let d = tempfile::tempdir().unwrap();
        let t = read_profile(&write(d.path(), "c.toml", "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\n")).unwrap();
        assert_eq!(t.at(0.0), Profile::Circle(CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: None }));
        let text = "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ncentre_height = 0.5\ninvert = -1.5\n\
                    [[at]]\nstation = 0\n[[at]]\nstation = 100\nradius = 2.95\ninvert = -1.7\n";
        let t = read_profile(&write(d.path(), "k.toml", text)).unwrap();
        let Profile::Circle(p) = t.at(50.0) else { panic!() };
        assert!((p.radius - 2.85).abs() < 1e-12 && p.lining_thickness == 0.3 && p.centre_height == 0.5);
        assert!((p.invert.unwrap() + 1.6).abs() < 1e-12);
    }

    #[test]
    fn circle_profile_errors_name_the_key() {
        let d = tempfile::tempdir().unwrap();
        let cases = [
            ("kind = \"circle\"\nlining_thickness = 0.3\n", "radius"),
            ("kind = \"circle\"\nradius = 2.75\n", "lining_thickness"),
            ("kind = \"circle\"\nradius = 0\nlining_thickness = 0.3\n", "radius"),
            ("kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ninvert = 0.1\n", "invert"),
            ("kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\nwall_height = 1\n", "wall_height"),
            ("kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\nfile = \"v.txt\"\n", "file"),
            ("kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\n[[at]]\nstation = 1\nroad_width = 5\n", "road_width"),
            ("kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\n[[at]]\nstation = 1\ninvert = -9\n", "entry 1"),
            ("kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\n[[at]]\nstation = 1\n[[at]]\nstation = 2\ninvert = -1\n", "invert"),
            ("kind = \"circle\"\nradius = 2000\nlining_thickness = 0.3\n", "radius"),
            ("radius = 2.75\n", "radius"),
            ("kind = \"polyline\"\nfile = \"v.txt\"\ninvert = -1\n", "invert"),
        ];
        for (i, (text, key)) in cases.iter().enumerate() {
            let name = format!("e{i}.toml");
            let e = read_profile(&write(d.path(), &name, text)).unwrap_err().to_string();
            assert!(e.contains(&name) && e.contains(key), "{text}: {e}");
        }
    }
}
