//! The axis stage of a run (`[axis] from_scan = true`, `axis::workflow`)
//! against planted truth: a simulated scan of a curved, graded tunnel
//! (plan radius 300 m, 3 % grade, the paper's arch, occlusions and clutter)
//! written as LAS and read back as a run reads it (`io::axis::from_scan`),
//! with no design alignment: the centreline a run would use lies on the
//! true axis after a rigid station shift, the as-built profile is the
//! simulated one, and the stage's record is what `tunnelscan axis` prints.

mod axis_common;
mod support;

use axis_common::*;
use tunnelscan::axis::workflow::FromScan;
use tunnelscan::axis::{AxisOptions, Design, Method};
use tunnelscan::io::formats::ReadOptions;
use tunnelscan::math::{Iso3, Real, Vector3};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::registration::Transform;

fn arch() -> Profile {
    Profile::Arch(ArchParams::PAPER)
}

#[test]
fn without_a_design_the_run_centreline_is_the_true_axis_after_a_station_shift() {
    let d = tempfile::tempdir().unwrap();
    let truth = curved_graded(100.0);
    let profile = arch();
    let pts = occlude(scan(&truth, &profile, 31), &truth, &profile);
    let las = d.path().join("scan.las");
    support::write_las(&las, &pts);
    // The design profile known (a standard section), the alignment not.
    let table = ProfileTable::constant(profile.clone());
    let settings = FromScan { options: AxisOptions::default(), profile: true };
    let stage = tunnelscan::io::axis::from_scan(&las, &ReadOptions::default(), None, Design { alignment: None, profiles: Some(&table) }, &settings).unwrap();
    let axis = stage.alignment();
    assert_eq!(axis.start(), 0.0);
    let shift = station_shift(&truth, axis);
    let ([u, v, along], n) = worst(&truth, axis, shift);
    eprintln!("run axis, no design alignment: shift {shift:.4} m, worst |u| {u:.5} |v| {v:.5} |along| {along:.5} m at {n} stations of 10 m");
    assert!(n >= 9, "{n} stations");
    assert!(u < 0.002 && v < 0.002 && along < 0.002, "u {u} v {v} along {along}");
    assert!(stage.built.slices.iter().all(|s| s.method == Method::Template));
    // The as-built profile (the run's design profile) is the simulated arch.
    assert!(matches!(stage.profiles().unwrap().at(50.0), Profile::Polyline(_)));
    let dev: Vec<Real> = stage.profile.as_ref().unwrap().intrados_vertices().iter().map(|q| profile.deviation(q)).collect();
    let rms = (dev.iter().map(|x| x * x).sum::<Real>() / dev.len() as Real).sqrt();
    eprintln!("run axis: as-built profile RMS {rms:.5} m over {} vertices", dev.len());
    assert!(rms < 0.002, "RMS {rms}");
    // The centreline is the curve its piles CSV reads back as.
    let csv = d.path().join("axis.csv");
    std::fs::write(&csv, tunnelscan::io::axis::piles_csv(axis)).unwrap();
    let back = tunnelscan::io::alignment::read_alignment(&csv, None, None).unwrap().alignment;
    for k in 0..=40 {
        let s = axis.start() + (axis.end() - axis.start()) * k as Real / 40.0;
        assert_eq!(back.position(s).unwrap(), axis.position(s).unwrap(), "{s}");
    }
    // The record for the summary: one slice row per kept slice, no design offsets.
    let record = serde_json::to_value(stage.record().unwrap()).unwrap();
    assert_eq!(record["slices"].as_array().unwrap().len(), stage.built.slices.len());
    assert_eq!(record["axis"]["start"], 0.0);
    assert!(record["against_design"].is_null() && stage.against_design().is_none());
    assert!(record["profile"]["vertices"].as_u64().unwrap() > 20);
}

#[test]
fn with_no_design_at_all_the_axis_is_the_contour_centroid_and_the_profile_is_drawn_about_it() {
    let d = tempfile::tempdir().unwrap();
    let truth = curved_graded(60.0);
    let profile = arch();
    let pts = scan(&truth, &profile, 32);
    let las = d.path().join("scan.las");
    support::write_las(&las, &pts);
    let settings = FromScan { options: AxisOptions { start_station: 1000.0, ..AxisOptions::default() }, profile: true };
    let stage = tunnelscan::io::axis::from_scan(&las, &ReadOptions::default(), None, Design::default(), &settings).unwrap();
    let axis = stage.alignment();
    assert_eq!(axis.start(), 1000.0);
    // The true centroid axis: the design axis moved by the intrados centroid.
    let c = profile.intrados().centroid();
    let centroid_axis = offset(&truth, |_| c.x, |_| c.y);
    let shift = station_shift(&centroid_axis, axis);
    let ([u, v, along], n) = worst(&centroid_axis, axis, shift);
    eprintln!("run axis, no design: shift {shift:.4} m, worst |u| {u:.5} |v| {v:.5} |along| {along:.5} m at {n} stations of 10 m");
    assert!(n >= 5, "{n} stations");
    assert!(u < 0.004 && v < 0.004 && along < 0.004, "u {u} v {v} along {along}");
    // The as-built profile about that axis is the arch moved by its centroid.
    let dev: Vec<Real> = stage.profile.as_ref().unwrap().intrados_vertices().iter().map(|q| profile.deviation(&(q + c.coords))).collect();
    let rms = (dev.iter().map(|x| x * x).sum::<Real>() / dev.len() as Real).sqrt();
    eprintln!("run axis, no design: as-built profile RMS {rms:.5} m");
    assert!(rms < 0.003, "RMS {rms}");
}

#[test]
fn a_registered_scan_is_moved_into_the_frame_before_its_axis_is_derived() {
    let d = tempfile::tempdir().unwrap();
    let truth = curved_graded(40.0);
    let profile = arch();
    let pts = scan(&truth, &profile, 33);
    // The scan in a scanner frame: the truth moved by a planted rigid motion;
    // the registration (its inverse) brings it back.
    let turn = Iso3::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 0.4));
    let start = turn * truth.position(0.0).unwrap();
    let motion = Transform::from_isometry(&Iso3::new(Vector3::new(5.0 - start.x, 3.0 - start.y, 1.0 - start.z), Vector3::new(0.0, 0.0, 0.4)));
    let scanner: Vec<_> = pts.iter().map(|p| motion.apply(p)).collect();
    let las = d.path().join("scan.las");
    support::write_las(&las, &scanner);
    let table = ProfileTable::constant(profile);
    let design = Design { alignment: Some(&truth), profiles: Some(&table) };
    let settings = FromScan { options: AxisOptions::default(), profile: false };
    let stage = tunnelscan::io::axis::from_scan(&las, &ReadOptions::default(), Some(&motion.inverse()), design, &settings).unwrap();
    assert!(stage.profile.is_none() && stage.profiles().is_none());
    let ([u, v, along], n) = worst(&truth, stage.alignment(), 0.0);
    eprintln!("registered scan: worst |u| {u:.5} |v| {v:.5} |along| {along:.5} m at {n} stations");
    assert!(n >= 3 && u < 0.002 && v < 0.002 && along < 0.005, "u {u} v {v} along {along}");
    // Built on the design: the offsets against it within the axis error.
    let offsets = stage.against_design().unwrap();
    assert!(offsets.iter().all(|o| o.u.abs() < 0.002 && o.v.abs() < 0.002), "{offsets:?}");
}

fn run(dir: &std::path::Path, toml: &str) -> std::process::Output {
    std::fs::write(dir.join("tunnel.toml"), toml).unwrap();
    std::process::Command::new(env!("CARGO_BIN_EXE_tunnelscan")).current_dir(dir).args(["run", "tunnel.toml", "--out", "out", "--quiet"]).output().unwrap()
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("out/summary.json")).unwrap()).unwrap()
}

#[test]
fn run_monitors_a_tunnel_without_design_data_against_its_own_axis_and_profile() {
    let d = tempfile::tempdir().unwrap();
    let truth = curved_graded(60.0);
    let profile = arch();
    // No occlusions: without a profile the axis is the contour's centroid,
    // which a vehicle hiding the lining moves (module doc of `axis`).
    support::write_las(&d.path().join("scan.las"), &scan(&truth, &profile, 34));
    let o = run(d.path(), "scan = \"scan.las\"\n[sections]\nevery = 10\n[axis]\nfrom_scan = true\n");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(d.path());
    let axis = &s["axis"];
    assert_eq!(axis["axis"]["start"], 0.0);
    assert!(axis["slices"].as_array().unwrap().len() > 50, "{}", axis["axis"]);
    assert!(axis["against_design"].is_null());
    assert_eq!(s["registration"]["identity"], true);
    // The centreline the run used is the written axis.csv, on the true
    // (centroid) axis after a station shift.
    let out = d.path().join("out");
    let derived = tunnelscan::io::alignment::read_alignment(&out.join("axis.csv"), None, None).unwrap().alignment;
    let c = profile.intrados().centroid();
    let centroid_axis = offset(&truth, |_| c.x, |_| c.y);
    let shift = station_shift(&centroid_axis, &derived);
    let ([u, v, _], n) = worst(&centroid_axis, &derived, shift);
    eprintln!("run, no design: worst |u| {u:.5} |v| {v:.5} m at {n} stations");
    assert!(n >= 5 && u < 0.004 && v < 0.004, "u {u} v {v}");
    // Measured against its own as-built profile: the deviations are the noise.
    let rms = s["deviation"]["rms"].as_f64().unwrap();
    eprintln!("run, no design: deviation RMS {rms:.5} m against the as-built profile");
    assert!(rms < 0.004, "{rms}");
    let sections = s["sections"].as_array().unwrap();
    assert_eq!(sections[0]["station"], 0.0);
    assert!(sections.len() >= 6, "{}", sections.len());
    let built = tunnelscan::io::profile::read_profile(&out.join("built_profile.toml")).unwrap();
    assert!((built.at(0.0).intrados().area() - profile.intrados().area()).abs() < 0.01 * profile.intrados().area());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Axis from the scan") && html.contains("identity") && !html.contains("axis-chart"));
    // Without `[axis] from_scan` the same project is refused.
    let o = run(d.path(), "scan = \"scan.las\"\n[sections]\nevery = 10\n");
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing field `piles`"));
}

#[test]
fn run_charts_the_built_axis_against_the_design() {
    let d = tempfile::tempdir().unwrap();
    let design = curved_graded(60.0);
    let du = |s: Real| 0.03 * (std::f64::consts::TAU * s / 60.0).sin();
    let dv = |s: Real| 0.02 * (std::f64::consts::TAU * s / 45.0).cos() - 0.01;
    let built_truth = offset(&design, du, dv);
    let profile = arch();
    // No clutter: the deviations below are the lining's, not a pipe's.
    support::write_las(&d.path().join("scan.las"), &scan(&built_truth, &profile, 35));
    std::fs::write(d.path().join("design.csv"), tunnelscan::io::axis::piles_csv(&design)).unwrap();
    std::fs::write(d.path().join("arch.toml"), "kind = \"straight-wall-arch\"\n").unwrap();
    let o = run(d.path(), "piles = \"design.csv\"\nprofile = \"arch.toml\"\nscan = \"scan.las\"\n[sections]\nevery = 10\n[axis]\nfrom_scan = true\n");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(d.path());
    let offsets = s["axis"]["against_design"].as_array().unwrap();
    assert!(offsets.len() > 50, "{}", offsets.len());
    let (mut wu, mut wv) = (0.0f64, 0.0f64);
    for o in offsets {
        let st = o["station"].as_f64().unwrap();
        wu = wu.max((o["u"].as_f64().unwrap() - du(st)).abs());
        wv = wv.max((o["v"].as_f64().unwrap() - dv(st)).abs());
    }
    eprintln!("run with a design: planted offsets recovered within |Δu| {wu:.5} |Δv| {wv:.5} m over {} slices", offsets.len());
    assert!(wu < 0.001 && wv < 0.001, "Δu {wu} Δv {wv}");
    assert!(s["axis"]["profile"].is_null() && s["axis"]["profile_toml"].is_null());
    // Measured along the built axis against the design profile: the
    // planted offsets are not deviations.
    let rms = s["deviation"]["rms"].as_f64().unwrap();
    eprintln!("run with a design: deviation RMS {rms:.5} m along the built axis");
    assert!(rms < 0.004, "{rms}");
    let html = std::fs::read_to_string(d.path().join("out/report.html")).unwrap();
    let chart = html.split("<figure class=\"axis-chart\">").nth(1).expect("the built-axis chart").split("</figure>").next().unwrap();
    assert_eq!(chart.matches("<circle").count(), 2 * offsets.len());
    assert!(html.contains("As-built axis against the design"));
}
