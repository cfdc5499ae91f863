//! A section's outputs: its statistics, the BIM and terrain cut at it, its
//! drawing (`section_<station>.svg`, and `.dxf` for CAD), its points
//! (`section_<station>.csv`) and its JSON record, and the table of every
//! section (`sections.csv`). What `tunnelscan section` and [`super::run`]
//! write for each station.

use crate::io;
use crate::math::{Point2, Real};
use crate::section::{self, Polyline2, StatsOptions};
use crate::svg::{section_sheet, DeviationScale, SectionLayers, SectionNotes};
use crate::terrain::Terrain;
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// How a station is named in file names: millimetres, three decimals.
pub fn station_name(s: f64) -> String {
    format!("{s:.3}")
}

/// The BIM geometry a section is cut from.
pub enum Bim {
    /// The model swept from piles and profile (cut near the station only).
    Swept(crate::model::Model),
    /// A mesh read from a file.
    Mesh(crate::mesh::TriMesh),
}

/// How sections are drawn and counted.
pub struct SectionRender<'a> {
    pub bim: &'a Bim,
    pub terrain: Option<&'a Terrain>,
    pub extent: f64,
    pub unit_length: f64,
    pub plane_name: &'a str,
    pub stats: &'a StatsOptions,
    pub scale: DeviationScale,
    pub out: &'a Path,
    /// Also write `section_<station>.dxf`.
    pub dxf: bool,
}

/// How far from `C(s)` the terrain is cut, metres: far enough to reach the
/// surface above a deep tunnel (the scan slab keeps its own extent).
const TERRAIN_EXTENT: f64 = 1000.0;

/// One section's results: statistics, cover, drawing, and its JSON summary.
pub struct SectionOutput {
    pub stats: section::SectionStats,
    pub cover: Option<f64>,
    pub svg: String,
    pub json: serde_json::Value,
}

/// Cuts the BIM and terrain at `sec`, computes its statistics, and writes
/// `section_<station>.svg` and `.csv` into `r.out`.
pub fn render_section(sec: &section::Section, r: &SectionRender) -> crate::Result<SectionOutput> {
    let stats = sec.stats(r.stats);
    let bim_cut: Vec<Polyline2> = match r.bim {
        Bim::Swept(m) => section::cut_model(m, &sec.frame, r.extent, 2.0 * r.unit_length),
        Bim::Mesh(m) => section::cut_mesh_within(m, &sec.frame, r.extent),
    };
    let (terrain_cut, cover) = match r.terrain {
        Some(t) => (t.cut(&sec.frame, r.extent.max(TERRAIN_EXTENT)), t.cover(&sec.frame, &sec.profile).depth()),
        None => (Vec::new(), None),
    };
    let name = station_name(sec.station());
    let pts: Vec<(Point2, f64)> = sec.points.iter().zip(&sec.deviations).map(|(p, &d)| (Point2::new(p.u, p.v), d)).collect();
    let fmt = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:+.3}"));
    let title = format!("Section at station {} ({} plane)", name, r.plane_name);
    let subtitle = vec![
        format!(
            "{} points counted (±{} m band), {} left out; mean {} m, RMS {} m, max out {} m, max in {} m",
            stats.points,
            r.stats.band,
            stats.left_out,
            fmt(stats.mean),
            stats.rms.map_or("–".into(), |x| format!("{x:.3}")),
            fmt(stats.max_outward),
            fmt(stats.max_inward)
        ),
        format!(
            "coverage {:.0} % of the contour (largest gap {:.2} m); overbreak {:.3} m², underbreak {:.3} m² ({:.0} % of the area bins dense enough), clear width {} m, crown {} m, cover {} m",
            100.0 * stats.coverage,
            stats.largest_gap,
            stats.overbreak_area,
            stats.underbreak_area,
            100.0 * stats.area_coverage,
            stats.clear_width.map_or("–".into(), |x| format!("{x:.3}")),
            stats.crown_height.map_or("–".into(), |x| format!("{x:.3}")),
            cover.map_or("–".into(), |x| format!("{x:.3}"))
        ),
    ];
    let bim_pts: Vec<Vec<Point2>> = bim_cut.iter().map(|p| p.points.clone()).collect();
    let terrain_pts: Vec<Vec<Point2>> = terrain_cut.iter().map(|p| p.points.clone()).collect();
    let layers = SectionLayers {
        profile: &sec.profile,
        points: &pts,
        band: r.stats.band,
        bim: &bim_pts,
        terrain: &terrain_pts,
        title: &title,
        subtitle: &subtitle,
    };
    let svg = section_sheet(&layers, &SectionNotes { scale: r.scale, cover });
    let dxf_path = r.out.join(format!("section_{name}.dxf"));
    if r.dxf {
        io::dxf::write_section_dxf(&dxf_path, &layers)?;
    }
    let svg_path = r.out.join(format!("section_{name}.svg"));
    io::write_atomic(&svg_path, |w| w.write_all(svg.as_bytes()).map_err(|e| crate::Error::io(&svg_path, e)))?;
    let csv_path = r.out.join(format!("section_{name}.csv"));
    io::write_atomic(&csv_path, |w| {
        let err = |e| crate::Error::io(&csv_path, e);
        writeln!(w, "u,v,w,deviation").map_err(err)?;
        for (p, d) in sec.points.iter().zip(&sec.deviations) {
            writeln!(w, "{},{},{},{}", p.u, p.v, p.w, d).map_err(err)?;
        }
        Ok(())
    })?;
    let mut json = json!(stats);
    if let Some(o) = json.as_object_mut() {
        o.insert("cover".into(), json!(cover));
        o.insert("bim_cut_polylines".into(), json!(bim_cut.len()));
        o.insert("terrain_polylines".into(), json!(terrain_cut.len()));
        o.insert("svg".into(), json!(svg_path));
        o.insert("csv".into(), json!(csv_path));
        if r.dxf {
            o.insert("dxf".into(), json!(dxf_path));
        }
    }
    Ok(SectionOutput { stats, cover, svg, json })
}

/// Whether a section's largest deviation either way exceeds `tolerance`.
pub fn out_of_tolerance(s: &section::SectionStats, tolerance: Real) -> bool {
    s.max_outward.is_some_and(|d| d > tolerance) || s.max_inward.is_some_and(|d| -d > tolerance)
}

/// Writes `sections.csv`: one row per section, its statistics and cover.
///
/// # Errors
/// [`crate::Error::Io`] naming `path`.
pub fn write_sections_csv(path: &Path, rendered: &[SectionOutput]) -> crate::Result<()> {
    let opt = |v: Option<Real>| v.map_or(String::new(), |x| x.to_string());
    io::write_atomic(path, |w| {
        let err = |e| crate::Error::io(path, e);
        writeln!(w, "station,points,left_out,mean,rms,max_outward,max_inward,overbreak_area,underbreak_area,clear_width,crown_height,cover,coverage,largest_gap")
            .map_err(err)?;
        for r in rendered {
            let s = &r.stats;
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                s.station,
                s.points,
                s.left_out,
                opt(s.mean),
                opt(s.rms),
                opt(s.max_outward),
                opt(s.max_inward),
                s.overbreak_area,
                s.underbreak_area,
                opt(s.clear_width),
                opt(s.crown_height),
                opt(r.cover),
                s.coverage,
                s.largest_gap
            )
            .map_err(err)?;
        }
        Ok(())
    })?;
    Ok(())
}

