//! `tunnelscan section | deviation`: cross-sections of a scan with the BIM cut
//! and terrain, and the per-point deviation pass over a whole scan.

use super::progress::{progress_bar, Terminal};
use anyhow::Context;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use tunnelscan::alignment::Plane;
use tunnelscan::io;
use tunnelscan::model::{sweep, SweepOptions};
use tunnelscan::pipeline::monitoring::Reading;
use tunnelscan::pipeline::sections::{render_section, station_name, Bim, SectionRender};
use tunnelscan::scan::{self, Stages};
use tunnelscan::section::{self, Deviator, SliceOptions, StatsOptions};
use tunnelscan::svg::DeviationScale;
use tunnelscan::terrain::Terrain;

/// Cut cross-sections at stations: scan, BIM and terrain in one frame.
///
/// At each station the slab |distance to the plane| ≤ thickness/2 within
/// --extent of the centreline point is cut from the scan in ONE pass over the
/// file, however many stations. Each point's deviation is its signed distance
/// from the design intrados (positive outside). Statistics count only points
/// within --band of the intrados (mountain points are drawn, not counted).
/// Writes DIR/section_<station>.svg (points coloured by deviation, design
/// contours, BIM cut, terrain) and DIR/section_<station>.csv (u,v,w,deviation),
/// and with --dxf the same drawing as DIR/section_<station>.dxf for CAD,
/// and prints a JSON array, one object per section: station, points, mean, rms,
/// max_outward, max_inward, overbreak_area, underbreak_area, cover, and more.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan section --piles piles.csv --scan scan.las --at 12.5,250 --out sections/ --dxf\n  tunnelscan section --piles piles.csv --scan scan.las --every 10 --from 100 --to 600 --terrain dem.obj --out sections/\n  In two parts whose JSON arrays concatenate to the one-run array:\n  tunnelscan section --piles piles.csv --scan scan.las --every 10 --range ..300 --out sections/\n  tunnelscan section --piles piles.csv --scan scan.las --every 10 --range 300.. --out sections/")]
pub struct SectionArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch h=1.56 r=4.2 l=7.0 d=0.2).
    #[arg(long, value_name = "PR.toml")]
    profile: Option<PathBuf>,
    /// The scan, LAS, LAZ or COPC (only the octree nodes the slabs meet are read), or E57, PCD, PLY, text (recognised by content), in the piles' coordinate system (registered).
    #[arg(long, value_name = "S.las")]
    scan: PathBuf,
    #[command(flatten)]
    stations: super::StationArgs,
    #[command(flatten)]
    range: super::RangeArgs,
    #[command(flatten)]
    read: super::ReadArgs,
    /// Slab thickness across the plane, metres.
    #[arg(long, value_name = "T", default_value_t = SliceOptions::default().thickness)]
    thickness: f64,
    /// Keep points within this distance of the centreline point, metres.
    #[arg(long, value_name = "M", default_value_t = SliceOptions::default().extent)]
    extent: f64,
    /// Cutting plane: `normal` (to the tangent, the paper's) or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
    /// Terrain TIN (OBJ or PLY) to cut and to measure the cover against.
    #[arg(long, value_name = "T.obj")]
    terrain: Option<PathBuf>,
    /// BIM model mesh (OBJ or PLY) to cut; default: sweep it from piles and profile.
    #[arg(long, value_name = "M.ply")]
    model: Option<PathBuf>,
    /// Unit length S of the swept model when --model is not given, metres.
    #[arg(long, value_name = "S", default_value_t = SweepOptions::default().unit_length)]
    unit_length: f64,
    /// Statistics count points within this distance of the design intrados, metres.
    #[arg(long, value_name = "M", default_value_t = section::DEFAULT_BAND)]
    band: f64,
    /// Width of the reported angular sectors, degrees.
    #[arg(long, value_name = "DEG", default_value_t = StatsOptions::default().sector_deg)]
    sector: f64,
    /// Deviation tolerance, metres: the drawings colour deviations on ±2× it
    /// (saturating) and scale the whiskers to it.
    #[arg(long, value_name = "M", default_value_t = tunnelscan::project::DEFAULT_TOLERANCE)]
    tolerance: f64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Also write DIR/section_<station>.dxf (AutoCAD R2000, metres, x = u,
    /// y = v): layers SCAN (points), DESIGN_INTRADOS, DESIGN_EXTRADOS (closed,
    /// arcs exact), BIM_CUT, TERRAIN (polylines) and TEXT (title).
    #[arg(long)]
    dxf: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Per-point scan-vs-BIM deviation of a whole scan.
///
/// Every point gets four `double` extra-bytes dimensions: Station, Lateral
/// (u, positive left), Vertical (v) and Deviation (signed distance from the
/// design intrados, positive outside). All original attributes are kept byte
/// for byte. Points whose foot is outside the alignment or farther than
/// --max-distance from the centreline are flagged: NaN values, counted.
/// Prints {"points","outside_range","flagged","in_band","mean","rms",
/// "max_outward","max_inward"} (statistics over located points within --band
/// of the intrados). With --range only the points of that station range are
/// written and counted, in input order (written by the `las` crate's writer,
/// the same for every range, so the parts' records are those of a one-run
/// .laz output).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan deviation --piles piles.csv --scan scan.las --out scan_dev.las\n  In parts (merge: concatenate the point records in range order):\n  tunnelscan deviation --piles piles.csv --scan scan.las --range ..500 --out part1.laz\n  tunnelscan deviation --piles piles.csv --scan scan.las --range 500.. --out part2.laz")]
pub struct DeviationArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch).
    #[arg(long, value_name = "PR.toml")]
    profile: Option<PathBuf>,
    /// Input scan, LAS or LAZ.
    #[arg(long, value_name = "IN.las")]
    scan: PathBuf,
    /// Output LAS (or LAZ by extension).
    #[arg(long, value_name = "OUT.las")]
    out: PathBuf,
    /// Plane points are located in: `normal` or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
    /// Flag points farther than this from the centreline, metres.
    #[arg(long, value_name = "D", default_value_t = section::DEFAULT_MAX_DISTANCE)]
    max_distance: f64,
    /// Summary statistics count points within this distance of the intrados, metres.
    #[arg(long, value_name = "M", default_value_t = section::DEFAULT_BAND)]
    band: f64,
    #[command(flatten)]
    range: super::RangeArgs,
    #[command(flatten)]
    read: super::ReadArgs,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn section(a: SectionArgs) -> anyhow::Result<()> {
    let alignment = a.centreline.alignment()?;
    let profiles = super::load_profiles(a.profile.as_deref())?;
    let plane: Plane = a.plane.parse()?;
    let range = a.range.resolve(&alignment)?;
    let stations = a.stations.list(&alignment, range.as_ref()).context("the section stations")?;
    let kinds: &[&str] = if a.dxf { &["svg", "csv", "dxf"] } else { &["svg", "csv"] };
    section::stations::check_drawn(stations.len(), kinds.len()).context("--every/--at")?;
    let stats_opts = StatsOptions { band: a.band, sector_deg: a.sector, ..StatsOptions::default() };
    stats_opts.validate().context("--sector/--band")?;
    stats_opts.check_sections(stations.len()).context("--sector")?;
    let slice = SliceOptions { plane, thickness: a.thickness, extent: a.extent };
    slice.validate()?;
    let bim = match &a.model {
        Some(p) => Bim::Mesh(io::mesh::read_mesh(p)?),
        None => Bim::Swept(sweep(&alignment, &profiles, &SweepOptions { unit_length: a.unit_length, ..SweepOptions::default() })?),
    };
    let terrain = match &a.terrain {
        Some(p) => Some(Terrain::new(io::mesh::read_mesh(p)?).with_context(|| format!("terrain {}", p.display()))?),
        None => None,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let out = a.out.as_path();
    let outputs: Vec<PathBuf> = stations.iter().flat_map(|&s| kinds.iter().map(move |k| out.join(format!("section_{}.{k}", station_name(s))))).collect();
    let named: Vec<(&str, &Path)> = outputs.iter().map(|p| ("--out", p.as_path())).collect();
    super::check_outputs(
        &[
            ("--alignment", Some(&a.centreline.alignment)),
            ("--profile", a.profile.as_ref()),
            ("--scan", Some(&a.scan)),
            ("--terrain", a.terrain.as_ref()),
            ("--model", a.model.as_ref()),
        ],
        &named,
    )?;
    let reading = Reading {
        alignment: &alignment,
        profiles: &profiles,
        stations: &stations,
        slice: &slice,
        deviator: None,
        map: None,
        rings: None,
        read: a.read.options(),
        observer: &Terminal::new(a.quiet),
    };
    let sections = reading.read(&a.scan, None).with_context(|| format!("cutting sections from {}", a.scan.display()))?.sections;
    let render = SectionRender {
        bim: &bim,
        terrain: terrain.as_ref(),
        extent: a.extent,
        unit_length: a.unit_length,
        plane_name: &a.plane,
        stats: &stats_opts,
        scale: DeviationScale::new(a.tolerance).context("--tolerance")?,
        out: &a.out,
        dxf: a.dxf,
    };
    let summaries = sections
        .par_iter()
        .map(|sec| render_section(sec, &render).map(|o| o.json))
        .collect::<tunnelscan::Result<Vec<_>>>()?;
    super::print_json(&serde_json::Value::Array(summaries))
}

pub fn deviation(a: DeviationArgs) -> anyhow::Result<()> {
    super::check_outputs(&[("--alignment", Some(&a.centreline.alignment)), ("--profile", a.profile.as_ref()), ("--scan", Some(&a.scan))], &[("--out", &a.out)])?;
    let alignment = a.centreline.alignment()?;
    let profiles = super::load_profiles(a.profile.as_deref())?;
    let deviator = Deviator::new(&alignment, &profiles, a.plane.parse()?).with_max_distance(a.max_distance)?;
    let bar = progress_bar(&a.scan, a.quiet)?;
    let range = a.range.resolve(&alignment)?;
    let stages = Stages { deviation: Some(&deviator), band: a.band, range: range.as_ref(), read: a.read.options(), ..Stages::default() };
    let pass = scan::run(&a.scan, &stages, Some(&a.out), &|n| bar.set_position(n))
        .with_context(|| format!("deviation of {}", a.scan.display()))?;
    bar.finish_and_clear();
    super::print_json(&serde_json::to_value(pass.deviation)?)
}
