//! A `tunnel.toml` project of a straight shield tunnel with planted rings,
//! for the `run` / `compare` ring tests: the alignment runs along +x at
//! z = 0 (so a point's section coordinates are u = y, v = z), a circle
//! profile R = 2.75 m with a track bed at v = −2, rings of 1.2 m from station
//! 1, each ring's lining an ellipse of planted centre, axes and angle
//! (`rings_common::Planted`), scanned with 1 mm radial noise over the
//! crown-based angles −130°..130° less an occluded 30°..45°, and control
//! pairs that map the scan onto itself (the scan is in the BIM frame).

// Each test crate that includes this module uses only part of it.
#![allow(dead_code)]

use crate::rings_common::{occluded, Gen, Planted};
use std::path::{Path, PathBuf};
use tunnelscan::math::Point3;

/// Design intrados radius, metres.
pub const R: f64 = 2.75;
/// Ring width, metres.
pub const WIDTH: f64 = 1.2;
/// The first ring's start face.
pub const FIRST_STATION: f64 = 1.0;
/// Segment joints, crown-based degrees.
pub const JOINTS: &str = "[0.0, 67.5, 135.0, -135.0, -67.5]";
/// The same for the `--joints-deg` flag.
pub const JOINTS_FLAG: &str = "0,67.5,135,-135,-67.5";
/// Scanned points per ring.
pub const POINTS_PER_RING: usize = 20_000;

/// Ring `k`'s planted lining (0-based; ring number k + 1) of the first
/// epoch: offsets of up to 12 mm, ovalities of up to 4.4 per mille, every
/// axis angle.
pub fn planted(k: usize) -> Planted {
    let kf = k as f64;
    let d = 2.0 * R;
    let ovality = 0.0005 + 0.0004 * kf;
    let mean = d + 0.003 * (0.7 * kf).sin();
    Planted {
        cu: 0.012 * (1.1 * kf + 0.3).sin(),
        cv: -0.008 * (1.3 * kf).cos(),
        major: mean + 0.5 * ovality * d,
        minor: mean - 0.5 * ovality * d,
        angle_deg: (37.0 * kf + 10.0).rem_euclid(180.0) - 90.0,
    }
}

/// A scan of `rings` (ring k from `FIRST_STATION + k·WIDTH`), seeded.
pub fn scan(rings: &[Planted], seed: u64) -> Vec<Point3> {
    let mut g = Gen::new(seed);
    let mut pts = Vec::with_capacity(rings.len() * POINTS_PER_RING);
    for (k, p) in rings.iter().enumerate() {
        let s0 = FIRST_STATION + k as f64 * WIDTH;
        while pts.len() < (k + 1) * POINTS_PER_RING {
            let deg = g.range(-130.0, 130.0);
            if occluded(deg, &[(30.0, 45.0)]) {
                continue;
            }
            let x = g.range(s0, s0 + WIDTH);
            let (u, v) = p.at(deg);
            // 1 mm noise along the radius from the ellipse's centre.
            let (du, dv) = (u - p.cu, v - p.cv);
            let n = 0.001 * g.normal() / (du * du + dv * dv).sqrt();
            pts.push(Point3::new(x, u + n * du, v + n * dv));
        }
    }
    pts
}

/// Writes the project's files into `dir` (alignment 0..20 m, the circle
/// profile, `scan` as `scan.las`, exact control pairs) and `tunnel.toml`
/// with `extra` appended (e.g. a `[rings]` table); returns the TOML's path.
pub fn write_project(dir: &Path, scan: &[Point3], extra: &str) -> PathBuf {
    std::fs::write(dir.join("axis.csv"), "station,x,y,z\n0,0,0,0\n10,10,0,0\n20,20,0,0\n").unwrap();
    std::fs::write(dir.join("circle.toml"), format!("kind = \"circle\"\nradius = {R}\nlining_thickness = 0.3\ninvert = -2.0\n")).unwrap();
    crate::support::write_las(&dir.join("scan.las"), scan);
    let mut pairs = String::from("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n");
    for (i, (x, y, z)) in [(0.0, -2.5, 1.0), (0.0, 2.5, -1.0), (10.0, 0.0, 2.7), (10.0, 2.7, 0.0), (20.0, -2.5, -1.0), (20.0, 2.5, 1.0)].into_iter().enumerate() {
        pairs += &format!("P{i},{x},{y},{z},{x},{y},{z}\n");
    }
    std::fs::write(dir.join("pairs.csv"), pairs).unwrap();
    let toml = dir.join("tunnel.toml");
    std::fs::write(
        &toml,
        format!("piles = \"axis.csv\"\nprofile = \"circle.toml\"\nscan = \"scan.las\"\npairs = \"pairs.csv\"\n[sections]\nevery = 5.0\n[registration]\nrobust = false\n{extra}"),
    )
    .unwrap();
    toml
}

/// The `[rings]` table of the regular layout.
pub fn rings_table() -> String {
    format!("[rings]\nwidth = {WIDTH}\nfirst_station = {FIRST_STATION}\nfirst_ring = 1\njoints_deg = {JOINTS}\n")
}

/// A CSV file's rows as header → cell maps.
pub fn read_csv(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let headers = r.headers().unwrap().clone();
    r.records().map(|rec| headers.iter().zip(rec.unwrap().iter()).map(|(h, c)| (h.to_string(), c.to_string())).collect()).collect()
}

/// A cell as a number (`None` when empty).
pub fn num(row: &std::collections::BTreeMap<String, String>, col: &str) -> Option<f64> {
    let c = row.get(col).unwrap_or_else(|| panic!("no column {col}"));
    (!c.is_empty()).then(|| c.parse().unwrap_or_else(|_| panic!("{col} = {c} is not a number")))
}
