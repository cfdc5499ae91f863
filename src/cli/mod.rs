//! Command-line front end: argument parsing, file loading and JSON output.
//! No geometry lives here; every subcommand calls the library.
//!
//! Conventions: machine-readable results are JSON on stdout, messages go to
//! stderr prefixed `tunnelscan:`, and the exit code is 0 on success, 1 when the
//! command failed (bad input, I/O), 2 for a usage error (from clap).

mod geometry;
mod register;
mod run;
mod section;
mod simulate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Scan-vs-BIM monitoring of tunnels: centreline, BIM sweep, registration,
/// cross-sections.
///
/// Stations (chainage) are metres along the centreline, as given by the piles
/// file (`station,x,y,z`). Section coordinates are `u` (lateral, positive to the
/// left looking towards increasing station) and `v` (up), metres from the road
/// centreline. Deviations are positive outside the design intrados (overbreak,
/// outward displacement) and negative inside (underbreak, convergence).
#[derive(Debug, Parser)]
#[command(name = "tunnelscan", version, about, long_about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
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

/// The profile table of `--profile PROFILE.toml`, or the paper's
/// straight-wall arch when none is given.
fn load_profiles(path: Option<&std::path::Path>) -> anyhow::Result<tunnelscan::profile::ProfileTable> {
    use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
    Ok(match path {
        Some(p) => tunnelscan::io::profile::read_profile(p)?,
        None => ProfileTable::constant(Profile::Arch(ArchParams::PAPER)),
    })
}

/// Prints one JSON value on stdout, followed by a newline.
fn print_json(value: &serde_json::Value) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    serde_json::to_writer(&mut out, value)?;
    writeln!(out)?;
    Ok(())
}
