//! `tunnelscan run | demo`: the paper's whole workflow on a project file —
//! BIM sweep → registration (pairs, optionally ICP) → ONE pass over the scan
//! (transform, per-point deviation, sections) → report — and the built-in
//! demo case that generates a project and runs it. Glue only: every step is a
//! library call.

use super::load_profiles;
use super::section::{progress_bar, render_section, Bim, SectionRender};
use anyhow::Context;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
use tunnelscan::alignment::{Alignment, Plane};
use tunnelscan::demo::{self, DemoOptions};
use tunnelscan::io;
use tunnelscan::math::{Point2, Real};
use tunnelscan::model::{sweep, SweepOptions};
use tunnelscan::profile::ProfileTable;
use tunnelscan::project::Project;
use tunnelscan::registration::{self, IcpOptions, Registration, RegistrationOptions, RobustOptions, Transform};
use tunnelscan::report::{self, AlignmentView, RegistrationSummary, ReportInput, SectionEntry, TruthRow};
use tunnelscan::scan::{self, DeviationSummary, Stages};
use tunnelscan::section::{self, Deviator, SectionCutter, SliceOptions, StatsOptions};
use tunnelscan::simulate::check::{crown, crown_deformation, registration_error, RegistrationError};
use tunnelscan::simulate::Truth;
use tunnelscan::terrain::Terrain;

/// Run the whole workflow on a project file: model, registration, per-point
/// deviation, sections, report.
///
/// PROJECT.toml names the inputs (paths relative to it): `piles`, `profile`,
/// `unit_length`, `scan` (in the scanner's frame), `pairs` (scan↔BIM control
/// points), `terrain`, optional `truth`, a `[sections]` table (`every`,
/// `from`, `to`, `at`, `thickness`, `plane`), `[registration]` (`robust`,
/// `icp`) and `[thresholds]` (`deviation_tolerance`). Every input is read and
/// checked before anything is written. The scan is read once (plus a strided
/// sample of it for ICP): DIR receives `model.ply`, `deviation.las` (the scan
/// in the BIM frame, every attribute kept, plus `Station`, `Lateral`,
/// `Vertical`, `Deviation`), `sections/` (`section_<station>.svg|csv|dxf`),
/// `sections.csv`, `summary.json` and `report.html` (one self-contained
/// page), and with --registered also `registered.las` (the scan in the BIM
/// frame without the extra dimensions, a second pass). Prints the summary as
/// JSON.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  tunnelscan run tunnel.toml --out results/\n  (open results/report.html)")]
pub struct RunArgs {
    /// The project file.
    #[arg(value_name = "PROJECT.toml")]
    project: PathBuf,
    /// Output directory (created; files in it are replaced).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Also write DIR/registered.las: the scan in the BIM frame with its own
    /// attributes only (deviation.las holds the same points with the extra
    /// dimensions; this costs a second pass over the scan).
    #[arg(long)]
    registered: bool,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
}

/// Generate the paper's case and run the whole workflow on it.
///
/// The demo is the paper's 515 m road tunnel (straight-wall arch h = 1.56 m,
/// r = 4.2 m, d = 0.2 m, units of S = 5 m) on a curved (R = 800 m), graded
/// (1.5 %) alignment under a synthetic hill, scanned by a simulated
/// terrestrial laser scanner every 10 m (1° steps, 2 mm range noise) in its own
/// coordinate frame, with a 15 mm crown settlement between stations 240 and
/// 280, and nine control pairs picked with 1 mm noise. DIR/input holds the
/// generated project (tunnel.toml and its files, and truth.json); DIR holds
/// the results as `tunnelscan run` writes them, with the recovered
/// deformation compared against the truth in report.html.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example:\n  tunnelscan demo --out demo\n  (open demo/report.html)")]
pub struct DemoArgs {
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "demo")]
    out: PathBuf,
    /// Angular step of the simulated scanner, degrees (smaller = denser scan).
    #[arg(long, value_name = "DEG", default_value_t = DemoOptions::default().step_deg)]
    step_deg: Real,
    /// Seed of the simulated noise and transform.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
}

/// Smallest normal-equation eigenvalue, relative to the largest, of a motion
/// that ICP refines in `run` (see [`IcpOptions::observability_threshold`]).
const ICP_OBSERVABILITY: Real = 1e-2;

/// Scan points farther than this from the model are not matched by ICP in
/// `run`, metres.
const ICP_MAX_DISTANCE: Real = 0.01;

/// Most scan points ICP matches in `run` (a strided sample of the scan).
const ICP_SAMPLE: usize = 100_000;

/// Runs `tunnelscan run`.
pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let summary = run_project(&a.project, &a.out, a.registered, a.quiet)?;
    super::print_json(&summary)
}

/// Runs `tunnelscan demo`.
pub fn demo(a: DemoArgs) -> anyhow::Result<()> {
    let input = a.out.join("input");
    let opts = DemoOptions { step_deg: a.step_deg, seed: a.seed, ..DemoOptions::default() };
    say(a.quiet, &format!("generating the demo case into {}", input.display()));
    let files = demo::generate(&input, &opts).context("generating the demo case")?;
    let summary = run_project(&files.project, &a.out, false, a.quiet)?;
    eprintln!("tunnelscan: report written to {}", a.out.join("report.html").display());
    super::print_json(&summary)
}

fn say(quiet: bool, message: &str) {
    if !quiet {
        eprintln!("tunnelscan: {message}");
    }
}

/// Everything read and checked before any output is written.
struct Inputs {
    project: Project,
    alignment: Alignment,
    profiles: ProfileTable,
    pairs: Vec<registration::ControlPair>,
    terrain: Option<Terrain>,
    truth: Option<Truth>,
    stations: Vec<Real>,
    cutter: SectionCutter,
}

fn load(path: &Path) -> anyhow::Result<Inputs> {
    let project = Project::load(path)?;
    let alignment = io::alignment::read_alignment(&project.piles, project.alignment_name.as_deref(), None)?.alignment;
    let profiles = load_profiles(project.profile.as_deref())?;
    let pairs = io::pairs::read_pairs(&project.pairs)?;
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
    let slice = SliceOptions { plane: project.sections.plane, thickness: project.sections.thickness, ..SliceOptions::default() };
    let cutter = SectionCutter::new(&alignment, &stations, &slice)?;
    scan::Source::open(&project.scan)?;
    Ok(Inputs { project, alignment, profiles, pairs, terrain, truth, stations, cutter })
}

/// Bytes this process has read through `read(2)` and friends so far (Linux
/// `/proc/self/io`, `rchar`), for the record of how often the scan was read.
fn process_read_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/io").ok()?;
    text.lines().find_map(|l| l.strip_prefix("rchar:")).and_then(|v| v.trim().parse().ok())
}

/// The workflow; returns the summary also written to `out/summary.json`.
fn run_project(path: &Path, out: &Path, write_registered: bool, quiet: bool) -> anyhow::Result<Value> {
    let inp = load(path)?;
    let p = &inp.project;
    let plane = p.sections.plane;
    std::fs::create_dir_all(out.join("sections")).with_context(|| format!("creating {}", out.display()))?;

    say(quiet, &format!("[1/4] sweeping the BIM model in {} m units", p.unit_length));
    let model = sweep(&inp.alignment, &inp.profiles, &SweepOptions { unit_length: p.unit_length, ..SweepOptions::default() })?;
    let model_path = out.join("model.ply");
    io::mesh::write_model(&model_path, &model)?;

    say(quiet, &format!("[2/4] registering the scan from {} control pairs", inp.pairs.len()));
    let options = RegistrationOptions::default();
    let reg = if p.registration.robust {
        registration::register_robust(&inp.pairs, &options, &RobustOptions::default())
    } else {
        registration::register(&inp.pairs, &options)
    }
    .with_context(|| format!("registering the pairs of {}", p.pairs.display()))?;
    let mut transform = reg.transform;
    let mut icp_json = Value::Null;
    if p.registration.icp {
        let points = scan::sample(&p.scan, ICP_SAMPLE)?;
        // Only motions the lining determines well are refined: on a gently
        // curved open tube the slide along the axis is observed only through
        // the curvature (eigenvalue ~1e-3 of the largest), where a lining
        // deformation would bias it; those keep the pairs' value.
        // The pairs leave millimetres of error, so a 1 cm cut-off keeps ICP
        // off deformed or damaged lining (what the survey is looking for).
        let icp_options =
            IcpOptions { observability_threshold: ICP_OBSERVABILITY, max_distance: ICP_MAX_DISTANCE, ..IcpOptions::default() };
        // ICP matches against the design surface, not the S-unit model: a
        // unit lofted straight between sections on a curve of radius R sits
        // up to S²/8R inside it (4 mm for S = 5 m, R = 800 m), which would bias
        // the fit. A 1 m sweep with 0.1 mm chords is within 0.2 mm.
        let fine = sweep(&inp.alignment, &inp.profiles, &SweepOptions { unit_length: 1.0, chord_tolerance: 1e-4 })?;
        let icp = registration::refine_icp(&points, &fine.intrados_mesh(), &reg.transform, &icp_options)
            .with_context(|| format!("ICP of {} against the model", p.scan.display()))?;
        icp_json = json!({
            "iterations": icp.iterations,
            "correspondences": icp.correspondences,
            "initial_rms": icp.initial_rms,
            "rms": icp.rms,
            "unobservable": icp.unobservable.len(),
            "warnings": icp.warnings,
        });
        transform = icp.transform;
    }

    say(quiet, &format!("[3/4] one pass over the scan: BIM frame, per-point deviation, {} sections", inp.stations.len()));
    let deviation_path = out.join("deviation.las");
    let deviator = Deviator::new(&inp.alignment, &inp.profiles, plane);
    let stages = Stages { transform: Some(&transform), deviation: Some(&deviator), sections: Some(&inp.cutter), ..Stages::default() };
    let bar = progress_bar(&p.scan, quiet)?;
    let mut pass = scan::run(&p.scan, &stages, Some(&deviation_path), &|n| bar.set_position(n))
        .with_context(|| format!("the pass over {}", p.scan.display()))?;
    bar.finish_and_clear();
    let deviation = pass.deviation.context("the pass computed no deviation")?;
    let registered = out.join("registered.las");
    if write_registered {
        let stages = Stages { transform: Some(&transform), ..Stages::default() };
        scan::run(&p.scan, &stages, Some(&registered), &|_| ()).with_context(|| format!("writing {}", registered.display()))?;
    }
    let sections = inp.cutter.sections(pass.slabs.take().unwrap_or_else(|| inp.cutter.buckets()), &inp.profiles);

    say(quiet, "[4/4] drawing the sections and writing the report");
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
        scale: tunnelscan::svg::DeviationScale::new(p.deviation_tolerance)?,
        out: &out.join("sections"),
        dxf: true,
    };
    let rendered = sections.par_iter().map(|s| render_section(s, &render)).collect::<anyhow::Result<Vec<_>>>()?;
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
                .collect::<tunnelscan::Result<Vec<_>>>()?,
        ),
        None => None,
    };
    let (pairs_error, registration_error) = match &inp.truth {
        Some(t) => (
            Some(registration_error(&inp.alignment, &inp.profiles, t, &reg.transform, &inp.pairs)?),
            Some(registration_error(&inp.alignment, &inp.profiles, t, &transform, &inp.pairs)?),
        ),
        None => (None, None),
    };
    let tolerance = p.deviation_tolerance;
    let report_path = out.join("report.html");
    report::write(
        &report_path,
        &report_input(&inp, &reg, &transform, &rendered, truth_rows.as_deref(), registration_error.as_ref().zip(pairs_error.as_ref()), &deviation)?,
    )?;

    let summary = json!({
        "project": path,
        "model": {"path": model_path, "units": match &bim { Bim::Swept(m) => m.units.len(), Bim::Mesh(_) => 0 }},
        "registration": {
            "pairs": inp.pairs.len(),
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
        },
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
        },
    });
    let summary_path = out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary)?;
    io::write_atomic(&summary_path, |w| w.write_all(text.as_bytes()).map_err(|e| tunnelscan::Error::io(&summary_path, e)))?;
    Ok(summary)
}

fn out_of_tolerance(s: &section::SectionStats, tolerance: Real) -> bool {
    s.max_outward.is_some_and(|d| d > tolerance) || s.max_inward.is_some_and(|d| -d > tolerance)
}

fn write_sections_csv(path: &Path, rendered: &[super::section::SectionOutput]) -> anyhow::Result<()> {
    let opt = |v: Option<Real>| v.map_or(String::new(), |x| x.to_string());
    io::write_atomic(path, |w| {
        let err = |e| tunnelscan::Error::io(path, e);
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

fn report_input(
    inp: &Inputs,
    reg: &Registration,
    transform: &Transform,
    rendered: &[super::section::SectionOutput],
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
    let mut registration = RegistrationSummary::from_registration(reg);
    registration.matrix = transform.to_pdal_matrix();
    let fmt_mm = |v: Option<Real>| v.map_or("–".to_string(), |x| format!("{:+.1} mm", 1000.0 * x));
    let mut inputs = vec![
        ("Project".to_string(), p.path.display().to_string()),
        ("Piles".to_string(), p.piles.display().to_string()),
        ("Profile".to_string(), p.profile.as_ref().map_or("paper's straight-wall arch".into(), |x| x.display().to_string())),
        ("Unit length S".to_string(), format!("{} m", p.unit_length)),
        ("Scan".to_string(), format!("{} ({} points)", p.scan.display(), deviation.points)),
        ("Control pairs".to_string(), format!("{} ({} pairs)", p.pairs.display(), inp.pairs.len())),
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
        registration: Some(registration),
        alignment,
        sections,
        tolerance: p.deviation_tolerance,
        truth: truth.map(|t| t.to_vec()),
    })
}
