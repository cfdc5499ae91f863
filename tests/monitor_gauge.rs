//! The clearance gauge and the `compare` command on simulated scans written
//! and read as LAS: a local inward bulge planted at station 300 near the
//! gauge's top corner intrudes there and only there, with the depth of the
//! planted geometry evaluated here in closed form; `compare` of the scan
//! before and after reports the bulge's displacement in its sectors.

mod monitor_common;

use monitor_common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use tunnelscan::math::{Point2, Real};

fn tunnelscan(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan");
    assert!(out.status.success(), "tunnelscan {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn piles(dir: &Path, from: Real, to: Real) -> PathBuf {
    let mut csv = String::from("station,x,y,z\n");
    for p in tunnelscan::demo::piles().iter().filter(|p| p.station >= from && p.station <= to) {
        csv.push_str(&format!("{},{},{},{}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    let path = dir.join(format!("piles_{from}_{to}.csv"));
    std::fs::write(&path, csv).unwrap();
    path
}

fn simulate(dir: &Path, piles: &Path, name: &str, seed: &str, setup_every: &str, extra: &[&str]) -> PathBuf {
    let scan = dir.join(format!("{name}.las"));
    let (pairs, truth) = (dir.join(format!("{name}_pairs.csv")), dir.join(format!("{name}_truth.json")));
    let mut args = vec![
        "simulate", "--piles", piles.to_str().unwrap(), "--out", scan.to_str().unwrap(), "--pairs", pairs.to_str().unwrap(),
        "--truth", truth.to_str().unwrap(), "--transform", "identity", "--step-deg", "0.5", "--max-range", "15", "--seed", seed,
        "--setup-every", setup_every,
    ];
    args.extend_from_slice(extra);
    tunnelscan(&args);
    scan
}

/// The gauge: 6.4 m wide on the road, 4.9 m high, 1.2 m chamfers.
const GAUGE: [(Real, Real); 6] = [(-3.2, 0.0), (3.2, 0.0), (3.2, 3.7), (2.0, 4.9), (-2.0, 4.9), (-3.2, 3.7)];

/// Signed distance from the gauge polygon to `p` (negative inside), by the
/// point-segment distances and the even-odd rule.
fn gauge_clearance(p: &Point2) -> Real {
    let n = GAUGE.len();
    let mut d = Real::INFINITY;
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (Point2::new(GAUGE[i].0, GAUGE[i].1), Point2::new(GAUGE[(i + 1) % n].0, GAUGE[(i + 1) % n].1));
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        d = d.min((p - (a + ab * t)).norm());
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    if inside { -d } else { d }
}

/// The bulge: 0.2 m inward around 31° from the crown (20° half-width), over
/// stations 296–304 with 2 m tapers. The planted minimum clearance at
/// station `s`: the least clearance of the deformed arch, sampled every 0.01°.
fn planted_min_clearance(s: Real) -> Real {
    (0..18_000)
        .map(|k| {
            let phi: Real = -90.0 + k as Real * 0.01;
            let dphi: Real = phi - 31.0;
            let w = if dphi.abs() < 20.0 { (0.5 * std::f64::consts::PI * dphi / 20.0).cos().powi(2) } else { 0.0 };
            let r = A - 0.2 * window(s, 296.0, 304.0, 2.0) * w;
            let t = phi.to_radians();
            gauge_clearance(&Point2::new(r * t.sin(), H + r * t.cos()))
        })
        .fold(Real::INFINITY, Real::min)
}

#[test]
fn a_planted_intrusion_is_found_at_its_station_only_with_its_depth_and_compare_sees_the_bulge() {
    let dir = tempfile::tempdir().unwrap();
    let p = piles(dir.path(), 260.0, 340.0);
    let before = simulate(dir.path(), &p, "before", "1", "10", &[]);
    let after = simulate(dir.path(), &p, "after", "2", "8", &["--deform", "bulge@31/20:296:304:-0.2:2"]);
    let out = dir.path().join("clearance");
    let at = "285,290,295,300,305,310,315";
    let v = tunnelscan(&[
        "gauge", "--piles", p.to_str().unwrap(), "--scan", after.to_str().unwrap(), "--at", at, "--thickness", "1",
        "--gauge-width", "6.4", "--gauge-height", "4.9", "--gauge-chamfer", "1.2", "--out", out.to_str().unwrap(),
    ]);
    assert_eq!(v["intruding_stations"], serde_json::json!([300.0]), "{}", v["intruding_stations"]);
    for st in v["stations"].as_array().unwrap() {
        let s = st["station"].as_f64().unwrap();
        let got = st["min_clearance"].as_f64().unwrap();
        let planted = planted_min_clearance(s);
        eprintln!("station {s}: min clearance {got:.4} m, planted {planted:.4} m, {} intruding points", st["intrusions"].as_array().unwrap().len());
        assert!((got - planted).abs() <= 0.001, "station {s}: min clearance {got} vs planted {planted}");
        if s == 300.0 {
            assert!(planted < -0.05);
            for i in st["intrusions"].as_array().unwrap() {
                let q = Point2::new(i["u"].as_f64().unwrap(), i["v"].as_f64().unwrap());
                assert!((angle_deg(&q) - 31.0).abs() < 20.0 && q.y > 4.0, "intrusion at {q:?}");
                // Intruding by the smoothed lining; the raw point is inside
                // the gauge or within the scanner's noise of its edge.
                assert!(gauge_clearance(&q) < 0.01, "intrusion at {q:?}: {}", gauge_clearance(&q));
            }
        }
    }
    let csv = std::fs::read_to_string(out.join("gauge.csv")).unwrap();
    assert_eq!(csv.lines().count(), 8);
    assert!(std::fs::read_to_string(out.join("intrusions.csv")).unwrap().lines().skip(1).all(|l| l.starts_with("300,")));

    // compare: the bulge's sectors at station 300 moved inward by the
    // planted amount (the median over each sector's points), elsewhere nothing.
    let cmp_dir = dir.path().join("monitoring");
    let c = tunnelscan(&[
        "compare", "--piles", p.to_str().unwrap(), "--epoch", before.to_str().unwrap(), "--epoch", after.to_str().unwrap(),
        "--label", "2024", "--label", "2025", "--at", "290,300", "--thickness", "1", "--out", cmp_dir.to_str().unwrap(),
    ]);
    assert_eq!(c["labels"], serde_json::json!(["2024", "2025"]));
    for st in c["stations"].as_array().unwrap() {
        let s = st["station"].as_f64().unwrap();
        for sec in st["sectors"].as_array().unwrap() {
            let (from, to) = (sec["from_deg"].as_f64().unwrap(), sec["to_deg"].as_f64().unwrap());
            let Some(got) = sec["displacement"][0]["value"].as_f64() else {
                assert!(sec["displacement"][0]["reason"].as_str().unwrap().contains("points"));
                continue;
            };
            // Arch sectors only: the median lies between the least and the
            // greatest planted displacement over the sector (its ends, and the
            // bulge's centre when inside).
            let weight = |phi: Real| {
                let d: Real = phi - 31.0;
                if d.abs() < 20.0 { (0.5 * std::f64::consts::PI * d / 20.0).cos().powi(2) } else { 0.0 }
            };
            let amp = -0.2 * window(s, 296.0, 304.0, 2.0);
            let (lo, hi) = {
                let (a, b) = (amp * weight(from), amp * weight(to));
                let m = if (from..to).contains(&31.0) { amp } else { a };
                (a.min(b).min(m), a.max(b).max(m))
            };
            if from >= -90.0 && to <= 90.0 {
                assert!(got >= lo - 0.0015 && got <= hi + 0.0015, "station {s} sector {from}..{to}: {got} not in {lo}..{hi}");
            }
        }
    }
    // The largest inward displacement at 300 is in the bulge's central sector.
    let at300 = c["stations"][1]["sectors"].as_array().unwrap();
    let deepest = at300.iter().filter(|x| x["displacement"][0]["value"].is_f64()).min_by(|a, b| {
        a["displacement"][0]["value"].as_f64().unwrap().total_cmp(&b["displacement"][0]["value"].as_f64().unwrap())
    });
    let deepest = deepest.unwrap();
    assert_eq!(deepest["from_deg"].as_f64(), Some(30.0), "{deepest}");
    assert!(deepest["displacement"][0]["value"].as_f64().unwrap() < -0.15);
    let sectors_csv = std::fs::read_to_string(cmp_dir.join("compare_sectors.csv")).unwrap();
    assert_eq!(sectors_csv.lines().count(), 1 + 2 * 36);
    let stations_csv = std::fs::read_to_string(cmp_dir.join("compare_stations.csv")).unwrap();
    assert_eq!(stations_csv.lines().count(), 1 + 2 * 2);
}

#[test]
fn bad_monitoring_input_names_the_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = piles(dir.path(), 260.0, 340.0);
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?} should fail");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let out = dir.path().join("out");
    let e = run(&["compare", "--piles", p.to_str().unwrap(), "--epoch", "a.las", "--at", "300", "--out", out.to_str().unwrap()]);
    assert!(e.contains("at least two --epoch"), "{e}");
    let e = run(&[
        "compare", "--piles", p.to_str().unwrap(), "--epoch", "a.las", "--epoch", "b.las", "--label", "x", "--at", "300", "--out",
        out.to_str().unwrap(),
    ]);
    assert!(e.contains("1 --label for 2 --epoch"), "{e}");
    let g = dir.path().join("gauge.csv");
    std::fs::write(&g, "u,v\n-3,0\n3,0\n3,x\n").unwrap();
    let e = run(&["gauge", "--piles", p.to_str().unwrap(), "--scan", "a.las", "--at", "300", "--gauge", g.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(e.contains("gauge.csv") && e.contains("line 4") && e.contains("`x`"), "{e}");
    let e = run(&["gauge", "--piles", p.to_str().unwrap(), "--scan", "a.las", "--at", "500", "--gauge-width", "6", "--gauge-height", "4", "--out", out.to_str().unwrap()]);
    assert!(e.contains("station = 500") && e.contains("outside"), "{e}");
    assert!(!out.exists(), "a failed run leaves no output directory");
}
