//! `tunnelscan register` end to end: the documented JSON against transforms
//! built here, refusals with exit 1, a named problem on stderr and no output
//! file, `--apply` and `--icp` through real files.

mod registration_common;
mod support;

use nalgebra::{Rotation3, Unit};
use support::{shared_data, write_las};
use registration_common::{arc_frames, arch_contour, sample_surface, sweep, Rng};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tunnelscan::io::las::LasReader;
use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::registration::Transform;

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

fn json(out: &Output) -> Value {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn numbers(v: &Value) -> Vec<Real> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn truth() -> Transform {
    let rotation = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.02, 0.05, 1.0)), -2.9).matrix();
    Transform { rotation, translation: Vector3::new(512_100.0, 4_113_050.0, 311.0), scale: 1.0 }
}

/// Nine scan-frame points spread over walls and vault of a 515 m tunnel.
fn scan_points() -> Vec<Point3> {
    (0..9)
        .map(|i| {
            let s = 515.0 * i as Real / 8.0;
            let (u, v) = [(-4.0, 1.0), (0.0, 5.5), (4.0, 1.0)][i % 3];
            Point3::new(s, u, v)
        })
        .collect()
}

fn pairs_csv(rows: &[(String, Point3, Point3)]) -> String {
    let mut text = String::from("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n");
    for (id, a, b) in rows {
        writeln!(text, "{id},{:?},{:?},{:?},{:?},{:?},{:?}", a.x, a.y, a.z, b.x, b.y, b.z).unwrap();
    }
    text
}

fn exact_rows(t: &Transform) -> Vec<(String, Point3, Point3)> {
    scan_points().iter().enumerate().map(|(i, p)| (format!("P{i}"), *p, t.apply(p))).collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn apply_matrix(m: &[Real], p: &Point3) -> Point3 {
    Point3::new(
        m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3],
        m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
        m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11],
    )
}

#[test]
fn register_prints_the_documented_json_and_a_pdal_matrix_carrying_scan_onto_bim() {
    let d = tempfile::tempdir().unwrap();
    let rows = exact_rows(&truth());
    let pairs = write(d.path(), "pairs.csv", &pairs_csv(&rows));
    let v = json(&tunnelscan(&["register", "--pairs", s(&pairs)]));
    let m = numbers(&v["matrix"]);
    assert_eq!(m.len(), 16);
    assert_eq!(&m[12..], &[0.0, 0.0, 0.0, 1.0]);
    for (_, scan, bim) in &rows {
        assert!((apply_matrix(&m, scan) - bim).norm() < 1e-6);
    }
    let want = truth();
    let rot = v["rotation"].as_array().unwrap();
    for r in 0..3 {
        let row = numbers(&rot[r]);
        for c in 0..3 {
            assert!((row[c] - want.rotation[(r, c)]).abs() < 1e-9);
            assert_eq!(row[c], m[4 * r + c]);
        }
    }
    let t = numbers(&v["translation"]);
    assert!((Vector3::new(t[0], t[1], t[2]) - want.translation).norm() < 1e-6);
    assert_eq!(v["scale"].as_f64(), Some(1.0));
    assert!((v["det"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    for key in ["rms", "max_residual", "sigma0"] {
        assert!(v[key].as_f64().unwrap() < 1e-6, "{key} = {}", v[key]);
    }
    let res = v["residuals"].as_array().unwrap();
    assert_eq!(res.len(), 9);
    for (r, (id, _, _)) in res.iter().zip(&rows) {
        assert_eq!(r["id"].as_str(), Some(id.as_str()));
        assert_eq!(numbers(&r["residual"]).len(), 3);
        assert!(r["norm"].as_f64().unwrap() < 1e-6);
    }
    assert_eq!(v["rejected"], Value::Array(vec![]));
    assert_eq!(numbers(&v["singular_values"]).len(), 3);
    assert_eq!(v["warnings"], Value::Array(vec![]));
    assert!(v.get("icp").is_none());
    // The ready-to-paste string holds the same 16 numbers (serde_json's
    // default float parser may be 1 ulp off; Rust's `parse` is exact).
    let text: Vec<Real> = v["pdal_matrix"].as_str().unwrap().split(' ').map(|x| x.parse().unwrap()).collect();
    assert_eq!(text.len(), 16);
    for (a, b) in text.iter().zip(&m) {
        assert!((a - b).abs() <= 2.0 * Real::EPSILON * a.abs(), "{a} vs {b}");
    }
}

#[test]
fn robust_flag_rejects_and_names_the_pair_moved_half_a_metre() {
    let d = tempfile::tempdir().unwrap();
    let mut rng = Rng::new(4);
    let mut rows = exact_rows(&truth());
    for r in &mut rows {
        r.2 += rng.normal3(0.002);
    }
    rows[6].2.y += 0.5;
    let pairs = write(d.path(), "pairs.csv", &pairs_csv(&rows));
    let v = json(&tunnelscan(&["register", "--pairs", s(&pairs), "--robust"]));
    assert_eq!(v["rejected"], serde_json::json!(["P6"]));
    let why = &v["rejected_reasons"][0];
    assert_eq!(why["id"], "P6");
    assert!(why["reason"].as_str().unwrap().contains("threshold"));
    assert!(v["sigma0"].as_f64().unwrap() < 0.006);
    assert_eq!(v["residuals"][6]["inlier"], false);
    let plain = json(&tunnelscan(&["register", "--pairs", s(&pairs)]));
    assert_eq!(plain["rejected"], Value::Array(vec![]));
    assert!(plain["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains("'P6'")));
}

#[test]
fn bad_pairs_fail_with_a_named_problem_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let header = "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n";
    let collinear: String = (0..6).map(|i| format!("L{i},{},0,0,{},5,1\n", 10 * i, 10 * i)).collect();
    let cases = [
        ("collinear", format!("{header}{collinear}"), "collinear"),
        ("two", format!("{header}A,0,0,0,1,1,1\nB,5,0,0,6,1,1\n"), "at least 3"),
        ("duplicate", format!("{header}A,0,0,0,1,1,1\nB,5,0,0,6,1,1\nB,0,5,0,1,6,1\n"), "duplicate pair id 'B'"),
        ("nan", format!("{header}A,0,0,0,1,1,1\nB,5,0,0,6,1,1\nC,0,5,NaN,1,6,1\n"), "line 4"),
        ("column", "id,scan_x,scan_y,bim_x,bim_y,bim_z\nA,0,0,1,1,1\n".to_string(), "missing column 'scan_z'"),
    ];
    let input = shared_data("pdal/las_simple.las").unwrap_or_else(|| d.path().join("absent.las"));
    for (name, text, expect) in cases {
        let pairs = write(d.path(), &format!("{name}.csv"), &text);
        let out = d.path().join(format!("{name}-out.las"));
        let o = tunnelscan(&["register", "--pairs", s(&pairs), "--apply", s(&input), "--out", s(&out)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.starts_with("tunnelscan: "), "{name}: {err}");
        assert!(err.contains(expect), "{name}: expected '{expect}' in: {err}");
        assert!(err.contains(&format!("{name}.csv")), "{name}: the file is named: {err}");
        assert!(o.stdout.is_empty(), "{name}: nothing on stdout");
        assert!(!out.exists(), "{name}: no output file");
    }
    let names: Vec<String> = std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert!(names.iter().all(|n| n.ends_with(".csv")), "only the inputs remain: {names:?}");
    let nan = String::from_utf8_lossy(&tunnelscan(&["register", "--pairs", s(&d.path().join("nan.csv"))]).stderr).into_owned();
    assert!(nan.contains("scan_z = 'NaN'") && nan.contains("finite"), "{nan}");
}

#[test]
fn usage_errors_exit_2() {
    let o = tunnelscan(&["register", "--pairs", "p.csv", "--icp"]);
    assert_eq!(o.status.code(), Some(2));
    let o = tunnelscan(&["register", "--pairs", "p.csv", "--apply", "in.las"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn help_teaches_pairs_direction_and_matrix_layout() {
    let o = tunnelscan(&["register", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight]",
        "x_bim = s·R·x_scan + t",
        "source",
        "target",
        "row-major",
        "filters.transformation",
        "det R = +1",
        "invert",
    ] {
        assert!(help.contains(needle), "--help lacks '{needle}'");
    }
}

#[test]
fn apply_writes_the_transformed_cloud_with_its_attributes() {
    let Some(input) = shared_data("pdal/las_simple.las") else { return };
    let d = tempfile::tempdir().unwrap();
    // Pairs that move the georeferenced cloud by a turn about its own centre.
    let c = {
        let r = LasReader::open(&input).unwrap();
        let b = r.header().bounds();
        Point3::new(0.5 * (b.min.x + b.max.x), 0.5 * (b.min.y + b.max.y), 0.5 * (b.min.z + b.max.z))
    };
    let r = *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3).matrix();
    let t = Transform { rotation: r, translation: c.coords - r * c.coords + Vector3::new(2.0, -3.0, 0.5), scale: 1.0 };
    let rows: Vec<_> = scan_points().iter().enumerate().map(|(i, p)| (format!("P{i}"), c + p.coords, t.apply(&(c + p.coords)))).collect();
    let pairs = write(d.path(), "pairs.csv", &pairs_csv(&rows));
    let out = d.path().join("bim.laz");
    let v = json(&tunnelscan(&["register", "--pairs", s(&pairs), "--apply", s(&input), "--out", s(&out)]));
    assert_eq!(v["applied"]["points"], 1065);
    assert_eq!(v["applied"]["transform"], "pairs");
    let m = numbers(&v["matrix"]);
    let (mut a, mut b) = (LasReader::open(&input).unwrap(), LasReader::open(&out).unwrap());
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    a.read_chunk(usize::MAX, &mut pa).unwrap();
    b.read_chunk(usize::MAX, &mut pb).unwrap();
    assert_eq!(pa.len(), pb.len());
    for (p, q) in pa.iter().zip(&pb) {
        let want = apply_matrix(&m, &Point3::new(p.x, p.y, p.z));
        assert!((Point3::new(q.x, q.y, q.z) - want).abs().max() <= 0.5e-4 + 1e-9);
        let (mut p2, mut q2) = (p.clone(), q.clone());
        (p2.x, p2.y, p2.z, q2.x, q2.y, q2.z) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert_eq!(p2, q2);
    }
}

#[test]
fn icp_refines_the_pair_based_transform_and_apply_uses_it() {
    let d = tempfile::tempdir().unwrap();
    let frames = arc_frames(Point3::new(1000.0, 2000.0, 300.0), 250.0, 60.0, 2.0);
    let mesh = sweep(&arch_contour(4.0, 1.56, 24), &frames, true);
    let model = d.path().join("model.ply");
    tunnelscan::io::mesh::write_mesh(&model, &mesh).unwrap();
    let truth = Transform {
        rotation: *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.7).matrix(),
        translation: Vector3::new(1010.0, 2005.0, 301.0),
        scale: 1.0,
    };
    let mut rng = Rng::new(8);
    let scan: Vec<Point3> = sample_surface(&mesh, 6000, &mut rng).iter().map(|q| truth.inverse().apply(q)).collect();
    let scan_las = d.path().join("scan.las");
    write_las(&scan_las, &scan);
    // Pairs that are off by 4 cm and 0.1° (about the tunnel's middle).
    let mid = frames[frames.len() / 2].origin;
    let r = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 1.0, 1.0)), 0.1f64.to_radians()).matrix();
    let off = Transform { rotation: r, translation: mid.coords - r * mid.coords + Vector3::new(0.04, 0.0, 0.0), scale: 1.0 };
    let start = truth.then(&off);
    let rows: Vec<_> = [(0, -4.0, 1.0), (10, 0.0, 5.56), (20, 4.0, 1.0), (30, -4.0, 4.0)]
        .iter()
        .map(|&(k, u, v)| {
            let b = frames[k].origin + frames[k].u * u + frames[k].v * v;
            let a = truth.inverse().apply(&b);
            (format!("F{k}"), a, start.apply(&a))
        })
        .collect();
    let pairs = write(d.path(), "pairs.csv", &pairs_csv(&rows));
    let out = d.path().join("scan-bim.las");
    let v = json(&tunnelscan(&[
        "register", "--pairs", s(&pairs), "--icp", "--model", s(&model), "--scan", s(&scan_las),
        "--apply", s(&scan_las), "--out", s(&out),
    ]));
    let icp = &v["icp"];
    assert!(icp["iterations"].as_u64().unwrap() >= 1);
    assert!(icp["rms"].as_f64().unwrap() < 1e-4, "icp rms {}", icp["rms"]);
    assert!(icp["initial_rms"].as_f64().unwrap() > 0.005);
    assert_eq!(icp["unobservable"], Value::Array(vec![]));
    let m = numbers(&icp["matrix"]);
    for p in scan.iter().step_by(50) {
        assert!((apply_matrix(&m, p) - truth.apply(p)).norm() < 1e-3);
    }
    assert_eq!(v["applied"]["transform"], "icp");
    let mut reader = LasReader::open(&out).unwrap();
    let mut pts = Vec::new();
    reader.read_chunk(usize::MAX, &mut pts).unwrap();
    for (p, q) in scan.iter().zip(&pts).step_by(50) {
        assert!((Point3::new(q.x, q.y, q.z) - truth.apply(p)).norm() < 1e-3);
    }
    // A missing model fails before anything is written.
    let out2 = d.path().join("never.las");
    let o = tunnelscan(&[
        "register", "--pairs", s(&pairs), "--icp", "--model", s(&d.path().join("none.ply")), "--scan", s(&scan_las),
        "--apply", s(&scan_las), "--out", s(&out2),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none.ply"));
    assert!(!out2.exists() && o.stdout.is_empty());
}
