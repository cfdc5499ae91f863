//! Section statistics on synthetic scans with known truth: a bulge of known
//! area (overbreak) and a dent (underbreak), mountain points left out, clear
//! width and crown height.

use std::f64::consts::PI;
use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::section::{cut_scan, SliceOptions, StatsOptions};

fn curved() -> Alignment {
    let r = 400.0;
    let piles = (0..=10)
        .map(|i| {
            let s = i as Real * 10.0;
            Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.01 * s) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

/// Scan of the template at station `s`: the arch at radius `a + bump(φ)`,
/// walls and floor on the design, and `mountain` points 10 m out; each point
/// a few mm off the plane (inside the slab).
fn scan(a_: &Alignment, s: Real, bump: impl Fn(Real) -> Real, mountain: usize) -> Vec<Point3> {
    let p = ArchParams::PAPER;
    let (a, h) = (p.inner_radius(), p.wall_height);
    let f = a_.frame(s, Plane::Normal).unwrap();
    let mut pts = Vec::new();
    let off = |k: usize| ((k % 7) as Real - 3.0) * 0.005;
    for k in 0..3600 {
        let phi = (k as Real + 0.5) / 3600.0 * PI;
        let r = a + bump(phi);
        pts.push(f.to_world(r * phi.cos(), h + r * phi.sin()) + f.normal * off(k));
    }
    for k in 0..400 {
        let v = (k as Real + 0.5) / 400.0 * h;
        pts.push(f.to_world(a, v) + f.normal * off(k));
        pts.push(f.to_world(-a, v) + f.normal * off(k + 3));
    }
    for k in 0..800 {
        let u = -a + (k as Real + 0.5) / 800.0 * 2.0 * a;
        pts.push(f.to_world(u, 0.0) + f.normal * off(k));
    }
    for k in 0..mountain {
        let phi = k as Real / mountain as Real * PI;
        pts.push(f.to_world(14.0 * phi.cos(), h + 14.0 * phi.sin()));
    }
    pts
}

#[test]
fn bulge_and_dent_areas_match_closed_form() {
    let al = curved();
    let s = 52.0;
    let (d_over, d_under) = (0.2, 0.1);
    let (o0, o1) = (60f64.to_radians(), 90f64.to_radians());
    let (u0, u1) = (120f64.to_radians(), 140f64.to_radians());
    let bump = |phi: Real| {
        if (o0..o1).contains(&phi) {
            d_over
        } else if (u0..u1).contains(&phi) {
            -d_under
        } else {
            0.0
        }
    };
    let pts = scan(&al, s, bump, 50);
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let secs = cut_scan(&al, &table, &[s], &SliceOptions::default(), &pts).unwrap();
    let st = secs[0].stats(&StatsOptions::default());
    let a = ArchParams::PAPER.inner_radius();
    let over = 0.5 * ((a + d_over).powi(2) - a * a) * (o1 - o0);
    let under = 0.5 * (a * a - (a - d_under).powi(2)) * (u1 - u0);
    assert!((st.overbreak_area - over).abs() / over < 0.03, "overbreak {} vs {over}", st.overbreak_area);
    assert!((st.underbreak_area - under).abs() / under < 0.03, "underbreak {} vs {under}", st.underbreak_area);
    assert_eq!(st.slab_points, pts.len());
    assert_eq!(st.left_out, 50, "mountain points stay in the section but are not counted");
    assert_eq!(st.points, pts.len() - 50);
    assert!((st.max_outward.unwrap() - d_over).abs() < 1e-6);
    assert!((st.max_inward.unwrap() + d_under).abs() < 1e-6);
    // Sectors count from the crown, positive left: the scan's polar angle φ
    // (from +u) is 90° − that. The bulge over φ ∈ [60°, 90°) fills the sector
    // [0°, 10°) from the crown ... [20°, 30°); φ ∈ [150°, 160°) is the design
    // sector [−70°, −60°); the sectors cover −180° .. 180° in 10° steps.
    let sec = |deg: Real| st.sectors.iter().find(|x| x.from_deg <= deg && deg < x.to_deg).unwrap();
    assert_eq!((sec(25.0).from_deg, sec(25.0).to_deg), (20.0, 30.0));
    assert!((sec(25.0).mean.unwrap() - d_over).abs() < 1e-6);
    assert!((sec(5.0).mean.unwrap() - d_over).abs() < 1e-6);
    assert!(sec(-65.0).mean.unwrap().abs() < 1e-6);
    assert!(sec(35.0).mean.unwrap().abs() < 1e-6);
    assert_eq!((st.sectors[0].from_deg, st.sectors.last().unwrap().to_deg, st.sectors.len()), (-180.0, 180.0, 36));
    // The strip at springing height also holds arch points just above it (u < a).
    assert!((st.clear_width.unwrap() - 2.0 * a).abs() < 1e-4, "{:?}", st.clear_width);
    assert!((st.design_clear_width.unwrap() - 2.0 * a).abs() < 1e-6);
    assert!((st.design_crown_height.unwrap() - (ArchParams::PAPER.wall_height + a)).abs() < 1e-6);
}

#[test]
fn design_scan_has_zero_statistics_and_crown_height() {
    let al = curved();
    let pts = scan(&al, 30.0, |_| 0.0, 0);
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let secs = cut_scan(&al, &table, &[30.0], &SliceOptions::default(), &pts).unwrap();
    let st = secs[0].stats(&StatsOptions::default());
    assert!(st.rms.unwrap() < 1e-6 && st.overbreak_area < 1e-4 && st.underbreak_area < 1e-4, "{st:?}");
    let p = ArchParams::PAPER;
    assert!((st.crown_height.unwrap() - (p.wall_height + p.inner_radius())).abs() < 1e-3);
    // Floor bins below the centre are sparse (1 cm spacing at 1.56 m: ~3 points per degree).
    assert!(st.area_coverage > 0.95, "{}", st.area_coverage);
}

#[test]
fn empty_section_has_no_statistics() {
    let al = curved();
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let secs = cut_scan(&al, &table, &[30.0], &SliceOptions::default(), &[]).unwrap();
    let st = secs[0].stats(&StatsOptions::default());
    assert_eq!((st.points, st.mean, st.overbreak_area), (0, None, 0.0));
}
