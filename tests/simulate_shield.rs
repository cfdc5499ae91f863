//! A simulated shield tunnel with planted ring truth (`tunnelscan simulate`
//! with a ring layout), measured by `tunnelscan rings` and checked against
//! the truth file: the bars (centre offsets and diameters within
//! 1 mm, ovality within 0.2 ‰, the major axis within 2° where the ovality is
//! at least 2 ‰, planted joint steps of 3–10 mm found at their joint and
//! angle within 1 mm), on a curved (R = 300 m), graded (3 %) drive with
//! 1.5 mm of range noise, a track bed and two occluded sectors.

use std::path::Path;
use std::process::{Command, Output};
use tunnelscan::simulate::{ShieldTruth, Truth};

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().unwrap()
}

/// A 40 m left-hand curve of radius 300 m rising at 3 %, piles every 5 m.
fn write_inputs(dir: &Path) {
    let mut piles = String::from("station,x,y,z\n");
    for k in 0..=8 {
        let s = 5.0 * k as f64;
        let a = s / 300.0;
        piles.push_str(&format!("{s},{:.6},{:.6},{:.6}\n", 1000.0 + 300.0 * a.sin(), 2000.0 + 300.0 * (1.0 - a.cos()), 50.0 + 0.03 * s));
    }
    std::fs::write(dir.join("piles.csv"), piles).unwrap();
    std::fs::write(dir.join("circle.toml"), "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -2.0\n").unwrap();
}

const LAYOUT: [&str; 6] = ["--ring-width", "1.2", "--first-station", "0", "--joints-deg", "0,67.5,135,-135,-67.5"];

/// The planted steps: (ring, from, to, step) of the ring steps; (ring,
/// segment, step) of the segment steps.
const RING_STEPS: [(i64, f64, f64, f64); 2] = [(15, 40.0, 90.0, 0.006), (24, -60.0, -20.0, -0.004)];
const SEGMENT_STEPS: [(i64, u32, f64); 2] = [(20, 2, 0.005), (28, 5, -0.007)];

fn simulate(dir: &Path) -> ShieldTruth {
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let mut args: Vec<String> = ["simulate", "--piles", &p("piles.csv"), "--profile", &p("circle.toml"), "--out", &p("scan.las"), "--pairs", &p("pairs.csv"), "--truth", &p("truth.json")]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let rest = [
        "--transform", "identity", "--setup-every", "10", "--step-deg", "0.8", "--noise", "0.0015", "--seed", "5", "--ring-offset", "0.015", "--ring-ovality", "0.006",
        "--plant-ring", "10:0.012:-0.008:5.5275:5.4725:35", "--occlude", "100:125:0.25", "--occlude", "-125:-100:0.5",
    ];
    args.extend(LAYOUT.iter().chain(rest.iter()).map(|s| s.to_string()));
    for (ring, from, to, step) in RING_STEPS {
        args.push("--ring-step".into());
        args.push(format!("{ring}:{from}:{to}:{step}"));
    }
    for (ring, segment, step) in SEGMENT_STEPS {
        args.push("--segment-step".into());
        args.push(format!("{ring}:{segment}:{step}"));
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = tunnelscan(&refs);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points = v["points"].as_u64().unwrap();
    eprintln!("{points} points");
    assert!((100_000..400_000).contains(&points), "{points} points");
    Truth::read(&dir.join("truth.json")).unwrap().shield.expect("a shield truth")
}

fn rings(dir: &Path) -> serde_json::Value {
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let mut args: Vec<String> = ["rings", "--piles", &p("piles.csv"), "--profile", &p("circle.toml"), "--scan", &p("scan.las"), "--out", &p("rings"), "--quiet"].iter().map(|s| s.to_string()).collect();
    args.extend(LAYOUT.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = tunnelscan(&refs);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

/// The difference of two axis angles, degrees, modulo 180.
fn axis_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(180.0);
    d.min(180.0 - d)
}

#[test]
fn the_ring_fit_recovers_the_planted_rings_and_steps_of_a_simulated_drive() {
    let d = tempfile::tempdir().unwrap();
    write_inputs(d.path());
    let truth = simulate(d.path());
    assert_eq!(truth.rings.len(), 34);
    assert!(truth.rings.iter().any(|r| r.ovality >= 0.002) && (truth.ring(10).unwrap().ovality - 0.01).abs() < 1e-12);
    let v = rings(d.path());
    let stepped: Vec<i64> = RING_STEPS.iter().map(|s| s.0).chain(SEGMENT_STEPS.iter().map(|s| s.0)).collect();

    // Rings: every ring seen from both sides (mid stations 4 .. 36), without a step of its own.
    let mut worst = [0.0f64; 5];
    let mut checked = 0;
    for r in v["rings"].as_array().unwrap() {
        let ring = r["ring"].as_i64().unwrap();
        let t = truth.ring(ring).unwrap();
        if !(4.0..=36.0).contains(&t.station) || stepped.contains(&ring) {
            continue;
        }
        assert_eq!(r["fit"], "ellipse", "{r}");
        let errors = [
            (f(r, "offset_u") - t.offset_u).abs(),
            (f(r, "offset_v") - t.offset_v).abs(),
            (f(r, "diameter_h") - t.diameter_h).abs().max((f(r, "diameter_v") - t.diameter_v).abs()),
            (f(r, "ovality") - t.ovality).abs(),
            if t.ovality >= 0.002 { axis_diff(f(r, "major_axis_deg"), t.major_axis_deg) } else { 0.0 },
        ];
        for (w, e) in worst.iter_mut().zip(errors) {
            *w = w.max(e);
        }
        assert!(errors[0] < 1e-3 && errors[1] < 1e-3, "ring {ring}: offsets {errors:?}, {r} vs {t:?}");
        assert!(errors[2] < 1e-3, "ring {ring}: diameters {errors:?}, {r} vs {t:?}");
        assert!(errors[3] < 2e-4, "ring {ring}: ovality {errors:?}, {r} vs {t:?}");
        assert!(errors[4] < 2.0, "ring {ring}: major axis {errors:?}, {r} vs {t:?}");
        checked += 1;
    }
    eprintln!("worst over {checked} rings: offset_u {:.3} mm, offset_v {:.3} mm, diameters {:.3} mm, ovality {:.4} ‰, major axis {:.2}°", 1e3 * worst[0], 1e3 * worst[1], 1e3 * worst[2], 1e3 * worst[3], worst[4]);
    assert_eq!(checked, 23, "rings 4 .. 30 less the four stepped");

    let joints = v["joints"].as_array().unwrap();
    // Ring steps: the joint before the ring and after it, the largest step in the planted sector.
    for (ring, from, to, step) in RING_STEPS {
        for (a, b, sign) in [(ring - 1, ring, 1.0), (ring, ring + 1, -1.0)] {
            let j = joints.iter().find(|j| j["kind"] == "ring" && j["ring"] == a && j["next_ring"] == b).unwrap();
            let (found, at) = (f(j, "max_step"), f(j, "max_step_deg"));
            let expect = truth.ring_joint_step(a, b, at).unwrap();
            eprintln!("ring joint {a}→{b}: found {:.2} mm at {at}°, truth there {:.2} mm (planted {:+.1} mm over {from}..{to}°)", 1e3 * found, 1e3 * expect, 1e3 * sign * step);
            assert!(at >= from - 5.0 && at <= to + 5.0, "joint {a}→{b}: largest step at {at}°, planted over {from}..{to}: {j}");
            assert!((found - expect).abs() < 1e-3 && (found - sign * step).abs() < 2e-3, "joint {a}→{b}: {found} vs {expect}");
        }
    }
    // Segment steps: at the segment's first joint +step, at its last −step.
    let half = ((0.02 + 0.075) / 2.75f64).to_degrees();
    for (ring, segment, step) in SEGMENT_STEPS {
        let layout_joints = [0.0, 67.5, 135.0, -135.0, -67.5];
        let first = layout_joints[segment as usize - 1];
        let j = joints.iter().find(|j| j["kind"] == "segment" && j["ring"] == ring && (f(j, "angle_deg") - first).abs() < 1e-9).unwrap();
        let found = f(j, "max_step");
        let expect = truth.segment_joint_step(ring, first, half).unwrap();
        eprintln!("segment joint of ring {ring} at {first}°: found {:.2} mm, truth {:.2} mm (planted {:+.1} mm)", 1e3 * found, 1e3 * expect, 1e3 * step);
        assert!((found - expect).abs() < 1e-3 && (found - step).abs() < 2.5e-3, "{j}");
    }
    // Every measured segment step matches the truth (the background of the ellipses included).
    let mut worst_segment: f64 = 0.0;
    for j in joints.iter().filter(|j| j["kind"] == "segment" && j["max_step"].is_number()) {
        let (ring, at) = (j["ring"].as_i64().unwrap(), f(j, "angle_deg"));
        if !(4.0..=36.0).contains(&truth.ring(ring).unwrap().station) {
            continue;
        }
        worst_segment = worst_segment.max((f(j, "max_step") - truth.segment_joint_step(ring, at, half).unwrap()).abs());
    }
    eprintln!("worst segment-step error {:.2} mm", 1e3 * worst_segment);
    assert!(worst_segment < 1e-3);
}

#[test]
fn bad_ring_flags_are_named_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    write_inputs(d.path());
    std::fs::write(d.path().join("arch.toml"), "kind = \"straight-wall-arch\"\nwall_height = 1.56\narch_radius = 4.2\nroad_width = 7.0\nlining_thickness = 0.2\n").unwrap();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let base = ["simulate", "--piles", &p("piles.csv"), "--out", &p("s.las"), "--pairs", &p("p.csv"), "--truth", &p("t.json"), "--step-deg", "5"];
    let cases: [(&[&str], &str); 6] = [
        (&["--profile", &p("circle.toml"), "--ring-step", "3:0:90:0.005"], "need a ring layout"),
        (&["--profile", &p("arch.toml"), "--ring-width", "1.2", "--first-station", "0"], "circle"),
        (&["--profile", &p("circle.toml"), "--ring-width", "1.2", "--first-station", "0", "--plant-ring", "99:0:0:5.5:5.5:0"], "planted ring 99"),
        (&["--profile", &p("circle.toml"), "--ring-width", "1.2", "--first-station", "0", "--plant-ring", "3:0:0:5.4:5.5:0"], "minor ≤ major"),
        (&["--profile", &p("circle.toml"), "--ring-width", "1.2", "--first-station", "0", "--joints-deg", "0,180", "--segment-step", "3:4:0.005"], "segment step segment"),
        (&["--profile", &p("circle.toml"), "--ring-width", "1.2", "--first-station", "0", "--occlude", "10:20:3.0"], "occluder"),
    ];
    for (extra, word) in cases {
        let args: Vec<&str> = base.iter().copied().chain(extra.iter().copied()).collect();
        let o = tunnelscan(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {stderr}");
        assert!(stderr.contains(word), "{extra:?}: `{word}` not in {stderr}");
        assert!(!d.path().join("s.las").exists() && !d.path().join("t.json").exists());
    }
}
