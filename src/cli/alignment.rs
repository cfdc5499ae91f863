//! `tunnelscan alignment`: what a centreline file holds (JSON), or the
//! centreline as the WKT `LINESTRING ZM` that PDAL's `filters.straighten` takes.

use anyhow::Context;
use serde_json::{json, Value};
use std::path::PathBuf;
use tunnelscan::io::alignment::ZSource;
use tunnelscan::alignment::design::{polyline, Layout};

/// Describe a centreline file: a piles CSV, a LandXML 1.2 or an IFC 4.3 file
/// (recognised by content).
///
/// Prints {"name","format","unit","crs","start","end","length","z_source",
/// "horizontal","vertical"}: `unit` is the file's length unit (everything
/// printed is in metres), `start`/`end` the stations where the 3D centreline
/// exists, `length` the horizontal length between them, `z_source` where
/// heights come from (`profile`, `elevation`, `zero` without a vertical
/// profile, `piles`). Each horizontal segment gives kind (line, circular_arc,
/// clothoid), start station, length, start point, direction (radians
/// counter-clockwise from east) and signed radii (+ left, null = straight);
/// each vertical one kind (constant_gradient, parabolic_arc, circular_arc),
/// start station, length, start height, start/end gradient and radius
/// (+ sag, − crest). `discontinuities` lists where an element does not start
/// where the previous one ends (a gap over 1 mm, a kink over 1e-4 rad, a
/// clothoid's curvature jump): station, segment (1-based), element, gap
/// (metres), kink (radians, + left), curvature_jump (1/m); each element is
/// evaluated from its own start and a warning goes to stderr, or with
/// --strict the file is refused.
///
/// With --wkt, prints instead `LINESTRING ZM (x y z m, …)` through the
/// centreline, with M = 0 (roll/cant in radians: none), dense enough to stay
/// within --wkt-tolerance of it. For `filters.straighten`, pass it as
/// `polyline` and the start station as `offset`, so straightened X is the
/// station.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan alignment design.xml --alignment-name \"Main line\"\n  tunnelscan alignment road.ifc --wkt > axis.wkt")]
pub struct AlignmentArgs {
    /// Centreline file: piles CSV, LandXML 1.2 or IFC 4.3.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// The alignment to describe when the file holds several.
    #[arg(long, value_name = "NAME")]
    alignment_name: Option<String>,
    /// Height, metres, of an alignment without a vertical profile (default 0).
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    elevation: Option<f64>,
    /// Refuse a design file whose consecutive elements do not meet exactly
    /// instead of reading each element from its own start with a warning.
    #[arg(long)]
    strict: bool,
    /// Print the centreline as a WKT LINESTRING ZM instead of the JSON.
    #[arg(long)]
    wkt: bool,
    /// Largest distance between the WKT polyline and the centreline, metres.
    #[arg(long, value_name = "M", default_value_t = tunnelscan::alignment::design::DEFAULT_POLYLINE_TOLERANCE)]
    wkt_tolerance: f64,
}

fn radius(r: f64) -> Value {
    if r.is_finite() {
        json!(r)
    } else {
        Value::Null
    }
}

fn segments(layout: &Layout) -> (Vec<Value>, Vec<Value>) {
    let h = layout
        .horizontal()
        .iter()
        .zip(layout.horizontal_stations())
        .map(|(s, &station)| {
            json!({
                "kind": s.kind.name(),
                "start_station": station,
                "length": s.length,
                "start": s.start,
                "direction": s.direction,
                "start_radius": radius(s.start_radius),
                "end_radius": radius(s.end_radius),
                "element": s.label,
            })
        })
        .collect();
    let v = layout
        .vertical()
        .iter()
        .map(|s| {
            json!({
                "kind": s.kind.name(),
                "start_station": s.start_station,
                "length": s.length,
                "start_height": s.start_height,
                "start_gradient": s.start_gradient,
                "end_gradient": s.end_gradient(),
                "radius": radius(s.radius),
                "element": s.label,
            })
        })
        .collect();
    (h, v)
}

fn discontinuities(layout: &Layout) -> Vec<Value> {
    layout
        .discontinuities()
        .iter()
        .map(|d| {
            json!({
                "station": d.station,
                "segment": d.segment,
                "element": d.label,
                "previous_element": d.previous_label,
                "gap": d.gap,
                "kink": d.kink,
                "curvature_jump": d.curvature_jump,
            })
        })
        .collect()
}

pub fn run(a: AlignmentArgs) -> anyhow::Result<()> {
    let imported = super::load_alignment(&a.file, a.alignment_name.as_deref(), a.elevation, a.strict)?;
    let al = &imported.alignment;
    if a.wkt {
        let points = polyline(al, a.wkt_tolerance).context("--wkt-tolerance")?;
        let coords: Vec<String> = points.iter().map(|(_, p)| format!("{} {} {} 0", p.x, p.y, p.z)).collect();
        super::print_line(&format!("LINESTRING ZM ({})", coords.join(", ")))?;
        eprintln!(
            "tunnelscan: {} vertices; for filters.straighten use offset={} so X is the station",
            points.len(),
            al.start()
        );
        return Ok(());
    }
    let info = &imported.info;
    let (horizontal, vertical) = imported.layout.as_ref().map(segments).unwrap_or_default();
    let length = match &imported.layout {
        Some(_) => al.end() - al.start(),
        None => al.horizontal_length(al.start(), al.end())?,
    };
    let mut out = json!({
        "name": info.name,
        "format": info.format.name(),
        "unit": info.unit,
        "metres_per_unit": info.metres_per_unit,
        "crs": info.crs,
        "start": al.start(),
        "end": al.end(),
        "length": length,
        "z_source": info.z_source.name(),
        "horizontal": horizontal,
        "vertical": vertical,
        "discontinuities": imported.layout.as_ref().map(discontinuities).unwrap_or_default(),
    });
    if let ZSource::Elevation(z) = info.z_source {
        out["elevation"] = json!(z);
    }
    if imported.layout.is_none() {
        out["piles"] = json!(al.piles().len());
    }
    super::print_json(&out)
}
