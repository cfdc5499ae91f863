//! Joint steps on simulated rings with planted dislocations (issue 21, "Must
//! show"): 3–10 mm steps found at the right joint and angle within 1 mm.

mod rings_common;

use rings_common::{angle_diff, Gen};
use tunnelscan::math::Point2;
use tunnelscan::rings::collect::Selection;
use tunnelscan::rings::{ring_joint_steps, segment_joint_steps, DesignCircle, JointKind, JointOptions, RingCollector, RingLayout};

const R: f64 = 2.75;
const WIDTH: f64 = 1.2;
const JOINTS: [f64; 6] = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0];

/// A drive of 4 rings, design circles with 1.5 mm radial noise, except:
/// ring 13 stands out by 7 mm in [40°, 70°), and in ring 12 the segment
/// between its (key-rotated) joints at 75° and 135° stands in by 4 mm.
fn drive() -> (RingCollector, tunnelscan::rings::RingBuffers) {
    let log: Vec<_> = (0..4).map(|k| tunnelscan::rings::LogRing { number: 11 + k, station: k as f64 * WIDTH, key_deg: Some(if k == 1 { 15.0 } else { 0.0 }) }).collect();
    let layout = RingLayout::from_log(&log, Some(WIDTH), &JOINTS).unwrap();
    let design = DesignCircle::new(Point2::new(0.0, 0.2), R, None).unwrap();
    let c = RingCollector::new(layout, design, Selection::default()).unwrap();
    let mut buf = c.buffers();
    let mut g = Gen::new(11);
    for k in 0..4 {
        for _ in 0..40_000 {
            let s = k as f64 * WIDTH + g.range(0.0, WIDTH);
            let deg = g.range(-180.0, 180.0);
            let mut r = R + 0.0015 * g.normal();
            if k == 2 && (40.0..70.0).contains(&deg) {
                r += 0.007;
            }
            if k == 1 && (75.0..135.0).contains(&deg) {
                r -= 0.004;
            }
            let t = deg.to_radians();
            c.add(s, Point2::new(r * t.sin(), 0.2 + r * t.cos()), &mut buf);
        }
    }
    (c, buf)
}

#[test]
fn a_ring_joint_step_is_found_at_its_joint_and_angle() {
    let (c, buf) = drive();
    let joints = ring_joint_steps(&c, &buf, &JointOptions::default()).unwrap();
    assert_eq!(joints.len(), 3);
    for j in &joints {
        assert_eq!(j.kind, JointKind::Ring);
        assert_eq!(j.sectors.len(), 36);
        assert_eq!(j.next_ring, Some(j.ring + 1));
    }
    // Ring 13 stands out by 7 mm: +7 mm at the joint 12→13, −7 mm at 13→14.
    let (a, b, d) = (&joints[0], &joints[1], &joints[2]);
    assert!((b.station - 2.0 * WIDTH).abs() < 1e-12 && (b.ring, b.next_ring) == (12, Some(13)));
    let max_b = b.max_step.unwrap();
    assert!((max_b - 0.007).abs() < 1e-3, "{b:?}");
    assert!((40.0..70.0).contains(&b.max_step_deg.unwrap()), "{b:?}");
    assert!((d.max_step.unwrap() + 0.007).abs() < 1e-3 && (40.0..70.0).contains(&d.max_step_deg.unwrap()), "{d:?}");
    // Every sector within 1 mm of the planted step (sectors the planted
    // edges cross are left out): at 12→13 ring 13's +7 mm and ring 12's
    // inward segment [75°, 135°), seen from its later neighbour as +4 mm.
    let planted = |from: f64, to: f64, inward: f64| {
        if from >= 40.0 && to <= 70.0 {
            Some(0.007)
        } else if from >= 80.0 && to <= 130.0 {
            Some(inward)
        } else if to <= 40.0 || from >= 140.0 {
            Some(0.0)
        } else {
            None
        }
    };
    for s in &b.sectors {
        if let Some(p) = planted(s.from_deg, s.to_deg, 0.004) {
            assert!((s.step.unwrap() - p).abs() < 1e-3, "{s:?} planted {p}");
        }
    }
    // At 11→12 only ring 12's inward segment: −4 mm.
    for s in &a.sectors {
        if let Some(p) = planted(s.from_deg, s.to_deg, -0.004) {
            let p = if s.from_deg >= 40.0 && s.to_deg <= 70.0 { 0.0 } else { p };
            assert!((s.step.unwrap() - p).abs() < 1e-3, "{s:?} planted {p}");
        }
    }
    assert!((a.max_step.unwrap() + 0.004).abs() < 1e-3 && (75.0..135.0).contains(&a.max_step_deg.unwrap()), "{a:?}");
}

#[test]
fn a_segment_joint_step_is_found_at_its_joint() {
    let (c, buf) = drive();
    let joints = segment_joint_steps(&c, &buf, &JointOptions::default()).unwrap();
    assert_eq!(joints.len(), 4 * JOINTS.len());
    for j in &joints {
        assert_eq!(j.kind, JointKind::Segment);
        let step = j.max_step.unwrap();
        let angle = j.angle_deg.unwrap();
        // Ring 12's joints are rotated by its key, 15°: the inward segment spans 75° .. 135°.
        let planted = match (j.ring, angle) {
            (12, a) if angle_diff(a, 75.0).abs() < 1e-9 => -0.004,
            (12, a) if angle_diff(a, 135.0).abs() < 1e-9 => 0.004,
            _ => 0.0,
        };
        // Ring 13's joint at 60° sits in its 7 mm dislocation [40°, 70°): no step across it.
        assert!((step - planted).abs() < 1e-3, "{j:?} planted {planted}");
        assert_eq!(j.max_step_deg, Some(angle));
    }
    let r12: Vec<f64> = joints.iter().filter(|j| j.ring == 12).map(|j| j.angle_deg.unwrap()).collect();
    assert_eq!(r12, vec![15.0, 75.0, 135.0, -165.0, -105.0, -45.0]);
}

#[test]
fn joint_options_are_checked() {
    let (c, buf) = drive();
    assert!(ring_joint_steps(&c, &buf, &JointOptions { sector_deg: 0.0, ..JointOptions::default() }).is_err());
    assert!(segment_joint_steps(&c, &buf, &JointOptions { window: -1.0, ..JointOptions::default() }).is_err());
    // Too few points on a side: no step, never a panic.
    let sparse = JointOptions { min_points: 1_000_000, ..JointOptions::default() };
    assert!(ring_joint_steps(&c, &buf, &sparse).unwrap().iter().all(|j| j.max_step.is_none()));
}
