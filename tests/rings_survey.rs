//! The wriggle survey (issue 21, "Must show"): 8 total-station points per
//! ring give the ring's centre and radius within 1 mm.

mod rings_common;

use rings_common::Gen;
use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point2, Point3};
use tunnelscan::rings::{survey_ring, DesignCircle, FitOptions, RingReport};

const R: f64 = 2.75;

/// A straight alignment along +x at z = 0: the section frame at station s has
/// its origin at (s, 0, 0), u = +y (left), v = +z.
fn straight() -> Alignment {
    Alignment::new((0..3).map(|k| Pile { station: 50.0 * k as f64, point: Point3::new(50.0 * k as f64, 0.0, 0.0) }).collect()).unwrap()
}

/// Ring points: 8 around the planted circle (centre (cu, cv), radius r) at
/// station s, each coordinate with noise `noise()`, stations scattered ±5 cm.
fn ring_points(g: &mut Gen, s: f64, cu: f64, cv: f64, r: f64, noise: &mut dyn FnMut(&mut Gen) -> f64) -> (Vec<Point3>, f64) {
    let mut pts = Vec::new();
    for j in 0..8 {
        let deg = 22.5 + 45.0 * j as f64 + g.range(-5.0, 5.0);
        let t = f64::to_radians(deg);
        let x = s + g.range(-0.05, 0.05);
        pts.push(Point3::new(x + noise(g), cu + r * t.sin() + noise(g), cv + r * t.cos() + noise(g)));
    }
    let mean = pts.iter().map(|p| p.x).sum::<f64>() / 8.0;
    (pts, mean)
}

#[test]
fn eight_points_give_centre_and_radius_within_a_millimetre() {
    let a = straight();
    let design = DesignCircle::new(Point2::new(0.0, 0.0), R, None).unwrap();
    let mut g = Gen::new(2026);
    for k in 0..40 {
        let s = 10.0 + 1.2 * k as f64 + 0.6;
        let (cu, cv, r) = (g.range(-0.03, 0.03), g.range(-0.03, 0.03), R + g.range(-0.01, 0.01));
        // 1 mm noise: uniform in ±1 mm on each coordinate.
        let (pts, station) = ring_points(&mut g, s, cu, cv, r, &mut |g| g.range(-0.001, 0.001));
        let ring = survey_ring(&a, Plane::Normal, 500 + k, &pts, &design, &FitOptions::default());
        let row = RingReport::new(ring.ring, ring.station, &ring.fit);
        assert_eq!(row.fit, Some("circle"), "{row:?}");
        assert!(row.reason.as_deref().unwrap_or("").contains("8 points"), "{row:?}");
        assert!((row.station.unwrap() - station).abs() < 1e-9, "{row:?} vs {station}");
        assert!((row.offset_u.unwrap() - cu).abs() < 1e-3 && (row.offset_v.unwrap() - cv).abs() < 1e-3, "{row:?} vs {cu} {cv}");
        assert!((row.diameter_h.unwrap() / 2.0 - r).abs() < 1e-3, "{row:?} vs {r}");
        assert_eq!(row.points, 8);
    }
}

#[test]
fn gaussian_noise_of_one_millimetre_stays_within_its_statistical_bound() {
    // σ = 1 mm per coordinate, 8 points: the centre's error has σ ≈ σ·√(2/8)
    // = 0.5 mm per axis and the radius's σ/√8 = 0.35 mm; their RMS over 200
    // rings is checked against 1.3× that (the chance of exceeding it is far
    // below 1e-6).
    let a = straight();
    let design = DesignCircle::new(Point2::new(0.0, 0.0), R, None).unwrap();
    let mut g = Gen::new(99);
    let (mut sq_c, mut sq_r, n) = (0.0, 0.0, 200);
    for k in 0..n {
        let s = 5.0 + 0.45 * k as f64;
        let (pts, _) = ring_points(&mut g, s, 0.01, -0.02, R, &mut |g| 0.001 * g.normal());
        let f = survey_ring(&a, Plane::Normal, k, &pts, &design, &FitOptions::default()).fit;
        let m = f.measures.unwrap();
        sq_c += (m.offset_u - 0.01).powi(2) + (m.offset_v + 0.02).powi(2);
        sq_r += (m.diameter_h / 2.0 - R).powi(2);
    }
    let (rms_c, rms_r) = ((sq_c / (2 * n) as f64).sqrt(), (sq_r / n as f64).sqrt());
    assert!(rms_c < 1.3 * 0.0005, "centre rms {rms_c}");
    assert!(rms_r < 1.3 * 0.00035, "radius rms {rms_r}");
}

#[test]
fn a_curved_graded_alignment_measures_in_the_ring_plane() {
    // A 300 m curve rising 2 %: stations are the horizontal arc length.
    let piles: Vec<Pile> = (0..11)
        .map(|k| {
            let s = 10.0 * k as f64;
            Pile { station: s, point: Point3::new(300.0 * (s / 300.0).sin(), 300.0 * (1.0 - (s / 300.0).cos()), 0.02 * s) }
        })
        .collect();
    let a = Alignment::new(piles).unwrap();
    let design = DesignCircle::new(Point2::new(0.0, 0.0), R, None).unwrap();
    let frame = a.frame(50.0, Plane::Normal).unwrap();
    let pts: Vec<Point3> = (0..8).map(|j| {
        let t = f64::to_radians(45.0 * j as f64 + 10.0);
        frame.to_world(0.02 + 2.76 * t.sin(), -0.01 + 2.76 * t.cos())
    }).collect();
    let f = survey_ring(&a, Plane::Normal, 1, &pts, &design, &FitOptions::default());
    let m = f.fit.measures.unwrap();
    assert!((f.station.unwrap() - 50.0).abs() < 1e-3, "{f:?}");
    assert!((m.offset_u - 0.02).abs() < 1e-4 && (m.offset_v + 0.01).abs() < 1e-4 && (m.diameter_v - 5.52).abs() < 1e-4, "{m:?}");
}

#[test]
fn bad_survey_rings_give_nulls_and_the_reason() {
    let a = straight();
    let design = DesignCircle::new(Point2::new(0.0, 0.0), R, None).unwrap();
    let two = [Point3::new(10.0, 0.0, R), Point3::new(10.0, R, 0.0)];
    let f = survey_ring(&a, Plane::Normal, 7, &two, &design, &FitOptions::default());
    let row = RingReport::new(f.ring, f.station, &f.fit);
    assert!(row.fit.is_none() && row.offset_u.is_none() && row.reason.as_deref().unwrap_or("").contains("2 points"), "{row:?}");
    let before = [Point3::new(-20.0, 0.0, R), Point3::new(-20.0, R, 0.0), Point3::new(-20.0, 0.0, -R)];
    let f = survey_ring(&a, Plane::Normal, 8, &before, &design, &FitOptions::default());
    assert!(f.station.is_none() && f.fit.reason.as_deref().unwrap_or("").contains("alignment"), "{f:?}");
}
