//! The `run` workflow as a library: a project file in, every output in a
//! directory out — BIM sweep → registration (pairs, optionally ICP) → ONE
//! pass over the scan (transform, per-point deviation, sections, the map and
//! the rings) → monitoring of later epochs (comparison, clearance gauge,
//! unrolled maps, ring changes) → drawings and the report — with every output
//! staged beside the output directory and moved into it only when all
//! succeeded. The command line (`tunnelscan run | demo`), the C ABI
//! (`tunnelscan_run_project`) and Python (`tunnelscan.run`) call [`run`]
//! alike; what the workflow does is written down once, here, and what a
//! project file may say is [`crate::project`].
//!
//! The workflow tells its caller what it is doing through an [`Observer`]
//! (steps, warnings, progress of the passes); it prints nothing itself.

pub mod monitoring;
pub mod sections;
mod staging;

use crate::alignment::{Alignment, Plane};
use crate::axis::workflow::Derived;
use crate::axis::Design;
use crate::io;
use crate::math::{Point2, Real};
use crate::model::{sweep, SweepOptions};
use crate::monitor::{check_gauge, compare_epochs, CompareOptions, Gauge, GaugeOptions, StationSamples, UnrolledMap, DEFAULT_BAND};
use crate::profile::ProfileTable;
use crate::project::{GaugeSpec, Project, Rings, RingsLayout};
use crate::registration::{self, IcpOptions, Registration, RegistrationOptions, RobustOptions, Transform};
use crate::report::{self, AlignmentView, RegistrationSummary, ReportInput, SectionEntry, TruthRow};
use crate::rings::{self, DesignCircle, LayoutSpec, RingCollector, RingSettings, RingsResult};
use crate::scan::{self, DeviationSummary, Stages};
use crate::section::{Deviator, Section, SectionCutter, SliceOptions, StatsOptions};
use crate::simulate::check::{crown, crown_deformation, registration_error, RegistrationError};
use crate::simulate::Truth;
use crate::terrain::Terrain;
use anyhow::Context;
use monitoring::{map_scale, write_comparison, write_gauge, write_map, write_ring_epoch_tables, write_ring_tables, Reading, COMPARISON_FILES, GAUGE_FILES, RING_EPOCH_FILES, RING_FILES};
use rayon::prelude::*;
use sections::{out_of_tolerance, render_section, write_sections_csv, Bim, SectionOutput, SectionRender};
use serde_json::{json, Value};
use staging::Staging;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a running workflow tells its caller. Every method has a default that
/// does nothing ([`Silent`]); the command line prints them on stderr, the C
/// ABI hands them to a callback.
pub trait Observer: Sync {
    /// A step of the workflow begins: `step` of `steps`, what it does.
    fn step(&self, _step: usize, _steps: usize, _what: &str) {}
    /// Something the user should know that does not stop the run (a design
    /// file read past a discontinuity, points outside the ring layout).
    fn warn(&self, _message: &str) {}
    /// A pass over the scan file `scan` begins.
    fn pass_begin(&self, _scan: &Path) {}
    /// The pass has read `points` points so far.
    fn pass_progress(&self, _points: u64) {}
    /// The pass has ended.
    fn pass_end(&self) {}
}

/// An [`Observer`] that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {}

/// How [`run`] runs beyond what the project file says.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Also write `registered.las`: the scan in the BIM frame with its own
    /// attributes only (a second pass over the scan).
    pub registered: bool,
}

/// One pass over `scan` through `stages`, its progress told to `observer`.
fn pass(scan: &Path, stages: &Stages, out: Option<&Path>, observer: &dyn Observer) -> crate::Result<scan::PassSummary> {
    observer.pass_begin(scan);
    let result = scan::run(scan, stages, out, &|n| observer.pass_progress(n));
    observer.pass_end();
    result
}

/// Smallest normal-equation eigenvalue, relative to the largest, of a motion
/// that ICP refines in `run` (see [`IcpOptions::observability_threshold`]).
const ICP_OBSERVABILITY: Real = 1e-2;

/// Scan points farther than this from the model are not matched by ICP in
/// `run`, metres.
const ICP_MAX_DISTANCE: Real = 0.01;


/// A later epoch, read and checked: its scan, label, and its registration
/// when it has pairs.
struct EpochInput {
    label: String,
    scan: PathBuf,
    pairs: Option<(PathBuf, Vec<registration::ControlPair>)>,
}

/// A registration of the scan: the pairs' registration, the final
/// transform and the ICP record ([`register_scan`]).
type Registered = (Registration, Transform, Value);

/// The axis derived from the scan (`[axis] from_scan`) and the registration
/// of the scan it was derived from (with `pairs`).
struct AxisStage {
    derived: Derived,
    registration: Option<Registered>,
}

/// Everything read and checked before any output is written.
struct Inputs {
    project: Project,
    /// The centreline: the design's, or the axis derived from the scan.
    alignment: Alignment,
    profiles: ProfileTable,
    /// The control pairs; `None` (only with `[axis] from_scan`): the scan
    /// is registered by the identity.
    pairs: Option<Vec<registration::ControlPair>>,
    /// The axis derived from the scan, with `[axis] from_scan`.
    axis: Option<AxisStage>,
    terrain: Option<Terrain>,
    truth: Option<Truth>,
    /// The section stations.
    stations: Vec<Real>,
    /// The slab holding every cut (the thicker of the sections' and the
    /// monitored stations').
    slice: SliceOptions,
    cutter: SectionCutter,
    epochs: Vec<EpochInput>,
    gauge: Option<Gauge>,
    /// The empty unrolled map, when one is asked for.
    map: Option<UnrolledMap>,
    /// The ring stage, with `[rings]`.
    rings: Option<RingStage>,
}

/// A project's rings: the pass's ring stage (layout, design circle,
/// selection) and the measurement's settings.
struct RingStage {
    collector: RingCollector,
    settings: RingSettings,
}

/// The ring stage of `[rings]` `r` in `project` (read from `path`): the
/// profile must be one circle, the log (if any) is read here.
fn ring_stage(path: &Path, project: &Project, r: &Rings, alignment: &Alignment, profiles: &ProfileTable) -> anyhow::Result<RingStage> {
    let design = DesignCircle::of_profiles(profiles).map_err(|e| {
        let profile = project.profile.as_ref().map_or("none is given (the paper's straight-wall arch)".to_string(), |p| format!("`profile` = {}", p.display()));
        anyhow::anyhow!("{}: `rings`: needs a circle profile (kind = \"circle\"); {profile}: {e}", path.display())
    })?;
    let spec = match &r.layout {
        RingsLayout::Regular { width, first_station, first_ring } => LayoutSpec::Regular { width: *width, first_ring: *first_ring, first_station: *first_station },
        RingsLayout::Log(log) => LayoutSpec::Log { rings: io::rings::read_ring_log(log)?, last_width: None },
    };
    let layout = spec.layout(alignment.end(), &r.joints_deg).with_context(|| format!("{}: `rings`", path.display()))?;
    let collector = r.settings.collector(layout, design).with_context(|| format!("{}: `rings`", path.display()))?;
    Ok(RingStage { collector, settings: r.settings })
}

/// The steps of a run of `project`: the axis from the scan (with `[axis]
/// from_scan`), the model, the registration, the pass, the monitoring (with
/// epochs, a gauge or a map), the drawings and the report.
fn steps(project: &Project) -> usize {
    let monitoring = !project.epochs.is_empty() || project.gauge.is_some() || project.unroll.is_some();
    4 + usize::from(monitoring) + usize::from(project.axis.is_some())
}

fn load(path: &Path, observer: &dyn Observer) -> anyhow::Result<Inputs> {
    let project = Project::load(path)?;
    let design = project
        .piles
        .as_ref()
        .map(|p| read_alignment(p, project.alignment_name.as_deref(), None, project.strict_alignment, observer))
        .transpose()?
        .map(|a| a.alignment);
    let design_profiles = io::profile::read_profiles(project.profile.as_deref())?;
    let pairs = project.pairs.as_ref().map(|p| io::pairs::read_pairs(p)).transpose()?;
    let axis = match &project.axis {
        None => None,
        Some(settings) => {
            observer.step(1, steps(&project), "deriving the tunnel's axis from the scan");
            // With pairs the axis is derived from the registered scan; ICP
            // is refused with `[axis] from_scan` (crate::project).
            let registration = project.pairs.as_ref().zip(pairs.as_ref()).map(|(pp, v)| register_scan(&project, v, pp, &project.scan, None)).transpose()?;
            // The default profile (the paper's arch) is no template for a
            // tunnel without design data: only a given one is.
            let design = Design { alignment: design.as_ref(), profiles: project.profile.is_some().then_some(&design_profiles) };
            let derived = io::axis::from_scan(&project.scan, &crate::io::formats::ReadOptions::default(), registration.as_ref().map(|r| &r.1), design, settings)
                .with_context(|| format!("{}: `axis`: the axis of {}", path.display(), project.scan.display()))?;
            let b = &derived.built;
            if !b.converged {
                observer.warn(&format!(
                    "the axis still moved {:.4} m in the last of {} iterations (axis.tolerance {}, axis.contour_tolerance {})",
                    b.moved, b.iterations, settings.options.tolerance, settings.options.contour_tolerance
                ));
            }
            Some(AxisStage { derived, registration })
        }
    };
    let (alignment, profiles) = match &axis {
        Some(a) => (a.derived.alignment().clone(), a.derived.profiles().unwrap_or(design_profiles)),
        None => (design.context("no centreline: `piles` is required without `[axis] from_scan`")?, design_profiles),
    };
    let terrain = match &project.terrain {
        Some(p) => Some(Terrain::new(io::mesh::read_mesh(p)?).with_context(|| format!("terrain {}", p.display()))?),
        None => None,
    };
    let truth = project.truth.as_deref().map(Truth::read).transpose()?;
    let stations = project
        .sections
        .stations
        .resolve(alignment.start(), alignment.end())
        .with_context(|| format!("{}: [sections]", path.display()))?;
    anyhow::ensure!(!stations.is_empty(), "{}: [sections] gives no station", path.display());
    crate::section::stations::check_drawn(stations.len(), 3).with_context(|| format!("{}: [sections]", path.display()))?;
    StatsOptions::default().check_sections(stations.len()).with_context(|| format!("{}: [sections]", path.display()))?;
    if !project.epochs.is_empty() {
        let opts = CompareOptions { sector_deg: project.monitoring.sector_deg, ..CompareOptions::default() };
        opts.check_size(stations.len(), project.epochs.len() + 1).with_context(|| format!("{}: [monitoring]", path.display()))?;
    }
    scan::Source::open(&project.scan)?;
    let epochs = project
        .epochs
        .iter()
        .map(|e| {
            scan::Source::open(&e.scan)?;
            let pairs = e.pairs.as_ref().map(|p| io::pairs::read_pairs(p).map(|v| (p.clone(), v))).transpose()?;
            Ok(EpochInput { label: e.label.clone(), scan: e.scan.clone(), pairs })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let gauge = match &project.gauge {
        None => None,
        Some(GaugeSpec::File(f)) => Some(io::gauge::read_gauge(f)?),
        Some(GaugeSpec::Rectangle { width, height, chamfer, base }) => {
            Some(Gauge::rectangle(*width, *height, *chamfer, *base).with_context(|| format!("{}: [gauge]", path.display()))?)
        }
    };
    let map = match &project.unroll {
        None => None,
        Some(u) => Some(
            UnrolledMap::new(&profiles, alignment.start(), alignment.end(), u.cell_station, u.cell_arc, DEFAULT_BAND)
                .and_then(|m| m.image_size(u.pixels).map(|_| m))
                .with_context(|| format!("{}: [unroll]", path.display()))?,
        ),
    };
    // One cutter for the sections and the monitored stations (the same), at
    // the thicker of their slabs; each is thinned to its own. The map is a
    // stage of the pass, not a cut.
    let monitored = !epochs.is_empty() || gauge.is_some();
    let thickness = if monitored { project.sections.thickness.max(project.monitoring.thickness) } else { project.sections.thickness };
    let slice = SliceOptions { plane: project.sections.plane, thickness, ..SliceOptions::default() };
    let cutter = SectionCutter::new(&alignment, &stations, &slice)?;
    let rings = project.rings.as_ref().map(|r| ring_stage(path, &project, r, &alignment, &profiles)).transpose()?;
    Ok(Inputs { project, alignment, profiles, pairs, axis, terrain, truth, stations, slice, cutter, epochs, gauge, map, rings })
}

/// Bytes this process has read through `read(2)` and friends so far (Linux
/// `/proc/self/io`, `rchar`), for the record of how often the scan was read.
fn process_read_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/io").ok()?;
    text.lines().find_map(|l| l.strip_prefix("rchar:")).and_then(|v| v.trim().parse().ok())
}

/// The outputs of `run` in DIR besides the monitoring writers' files
/// (`sections/` is a directory).
const OUTPUTS: &[&str] = &["model.ply", "deviation.las", "registered.las", "sections.csv", "summary.json", "report.html", AXIS_CSV, BUILT_PROFILE, BUILT_VERTICES];

/// With `[axis] from_scan`: the derived axis as a piles CSV, and the
/// as-built profile TOML and its vertex file ([`io::axis::profile_files`]).
const AXIS_CSV: &str = "axis.csv";
const BUILT_PROFILE: &str = "built_profile.toml";
const BUILT_VERTICES: &str = "built_profile_vertices.txt";

/// The unrolled maps' names: `NAME.png` and `NAME.csv` each.
const MAPS: [&str; 2] = ["unrolled", "unrolled_displacement"];

/// Every file `run` may write in DIR.
fn outputs() -> Vec<String> {
    let monitoring = COMPARISON_FILES.iter().chain(&GAUGE_FILES).chain(&RING_FILES).chain(&RING_EPOCH_FILES).map(|n| n.to_string());
    let maps = MAPS.iter().flat_map(|m| [format!("{m}.png"), format!("{m}.csv")]);
    OUTPUTS.iter().map(|n| n.to_string()).chain(monitoring).chain(maps).collect()
}

/// Rewrites every string of `v` that starts with `from` (a staged path) to
/// start with `to` (where the file ends up).
fn relocate(v: &mut Value, from: &Path, to: &Path) {
    match v {
        Value::String(s) => {
            if let Ok(rest) = Path::new(s.as_str()).strip_prefix(from) {
                *s = to.join(rest).display().to_string();
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| relocate(x, from, to)),
        Value::Object(o) => o.values_mut().for_each(|x| relocate(x, from, to)),
        _ => (),
    }
}

/// What a run produced: the full record (`summary.json`) and its headline
/// figures (what the command line prints on stdout), both with the paths of
/// the files where they ended up.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The full record, as written to `summary.json`.
    pub summary: Value,
    /// Where the files are and the headline figures, metres.
    pub headline: Value,
}

impl Outcome {
    /// The text of `summary.json` (pretty-printed, two-space indents).
    pub fn summary_json(&self) -> String {
        format!("{:#}", self.summary)
    }

    /// The headline as one line of JSON, as `tunnelscan run` prints it.
    pub fn headline_json(&self) -> String {
        self.headline.to_string()
    }
}

/// Runs the workflow of the project file `project` into the directory `out`:
/// checks every input first, writes every output into a staging directory
/// beside `out` and moves them into `out` only when all succeeded (a failed
/// run leaves `out` as it was: not created, no file replaced). What `out`
/// receives is listed in `tunnelscan run --help`.
///
/// # Errors
/// The first input that cannot be read or is invalid (the message names the
/// file and the key), or the step that failed.
pub fn run(project: &Path, out: &Path, options: &RunOptions, observer: &dyn Observer) -> anyhow::Result<Outcome> {
    let path = project;
    let inp = load(path, observer)?;
    let mut inputs: Vec<(&str, &Path)> = vec![("project", path), ("scan", &inp.project.scan)];
    inputs.extend([("piles", inp.project.piles.as_deref()), ("pairs", inp.project.pairs.as_deref())].into_iter().filter_map(|(k, p)| p.map(|p| (k, p))));
    inputs.extend(inp.project.epochs.iter().map(|e| ("epochs.scan", e.scan.as_path())));
    inputs.extend(inp.project.epochs.iter().filter_map(|e| e.pairs.as_deref().map(|p| ("epochs.pairs", p))));
    let log = inp.project.rings.as_ref().and_then(|r| match &r.layout {
        RingsLayout::Log(p) => Some(p.as_path()),
        RingsLayout::Regular { .. } => None,
    });
    inputs.extend(
        [("profile", inp.project.profile.as_deref()), ("terrain", inp.project.terrain.as_deref()), ("truth", inp.project.truth.as_deref()), ("rings.log", log)]
            .into_iter()
            .filter_map(|(k, p)| p.map(|p| (k, p))),
    );
    if out.is_dir() {
        let outputs: Vec<PathBuf> = outputs().iter().map(|n| out.join(n)).collect();
        let named: Vec<(&str, &Path)> = outputs.iter().map(|p| ("--out", p.as_path())).collect();
        io::output::check_outputs(&inputs, &named)?;
        for (name, p) in &inputs {
            let inside = p.canonicalize().ok().zip(out.canonicalize().ok()).is_some_and(|(p, o)| p.starts_with(o.join("sections")));
            anyhow::ensure!(!inside, "{name} {} is inside {}/sections, which run replaces; move it", p.display(), out.display());
        }
    }
    let staging = Staging::new(out)?;
    let final_out = if out.is_absolute() { out.to_path_buf() } else { std::env::current_dir()?.join(out) };
    let outcome = work(&inp, path, staging.dir(), &final_out, options.registered, observer)?;
    staging.commit(out)?;
    Ok(outcome)
}

/// Registers `pairs` by the project's settings, refined by ICP of `scan`
/// against the `fine` design surface when asked; returns the pairs'
/// registration, the final transform and the ICP record.
fn register_scan(
    p: &Project,
    pairs: &[registration::ControlPair],
    pairs_path: &Path,
    scan_path: &Path,
    fine: Option<&crate::mesh::TriMesh>,
) -> anyhow::Result<(Registration, Transform, Value)> {
    let options = RegistrationOptions::default();
    let reg = if p.registration.robust {
        registration::register_robust(pairs, &options, &RobustOptions::default())
    } else {
        registration::register(pairs, &options)
    }
    .with_context(|| format!("registering the pairs of {}", pairs_path.display()))?;
    let Some(fine) = fine else {
        let t = reg.transform;
        return Ok((reg, t, Value::Null));
    };
    let points = scan::sample(scan_path, registration::DEFAULT_SAMPLE_POINTS, &crate::io::formats::ReadOptions::default())?;
    // Only motions the lining determines well are refined: on a gently
    // curved open tube the slide along the axis is observed only through
    // the curvature (eigenvalue ~1e-3 of the largest), where a lining
    // deformation would bias it; those keep the pairs' value.
    // The pairs leave millimetres of error, so a 1 cm cut-off keeps ICP
    // off deformed or damaged lining (what the survey is looking for).
    let icp_options = IcpOptions { observability_threshold: ICP_OBSERVABILITY, max_distance: ICP_MAX_DISTANCE, ..IcpOptions::default() };
    let icp = registration::refine_icp(&points, fine, &reg.transform, &icp_options)
        .with_context(|| format!("ICP of {} against the model", scan_path.display()))?;
    let json = icp.report_json(points.len());
    Ok((reg, icp.transform, json))
}

/// `section` with only the points within `thickness / 2` of its plane.
fn thinned(section: &Section, thickness: Real) -> Section {
    let points = section.points.iter().filter(|p| p.w.abs() <= 0.5 * thickness).copied().collect();
    Section::new(section.frame, section.profile.clone(), points)
}

/// One epoch's monitoring data: the lining samples at the section stations
/// (slabs `[monitoring] thickness` thick) and its unrolled map.
struct EpochData {
    samples: StationSamples,
    map: Option<UnrolledMap>,
}

/// Splits the cut of an epoch (the thicker slab, `inp.slice`) into its
/// sections (thinned to `[sections] thickness`) and, with its map, its
/// monitoring data.
fn split(inp: &Inputs, sections: &[Section], map: Option<UnrolledMap>) -> anyhow::Result<(Vec<Section>, EpochData)> {
    let report: Vec<Section> = sections.iter().map(|s| thinned(s, inp.project.sections.thickness)).collect();
    let monitored: Vec<Section> = sections.iter().map(|s| thinned(s, inp.project.monitoring.thickness)).collect();
    let samples = StationSamples::from_sections(&monitored, DEFAULT_BAND)?;
    Ok((report, EpochData { samples, map }))
}

/// Everything `run` computes and writes, into `out` (the staging directory).
/// Paths in the record and the headline are rewritten to `final_out`.
fn work(inp: &Inputs, path: &Path, out: &Path, final_out: &Path, write_registered: bool, observer: &dyn Observer) -> anyhow::Result<Outcome> {
    let p = &inp.project;
    let plane = p.sections.plane;
    std::fs::create_dir_all(out.join("sections")).with_context(|| format!("creating {}", out.display()))?;
    let monitoring = !inp.epochs.is_empty() || inp.gauge.is_some() || inp.map.is_some();
    let steps = steps(p);
    // The axis from the scan, if any, was step 1 (in `load`).
    let before = usize::from(inp.axis.is_some());
    let axis_json = inp.axis.as_ref().map(|a| write_axis(out, &a.derived)).transpose()?;

    observer.step(before + 1, steps, &format!("sweeping the BIM model in {} m units", p.unit_length));
    let model = sweep(&inp.alignment, &inp.profiles, &SweepOptions { unit_length: p.unit_length, ..SweepOptions::default() })?;
    let model_path = out.join("model.ply");
    io::mesh::write_model(&model_path, &model)?;

    match &inp.pairs {
        Some(pairs) => observer.step(before + 2, steps, &format!("registering the scan from {} control pairs", pairs.len())),
        None => observer.step(before + 2, steps, "no control pairs: the scan is taken as it is (identity registration)"),
    }
    // ICP matches against the design surface, not the S-unit model: a
    // unit lofted straight between sections on a curve of radius R sits
    // up to S²/8R inside it (4 mm for S = 5 m, R = 800 m), which would bias
    // the fit. A 1 m sweep with 0.1 mm chords is within 0.2 mm.
    let fine = if p.registration.icp {
        Some(sweep(&inp.alignment, &inp.profiles, &SweepOptions { unit_length: 1.0, chord_tolerance: 1e-4 })?.intrados_mesh())
    } else {
        None
    };
    let scan_registration = match (inp.axis.as_ref().and_then(|a| a.registration.as_ref()), p.pairs.as_ref().zip(inp.pairs.as_ref())) {
        (Some(r), _) => Some(r.clone()),
        (None, Some((pp, pairs))) => Some(register_scan(p, pairs, pp, &p.scan, fine.as_ref())?),
        (None, None) => None,
    };
    let transform = scan_registration.as_ref().map_or_else(Transform::identity, |r| r.1);
    let reg = scan_registration.as_ref().map(|r| &r.0);
    let epoch_regs = inp
        .epochs
        .iter()
        .map(|e| e.pairs.as_ref().map(|(pp, pairs)| register_scan(p, pairs, pp, &e.scan, fine.as_ref())).transpose())
        .collect::<anyhow::Result<Vec<_>>>()?;

    let ring_collector = inp.rings.as_ref().map(|r| &r.collector);
    let ring_note = ring_collector.map_or(String::new(), |c| format!(", {} segment rings", c.layout.rings().len()));
    observer.step(before + 3, steps, &format!("one pass over the scan: BIM frame, per-point deviation, {} sections{ring_note}", inp.stations.len()));
    let deviation_path = out.join("deviation.las");
    // No distance limit: the deviation stage locates every point, the
    // design circle's included.
    let deviator = Deviator::new(&inp.alignment, &inp.profiles, plane);
    let stages = Stages {
        transform: Some(&transform),
        deviation: Some(&deviator),
        sections: Some(&inp.cutter),
        map: inp.map.as_ref(),
        rings: ring_collector,
        ..Stages::default()
    };
    let mut pass = pass(&p.scan, &stages, Some(&deviation_path), observer)
        .with_context(|| format!("the pass over {}", p.scan.display()))?;
    let deviation = pass.deviation.context("the pass computed no deviation")?;
    let registered = out.join("registered.las");
    if write_registered {
        let stages = Stages { transform: Some(&transform), ..Stages::default() };
        scan::run(&p.scan, &stages, Some(&registered), &|_| ()).with_context(|| format!("writing {}", registered.display()))?;
    }
    let (sections, first) = split(inp, &inp.cutter.sections(pass.slabs.take().unwrap_or_else(|| inp.cutter.buckets()), &inp.profiles), pass.map.take())?;
    // The rings of the first epoch; with epochs, each later epoch's follow.
    let mut ring_results: Vec<RingsResult> = Vec::new();
    if let Some(r) = &inp.rings {
        let result = rings::measure(&r.collector, &pass.rings.take().context("the pass collected no rings")?, &r.settings)?;
        warn_outside_layout(&r.collector, &result, observer);
        ring_results.push(result);
    }
    let mut ring_epochs = None;

    let mut monitor_json = serde_json::Map::new();
    let mut report_monitor = report::Monitoring::default();
    if monitoring {
        observer.step(before + 4, steps, &format!("monitoring: {} later epoch(s), one pass over each", inp.epochs.len()));
        let mut data = vec![first];
        let reading = Reading {
            alignment: &inp.alignment,
            profiles: &inp.profiles,
            stations: &inp.stations,
            slice: &inp.slice,
            deviator: (inp.map.is_some() || ring_collector.is_some()).then_some(&deviator),
            map: inp.map.as_ref(),
            rings: ring_collector,
            read: crate::io::formats::ReadOptions::default(),
            observer,
        };
        for (e, r) in inp.epochs.iter().zip(&epoch_regs) {
            let read = reading.read(&e.scan, r.as_ref().map(|r| &r.1))?;
            if let Some(r) = &inp.rings {
                let result = rings::measure(&r.collector, &read.rings.context("the pass collected no rings")?, &r.settings)?;
                warn_outside_layout(&r.collector, &result, observer);
                ring_results.push(result);
            }
            data.push(split(inp, &read.sections, read.map)?.1);
        }
        let labels: Vec<String> = std::iter::once(p.label.clone()).chain(inp.epochs.iter().map(|e| e.label.clone())).collect();
        if !inp.epochs.is_empty() {
            let opts = CompareOptions { sector_deg: p.monitoring.sector_deg, min_points: p.monitoring.min_points, ..CompareOptions::default() };
            let samples: Vec<StationSamples> = data.iter().map(|d| d.samples.clone()).collect();
            let cmp = compare_epochs(&inp.profiles, &samples, &labels, &opts)?;
            let (sectors_csv, stations_csv) = write_comparison(out, &cmp)?;
            monitor_json.insert("epochs".into(), json!({
                "labels": labels,
                "registrations": inp.epochs.iter().zip(&epoch_regs).map(|(e, r)| json!({
                    "label": e.label,
                    "pairs": e.pairs.as_ref().map(|(pp, v)| json!({"path": pp, "count": v.len()})),
                    "rms": r.as_ref().map(|r| r.0.rms),
                    "matrix": r.as_ref().map(|r| r.1.to_pdal_matrix()),
                    "icp": r.as_ref().map(|r| r.2.clone()),
                })).collect::<Vec<_>>(),
                "comparison": cmp,
                "sectors_csv": sectors_csv,
                "stations_csv": stations_csv,
            }));
            report_monitor.comparison = Some(cmp);
            if inp.rings.is_some() {
                ring_epochs = Some(rings::compare_rings(&labels, &ring_results)?);
            }
        }
        if let Some(gauge) = &inp.gauge {
            let latest = data.last().map(|d| &d.samples).context("no epoch")?;
            let checks = check_gauge(gauge, &inp.profiles, latest, &GaugeOptions::default())?;
            let (gauge_csv, intrusions_csv) = write_gauge(out, &checks)?;
            let intruding: Vec<Real> = checks.iter().filter(|c| !c.intrusions.is_empty()).map(|c| c.station).collect();
            monitor_json.insert("gauge".into(), json!({
                "epoch": labels.last(),
                "polygon": gauge.vertices().iter().map(|q| [q.x, q.y]).collect::<Vec<_>>(),
                "stations": checks,
                "intruding_stations": intruding,
                "gauge_csv": gauge_csv,
                "intrusions_csv": intrusions_csv,
            }));
            report_monitor.gauge = Some(report::GaugeTable { epoch: labels.last().cloned().unwrap_or_default(), checks });
        }
        if let (Some(u), Some(first)) = (p.unroll, data[0].map.as_ref()) {
            let mut maps = vec![(MAPS[0], format!("deviation, {}", labels[0]), first.cells())];
            if let Some(last) = data.last().and_then(|d| d.map.as_ref()).filter(|_| data.len() > 1) {
                maps.push((MAPS[1], format!("displacement, {} relative to {}", labels[labels.len() - 1], labels[0]), last.displacement(first)?));
            }
            let mut files = Vec::new();
            for (name, what, cells) in maps {
                let scale = map_scale(u.scale_mm, &cells)?;
                let (png, csv) = (out.join(format!("{name}.png")), out.join(format!("{name}.csv")));
                write_map(first, &cells, &scale, u.pixels, &png, &csv)?;
                files.push(json!({"value": what, "png": png, "csv": csv, "scale_mm": scale.limit * 1000.0,
                    "cells_with_data": cells.iter().filter(|c| c.value.is_some()).count()}));
                report_monitor.maps.push(report::MapView {
                    title: format!("Unrolled map: {what}"),
                    from: inp.alignment.start(),
                    cell_station: u.cell_station,
                    cell_arc: u.cell_arc,
                    columns: first.columns(),
                    rows: first.rows(),
                    cells,
                    scale,
                });
            }
            monitor_json.insert("maps".into(), json!({"columns": first.columns(), "rows": first.rows(), "files": files}));
        }
    }

    observer.step(steps, steps, "drawing the sections and writing the report");
    let stats_opts = StatsOptions::default();
    let bim = Bim::Swept(model);
    let plane_name = match plane {
        Plane::Normal => "normal",
        Plane::Vertical => "vertical",
    };
    let render = SectionRender {
        bim: &bim,
        terrain: inp.terrain.as_ref(),
        extent: SliceOptions::default().extent,
        unit_length: p.unit_length,
        plane_name,
        stats: &stats_opts,
        scale: crate::svg::DeviationScale::new(p.deviation_tolerance)?,
        out: &out.join("sections"),
        dxf: true,
    };
    let rendered = sections.par_iter().map(|s| render_section(s, &render)).collect::<crate::Result<Vec<_>>>()?;
    write_sections_csv(&out.join("sections.csv"), &rendered)?;

    let truth_rows = match &inp.truth {
        Some(t) => Some(
            rendered
                .iter()
                .map(|r| {
                    crown_deformation(t, &r.stats, &inp.profiles).map(|c| TruthRow {
                        station: c.station,
                        true_deformation: c.planted,
                        recovered: c.recovered,
                    })
                })
                .collect::<crate::Result<Vec<_>>>()?,
        ),
        None => None,
    };
    let (pairs_error, registration_error) = match (&inp.truth, reg.zip(inp.pairs.as_ref())) {
        (Some(t), Some((reg, pairs))) => (
            Some(registration_error(&inp.alignment, &inp.profiles, t, &reg.transform, pairs)?),
            Some(registration_error(&inp.alignment, &inp.profiles, t, &transform, pairs)?),
        ),
        _ => (None, None),
    };
    let tolerance = p.deviation_tolerance;
    let report_path = out.join("report.html");
    let mut input = report_input(inp, reg, &transform, &rendered, truth_rows.as_deref(), registration_error.as_ref().zip(pairs_error.as_ref()), &deviation)?;
    input.monitoring = report_monitor;
    input.rings = inp.rings.as_ref().zip(ring_results.first()).map(|(r, first)| report::RingsView {
        rings: first.rings.clone(),
        joints: first.joints.clone(),
        design: r.collector.design,
        layout: r.collector.layout.clone(),
        tolerances: r.settings.tolerances,
    });
    report::write(&report_path, &input)?;

    let registration_json = match (reg, &scan_registration) {
        (Some(reg), Some((_, _, icp_json))) => json!({
            "pairs": inp.pairs.as_ref().map_or(0, Vec::len),
            "rms": reg.rms,
            "sigma0": reg.sigma0,
            "max_residual": reg.max_residual,
            "rejected": reg.rejected.iter().map(|r| r.id.clone()).collect::<Vec<_>>(),
            "warnings": reg.warnings,
            "matrix": transform.to_pdal_matrix(),
            "icp": icp_json,
            "error_against_truth": registration_error.as_ref().zip(pairs_error.as_ref()).map(|(e, pe)| json!({
                "max": e.max, "rms": e.rms,
                "pairs_max": pe.max, "pairs_rms": pe.rms, "pairs_predicted_rms": pe.predicted_rms,
            })),
        }),
        _ => json!({"pairs": 0, "identity": true, "matrix": transform.to_pdal_matrix()}),
    };
    let mut summary = json!({
        "project": path,
        "model": {"path": model_path, "units": match &bim { Bim::Swept(m) => m.units.len(), Bim::Mesh(_) => 0 }},
        "registration": registration_json,
        "deviation": deviation,
        "sections": rendered.iter().map(|r| {
            let mut v = r.json.clone();
            if let Some(o) = v.as_object_mut() {
                o.remove("sectors");
                o.insert("out_of_tolerance".into(), json!(out_of_tolerance(&r.stats, tolerance)));
            }
            v
        }).collect::<Vec<_>>(),
        "deformation": truth_rows.as_ref().map(|rows| rows.iter().map(|r| json!({
            "station": r.station, "true": r.true_deformation, "recovered": r.recovered,
        })).collect::<Vec<_>>()),
        "monitoring": monitor_json,
        "scan_reads": {
            "scan_bytes": std::fs::metadata(&p.scan).map(|m| m.len()).ok(),
            "pass_bytes_read": pass.bytes_read,
            "process_bytes_read": process_read_bytes(),
        },
        "files": {
            "registered": write_registered.then_some(&registered),
            "deviation": deviation_path,
            "sections": out.join("sections"),
            "sections_csv": out.join("sections.csv"),
            "report": report_path,
            "summary": out.join("summary.json"),
        },
    });
    if let Some(r) = &inp.rings {
        summary["rings"] = rings_json(out, r, &ring_results, ring_epochs.as_ref())?;
    }
    if let Some(a) = axis_json {
        summary["axis"] = a;
    }
    relocate(&mut summary, out, final_out);
    let outcome = Outcome { headline: headline(&summary, &input), summary };
    let summary_path = out.join("summary.json");
    let text = outcome.summary_json();
    io::write_atomic(&summary_path, |w| w.write_all(text.as_bytes()).map_err(|e| crate::Error::io(&summary_path, e)))?;
    Ok(outcome)
}

/// Writes the axis derived from the scan into `out` (`axis.csv`, and the
/// as-built profile `built_profile.toml` with its vertices) and gives the
/// summary's `axis` record ([`crate::axis::workflow::Record`]) with the
/// files.
fn write_axis(out: &Path, derived: &Derived) -> anyhow::Result<Value> {
    let (csv, toml, vertices) = (out.join(AXIS_CSV), out.join(BUILT_PROFILE), out.join(BUILT_VERTICES));
    let mut files = vec![(csv.as_path(), io::axis::piles_csv(derived.alignment()))];
    if let Some(p) = &derived.profile {
        let (t, v) = io::axis::profile_files(p, BUILT_VERTICES);
        files.push((toml.as_path(), t));
        files.push((vertices.as_path(), v));
    }
    io::axis::write_together(&files)?;
    let mut v = serde_json::to_value(derived.record()?)?;
    v["csv"] = json!(csv);
    v["profile_toml"] = json!(derived.profile.as_ref().map(|_| &toml));
    Ok(v)
}

/// Writes the ring tables (and with epochs their changes) into `out` and
/// gives the summary's `rings` record: the first epoch's result
/// ([`RingsResult`]), the design circle, the tolerances, what is beyond
/// them, the files, and with epochs the changes ([`rings::RingEpochs`]).
fn rings_json(out: &Path, stage: &RingStage, results: &[RingsResult], epochs: Option<&rings::RingEpochs>) -> anyhow::Result<Value> {
    let first = results.first().context("no ring result")?;
    let (rings_csv, joints_csv) = write_ring_tables(out, first)?;
    let tolerances = stage.settings.tolerances;
    let beyond = first.beyond(&tolerances);
    let design = &stage.collector.design;
    let mut v = serde_json::to_value(first)?;
    v["design"] = json!({"centre": [design.centre.x, design.centre.y], "radius": design.radius, "invert": design.invert});
    v["tolerances"] = serde_json::to_value(tolerances)?;
    v["beyond_tolerance"] = json!({
        "rings": beyond.rings.len(),
        "joints": beyond.ring_joints.len() + beyond.segment_joints.len(),
        "ring_numbers": beyond.rings,
        "ring_joints": beyond.ring_joints,
        "segment_joints": beyond.segment_joints,
    });
    v["rings_csv"] = json!(rings_csv);
    v["joints_csv"] = json!(joints_csv);
    if let Some(e) = epochs {
        let (rings_csv, joints_csv) = write_ring_epoch_tables(out, e)?;
        let mut ev = serde_json::to_value(e)?;
        ev["rings_csv"] = json!(rings_csv);
        ev["joints_csv"] = json!(joints_csv);
        v["epochs"] = ev;
    }
    Ok(v)
}

/// The largest |v| of `values` with its sign, and where.
fn extreme<T: Copy>(values: impl Iterator<Item = (T, Real)>) -> Option<(T, Real)> {
    values.filter(|(_, v)| v.is_finite()).max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
}

/// The short record printed on stdout: where the files are and the headline
/// figures (metres); the whole record is in `summary.json`.
fn headline(summary: &Value, input: &ReportInput) -> Value {
    let d = &summary["deviation"];
    let max_dev = extreme([d["max_outward"].as_f64(), d["max_inward"].as_f64()].into_iter().flatten().map(|v| ((), v))).map(|x| x.1);
    let m = &input.monitoring;
    let mut convergence = Value::Null;
    let mut settlement = Value::Null;
    if let Some(cmp) = &m.comparison {
        let change = |pick: fn(&crate::monitor::StationComparison) -> &Vec<crate::monitor::Change>| {
            extreme(cmp.stations.iter().flat_map(|s| pick(s).iter().enumerate().filter_map(move |(e, c)| c.value.map(|v| ((s.station, e + 1), v)))))
                .map(|((station, e), v)| json!({"station": station, "epoch": cmp.labels[e], "value": v}))
        };
        convergence = json!(change(|s| &s.springline_chord_change));
        settlement = json!(change(|s| &s.crown_change));
    }
    let clearance = m.gauge.as_ref().and_then(|g| {
        g.checks.iter().filter_map(|c| c.min_clearance.map(|v| (c.station, v))).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(s, v)| {
            json!({"station": s, "min_clearance": v, "epoch": g.epoch, "intruding_stations": g.checks.iter().filter(|c| !c.intrusions.is_empty()).map(|c| c.station).collect::<Vec<_>>()})
        })
    });
    let mon = &summary["monitoring"];
    let mut h = json!({
        "report": summary["files"]["report"],
        "summary": summary["files"]["summary"],
        "points": d["points"],
        "rms": d["rms"],
        "max_deviation": max_dev,
        "registration_rms": summary["registration"]["rms"],
        "sections": summary["sections"].as_array().map_or(0, Vec::len),
        "out_of_tolerance": summary["sections"].as_array().map(|a| a.iter().filter(|s| s["out_of_tolerance"] == json!(true)).map(|s| s["station"].clone()).collect::<Vec<_>>()),
        "epochs": mon["epochs"]["labels"],
        "max_convergence": convergence,
        "max_settlement": settlement,
        "worst_clearance": clearance,
        "maps": mon["maps"]["files"].as_array().map(|a| a.iter().map(|f| f["png"].clone()).collect::<Vec<_>>()),
    });
    let a = &summary["axis"];
    if !a.is_null() {
        h["axis"] = json!({"csv": a["csv"], "length": a["axis"]["length"], "slices": a["axis"]["slices"], "dropped": a["axis"]["dropped"], "converged": a["axis"]["converged"]});
    }
    let r = &summary["rings"];
    if !r.is_null() {
        let rows = r["rings"].as_array().map_or(&[][..], Vec::as_slice);
        let ovality = extreme(rows.iter().filter_map(|x| Some((x["ring"].as_i64()?, x["ovality"].as_f64()?))));
        let offset = extreme(rows.iter().flat_map(|x| ["offset_u", "offset_v"].map(|k| Some((x["ring"].as_i64()?, x[k].as_f64()?)))).flatten());
        h["rings"] = json!({
            "rings": rows.len(),
            "fitted": rows.iter().filter(|x| !x["fit"].is_null()).count(),
            "beyond_tolerance": r["beyond_tolerance"]["rings"],
            "joints_beyond_tolerance": r["beyond_tolerance"]["joints"],
            "max_ovality": ovality.map(|(ring, v)| json!({"ring": ring, "value": v})),
            "max_offset": offset.map(|(ring, v)| json!({"ring": ring, "value": v})),
            "csv": r["rings_csv"],
        });
        let ep = &r["epochs"];
        if !ep.is_null() {
            // The change of largest magnitude over `keys`, every ring and later epoch.
            let largest = |keys: &[&str]| {
                let changes = ep["rings"].as_array().into_iter().flatten().flat_map(|x| {
                    x["changes"].as_array().into_iter().flatten().enumerate().flat_map(move |(e, c)| keys.iter().filter_map(move |k| Some(((x["ring"].as_i64()?, e + 1), c[*k]["value"].as_f64()?))))
                });
                extreme(changes).map(|((ring, e), v)| json!({"ring": ring, "epoch": ep["labels"][e], "value": v}))
            };
            h["rings"]["max_diameter_change"] = json!(largest(&["diameter_h", "diameter_v"]));
            h["rings"]["max_ovality_change"] = json!(largest(&["ovality"]));
            h["rings"]["max_offset_change"] = json!(largest(&["offset_u", "offset_v"]));
        }
    }
    h
}

fn report_input(
    inp: &Inputs,
    reg: Option<&Registration>,
    transform: &Transform,
    rendered: &[SectionOutput],
    truth: Option<&[TruthRow]>,
    error: Option<(&RegistrationError, &RegistrationError)>,
    deviation: &DeviationSummary,
) -> anyhow::Result<ReportInput> {
    let p = &inp.project;
    let crown_height = crown(&inp.profiles.at(inp.alignment.start())).y;
    let mut alignment = AlignmentView::sample(&inp.alignment, 5.0, crown_height, &inp.stations)?;
    if let Some(t) = &inp.terrain {
        alignment.terrain = alignment
            .plan
            .iter()
            .zip(&alignment.road)
            .filter_map(|(xy, sz)| t.height_at(xy.x, xy.y).map(|z| Point2::new(sz.x, z)))
            .collect();
    }
    alignment.built_axis = inp.axis.as_ref().and_then(|a| a.derived.against_design()).map(<[_]>::to_vec);
    let registration = reg.map(|reg| RegistrationSummary { matrix: transform.to_pdal_matrix(), ..RegistrationSummary::from_registration(reg) });
    let fmt_mm = |v: Option<Real>| v.map_or("–".to_string(), |x| format!("{:+.1} mm", 1000.0 * x));
    let mut inputs = vec![
        ("Project".to_string(), p.path.display().to_string()),
        ("Piles".to_string(), p.piles.as_ref().map_or("none (no design alignment)".into(), |x| x.display().to_string())),
        ("Profile".to_string(), p.profile.as_ref().map_or("paper's straight-wall arch".into(), |x| x.display().to_string())),
        ("Unit length S".to_string(), format!("{} m", p.unit_length)),
        ("Scan".to_string(), format!("{} ({} points)", p.scan.display(), deviation.points)),
        (
            "Control pairs".to_string(),
            match (&p.pairs, &inp.pairs) {
                (Some(pp), Some(v)) => format!("{} ({} pairs)", pp.display(), v.len()),
                _ => "none: the scan is taken as it is (identity registration)".into(),
            },
        ),
        ("Alignment".to_string(), format!("stations {:.3} to {:.3}", inp.alignment.start(), inp.alignment.end())),
        (
            "Deviation, whole scan".to_string(),
            format!(
                "{} points in band, {} flagged; mean {}, RMS {}, max out {}, max in {}",
                deviation.in_band,
                deviation.flagged,
                fmt_mm(deviation.mean),
                deviation.rms.map_or("–".into(), |x| format!("{:.1} mm", 1000.0 * x)),
                fmt_mm(deviation.max_outward),
                fmt_mm(deviation.max_inward)
            ),
        ),
    ];
    if let Some(a) = &inp.axis {
        let b = &a.derived.built;
        let every = p.axis.as_ref().map_or(0.0, |s| s.options.every);
        inputs.push((
            "Axis from the scan".to_string(),
            format!(
                "the centreline ({AXIS_CSV}): {} slices every {every} m, {} dropped, {} iterations{}; stations {}",
                b.slices.len(),
                b.dropped.len(),
                b.iterations,
                if b.converged { "" } else { " (not converged)" },
                if p.piles.is_some() { "the design's chainage" } else { "from the first slice" }
            ),
        ));
        if a.derived.profile.is_some() {
            inputs.push(("As-built profile".to_string(), format!("the scan's median contour about the axis ({BUILT_PROFILE}), measured against")));
        }
    }
    if let Some((e, pe)) = error {
        inputs.push((
            "Registration error vs truth".to_string(),
            format!(
                "pairs: max {:.2} mm, RMS {:.2} mm over the lining (predicted from the pick noise and the pairs' geometry: RMS {:.2} mm); final{}: max {:.2} mm, RMS {:.2} mm",
                1000.0 * pe.max,
                1000.0 * pe.rms,
                1000.0 * pe.predicted_rms,
                if p.registration.icp { " (after ICP)" } else { "" },
                1000.0 * e.max,
                1000.0 * e.rms
            ),
        ));
    }
    let sections = rendered
        .iter()
        .map(|r| SectionEntry {
            station: r.stats.station,
            svg: r.svg.clone(),
            stats: report::SectionStats {
                station: r.stats.station,
                points: r.stats.points,
                mean: r.stats.mean.unwrap_or(f64::NAN),
                rms: r.stats.rms.unwrap_or(f64::NAN),
                max_outward: r.stats.max_outward.unwrap_or(f64::NAN),
                max_inward: r.stats.max_inward.unwrap_or(f64::NAN),
                overbreak_area: r.stats.overbreak_area,
                underbreak_area: r.stats.underbreak_area,
                cover: r.cover,
                coverage: r.stats.coverage,
                largest_gap: r.stats.largest_gap,
            },
        })
        .collect();
    Ok(ReportInput {
        title: format!("Tunnel scan vs BIM — {}", p.path.file_name().map_or("project".into(), |n| n.to_string_lossy().to_string())),
        inputs,
        registration,
        alignment,
        sections,
        tolerance: p.deviation_tolerance,
        truth: truth.map(|t| t.to_vec()),
        monitoring: report::Monitoring::default(),
        rings: None,
    })
}

/// The library error that made a run fail: the first in its chain of what
/// the run was doing. `None` when the run refused a value of the project
/// file itself. What the C ABI and Python report the failure's kind by.
pub fn cause(e: &anyhow::Error) -> Option<&crate::Error> {
    e.chain().find_map(|c| c.downcast_ref::<crate::Error>())
}

/// Reads a centreline file, strictly or not, and warns `observer` about each
/// discontinuity it read past ([`crate::alignment::design::Discontinuity`]).
///
/// # Errors
/// The file's, as [`io::alignment::read_alignment_with`] gives them.
pub fn read_alignment(path: &Path, name: Option<&str>, elevation: Option<Real>, strict: bool, observer: &dyn Observer) -> crate::Result<io::alignment::ImportedAlignment> {
    use io::alignment::{read_alignment_with, Continuity};
    let continuity = if strict { Continuity::Strict } else { Continuity::Lenient };
    let imported = read_alignment_with(path, name, elevation, continuity)?;
    if let Some(layout) = &imported.layout {
        for d in layout.discontinuities() {
            observer.warn(&format!(
                "{}: alignment `{}` {d}; each element is evaluated from its own start (--strict refuses such a file)",
                path.display(),
                layout.name()
            ));
        }
    }
    Ok(imported)
}

/// Tells `observer` how many located points were beyond the layout's stations.
pub fn warn_outside_layout(collector: &RingCollector, result: &RingsResult, observer: &dyn Observer) {
    if let Some(n) = result.counts.map(|c| c.outside_layout).filter(|&n| n > 0) {
        let (from, to) = collector.layout.span();
        observer.warn(&format!("{n} located points are outside the ring layout's stations {from} .. {to} (counted, not fitted)"));
    }
}
