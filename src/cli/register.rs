//! `tunnelscan register`: the scan→BIM transform from control pairs (paper
//! §3.1, eqs. 1–8, with the reflection fix), optionally robust and refined by
//! ICP against the model, optionally applied to a LAS/LAZ file. Prints one JSON
//! object on stdout; nothing is printed or written unless the whole command
//! succeeds.

use anyhow::Context;
use serde_json::json;
use std::path::PathBuf;
use tunnelscan::registration::{self, IcpOptions, OutlierRule, RegistrationOptions, RobustOptions};

/// Compute the rigid scan→BIM transform from control-point pairs (SVD).
///
/// The SCAN is the point cloud (the source); the BIM is the design model (the
/// target). Each row of the pairs CSV is one feature — a portal corner, a
/// vault target, a centreline mark — measured in both, in metres:
///
///     id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight]
///
/// The result is the transform x_bim = s·R·x_scan + t (s = 1 unless --scale)
/// that carries the scan onto the model, by weighted SVD (Kabsch/Umeyama) with
/// the reflection correction, so det R = +1 always. Residuals r = transformed
/// scan − BIM, per pair, with RMS, maximum and σ0 = sqrt(Σ|r|²/(3n−6))
/// (3n−7 with --scale). At least 3 pairs with unique ids and finite
/// coordinates are needed. Pairs on one line, or nearly so (all on the
/// centreline of a long tunnel), are refused: the rotation about that line
/// would be free; pairs close to a line make the roll about the tunnel axis
/// weak, and say so in "warnings": add pairs on the walls and vault, spread
/// along the tunnel. To go from BIM to scan, invert the matrix.
///
/// "matrix" holds 16 numbers, the 4×4 matrix in row-major order:
/// x' = m0·x + m1·y + m2·z + m3, y' = m4·x + …, z' = m8·x + …, last row 0 0 0 1.
/// It is exactly what PDAL's filters.transformation takes as its "matrix"
/// option ("pdal_matrix" is the same as a ready-to-paste string), and what
/// --apply uses:
///
///     pdal translate scan.las bim.las transformation \
///         --filters.transformation.matrix="<pdal_matrix>"
///
/// --robust rejects blunders (a wrong target, a swapped id) before fitting:
/// a pair whose residual in the consensus fit exceeds
/// max(--outlier-sigmas × robust σ, --outlier-floor) is left out and named in
/// "rejected" with the reason.
///
/// --icp then refines the pair-based transform by point-to-plane ICP of the
/// --scan points against the --model surface (OBJ or PLY, BIM frame). The model
/// may be the whole lining as `tunnelscan model` writes it (intrados, extrados,
/// unit end faces; faces shared by adjacent units are ignored): each scan point
/// is matched to the nearest surface within --icp-max-distance, which inside
/// the tunnel is the intrados. Motions the surface cannot fix (sliding along a
/// straight tunnel) are reported under "icp.unobservable" and keep their
/// pair-based value. With --icp, --apply uses the refined "icp.matrix".
///
/// Exit status: 0 on success, 1 on bad input or I/O failure, 2 on a usage error.
#[derive(Debug, clap::Args)]
pub struct RegisterArgs {
    /// Control pairs CSV: id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight]
    /// (metres; weight optional, relative, e.g. 1/σ²). Coordinates within
    /// ±1e8 m; without --scale the scan and BIM points must spread alike
    /// (within a factor 1.5, else they are in different units).
    #[arg(long, value_name = "PAIRS.csv")]
    pairs: PathBuf,
    #[command(flatten)]
    read: super::ReadArgs,
    /// Also estimate a uniform scale (Umeyama); off by default since scan and
    /// BIM are both in metres.
    #[arg(long)]
    scale: bool,
    /// Reject gross outliers by consensus before fitting.
    #[arg(long)]
    robust: bool,
    /// Smallest outlier threshold, metres (with --robust; also flags
    /// suspicious pairs in a plain fit).
    #[arg(long, value_name = "METRES", default_value_t = OutlierRule::default().min_threshold)]
    outlier_floor: f64,
    /// Outlier threshold in robust σ (per axis) of the consensus fit.
    #[arg(long, value_name = "K", default_value_t = OutlierRule::default().sigma_multiplier)]
    outlier_sigmas: f64,
    /// Refine by point-to-plane ICP of --scan against --model.
    #[arg(long, requires_all = ["model", "scan"])]
    icp: bool,
    /// BIM model mesh (OBJ or PLY, BIM coordinates) for --icp (at most 50
    /// million surface samples; PLY counts and indices must fit the file).
    #[arg(long, value_name = "M.ply|M.obj", requires = "icp")]
    model: Option<PathBuf>,
    /// Scan point cloud (LAS/LAZ, scan coordinates) for --icp.
    #[arg(long, value_name = "IN.las", requires = "icp")]
    scan: Option<PathBuf>,
    /// ICP: ignore scan points farther than this from the model, metres.
    #[arg(long, value_name = "METRES", default_value_t = IcpOptions::default().max_distance)]
    icp_max_distance: f64,
    /// ICP: iteration cap.
    #[arg(long, value_name = "N", default_value_t = IcpOptions::default().max_iterations)]
    icp_max_iterations: usize,
    /// ICP: use at most this many scan points (every k-th point is kept).
    #[arg(long, value_name = "N", default_value_t = registration::DEFAULT_SAMPLE_POINTS)]
    icp_max_points: usize,
    /// ICP: sample spacing of the model's search tree, metres.
    #[arg(long, value_name = "METRES", default_value_t = IcpOptions::default().sample_spacing)]
    icp_spacing: f64,
    /// Apply the transform to this LAS/LAZ file (every attribute is kept).
    #[arg(long, value_name = "IN.las", requires = "out")]
    apply: Option<PathBuf>,
    /// Output of --apply (LAZ if it ends in .laz); written only on success.
    #[arg(long, value_name = "OUT.las", requires = "apply")]
    out: Option<PathBuf>,
}

/// Runs `tunnelscan register`.
pub fn run(args: RegisterArgs) -> anyhow::Result<()> {
    let outputs: Vec<_> = args.out.iter().map(|p| ("--out", p.as_path())).collect();
    super::check_outputs(
        &[("--pairs", Some(&args.pairs)), ("--model", args.model.as_ref()), ("--scan", args.scan.as_ref()), ("--apply", args.apply.as_ref())],
        &outputs,
    )?;
    let pairs = tunnelscan::io::pairs::read_pairs(&args.pairs)?;
    if !args.scale {
        tunnelscan::io::pairs::check_units(&pairs, &args.pairs)?;
    }
    let options = RegistrationOptions {
        estimate_scale: args.scale,
        outlier: OutlierRule { sigma_multiplier: args.outlier_sigmas, min_threshold: args.outlier_floor },
        ..Default::default()
    };
    let reg = if args.robust {
        registration::register_robust(&pairs, &options, &RobustOptions::default())
    } else {
        registration::register(&pairs, &options)
    }
    .with_context(|| format!("registering the pairs of {}", args.pairs.display()))?;
    let mut out = reg.report_json();
    let mut applied = reg.transform;
    let mut source = "pairs";
    if let (true, Some(model), Some(scan)) = (args.icp, &args.model, &args.scan) {
        let mesh = tunnelscan::io::mesh::read_mesh(model)?;
        let points = tunnelscan::scan::sample(scan, args.icp_max_points, &args.read.options())?;
        let icp_options = IcpOptions {
            max_iterations: args.icp_max_iterations,
            max_distance: args.icp_max_distance,
            sample_spacing: args.icp_spacing,
            ..Default::default()
        };
        let icp = registration::refine_icp(&points, &mesh, &reg.transform, &icp_options)
            .with_context(|| format!("ICP of {} against {}", scan.display(), model.display()))?;
        out["icp"] = icp.report_json(points.len());
        applied = icp.transform;
        source = "icp";
    }
    if let (Some(input), Some(output)) = (&args.apply, &args.out) {
        let stages = tunnelscan::scan::Stages { transform: Some(&applied), read: args.read.options(), ..Default::default() };
        let summary = tunnelscan::scan::run(input, &stages, Some(output), &|_| ())
            .with_context(|| format!("applying the transform to {}", input.display()))?;
        let t = summary.output_transforms.context("the pass wrote no output")?;
        out["applied"] = json!({
            "input": input.display().to_string(),
            "output": output.display().to_string(),
            "transform": source,
            "points": summary.written,
            "scale": [t.x.scale, t.y.scale, t.z.scale],
            "offset": [t.x.offset, t.y.offset, t.z.offset],
        });
    }
    super::print_json(&out)
}

