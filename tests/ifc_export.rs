//! `tunnelscan model --out M.ifc` read back by IfcOpenShell (an independent
//! IFC implementation): schema, spatial structure, one alignment, one
//! element per unit, closed face sets, volume computed in Python from the
//! face sets against the model's, property values, georeferenced precision,
//! and IfcOpenShell's schema validation.

mod support;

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

/// Piles on a 150 m radius curve with a 2 % grade, at georeferenced
/// coordinates (x ≈ 500 000, y ≈ 4 000 000), written with all digits.
fn curved_piles(dir: &Path) -> (PathBuf, Vec<[f64; 4]>) {
    let piles: Vec<[f64; 4]> = (0..=6)
        .map(|k| {
            let s = 20.0 * k as f64;
            let th = s / 150.0;
            [s, 500_000.123 + 150.0 * th.sin(), 4_000_000.456 + 150.0 * (1.0 - th.cos()), 300.0 + 0.02 * s]
        })
        .collect();
    let mut text = String::from("station,x,y,z\n");
    for p in &piles {
        text.push_str(&format!("{:?},{:?},{:?},{:?}\n", p[0], p[1], p[2], p[3]));
    }
    let path = dir.join("piles.csv");
    std::fs::write(&path, text).unwrap();
    (path, piles)
}

/// Reads the IFC with IfcOpenShell and prints what it finds as JSON. Volumes
/// are computed here from the face sets' own coordinates and indices
/// (divergence theorem), closure from their edges; world coordinates from
/// IfcOpenShell's placement utility.
const CHECK: &str = r#"
import json, sys
import numpy as np
import ifcopenshell, ifcopenshell.geom, ifcopenshell.util.placement, ifcopenshell.util.element, ifcopenshell.validate
import ifcopenshell.ifcopenshell_wrapper as W

f = ifcopenshell.open(sys.argv[1])
out = {"schema": f.schema_identifier}
out["alignments"] = len(f.by_type("IfcAlignment"))
out["projects"] = len(f.by_type("IfcProject"))
out["sites"] = len(f.by_type("IfcSite"))
out["facilities"] = [x.ObjectType for x in f.by_type("IfcFacility")]
units = sorted(f.by_type("IfcBuiltElement"), key=lambda e: int(e.Tag))
out["elements"] = len(units)
out["contained"] = all(
    e.ContainedInStructure and e.ContainedInStructure[0].RelatingStructure.is_a("IfcFacility") for e in units)
volume, closed, props, first_world = 0.0, True, [], None
for e in units:
    reps = [r for r in e.Representation.Representations if r.RepresentationIdentifier == "Body"]
    (fs,) = reps[0].Items
    assert fs.is_a("IfcTriangulatedFaceSet")
    pts = np.array(fs.Coordinates.CoordList, dtype=float)
    tri = np.array(fs.CoordIndex, dtype=int) - 1
    edges = {}
    for t in tri:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            k = (min(a, b), max(a, b))
            edges[k] = edges.get(k, 0) + 1
    closed = closed and bool(fs.Closed) and all(n == 2 for n in edges.values())
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    volume += float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    m = ifcopenshell.util.placement.get_local_placement(e.ObjectPlacement)
    world = (m[:3, :3] @ pts.T).T + m[:3, 3]
    if first_world is None:
        first_world = world.tolist()
    props.append(ifcopenshell.util.element.get_psets(e).get("Tunnelscan_LiningUnit", {}))
out["volume"] = volume
out["closed"] = closed
out["props"] = [{k: v for k, v in p.items() if k != "id"} for p in props]
out["first_unit_world"] = first_world
al = f.by_type("IfcAlignment")[0]
(rep,) = al.Representation.Representations
(curve,) = rep.Items
m = ifcopenshell.util.placement.get_local_placement(al.ObjectPlacement)
axis = np.array(curve.Points.CoordList, dtype=float)
out["axis_type"] = [curve.is_a(), rep.RepresentationIdentifier, rep.RepresentationType]
out["axis_world"] = ((m[:3, :3] @ axis.T).T + m[:3, 3]).tolist()
settings = ifcopenshell.geom.settings()
settings.set("use-world-coords", True)
settings.set("dimensionality", W.CURVES_SURFACES_AND_SOLIDS)
shape = ifcopenshell.geom.create_shape(settings, al)
out["axis_kernel"] = np.array(shape.geometry.verts, dtype=float).reshape(-1, 3).tolist()
out["aggregated_by_project"] = any(r.RelatingObject.is_a("IfcProject") for r in al.Decomposes)
out["positions"] = sum(len(r.RelatedProducts) for r in al.Positions)
log = ifcopenshell.validate.json_logger()
ifcopenshell.validate.validate(f, log)
out["validation"] = [str(s.get("message", s))[:300] for s in log.statements]
print(json.dumps(out))
"#;

fn check(ifc: &Path) -> Value {
    let out = Command::new("python3").arg("-c").arg(CHECK).arg(ifc).output().expect("run python3");
    assert!(out.status.success(), "IfcOpenShell check failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("checker prints JSON")
}

#[test]
fn ifc_export_opens_in_ifcopenshell_with_one_closed_element_per_unit() {
    if !support::python("numpy, ifcopenshell, ifcopenshell.validate") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (piles, pile_xyz) = curved_piles(d.path());
    let ifc = d.path().join("tunnel.ifc");
    let ply = d.path().join("tunnel.ply");
    let p = piles.to_str().unwrap();
    let v = json(&tunnelscan(&["model", "--piles", p, "--unit-length", "5", "--out", ifc.to_str().unwrap()]));
    json(&tunnelscan(&["model", "--piles", p, "--unit-length", "5", "--out", ply.to_str().unwrap()]));
    let r = check(&ifc);

    assert_eq!(r["schema"], "IFC4X3_ADD2");
    assert_eq!((r["projects"].as_u64(), r["sites"].as_u64()), (Some(1), Some(1)));
    assert_eq!(r["facilities"], serde_json::json!(["TUNNEL"]));
    assert_eq!(r["alignments"], 1);
    assert_eq!(r["aggregated_by_project"], true);
    assert_eq!(r["axis_type"], serde_json::json!(["IfcIndexedPolyCurve", "Axis", "Curve3D"]));
    // 120 m in 5 m units.
    assert_eq!(v["units"], 24);
    assert_eq!(r["elements"], 24);
    assert_eq!(r["positions"], 24);
    assert_eq!(r["contained"], true);
    assert_eq!(r["closed"], true, "every edge of every face set is shared by exactly two triangles");

    let (ifc_volume, model_volume) = (r["volume"].as_f64().unwrap(), v["volume"].as_f64().unwrap());
    assert!((ifc_volume - model_volume).abs() / model_volume < 1e-3, "IFC {ifc_volume} vs model {model_volume}");
    // And both near the closed form: lining area × length (the curve is gentle).
    let exact = 4.880_105_975_943_628 * 120.0;
    assert!((ifc_volume - exact).abs() / exact < 5e-3, "{ifc_volume} vs {exact}");

    for (k, p) in r["props"].as_array().unwrap().iter().enumerate() {
        assert_eq!(p["UnitIndex"], k as u64, "{p}");
        assert_eq!(p["StationStart"].as_f64(), Some(5.0 * k as f64), "{p}");
        assert_eq!(p["StationEnd"].as_f64(), Some(5.0 * (k + 1) as f64), "{p}");
        assert_eq!(p["ProfileKind"], "StraightWallArch");
        assert_eq!(p["WallHeight"].as_f64(), Some(1.56));
        assert_eq!(p["ArchRadius"].as_f64(), Some(4.2));
        assert_eq!(p["RoadWidth"].as_f64(), Some(7.0));
        assert_eq!(p["LiningThickness"].as_f64(), Some(0.2));
        assert!((p["LiningArea"].as_f64().unwrap() - 4.880_105_975_943_628).abs() < 1e-12);
    }

    // Georeferenced precision: every pile is a vertex of the alignment axis
    // in IfcOpenShell's world coordinates, and the first unit's vertices are
    // the swept mesh's, both far below a millimetre.
    let axis: Vec<Vec<f64>> = serde_json::from_value(r["axis_world"].clone()).unwrap();
    for p in &pile_xyz {
        let best = axis.iter().map(|q| ((q[0] - p[1]).powi(2) + (q[1] - p[2]).powi(2) + (q[2] - p[3]).powi(2)).sqrt()).fold(f64::MAX, f64::min);
        assert!(best < 1e-6, "pile {p:?} is {best} m from the axis vertices");
    }
    // IfcOpenShell's geometry kernel evaluates the axis to the same points.
    let kernel: Vec<Vec<f64>> = serde_json::from_value(r["axis_kernel"].clone()).unwrap();
    assert_eq!(kernel.len(), axis.len());
    for (k, a) in kernel.iter().zip(&axis) {
        let d = ((k[0] - a[0]).powi(2) + (k[1] - a[1]).powi(2) + (k[2] - a[2]).powi(2)).sqrt();
        assert!(d < 1e-6, "kernel axis vertex {k:?} vs {a:?}");
    }
    let mesh = tunnelscan::io::mesh::read_mesh(&ply).unwrap();
    let first: Vec<Vec<f64>> = serde_json::from_value(r["first_unit_world"].clone()).unwrap();
    let worst = first
        .iter()
        .zip(&mesh.vertices)
        .map(|(q, p)| ((q[0] - p.x).powi(2) + (q[1] - p.y).powi(2) + (q[2] - p.z).powi(2)).sqrt())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "first unit's vertices are {worst} m from the mesh");

    assert_eq!(r["validation"], serde_json::json!([]), "ifcopenshell.validate");
}

#[test]
fn circle_tunnel_exports_closed_annular_units_with_the_circle_properties() {
    if !support::python("numpy, ifcopenshell, ifcopenshell.validate") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (piles, _) = curved_piles(d.path());
    let profile = d.path().join("circle.toml");
    std::fs::write(&profile, "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ncentre_height = 0.1\ninvert = -1.9\n").unwrap();
    let ifc = d.path().join("shield.ifc");
    let v = json(&tunnelscan(&["model", "--piles", piles.to_str().unwrap(), "--profile", profile.to_str().unwrap(), "--out", ifc.to_str().unwrap()]));
    let r = check(&ifc);
    assert_eq!(r["elements"], 24);
    assert_eq!(r["closed"], true, "every edge of every face set is shared by exactly two triangles");
    let (ifc_volume, model_volume) = (r["volume"].as_f64().unwrap(), v["volume"].as_f64().unwrap());
    assert!((ifc_volume - model_volume).abs() / model_volume < 1e-3, "IFC {ifc_volume} vs model {model_volume}");
    // The annulus π((R + d)² − R²) × 120 m, to the chords and the gentle curve.
    let area = std::f64::consts::PI * (3.05f64 * 3.05 - 2.75 * 2.75);
    assert!((ifc_volume - area * 120.0).abs() / (area * 120.0) < 5e-3, "{ifc_volume} vs {}", area * 120.0);
    for p in r["props"].as_array().unwrap() {
        assert_eq!(p["ProfileKind"], "Circle");
        assert_eq!(p["Radius"].as_f64(), Some(2.75));
        assert_eq!(p["LiningThickness"].as_f64(), Some(0.3));
        assert_eq!(p["CentreHeight"].as_f64(), Some(0.1));
        assert_eq!(p["TrackBedHeight"].as_f64(), Some(-1.9));
        assert!((p["LiningArea"].as_f64().unwrap() - area).abs() < 1e-12, "{p}");
    }
    assert_eq!(r["validation"], serde_json::json!([]), "ifcopenshell.validate");
}

#[test]
fn failed_ifc_export_leaves_no_file() {
    let d = tempfile::tempdir().unwrap();
    let (piles, _) = curved_piles(d.path());
    let wide = d.path().join("wide.toml");
    std::fs::write(&wide, "road_width = 8.5\n").unwrap();
    let ifc = d.path().join("m.ifc");
    let r = tunnelscan(&["model", "--piles", piles.to_str().unwrap(), "--profile", wide.to_str().unwrap(), "--out", ifc.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("road_width"));
    let bad_ext = d.path().join("m.stl");
    let r = tunnelscan(&["model", "--piles", piles.to_str().unwrap(), "--out", bad_ext.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains(".obj, .ply or .ifc"));
    let missing_dir = d.path().join("no/such/dir/m.ifc");
    let r = tunnelscan(&["model", "--piles", piles.to_str().unwrap(), "--out", missing_dir.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(1));
    let names: Vec<String> = std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!names.iter().any(|n| n.ends_with(".ifc") || n.contains(".tmp-")), "{names:?}");
}

/// Rebuilds the geometry of the exported layout with IfcOpenShell's own
/// alignment API (`create_representation`: an `IfcGradientCurve` from the
/// business logic alone), evaluates it with its geometry kernel, and measures
/// how far the axis we wrote lies from it.
const LAYOUT_CHECK: &str = r#"
import json, sys
import numpy as np
import ifcopenshell, ifcopenshell.api.alignment as A, ifcopenshell.geom, ifcopenshell.validate
import ifcopenshell.ifcopenshell_wrapper as W
f = ifcopenshell.open(sys.argv[1])
log = ifcopenshell.validate.json_logger()
ifcopenshell.validate.validate(f, log)
al = f.by_type("IfcAlignment")[0]
(rep,) = al.Representation.Representations
ours = np.array(rep.Items[0].Points.CoordList, dtype=float)
segments = [len(A.get_layout_segments(l)) for l in A.get_alignment_layouts(al)]
al.Representation = None
A.create_representation(f, al)
s = ifcopenshell.geom.settings()
s.set("dimensionality", W.CURVES_SURFACES_AND_SOLIDS)
curve = next(r.Items[0] for r in al.Representation.Representations if r.RepresentationIdentifier == "Axis")
theirs = np.array(ifcopenshell.geom.create_shape(s, curve).verts, dtype=float).reshape(-1, 3)
a, ab = theirs[:-1], theirs[1:] - theirs[:-1]
l2 = np.maximum((ab * ab).sum(1), 1e-300)
worst = 0.0
for p in ours:
    t = np.clip(((p - a) * ab).sum(1) / l2, 0.0, 1.0)
    worst = max(worst, float(np.sqrt((((a + ab * t[:, None]) - p) ** 2).sum(1)).min()))
print(json.dumps({"curve": curve.is_a(), "segments": segments, "worst": worst, "start_station": A.get_alignment_start_station(f, al),
                  "validation": [str(x.get("message", x))[:300] for x in log.statements]}))
"#;

/// The layout JSON of `tunnelscan alignment FILE`.
fn layout_json(file: &Path) -> Value {
    json(&tunnelscan(&["alignment", file.to_str().unwrap()]))
}

#[test]
fn design_layout_is_exported_segment_by_segment_and_ifcopenshell_rebuilds_the_axis_from_it() {
    if !support::python("numpy, ifcopenshell, ifcopenshell.api.alignment, ifcopenshell.validate") {
        return;
    }
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/alignment");
    let d = tempfile::tempdir().unwrap();
    for name in ["pass-als010-business_logic_only.ifc", "pass-alb012-correct_radius_parabolic_curve_type.ifc"] {
        let source = data.join(name);
        let out = d.path().join(name);
        json(&tunnelscan(&["model", "--alignment", source.to_str().unwrap(), "--unit-length", "50", "--out", out.to_str().unwrap()]));
        // Round trip through the IFC alignment reader: the same segments.
        let (a, b) = (layout_json(&source), layout_json(&out));
        for key in ["start", "end", "length"] {
            assert!((a[key].as_f64().unwrap() - b[key].as_f64().unwrap()).abs() < 1e-9, "{name} {key}: {} vs {}", a[key], b[key]);
        }
        for layout in ["horizontal", "vertical"] {
            let (sa, sb) = (a[layout].as_array().unwrap(), b[layout].as_array().unwrap());
            assert_eq!(sa.len(), sb.len(), "{name} {layout}");
            for (x, y) in sa.iter().zip(sb) {
                for (k, v) in x.as_object().unwrap() {
                    let w = &y[k];
                    match (v, w) {
                        (Value::Number(p), Value::Number(q)) => {
                            let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
                            assert!((p - q).abs() <= 1e-9 * p.abs().max(1.0), "{name} {layout} {k}: {p} vs {q}");
                        }
                        (Value::Array(p), Value::Array(q)) => {
                            for (p, q) in p.iter().zip(q) {
                                assert!((p.as_f64().unwrap() - q.as_f64().unwrap()).abs() < 1e-9, "{name} {layout} {k}");
                            }
                        }
                        _ if k == "element" => {}
                        _ => assert_eq!(v, w, "{name} {layout} {k}"),
                    }
                }
            }
        }
        let out_py = Command::new("python3").arg("-c").arg(LAYOUT_CHECK).arg(&out).output().unwrap();
        assert!(out_py.status.success(), "{name}: {}", String::from_utf8_lossy(&out_py.stderr));
        let r: Value = serde_json::from_slice(&out_py.stdout).unwrap();
        assert_eq!(r["validation"], serde_json::json!([]), "{name}");
        assert_eq!(r["curve"], "IfcGradientCurve", "{name}");
        let counts = [a["horizontal"].as_array().unwrap().len() + 1, a["vertical"].as_array().unwrap().len() + 1];
        assert_eq!(r["segments"], serde_json::json!(counts), "{name}: each layout closed by a zero-length segment");
        assert!((r["start_station"].as_f64().unwrap() - a["start"].as_f64().unwrap()).abs() < 1e-9, "{name}: {}", r["start_station"]);
        let worst = r["worst"].as_f64().unwrap();
        assert!(worst < 1e-3, "{name}: our axis is {worst} m from IfcOpenShell's evaluation of the exported layout");
    }
}

/// Reads a segment-ring IFC with IfcOpenShell: per ring assembly its name,
/// tag, types, containment, property set, and per aggregated segment its
/// name, tag, property set, closure and volume (from the face set's own
/// coordinates), and the first segment's world coordinates.
const RINGS_CHECK: &str = r#"
import json, sys
import numpy as np
import ifcopenshell, ifcopenshell.util.placement, ifcopenshell.util.element, ifcopenshell.validate
f = ifcopenshell.open(sys.argv[1])
out = {"schema": f.schema_identifier, "elements": len(f.by_type("IfcBuiltElement")), "rings": []}
first_world = None
for a in f.by_type("IfcElementAssembly"):
    ring = {"name": a.Name, "tag": a.Tag, "object_type": a.ObjectType, "predefined": a.PredefinedType, "place": a.AssemblyPlace,
            "contained": bool(a.ContainedInStructure) and a.ContainedInStructure[0].RelatingStructure.is_a("IfcFacility"),
            "positioned": any(r.RelatingPositioningElement.is_a("IfcAlignment") for r in a.PositionedRelativeTo),
            "pset": {k: v for k, v in ifcopenshell.util.element.get_psets(a).get("Tunnelscan_SegmentRing", {}).items() if k != "id"},
            "segments": []}
    for part in [p for r in a.IsDecomposedBy for p in r.RelatedObjects]:
        (rep,) = [r for r in part.Representation.Representations if r.RepresentationIdentifier == "Body"]
        (fs,) = rep.Items
        pts = np.array(fs.Coordinates.CoordList, dtype=float)
        tri = np.array(fs.CoordIndex, dtype=int) - 1
        edges = {}
        for t in tri:
            for x, y in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
                k = (min(x, y), max(x, y))
                edges[k] = edges.get(k, 0) + 1
        p0, p1, p2 = pts[tri[:, 0]] - pts[0], pts[tri[:, 1]] - pts[0], pts[tri[:, 2]] - pts[0]
        m = ifcopenshell.util.placement.get_local_placement(part.ObjectPlacement)
        if first_world is None:
            first_world = ((m[:3, :3] @ pts.T).T + m[:3, 3]).tolist()
        ring["segments"].append({"name": part.Name, "tag": part.Tag, "object_type": part.ObjectType,
            "closed": bool(fs.Closed) and all(n == 2 for n in edges.values()),
            "volume": float(np.einsum("ij,ij->i", p0, np.cross(p1, p2)).sum() / 6.0),
            "pset": {k: v for k, v in ifcopenshell.util.element.get_psets(part).get("Tunnelscan_RingSegment", {}).items() if k != "id"}})
    out["rings"].append(ring)
out["first_segment_world"] = first_world
log = ifcopenshell.validate.json_logger()
ifcopenshell.validate.validate(f, log)
out["validation"] = [str(s.get("message", s))[:300] for s in log.statements]
print(json.dumps(out))
"#;

#[test]
fn segment_rings_export_as_assemblies_of_closed_named_segments() {
    if !support::python("numpy, ifcopenshell, ifcopenshell.validate") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (piles, _) = curved_piles(d.path());
    let profile = d.path().join("circle.toml");
    std::fs::write(&profile, "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -1.9\n").unwrap();
    let log = d.path().join("build_log.csv");
    // Ten rings of 1.2 m from station 30, keys alternating ±22.5°.
    let rows: String = (0..10).map(|k| format!("{},{},{}\n", 501 + k, 30.0 + 1.2 * k as f64, if k % 2 == 0 { 22.5 } else { -22.5 })).collect();
    std::fs::write(&log, format!("ring,station,key_deg\n{rows}")).unwrap();
    let joints = "0,60,120,180,240,300";
    let run = |out: &Path| {
        json(&tunnelscan(&[
            "model", "--piles", piles.to_str().unwrap(), "--profile", profile.to_str().unwrap(), "--rings", log.to_str().unwrap(),
            "--ring-width", "1.2", "--joints-deg", joints, "--out", out.to_str().unwrap(),
        ]))
    };
    let ifc = d.path().join("rings.ifc");
    let v = run(&ifc);
    let obj = d.path().join("rings.obj");
    run(&obj);
    // The OBJ's solids, group by group.
    let text = std::fs::read_to_string(&obj).unwrap();
    let mut vertices = Vec::new();
    let mut groups: Vec<(String, tunnelscan::mesh::TriMesh)> = Vec::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["v", x, y, z] => vertices.push(tunnelscan::math::Point3::new(x.parse().unwrap(), y.parse().unwrap(), z.parse().unwrap())),
            ["g", name] => groups.push((name.to_string(), tunnelscan::mesh::TriMesh { vertices: vertices.clone(), triangles: Vec::new() })),
            ["f", a, b, c] => {
                let k = |s: &str| s.parse::<u32>().unwrap() - 1;
                groups.last_mut().unwrap().1.triangles.push([k(a), k(b), k(c)]);
            }
            _ => {}
        }
    }
    assert_eq!(groups.len(), 60);
    assert_eq!((v["rings"].as_u64(), v["segments"].as_u64()), (Some(10), Some(60)));
    let r = {
        let out = Command::new("python3").arg("-c").arg(RINGS_CHECK).arg(&ifc).output().expect("run python3");
        assert!(out.status.success(), "IfcOpenShell check failed: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<Value>(&out.stdout).unwrap()
    };
    assert_eq!(r["schema"], "IFC4X3_ADD2");
    assert_eq!(r["elements"], 60);
    let rings = r["rings"].as_array().unwrap();
    assert_eq!(rings.len(), 10);
    let alignment = tunnelscan::io::piles::read_alignment(&piles).unwrap();
    let (rr, e, w, rc) = (2.75f64, 3.05f64, 1.2f64, 150.0);
    for (k, ring) in rings.iter().enumerate() {
        let number = 501 + k as i64;
        let key = if k % 2 == 0 { 22.5f64 } else { -22.5 };
        assert_eq!(ring["name"], format!("Ring {number}"));
        assert_eq!(ring["tag"], number.to_string());
        assert_eq!((ring["object_type"].as_str(), ring["predefined"].as_str(), ring["place"].as_str()), (Some("SegmentRing"), Some("USERDEFINED"), Some("SITE")));
        assert_eq!((ring["contained"].as_bool(), ring["positioned"].as_bool()), (Some(true), Some(true)), "{ring}");
        let p = &ring["pset"];
        assert_eq!(p["RingNumber"], number);
        assert_eq!(p["SegmentCount"], 6);
        assert!((p["StationStart"].as_f64().unwrap() - (30.0 + 1.2 * k as f64)).abs() < 1e-9, "{p}");
        assert!((p["KeyRotation"].as_f64().unwrap() - key.to_radians()).abs() < 1e-12, "{p}");
        assert_eq!((p["Radius"].as_f64(), p["LiningThickness"].as_f64()), (Some(2.75), Some(0.3)));
        let segments = ring["segments"].as_array().unwrap();
        assert_eq!(segments.len(), 6);
        let mut ring_volume = 0.0;
        for (j, s) in segments.iter().enumerate() {
            assert_eq!(s["name"], format!("Ring {number} segment {}", j + 1));
            assert_eq!(s["tag"], format!("{number}.{}", j + 1));
            assert_eq!(s["object_type"], "TunnelLiningSegment");
            assert_eq!(s["closed"], true, "{s}");
            let p = &s["pset"];
            assert_eq!((p["RingNumber"].as_i64(), p["SegmentNumber"].as_u64()), (Some(number), Some(j as u64 + 1)));
            let from = (60.0 * j as f64 + key).to_radians();
            assert!((p["JointAngleStart"].as_f64().unwrap() - from).abs() < 1e-12, "{p}");
            assert!((p["JointAngleEnd"].as_f64().unwrap() - from - std::f64::consts::PI / 3.0).abs() < 1e-12, "{p}");
            // The OBJ's solid of the same name, in the IFC's own coordinates.
            let vol = s["volume"].as_f64().unwrap();
            let (name, solid) = &groups[6 * k + j];
            assert_eq!(name, &format!("ring_{number}_segment_{}", j + 1));
            assert!((vol - solid.volume()).abs() < 1e-9 * vol, "{name}: IFC {vol} vs OBJ {}", solid.volume());
            // Pappus near the 150 m curve turning left (the piles' Hermite
            // curve is not exactly that circle): the sector's area times the
            // path of its centroid, (1 − u_c/Rc) w.
            let delta = std::f64::consts::PI / 3.0;
            let g = 2.0 / 3.0 * (e.powi(3) - rr.powi(3)) / (e * e - rr * rr) * (0.5 * delta).sin() / (0.5 * delta);
            let u_c = g * (from + 0.5 * delta).sin();
            let exact = 0.5 * delta * (e * e - rr * rr) * w * (1.0 - u_c / rc);
            assert!((vol - exact).abs() < 5e-3 * exact, "ring {number} segment {}: {vol} vs {exact}", j + 1);
            ring_volume += vol;
        }
        // Pappus for the whole ring, its centroid on the axis: the annulus
        // times the axis's own length between the ring's faces, the annulus
        // as the polygons of n chords a segment inscribed in both circles
        // (area factor sin(2π/m)/(2π/m) of m = 6n chords).
        let start = 30.0 + 1.2 * k as f64;
        let chord = std::f64::consts::PI / 3.0 / tunnelscan::profile::arc_segments(e, std::f64::consts::PI / 3.0, 1e-3) as f64;
        let annulus = std::f64::consts::PI * (e * e - rr * rr) * chord.sin() / chord * alignment.arc_length(start, start + w).unwrap();
        assert!((ring_volume - annulus).abs() < 1e-4 * annulus, "ring {number}: {ring_volume} vs {annulus}");
    }
    // Georeferenced precision: the first segment in IfcOpenShell's world
    // coordinates is the OBJ's first solid.
    let mesh = tunnelscan::io::mesh::read_mesh(&obj).unwrap();
    let first: Vec<Vec<f64>> = serde_json::from_value(r["first_segment_world"].clone()).unwrap();
    let worst = first.iter().zip(&mesh.vertices).map(|(q, p)| ((q[0] - p.x).powi(2) + (q[1] - p.y).powi(2) + (q[2] - p.z).powi(2)).sqrt()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "first segment's vertices are {worst} m from the mesh");
    assert_eq!(r["validation"], serde_json::json!([]), "ifcopenshell.validate");
}
