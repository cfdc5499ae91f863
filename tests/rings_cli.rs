//! `tunnelscan rings` end to end on a small LAS scan of a straight shield
//! tunnel written here, with a planted ring offset and a planted ring step.

mod rings_common;
mod support;

use rings_common::Gen;
use support::write_las;
use std::process::Command;
use tunnelscan::math::Point3;

#[test]
fn rings_from_a_scan_report_the_planted_offset_and_step() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("axis.csv"), "station,x,y,z\n0,0,0,0\n10,10,0,0\n20,20,0,0\n").unwrap();
    std::fs::write(d.path().join("circle.toml"), "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -2.0\n").unwrap();
    // Along +x: u = y, v = z. Rings of 1.2 m from station 2; the scan covers 1 .. 8.
    let mut g = Gen::new(4);
    let mut pts = Vec::new();
    for _ in 0..40_000 {
        let x = g.range(1.0, 8.0);
        let deg = g.range(-135.0f64, 135.0);
        let ring = ((x - 2.0) / 1.2).floor();
        // Ring 3 (from 4.4) sits 10 mm left; ring 4 (from 5.6) stands out by 5 mm.
        let (du, r) = match ring as i64 {
            2 => (0.01, 2.75),
            3 => (0.0, 2.755),
            _ => (0.0, 2.75),
        };
        let r = r + 0.0005 * g.normal();
        let t = deg.to_radians();
        pts.push(Point3::new(x, du + r * t.sin(), r * t.cos()));
    }
    let scan = d.path().join("scan.las");
    write_las(&scan, &pts);
    let out = d.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
        .args(["rings", "--alignment"])
        .arg(d.path().join("axis.csv"))
        .arg("--profile")
        .arg(d.path().join("circle.toml"))
        .args(["--ring-width", "1.2", "--first-station", "2", "--joints-deg", "0,72,144,216,288", "--quiet", "--scan"])
        .arg(&scan)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rings = v["rings"].as_array().unwrap();
    // 2 .. 20: 16 rings (the last holds station 20), those beyond the scan empty with a reason.
    assert_eq!(rings.len(), 16);
    assert_eq!(rings[2]["ring"], 3);
    assert_eq!(rings[2]["fit"], "ellipse", "{}", rings[2]);
    assert!((rings[2]["offset_u"].as_f64().unwrap() - 0.01).abs() < 1e-3, "{}", rings[2]);
    assert!((rings[3]["diameter_h"].as_f64().unwrap() - 5.51).abs() < 1e-3, "{}", rings[3]);
    assert!(rings[10]["fit"].is_null() && rings[10]["reason"].as_str().unwrap().contains("no points"));
    assert!(v["counts"]["outside_layout"].as_u64().unwrap() > 1000, "{}", v["counts"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside the ring layout"));
    let joints = v["joints"].as_array().unwrap();
    let j = joints.iter().find(|j| j["kind"] == "ring" && j["ring"] == 3).unwrap();
    assert_eq!(j["next_ring"], 4);
    // Ring 4 stands out by 5 mm, ring 3 is 10 mm left: 5 mm − 10 mm·sin(angle) at most.
    assert!(j["max_step"].as_f64().unwrap() > 0.008 && j["max_step"].as_f64().unwrap() < 0.017, "{j}");
    let csv = std::fs::read_to_string(out.join("rings.csv")).unwrap();
    assert!(csv.starts_with("ring,station,points,offset_u,offset_v,diameter_h,diameter_v,major,minor,major_axis_deg,ovality,rms,coverage_deg,fit,reason\n"));
    assert_eq!(csv.lines().count(), 17);
    assert!(std::fs::read_to_string(out.join("joints.csv")).unwrap().starts_with("kind,ring,next_ring,station,angle_deg,from_deg,to_deg,step,points"));
}
