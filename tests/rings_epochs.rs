//! Epochs per ring (issue 21 item 6): two scans of the same shield tunnel,
//! the second with planted changes of centre offset, diameters, ovality and
//! of one ring's radius (a joint step change either side of it). `run` with
//! `[[epochs]]` and `[rings]`, and `compare` with the ring layout, recover
//! the changes (1 mm, 0.2 per mille) in rings_epochs.csv / joints_epochs.csv
//! and the JSON, and agree with each other.

mod rings_common;
mod shield_project;
mod support;

use rings_common::Planted;
use shield_project::{num, planted, read_csv, rings_table, scan, write_project, FIRST_STATION, JOINTS_FLAG, R, WIDTH};
use std::process::Command;

fn tunnelscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
}

const RINGS: usize = 7;

/// The second epoch: ring 2 moved (+6 mm left, −4 mm down), ring 3 more oval
/// (major +5 mm, minor −3 mm), ring 5 wider by 4 mm of radius; the others as
/// they were.
fn later(first: &[Planted]) -> Vec<Planted> {
    let mut v = first.to_vec();
    v[1].cu += 0.006;
    v[1].cv -= 0.004;
    v[2].major += 0.005;
    v[2].minor -= 0.003;
    v[4].major += 0.008;
    v[4].minor += 0.008;
    v
}

/// Checks the ring changes of `rows` (rings_epochs.csv) against the planted
/// `a` → `b`.
fn check_ring_changes(rows: &[std::collections::BTreeMap<String, String>], a: &[Planted], b: &[Planted], epoch: &str) {
    let d = 2.0 * R;
    for (k, (p, q)) in a.iter().zip(b).enumerate() {
        let r = rows.iter().find(|r| r["ring"] == (k + 1).to_string()).unwrap_or_else(|| panic!("no row of ring {}", k + 1));
        assert_eq!(r["epoch"], epoch);
        let checks = [
            ("diameter_h_change", q.chord(0.0) - p.chord(0.0), 1e-3),
            ("diameter_v_change", q.chord(std::f64::consts::FRAC_PI_2) - p.chord(std::f64::consts::FRAC_PI_2), 1e-3),
            ("ovality_change", ((q.major - q.minor) - (p.major - p.minor)) / d, 2e-4),
            ("offset_u_change", q.cu - p.cu, 1e-3),
            ("offset_v_change", q.cv - p.cv, 1e-3),
        ];
        for (col, want, tol) in checks {
            let got = num(r, col).unwrap_or_else(|| panic!("ring {}: no {col}: {r:?}", k + 1));
            assert!((got - want).abs() < tol, "ring {}: {col} {got}, planted {want}", k + 1);
        }
        assert!(r["reason"].is_empty(), "{r:?}");
    }
    // A ring beyond the scans: nulls and the reason.
    let r = rows.iter().find(|r| r["ring"] == (RINGS + 2).to_string()).unwrap();
    assert!(num(r, "diameter_h_change").is_none() && r["reason"].contains("no points"), "{r:?}");
}

/// Checks the ring-joint step changes of `rows` (joints_epochs.csv): +4 mm
/// into ring 5, −4 mm out of it, about 0 between the unchanged rings 6 and 7.
fn check_joint_changes(rows: &[std::collections::BTreeMap<String, String>]) {
    let sectors = |ring: usize| -> Vec<f64> {
        rows.iter().filter(|r| r["kind"] == "ring" && r["ring"] == ring.to_string()).filter_map(|r| num(r, "step_change")).collect()
    };
    for (ring, want) in [(4, 0.004), (5, -0.004), (6, 0.0)] {
        let s = sectors(ring);
        assert!(s.len() >= 15, "joint {ring}: {} sectors with a change", s.len());
        for v in &s {
            assert!((v - want).abs() < 1e-3, "joint after ring {ring}: step change {v}, planted {want}");
        }
    }
    // Sectors without points (the invert) say why.
    assert!(rows.iter().any(|r| r["kind"] == "ring" && r["step_change"].is_empty() && r["reason"].contains("too few points")));
}

#[test]
fn run_and_compare_recover_the_planted_ring_changes() {
    let d = tempfile::tempdir().unwrap();
    let a: Vec<Planted> = (0..RINGS).map(planted).collect();
    let b = later(&a);
    crate::support::write_las(&d.path().join("scan_2.las"), &scan(&b, 22));
    let toml = write_project(d.path(), &scan(&a, 21), &format!("[[epochs]]\nscan = \"scan_2.las\"\n{}", rings_table()));
    let out = d.path().join("out");
    let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    // The headline: ring 5's +8 mm of diameter is the largest change.
    let line = stderr.lines().find(|l| l.contains("ring changes: largest diameter +")).unwrap_or_else(|| panic!("{stderr}"));
    assert!(line.contains("mm at ring 5 (epoch 2), ovality"), "{line}");
    let run_rings = read_csv(&out.join("rings_epochs.csv"));
    let run_joints = read_csv(&out.join("joints_epochs.csv"));
    check_ring_changes(&run_rings, &a, &b, "epoch 2");
    check_joint_changes(&run_joints);
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let e = &summary["rings"]["epochs"];
    assert_eq!(e["labels"], serde_json::json!(["epoch 1", "epoch 2"]));
    let c = &e["rings"][1]["changes"][0];
    assert!((c["offset_u"]["value"].as_f64().unwrap() - 0.006).abs() < 1e-3, "{c}");
    assert_eq!(e["rings_csv"].as_str().unwrap(), out.join("rings_epochs.csv").display().to_string());

    // `compare` with the same layout on the same two scans (both in the BIM frame).
    let cmp = d.path().join("cmp");
    let o = tunnelscan()
        .args(["compare", "--alignment"])
        .arg(d.path().join("axis.csv"))
        .arg("--profile")
        .arg(d.path().join("circle.toml"))
        .arg("--epoch")
        .arg(d.path().join("scan.las"))
        .arg("--epoch")
        .arg(d.path().join("scan_2.las"))
        .args(["--label", "epoch 1", "--label", "epoch 2", "--every", "5"])
        .args(["--ring-width", &WIDTH.to_string(), "--first-station", &FIRST_STATION.to_string(), "--joints-deg", JOINTS_FLAG, "--quiet", "--out"])
        .arg(&cmp)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rings"]["results"].as_array().unwrap().len(), 2);
    assert!(v["stations"].as_array().is_some_and(|s| !s.is_empty()));
    let cmp_rings = read_csv(&cmp.join("rings_epochs.csv"));
    check_ring_changes(&cmp_rings, &a, &b, "epoch 2");
    check_joint_changes(&read_csv(&cmp.join("joints_epochs.csv")));
    // run and compare agree (run's first epoch goes through the pairs'
    // transform, an identity to rounding).
    assert_eq!(cmp_rings.len(), run_rings.len());
    for (x, y) in run_rings.iter().zip(&cmp_rings) {
        for col in ["diameter_h_change", "ovality_change", "offset_v_change"] {
            match (num(x, col), num(y, col)) {
                (Some(p), Some(q)) => assert!((p - q).abs() < 1e-7, "{col}: run {p}, compare {q}"),
                (p, q) => assert_eq!(p, q, "{col}"),
            }
        }
    }
}

#[test]
fn compare_with_a_ring_layout_needs_a_circle_profile() {
    let d = tempfile::tempdir().unwrap();
    let toml = write_project(d.path(), &scan(&[planted(0)], 1), "");
    assert!(toml.exists());
    let out = d.path().join("cmp");
    let o = tunnelscan()
        .args(["compare", "--alignment"])
        .arg(d.path().join("axis.csv"))
        .arg("--epoch")
        .arg(d.path().join("scan.las"))
        .arg("--epoch")
        .arg(d.path().join("scan.las"))
        .args(["--every", "5", "--ring-width", "1.2", "--first-station", "1", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("--profile") && e.contains("circle"), "{e}");
    assert!(!out.exists());
}
