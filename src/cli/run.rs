//! `tunnelscan run | demo`: the paper's whole workflow on a project file, and
//! the built-in demo cases that generate a project and run it. Arguments and
//! printing only: the workflow is [`tunnelscan::pipeline::run`].

use super::progress::Terminal;
use anyhow::Context;
use serde_json::Value;
use std::path::PathBuf;
use tunnelscan::demo::{self, DemoOptions};
use tunnelscan::math::Real;
use tunnelscan::pipeline::{self, RunOptions};

/// Run the whole workflow on a project file: model, registration, per-point
/// deviation, sections, and (when the project asks) epoch comparison,
/// clearance gauge and unrolled map; the report.
///
/// PROJECT.toml names the inputs (paths relative to it): `piles`, `profile`,
/// `unit_length`, `scan` (in the scanner's frame), `pairs` (scan↔BIM control
/// points), `terrain`, optional `truth`, a `[sections]` table (`every`,
/// `from`, `to`, `at`, `thickness`, `plane`), `[registration]` (`robust`,
/// `icp`) and `[thresholds]` (`deviation_tolerance`, metres). Monitoring,
/// optional: `label` (the scan's epoch label); `[[epochs]]` tables, one per
/// later scan of the same tunnel (`label`, `scan`, `pairs`: its own control
/// pairs, registered as the first; without, the scan must be in the BIM
/// frame); `[monitoring]` (`thickness` of the comparison slabs at the section
/// stations, default 1 m; `sector_deg`, default 10; `min_points`, default 20);
/// `[gauge]` (`file` = a `u,v` polygon CSV, or `width`, `height`, `chamfer`,
/// `base` of a rectangle with 45° top chamfers, metres), checked against the
/// latest epoch; `[unroll]` (`cell_station`, default 1 m; `cell_arc`,
/// default 0.25 m; `scale_mm`; `pixels`). Shield tunnels, optional: `[rings]`
/// (the profile a circle): the layout (`width`, `first_station`,
/// `first_ring`, or `log` = the ring build log), `joints_deg`, the
/// tolerances `offset_tolerance` (m), `ovality_tolerance`, `step_tolerance`
/// (m), and `tunnelscan rings`' options by their flag names with
/// underscores (see `tunnelscan rings --help`). Old tunnels and mines
/// without design data, optional: `[axis]` with `from_scan = true` makes the
/// centreline the axis derived from the scan (as `tunnelscan axis` derives
/// it; its options by their flag names with underscores, see `tunnelscan
/// axis --help`) and, with `built_profile` (default: true when no `profile`
/// is given), the design profile the scan's own median contour; `piles` and
/// `pairs` are then optional: `piles` is the design the axis is derived
/// against (its chainage; the report charts the built axis against it),
/// and without `pairs` the scan is registered by the identity (it is
/// already in the frame of the design or, without one, of its own axis);
/// with `pairs` it is registered by them first (ICP is refused). Without
/// `[axis] from_scan`, `piles` and `pairs` are required. Displacements are later
/// minus first along the design normal, positive outward; chord and crown changes
/// negative = closing / settling; clearance negative = intrusion (see
/// `tunnelscan compare --help`, `gauge --help`, `unroll --help`).
///
/// Every input is read and checked first; outputs are written into a
/// staging directory beside DIR and moved into DIR only when everything
/// succeeded, so a failed run leaves DIR as it was (not created, no file
/// replaced). An E57 scan is read whole, every setup with its pose applied.
/// Each scan is read once (plus a strided sample of it for ICP):
/// DIR receives `model.ply`, `deviation.las` (the first scan in the BIM
/// frame, every attribute kept, plus `Station`, `Lateral`, `Vertical`,
/// `Deviation`), `sections/` (`section_<station>.svg|csv|dxf`),
/// `sections.csv`, with epochs `compare_sectors.csv` and
/// `compare_stations.csv`, with a gauge `gauge.csv` and `intrusions.csv`,
/// with a map `unrolled.png|csv` (deviation of the first epoch) and with
/// epochs `unrolled_displacement.png|csv` (latest minus first), with
/// `[rings]` `rings.csv` and `joints.csv` (the first epoch's ring table and
/// joint steps as `tunnelscan rings` writes them, from the same pass) and
/// with epochs `rings_epochs.csv` and `joints_epochs.csv` (per ring the
/// change of each later epoch in diameters, ovality and centre offsets, per
/// joint sector the step change; see `tunnelscan compare --help`),
/// `summary.json` (the full record) and `report.html` (one self-contained
/// page); with `[axis] from_scan` also `axis.csv` (the derived axis as
/// piles, what every command takes as --alignment) and with an as-built
/// profile `built_profile.toml` and `built_profile_vertices.txt`, and
/// summary.json gains `axis` (as `tunnelscan axis` prints it, with the
/// files); with --registered also `registered.las` (the scan in the BIM frame
/// without the extra dimensions, a second pass). Prints a short JSON on
/// stdout (paths and headline figures, metres: deviation RMS and largest,
/// largest chord and crown change, least clearance) and the same for a
/// person on stderr.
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
/// 280, and nine control pairs picked with 1 mm noise; a second epoch scanned
/// from other setups (every 11 m) in another frame with its own pairs, the
/// lining moved since by a wall convergence of 8 mm per wall over stations
/// 200–260 and a crown settlement of 12 mm over 380–420; a 6.4 m × 4.9 m
/// road gauge and an unrolled map. DIR/input holds the generated project
/// (tunnel.toml and its files, truth.json and truth_2.json); DIR holds the
/// results as `tunnelscan run` writes them, with the recovered deformation
/// compared against the truth in report.html.
///
/// With --shield, a metro tunnel instead: 300 m on a straight and a 300 m
/// radius curve at a 3 % grade, a circle of R = 2.75 m (0.3 m segments) with
/// a track bed, lined with 1.2 m rings of five segments, their centres
/// wriggling (±20 mm) and ovalised (to 4 ‰), a squatting zone (rings 58–64,
/// to 7 ‰), a settled zone (rings 196–206, to 65 mm), a ring standing 8 mm
/// proud (120), a stepped segment (ring 150), a cable tray and a walkway
/// hiding parts of the lining, scanned every 10 m; the truth file holds every
/// ring's planted shape (field `shield`) and tunnel.toml the `[rings]` table.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan demo --out demo\n  (open demo/report.html)\n  tunnelscan demo --shield --out shield-demo")]
pub struct DemoArgs {
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "demo")]
    out: PathBuf,
    /// Angular step of the simulated scanner, degrees (smaller = denser scan).
    #[arg(long, value_name = "DEG", default_value_t = DemoOptions::default().step_deg)]
    step_deg: Real,
    /// Seed of the simulated noise and transform.
    #[arg(long, default_value_t = DemoOptions::default().seed)]
    seed: u64,
    /// The shield tunnel demo (segment rings) instead of the paper's road tunnel.
    #[arg(long)]
    shield: bool,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
}

/// Runs `tunnelscan run`.
pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let done = pipeline::run(&a.project, &a.out, &RunOptions { registered: a.registered }, &Terminal::new(a.quiet))?;
    print_summary(&done.headline);
    super::print_line(&done.headline_json())
}

/// Runs `tunnelscan demo`.
pub fn demo(a: DemoArgs) -> anyhow::Result<()> {
    let input = a.out.join("input");
    let terminal = Terminal::new(a.quiet);
    let project = if a.shield {
        let opts = demo::ShieldDemoOptions { step_deg: a.step_deg, seed: a.seed, ..demo::ShieldDemoOptions::default() };
        terminal.say(&format!("generating the shield demo case into {}", input.display()));
        demo::generate_shield(&input, &opts).context("generating the shield demo case")?.project
    } else {
        let opts = DemoOptions { step_deg: a.step_deg, seed: a.seed, ..DemoOptions::default() };
        terminal.say(&format!("generating the demo case (two epochs) into {}", input.display()));
        demo::generate(&input, &opts).context("generating the demo case")?.project
    };
    let done = pipeline::run(&project, &a.out, &RunOptions::default(), &terminal)?;
    print_summary(&done.headline);
    super::print_line(&done.headline_json())
}

/// The headline for a person, on stderr.
fn print_summary(h: &Value) {
    let mm = |v: &Value| v.as_f64().map_or("–".into(), |x| format!("{:+.1} mm", 1000.0 * x));
    let mut lines = vec![
        format!("{} points; deviation RMS {}, largest {}; registration RMS {}", h["points"], mm(&h["rms"]).trim_start_matches('+'), mm(&h["max_deviation"]), mm(&h["registration_rms"]).trim_start_matches('+')),
        format!("{} sections, {} beyond tolerance", h["sections"], h["out_of_tolerance"].as_array().map_or(0, Vec::len)),
    ];
    for (key, what) in [("max_convergence", "largest springline chord change"), ("max_settlement", "largest crown change")] {
        let c = &h[key];
        if !c.is_null() {
            lines.push(format!("{what}: {} at station {} ({})", mm(&c["value"]), c["station"], c["epoch"].as_str().unwrap_or("")));
        }
    }
    let g = &h["worst_clearance"];
    if !g.is_null() {
        let n = g["intruding_stations"].as_array().map_or(0, Vec::len);
        lines.push(format!("gauge: least clearance {} at station {} ({}), {n} station(s) with intrusions", mm(&g["min_clearance"]), g["station"], g["epoch"].as_str().unwrap_or("")));
    }
    let r = &h["rings"];
    if !r.is_null() {
        let at = |k: &str, unit: fn(f64) -> String| r[k]["value"].as_f64().map_or("–".into(), |v| format!("{} at ring {}", unit(v), r[k]["ring"]));
        lines.push(format!(
            "rings: {} fitted of {}, {} beyond tolerance, {} joint(s) with a step beyond tolerance; largest ovality {}, largest centre offset {}",
            r["fitted"],
            r["rings"],
            r["beyond_tolerance"],
            r["joints_beyond_tolerance"],
            at("max_ovality", |v| format!("{:.2} ‰", 1000.0 * v)),
            at("max_offset", |v| format!("{:+.1} mm", 1000.0 * v)),
        ));
        if !r["max_diameter_change"].is_null() {
            let change = |k: &str, unit: fn(f64) -> String| {
                r[k]["value"].as_f64().map_or("–".into(), |v| format!("{} at ring {} ({})", unit(v), r[k]["ring"], r[k]["epoch"].as_str().unwrap_or("")))
            };
            lines.push(format!(
                "ring changes: largest diameter {}, ovality {}, centre offset {}",
                change("max_diameter_change", |v| format!("{:+.1} mm", 1000.0 * v)),
                change("max_ovality_change", |v| format!("{:+.2} ‰", 1000.0 * v)),
                change("max_offset_change", |v| format!("{:+.1} mm", 1000.0 * v)),
            ));
        }
    }
    lines.push(format!("report: {}", h["report"].as_str().unwrap_or("")));
    for l in lines {
        eprintln!("tunnelscan: {l}");
    }
}

