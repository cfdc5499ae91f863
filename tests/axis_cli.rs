//! `tunnelscan axis` end to end: a simulated scan written as LAS, the axis
//! written as piles CSV, LandXML and an as-built profile that the tool's
//! own readers take back; the built axis against a design in the JSON; bad
//! scans refused with a clear message and nothing written.

mod axis_common;
mod support;

use axis_common::*;
use std::path::Path;
use std::process::{Command, Output};
use support::write_las;
use tunnelscan::alignment::Plane;
use tunnelscan::io::alignment::read_alignment;
use tunnelscan::math::{Point3, Real};
use tunnelscan::profile::{ArchParams, Profile};

fn axis(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).current_dir(dir).arg("axis").args(args).output().unwrap()
}

/// The files in `dir` (hidden temporaries included).
fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn the_axis_of_a_scan_is_written_as_piles_landxml_and_a_profile() {
    let d = tempfile::tempdir().unwrap();
    let truth = curved_graded(40.0);
    let profile = Profile::Arch(ArchParams::PAPER);
    // No occlusions: without a profile a vehicle hiding the lining moves the
    // contour's centroid (module doc of `axis`).
    write_las(&d.path().join("s.las"), &scan(&truth, &profile, 21));
    let o = axis(d.path(), &["--scan", "s.las", "--out", "axis.csv", "--landxml", "axis.xml", "--profile-out", "built.toml", "--start-station", "100"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["axis"]["start"], 100.0);
    assert!(v["axis"]["converged"].as_bool().unwrap(), "{}", v["axis"]);
    let slices = v["slices"].as_array().unwrap();
    assert!(slices.len() > 30, "{}", slices.len());
    assert_eq!(slices[0]["method"], "contour");
    assert!(v["against_design"].is_null());
    assert_eq!(files(d.path()), ["axis.csv", "axis.xml", "built.toml", "built_vertices.txt", "s.las"]);
    // The piles and the LandXML read back as the same axis points, within
    // 0.1 mm at the piles (the polyline's chainage is its chords').
    let piles = read_alignment(&d.path().join("axis.csv"), None, None).unwrap().alignment;
    let xml = read_alignment(&d.path().join("axis.xml"), None, None).unwrap().alignment;
    assert!((xml.start() - 100.0).abs() < 1e-9);
    let n = piles.piles().len();
    for p in &piles.piles()[1..n - 1] {
        let l = xml.locate(&p.point, Plane::Normal).unwrap();
        assert!(l.distance < 1e-4 && (l.station - p.station).abs() < 1e-4, "{}: {l:?}", p.station);
    }
    // The piles follow the true axis moved to the contour centroid.
    let c = profile.intrados().centroid();
    let l = piles.locate(&truth.frame(20.0, Plane::Normal).unwrap().to_world(c.x, c.y), Plane::Normal).unwrap();
    assert!(l.distance < 0.003, "{}", l.distance);
    // The as-built profile is read by `profile` and every command.
    let o = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).current_dir(d.path()).args(["profile", "--profile", "built.toml", "--svg", "built.svg"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = tunnelscan::io::profile::read_profile(&d.path().join("built.toml")).unwrap();
    let built = table.at(120.0);
    let area = built.intrados().area();
    let want = profile.intrados().area();
    assert!((area - want).abs() < 0.01 * want, "area {area} vs {want}");
}

#[test]
fn with_a_design_the_json_holds_the_built_axis_against_it() {
    let d = tempfile::tempdir().unwrap();
    let design = curved_graded(30.0);
    let built_truth = offset(&design, |s| 0.02 + 0.001 * s, |_| -0.015);
    let profile = Profile::Arch(ArchParams::PAPER);
    write_las(&d.path().join("s.las"), &scan(&built_truth, &profile, 22));
    let csv: String = std::iter::once("station,x,y,z".to_string())
        .chain(design.piles().iter().map(|p| format!("{},{},{},{}", p.station, p.point.x, p.point.y, p.point.z)))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(d.path().join("design.csv"), csv).unwrap();
    std::fs::write(d.path().join("arch.toml"), "kind = \"straight-wall-arch\"\n").unwrap();
    let o = axis(d.path(), &["--scan", "s.las", "--alignment", "design.csv", "--profile", "arch.toml", "--out", "built.csv"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let offsets = v["against_design"].as_array().unwrap();
    assert!(offsets.len() > 20, "{}", offsets.len());
    for o in offsets {
        let s = o["station"].as_f64().unwrap();
        assert!((o["u"].as_f64().unwrap() - (0.02 + 0.001 * s)).abs() < 1e-3, "{o}");
        assert!((o["v"].as_f64().unwrap() + 0.015).abs() < 1e-3, "{o}");
    }
    // Stations are the design's chainage.
    let b = read_alignment(&d.path().join("built.csv"), None, None).unwrap().alignment;
    assert!(b.start() >= 0.0 && (b.start() - b.start().round()).abs() < 0.01, "{}", b.start());
}

/// A scan refused: exit 1, `message` on stderr, nothing written.
fn refused(points: &[Point3], message: &str) {
    let d = tempfile::tempdir().unwrap();
    write_las(&d.path().join("s.las"), points);
    let o = axis(d.path(), &["--scan", "s.las", "--out", "axis.csv", "--landxml", "axis.xml", "--profile-out", "built.toml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(message), "wanted `{message}` in: {err}");
    assert!(o.stdout.is_empty());
    assert_eq!(files(d.path()), ["s.las"]);
}

/// A fixed pseudo-random sequence in [0, 1).
fn unit(k: u64) -> Real {
    let x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    (x >> 11) as Real / (1u64 << 53) as Real
}

#[test]
fn bad_scans_are_refused_and_nothing_is_written() {
    // A plane: a floor 60 m by 8 m.
    let plane: Vec<Point3> = (0..20_000).map(|k| Point3::new(60.0 * unit(2 * k), 8.0 * unit(2 * k + 1), 10.0)).collect();
    refused(&plane, "no tunnel found");
    // Random points in a 60 m × 10 m × 10 m box.
    let random: Vec<Point3> = (0..20_000).map(|k| Point3::new(60.0 * unit(3 * k), 10.0 * unit(3 * k + 1), 10.0 * unit(3 * k + 2))).collect();
    refused(&random, "no tunnel found");
    // Too few points.
    refused(&random[..500], "fewer than 1000 for an axis");
    // A ring of tunnel 0.4 m long: shorter than one slice.
    let ring: Vec<Point3> = (0..20_000)
        .map(|k| {
            let t = std::f64::consts::TAU * unit(2 * k);
            Point3::new(0.4 * unit(2 * k + 1), 3.0 * t.cos(), 3.0 * t.sin())
        })
        .collect();
    refused(&ring, "shorter than one");
}

/// IfcOpenShell's reading of the written LandXML: its `Line` vertices as
/// horizontal PIs and its `PVI`s as vertical PIs (no curves), laid out by
/// `ifcopenshell.api.alignment.create_by_pi_method` and evaluated by
/// `evaluate_representation` at the given distances along.
const IFC_SCRIPT: &str = r#"
import sys, json
import xml.etree.ElementTree as ET
import ifcopenshell, ifcopenshell.api.alignment as A
from ifcopenshell.api.alignment.util import evaluate_representation
ns = {"l": "http://www.landxml.org/schema/LandXML-1.2"}
root = ET.parse(sys.argv[1]).getroot()
al = root.find(".//l:Alignment", ns)
lines = al.findall("./l:CoordGeom/l:Line", ns)
pts = []
for i, ln in enumerate(lines):
    n, e = map(float, ln.find("l:Start", ns).text.split())
    if i == 0: pts.append((e, n))
    n, e = map(float, ln.find("l:End", ns).text.split())
    pts.append((e, n))
pvis = [tuple(map(float, p.text.split())) for p in al.findall(".//l:PVI", ns)]
sta0 = float(al.get("staStart"))
f = ifcopenshell.file(schema="IFC4X3_ADD2")
f.createIfcProject(ifcopenshell.guid.new(), Name="p")
vp = [(s - sta0, z) for s, z in pvis]
a = A.create_by_pi_method(f, "axis", pts, [0.0] * (len(pts) - 2), vp, [0.0] * (len(vp) - 2))
A.create_representation(f, a)
c = A.get_curve(a)
out = []
for d in json.loads(sys.argv[2]):
    m = evaluate_representation(c, d)
    out.append([float(v) for v in m[3, :3]])
print(json.dumps(out))
"#;

#[test]
fn ifcopenshell_lays_out_the_written_landxml_as_this_tool_reads_it() {
    if !support::python("ifcopenshell") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let truth = curved_graded(30.0);
    let profile = Profile::Arch(ArchParams::PAPER);
    write_las(&d.path().join("s.las"), &scan(&truth, &profile, 23));
    let o = axis(d.path(), &["--scan", "s.las", "--out", "axis.csv", "--landxml", "axis.xml", "--start-station", "500"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let xml = d.path().join("axis.xml");
    let ours = read_alignment(&xml, None, None).unwrap().alignment;
    let along: Vec<Real> = (0..).map(|k| 0.5 * k as Real).take_while(|s| *s <= ours.end() - ours.start()).collect();
    let out = Command::new("python3").args(["-c", IFC_SCRIPT, xml.to_str().unwrap(), &serde_json::to_string(&along).unwrap()]).output().unwrap();
    assert!(out.status.success(), "IfcOpenShell: {}", String::from_utf8_lossy(&out.stderr));
    let theirs: Vec<[Real; 3]> = serde_json::from_slice(&out.stdout).unwrap();
    let mut worst = 0.0f64;
    for (s, q) in along.iter().zip(&theirs) {
        let p = ours.position(ours.start() + s).unwrap();
        worst = worst.max((p - Point3::from(*q)).norm());
    }
    eprintln!("IfcOpenShell vs tunnelscan on the written LandXML: worst {worst:.2e} m at {} points", along.len());
    assert!(worst < 1e-3, "{worst}");
}
