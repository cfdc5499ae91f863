//! `tunnelscan compare | gauge | unroll`: monitoring over time — epoch
//! displacements, the clearance gauge and the unrolled deviation map. Glue
//! over [`tunnelscan::monitor`]; the scans are read by
//! [`tunnelscan::pipeline::monitoring::Reading`] only, the files written by
//! [`tunnelscan::pipeline::monitoring`] (shared with `run`).

use super::progress::Terminal;
use tunnelscan::pipeline::monitoring::{map_scale, write_comparison, write_gauge, write_map, write_ring_epoch_tables, Reading, COMPARISON_FILES, GAUGE_FILES, RING_EPOCH_FILES};
use anyhow::Context;
use serde_json::json;
use std::path::{Path, PathBuf};
use tunnelscan::alignment::{Alignment, Plane};
use tunnelscan::io;
use tunnelscan::math::Real;
use tunnelscan::monitor::{check_gauge, compare_epochs, CompareOptions, Gauge, GaugeOptions, StationSamples, UnrolledMap, DEFAULT_BAND, MONITORING_THICKNESS};
use tunnelscan::profile::ProfileTable;
use tunnelscan::rings::{self, DesignCircle, RingBuffers, RingCollector, RingSettings};
use tunnelscan::section::{Deviator, SliceOptions};

/// Where the sections are and how thick their slabs are.
#[derive(Debug, clap::Args)]
struct Stations {
    #[command(flatten)]
    stations: super::StationArgs,
    #[command(flatten)]
    range: super::RangeArgs,
    /// Slab thickness across the section plane, metres: the points of a
    /// station are those within half of it.
    #[arg(long, value_name = "T", default_value_t = MONITORING_THICKNESS)]
    thickness: f64,
    /// Keep points within this distance of the centreline point, metres.
    #[arg(long, value_name = "M", default_value_t = SliceOptions::default().extent)]
    extent: f64,
    /// Cutting plane: `normal` (to the tangent) or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
    /// Only points within this distance of the design intrados count, metres.
    #[arg(long, value_name = "M", default_value_t = DEFAULT_BAND)]
    band: f64,
    #[command(flatten)]
    read: super::ReadArgs,
}

impl Stations {
    /// The stations on the alignment (the one station rule of
    /// [`tunnelscan::section::StationList`]), those of --range only.
    fn list(&self, alignment: &Alignment) -> anyhow::Result<Vec<Real>> {
        self.stations.list(alignment, self.range.resolve(alignment)?.as_ref())
    }

    fn slice(&self) -> anyhow::Result<SliceOptions> {
        let slice = SliceOptions { plane: self.plane.parse()?, thickness: self.thickness, extent: self.extent };
        slice.validate()?;
        Ok(slice)
    }

    /// The lining samples of `scan` at `stations`, and with a ring stage
    /// (and the deviator that locates its points) the rings' points, in the
    /// same pass.
    fn samples(
        &self,
        alignment: &Alignment,
        profiles: &ProfileTable,
        stations: &[Real],
        rings: Option<(&RingCollector, &Deviator)>,
        scan: &Path,
        quiet: bool,
    ) -> anyhow::Result<(StationSamples, Option<RingBuffers>)> {
        let slice = self.slice()?;
        let (rings, deviator) = rings.unzip();
        let read = Reading { alignment, profiles, stations, slice: &slice, deviator, map: None, rings, read: self.read.options(), observer: &Terminal::new(quiet) }
            .read(scan, None)?;
        Ok((StationSamples::from_sections(&read.sections, self.band)?, read.rings))
    }
}

/// Compare epochs of the same tunnel: what moved since the first scan.
///
/// Every epoch must already be registered into the BIM frame (the piles'
/// coordinates). The same stations are cut from every epoch (slabs --thickness
/// thick). Per station and angular sector of the design contour (--sector
/// degrees; angles at the profile centre from the crown, positive to the left:
/// +90° left springline, −90° right, ±180° floor), the displacement of each
/// later epoch relative to the first is median(deviation of the later epoch
/// in the sector) − median(deviation of the first), metres along the design
/// normal, positive outward. A sector where an epoch has fewer than
/// --min-points points gives null and the reason. Also per later epoch: the
/// springline chord change (wall-to-wall at springline height, negative =
/// closing) and the crown height change (negative = settlement); with three or
/// more epochs, the linear trend per epoch (or per --time unit).
///
/// Shield tunnels: with a ring layout (--ring-width/--first-station or
/// --rings, and --joints-deg, as `tunnelscan rings`; the --profile a circle)
/// the same pass over each epoch also fits its rings and measures its joint
/// steps (the defaults of `tunnelscan rings`), and per ring the change of each
/// later epoch relative to the first in diameter_h, diameter_v, ovality,
/// offset_u and offset_v (metres; ovality dimensionless; null and the reason
/// where either epoch has no value), and per joint sector the change of the
/// step (metres, positive = the later side now stands farther outward) are
/// reported.
///
/// Prints JSON {"labels", "stations": [{"station", "sectors": [{"from_deg",
/// "to_deg", "points" (per epoch), "displacement" (per later epoch: {"value"}
/// or {"value": null, "reason"})}], "springline_chord_change",
/// "crown_change", "trend"}]}; writes DIR/compare_sectors.csv and
/// DIR/compare_stations.csv. With rings the JSON also holds "rings":
/// {"labels", "rings": [{"ring", "station", "changes": [{"epoch",
/// "diameter_h", "diameter_v", "ovality", "offset_u", "offset_v"}]}],
/// "joints": [{"kind", "ring", "next_ring", "station", "angle_deg",
/// "changes": [{"epoch", "max_change", "max_change_deg", "sectors":
/// [{"from_deg", "to_deg", "step"}]}]}], "results": [per epoch {"rings",
/// "joints", "counts"} as `tunnelscan rings` prints them]}, and DIR gets
/// rings_epochs.csv (one row per ring and later epoch) and joints_epochs.csv
/// (one row per joint sector and later epoch).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan compare --piles piles.csv --epoch 2024.las --epoch 2025.las --label 2024-03 --label 2025-03 --every 10 --out monitoring/\n  tunnelscan compare --alignment axis.xml --profile circle.toml --epoch 2024.laz --epoch 2025.laz --every 10 --ring-width 1.2 --first-station 100 --joints-deg 0,67.5,135,-135,-67.5 --out monitoring/")]
pub struct CompareArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch h=1.56 r=4.2 l=7.0 d=0.2).
    #[arg(long, value_name = "PR.toml")]
    profile: Option<PathBuf>,
    /// An epoch's scan, LAS or LAZ, in the BIM frame; repeat, the first is the reference.
    #[arg(long = "epoch", value_name = "E.las", required = true)]
    epochs: Vec<PathBuf>,
    /// A label per epoch, in order (default: the file names).
    #[arg(long = "label", value_name = "L")]
    labels: Vec<String>,
    /// A time per epoch for the trends (any unit, e.g. decimal years), in order.
    #[arg(long = "time", value_name = "T", allow_hyphen_values = true)]
    times: Vec<f64>,
    #[command(flatten)]
    stations: Stations,
    #[command(flatten)]
    ring_layout: super::ring_layout::RingLayoutArgs,
    /// Width of the angular sectors, degrees.
    #[arg(long, value_name = "DEG", default_value_t = CompareOptions::default().sector_deg)]
    sector: f64,
    /// Fewest points a sector needs in every epoch for a number.
    #[arg(long, value_name = "N", default_value_t = CompareOptions::default().min_points)]
    min_points: usize,
    /// Half-height of the springline strip and half-width of the crown strip, metres.
    #[arg(long, value_name = "M", default_value_t = CompareOptions::default().strip)]
    strip: f64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn labels(given: &[String], files: &[PathBuf]) -> anyhow::Result<Vec<String>> {
    if given.is_empty() {
        return Ok(files.iter().map(|f| f.file_stem().map_or_else(|| f.display().to_string(), |s| s.to_string_lossy().into_owned())).collect());
    }
    anyhow::ensure!(given.len() == files.len(), "{} --label for {} --epoch: give one label per epoch", given.len(), files.len());
    Ok(given.to_vec())
}

pub fn compare(a: CompareArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.epochs.len() >= 2, "give at least two --epoch scans to compare ({} given)", a.epochs.len());
    let labels = labels(&a.labels, &a.epochs)?;
    anyhow::ensure!(a.times.is_empty() || a.times.len() == a.epochs.len(), "{} --time for {} --epoch: give one time per epoch", a.times.len(), a.epochs.len());
    let mut inputs = vec![("--alignment", Some(&a.centreline.alignment)), ("--profile", a.profile.as_ref()), ("--rings", a.ring_layout.rings.as_ref())];
    inputs.extend(a.epochs.iter().map(|e| ("--epoch", Some(e))));
    let with_rings = a.ring_layout.given();
    let outputs: Vec<&str> = COMPARISON_FILES.iter().chain(with_rings.then_some(&RING_EPOCH_FILES).into_iter().flatten()).copied().collect();
    super::check_dir_outputs(&inputs, &a.out, &outputs)?;
    let alignment = a.centreline.alignment()?;
    let profiles = super::load_profiles(a.profile.as_deref())?;
    let stations = a.stations.list(&alignment)?;
    let opts = CompareOptions { sector_deg: a.sector, min_points: a.min_points, strip: a.strip, times: (!a.times.is_empty()).then(|| a.times.clone()) };
    opts.check_size(stations.len(), a.epochs.len()).context("--sector")?;
    let settings = RingSettings::default();
    let collector = if with_rings {
        let profile = a.profile.as_ref().map_or("the default straight-wall arch".into(), |p| p.display().to_string());
        let design = DesignCircle::of_profiles(&profiles).with_context(|| format!("--profile {profile}: the ring layout needs a circle profile"))?;
        Some(settings.collector(a.ring_layout.layout(&alignment)?, design)?)
    } else {
        None
    };
    let deviator = match &collector {
        Some(c) => Some(Deviator::new(&alignment, &profiles, a.stations.slice()?.plane).with_max_distance(c.design.reach())?),
        None => None,
    };
    let ring_stage = collector.as_ref().zip(deviator.as_ref());
    let mut epochs = Vec::with_capacity(a.epochs.len());
    let mut ring_results = Vec::new();
    for e in &a.epochs {
        let (samples, buffers) = a.stations.samples(&alignment, &profiles, &stations, ring_stage, e, a.quiet)?;
        epochs.push(samples);
        if let Some(c) = &collector {
            let result = rings::measure(c, &buffers.context("the pass collected no rings")?, &settings)?;
            tunnelscan::pipeline::warn_outside_layout(c, &result, &Terminal::new(a.quiet));
            ring_results.push(result);
        }
    }
    let cmp = compare_epochs(&profiles, &epochs, &labels, &opts)?;
    let ring_epochs = if collector.is_some() { Some(rings::compare_rings(&labels, &ring_results)?) } else { None };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (sectors_csv, stations_csv) = write_comparison(&a.out, &cmp)?;
    let mut v = serde_json::to_value(&cmp)?;
    v["sectors_csv"] = json!(sectors_csv);
    v["stations_csv"] = json!(stations_csv);
    if let Some(re) = &ring_epochs {
        let (rings_csv, joints_csv) = write_ring_epoch_tables(&a.out, re)?;
        let mut r = serde_json::to_value(re)?;
        r["results"] = serde_json::to_value(&ring_results)?;
        r["rings_csv"] = json!(rings_csv);
        r["joints_csv"] = json!(joints_csv);
        v["rings"] = r;
    }
    super::print_json(&v)
}

/// Check a clearance gauge against the measured lining at every station.
///
/// The gauge is a closed polygon in section coordinates (u left, v up, metres
/// from the road centreline): a CSV with header `u,v` (--gauge), or the
/// parametric rectangle --gauge-width × --gauge-height standing on
/// --gauge-base with its top corners cut by 45° chamfers of leg
/// --gauge-chamfer. The clearance of a lining point is its signed distance
/// from the gauge: positive outside (room to spare), negative inside (an
/// intrusion). Road points (feet on the floor) are not checked. The minimum
/// clearance of a station is the least median clearance of its 1° angular
/// bins (so one noisy return does not make an intrusion); the intruding
/// points are the points inside the gauge in bins whose median is inside.
///
/// Prints JSON {"stations": [{"station", "points", "min_clearance", "at_deg",
/// "intrusions": [{"u", "v", "clearance"}]}], "intruding_stations"}; writes
/// DIR/gauge.csv (one row per station) and DIR/intrusions.csv (one per point).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan gauge --piles piles.csv --scan scan.las --every 5 --gauge gauge.csv --out clearance/\n  tunnelscan gauge --piles piles.csv --scan scan.las --every 5 --gauge-width 6.4 --gauge-height 4.9 --gauge-chamfer 1.2 --out clearance/")]
pub struct GaugeArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch).
    #[arg(long, value_name = "PR.toml")]
    profile: Option<PathBuf>,
    /// The scan, LAS or LAZ, in the BIM frame.
    #[arg(long, value_name = "S.las")]
    scan: PathBuf,
    #[command(flatten)]
    stations: Stations,
    /// Gauge polygon CSV `u,v` (metres).
    #[arg(long, value_name = "G.csv", conflicts_with = "gauge_width", required_unless_present = "gauge_width")]
    gauge: Option<PathBuf>,
    /// Width of the rectangular gauge, metres (centred on u = 0).
    #[arg(long, value_name = "M", requires = "gauge_height")]
    gauge_width: Option<f64>,
    /// Height of the rectangular gauge above its base, metres.
    #[arg(long, value_name = "M", requires = "gauge_width")]
    gauge_height: Option<f64>,
    /// Leg of the 45° chamfers cutting its top corners, metres.
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    gauge_chamfer: f64,
    /// Height v of the gauge's base, metres (0 = the road surface).
    #[arg(long, value_name = "M", default_value_t = 0.0, allow_hyphen_values = true)]
    gauge_base: f64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn gauge(a: GaugeArgs) -> anyhow::Result<()> {
    super::check_dir_outputs(
        &[("--alignment", Some(&a.centreline.alignment)), ("--profile", a.profile.as_ref()), ("--scan", Some(&a.scan)), ("--gauge", a.gauge.as_ref())],
        &a.out,
        &GAUGE_FILES,
    )?;
    let gauge = match (&a.gauge, a.gauge_width, a.gauge_height) {
        (Some(p), _, _) => io::gauge::read_gauge(p)?,
        (None, Some(w), Some(h)) => Gauge::rectangle(w, h, a.gauge_chamfer, a.gauge_base)?,
        _ => anyhow::bail!("give --gauge G.csv or --gauge-width and --gauge-height"),
    };
    let alignment = a.centreline.alignment()?;
    let profiles = super::load_profiles(a.profile.as_deref())?;
    let stations = a.stations.list(&alignment)?;
    let (samples, _) = a.stations.samples(&alignment, &profiles, &stations, None, &a.scan, a.quiet)?;
    let checks = check_gauge(&gauge, &profiles, &samples, &GaugeOptions::default())?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (gauge_csv, intrusions_csv) = write_gauge(&a.out, &checks)?;
    let intruding: Vec<Real> = checks.iter().filter(|c| !c.intrusions.is_empty()).map(|c| c.station).collect();
    super::print_json(&json!({
        "gauge": gauge.vertices().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        "stations": checks,
        "intruding_stations": intruding,
        "gauge_csv": gauge_csv,
        "intrusions_csv": intrusions_csv,
    }))
}

/// Unroll the intrados into a map: deviation (or displacement) by station and
/// position around the lining.
///
/// x = station in cells of --cell-station metres from --from to --to; y = arc
/// length along the design intrados from the left wall foot over the crown to
/// the right wall foot (metres; the feet are where the intrados meets the road
/// level v = 0) in cells of --cell-arc. A cell's value is the MEAN deviation of
/// its points within --band of the intrados (positive outside), or with --base
/// the mean of --scan minus the mean of --base (the displacement since the base
/// epoch, positive outward). Cells without points are blank: empty in the CSV,
/// transparent in the PNG. The PNG has --pixels square pixels per cell, the
/// left wall on top, station increasing to the right, blue = inward, red =
/// outward, saturating at ±--scale-mm (default: the largest |value|), and a
/// colour bar labelled in mm below the map. Road points are not mapped.
///
/// Every point is counted at its own station and (u, v) (the foot of its
/// perpendicular on the centreline, --plane), in one pass over the scan that
/// keeps only the cells in memory; points farther than --extent from the
/// centreline are left out. With --range only the columns whose middle
/// station is in the range are written, each with all its points (the parts'
/// CSV rows concatenate to the one-run CSV; the map keeps --from/--to, give
/// --scale-mm for one colour scale across the parts' PNGs).
///
/// Prints JSON {"columns", "rows", "cells_with_data", "scale_mm",
/// "pixels_per_cell", "png", "csv"}; writes the CSV `station,arc,value,count`
/// (cell middles, metres) and the PNG.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan unroll --piles piles.csv --scan scan.las --cell-station 1 --cell-arc 0.25 --png map.png --csv cells.csv\n  tunnelscan unroll --piles piles.csv --scan 2025.las --base 2024.las --from 100 --to 400 --cell-station 2 --cell-arc 0.5 --png moved.png --csv moved.csv")]
pub struct UnrollArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch).
    #[arg(long, value_name = "PR.toml")]
    profile: Option<PathBuf>,
    /// The scan, LAS or LAZ, in the BIM frame.
    #[arg(long, value_name = "S.las")]
    scan: PathBuf,
    /// An earlier epoch of the same tunnel: map the displacement since it.
    #[arg(long, value_name = "B.las")]
    base: Option<PathBuf>,
    /// First station of the map (default: the alignment's start).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last station of the map (default: the alignment's end).
    #[arg(long, value_name = "B", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Cell size along the tunnel, metres.
    #[arg(long, value_name = "M")]
    cell_station: f64,
    #[command(flatten)]
    range: super::RangeArgs,
    /// Cell size around the intrados, metres of arc.
    #[arg(long, value_name = "M")]
    cell_arc: f64,
    /// Keep points within this distance of the centreline point, metres.
    #[arg(long, value_name = "M", default_value_t = SliceOptions::default().extent)]
    extent: f64,
    /// Cutting plane: `normal` or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
    /// Only points within this distance of the design intrados count, metres.
    #[arg(long, value_name = "M", default_value_t = DEFAULT_BAND)]
    band: f64,
    /// Colour scale limit, millimetres (default: the largest |value|, rounded up).
    #[arg(long, value_name = "MM")]
    scale_mm: Option<f64>,
    /// Pixels per cell side in the PNG.
    #[arg(long, value_name = "N", default_value_t = tunnelscan::monitor::DEFAULT_PIXELS)]
    pixels: usize,
    #[command(flatten)]
    read: super::ReadArgs,
    /// Output PNG.
    #[arg(long, value_name = "MAP.png")]
    png: PathBuf,
    /// Output cell CSV.
    #[arg(long, value_name = "CELLS.csv")]
    csv: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn unroll(a: UnrollArgs) -> anyhow::Result<()> {
    super::check_outputs(
        &[("--alignment", Some(&a.centreline.alignment)), ("--profile", a.profile.as_ref()), ("--scan", Some(&a.scan)), ("--base", a.base.as_ref())],
        &[("--png", &a.png), ("--csv", &a.csv)],
    )?;
    let alignment = a.centreline.alignment()?;
    let profiles = super::load_profiles(a.profile.as_deref())?;
    let (from, to) = (a.from.unwrap_or(alignment.start()), a.to.unwrap_or(alignment.end()));
    let range = a.range.resolve(&alignment)?;
    let in_range = |s: Real| range.as_ref().map_or(true, |r| r.contains(s));
    let empty = UnrolledMap::new(&profiles, from, to, a.cell_station, a.cell_arc, a.band)?;
    empty.image_size(a.pixels).context("--pixels")?;
    // No sections: the slice only carries the plane.
    let slice = SliceOptions { plane: a.plane.parse::<Plane>()?, ..SliceOptions::default() };
    let deviator = Deviator::new(&alignment, &profiles, slice.plane).with_max_distance(a.extent).context("--extent")?;
    let terminal = Terminal::new(a.quiet);
    let reading = Reading {
        alignment: &alignment,
        profiles: &profiles,
        stations: &[],
        slice: &slice,
        deviator: Some(&deviator),
        map: Some(&empty),
        rings: None,
        read: a.read.options(),
        observer: &terminal,
    };
    let map_of = |scan: &Path| -> anyhow::Result<UnrolledMap> { reading.read(scan, None)?.map.context("the pass filled no map") };
    let map = map_of(&a.scan)?;
    let mut cells = match &a.base {
        Some(b) => map.displacement(&map_of(b)?)?,
        None => map.cells(),
    };
    cells.retain(|c| in_range(c.station));
    let scale = map_scale(a.scale_mm, &cells)?;
    write_map(&map, &cells, &scale, a.pixels, &a.png, &a.csv)?;
    super::print_json(&json!({
        "columns": map.columns(),
        "rows": map.rows(),
        "cells_with_data": cells.iter().filter(|c| c.value.is_some()).count(),
        "value": if a.base.is_some() { "displacement" } else { "deviation" },
        "scale_mm": scale.limit * 1000.0,
        "pixels_per_cell": a.pixels,
        "png": a.png,
        "csv": a.csv,
    }))
}
