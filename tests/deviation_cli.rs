//! `tunnelscan deviation` and `tunnelscan section` end to end on synthetic LAS
//! files written with the `las` crate, checked with laspy (skipped when
//! python3/laspy are absent), and on PDAL's real test files.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real};

const BIN: &str = env!("CARGO_BIN_EXE_tunnelscan");
const R: Real = 500.0;

fn piles() -> Vec<Pile> {
    (0..=10)
        .map(|i| {
            let s = i as Real * 20.0;
            Pile { station: s, point: Point3::new(600_000.0 + R * (s / R).sin(), 4_000_000.0 + R * (1.0 - (s / R).cos()), 200.0 + 0.02 * s) }
        })
        .collect()
}

fn write_piles(dir: &Path) -> PathBuf {
    let path = dir.join("piles.csv");
    let mut text = String::from("station,x,y,z\n");
    for p in piles() {
        text.push_str(&format!("{},{},{},{}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// Truth of one synthetic point: deviation, or `None` for a flagged point.
struct Truth {
    deviation: Option<Real>,
    station: Real,
}

/// A LAS 1.2 format-3 file of points on the arch displaced by known amounts,
/// plus points beyond the start and far from the axis (flagged).
fn write_scan(dir: &Path) -> (PathBuf, Vec<Truth>) {
    let a = Alignment::new(piles()).unwrap();
    let arch = tunnelscan::profile::ArchParams::PAPER;
    let (ai, h) = (arch.inner_radius(), arch.wall_height);
    let mut pts = Vec::new();
    let mut truth = Vec::new();
    for k in 0..3000 {
        let s = 5.0 + k as Real * 0.06;
        let phi = 0.1 + (k % 29) as Real / 29.0 * 2.9;
        let delta = ((k % 11) as Real - 5.0) * 0.02;
        let f = a.frame(s, Plane::Normal).unwrap();
        pts.push(f.to_world((ai + delta) * phi.cos(), h + (ai + delta) * phi.sin()));
        truth.push(Truth { deviation: Some(delta), station: s });
    }
    let f0 = a.frame(0.0, Plane::Normal).unwrap();
    pts.push(f0.origin - f0.tangent * 3.0 + f0.up * 2.0);
    truth.push(Truth { deviation: None, station: Real::NAN });
    pts.push(a.frame(100.0, Plane::Normal).unwrap().to_world(60.0, 1.0));
    truth.push(Truth { deviation: None, station: Real::NAN });

    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(3).unwrap();
    b.transforms = las::Vector {
        x: las::Transform { scale: 1e-4, offset: 600_000.0 },
        y: las::Transform { scale: 1e-4, offset: 4_000_000.0 },
        z: las::Transform { scale: 1e-4, offset: 200.0 },
    };
    let header = b.into_header().unwrap();
    let path = dir.join("scan.las");
    let mut w = las::Writer::from_path(&path, header).unwrap();
    for (i, p) in pts.iter().enumerate() {
        let point = las::Point {
            x: p.x,
            y: p.y,
            z: p.z,
            intensity: (i * 7 % 65536) as u16,
            return_number: 1 + (i % 3) as u8,
            number_of_returns: 3,
            classification: las::point::Classification::new((i % 10) as u8).unwrap(),
            user_data: (i % 256) as u8,
            point_source_id: (i % 1000) as u16,
            gps_time: Some(1000.0 + i as f64 * 1e-3),
            color: Some(las::Color::new((i % 65536) as u16, 2 * i as u16, 3 * i as u16)),
            ..Default::default()
        };
        w.write_point(point).unwrap();
    }
    w.close().unwrap();
    (path, truth)
}

fn has_laspy() -> bool {
    support::python("laspy, numpy")
}

/// laspy's view of input and output: whether every input dimension other than
/// the integer coordinates is identical in the output, whether the integer
/// coordinates are identical and the scaled ones equal to 1 µm, the output's
/// extra dimension names, and the four values per point.
fn laspy_compare(input: &Path, output: &Path) -> serde_json::Value {
    let script = r#"
import sys, json, laspy, numpy as np
a = laspy.read(sys.argv[1]); b = laspy.read(sys.argv[2])
same = {d: bool(np.array_equal(np.asarray(a[d]), np.asarray(b[d]))) for d in a.point_format.dimension_names if d not in ("X", "Y", "Z")}
close = bool(all(np.allclose(np.asarray(getattr(a, c)), np.asarray(getattr(b, c)), rtol=0, atol=1e-6) for c in "xyz"))
vals = {n: [None if np.isnan(v) else float(v) for v in np.asarray(b[n])] for n in ["Station", "Lateral", "Vertical", "Deviation"]}
print(json.dumps({"same": same, "extra": list(b.point_format.extra_dimension_names), "count": int(b.header.point_count), "values": vals,
  "xyz_close": close, "xyz_same": bool(np.array_equal(a.X, b.X) and np.array_equal(a.Y, b.Y) and np.array_equal(a.Z, b.Z))}))
"#;
    let out = Command::new("python3").args(["-c", script]).arg(input).arg(output).output().unwrap();
    assert!(out.status.success(), "laspy failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

#[test]
fn deviation_writes_named_extra_dims_and_keeps_every_attribute() {
    let dir = tempfile::tempdir().unwrap();
    let piles = write_piles(dir.path());
    let (scan, truth) = write_scan(dir.path());
    let out = dir.path().join("dev.las");
    let o = run(&["deviation", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["points"], truth.len() as u64);
    assert_eq!(j["flagged"], 2);
    assert_eq!(j["raw_path"], true);
    assert!((j["max_outward"].as_f64().unwrap() - 0.1).abs() < 2e-4, "{j}");
    assert!((j["max_inward"].as_f64().unwrap() + 0.1).abs() < 2e-4, "{j}");
    if !has_laspy() {
        return;
    }
    let v = laspy_compare(&scan, &out);
    assert_eq!(v["count"], truth.len() as u64);
    for (dim, same) in v["same"].as_object().unwrap() {
        assert_eq!(same, &serde_json::Value::Bool(true), "dimension {dim} changed");
    }
    assert_eq!(v["xyz_same"], true);
    assert_eq!(v["extra"], serde_json::json!(["Station", "Lateral", "Vertical", "Deviation"]));
    let dev = v["values"]["Deviation"].as_array().unwrap();
    let sta = v["values"]["Station"].as_array().unwrap();
    for (i, t) in truth.iter().enumerate() {
        match t.deviation {
            Some(d) => {
                // Coordinates are stored at 0.1 mm.
                assert!((dev[i].as_f64().unwrap() - d).abs() < 2e-4, "point {i}: {} vs {d}", dev[i]);
                assert!((sta[i].as_f64().unwrap() - t.station).abs() < 0.01, "point {i}");
            }
            None => assert!(dev[i].is_null() && sta[i].is_null(), "point {i} should be flagged (NaN)"),
        }
    }
}

#[test]
fn deviation_bad_input_exits_1_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let piles = write_piles(dir.path());
    let (scan, _) = write_scan(dir.path());
    let out = dir.path().join("dev.las");
    let missing = dir.path().join("nope.las");
    let o = run(&["deviation", "--piles", piles.to_str().unwrap(), "--scan", missing.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.las"));
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "station,x,y,z\n0,0,0,0\n0,1,0,0\n").unwrap();
    let o = run(&["deviation", "--piles", bad.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("tunnelscan:"));
    let o = run(&["deviation", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", scan.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "refuses to overwrite its input");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 3, "only piles, bad piles and scan remain: {names:?}");
}

fn data(name: &str) -> Option<PathBuf> {
    support::shared_data(&format!("pdal/{name}"))
}

#[test]
fn deviation_reads_pdal_real_las_and_laz() {
    let dir = tempfile::tempdir().unwrap();
    // A straight "tunnel" through the middle of PDAL's autzen sample.
    let piles = dir.path().join("piles.csv");
    std::fs::write(&piles, "station,x,y,z\n0,636000,849216,450\n1200,637200,849216,450\n").unwrap();
    for (name, raw) in [("las_autzen_trim.las", true), ("laz_autzen_trim.laz", false)] {
        let Some(scan) = data(name) else { return };
        let out = dir.path().join(format!("{name}.out.las"));
        let o = run(&["deviation", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["points"], 110_000, "{name}");
        assert_eq!(j["raw_path"], raw, "{name}");
        let flagged = j["flagged"].as_u64().unwrap();
        assert!(flagged > 0 && flagged < 110_000, "{name}: {flagged} flagged");
        if has_laspy() {
            let v = laspy_compare(&scan, &out);
            assert_eq!(v["count"], 110_000);
            // The raw path copies the integer coordinates; the general path may
            // refine the scale (DESIGN.md), keeping the coordinates.
            assert_eq!(v["xyz_same"], raw, "{name}");
            assert_eq!(v["xyz_close"], true, "{name}");
            for (dim, same) in v["same"].as_object().unwrap() {
                assert_eq!(same, &serde_json::Value::Bool(true), "{name}: dimension {dim} changed");
            }
            let nan = v["values"]["Station"].as_array().unwrap().iter().filter(|x| x.is_null()).count();
            assert_eq!(nan as u64, flagged, "{name}");
        }
    }
}

#[test]
fn section_cli_writes_svg_csv_and_json_per_station() {
    let dir = tempfile::tempdir().unwrap();
    let piles = write_piles(dir.path());
    let (scan, _) = write_scan(dir.path());
    let out = dir.path().join("sections");
    let o = run(&[
        "section", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--at", "50,120.5", "--thickness", "0.2",
        "--out", out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let arr = j.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    for (sec, name) in arr.iter().zip(["50.000", "120.500"]) {
        for key in ["station", "points", "mean", "rms", "max_outward", "max_inward", "overbreak_area", "underbreak_area", "cover"] {
            assert!(sec.get(key).is_some(), "missing {key}: {sec}");
        }
        assert!(sec["points"].as_u64().unwrap() > 0);
        assert_eq!(sec["bim_cut_polylines"], 2);
        let svg = std::fs::read_to_string(out.join(format!("section_{name}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains(&format!("station {name}")));
        let csv = std::fs::read_to_string(out.join(format!("section_{name}.csv"))).unwrap();
        assert_eq!(csv.lines().next(), Some("u,v,w,deviation"));
        assert_eq!(csv.lines().count() as u64, 1 + sec["slab_points"].as_u64().unwrap());
    }
    let o = run(&["section", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--every", "25", "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j.as_array().unwrap().len(), 9, "stations 0, 25, …, 200");
    let o = run(&["section", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--at", "500", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("500"));
}
