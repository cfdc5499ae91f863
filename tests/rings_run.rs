//! `tunnelscan run` on a project with `[rings]` (issue 21): the ring stage
//! joins the one pass over the scan, and its rings.csv recovers the planted
//! rings (centre offsets and diameters within 1 mm, ovality within 0.2 per
//! mille) and agrees with `tunnelscan rings` on the same scan; a bad `[rings]`
//! is an error naming the project file and the key, and nothing is written.

mod rings_common;
mod shield_project;
mod support;

use shield_project::{num, planted, read_csv, rings_table, scan, write_project, FIRST_STATION, JOINTS_FLAG, R, WIDTH};
use std::process::Command;

fn tunnelscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
}

const RINGS: usize = 10;

#[test]
fn run_with_rings_recovers_the_planted_rings_and_agrees_with_the_rings_command() {
    let d = tempfile::tempdir().unwrap();
    let truth: Vec<_> = (0..RINGS).map(planted).collect();
    let toml = write_project(d.path(), &scan(&truth, 7), &(rings_table() + "ovality_tolerance = 0.003\n"));
    let out = d.path().join("out");
    let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("rings: 10 fitted of 16"), "{stderr}");

    let rows = read_csv(&out.join("rings.csv"));
    // Stations 1 .. 20 (the alignment's end): 16 rings (the last holds 20), the last 6 beyond the scan.
    assert_eq!(rows.len(), 16);
    for (k, p) in truth.iter().enumerate() {
        let r = &rows[k];
        assert_eq!(r["ring"], (k + 1).to_string());
        assert_eq!(r["fit"], "ellipse", "{r:?}");
        let d = 2.0 * R;
        let checks = [
            ("offset_u", p.cu, 1e-3),
            ("offset_v", p.cv, 1e-3),
            ("diameter_h", p.chord(0.0), 1e-3),
            ("diameter_v", p.chord(std::f64::consts::FRAC_PI_2), 1e-3),
            ("ovality", (p.major - p.minor) / d, 2e-4),
        ];
        for (col, want, tol) in checks {
            let got = num(r, col).unwrap();
            assert!((got - want).abs() < tol, "ring {}: {col} {got} planted {want}", k + 1);
        }
        let mid = FIRST_STATION + (k as f64 + 0.5) * WIDTH;
        assert!((num(r, "station").unwrap() - mid).abs() < 1e-9);
    }
    assert!(rows[RINGS]["fit"].is_empty() && rows[RINGS]["reason"].contains("no points"));

    // The summary: the result, the tolerances and what is beyond them.
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let s = &summary["rings"];
    assert_eq!(s["rings"].as_array().unwrap().len(), 16);
    assert_eq!(s["tolerances"]["ovality"], 0.003);
    assert_eq!(s["tolerances"]["offset"], 0.05);
    // Planted ovalities 0.5 + 0.4 k per mille (ring k + 1): rings 8 .. 10 are beyond 3 per mille.
    assert_eq!(s["beyond_tolerance"]["ring_numbers"], serde_json::json!([8, 9, 10]));
    assert_eq!(s["beyond_tolerance"]["rings"], 3);
    assert!(s["counts"]["kept"].as_u64().unwrap() > 150_000, "{}", s["counts"]);
    assert_eq!(s["rings_csv"].as_str().unwrap(), out.join("rings.csv").display().to_string());
    assert!(s["epochs"].is_null());
    let h: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(h["rings"]["beyond_tolerance"], 3);
    assert_eq!(h["rings"]["max_ovality"]["ring"], 10);

    // `tunnelscan rings` on the same scan (in the BIM frame) with the same
    // layout: the same table (run's pass applies the pairs' transform, an
    // identity to rounding, so numbers agree to far below a micrometre).
    let alone = d.path().join("alone");
    let o = tunnelscan()
        .args(["rings", "--alignment"])
        .arg(d.path().join("axis.csv"))
        .arg("--profile")
        .arg(d.path().join("circle.toml"))
        .args(["--ring-width", &WIDTH.to_string(), "--first-station", &FIRST_STATION.to_string(), "--joints-deg", JOINTS_FLAG, "--quiet", "--scan"])
        .arg(d.path().join("scan.las"))
        .arg("--out")
        .arg(&alone)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in ["rings.csv", "joints.csv"] {
        let (a, b) = (read_csv(&out.join(file)), read_csv(&alone.join(file)));
        assert_eq!(a.len(), b.len(), "{file}");
        for (ra, rb) in a.iter().zip(&b) {
            assert_eq!(ra.keys().collect::<Vec<_>>(), rb.keys().collect::<Vec<_>>());
            for (col, ca) in ra {
                let cb = &rb[col];
                match (ca.parse::<f64>(), cb.parse::<f64>()) {
                    (Ok(x), Ok(y)) if col != "points" => assert!((x - y).abs() < 1e-7, "{file} {col}: run {x}, rings {y}"),
                    _ => assert_eq!(ca, cb, "{file} {col}"),
                }
            }
        }
    }
}

#[test]
fn a_project_without_rings_writes_no_ring_files() {
    let d = tempfile::tempdir().unwrap();
    let toml = write_project(d.path(), &scan(&[planted(0), planted(1)], 3), "");
    let out = d.path().join("out");
    let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("rings.csv").exists() && !out.join("joints.csv").exists());
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary.get("rings").is_none());
    let h: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(h.get("rings").is_none());
}

#[test]
fn a_bad_rings_table_names_the_file_and_the_key_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let pts = scan(&[planted(0)], 5);
    std::fs::write(d.path().join("arch.toml"), "kind = \"straight-wall-arch\"\n").unwrap();
    std::fs::write(d.path().join("log.csv"), "ring,station\n1,1.0\n2,2.2\n").unwrap();
    let layout = "width = 1.2\nfirst_station = 1.0\n";
    let cases: Vec<(&str, String, &[&str])> = vec![
        ("no layout", "[rings]\njoints_deg = [0.0]\n".into(), &["`rings`", "width", "log"]),
        ("both width and log", "[rings]\nwidth = 1.2\nlog = \"log.csv\"\n".into(), &["`rings.log`", "width"]),
        ("width without first_station", "[rings]\nwidth = 1.2\n".into(), &["`rings.first_station`"]),
        ("negative tolerance", format!("[rings]\n{layout}offset_tolerance = -0.01\n"), &["`rings.offset_tolerance`", "-0.01"]),
        ("zero width", "[rings]\nwidth = 0.0\nfirst_station = 1.0\n".into(), &["`rings.width`"]),
        ("bad band", format!("[rings]\n{layout}band = 0.0\n"), &["`rings.band`"]),
        ("too few ellipse points", format!("[rings]\n{layout}ellipse_min_points = 3\n"), &["`rings.ellipse_min_points`"]),
        ("unknown key", format!("[rings]\n{layout}ring_width = 1.2\n"), &["ring_width"]),
        ("missing log", "[rings]\nlog = \"gone.csv\"\n".into(), &["`rings.log`", "gone.csv"]),
        ("repeated joints", format!("[rings]\n{layout}joints_deg = [0.0, 360.0]\n"), &["`rings`", "joints_deg"]),
    ];
    for (what, table, words) in &cases {
        let toml = write_project(d.path(), &pts, table);
        let out = d.path().join("out");
        let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {e}");
        assert!(e.contains("tunnel.toml"), "{what}: {e}");
        for w in *words {
            assert!(e.contains(w), "{what}: no {w} in {e}");
        }
        assert!(!out.exists(), "{what}: {} was written", out.display());
    }
    // A non-circle profile: the error names the project's key and the profile.
    let toml = write_project(d.path(), &pts, &rings_table());
    let text = std::fs::read_to_string(&toml).unwrap().replace("profile = \"circle.toml\"", "profile = \"arch.toml\"");
    std::fs::write(&toml, text).unwrap();
    let out = d.path().join("out");
    let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("tunnel.toml") && e.contains("`rings`") && e.contains("arch.toml") && e.contains("circle"), "{e}");
    assert!(!out.exists());
    // And without any profile (the paper's arch).
    let text = std::fs::read_to_string(&toml).unwrap().replace("profile = \"arch.toml\"\n", "");
    std::fs::write(&toml, text).unwrap();
    let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("`rings`") && e.contains("no") && e.contains("profile"), "{e}");
    assert!(!out.exists());
}

#[test]
fn run_reads_the_ring_build_log_relative_to_the_project() {
    let d = tempfile::tempdir().unwrap();
    let truth: Vec<_> = (0..3).map(planted).collect();
    let log: String = (0..3).map(|k| format!("{},{}\n", k + 1, FIRST_STATION + k as f64 * WIDTH)).collect();
    std::fs::create_dir(d.path().join("logs")).unwrap();
    std::fs::write(d.path().join("logs/build_log.csv"), format!("ring,station\n{log}")).unwrap();
    let toml = write_project(d.path(), &scan(&truth, 11), &format!("[rings]\nlog = \"logs/build_log.csv\"\njoints_deg = {}\n", shield_project::JOINTS));
    let out = d.path().join("out");
    let o = tunnelscan().arg("run").arg(&toml).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = read_csv(&out.join("rings.csv"));
    assert_eq!(rows.len(), 3);
    for (k, p) in truth.iter().enumerate() {
        assert!((num(&rows[k], "offset_u").unwrap() - p.cu).abs() < 1e-3, "{:?}", rows[k]);
    }
}
