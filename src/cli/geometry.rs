//! `tunnelscan model | locate | frame | profile`: the centreline and BIM sweep.

use anyhow::Context;
use serde_json::json;
use std::path::PathBuf;
use tunnelscan::alignment::Plane;
use tunnelscan::io;
use tunnelscan::math::Point3;
use tunnelscan::io::ifc_export::Lining;
use tunnelscan::model::segments::sweep_segments;
use tunnelscan::model::{sweep, SweepOptions};
use tunnelscan::profile::Profile;

/// Sweep the design profile along the centreline into the BIM lining model.
///
/// Splits the centreline into units of length S along the stations (the last
/// unit shorter), places the front and rear sections of each unit normal to the
/// tangent, lofts each into a closed lining solid (intrados, extrados, end
/// caps) and writes the whole model: a mesh (OBJ, PLY) or an IFC 4.3 file
/// (IFC4X3_ADD2) with one IfcBuiltElement per unit (closed triangulated face
/// set, property set Tunnelscan_LiningUnit with unit index, stations and
/// profile parameters) and the centreline as an IfcAlignment (an axis
/// polyline within 0.1 mm, plus the horizontal and vertical design segments
/// when --alignment is a LandXML or IFC design file), the units relative to a
/// site placed at the centreline's first point so georeferenced coordinates
/// keep their precision. Prints {"units","length","vertices","triangles","volume","watertight"}.
///
/// With a ring layout (--ring-width and --first-station, or --rings) and a
/// circle profile, a shield tunnel's segment rings instead of units: one
/// closed solid per segment per ring, the annulus sector between its two
/// joints (--joints-deg, rotated by the ring's key_deg; without joints the
/// whole ring) from the intrados R to R + lining_thickness, between the ring's
/// faces, swept along the alignment within --chord-tolerance; the track bed is
/// not part of a ring. OBJ groups `ring_<n>_segment_<k>`, PLY face properties
/// `ring` and `segment`, IFC one IfcElementAssembly per ring aggregating one
/// IfcBuiltElement per segment (names, tags and property sets with ring and
/// segment numbers). Rings of the layout beyond the alignment's stations are
/// left out and listed. Prints {"rings","segments","length","vertices",
/// "triangles","volume","watertight","outside_rings"}.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan model --piles piles.csv --unit-length 5 --out tunnel.ply\n  tunnelscan model --alignment design.xml --unit-length 5 --out tunnel.ifc\n  tunnelscan model --alignment axis.xml --profile circle.toml --ring-width 1.2 --first-station 100 --joints-deg 0,60,120,180,240,300 --out rings.ifc")]
pub struct ModelArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch h=1.56 r=4.2 l=7.0 d=0.2;
    /// arch dimensions at most 1000 m, polylines at most 250000 vertices).
    #[arg(long, value_name = "PROFILE.toml")]
    profile: Option<PathBuf>,
    /// Unit length S along the stations, metres (at most 100000 units per model).
    #[arg(long, value_name = "S", default_value_t = SweepOptions::default().unit_length)]
    unit_length: f64,
    /// Maximum chord error of tessellated arcs, metres (an arc gets at most
    /// 4096 chords, so a huge radius is tessellated coarser, never refused).
    #[arg(long, value_name = "M", default_value_t = SweepOptions::default().chord_tolerance)]
    chord_tolerance: f64,
    #[command(flatten)]
    layout: super::ring_layout::RingLayoutArgs,
    /// Output by extension: `.obj` (one group per unit), `.ply` (binary, face
    /// property `unit`) or `.ifc` (IFC 4.3, one element per unit; project name
    /// = the file stem).
    #[arg(long, value_name = "M.obj|M.ply|M.ifc")]
    out: PathBuf,
}

/// Locate a 3D point: its station, lateral and vertical offsets, and distance
/// from the centreline.
///
/// The station is the one whose section plane holds the point; `lateral` is
/// positive to the left looking towards increasing station, `vertical` is
/// along the section's up axis. Prints {"station","lateral","vertical","distance"}.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  tunnelscan locate --piles piles.csv --point 1034.2,2088.9,312.5")]
pub struct LocateArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// The point, `X,Y,Z` in the piles' coordinate system.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    point: String,
    /// Cutting plane: `normal` (to the tangent, the paper's) or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
}

/// Print the section frame at a station: the centreline point, the unit
/// tangent, the lateral axis (horizontal, pointing left) and the up axis.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  tunnelscan frame --piles piles.csv --at 250")]
pub struct FrameArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Station, metres.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    at: f64,
    /// Cutting plane: `normal` or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
}

/// Draw the design profile with its adaptive points and dimensions as SVG, to
/// check the parameters by eye; prints the parameters, areas and points as JSON.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  tunnelscan profile --profile profile.toml --svg profile.svg")]
pub struct ProfileArgs {
    /// Profile TOML (default: the paper's straight-wall arch; arch dimensions
    /// at most 1000 m, polylines at most 250000 vertices).
    #[arg(long, value_name = "PROFILE.toml")]
    profile: Option<PathBuf>,
    /// Station whose profile to draw, when the profile varies along the tunnel.
    #[arg(long, value_name = "S", default_value_t = 0.0, allow_hyphen_values = true)]
    at: f64,
    /// Output SVG.
    #[arg(long, value_name = "OUT.svg")]
    svg: PathBuf,
}

fn parse_plane(s: &str) -> anyhow::Result<Plane> {
    Ok(s.parse::<Plane>()?)
}

pub fn model(a: ModelArgs) -> anyhow::Result<()> {
    super::check_outputs(
        &[("--alignment", Some(&a.centreline.alignment)), ("--profile", a.profile.as_ref()), ("--rings", a.layout.rings.as_ref())],
        &[("--out", &a.out)],
    )?;
    anyhow::ensure!(
        io::ifc_export::is_ifc_path(&a.out) || io::mesh::MeshFormat::from_path(&a.out).is_ok(),
        "--out {}: the extension must be .obj, .ply or .ifc",
        a.out.display()
    );
    let imported = a.centreline.load()?;
    let alignment = &imported.alignment;
    let profiles = super::load_profiles(a.profile.as_deref())?;
    let name = a.out.file_stem().map_or_else(|| "Tunnel".into(), |n| n.to_string_lossy().into_owned());
    let ifc_opts = io::ifc_export::IfcOptions { project_name: name, ..Default::default() };
    let l = &a.layout;
    if l.ring_width.is_some() || l.first_station.is_some() || l.rings.is_some() {
        let layout = l.layout(alignment)?;
        let m = sweep_segments(alignment, &profiles, &layout, a.chord_tolerance)?;
        if io::ifc_export::is_ifc_path(&a.out) {
            io::ifc_export::write_ifc(&a.out, Lining::Segments(&m), alignment, imported.layout.as_ref(), &ifc_opts)
        } else {
            io::mesh::write_segment_model(&a.out, &m)
        }
        .with_context(|| format!("writing {}", a.out.display()))?;
        return super::print_json(&json!({
            "rings": m.rings(),
            "segments": m.segments.len(),
            "length": m.length(),
            "vertices": m.mesh.vertices.len(),
            "triangles": m.mesh.triangles.len(),
            "volume": m.mesh.volume(),
            "watertight": m.mesh.is_watertight(),
            "outside_rings": m.outside,
        }));
    }
    anyhow::ensure!(l.joints_deg.is_empty(), "--joints-deg needs a ring layout: --ring-width W --first-station S, or --rings R.csv");
    let opts = SweepOptions { unit_length: a.unit_length, chord_tolerance: a.chord_tolerance };
    let m = sweep(alignment, &profiles, &opts)?;
    if io::ifc_export::is_ifc_path(&a.out) {
        io::ifc_export::write_ifc(&a.out, Lining::Units(&m, &profiles), alignment, imported.layout.as_ref(), &ifc_opts)
    } else {
        io::mesh::write_model(&a.out, &m)
    }
    .with_context(|| format!("writing {}", a.out.display()))?;
    super::print_json(&json!({
        "units": m.units.len(),
        "length": m.length(),
        "vertices": m.mesh.vertices.len(),
        "triangles": m.mesh.triangles.len(),
        "volume": m.mesh.volume(),
        "watertight": m.mesh.is_watertight(),
    }))
}

pub fn locate(a: LocateArgs) -> anyhow::Result<()> {
    let c: Vec<f64> = a
        .point
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()
        .filter(|c: &Vec<f64>| c.len() == 3 && c.iter().all(|x| x.is_finite()))
        .with_context(|| format!("--point `{}`: expected three finite numbers X,Y,Z", a.point))?;
    let alignment = a.centreline.alignment()?;
    let loc = alignment.locate(&Point3::new(c[0], c[1], c[2]), parse_plane(&a.plane)?)?;
    super::print_json(&json!({
        "station": loc.station,
        "lateral": loc.lateral,
        "vertical": loc.vertical,
        "distance": loc.distance,
    }))
}

pub fn frame(a: FrameArgs) -> anyhow::Result<()> {
    let alignment = a.centreline.alignment()?;
    let f = alignment.frame(a.at, parse_plane(&a.plane)?)?;
    let v = |v: &nalgebra::Vector3<f64>| json!([v.x, v.y, v.z]);
    super::print_json(&json!({
        "station": f.station,
        "point": [f.origin.x, f.origin.y, f.origin.z],
        "tangent": v(&f.tangent),
        "lateral_axis": v(&f.lateral),
        "up_axis": v(&f.up),
        "normal": v(&f.normal),
    }))
}

pub fn profile(a: ProfileArgs) -> anyhow::Result<()> {
    super::check_outputs(&[("--profile", a.profile.as_ref())], &[("--svg", &a.svg)])?;
    let table = super::load_profiles(a.profile.as_deref())?;
    let p = table.at(a.at);
    let svg = tunnelscan::svg::profile_drawing(&p);
    io::write_atomic(&a.svg, |w| {
        use std::io::Write;
        w.write_all(svg.as_bytes()).map_err(|e| tunnelscan::Error::io(&a.svg, e))
    })?;
    let params = match &p {
        Profile::Arch(ap) => serde_json::to_value(ap)?,
        Profile::Polyline(pl) => json!({"kind": "polyline", "vertices": pl.intrados_vertices().len(), "lining_thickness": pl.thickness()}),
        Profile::Circle(cp) => json!({"kind": "circle", "radius": cp.radius, "lining_thickness": cp.lining_thickness, "centre_height": cp.centre_height, "invert": cp.invert}),
    };
    super::print_json(&json!({
        "station": a.at,
        "parameters": params,
        "intrados_area": p.intrados().area(),
        "extrados_area": p.extrados().area(),
        "lining_area": p.lining_area(),
        "adaptive_points": serde_json::to_value(p.adaptive_points())?,
    }))
}
