//! The segment-ring model (`model` with a ring layout, `model::segments`):
//! every segment a closed solid of its annulus sector, its volume against the
//! sector's closed form `Δ/2 ((R + d)² − R²) w` on a straight alignment and
//! Pappus's on a curve, each ring's against `π((R + d)² − R²) w`, its vertices
//! on the intrados and extrados between its key-rotated joints and its faces;
//! OBJ groups and PLY face properties named by ring and segment.

use std::f64::consts::PI;
use std::path::Path;
use std::process::{Command, Output};
use tunnelscan::alignment::{Alignment, Pile};
use tunnelscan::math::{Point3, Vector3};
use tunnelscan::model::segments::{sweep_segments, SegmentModel};
use tunnelscan::profile::{arc_segments, CircleParams, Profile, ProfileTable};
use tunnelscan::rings::{LogRing, RingLayout};

const CIRCLE: CircleParams = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.2, invert: Some(-1.8) };
const JOINTS: [f64; 6] = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0];

fn straight(length: f64) -> Alignment {
    Alignment::new(vec![
        Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
        Pile { station: length, point: Point3::new(length, 0.0, 0.0) },
    ])
    .unwrap()
}

/// A horizontal arc of radius `rc` turning left (its centre of curvature on
/// the `+u` side), stations = arc length, piles with their exact tangents.
fn arc(rc: f64, length: f64) -> Alignment {
    let n = (length / 2.0).ceil() as usize;
    let (mut piles, mut tangents) = (Vec::new(), Vec::new());
    for k in 0..=n {
        let s = length * k as f64 / n as f64;
        let th = s / rc;
        piles.push(Pile { station: s, point: Point3::new(rc * th.sin(), rc * (1.0 - th.cos()), 0.0) });
        tangents.push(Vector3::new(th.cos(), th.sin(), 0.0));
    }
    Alignment::with_tangents(piles, tangents).unwrap()
}

/// Rings of 1.2 m from station 0.6, each key turned by a different angle.
fn keyed_layout(rings: usize) -> RingLayout {
    let log: Vec<LogRing> =
        (0..rings).map(|k| LogRing { number: 100 + k as i64, station: 0.6 + 1.2 * k as f64, key_deg: Some(22.5 * k as f64 - 45.0) }).collect();
    RingLayout::from_log(&log, Some(1.2), &JOINTS).unwrap()
}

fn sweep(alignment: &Alignment, layout: &RingLayout, tol: f64) -> SegmentModel {
    sweep_segments(alignment, &ProfileTable::constant(Profile::Circle(CIRCLE)), layout, tol).unwrap()
}

/// `a` within `bound` of `b`.
fn near(a: f64, b: f64, bound: f64, what: &str) {
    assert!((a - b).abs() <= bound, "{what}: {a} vs {b} (bound {bound})");
}

#[test]
fn straight_segments_are_closed_sectors_of_the_closed_form_volume() {
    let (r, e, w) = (CIRCLE.radius, CIRCLE.outer_radius(), 1.2);
    let a = straight(12.0);
    let layout = keyed_layout(8);
    for tol in [1e-3, 1e-4] {
        let m = sweep(&a, &layout, tol);
        assert_eq!(m.segments.len(), 8 * 6);
        assert!(m.outside.is_empty(), "{:?}", m.outside);
        assert!(m.mesh.is_watertight());
        for ring in m.segments.chunks(6) {
            let mut ring_volume = 0.0;
            for (k, s) in ring.iter().enumerate() {
                let mesh = m.segment_mesh(s);
                assert!(mesh.is_watertight(), "ring {} segment {}", s.ring, s.segment);
                assert_eq!(s.segment as usize, k + 1);
                let delta = (s.to_deg - s.from_deg).to_radians();
                near(delta, PI / 3.0, 1e-12, "sweep");
                // The arcs are n chords inscribed in both circles: the polygon's
                // area exactly, and the sector's within the chords' sagitta.
                let n = arc_segments(e, delta, tol) as f64;
                let polygon = 0.5 * n * (delta / n).sin() * (e * e - r * r) * w;
                let v = mesh.volume();
                near(v, polygon, 1e-9 * polygon, "polygon volume");
                let sector = 0.5 * delta * (e * e - r * r) * w;
                near(s.sector_volume(), sector, 1e-12, "sector_volume");
                near(v, sector, delta * (r + e) * tol * w, "sector volume");
                ring_volume += v;
            }
            near(ring_volume, PI * (e * e - r * r) * w, 2.0 * PI * (r + e) * tol * w, "ring volume");
        }
    }
}

#[test]
fn segments_lie_between_their_key_rotated_joints_and_their_ring_faces() {
    let a = straight(12.0);
    let layout = keyed_layout(8);
    let m = sweep(&a, &layout, 1e-3);
    let centre = CIRCLE.centre();
    for (s, ring) in m.segments.chunks(6).flat_map(|c| c.iter()).zip(layout.rings().iter().flat_map(|r| std::iter::repeat(r).take(6))) {
        assert_eq!(s.ring, ring.number);
        assert_eq!((s.start, s.end, s.key_deg), (ring.start, ring.end, ring.key_deg));
        near(s.from_deg, JOINTS[s.segment as usize - 1] + ring.key_deg, 1e-12, "first joint");
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for p in &m.mesh.vertices[s.vertices.clone()] {
            // Straight along +x: station = x, u = y, v = z.
            assert!(p.x >= ring.start - 1e-12 && p.x <= ring.end + 1e-12, "{p:?}");
            let (du, dv) = (p.y - centre.x, p.z - centre.y);
            let rho = (du * du + dv * dv).sqrt();
            assert!((rho - CIRCLE.radius).abs() < 1e-9 || (rho - CIRCLE.outer_radius()).abs() < 1e-9, "{p:?} at {rho}");
            // Crown-based angle, unwrapped next to the segment's first joint.
            let mut deg = du.atan2(dv).to_degrees();
            while deg < s.from_deg - 1e-9 {
                deg += 360.0;
            }
            lo = lo.min(deg);
            hi = hi.max(deg);
        }
        near(lo, s.from_deg, 1e-9, "first joint");
        near(hi, s.to_deg, 1e-9, "second joint");
        // The segment holds the layout's own segment number at its middle angle.
        assert_eq!(layout.segment_at(ring, tunnelscan::rings::wrap_deg(0.5 * (s.from_deg + s.to_deg))), Some(s.segment));
    }
}

#[test]
fn curved_segments_have_pappus_volumes_and_rings_the_annulus() {
    let (r, e, w, rc) = (CIRCLE.radius, CIRCLE.outer_radius(), 1.2, 40.0);
    // A tight curve: the 1 mm tolerance needs several station pieces per ring.
    let a = arc(rc, 14.0);
    let layout = keyed_layout(10);
    let tol = 1e-4;
    let m = sweep(&a, &layout, tol);
    assert!(m.mesh.is_watertight());
    let first = m.segment_mesh(&m.segments[0]);
    assert!(first.vertices.len() > 2 * 2 * (arc_segments(e, PI / 3.0, tol) + 1), "several station pieces on the curve");
    for ring in m.segments.chunks(6) {
        let mut ring_volume = 0.0;
        for s in ring {
            let mesh = m.segment_mesh(s);
            assert!(mesh.is_watertight());
            let delta = (s.to_deg - s.from_deg).to_radians();
            // Pappus: area × the path of its centroid, (1 − u_c / Rc) × w for a
            // centroid u_c to the left of a left-turning axis; the annulus
            // sector's centroid is 2/3 (E³ − R³)/(E² − R²) · sin(Δ/2)/(Δ/2)
            // from the centre along its bisector.
            let g = 2.0 / 3.0 * (e.powi(3) - r.powi(3)) / (e * e - r * r) * (0.5 * delta).sin() / (0.5 * delta);
            let u_c = g * (0.5 * (s.from_deg + s.to_deg)).to_radians().sin();
            let exact = 0.5 * delta * (e * e - r * r) * w * (1.0 - u_c / rc);
            let v = mesh.volume();
            near(v, exact, 1e-4 * exact, &format!("ring {} segment {} (u_c {u_c})", s.ring, s.segment));
            ring_volume += v;
        }
        let exact = PI * (e * e - r * r) * w;
        near(ring_volume, exact, 1e-4 * exact, "ring volume on the curve");
    }
}

#[test]
fn rings_beyond_the_alignment_are_left_out_and_a_layout_outside_it_is_refused() {
    let a = straight(5.0);
    let layout = keyed_layout(8);
    let m = sweep(&a, &layout, 1e-3);
    // Rings start at 0.6 + 1.2 k: those ending by 5.0 are k = 0..=2.
    assert_eq!(m.rings(), 3);
    assert_eq!(m.outside, vec![103, 104, 105, 106, 107]);
    let far = RingLayout::regular(1.2, 1, 100.0, 110.0, &JOINTS).unwrap();
    let err = sweep_segments(&a, &ProfileTable::constant(Profile::Circle(CIRCLE)), &far, 1e-3).unwrap_err().to_string();
    assert!(err.contains("ring layout") && err.contains("0 .. 5"), "{err}");
    let arch = ProfileTable::constant(Profile::Arch(tunnelscan::profile::ArchParams::PAPER));
    let err = sweep_segments(&a, &arch, &layout, 1e-3).unwrap_err().to_string();
    assert!(err.contains("ring 100") && err.contains("circle"), "{err}");
    let bad = ProfileTable::constant(Profile::Circle(CircleParams { radius: 0.0, ..CIRCLE }));
    let err = sweep_segments(&a, &bad, &layout, 1e-3).unwrap_err().to_string();
    assert!(err.contains("ring 100") && err.contains("radius"), "{err}");
}

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

fn write_inputs(dir: &Path) -> (String, String) {
    let piles = dir.join("piles.csv");
    std::fs::write(&piles, "station,x,y,z\n0,1000,2000,50\n10,1010,2000,50\n").unwrap();
    let profile = dir.join("circle.toml");
    std::fs::write(&profile, "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ncentre_height = 0.2\ninvert = -1.8\n").unwrap();
    (piles.to_str().unwrap().to_string(), profile.to_str().unwrap().to_string())
}

/// The `int` face properties of a binary PLY written by tunnelscan (after
/// the `uchar int` vertex index list), by name.
fn ply_face_props(bytes: &[u8]) -> Vec<(String, Vec<i32>)> {
    let end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let vertices: usize = header.lines().find_map(|l| l.strip_prefix("element vertex ")).unwrap().parse().unwrap();
    let faces: usize = header.lines().find_map(|l| l.strip_prefix("element face ")).unwrap().parse().unwrap();
    let face_part = header.split("element face").nth(1).unwrap();
    let names: Vec<String> = face_part.lines().filter_map(|l| l.strip_prefix("property int ")).map(str::to_string).collect();
    let mut out: Vec<(String, Vec<i32>)> = names.into_iter().map(|n| (n, Vec::new())).collect();
    let mut pos = end + vertices * 24;
    for _ in 0..faces {
        assert_eq!(bytes[pos], 3);
        pos += 13;
        for (_, values) in &mut out {
            values.push(i32::from_le_bytes(bytes[pos..pos + 4].try_into().unwrap()));
            pos += 4;
        }
    }
    assert_eq!(pos, bytes.len());
    out
}

#[test]
fn model_with_a_ring_layout_writes_groups_and_face_properties_by_ring_and_segment() {
    let d = tempfile::tempdir().unwrap();
    let (piles, profile) = write_inputs(d.path());
    let run = |out: &Path| {
        let o = tunnelscan(&[
            "model", "--piles", &piles, "--profile", &profile, "--ring-width", "1.2", "--first-station", "0.6", "--first-ring", "7",
            "--joints-deg", "0,90,180,270", "--out", out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let obj = d.path().join("rings.obj");
    let v = run(&obj);
    // Rings from 0.6 every 1.2 m to station 10: 7 of them end by 10 (at 9.0),
    // the 8th (9.0 .. 10.2) and beyond are outside.
    assert_eq!(v["rings"], 7);
    assert_eq!(v["segments"], 28);
    assert_eq!(v["watertight"], true);
    assert_eq!(v["outside_rings"], serde_json::json!([14]));
    let (r, e) = (CIRCLE.radius, CIRCLE.outer_radius());
    let exact = PI * (e * e - r * r) * 1.2 * 7.0;
    near(v["volume"].as_f64().unwrap(), exact, 2.0 * PI * (r + e) * 1e-3 * 1.2 * 7.0, "model volume");
    let text = std::fs::read_to_string(&obj).unwrap();
    let groups: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("g ")).collect();
    let expected: Vec<String> = (7..14).flat_map(|ring| (1..=4).map(move |k| format!("ring_{ring}_segment_{k}"))).collect();
    assert_eq!(groups, expected);
    let comment = text.lines().find(|l| l.starts_with("# stations")).unwrap();
    assert!(comment.starts_with("# stations 0.6 .. 1.") && comment.ends_with(", angles 0 .. 90 deg"), "{comment}");
    let mesh = tunnelscan::io::mesh::read_mesh(&obj).unwrap();
    assert!(mesh.is_watertight());

    let ply = d.path().join("rings.ply");
    run(&ply);
    let props = ply_face_props(&std::fs::read(&ply).unwrap());
    assert_eq!(props.iter().map(|p| p.0.as_str()).collect::<Vec<_>>(), vec!["ring", "segment"]);
    let (rings, segments) = (&props[0].1, &props[1].1);
    let mesh = tunnelscan::io::mesh::read_mesh(&ply).unwrap();
    assert_eq!(rings.len(), mesh.triangles.len());
    // Each (ring, segment) labels one closed solid of a quarter annulus.
    for ring in 7..14 {
        for k in 1..=4 {
            let tris: Vec<[u32; 3]> = (0..rings.len()).filter(|&i| rings[i] == ring && segments[i] == k).map(|i| mesh.triangles[i]).collect();
            let part = tunnelscan::mesh::TriMesh { vertices: mesh.vertices.clone(), triangles: tris };
            let quarter = 0.25 * PI * (e * e - r * r) * 1.2;
            near(part.volume(), quarter, 0.5 * PI * (r + e) * 1e-3 * 1.2, &format!("ring {ring} segment {k}"));
        }
    }
}

#[test]
fn model_refuses_joints_without_a_layout_and_a_layout_with_an_arch() {
    let d = tempfile::tempdir().unwrap();
    let (piles, _) = write_inputs(d.path());
    let out = d.path().join("m.obj");
    let o = tunnelscan(&["model", "--piles", &piles, "--joints-deg", "0,180", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--joints-deg needs a ring layout"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = tunnelscan(&["model", "--piles", &piles, "--ring-width", "1.2", "--first-station", "0", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("ring 1") && err.contains("circle"), "{err}");
    assert!(!out.exists(), "nothing written");
}
