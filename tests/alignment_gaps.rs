//! Design files as software writes them (issue 22, item 2): consecutive
//! elements that do not meet exactly. A line, then a clothoid whose given
//! start direction is turned 3.4e-4 rad from the line's (a Civil 3D export),
//! then an arc whose given start point is 0.53 m from the clothoid's end and
//! whose radius (355 m) is not the clothoid's end radius (350 m: a buildingSMART
//! validation file), then a line. THIS test computes every element from its own
//! given start point and direction (closed forms for the lines and the arc,
//! composite Simpson quadrature of the clothoid's direction), writes the
//! alignment as LandXML and as IFC 4.3, and checks that tunnelscan reads both
//! with a warning per discontinuity and follows each element within 1 mm
//! (outside the 1 mm bridge of station before the gap), that IfcOpenShell's
//! evaluation of the IFC file agrees within 1 mm, that `--strict` refuses
//! them with the strict message and writes nothing, and that a gap longer
//! than its element is still an error naming it.

mod support;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tunnelscan::io::alignment::{read_alignment, read_alignment_with, Continuity};
use tunnelscan::alignment::design::GAP_BRIDGE;

const X0: f64 = 2_500_000.0;
const Y0: f64 = 6_700_000.0;
const THETA0: f64 = 0.7;
const STA0: f64 = 1000.0;
/// The clothoid's end radius and the arc's (signed, − = right turn).
const R_SPIRAL: f64 = -350.0;
const R_ARC: f64 = -355.0;
/// Lengths of the line, clothoid, arc and line.
const LENGTHS: [f64; 4] = [80.0, 60.0, 120.0, 100.0];
const TOTAL: f64 = 360.0;
/// Where the gap of the planted file points (radians from +x).
const GAP_HEADING: f64 = 2.0;
/// z = 50 + 1 % of the distance along.
const Z0: f64 = 50.0;
const GRADE: f64 = 0.01;

/// The planted discontinuities: the clothoid's kink, the arc's gap.
#[derive(Clone, Copy)]
struct Plant {
    kink: f64,
    gap: f64,
}
const BOTH: Plant = Plant { kink: 3.4e-4, gap: 0.53 };

/// `∫₀ᵗ (cos θ, sin θ)` of the clothoid from direction `th0` (curvature 0 to
/// 1/R_SPIRAL over 60 m), composite Simpson on 2000 panels.
fn simpson(th0: f64, t: f64) -> (f64, f64) {
    let n = 2000;
    let h = t / n as f64;
    let (mut x, mut y) = (0.0, 0.0);
    for k in 0..=n {
        let w = if k == 0 || k == n { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 };
        let a = spiral_theta(th0, k as f64 * h);
        x += w * a.cos();
        y += w * a.sin();
    }
    (x * h / 3.0, y * h / 3.0)
}

fn spiral_theta(th0: f64, t: f64) -> f64 {
    th0 + t * t / (2.0 * LENGTHS[1] * R_SPIRAL)
}

/// Position and direction at arc length `t` of element `i` from its given
/// start `(x, y, θ)`: closed forms, Simpson for the clothoid.
fn element(i: usize, (x, y, th): (f64, f64, f64), t: f64) -> (f64, f64, f64) {
    match i {
        1 => {
            let (dx, dy) = simpson(th, t);
            (x + dx, y + dy, spiral_theta(th, t))
        }
        2 => {
            // Centre R·(−sin θ, cos θ) from the start; the point at t is
            // centre + R·(sin(θ + t/R), −cos(θ + t/R)).
            let (cx, cy) = (x - R_ARC * th.sin(), y + R_ARC * th.cos());
            let a = th + t / R_ARC;
            (cx + R_ARC * a.sin(), cy - R_ARC * a.cos(), a)
        }
        _ => (x + t * th.cos(), y + t * th.sin(), th),
    }
}

/// The given start `(x, y, θ)` of each element, and the end of the last.
fn starts(p: Plant) -> Vec<(f64, f64, f64)> {
    let line = (X0, Y0, THETA0);
    let e0 = element(0, line, LENGTHS[0]);
    let spiral = (e0.0, e0.1, e0.2 + p.kink);
    let e1 = element(1, spiral, LENGTHS[1]);
    let arc = (e1.0 + p.gap * GAP_HEADING.cos(), e1.1 + p.gap * GAP_HEADING.sin(), e1.2);
    let last = element(2, arc, LENGTHS[2]);
    let end = element(3, last, LENGTHS[3]);
    vec![line, spiral, arc, last, end]
}

/// The truth at distance `d` along (station `STA0 + d`): each element from
/// its own start, the one starting at a boundary taken there.
fn truth(p: Plant, d: f64) -> [f64; 3] {
    let s = starts(p);
    let mut acc = 0.0;
    for (i, &l) in LENGTHS.iter().enumerate() {
        if d < acc + l || i == 3 {
            let (x, y, _) = element(i, s[i], d - acc);
            return [x, y, Z0 + GRADE * d];
        }
        acc += l;
    }
    unreachable!()
}

fn landxml(p: Plant) -> String {
    let s = starts(p);
    let f = |v: f64| format!("{v:.9}");
    let pt = |q: (f64, f64, f64)| format!("{} {}", f(q.1), f(q.0));
    let arc = s[2];
    let centre = (arc.0 - R_ARC * arc.2.sin(), arc.1 + R_ARC * arc.2.cos(), 0.0);
    let geom = format!(
        "<Line><Start>{}</Start><End>{}</End></Line>\n\
         <Spiral length=\"60\" radiusStart=\"INF\" radiusEnd=\"350\" rot=\"cw\" spiType=\"clothoid\"><Start>{}</Start><End>{}</End></Spiral>\n\
         <Curve rot=\"cw\" crvType=\"arc\" length=\"120\" radius=\"355\"><Start>{}</Start><Center>{}</Center><End>{}</End></Curve>\n\
         <Line><Start>{}</Start><End>{}</End></Line>\n",
        pt(s[0]),
        pt(element(0, s[0], LENGTHS[0])),
        pt(s[1]),
        pt(element(1, s[1], LENGTHS[1])),
        pt(arc),
        pt(centre),
        pt(element(2, arc, LENGTHS[2])),
        pt(s[3]),
        pt(s[4]),
    );
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<LandXML xmlns=\"http://www.landxml.org/schema/LandXML-1.2\" version=\"1.2\">\n\
         <Units><Metric linearUnit=\"meter\" angularUnit=\"radians\" directionUnit=\"radians\"/></Units>\n<Alignments>\n\
         <Alignment name=\"Gapped\" staStart=\"{STA0}\">\n<CoordGeom>\n{geom}</CoordGeom>\n\
         <Profile><ProfAlign name=\"FG\"><PVI>{STA0} {Z0}</PVI><PVI>{} {}</PVI></ProfAlign></Profile>\n\
         </Alignment>\n</Alignments>\n</LandXML>\n",
        STA0 + TOTAL,
        Z0 + GRADE * TOTAL
    )
}

fn ifc(p: Plant) -> String {
    let s = starts(p);
    let mut data = format!(
        "#1=IFCPROJECT('0p',$,'P',$,$,$,$,$,#2);\n#2=IFCUNITASSIGNMENT((#3,#4));\n\
         #3=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n#4=IFCSIUNIT(*,.PLANEANGLEUNIT.,$,.RADIAN.);\n\
         #10=IFCALIGNMENT('0a',$,'Gapped',$,$,$,$,$);\n#11=IFCALIGNMENTHORIZONTAL('0h',$,$,$,$,$,$);\n\
         #12=IFCALIGNMENTVERTICAL('0v',$,$,$,$,$,$);\n#13=IFCRELNESTS('0n',$,$,$,#10,(#11,#12,#14));\n\
         #14=IFCREFERENT('0r',$,'Start',$,$,$,$,.STATION.);\n#15=IFCPROPERTYSET('0s',$,'Pset_Stationing',$,(#16));\n\
         #16=IFCPROPERTYSINGLEVALUE('Station',$,IFCLENGTHMEASURE({STA0:E}),$);\n#17=IFCRELDEFINESBYPROPERTIES('0d',$,$,$,(#14),#15);\n"
    );
    let kinds = [("LINE", "0.", "0."), ("CLOTHOID", "0.", "-3.5E2"), ("CIRCULARARC", "-3.55E2", "-3.55E2"), ("LINE", "0.", "0."), ("LINE", "0.", "0.")];
    let mut h = Vec::new();
    for (i, &(t, r0, r1)) in kinds.iter().enumerate() {
        let (x, y, th) = s[i];
        let l = LENGTHS.get(i).copied().unwrap_or(0.0);
        data += &format!(
            "#{}=IFCCARTESIANPOINT(({x:E},{y:E}));\n#{}=IFCALIGNMENTHORIZONTALSEGMENT($,$,#{},{th:.15E},{r0},{r1},{l:E},$,.{t}.);\n#{}=IFCALIGNMENTSEGMENT('h{i}',$,'H{i}',$,$,$,$,#{});\n",
            100 + i,
            200 + i,
            100 + i,
            300 + i,
            200 + i
        );
        h.push(format!("#{}", 300 + i));
    }
    data += &format!("#20=IFCRELNESTS('0nh',$,$,$,#11,({}));\n", h.join(","));
    data += &format!(
        "#400=IFCALIGNMENTVERTICALSEGMENT($,$,0.,{TOTAL:E},{Z0:E},{GRADE:E},{GRADE:E},$,.CONSTANTGRADIENT.);\n\
         #500=IFCALIGNMENTSEGMENT('v0',$,'V0',$,$,$,$,#400);\n\
         #401=IFCALIGNMENTVERTICALSEGMENT($,$,{TOTAL:E},0.,{:E},{GRADE:E},{GRADE:E},$,.CONSTANTGRADIENT.);\n\
         #501=IFCALIGNMENTSEGMENT('v1',$,'V1',$,$,$,$,#401);\n#21=IFCRELNESTS('0nv',$,$,$,#12,(#500,#501));\n",
        Z0 + GRADE * TOTAL
    );
    format!(
        "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [Alignment-basedView]'),'2;1');\n\
         FILE_NAME('t.ifc','2026-12-21T00:00:00',(''),(''),'','','');\nFILE_SCHEMA(('IFC4X3_ADD2'));\nENDSEC;\nDATA;\n{data}ENDSEC;\nEND-ISO-10303-21;\n"
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

/// Distances along at which the truth is compared: every 0.25 m, the ends of
/// the bridge before the gap, and the boundaries themselves; not inside the
/// bridge, where the centreline goes from the one end to the other.
fn samples() -> Vec<f64> {
    let gap_at = LENGTHS[0] + LENGTHS[1];
    let mut d: Vec<f64> = (0..=1440).map(|k| k as f64 * 0.25).filter(|&d| !(d > gap_at - GAP_BRIDGE && d < gap_at)).collect();
    d.extend([gap_at - GAP_BRIDGE, 80.0, 80.0 + 1e-6, gap_at, 260.0]);
    d
}

#[test]
fn planted_gaps_and_kinks_load_with_their_discontinuities_and_follow_each_element() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [("gapped.xml", landxml(BOTH)), ("gapped.ifc", ifc(BOTH))] {
        let path = write(dir.path(), name, &text);
        let imported = read_alignment(&path, None, None).unwrap();
        let layout = imported.layout.as_ref().unwrap();
        let d = layout.discontinuities();
        assert_eq!(d.len(), 2, "{name}: {d:?}");
        // The clothoid: turned by the kink, starting where the line ends.
        assert!((d[0].station - 1080.0).abs() < 1e-9 && d[0].segment == 2, "{name}: {}", d[0]);
        assert!((d[0].kink - 3.4e-4).abs() < 1e-9 && d[0].gap < 1e-6, "{name}: {}", d[0]);
        // The arc: 0.53 m off, at a radius 355 m after a clothoid ending at 350 m.
        assert!((d[1].station - 1140.0).abs() < 1e-9 && d[1].segment == 3, "{name}: {}", d[1]);
        assert!((d[1].gap - 0.53).abs() < 1e-6 && d[1].kink.abs() < 1e-9, "{name}: {}", d[1]);
        assert!(d[1].curvature_break && (d[1].curvature_jump - (1.0 / R_ARC - 1.0 / R_SPIRAL)).abs() < 1e-9, "{name}: {}", d[1]);
        let a = &imported.alignment;
        assert!((a.start() - STA0).abs() < 1e-9 && (a.end() - STA0 - TOTAL).abs() < 1e-6, "{name}: {} .. {}", a.start(), a.end());
        let mut worst = 0.0f64;
        for d in samples() {
            let q = a.position((STA0 + d).min(a.end())).unwrap();
            let t = truth(BOTH, d);
            worst = worst.max(((q.x - t[0]).powi(2) + (q.y - t[1]).powi(2) + (q.z - t[2]).powi(2)).sqrt());
        }
        eprintln!("{name}: worst distance to the per-element truth {worst:.3e} m");
        assert!(worst < 1e-3, "{name}: {worst}");
        // The strict reading refuses the file on its first discontinuity.
        let e = read_alignment_with(&path, None, None, Continuity::Strict).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("segment 2") && e.contains("by 3.400e-4 rad > 0.0001 rad"), "{e}");
    }
}

#[test]
fn the_alignment_command_warns_lists_them_and_strict_refuses() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [("gapped.xml", landxml(BOTH)), ("gapped.ifc", ifc(BOTH))] {
        let path = write(dir.path(), name, &text);
        let p = path.to_str().unwrap();
        let out = tunnelscan(&["alignment", p]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{name}: {err}");
        assert!(err.contains("warning") && err.contains(name) && err.contains("segment 2") && err.contains("kink 3.400e-4 rad"), "{err}");
        assert!(err.contains("segment 3") && err.contains("gap 0.5300 m") && err.contains("curvature jump"), "{err}");
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        let d = v["discontinuities"].as_array().unwrap();
        assert_eq!(d.len(), 2, "{v}");
        assert!((d[0]["station"].as_f64().unwrap() - 1080.0).abs() < 1e-9 && (d[0]["kink"].as_f64().unwrap() - 3.4e-4).abs() < 1e-9);
        assert!((d[1]["station"].as_f64().unwrap() - 1140.0).abs() < 1e-9 && (d[1]["gap"].as_f64().unwrap() - 0.53).abs() < 1e-6);
        assert_eq!(d[1]["segment"], 3);
        // Stations stay the file's chainage.
        let h = v["horizontal"].as_array().unwrap();
        assert!((h[2]["start_station"].as_f64().unwrap() - 1140.0).abs() < 1e-9);
        // Every command reading a centreline takes the lenient default and --strict.
        let m = dir.path().join(format!("{name}.ply"));
        let ok = tunnelscan(&["model", "--alignment", p, "--out", m.to_str().unwrap()]);
        assert!(ok.status.success() && m.exists(), "{}", String::from_utf8_lossy(&ok.stderr));
        std::fs::remove_file(&m).unwrap();
        for args in [vec!["alignment", p, "--strict"], vec!["model", "--alignment", p, "--strict", "--out", m.to_str().unwrap()]] {
            let out = tunnelscan(&args);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
            assert!(err.contains("segment 2") && err.contains("start direction") && err.contains("by 3.400e-4 rad > 0.0001 rad"), "{err}");
            assert!(out.stdout.is_empty() && !m.exists(), "{args:?}");
        }
    }
    // A gap alone: the strict message is the start-point check's.
    let path = write(dir.path(), "gap.ifc", &ifc(Plant { kink: 0.0, gap: 0.53 }));
    let out = tunnelscan(&["alignment", path.to_str().unwrap(), "--strict"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("segment 3 (#202 `H2`) start") && err.contains("does not meet the end of segment 2") && err.contains("gap 0.5300 m > 0.001 m"), "{err}");
}

#[test]
fn a_gap_longer_than_its_element_is_still_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let far = Plant { kink: 0.0, gap: 130.0 };
    for (name, text, element) in [("far.xml", landxml(far), "segment 3 (<Curve>, line"), ("far.ifc", ifc(far), "segment 3 (#202 `H2`) start")] {
        let path = write(dir.path(), name, &text);
        let m = dir.path().join(format!("{name}.ply"));
        let out = tunnelscan(&["model", "--alignment", path.to_str().unwrap(), "--out", m.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(element) && err.contains("130.0000 m") && err.contains("own length 120 m"), "{name}: {err}");
        assert!(!m.exists());
    }
}

const SCRIPT: &str = r#"
import json, sys
import ifcopenshell
import ifcopenshell.api.alignment as A
from ifcopenshell.api.alignment.util import evaluate_representation
f = ifcopenshell.open(sys.argv[1])
al = f.by_type("IfcAlignment")[0]
A.create_representation(f, al)
c = A.get_curve(al)
print(json.dumps([[float(v) for v in evaluate_representation(c, d)[3, :3]] for d in json.loads(sys.argv[2])]))
"#;

#[test]
fn ifcopenshell_evaluates_the_planted_ifc_file_as_tunnelscan_does() {
    if !support::python("ifcopenshell") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "gapped.ifc", &ifc(BOTH));
    let a = read_alignment(&path, None, None).unwrap().alignment;
    // Off the boundaries, where the two evaluations may take either side.
    let along: Vec<f64> = samples().into_iter().filter(|d| [80.0, 140.0, 260.0].iter().all(|b| (d - b).abs() > 0.01)).collect();
    let out = Command::new("python3")
        .args(["-c", SCRIPT, path.to_str().unwrap(), &serde_json::to_string(&along).unwrap()])
        .output()
        .expect("run python3");
    assert!(out.status.success(), "IfcOpenShell: {}", String::from_utf8_lossy(&out.stderr));
    let points: Vec<[f64; 3]> = serde_json::from_slice(&out.stdout).unwrap();
    let (mut worst, mut worst_truth) = (0.0f64, 0.0f64);
    for (d, p) in along.iter().zip(&points) {
        let q = a.position(STA0 + d).unwrap();
        worst = worst.max(((q.x - p[0]).powi(2) + (q.y - p[1]).powi(2) + (q.z - p[2]).powi(2)).sqrt());
        let t = truth(BOTH, *d);
        worst_truth = worst_truth.max(((t[0] - p[0]).powi(2) + (t[1] - p[1]).powi(2)).sqrt());
    }
    eprintln!("IfcOpenShell vs tunnelscan: worst {worst:.3e} m; vs this test's truth {worst_truth:.3e} m over {} distances", along.len());
    assert!(worst < 1e-3 && worst_truth < 1e-3, "{worst} {worst_truth}");
}
