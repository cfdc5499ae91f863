//! `tunnelscan simulate` end to end on a curved, graded tunnel: the points lie
//! on the (deformed) design intrados within the range noise once moved back
//! by the truth transform, the pairs match the BIM within the picking noise,
//! the same seed gives the same bytes, and bad input writes nothing.
//!
//! The expected geometry is computed here in closed form (the arch's outward
//! normal, the Tukey window), not with the simulator's own helpers.

mod support;

use serde_json::Value;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tunnelscan::alignment::{Alignment, Plane};
use tunnelscan::math::{Point2, Point3, Real, Vector3};
use tunnelscan::profile::{ArchParams, Profile};
use tunnelscan::simulate::Truth;

const H: Real = 1.56;
const A: Real = 4.0;
const SIGMA: Real = 0.002;

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

/// The demo's curved, graded centreline cut at station 320 (straight to 180,
/// then R = 800 m), as a piles CSV in `dir`.
fn piles(dir: &Path) -> PathBuf {
    piles_between(dir, 0.0, 320.0)
}

/// The demo's centreline between two of its pile stations.
fn piles_between(dir: &Path, from: Real, to: Real) -> PathBuf {
    let mut csv = String::from("station,x,y,z\n");
    for p in tunnelscan::demo::piles().iter().filter(|p| p.station >= from && p.station <= to) {
        csv.push_str(&format!("{},{},{},{}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    let path = dir.join("piles.csv");
    std::fs::write(&path, csv).unwrap();
    path
}

struct Run {
    scan: PathBuf,
    pairs: PathBuf,
    truth: PathBuf,
    summary: Value,
}

fn simulate(dir: &Path, piles: &Path, step_deg: &str, extra: &[&str]) -> Run {
    let (scan, pairs, truth) = (dir.join("scan.las"), dir.join("pairs.csv"), dir.join("truth.json"));
    let mut args = vec![
        "simulate",
        "--piles",
        piles.to_str().unwrap(),
        "--out",
        scan.to_str().unwrap(),
        "--pairs",
        pairs.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--step-deg",
        step_deg,
    ];
    args.extend_from_slice(extra);
    let out = tunnelscan(&args);
    assert!(out.status.success(), "simulate failed: {}", String::from_utf8_lossy(&out.stderr));
    let summary = serde_json::from_slice(&out.stdout).expect("JSON summary");
    Run { scan, pairs, truth, summary }
}

/// Outward unit normal of the paper's intrados nearest `(u, v)`, closed form.
fn arch_normal(u: Real, v: Real) -> Point2 {
    if v >= H {
        let r = u.hypot(v - H);
        Point2::new(u / r, (v - H) / r)
    } else if A - u.abs() < v {
        Point2::new(u.signum(), 0.0)
    } else {
        Point2::new(0.0, -1.0)
    }
}

/// The Tukey window of a range `[from, to]` with cosine tapers of `taper`.
fn window(s: Real, from: Real, to: Real, taper: Real) -> Real {
    if s < from || s > to {
        return 0.0;
    }
    let x = (s - from).min(to - s);
    if x >= taper { 1.0 } else { 0.5 * (1.0 - (PI * x / taper).cos()) }
}

struct Sample {
    station: Real,
    u: Real,
    v: Real,
    deviation: Real,
    cos_incidence: Real,
}

/// Every point moved back into the BIM frame and located.
fn samples(run: &Run, alignment: &Alignment) -> Vec<Sample> {
    let truth = Truth::read(&run.truth).unwrap();
    let t = truth.transform().unwrap();
    let profile = Profile::Arch(ArchParams::PAPER);
    let mut reader = tunnelscan::io::las::LasReader::open(&run.scan).unwrap();
    let mut chunk = Vec::new();
    let mut out = Vec::new();
    let mut hint = None;
    while reader.read_chunk(65_536, &mut chunk).unwrap() > 0 {
        for p in &chunk {
            let bim = t.apply(&Point3::new(p.x, p.y, p.z));
            let loc = alignment.locate_from(&bim, Plane::Normal, hint, &Default::default()).unwrap();
            hint = Some(loc.station);
            let (u, v) = (loc.lateral, loc.vertical);
            let f = alignment.frame(loc.station, Plane::Normal).unwrap();
            let n = arch_normal(u, v);
            let normal: Vector3 = f.lateral * n.x + f.up * n.y;
            let setup = Point3::from(truth.setups[usize::from(p.point_source_id)].bim);
            let beam = (bim - setup).normalize();
            out.push(Sample {
                station: loc.station,
                u,
                v,
                deviation: profile.deviation(&Point2::new(u, v)),
                cos_incidence: beam.dot(&normal).abs(),
            });
        }
    }
    out
}

fn mean_std(xs: impl Iterator<Item = Real>) -> (Real, Real, usize) {
    let v: Vec<Real> = xs.collect();
    let n = v.len() as Real;
    let mean = v.iter().sum::<Real>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1.0);
    (mean, var.sqrt(), v.len())
}

#[test]
fn simulated_points_lie_on_the_deformed_intrados_within_the_range_noise() {
    let d = tempfile::tempdir().unwrap();
    // The curve from station 160 to 320 (setups at 170, 190, …, 310).
    let p = piles_between(d.path(), 160.0, 320.0);
    let run = simulate(d.path(), &p, "2", &["--deform", "crown:240:280:-0.015:10", "--seed", "3"]);
    let alignment = tunnelscan::io::piles::read_alignment(&p).unwrap();
    let all = samples(&run, &alignment);
    assert_eq!(all.len() as u64, run.summary["points"].as_u64().unwrap());
    assert!(all.len() > 80_000, "{} points", all.len());

    // Undeformed stretch: deviation mean ≈ 0; along the beam, deviation / cos α ≈ N(0, σ).
    let outside = |s: &Sample| s.station < 235.0 || s.station > 285.0;
    let (mean, std, n) = mean_std(all.iter().filter(|s| outside(s)).map(|s| s.deviation));
    assert!(mean.abs() < 1e-4, "mean deviation {mean} over {n} points");
    assert!(std < SIGMA, "deviation std {std} must be below σ (beam noise projected on the normal)");
    let (mean_r, std_r, n_r) =
        mean_std(all.iter().filter(|s| outside(s) && s.cos_incidence > 0.3).map(|s| s.deviation / s.cos_incidence));
    assert!(mean_r.abs() < 0.05 * SIGMA, "mean beam error {mean_r} over {n_r}");
    assert!((std_r / SIGMA - 1.0).abs() < 0.03, "beam error std {std_r} over {n_r} (σ = {SIGMA})");

    // Crown of the plateau 250–270: deviation ≈ −15 mm.
    let (crown, _, nc) =
        mean_std(all.iter().filter(|s| (250.0..=270.0).contains(&s.station) && s.u.abs() < 0.5 && s.v > H).map(|s| s.deviation));
    assert!(nc > 200, "{nc} crown points");
    assert!((crown + 0.015).abs() < 5e-4, "crown deviation {crown}");

    // The whole deformed range follows amplitude · window(s) · max(n_v, 0)².
    let (resid, std_d, nd) = mean_std(all.iter().filter(|s| (240.0..=280.0).contains(&s.station)).map(|s| {
        let n = arch_normal(s.u, s.v);
        s.deviation - (-0.015 * window(s.station, 240.0, 280.0, 10.0) * n.y.max(0.0).powi(2))
    }));
    assert!(resid.abs() < 2e-4, "residual {resid} over {nd} points");
    assert!(std_d < SIGMA, "residual std {std_d}");

    // The floor never moves under a crown settlement.
    let (floor, _, nf) = mean_std(all.iter().filter(|s| (250.0..=270.0).contains(&s.station) && s.v < 0.5 && s.u.abs() < 3.0).map(|s| s.deviation));
    assert!(nf > 100 && floor.abs() < 2e-4, "floor {floor} over {nf}");
}

#[test]
fn pairs_match_the_bim_within_the_picking_noise_and_register_back_to_the_truth() {
    let d = tempfile::tempdir().unwrap();
    let p = piles(d.path());
    let run = simulate(d.path(), &p, "5", &["--seed", "11", "--pick-noise", "0.001"]);
    let truth = Truth::read(&run.truth).unwrap();
    let t = truth.transform().unwrap();
    let inverse = tunnelscan::registration::Transform::from_pdal_matrix(&truth.bim_to_scan).unwrap();
    let pairs = tunnelscan::io::pairs::read_pairs(&run.pairs).unwrap();
    assert_eq!(pairs.len(), 9);
    let alignment = tunnelscan::io::piles::read_alignment(&p).unwrap();
    let profile = Profile::Arch(ArchParams::PAPER);
    let mut sq = 0.0;
    for pair in &pairs {
        let err = t.apply(&pair.scan) - pair.bim;
        assert!(err.norm() < 0.006, "{}: {err:?}", pair.id);
        sq += err.norm_squared();
        assert!((inverse.apply(&pair.bim) - t.inverse().apply(&pair.bim)).norm() < 1e-6);
        let loc = alignment.locate(&pair.bim, Plane::Normal).unwrap();
        assert!(profile.deviation(&Point2::new(loc.lateral, loc.vertical)).abs() < 1e-6, "{} off the intrados", pair.id);
        assert_eq!(pair.weight, 1.0);
    }
    // 27 Gaussian components of σ = 1 mm: the RMS per component is within 0.5–1.5 mm.
    let rms = (sq / 27.0).sqrt();
    assert!((0.0005..0.0015).contains(&rms), "pick RMS {rms}");
    // Registration recovers the truth: the rotation to within a few times
    // σ_pick / lateral spread (1 mm over ~4 m → 1e-4 rad about the axis), and
    // every scanner position (on the axis, where that roll does not act) to
    // within a few millimetres.
    let reg = tunnelscan::registration::register(&pairs, &Default::default()).unwrap();
    let relative = tunnelscan::registration::Transform { rotation: reg.transform.rotation * t.rotation.transpose(), ..t };
    assert!(relative.rotation_angle() < 5e-4, "rotation error {}", relative.rotation_angle());
    for s in &truth.setups {
        let err = (reg.transform.apply(&Point3::from(s.scan)) - Point3::from(s.bim)).norm();
        assert!(err < 0.005, "setup {} off by {err}", s.index);
    }
    assert!(truth.setups.len() == 16 && truth.seed == 11 && truth.deformations.is_empty());
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_does_not() {
    let d = tempfile::tempdir().unwrap();
    let p = piles(d.path());
    let dirs: Vec<PathBuf> = ["a", "b", "c"].iter().map(|n| d.path().join(n)).collect();
    let runs: Vec<Run> = dirs
        .iter()
        .zip(["5", "5", "6"])
        .map(|(dir, seed)| {
            std::fs::create_dir(dir).unwrap();
            simulate(dir, &p, "4", &["--seed", seed, "--deform", "wall:100:140:-0.005"])
        })
        .collect();
    let bytes = |p: &Path| std::fs::read(p).unwrap();
    for f in [|r: &Run| r.scan.clone(), |r: &Run| r.pairs.clone(), |r: &Run| r.truth.clone()] {
        assert_eq!(bytes(&f(&runs[0])), bytes(&f(&runs[1])));
        assert_ne!(bytes(&f(&runs[0])), bytes(&f(&runs[2])));
    }
}

#[test]
fn scan_attributes_read_back_with_laspy() {
    let d = tempfile::tempdir().unwrap();
    let p = piles(d.path());
    let run = simulate(d.path(), &p, "4", &["--transform", "identity"]);
    let script = "import sys, laspy, numpy as np\n\
f = laspy.read(sys.argv[1])\n\
print(len(f.points), int(f.header.point_format.id), int(f.point_source_id.max()), float(np.min(f.gps_time)), float(np.max(f.gps_time)), int(f.intensity.min()), int(f.intensity.max()), float(f.header.scales[0]))\n";
    if !support::python("laspy, numpy") {
        return;
    }
    let out = Command::new("python3").args(["-c", script, run.scan.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "laspy: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let f: Vec<Real> = text.split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert_eq!(f[0] as u64, run.summary["points"].as_u64().unwrap());
    assert_eq!(f[1], 1.0, "point format 1 (GPS time)");
    assert_eq!(f[2], 15.0, "point source id = setup index, 16 setups");
    // GPS time: 36 000 s + 600 s per setup + 10 µs per ray.
    assert!(f[3] >= 36_000.0 && f[4] < 36_000.0 + 600.0 * 16.0);
    assert!(f[5] > 0.0 && f[6] < 65_535.0 && f[6] > f[5]);
    assert_eq!(f[7], 1e-4);
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn bad_input_exits_1_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let p = piles(d.path());
    let (scan, pairs, truth) = (d.path().join("s.las"), d.path().join("p.csv"), d.path().join("t.json"));
    let base = |extra: &[&str]| {
        let mut a = vec![
            "simulate".to_string(),
            "--piles".into(),
            p.to_str().unwrap().into(),
            "--out".into(),
            scan.to_str().unwrap().into(),
            "--pairs".into(),
            pairs.to_str().unwrap().into(),
            "--truth".into(),
            truth.to_str().unwrap().into(),
            "--step-deg".into(),
            "5".into(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (base(&["--deform", "crown:280:240:-0.015"]), "FROM must be less than TO"),
        (base(&["--deform", "dent:240:280:-0.015"]), "unknown kind"),
        (base(&["--deform", "crown:240:280:-15"]), "amplitude"),
        (base(&["--noise", "-0.001"]), "noise"),
        (base(&["--pick-noise", "nan"]), "pick_noise"),
        (base(&["--step-h-deg", "0"]), "step_h_deg"),
        (base(&["--setup-every", "-5"]), "setup_every"),
        (base(&["--unit-length", "0"]), "unit_length"),
    ];
    for (args, needle) in &cases {
        let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.starts_with("tunnelscan:") && err.contains(needle), "{args:?}: {err}");
        assert_eq!(listing(d.path()), vec!["piles.csv"], "{args:?} left files");
    }
    // Outputs into a missing directory, or two outputs on one file.
    let missing = d.path().join("no/such/dir/p.csv");
    let mut a = base(&[]);
    a[6] = missing.to_str().unwrap().into();
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(&a).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
    let mut a = base(&[]);
    a[8] = scan.to_str().unwrap().into();
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(&a).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(listing(d.path()), vec!["piles.csv"]);
    // Missing piles file.
    let mut a = base(&[]);
    a[2] = d.path().join("nope.csv").to_str().unwrap().into();
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(&a).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.csv"));
    assert_eq!(listing(d.path()), vec!["piles.csv"]);
}

#[test]
fn help_documents_the_deformation_syntax() {
    let out = tunnelscan(&["simulate", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["KIND:FROM:TO:AMPLITUDE[:TAPER]", "crown", "wall", "bulge@CENTRE", "--seed", "--pick-noise"] {
        assert!(text.contains(needle), "--help lacks {needle}");
    }
}
