//! The `model`, `locate`, `frame` and `profile` commands end to end: JSON on
//! stdout against closed forms, non-zero exit and no output file on bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

fn json(out: &Output) -> Value {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn straight_piles(dir: &Path, length: f64) -> PathBuf {
    write(dir, "piles.csv", &format!("station,x,y,z\n0,1000,2000,300\n{length},{},2000,300\n", 1000.0 + length))
}

#[test]
fn model_of_the_paper_tunnel_reports_103_watertight_units() {
    let d = tempfile::tempdir().unwrap();
    let piles = straight_piles(d.path(), 515.0);
    for ext in ["ply", "obj"] {
        let out = d.path().join(format!("m.{ext}"));
        let v = json(&tunnelscan(&["model", "--piles", piles.to_str().unwrap(), "--unit-length", "5", "--out", out.to_str().unwrap()]));
        assert_eq!(v["units"], 103);
        assert_eq!(v["watertight"], true);
        assert!((v["length"].as_f64().unwrap() - 515.0).abs() < 1e-9);
        let exact = 4.880_105_975_943_628 * 515.0;
        assert!((v["volume"].as_f64().unwrap() - exact).abs() / exact < 0.005);
        let mesh = tunnelscan::io::mesh::read_mesh(&out).unwrap();
        assert_eq!(mesh.triangles.len() as u64, v["triangles"].as_u64().unwrap());
        assert!(mesh.is_watertight());
    }
}

#[test]
fn locate_inverts_frame_from_the_command_line() {
    let d = tempfile::tempdir().unwrap();
    let piles = write(d.path(), "piles.csv", "station,x,y,z\n0,0,0,100\n50,49.9,2.5,101\n100,99.5,10,102.5\n150,148.7,22.4,104\n");
    let f = json(&tunnelscan(&["frame", "--piles", piles.to_str().unwrap(), "--at", "72.5"]));
    let p: Vec<f64> = f["point"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let u: Vec<f64> = f["lateral_axis"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let up: Vec<f64> = f["up_axis"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let n: Vec<f64> = f["normal"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let dot = |a: &[f64], b: &[f64]| (0..3).map(|k| a[k] * b[k]).sum::<f64>();
    assert!((dot(&n, &n) - 1.0).abs() < 1e-12 && dot(&n, &u).abs() < 1e-12 && dot(&n, &up).abs() < 1e-12);
    let q: Vec<f64> = (0..3).map(|k| p[k] + 3.0 * u[k] + 5.0 * up[k]).collect();
    let point = format!("{},{},{}", q[0], q[1], q[2]);
    let l = json(&tunnelscan(&["locate", "--piles", piles.to_str().unwrap(), "--point", &point]));
    assert!((l["station"].as_f64().unwrap() - 72.5).abs() < 1e-6);
    assert!((l["lateral"].as_f64().unwrap() - 3.0).abs() < 1e-6);
    assert!((l["vertical"].as_f64().unwrap() - 5.0).abs() < 1e-6);
    assert!((l["distance"].as_f64().unwrap() - 34f64.sqrt()).abs() < 1e-6);
}

#[test]
fn profile_svg_is_written_with_areas() {
    let d = tempfile::tempdir().unwrap();
    let svg = d.path().join("p.svg");
    let v = json(&tunnelscan(&["profile", "--svg", svg.to_str().unwrap()]));
    assert!((v["lining_area"].as_f64().unwrap() - 4.880_105_975_943_628).abs() < 1e-9);
    assert_eq!(v["adaptive_points"].as_array().unwrap().len(), 17);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("h = 1.56") && text.contains("r = 4.2"));
}

/// Each bad input: exit code 1, a message naming the problem, no output file.
#[test]
fn invalid_inputs_fail_clearly_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let good = straight_piles(d.path(), 100.0);
    let unsorted = write(d.path(), "unsorted.csv", "station,x,y,z\n0,0,0,0\n20,20,0,0\n10,30,0,0\n");
    let malformed = write(d.path(), "bad.csv", "station,x,y,z\n0,0,0,0\n10,10,zero,0\n");
    let thick = write(d.path(), "thick.toml", "arch_radius = 4.2\nlining_thickness = 4.2\n");
    let wide = write(d.path(), "wide.toml", "road_width = 8.5\n");
    let out = d.path().join("m.ply");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["model", "--piles", unsorted.to_str().unwrap(), "--out", o], "strictly increasing"),
        (vec!["model", "--piles", malformed.to_str().unwrap(), "--out", o], "line 3"),
        (vec!["model", "--piles", good.to_str().unwrap(), "--profile", thick.to_str().unwrap(), "--out", o], "lining_thickness"),
        (vec!["model", "--piles", good.to_str().unwrap(), "--profile", wide.to_str().unwrap(), "--out", o], "road_width"),
        (vec!["model", "--piles", good.to_str().unwrap(), "--unit-length", "0", "--out", o], "unit_length"),
        (vec!["model", "--piles", good.to_str().unwrap(), "--unit-length=-5", "--out", o], "unit_length"),
        (vec!["model", "--piles", "missing.csv", "--out", o], "missing.csv"),
        (vec!["frame", "--piles", good.to_str().unwrap(), "--at", "150"], "0 .. 100"),
        (vec!["locate", "--piles", good.to_str().unwrap(), "--point", "1,2"], "X,Y,Z"),
    ];
    for (args, needle) in cases {
        let r = tunnelscan(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.starts_with("tunnelscan: ") && err.contains(needle), "{args:?}: {err}");
        assert!(r.stdout.is_empty());
        assert!(!out.exists(), "{args:?} left {o}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(d.path()).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().contains(".tmp-")).collect();
    assert!(leftovers.is_empty());
}
