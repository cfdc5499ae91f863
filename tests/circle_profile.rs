//! The circular (shield tunnel) profile end to end against closed forms: the
//! `profile` command and drawing, the swept model as OBJ and PLY, section
//! statistics without the track bed, the gauge standing on the bed, the
//! unrolled map's arc, a simulated scan of a circle tunnel (deviations are
//! the noise, a planted radial offset comes back) and the `section` command
//! on such a scan.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tunnelscan::alignment::{Alignment, Frame, Pile, Plane};
use tunnelscan::math::{Point2, Point3, Vector3};
use tunnelscan::monitor::{check_gauge, Gauge, GaugeOptions, Sample, StationSamples, UnrolledMap};
use tunnelscan::profile::{CircleParams, Profile, ProfileTable, TRACK_BED_MARGIN};
use tunnelscan::section::{Section, SectionPoint, StatsOptions};
use tunnelscan::simulate::{expected_deviation, Deformation, ScanOptions, SimulationOptions, Simulator, TransformChoice};

/// A metro tunnel's lining: R = 2.75 m, d = 0.3 m, centred on the alignment,
/// a track bed 1.9 m below the axis.
const METRO: CircleParams = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: Some(-1.9) };
const TOML: &str = "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -1.9\n";

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// A straight alignment along +x with a 1 % grade, `length` metres.
fn straight(length: f64) -> Alignment {
    Alignment::new(vec![
        Pile { station: 0.0, point: Point3::new(2000.0, 500.0, 100.0) },
        Pile { station: length, point: Point3::new(2000.0 + length, 500.0, 100.0 + 0.01 * length) },
    ])
    .unwrap()
}

fn write_inputs(dir: &Path, length: f64) -> (PathBuf, PathBuf) {
    let piles = dir.join("piles.csv");
    std::fs::write(&piles, format!("station,x,y,z\n0,2000,500,100\n{length},{},500,{}\n", 2000.0 + length, 100.0 + 0.01 * length)).unwrap();
    let profile = dir.join("circle.toml");
    std::fs::write(&profile, TOML).unwrap();
    (piles, profile)
}

/// Half the width of the track bed, `√(R² − (c − invert)²)`.
fn bed_half_width() -> f64 {
    (2.75f64 * 2.75 - 1.9 * 1.9).sqrt()
}

#[test]
fn profile_command_reports_the_closed_forms_and_draws_the_track_bed() {
    let d = tempfile::tempdir().unwrap();
    let (_, profile) = write_inputs(d.path(), 10.0);
    let svg = d.path().join("circle.svg");
    let v = json(&tunnelscan(&["profile", "--profile", profile.to_str().unwrap(), "--svg", svg.to_str().unwrap()]));
    let (r, e) = (2.75f64, 3.05f64);
    assert_eq!(v["parameters"]["kind"], "circle");
    assert_eq!(v["parameters"]["invert"], -1.9);
    assert!((v["lining_area"].as_f64().unwrap() - PI * (e * e - r * r)).abs() < 1e-12, "{v}");
    assert!((v["intrados_area"].as_f64().unwrap() - PI * r * r).abs() < 1e-9, "{v}");
    let names: Vec<&str> = v["adaptive_points"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap()).collect();
    for n in ["centre", "intrados crown", "intrados springline left", "track bed left", "track bed right"] {
        assert!(names.contains(&n), "{n} in {names:?}");
    }
    let bed = v["adaptive_points"].as_array().unwrap().iter().find(|a| a["name"] == "track bed left").unwrap();
    assert!((bed["u"].as_f64().unwrap() - bed_half_width()).abs() < 1e-12 && bed["v"] == -1.9);
    // The cover is measured from the extrados crown, straight above the centre.
    assert_eq!(tunnelscan::terrain::extrados_crown(&Profile::Circle(METRO)), Point2::new(0.0, 3.05));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("Circle: R = 2.75 m") && text.contains("class=\"track-bed\""), "{text}");
}

#[test]
fn model_of_a_circle_tunnel_is_closed_with_the_annulus_volume_as_obj_and_ply() {
    let d = tempfile::tempdir().unwrap();
    let (piles, profile) = write_inputs(d.path(), 30.0);
    // Along a 1 % grade the 30 stations are 30 m of arc; the chords of the
    // rings (1 mm tolerance) take at most 2π(R + R + d)·tol per metre.
    let (r, e) = (2.75f64, 3.05f64);
    let exact = PI * (e * e - r * r) * 30.0;
    for name in ["m.obj", "m.ply"] {
        let out = d.path().join(name);
        let v = json(&tunnelscan(&["model", "--piles", piles.to_str().unwrap(), "--profile", profile.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        assert_eq!(v["units"], 6, "{v}");
        assert_eq!(v["watertight"], true, "{v}");
        let vol = v["volume"].as_f64().unwrap();
        assert!(vol > 0.0 && vol < exact && exact - vol <= 2.0 * PI * (r + e) * 1e-3 * 30.0, "{name}: {vol} vs {exact}");
        let mesh = tunnelscan::io::mesh::read_mesh(&out).unwrap();
        assert!((mesh.volume() - vol).abs() < 1e-6 * vol, "{name}: read back {} vs {vol}", mesh.volume());
    }
}

/// A section at station 0 of a tunnel along +x (u = y, v = z).
fn frame() -> Frame {
    Frame { station: 0.0, origin: Point3::origin(), tangent: Vector3::x(), lateral: Vector3::y(), up: Vector3::z(), normal: Vector3::x() }
}

#[test]
fn section_statistics_leave_the_track_bed_zone_out() {
    // 360 points on the lining 4 mm outside, every degree; 50 on the bed
    // surface and 30 on rails 0.15 m above it, all within the ±0.5 m band
    // (the bed is 0.85 m inside the circle at its centre, less near its ends).
    let r = METRO.radius;
    let mut pts: Vec<(f64, f64)> = (0..360).map(|k| (k as f64 + 0.5).to_radians()).map(|t| ((r + 0.004) * t.sin(), (r + 0.004) * t.cos())).collect();
    let w = bed_half_width();
    let on_lining = pts.iter().filter(|(u, v)| !Profile::Circle(METRO).in_track_bed(&Point2::new(*u, *v))).count();
    pts.extend((0..50).map(|k| (-w + 2.0 * w * (k as f64 + 0.5) / 50.0, -1.9)));
    pts.extend((0..30).map(|k| (if k % 2 == 0 { 0.7175 } else { -0.7175 }, -1.75)));
    let points = pts.iter().enumerate().map(|(i, &(u, v))| SectionPoint { index: i as u64, u, v, w: 0.0 }).collect();
    let st = Section::new(frame(), Profile::Circle(METRO), points).stats(&StatsOptions::default());
    // The lining points in the bed zone (below −1.9 + 0.25 m) are out too.
    let zone = 360 - on_lining;
    let below = (0..360).filter(|k| (r + 0.004) * ((*k as f64 + 0.5).to_radians()).cos() < -1.9 + TRACK_BED_MARGIN).count();
    assert_eq!(zone, below);
    assert_eq!(st.points, on_lining);
    assert_eq!(st.left_out, zone + 80);
    assert!((st.mean.unwrap() - 0.004).abs() < 1e-12 && (st.rms.unwrap() - 0.004).abs() < 1e-12, "{st:?}");
    assert_eq!(st.centre, [0.0, 0.0]);
    assert!((st.design_clear_width.unwrap() - 2.0 * r).abs() < 1e-12 && (st.design_crown_height.unwrap() - r).abs() < 1e-12);
    // The springline strip (|v| ≤ 0.1 m) holds the points at 88.5°, 89.5°,
    // 90.5° and 91.5° on each side: the median u is the mean of the middle two.
    let half = (r + 0.004) * (88.5f64.to_radians().sin() + 89.5f64.to_radians().sin()) / 2.0;
    assert!((st.clear_width.unwrap() - 2.0 * half).abs() < 1e-12, "{:?} vs {}", st.clear_width, 2.0 * half);
}

#[test]
fn a_gauge_stands_on_the_track_bed_and_a_circle_without_one_is_refused() {
    // A 3.0 m wide, 4.3 m high rectangle on the bed (v = −1.9 .. 2.4): its top
    // corners (±1.5, 2.4) lie outside the circle, so the lining intrudes.
    // The deepest lining point inside it is where 1.5 − u = 2.4 − v, i.e.
    // u = v − 0.9 on the circle: 2v² − 1.8v + 0.81 − R² = 0.
    let r: f64 = METRO.radius;
    let v = (1.8 + (3.24 - 8.0 * (0.81 - r * r)).sqrt()) / 4.0;
    let (depth, at) = (2.4 - v, (v - 0.9).atan2(v).to_degrees());
    let gauge = Gauge::rectangle(3.0, 4.3, 0.0, -1.9).unwrap();
    let mut samples = StationSamples::new(vec![10.0], 0.5, 0.5).unwrap();
    for k in 0..36_000 {
        let t = (k as f64 * 0.01 - 180.0).to_radians();
        samples.push(&Sample { station: 10.0, u: r * t.sin(), v: r * t.cos(), deviation: 0.0 });
    }
    // Rails inside the gauge: their foot is on the circle below the bed's ends.
    for u in [0.7175, -0.7175] {
        samples.push(&Sample { station: 10.0, u, v: -1.75, deviation: -0.3 });
    }
    let table = ProfileTable::constant(Profile::Circle(METRO));
    let checks = check_gauge(&gauge, &table, &samples, &GaugeOptions::default()).unwrap();
    let c = &checks[0];
    // The smoothed lining is sampled every 0.01°: within R·0.005° of the optimum.
    assert!((c.min_clearance.unwrap() + depth).abs() < r * 0.005f64.to_radians(), "{:?} vs {}", c.min_clearance, -depth);
    assert!((c.at_deg.unwrap().abs() - at).abs() < 0.02, "{:?} vs ±{at}", c.at_deg);
    assert!(c.intrusions.iter().all(|i| i.v > 0.0), "no rail among the intrusions");
    // Only the points above the bed's ends are checked.
    let end = bed_half_width().atan2(-1.9).to_degrees();
    let checked = (0..36_000).filter(|k| (*k as f64 * 0.01 - 180.0).abs() <= end).count();
    assert!(c.points.abs_diff(checked) <= 2, "{} vs {checked}", c.points);
    let bare = ProfileTable::constant(Profile::Circle(CircleParams { invert: None, ..METRO }));
    let e = check_gauge(&gauge, &bare, &samples, &GaugeOptions::default()).unwrap_err().to_string();
    assert!(e.contains("track bed") && e.contains("invert"), "{e}");
}

#[test]
fn the_unrolled_map_runs_from_the_bed_over_the_crown() {
    let table = ProfileTable::constant(Profile::Circle(METRO));
    let map = UnrolledMap::new(&table, 0.0, 10.0, 1.0, 0.1, 0.5).unwrap();
    let end = bed_half_width().atan2(-1.9);
    let at = |u: f64, v: f64| map.cell_of(&Sample { station: 4.5, u, v, deviation: 0.0 });
    // The crown is R·θ_e from the left end of the bed, the right springline R(θ_e + π/2).
    assert_eq!(at(0.0, 2.75), Some((4, (2.75 * end / 0.1) as usize)));
    assert_eq!(at(-2.75, 0.0), Some((4, (2.75 * (end + PI / 2.0) / 0.1) as usize)));
    assert_eq!(at(0.5, -1.9), None, "the bed is off the map");
}

/// A 40 m circle tunnel scanned from two setups on the bed, 1.5° ray grid,
/// with range noise `noise` and the `deformations`.
fn simulated(noise: f64, deformations: Vec<Deformation>) -> (Alignment, ProfileTable, Vec<Deformation>, Vec<Point3>) {
    let a = straight(40.0);
    let table = ProfileTable::constant(Profile::Circle(METRO));
    let o = SimulationOptions {
        scan: ScanOptions { step_h_deg: 1.5, step_v_deg: 1.5, range_noise: noise, ..ScanOptions::default() },
        deformations: deformations.clone(),
        transform: TransformChoice::Identity,
        ..SimulationOptions::default()
    };
    let sim = Simulator::new(&a, &table, &o).unwrap();
    // The scanner stands 1.5 m above the bed's centre.
    let f = a.frame(10.0, Plane::Normal).unwrap();
    assert!((Point3::from(sim.setups()[0].bim) - (f.to_world(0.0, -1.9) + Vector3::z() * 1.5)).norm() < 1e-9);
    let pts = sim.scan_all().into_iter().map(|p| p.position).collect();
    (a, table, deformations, pts)
}

#[test]
fn a_simulated_circle_tunnel_has_noise_deviations_and_the_planted_offset() {
    // 2 mm of noise, +12 mm planted at the springlines over 15–35 (wall: w_n = n_u²).
    let (a, table, deformations, pts) = simulated(0.002, vec!["wall:15:35:0.012:5".parse().unwrap()]);
    assert!(pts.len() > 20_000 && pts.len() < 100_000, "{} points", pts.len());
    let prof = table.at(0.0);
    let (mut residuals, mut springline, mut bed) = (Vec::new(), Vec::new(), 0usize);
    for p in &pts {
        let loc = a.locate(p, Plane::Normal).unwrap();
        let q = Point2::new(loc.lateral, loc.vertical);
        if prof.in_track_bed(&q) {
            // Every return in the zone is on the bed (within the noise) or the
            // lining just above its ends.
            assert!((q.y + 1.9).abs() < 0.01 || prof.deviation(&q).abs() < 0.02, "{q:?}");
            bed += 1;
            continue;
        }
        let dev = prof.deviation(&q);
        residuals.push(dev - expected_deviation(&deformations, &prof, loc.station, &q));
        let angle = prof.radial().angle_deg(&q).abs();
        if (20.0..=30.0).contains(&loc.station) && (87.0..=93.0).contains(&angle) {
            springline.push(dev);
        }
    }
    assert!(bed > 1000, "{bed} bed points");
    let n = residuals.len() as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 2e-4 && rms < 2.1e-3 && rms > 0.5e-3, "mean {mean}, rms {rms} over {n} points");
    // The planted 12 mm at the springlines (w_n = n_u² = 1 there).
    assert!(springline.len() > 100, "{}", springline.len());
    let m = tunnelscan::profile::median(&mut springline).unwrap();
    assert!((m - 0.012).abs() < 5e-4, "median {m} over {}", springline.len());
}

#[test]
fn noiseless_rays_exit_the_circle_or_stop_on_the_bed() {
    let (a, table, _, pts) = simulated(0.0, Vec::new());
    let prof = table.at(0.0);
    for p in &pts {
        let loc = a.locate(p, Plane::Normal).unwrap();
        let q = Point2::new(loc.lateral, loc.vertical);
        let lining = prof.deviation(&q);
        // Chord tolerance 0.1 mm; on the bed exactly at its height.
        assert!(lining.abs() < 2e-4 || ((q.y + 1.9).abs() < 1e-7 && q.x.abs() <= bed_half_width() + 1e-7), "{q:?}: {lining}");
    }
}

#[test]
fn sections_of_a_simulated_circle_tunnel_through_the_cli() {
    let d = tempfile::tempdir().unwrap();
    let (piles, profile) = write_inputs(d.path(), 40.0);
    let (p, prof) = (piles.to_str().unwrap(), profile.to_str().unwrap());
    let scan = d.path().join("sim.las");
    let truth = d.path().join("truth.json");
    let pairs = d.path().join("pairs.csv");
    json(&tunnelscan(&[
        "simulate", "--piles", p, "--profile", prof, "--out", scan.to_str().unwrap(), "--pairs", pairs.to_str().unwrap(),
        "--truth", truth.to_str().unwrap(), "--transform", "identity", "--step-deg", "1.5",
    ]));
    let out = d.path().join("sections");
    let v = json(&tunnelscan(&[
        "section", "--piles", p, "--profile", prof, "--scan", scan.to_str().unwrap(), "--at", "10,30", "--thickness", "1.0", "--out",
        out.to_str().unwrap(), "--dxf",
    ]));
    for s in v.as_array().unwrap() {
        assert!(s["points"].as_u64().unwrap() > 50, "{s}");
        assert!(s["left_out"].as_u64().unwrap() > 0, "the bed points are left out: {s}");
        assert!(s["mean"].as_f64().unwrap().abs() < 1e-3 && s["rms"].as_f64().unwrap() < 3e-3, "{s}");
        assert_eq!(s["centre"], serde_json::json!([0.0, 0.0]));
        assert!((s["design_clear_width"].as_f64().unwrap() - 5.5).abs() < 1e-9, "{s}");
        let svg = std::fs::read_to_string(s["svg"].as_str().unwrap()).unwrap();
        assert!(svg.contains("class=\"track-bed\""));
        let dxf = std::fs::read_to_string(s["dxf"].as_str().unwrap()).unwrap();
        assert!(dxf.matches("DESIGN_TRACK_BED").count() >= 2, "the layer and the bed's polyline on it");
    }
}
