//! `tunnelscan rings`: the per-ring fit of a shield tunnel (offsets,
//! diameters, ovality) and the joint steps, from a scan or a wriggle survey
//! ([`tunnelscan::rings::workflow`]), its tables written as `run` and
//! `compare` write them ([`tunnelscan::pipeline::monitoring`]).

use anyhow::Context;
use std::path::PathBuf;
use tunnelscan::alignment::Plane;
use tunnelscan::io;
use tunnelscan::pipeline::monitoring::{write_ring_tables, RING_FILES};
use tunnelscan::rings::{self, DesignCircle, FitOptions, JointOptions, RingSettings, Selection};
use tunnelscan::scan::{self, Stages};
use tunnelscan::section::Deviator;

/// Fit each segment ring of a shield tunnel and measure the joint steps.
///
/// The profile must be a circle (`kind = "circle"`: intrados radius R,
/// centre_height, optional invert = height v of a flat track bed). Rings come
/// from a regular layout (--ring-width, --first-station of the first ring's
/// start face, --first-ring number) or a ring build log (--rings,
/// `ring,station[,key_deg]`: start-face stations, strictly increasing; the
/// last ring is --ring-width long if given, else as long as the one before
/// it). Ring i occupies stations [start_i, start_i+1) and is reported at its
/// mid station.
///
/// From a scan (--scan), in one pass: each point located on the alignment
/// (station, u, v) and kept in its ring when within --band of the design
/// circle and above the track bed (v ≥ invert + --bed-margin). Each ring's fit
/// leaves out --face-margin at its faces and --joint-margin (arc length) at
/// its segment joints (--joints-deg, crown-based angles, rotated by each
/// ring's key_deg). The fit is a robust ellipse (RANSAC over the
/// Halíř–Flusser direct fit, then Levenberg–Marquardt on radial residuals);
/// with fewer than --ellipse-min-points points or less than
/// --ellipse-min-coverage degrees of the ring covered, a circle (fit =
/// "circle" and a reason); with fewer than 3 points not on one line, nulls and
/// the reason.
///
/// From a wriggle survey (--ring-points, `ring,x,y,z`, extra columns
/// ignored; 5–12 total-station points per ring): rings are the file's, each
/// at its points' mean station; with the default 20 points for an ellipse,
/// a circle is fitted. No joint steps.
///
/// Units and signs: metres and degrees. offset_u, offset_v = fitted centre
/// minus design centre (u positive left looking up-station, v up);
/// diameter_h, diameter_v = chords through the fitted centre along u and v;
/// major, minor = full axes; major_axis_deg from the horizontal, positive when
/// the +u end is higher, in (−90, 90]; ovality = (major − minor) / (2R); rms =
/// radial residual; coverage_deg = 360° minus the largest empty gap around the
/// design centre. Angles around the profile are crown-based, positive to +u
/// (+90 = left springline). A joint step is the median radial distance (from
/// the design centre) on the later side minus the earlier: at a ring joint,
/// ring i+1 minus ring i per --sector (positive = the later ring stands
/// outward); at a segment joint, the segment at the larger angle minus the
/// other.
///
/// Prints JSON {"rings": [...], "joints": [...], "counts": {...}} and writes
/// DIR/rings.csv (one row per ring, the same columns) and DIR/joints.csv (one
/// row per sector of each joint).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan rings --alignment axis.xml --profile circle.toml --ring-width 1.2 --first-station 100 --joints-deg 0,60,120,180,240,300 --scan scan.laz --out rings/\n  tunnelscan rings --alignment axis.xml --profile circle.toml --rings build_log.csv --scan scan.laz --out rings/\n  tunnelscan rings --alignment axis.xml --profile circle.toml --ring-points wriggle.csv --out rings/")]
pub struct RingsArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML with `kind = "circle"`.
    #[arg(long, value_name = "P.toml")]
    profile: PathBuf,
    #[command(flatten)]
    read: super::ReadArgs,
    #[command(flatten)]
    layout: super::ring_layout::RingLayoutArgs,
    /// The scan (LAS, LAZ, COPC), registered to the alignment's frame.
    #[arg(long, value_name = "S.las", required_unless_present = "ring_points", conflicts_with = "ring_points")]
    scan: Option<PathBuf>,
    /// Wriggle-survey points CSV `ring,x,y,z` instead of a scan.
    #[arg(long, value_name = "FILE.csv")]
    ring_points: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Section plane: `normal` (to the tangent) or `vertical`.
    #[arg(long, default_value = "normal", value_parser = ["normal", "vertical"])]
    plane: String,
    /// Keep points within this radial distance of the design circle, metres.
    #[arg(long, value_name = "M", default_value_t = Selection::default().band)]
    band: f64,
    /// Leave out points below invert + this, metres.
    #[arg(long, value_name = "M", default_value_t = Selection::default().bed_margin)]
    bed_margin: f64,
    /// Leave out of each ring's fit this much at its faces, metres.
    #[arg(long, value_name = "M", default_value_t = Selection::default().face_margin)]
    face_margin: f64,
    /// Leave out of each ring's fit this arc length either side of its segment joints, metres.
    #[arg(long, value_name = "M", default_value_t = Selection::default().joint_margin)]
    joint_margin: f64,
    /// Window beside a joint for its steps, metres (station at ring joints, arc length at segment joints).
    #[arg(long, value_name = "M", default_value_t = JointOptions::default().window)]
    joint_window: f64,
    /// Left out either side of a joint for its steps (the gap), metres.
    #[arg(long, value_name = "M", default_value_t = JointOptions::default().gap)]
    joint_gap: f64,
    /// Angular sectors of the ring-joint steps, degrees.
    #[arg(long, value_name = "DEG", default_value_t = JointOptions::default().sector_deg)]
    sector: f64,
    /// Fewest points on each side of a joint sector for a step.
    #[arg(long, value_name = "N", default_value_t = JointOptions::default().min_points)]
    joint_min_points: usize,
    /// Largest |radial residual| of a point the fit keeps, metres.
    #[arg(long, value_name = "M", default_value_t = FitOptions::default().inlier_distance)]
    inlier_distance: f64,
    /// Fewest points for an ellipse (else a circle).
    #[arg(long, value_name = "N", default_value_t = FitOptions::default().min_ellipse_points)]
    ellipse_min_points: usize,
    /// Least angular coverage for an ellipse, degrees (else a circle).
    #[arg(long, value_name = "DEG", default_value_t = FitOptions::default().min_ellipse_coverage_deg)]
    ellipse_min_coverage: f64,
    /// Seed of the robust fit's sampling (the same seed gives the same fit).
    #[arg(long, value_name = "N", default_value_t = FitOptions::default().seed)]
    seed: u64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

impl RingsArgs {
    /// The settings the flags give (the tolerances are not used here).
    fn settings(&self) -> RingSettings {
        RingSettings {
            selection: Selection { band: self.band, bed_margin: self.bed_margin, face_margin: self.face_margin, joint_margin: self.joint_margin },
            fit: FitOptions {
                inlier_distance: self.inlier_distance,
                min_ellipse_points: self.ellipse_min_points,
                min_ellipse_coverage_deg: self.ellipse_min_coverage,
                seed: self.seed,
                ..FitOptions::default()
            },
            joints: JointOptions { sector_deg: self.sector, window: self.joint_window, gap: self.joint_gap, min_points: self.joint_min_points },
            ..RingSettings::default()
        }
    }
}

pub fn run(a: RingsArgs) -> anyhow::Result<()> {
    let inputs = [
        ("--alignment", Some(&a.centreline.alignment)),
        ("--profile", Some(&a.profile)),
        ("--rings", a.layout.rings.as_ref()),
        ("--scan", a.scan.as_ref()),
        ("--ring-points", a.ring_points.as_ref()),
    ];
    super::check_dir_outputs(&inputs, &a.out, &RING_FILES)?;
    let alignment = a.centreline.alignment()?;
    let plane: Plane = a.plane.parse()?;
    let profiles = io::profile::read_profile(&a.profile)?;
    let design = DesignCircle::of_profiles(&profiles).with_context(|| format!("the profile {}", a.profile.display()))?;
    let settings = a.settings();
    settings.fit.validate()?;
    let result = match (&a.scan, &a.ring_points) {
        (_, Some(path)) => rings::measure_survey(&alignment, plane, &io::rings::read_ring_points(path)?, &design, &settings.fit)?,
        (Some(scan_path), None) => {
            let collector = settings.collector(a.layout.layout(&alignment)?, design)?;
            let deviator = Deviator::new(&alignment, &profiles, plane).with_max_distance(design.reach())?;
            let bar = super::progress::progress_bar(scan_path, a.quiet)?;
            let stages = Stages { deviation: Some(&deviator), rings: Some(&collector), read: a.read.options(), ..Stages::default() };
            let pass = scan::run(scan_path, &stages, None, &|n| bar.set_position(n)).with_context(|| format!("the pass over {}", scan_path.display()))?;
            bar.finish_and_clear();
            let buffers = pass.rings.context("the pass collected no rings")?;
            let result = rings::measure(&collector, &buffers, &settings)?;
            tunnelscan::pipeline::warn_outside_layout(&collector, &result, &super::progress::Terminal::new(a.quiet));
            result
        }
        (None, None) => anyhow::bail!("give --scan S.las or --ring-points FILE.csv"),
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    write_ring_tables(&a.out, &result)?;
    super::print_json(&serde_json::to_value(&result)?)
}
