//! `tunnelscan section --dxf` read back with ezdxf (an independent DXF
//! implementation): version and units, the named layers, entity counts per
//! layer per section, scan points equal to the section CSV's `u,v`, the
//! design contours equal to the template's closed form (arcs as bulges),
//! and ezdxf's audit finding no error.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real};
use tunnelscan::profile::ArchParams;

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

fn write_inputs(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let piles_path = dir.join("piles.csv");
    let mut text = String::from("station,x,y,z\n");
    for p in piles() {
        text.push_str(&format!("{:?},{:?},{:?},{:?}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    std::fs::write(&piles_path, text).unwrap();

    // Scan: points on the intrados arch, displaced by known amounts.
    let a = Alignment::new(piles()).unwrap();
    let arch = ArchParams::PAPER;
    let (ai, h) = (arch.inner_radius(), arch.wall_height);
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(0).unwrap();
    b.transforms = las::Vector {
        x: las::Transform { scale: 1e-4, offset: 600_000.0 },
        y: las::Transform { scale: 1e-4, offset: 4_000_000.0 },
        z: las::Transform { scale: 1e-4, offset: 200.0 },
    };
    let scan = dir.join("scan.las");
    let mut w = las::Writer::from_path(&scan, b.into_header().unwrap()).unwrap();
    for k in 0..8000 {
        let s = 5.0 + k as Real * 0.0225;
        let phi = 0.1 + (k % 29) as Real / 29.0 * 2.9;
        let delta = ((k % 11) as Real - 5.0) * 0.02;
        let p = a.frame(s, Plane::Normal).unwrap().to_world((ai + delta) * phi.cos(), h + (ai + delta) * phi.sin());
        w.write_point(las::Point { x: p.x, y: p.y, z: p.z, ..Default::default() }).unwrap();
    }
    w.close().unwrap();

    // Terrain: a 10 m grid 25 m above the road, over the whole tunnel.
    let terrain = dir.join("terrain.obj");
    let mut obj = String::new();
    let n = 41;
    for i in 0..n {
        for j in 0..n {
            obj.push_str(&format!("v {} {} 225\n", 599_900.0 + 10.0 * i as Real, 3_999_850.0 + 10.0 * j as Real));
        }
    }
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            let v = |a: usize, b: usize| a * n + b + 1;
            obj.push_str(&format!("f {} {} {}\nf {} {} {}\n", v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j), v(i + 1, j + 1), v(i, j + 1)));
        }
    }
    std::fs::write(&terrain, obj).unwrap();
    (piles_path, scan, terrain)
}

/// Per DXF: version, units, layers, (layer, type) counts, POINT coordinates,
/// LWPOLYLINE vertices `(x, y, bulge)` and closed flags, TEXT values, audit.
const CHECK: &str = r#"
import json, sys
import ezdxf
out = []
for path in sys.argv[1:]:
    doc = ezdxf.readfile(path)
    msp = doc.modelspace()
    counts = {}
    for e in msp:
        k = e.dxf.layer + "/" + e.dxftype()
        counts[k] = counts.get(k, 0) + 1
    polys = {}
    for e in msp.query("LWPOLYLINE"):
        polys.setdefault(e.dxf.layer, []).append({"closed": bool(e.closed), "xyb": [list(p) for p in e.get_points("xyb")]})
    auditor = doc.audit()
    out.append({
        "version": doc.dxfversion,
        "insunits": doc.header.get("$INSUNITS"),
        "layers": sorted(l.dxf.name for l in doc.layers),
        "counts": counts,
        "points": [[e.dxf.location.x, e.dxf.location.y, e.dxf.location.z] for e in msp.query("POINT")],
        "polys": polys,
        "texts": [e.dxf.text for e in msp.query("TEXT")],
        "audit_errors": len(auditor.errors),
    })
print(json.dumps(out))
"#;

#[test]
fn section_dxf_holds_the_csv_points_and_the_exact_design_contours_on_named_layers() {
    if !support::python("ezdxf") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (piles, scan, terrain) = write_inputs(d.path());
    let out = d.path().join("sections");
    let o = Command::new(BIN)
        .args(["section", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--terrain", terrain.to_str().unwrap()])
        .args(["--at", "52.5,131", "--thickness", "1.0", "--out", out.to_str().unwrap(), "--dxf"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summaries: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names = ["52.500", "131.000"];
    let dxfs: Vec<PathBuf> = names.iter().map(|n| out.join(format!("section_{n}.dxf"))).collect();
    for (s, p) in summaries.as_array().unwrap().iter().zip(&dxfs) {
        assert_eq!(s["dxf"].as_str(), p.to_str());
    }
    let r = Command::new("python3").arg("-c").arg(CHECK).args(&dxfs).output().unwrap();
    assert!(r.status.success(), "ezdxf: {}", String::from_utf8_lossy(&r.stderr));
    let got: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();

    let arch = ArchParams::PAPER;
    let (a, rr, h, t) = (arch.inner_radius(), arch.arch_radius, arch.wall_height, arch.lining_thickness);
    let intrados = [[a, 0.0, 0.0], [a, h, 1.0], [-a, h, 0.0], [-a, 0.0, 0.0]];
    let extrados = [[rr, -t, 0.0], [rr, h, 1.0], [-rr, h, 0.0], [-rr, -t, 0.0]];
    for (((g, name), summary), station) in got.as_array().unwrap().iter().zip(names).zip(summaries.as_array().unwrap()).zip([52.5, 131.0]) {
        assert_eq!(g["version"], "AC1015", "R2000");
        assert_eq!(g["insunits"], 6, "metres");
        assert_eq!(g["audit_errors"], 0, "{name}");
        for layer in ["SCAN", "DESIGN_INTRADOS", "DESIGN_EXTRADOS", "BIM_CUT", "TERRAIN", "TEXT"] {
            assert!(g["layers"].as_array().unwrap().iter().any(|l| l == layer), "{name}: layer {layer} in {}", g["layers"]);
        }

        // Scan points: the CSV's u, v in order, z = 0.
        let csv = std::fs::read_to_string(out.join(format!("section_{name}.csv"))).unwrap();
        let uv: Vec<(f64, f64)> = csv
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                (f[0], f[1])
            })
            .collect();
        assert!(uv.len() > 30, "{name}: {} points", uv.len());
        let pts = g["points"].as_array().unwrap();
        assert_eq!(pts.len(), uv.len());
        for (p, (u, v)) in pts.iter().zip(&uv) {
            let (x, y, z) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap());
            assert!((x - u).abs() < 1e-9 && (y - v).abs() < 1e-9 && z == 0.0, "{name}: ({x}, {y}) vs ({u}, {v})");
        }

        // Counts per layer: every scan point, one contour each, the BIM cut
        // through the lining ring (intrados and extrados loops), the terrain.
        let c = &g["counts"];
        assert_eq!(c["SCAN/POINT"].as_u64(), Some(uv.len() as u64));
        assert_eq!(c["DESIGN_INTRADOS/LWPOLYLINE"], 1);
        assert_eq!(c["DESIGN_EXTRADOS/LWPOLYLINE"], 1);
        assert_eq!(c["BIM_CUT/LWPOLYLINE"], 2);
        assert_eq!(c["BIM_CUT/LWPOLYLINE"], summary["bim_cut_polylines"]);
        assert!(c["TERRAIN/LWPOLYLINE"].as_u64().unwrap() >= 1);
        assert_eq!(c["TERRAIN/LWPOLYLINE"], summary["terrain_polylines"]);
        assert_eq!(c["TEXT/TEXT"], 1);
        assert_eq!(c.as_object().unwrap().len(), 6, "nothing else: {c}");
        assert!(g["texts"][0].as_str().unwrap().contains(name));

        // Design contours exactly: four vertices, the arch as one bulge of 1
        // (a half circle), closed.
        for (layer, want) in [("DESIGN_INTRADOS", intrados), ("DESIGN_EXTRADOS", extrados)] {
            let poly = &g["polys"][layer][0];
            assert_eq!(poly["closed"], true);
            let xyb = poly["xyb"].as_array().unwrap();
            assert_eq!(xyb.len(), 4, "{layer}");
            for (v, w) in xyb.iter().zip(want) {
                for k in 0..3 {
                    assert!((v[k].as_f64().unwrap() - w[k]).abs() < 1e-9, "{layer}: {v} vs {w:?}");
                }
            }
        }
        for poly in g["polys"]["BIM_CUT"].as_array().unwrap() {
            assert_eq!(poly["closed"], true);
        }
        // The terrain is level at z = 225, the road centre at 200 + 0.02 s; the
        // plane's v axis is tilted by the 2 % grade (cos = 0.9998).
        let above = 25.0 - 0.02 * station;
        for poly in g["polys"]["TERRAIN"].as_array().unwrap() {
            assert_eq!(poly["closed"], false);
            for v in poly["xyb"].as_array().unwrap() {
                let y = v[1].as_f64().unwrap();
                assert!((y - above).abs() < 0.02, "{name}: terrain at v = {y}, expected {above}");
            }
        }
    }
}

#[test]
fn without_dxf_flag_no_dxf_is_written() {
    let d = tempfile::tempdir().unwrap();
    let (piles, scan, _) = write_inputs(d.path());
    let out = d.path().join("sections");
    let o = Command::new(BIN)
        .args(["section", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--at", "52.5", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("section_52.500.dxf").exists());
}
