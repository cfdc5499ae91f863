//! Real IFC 4.3 alignments (tests/data/alignment, buildingSMART, MIT) read by
//! tunnelscan against IfcOpenShell's evaluation of the same layouts: the
//! `IfcGradientCurve` that `ifcopenshell.api.alignment.create_representation`
//! builds from each file's horizontal and vertical layout (the file's own
//! geometry and its cant dropped; alb012's embedded curve is up to 5 mm off
//! its own layout in z), evaluated by
//! `ifcopenshell.api.alignment.util.evaluate_representation` at every 2 m of
//! distance along: within 1 mm in x, y and z.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use tunnelscan::io::alignment::read_alignment;

const SCRIPT: &str = r#"
import json, sys
import ifcopenshell
import ifcopenshell.api.alignment as A
from ifcopenshell.api.alignment.util import evaluate_representation
f = ifcopenshell.open(sys.argv[1])
al = f.by_type("IfcAlignment")[0]
# IfcOpenShell's own geometry of the layout, not the file's (alb012's embedded
# IfcGradientCurve is up to 5 mm off its own layout in z); without cant.
al.Representation = None
for seg in f.by_type("IfcAlignmentSegment"):
    seg.Representation = None
for rel in al.IsNestedBy:
    rel.RelatedObjects = [o for o in rel.RelatedObjects if not o.is_a("IfcAlignmentCant")]
A.create_representation(f, al)
c = A.get_curve(al)
out = []
for d in json.loads(sys.argv[2]):
    m = evaluate_representation(c, d)
    out.append([float(v) for v in m[3, :3]])
print(json.dumps({"start": A.get_alignment_start_station(f, al), "points": out}))
"#;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/alignment").join(name)
}

/// Worst |Δx|, |Δy|, |Δz| between tunnelscan and IfcOpenShell on `file`.
fn compare(file: &str) -> [f64; 3] {
    let path = data(file);
    let imported = read_alignment(&path, None, None).unwrap();
    let a = &imported.alignment;
    let n = ((a.end() - a.start()) / 2.0).floor() as usize;
    let along: Vec<f64> = (0..=n).map(|k| 2.0 * k as f64).chain([a.end() - a.start()]).collect();
    let out = Command::new("python3")
        .args(["-c", SCRIPT, path.to_str().unwrap(), &serde_json::to_string(&along).unwrap()])
        .output()
        .expect("run python3");
    assert!(out.status.success(), "IfcOpenShell: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let start = v["start"].as_f64().unwrap();
    assert!((start - a.start()).abs() < 1e-9, "{file}: start station {start} vs {}", a.start());
    let mut worst = [0.0f64; 3];
    for (d, p) in along.iter().zip(v["points"].as_array().unwrap()) {
        let q = a.position(a.start() + d).unwrap();
        for (k, c) in [q.x, q.y, q.z].iter().enumerate() {
            worst[k] = worst[k].max((c - p[k].as_f64().unwrap()).abs());
        }
    }
    eprintln!("{file}: {} stations, worst |dx| {:.2e} |dy| {:.2e} |dz| {:.2e} m", along.len(), worst[0], worst[1], worst[2]);
    worst
}

#[test]
fn real_ifc_alignments_agree_with_ifcopenshell_within_a_millimetre() {
    if !support::python("ifcopenshell") {
        return;
    }
    for file in [
        "pass-als010-business_logic_only.ifc",
        "pass-als016-scenario01-metric_continuous.ifc",
        "pass-alb012-correct_radius_parabolic_curve_type.ifc",
    ] {
        let w = compare(file);
        assert!(w.iter().all(|&e| e < 1e-3), "{file}: {w:?}");
    }
}

#[test]
fn real_files_read_with_their_start_station_crs_and_errors() {
    let a = read_alignment(&data("pass-alb012-correct_radius_parabolic_curve_type.ifc"), None, None).unwrap();
    assert_eq!(a.alignment.start(), 3048.0);
    let layout = a.layout.unwrap();
    assert_eq!(layout.vertical().len(), 9);
    let b = read_alignment(&data("pass-als010-business_logic_only.ifc"), None, None).unwrap();
    assert_eq!(b.info.crs.as_deref(), Some("EPSG:3065"));
    assert_eq!(b.layout.unwrap().horizontal().len(), 9);
    let e = read_alignment(&data("pass-alb022-helmert_curve.ifc"), None, None).unwrap_err().to_string();
    assert!(e.contains("#29=IFCALIGNMENTHORIZONTALSEGMENT") && e.contains("HELMERTCURVE"), "{e}");
    let e = read_alignment(&data("pass-als016-scenario01-imperial_continuous.ifc"), None, None).unwrap_err().to_string();
    assert!(e.contains("inconsistent units") && e.contains("degree"), "{e}");
}
