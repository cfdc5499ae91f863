//! Command-line front end: argument parsing, file loading and JSON output.
//! No geometry lives here; every subcommand calls the library.
//!
//! Conventions: machine-readable results are JSON on stdout, messages go to
//! stderr prefixed `tunnelscan:`, and the exit code is 0 on success, 1 when the
//! command failed (bad input, I/O), 2 for a usage error (from clap).

mod alignment;
mod axis;
mod geometry;
mod monitor;
mod progress;
mod register;
mod ring_layout;
mod rings;
mod run;
mod section;
mod simulate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Scan-vs-BIM monitoring of tunnels: centreline, BIM sweep, registration,
/// cross-sections.
///
/// Stations (chainage) are metres along the centreline, as given by the piles
/// file (`station,x,y,z`) or by a design alignment's chainage (LandXML 1.2,
/// IFC 4.3; see `tunnelscan alignment`). Section coordinates are `u` (lateral,
/// positive to the left looking towards increasing station) and `v` (up),
/// metres from the road centreline. Deviations are positive outside the design intrados (overbreak,
/// outward displacement) and negative inside (underbreak, convergence).
#[derive(Debug, Parser)]
#[command(name = "tunnelscan", version, about, long_about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Alignment(alignment::AlignmentArgs),
    Model(geometry::ModelArgs),
    Locate(geometry::LocateArgs),
    Frame(geometry::FrameArgs),
    Profile(geometry::ProfileArgs),
    Register(register::RegisterArgs),
    Section(section::SectionArgs),
    Deviation(section::DeviationArgs),
    Simulate(simulate::SimulateArgs),
    Run(run::RunArgs),
    Demo(run::DemoArgs),
    Compare(monitor::CompareArgs),
    Gauge(monitor::GaugeArgs),
    Unroll(monitor::UnrollArgs),
    Rings(rings::RingsArgs),
    Axis(axis::AxisArgs),
}

/// Parses the command line, runs the command and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            if is_broken_pipe(&err) {
                return ExitCode::SUCCESS;
            }
            eprintln!("tunnelscan: {err:#}");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Alignment(a) => alignment::run(a),
        Command::Model(a) => geometry::model(a),
        Command::Locate(a) => geometry::locate(a),
        Command::Frame(a) => geometry::frame(a),
        Command::Profile(a) => geometry::profile(a),
        Command::Register(a) => register::run(a),
        Command::Section(a) => section::section(a),
        Command::Deviation(a) => section::deviation(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Run(a) => run::run(a),
        Command::Demo(a) => run::demo(a),
        Command::Compare(a) => monitor::compare(a),
        Command::Gauge(a) => monitor::gauge(a),
        Command::Unroll(a) => monitor::unroll(a),
        Command::Rings(a) => rings::run(a),
        Command::Axis(a) => axis::run(a),
    }
}

/// A write to a closed stdout (`tunnelscan … | head -c 1`), wherever it was
/// wrapped: a plain I/O error, the JSON writer's, or the library's.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    use std::io::ErrorKind::BrokenPipe;
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == BrokenPipe)
            || e.downcast_ref::<serde_json::Error>().is_some_and(|j| j.io_error_kind() == Some(BrokenPipe))
            || matches!(e.downcast_ref::<tunnelscan::Error>(), Some(tunnelscan::Error::Io { cause, .. }) if cause.kind() == BrokenPipe)
    })
}

/// The centreline argument group every command shares (`#[command(flatten)]`).
#[derive(Debug, clap::Args)]
pub struct CentrelineArgs {
    /// Centreline file, recognised by its content: a piles CSV (header
    /// `station,x,y,z`, metres, strictly increasing stations), a LandXML 1.2 file
    /// (Alignments/Alignment: lines, arcs, clothoids, profile) or an IFC 4.3 file
    /// (IfcAlignment). Design files are converted to metres; their stations are
    /// the file's chainage. `--piles` is the same option. Coordinates and
    /// stations within ±1e8 m; consecutive piles' station step between half
    /// and twice their distance (stations and coordinates both in metres).
    #[arg(long = "alignment", visible_alias = "piles", value_name = "FILE")]
    alignment: std::path::PathBuf,
    /// The alignment to use when the design file holds several (without it,
    /// such a file is an error listing their names).
    #[arg(long, value_name = "NAME")]
    alignment_name: Option<String>,
    /// Height, metres, of a design alignment without a vertical profile
    /// (default 0); not used when the file has one, nor for piles.
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    elevation: Option<f64>,
    /// Refuse a design file whose consecutive elements do not meet exactly
    /// (a gap over 1 mm, a kink over 1e-4 rad, a clothoid's curvature jump)
    /// instead of reading each element from its own start with a warning.
    #[arg(long)]
    strict: bool,
}

impl CentrelineArgs {
    /// Reads the centreline file (`tunnelscan::io::alignment::read_alignment_with`),
    /// warning about its discontinuities.
    fn load(&self) -> anyhow::Result<tunnelscan::io::alignment::ImportedAlignment> {
        load_alignment(&self.alignment, self.alignment_name.as_deref(), self.elevation, self.strict)
    }

    /// The centreline every command works on.
    fn alignment(&self) -> anyhow::Result<tunnelscan::alignment::Alignment> {
        Ok(self.load()?.alignment)
    }
}

/// Reads a centreline file, strictly or not, warning on stderr about each
/// discontinuity it read past.
fn load_alignment(
    path: &std::path::Path,
    name: Option<&str>,
    elevation: Option<f64>,
    strict: bool,
) -> anyhow::Result<tunnelscan::io::alignment::ImportedAlignment> {
    Ok(tunnelscan::pipeline::read_alignment(path, name, elevation, strict, &progress::Terminal::new(false))?)
}

/// The profile table of `--profile PROFILE.toml`, or the paper's
/// straight-wall arch when none is given.
fn load_profiles(path: Option<&std::path::Path>) -> anyhow::Result<tunnelscan::profile::ProfileTable> {
    Ok(tunnelscan::io::profile::read_profiles(path)?)
}

/// The station-selection flags of every command that cuts sections
/// (`#[command(flatten)]`): `--at S1,S2,..` and `--every M [--from A] [--to B]`,
/// resolved against the alignment by
/// [`tunnelscan::section::StationList::resolve`].
#[derive(Debug, clap::Args)]
pub struct StationArgs {
    /// Stations, comma-separated metres.
    #[arg(long, value_name = "S1,S2,..", allow_hyphen_values = true, required_unless_present = "every")]
    at: Option<String>,
    /// A station every this many metres (from --from to --to). Stations must
    /// lie within the alignment; --at and --every may be combined.
    #[arg(long, value_name = "M")]
    every: Option<f64>,
    /// First station with --every (default: the alignment's start).
    #[arg(long, value_name = "A", requires = "every", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last station with --every, included (default: the alignment's end).
    #[arg(long, value_name = "B", requires = "every", allow_hyphen_values = true)]
    to: Option<f64>,
}

impl StationArgs {
    /// The stations on `alignment`, those of `range` only when one is given.
    fn list(&self, alignment: &tunnelscan::alignment::Alignment, range: Option<&tunnelscan::scan::StationRange>) -> anyhow::Result<Vec<f64>> {
        use anyhow::Context;
        let at = match self.at.as_deref() {
            Some(text) => tunnelscan::section::StationList::parse_at(text).context("--at")?,
            None => Vec::new(),
        };
        let list = tunnelscan::section::StationList { at, every: self.every, from: self.from, to: self.to };
        let mut stations = list.resolve(alignment.start(), alignment.end()).context("the stations")?;
        if let Some(r) = range {
            stations.retain(|&s| r.contains(s));
        }
        Ok(stations)
    }
}

/// The station partition flag of every per-point command
/// (`#[command(flatten)]`; [`tunnelscan::scan::StationRange`]).
#[derive(Debug, clap::Args)]
pub struct RangeArgs {
    /// Only this station range of the job, FROM..TO metres (either end may be
    /// left out: `..500`, `500..1000`, `1000..`), so that a long scan can be
    /// processed in parts (on several machines) whose outputs merge to the
    /// one-run result. The range is half-open [FROM, TO), closed at the
    /// alignment's end; a point belongs to the range of its station, a point
    /// without one (flagged) to the range holding the alignment's start; a
    /// section or station row to the range of its station (its slab still
    /// takes every point of the scan). Not --from/--to, which place the
    /// --every grid: keep the same --every/--from/--to in every part.
    #[arg(long, value_name = "FROM..TO", allow_hyphen_values = true)]
    range: Option<String>,
}

impl RangeArgs {
    /// The range on `alignment`, if one is given.
    fn resolve(&self, alignment: &tunnelscan::alignment::Alignment) -> anyhow::Result<Option<tunnelscan::scan::StationRange>> {
        use anyhow::Context;
        let Some(text) = self.range.as_deref() else { return Ok(None) };
        let (from, to) = tunnelscan::scan::StationRange::parse(text).context("--range")?;
        Ok(Some(tunnelscan::scan::StationRange::new(from, to, alignment.start(), alignment.end()).context("--range")?))
    }
}

/// How a scan that is not LAS is read (`#[command(flatten)]`;
/// [`tunnelscan::io::formats::ReadOptions`]).
#[derive(Debug, clap::Args)]
pub struct ReadArgs {
    /// Of an E57 scan, only this setup (its Data3D index, from 0), pose applied.
    #[arg(long, value_name = "N", conflicts_with = "e57_local")]
    e57_setup: Option<usize>,
    /// Of an E57 scan, every setup in its own frame (poses not applied).
    #[arg(long)]
    e57_local: bool,
}

impl ReadArgs {
    /// The read options the flags give.
    fn options(&self) -> tunnelscan::io::formats::ReadOptions {
        use tunnelscan::io::formats::E57Setups;
        let e57 = match (self.e57_setup, self.e57_local) {
            (Some(n), _) => E57Setups::One(n),
            (None, true) => E57Setups::Local,
            (None, false) => E57Setups::All,
        };
        tunnelscan::io::formats::ReadOptions { e57 }
    }
}

/// Refuses outputs that collide with an input or with each other
/// ([`tunnelscan::io::output::check_outputs`]); inputs that are `None` (an
/// optional flag not given) are left out.
fn check_outputs(inputs: &[(&str, Option<&std::path::PathBuf>)], outputs: &[(&str, &std::path::Path)]) -> anyhow::Result<()> {
    let given: Vec<_> = inputs.iter().filter_map(|&(n, p)| p.map(|p| (n, p.as_path()))).collect();
    Ok(tunnelscan::io::output::check_outputs(&given, outputs)?)
}

/// [`check_outputs`] for the files `names` a command writes into `dir`
/// (`--out`); a directory that does not exist yet holds no input.
fn check_dir_outputs(inputs: &[(&str, Option<&std::path::PathBuf>)], dir: &std::path::Path, names: &[&str]) -> anyhow::Result<()> {
    if !dir.is_dir() {
        return Ok(());
    }
    let outputs: Vec<std::path::PathBuf> = names.iter().map(|n| dir.join(n)).collect();
    let named: Vec<(&str, &std::path::Path)> = outputs.iter().map(|p| ("--out", p.as_path())).collect();
    check_outputs(inputs, &named)
}

/// Prints one JSON value on stdout, followed by a newline ([`write_stdout`]).
fn print_json(value: &serde_json::Value) -> anyhow::Result<()> {
    write_stdout(|out| Ok(serde_json::to_writer(out, value)?))
}

/// Prints one line of text on stdout ([`write_stdout`]).
fn print_line(text: &str) -> anyhow::Result<()> {
    write_stdout(|out| Ok(out.write_all(text.as_bytes())?))
}

/// Writes to stdout with `write`, then a newline, and flushes. Every failure
/// is the command's error, exit 1 (a full disk behind `> file`,
/// `>/dev/full`), but a closed pipe ([`is_broken_pipe`]). (A stdout closed
/// before the start, `>&-`, is reopened on `/dev/null` by the Rust runtime,
/// as if the user had sent the output there.)
fn write_stdout(write: impl FnOnce(&mut dyn std::io::Write) -> anyhow::Result<()>) -> anyhow::Result<()> {
    use anyhow::Context;
    use std::io::Write;
    let what = "writing the result to stdout";
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    write(&mut out).context(what)?;
    writeln!(out).context(what)?;
    out.flush().context(what)
}
