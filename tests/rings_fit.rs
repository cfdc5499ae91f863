//! The per-ring fit on simulated rings with planted truth (issue 21, "Must
//! show"): ellipses with centre offsets, ovalisation and axis angles, 1.5 mm
//! radial noise, occluded sectors, a track bed and clutter; the fallbacks and
//! bad input.

mod rings_common;

use rings_common::{angle_diff, occluded, Gen, Planted};
use tunnelscan::math::Point2;
use tunnelscan::rings::collect::Selection;
use tunnelscan::rings::{fit_rings, DesignCircle, FitOptions, RingCollector, RingLayout, RingReport};

const R: f64 = 2.75;
const INVERT: f64 = -2.0;
const WIDTH: f64 = 1.2;

fn design() -> DesignCircle {
    DesignCircle::new(Point2::new(0.0, 0.0), R, Some(INVERT)).unwrap()
}

/// Adds ring `k` (its start face at `k·WIDTH`) of `planted` to `c`'s buffers:
/// `n` draws of lining points outside the occluded sectors `gaps` with radial
/// noise `sigma`, the track bed, clutter within the band and far outliers.
fn simulate_ring(c: &RingCollector, buf: &mut tunnelscan::rings::RingBuffers, k: usize, planted: &Planted, (n, sigma, gaps): (usize, f64, &[(f64, f64)]), g: &mut Gen) {
    let start = k as f64 * WIDTH;
    for _ in 0..n {
        let s = start + g.range(0.0, WIDTH);
        let deg = g.range(-180.0, 180.0);
        if occluded(deg, gaps) {
            continue;
        }
        let (u, v) = planted.at(deg);
        let (du, dv) = (u - planted.cu, v - planted.cv);
        let r = (du * du + dv * dv).sqrt();
        let e = sigma * g.normal();
        c.add(s, Point2::new(u + e * du / r, v + e * dv / r), buf);
    }
    // The track bed, v = invert.
    for _ in 0..n / 10 {
        c.add(start + g.range(0.0, WIDTH), Point2::new(g.range(-1.8, 1.8), INVERT + 0.001 * g.normal()), buf);
    }
    // Cables and brackets inside the lining, within the band; equipment far inside.
    for _ in 0..n / 25 {
        let t = g.range(-130.0f64, 130.0).to_radians();
        let r = R - g.range(0.04, 0.09);
        c.add(start + g.range(0.0, WIDTH), Point2::new(r * t.sin(), r * t.cos()), buf);
        let r = R - g.range(0.5, 1.5);
        c.add(start + g.range(0.0, WIDTH), Point2::new(r * t.sin(), r * t.cos()), buf);
    }
}

fn check(report: &RingReport, p: &Planted) {
    let d = 2.0 * R;
    let m = |v: Option<f64>| v.unwrap_or(f64::NAN);
    assert_eq!(report.fit, Some("ellipse"), "{report:?}");
    assert!((m(report.offset_u) - p.cu).abs() < 1e-3, "offset_u {report:?} vs {p:?}");
    assert!((m(report.offset_v) - p.cv).abs() < 1e-3, "offset_v {report:?} vs {p:?}");
    assert!((m(report.diameter_h) - p.chord(0.0)).abs() < 1e-3, "diameter_h {report:?} vs {}", p.chord(0.0));
    assert!((m(report.diameter_v) - p.chord(std::f64::consts::FRAC_PI_2)).abs() < 1e-3, "diameter_v {report:?}");
    assert!((m(report.major) - p.major).abs() < 1e-3 && (m(report.minor) - p.minor).abs() < 1e-3, "axes {report:?}");
    let ovality = (p.major - p.minor) / d;
    assert!((m(report.ovality) - ovality).abs() < 2e-4, "ovality {report:?} vs {ovality}");
    if ovality >= 2e-3 {
        // Axis angles are defined modulo 180°.
        let diff = angle_diff(2.0 * m(report.major_axis_deg), 2.0 * p.angle_deg) / 2.0;
        assert!(diff.abs() < 2.0, "major_axis_deg {report:?} vs {}", p.angle_deg);
        let a = m(report.major_axis_deg);
        assert!(a > -90.0 && a <= 90.0, "{a}");
    }
    assert!(m(report.rms) < 3e-3, "rms {report:?}");
}

#[test]
fn planted_ellipses_are_recovered_within_a_millimetre() {
    let planted = [
        Planted { cu: 0.012, cv: -0.008, major: 5.53, minor: 5.47, angle_deg: 30.0 },
        Planted { cu: -0.005, cv: 0.004, major: 5.512, minor: 5.496, angle_deg: -60.0 },
        Planted { cu: 0.0, cv: 0.0, major: 5.5, minor: 5.5, angle_deg: 0.0 },
        Planted { cu: 0.003, cv: 0.02, major: 5.52, minor: 5.48, angle_deg: 90.0 },
        Planted { cu: -0.015, cv: -0.01, major: 5.515, minor: 5.489, angle_deg: 75.0 },
    ];
    let layout = RingLayout::regular(WIDTH, 101, 0.0, WIDTH * planted.len() as f64 - 0.01, &[]).unwrap();
    let c = RingCollector::new(layout, design(), Selection::default()).unwrap();
    let mut buf = c.buffers();
    let mut g = Gen::new(7);
    // Below the track bed (|angle| > 136.7°) and a cable tray's shadow.
    let gaps = [(-180.0, -137.0), (137.0, 180.0), (60.0, 75.0)];
    for (k, p) in planted.iter().enumerate() {
        simulate_ring(&c, &mut buf, k, p, (6000, 0.0015, &gaps), &mut g);
    }
    assert!(buf.counts.on_bed > 0 && buf.counts.outside_band > 0, "{:?}", buf.counts);
    let reports = fit_rings(&c, &buf, &FitOptions::default());
    assert_eq!(reports.len(), planted.len());
    for (r, p) in reports.iter().zip(&planted) {
        check(r, p);
        assert!(r.coverage_deg > 260.0 && r.coverage_deg < 280.0, "{r:?}");
    }
    assert_eq!(reports[0].ring, 101);
    assert!((reports[0].station.unwrap() - 0.6).abs() < 1e-12);
    // Deterministic: the same input gives the same fit.
    assert_eq!(fit_rings(&c, &buf, &FitOptions::default()), reports);
}

#[test]
fn small_coverage_or_few_points_fall_back_to_a_circle() {
    let layout = RingLayout::regular(WIDTH, 1, 0.0, 2.0 * WIDTH + 0.5, &[]).unwrap();
    let c = RingCollector::new(layout, design(), Selection::default()).unwrap();
    let mut buf = c.buffers();
    let mut g = Gen::new(3);
    let p = Planted { cu: 0.01, cv: -0.006, major: 5.5, minor: 5.5, angle_deg: 0.0 };
    // Ring 1: the crown only (100°).
    simulate_ring(&c, &mut buf, 0, &p, (4000, 0.001, &[(-180.0, -50.0), (50.0, 180.0)]), &mut g);
    // Ring 2: 15 points all round.
    for k in 0..15 {
        let (u, v) = p.at(-130.0 + k as f64 * 18.0);
        c.add(WIDTH + 0.6, Point2::new(u, v), &mut buf);
    }
    // Ring 3: 2 points.
    c.add(2.0 * WIDTH + 0.6, Point2::new(0.0, R), &mut buf);
    c.add(2.0 * WIDTH + 0.6, Point2::new(R, 0.0), &mut buf);
    let r = fit_rings(&c, &buf, &FitOptions::default());
    assert_eq!(r[0].fit, Some("circle"), "{:?}", r[0]);
    assert!(r[0].reason.as_deref().unwrap_or("").contains("cover 9"), "{:?}", r[0]);
    assert!((r[0].offset_u.unwrap() - 0.01).abs() < 1e-3 && (r[0].offset_v.unwrap() + 0.006).abs() < 1e-3, "{:?}", r[0]);
    assert!((r[0].diameter_h.unwrap() - 5.5).abs() < 2e-3 && r[0].ovality.is_none() && r[0].major_axis_deg.is_none(), "{:?}", r[0]);
    assert_eq!(r[1].fit, Some("circle"));
    assert!(r[1].reason.as_deref().unwrap_or("").contains("15 points"), "{:?}", r[1]);
    assert!((r[1].offset_u.unwrap() - 0.01).abs() < 1e-6 && (r[1].diameter_v.unwrap() - 5.5).abs() < 1e-6, "{:?}", r[1]);
    assert_eq!(r[2].fit, None);
    assert!(r[2].offset_u.is_none() && r[2].diameter_h.is_none() && r[2].rms.is_none());
    assert!(r[2].reason.as_deref().unwrap_or("").contains("2 points"), "{:?}", r[2]);
}

#[test]
fn a_layout_not_covering_the_scan_counts_the_points_beyond_it() {
    let layout = RingLayout::regular(WIDTH, 1, 10.0, 13.0, &[]).unwrap();
    let c = RingCollector::new(layout, design(), Selection::default()).unwrap();
    let mut buf = c.buffers();
    let mut g = Gen::new(5);
    let p = Planted { cu: 0.0, cv: 0.0, major: 5.5, minor: 5.5, angle_deg: 0.0 };
    // The scan covers stations 0 .. 12 (rings k = 0..9 of WIDTH); the layout 10 .. 13.6.
    for k in 0..10 {
        simulate_ring(&c, &mut buf, k, &p, (500, 0.001, &[]), &mut g);
    }
    assert!(buf.counts.outside_layout > 3000, "{:?}", buf.counts);
    let r = fit_rings(&c, &buf, &FitOptions::default());
    assert_eq!(r.len(), 3);
    assert_eq!((r[0].fit, r[1].fit), (Some("ellipse"), Some("ellipse")), "{r:?}");
    assert_eq!(r[2].fit, None, "{:?}", r[2]);
    assert!(r[2].reason.as_deref().unwrap_or("").contains("no points"), "{:?}", r[2]);
}

#[test]
fn a_rings_csv_with_decreasing_stations_names_the_line() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("build_log.csv");
    std::fs::write(&path, "ring,station,key_deg\n1,100.0,0\n2,101.2,36\n3,101.0,72\n").unwrap();
    let e = tunnelscan::io::rings::read_ring_log(&path).unwrap_err().to_string();
    assert!(e.contains("build_log.csv") && e.contains("line 4") && e.contains("ring 3") && e.contains("101"), "{e}");
    std::fs::write(&path, "ring,station,key_deg\n1,100.0,0\n2,101.2,36\n3,102.4,72\n").unwrap();
    let log = tunnelscan::io::rings::read_ring_log(&path).unwrap();
    let layout = RingLayout::from_log(&log, None, &[0.0, 72.0]).unwrap();
    assert_eq!(layout.ring_at(102.0).unwrap().number, 2);
    assert!((layout.rings()[2].end - 103.6).abs() < 1e-9);
    assert_eq!(layout.ring_joints_deg(&layout.rings()[1]), vec![36.0, 108.0]);
}
