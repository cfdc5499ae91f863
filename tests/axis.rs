//! The as-built axis (`tunnelscan::axis`) against planted truth: simulated
//! scans (the simulator's ray casting, 2 mm range noise, setups every 10 m)
//! of a curved graded tunnel (plan radius 300 m, 3 % grade) with arch and
//! circle profiles, occlusions and clutter planted on them; a mine-like
//! drift through a 90° bend; a tunnel built off its design by a planted
//! varying offset; and the as-built profile against the simulated one.

mod axis_common;

use axis_common::*;
use tunnelscan::alignment::Plane;
use tunnelscan::axis::{self, AxisOptions, Design, Method};
use tunnelscan::math::{Point2, Real};
use tunnelscan::profile::{ArchParams, CircleParams, PolylineProfile, Profile, ProfileTable};

fn arch() -> Profile {
    Profile::Arch(ArchParams::PAPER)
}

fn circle() -> Profile {
    Profile::Circle(CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: Some(-2.0) })
}

/// A mine-like drift: a flat floor 5 m wide, walls and roof irregular by up
/// to ±0.15 m (a fixed pseudo-random sequence), some 4.5 m high.
fn mine() -> Profile {
    let mut v = vec![Point2::new(2.5, 0.0)];
    let n = 36;
    for k in 0..=n {
        let t = std::f64::consts::PI * k as Real / n as Real;
        let rough = 0.15 * ((k * 7919 % 13) as Real / 6.0 - 1.0);
        let (rx, ry) = (2.5 + rough, 2.5 + rough);
        v.push(Point2::new(rx * t.cos(), 2.0 + ry * t.sin()));
    }
    v.push(Point2::new(-2.5, 0.0));
    Profile::Polyline(PolylineProfile::new(v, 0.2).unwrap())
}

fn derive(points: &[tunnelscan::math::Point3], design: Design) -> axis::AsBuilt {
    axis::derive(points, design, &AxisOptions::default()).unwrap()
}

#[test]
fn curved_graded_tunnel_with_a_design_arch_and_circle() {
    let truth = curved_graded(100.0);
    for (name, profile, seed) in [("arch", arch(), 3), ("circle", circle(), 4)] {
        let pts = occlude(scan(&truth, &profile, seed), &truth, &profile);
        assert!(pts.len() < 400_000, "{}", pts.len());
        let table = ProfileTable::constant(profile.clone());
        let built = derive(&pts, Design { alignment: Some(&truth), profiles: Some(&table) });
        let ([u, v, along], n) = worst(&truth, &built.alignment, 0.0);
        eprintln!("{name}: worst |u| {u:.5} |v| {v:.5} |along| {along:.5} m at {n} stations, {} slices, {} dropped, {} iterations", built.slices.len(), built.dropped.len(), built.iterations);
        for d in &built.dropped {
            eprintln!("  dropped {:.1}: {}", d.station, d.reason);
        }
        assert!(n >= 9, "{name}: {n} stations");
        assert!(u < 0.002 && v < 0.002 && along < 0.005, "{name}: u {u} v {v} along {along}");
        assert!(built.converged, "{name}");
        let want = if name == "circle" { [Method::Ellipse, Method::Circle] } else { [Method::Template, Method::Template] };
        assert!(built.slices.iter().all(|s| want.contains(&s.method)), "{name}");
        // The tunnel is the design: offsets within the axis error.
        let offsets = built.against_design.unwrap();
        assert!(offsets.iter().all(|o| o.u.abs() < 0.002 && o.v.abs() < 0.002 && o.station_shift.abs() < 0.005), "{name}");
    }
}

#[test]
fn without_a_design_the_shape_is_the_true_one_after_a_station_shift() {
    let truth = curved_graded(100.0);
    for (name, profile, seed) in [("arch", arch(), 5), ("circle", circle(), 6)] {
        let pts = occlude(scan(&truth, &profile, seed), &truth, &profile);
        let table = ProfileTable::constant(profile.clone());
        let built = derive(&pts, Design { alignment: None, profiles: Some(&table) });
        assert_eq!(built.alignment.start(), 0.0, "{name}: stations from 0 at the first slice");
        let shift = station_shift(&truth, &built.alignment);
        let ([u, v, along], n) = worst(&truth, &built.alignment, shift);
        eprintln!("{name} (no design): axis {:.2} .. {:.2}", built.alignment.start(), built.alignment.end());
        eprintln!("{name} (no design): shift {shift:.4} m, worst |u| {u:.5} |v| {v:.5} |along| {along:.5} m at {n} stations, {} dropped", built.dropped.len());
        assert!(n >= 9, "{name}: {n} stations");
        assert!(u < 0.002 && v < 0.002 && along < 0.002, "{name}: u {u} v {v} along {along}");
        // Stations increase the way the scan was recorded (setups in station order).
        let t0 = built.alignment.tangent(built.alignment.start()).unwrap();
        assert!(t0.dot(&truth.tangent(truth.start()).unwrap()) > 0.99, "{name}");
        assert!(built.against_design.is_none());
        let rev = axis::derive(&pts, Design { alignment: None, profiles: Some(&table) }, &AxisOptions { reverse: true, start_station: 1000.0, ..AxisOptions::default() }).unwrap();
        assert_eq!(rev.alignment.start(), 1000.0);
        let t_end = built.alignment.tangent(built.alignment.end()).unwrap();
        assert!(rev.alignment.tangent(1000.0).unwrap().dot(&t_end) < -0.99, "{name}: --reverse");
    }
}

#[test]
fn without_a_profile_the_axis_is_the_contour_centroid() {
    let truth = curved_graded(60.0);
    let profile = arch();
    let pts = scan(&truth, &profile, 7);
    let built = derive(&pts, Design::default());
    assert!(built.slices.iter().all(|s| s.method == Method::Contour));
    // The true centroid axis: the design axis moved by the intrados centroid.
    let c = profile.intrados().centroid();
    let centroid_axis = offset(&truth, |_| c.x, |_| c.y);
    let shift = station_shift(&centroid_axis, &built.alignment);
    let ([u, v, _], n) = worst(&centroid_axis, &built.alignment, shift);
    eprintln!("arch, no profile: worst |u| {u:.5} |v| {v:.5} m at {n} stations");
    assert!(n >= 5 && u < 0.003 && v < 0.003, "u {u} v {v}");
}

#[test]
fn a_mine_drift_is_followed_through_a_90_degree_bend() {
    let truth = bend();
    let profile = mine();
    // Rings every 0.2 m: the simulated lining within 0.2 mm of the curve.
    let pts = scan_rings(&truth, &profile, 8, 0.2);
    assert!(pts.len() < 400_000, "{}", pts.len());
    let built = derive(&pts, Design::default());
    let a = &built.alignment;
    // It turns right by 90° from end to end, over the whole drift.
    let turn = heading(&a.tangent(a.end()).unwrap()) - heading(&a.tangent(a.start()).unwrap());
    assert!((turn + 90.0).abs() < 1.0, "turn {turn}°");
    let length = a.horizontal_length(a.start(), a.end()).unwrap();
    let true_length = truth.end() - truth.start();
    assert!(length > true_length - 8.0, "{length} of {true_length} m");
    // Every true axis point (at the contour centroid) lies on it.
    let c = profile.intrados().centroid();
    let centroid_axis = offset(&truth, |_| c.x, |_| c.y);
    let shift = station_shift(&centroid_axis, a);
    let ([u, v, _], n) = worst(&centroid_axis, a, shift);
    eprintln!("mine drift: {} slices, {} dropped, length {length:.2} of {true_length:.2} m, worst |u| {u:.5} |v| {v:.5} m at {n} stations", built.slices.len(), built.dropped.len());
    assert!(n >= 9 && u < 0.005 && v < 0.005, "u {u} v {v}");
    // With the drawn profile as the design template, within 2 mm.
    let table = ProfileTable::constant(profile.clone());
    let built = derive(&pts, Design { alignment: None, profiles: Some(&table) });
    let shift = station_shift(&truth, &built.alignment);
    let ([u, v, _], n) = worst(&truth, &built.alignment, shift);
    eprintln!("mine drift with its template: worst |u| {u:.5} |v| {v:.5} m at {n} stations");
    assert!(n >= 9 && u < 0.002 && v < 0.002, "u {u} v {v}");
}

#[test]
fn built_off_the_design_the_planted_offsets_are_recovered() {
    let design = curved_graded(100.0);
    let du = |s: Real| 0.04 * (std::f64::consts::TAU * s / 60.0).sin();
    let dv = |s: Real| 0.025 * (std::f64::consts::TAU * s / 45.0).cos() - 0.01;
    let built_truth = offset(&design, du, dv);
    let profile = arch();
    let pts = occlude(scan(&built_truth, &profile, 9), &built_truth, &profile);
    let table = ProfileTable::constant(profile);
    let built = derive(&pts, Design { alignment: Some(&design), profiles: Some(&table) });
    let offsets = built.against_design.as_ref().unwrap();
    assert!(offsets.len() > 80, "{}", offsets.len());
    let (mut wu, mut wv) = (0.0f64, 0.0f64);
    for o in offsets {
        wu = wu.max((o.u - du(o.station)).abs());
        wv = wv.max((o.v - dv(o.station)).abs());
    }
    eprintln!("planted offsets: worst |Δu| {wu:.5} |Δv| {wv:.5} m over {} slices", offsets.len());
    assert!(wu < 0.001 && wv < 0.001, "Δu {wu} Δv {wv}");
    // The built axis's own stations are the design's chainage.
    let l = design.locate(&built.alignment.position(50.0).unwrap(), Plane::Normal).unwrap();
    assert!((l.station - 50.0).abs() < 0.005, "{}", l.station);
}

#[test]
fn the_as_built_profile_reproduces_the_simulated_one() {
    let truth = curved_graded(40.0);
    // Without a profile the axis is the contour's centroid, which a vehicle
    // hiding the lining moves (module doc of `axis`): that scan has no
    // occlusions.
    for (name, profile, seed, design_profile) in [("arch", arch(), 10, true), ("arch, no profile", arch(), 11, false)] {
        let pts = if design_profile { occlude(scan(&truth, &profile, seed), &truth, &profile) } else { scan(&truth, &profile, seed) };
        let table = ProfileTable::constant(profile.clone());
        let design = Design { alignment: Some(&truth), profiles: design_profile.then_some(&table) };
        let built = derive(&pts, design);
        let opts = AxisOptions { profile_station: Some(20.0), ..AxisOptions::default() };
        let p = axis::built_profile(&pts, &built, design, &opts).unwrap();
        // Without a profile the axis is the contour centroid: compare about it.
        let shift = if design_profile { Point2::origin().coords } else { profile.intrados().centroid().coords };
        let d: Vec<Real> = p.intrados_vertices().iter().map(|q| profile.deviation(&(q + shift))).collect();
        let rms = (d.iter().map(|x| x * x).sum::<Real>() / d.len() as Real).sqrt();
        eprintln!("{name}: as-built profile RMS {rms:.5} m over {} vertices", d.len());
        assert!(rms < 0.002, "{name}: RMS {rms}");
    }
}
