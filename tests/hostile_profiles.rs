//! Drawn profiles, large and wrong (issue 26, items 2 and 3a).
//!
//! - The simple-polygon test is O(n log n) (a Shamos–Hoey sweep): it agrees
//!   with the O(n²) all-pairs test written here on random polygons, on a
//!   small integer grid so that touching vertices, collinear overlaps and
//!   edges doubling back are frequent, and on random real coordinates; and a
//!   100 000-vertex drawn ellipse is accepted by the library and by
//!   `tunnelscan profile`.
//! - A design profile lying beside the alignment, or crossing itself, is
//!   refused: each row of the tables is a profile through `tunnelscan model`
//!   and `tunnelscan profile`, asserting exit 1, the message (naming the file
//!   and what is wrong) and that no output file exists.

use proptest::prelude::*;
use std::path::Path;
use std::process::{Command, Output};
use tunnelscan::math::Point2;
use tunnelscan::profile::{is_simple_polygon, PolylineProfile};

const PILES: &str = "station,x,y,z\n0,0,0,0\n100,100,0,0\n";

fn orient(a: Point2, b: Point2, c: Point2) -> f64 {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// `p` on the closed segment `a b`, given that the three are collinear.
fn on_segment(a: Point2, b: Point2, p: Point2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Closed segments `a b` and `c d` share a point.
fn segments_meet(a: Point2, b: Point2, c: Point2, d: Point2) -> bool {
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on_segment(a, b, c)) || (o2 == 0.0 && on_segment(a, b, d)) || (o3 == 0.0 && on_segment(c, d, a)) || (o4 == 0.0 && on_segment(c, d, b))
}

/// The definition, by all pairs: consecutive repeats merged, at least 3
/// vertices, no vertex twice, adjacent edges meeting only at their common
/// vertex, non-adjacent edges not meeting at all.
fn brute_force_simple(ring: &[Point2]) -> bool {
    let mut v: Vec<Point2> = Vec::new();
    for &p in ring {
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    let n = v.len();
    if n < 3 {
        return false;
    }
    for i in 0..n {
        for j in i + 1..n {
            if v[i] == v[j] {
                return false;
            }
        }
    }
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        for j in i + 1..n {
            let (c, d) = (v[j], v[(j + 1) % n]);
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                // The far end of either edge on the other: an overlap.
                let (e, f) = if j == i + 1 { (a, d) } else { (b, c) };
                if orient(a, b, f) == 0.0 && on_segment(a, b, f) || orient(c, d, e) == 0.0 && on_segment(c, d, e) {
                    return false;
                }
            } else if segments_meet(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

fn grid_polygon() -> impl Strategy<Value = Vec<Point2>> {
    prop::collection::vec((0i32..6, 0i32..6), 3..12).prop_map(|v| v.into_iter().map(|(x, y)| Point2::new(x as f64, y as f64)).collect())
}

fn real_polygon() -> impl Strategy<Value = Vec<Point2>> {
    prop::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 3..30).prop_map(|v| v.into_iter().map(|(x, y)| Point2::new(x, y)).collect())
}

/// A star-shaped polygon: sorted angles, random radii (always simple),
/// the raw material of the planted defects below.
fn star() -> impl Strategy<Value = Vec<Point2>> {
    prop::collection::vec((0.0f64..std::f64::consts::TAU, 1.0f64..5.0), 3..40).prop_map(|mut v| {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v.dedup_by(|a, b| a.0 == b.0);
        v.into_iter().map(|(t, r)| Point2::new(r * t.cos(), r * t.sin())).collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn sweep_agrees_with_all_pairs_on_grid_polygons(ring in grid_polygon()) {
        prop_assert_eq!(is_simple_polygon(&ring), brute_force_simple(&ring), "{:?}", ring);
    }

    #[test]
    fn sweep_agrees_with_all_pairs_on_real_polygons(ring in real_polygon()) {
        prop_assert_eq!(is_simple_polygon(&ring), brute_force_simple(&ring), "{:?}", ring);
    }

    #[test]
    fn sweep_agrees_with_all_pairs_on_stars_with_a_vertex_moved(ring in star(), k in 0usize..40, to in (0i32..9, 0i32..9)) {
        let mut ring = ring;
        let k = k % ring.len();
        ring[k] = Point2::new(to.0 as f64 - 4.0, to.1 as f64 - 4.0);
        prop_assert_eq!(is_simple_polygon(&ring), brute_force_simple(&ring), "{:?}", ring);
    }
}

#[test]
fn degenerate_cases_by_hand() {
    let p = |v: &[(f64, f64)]| v.iter().map(|&(x, y)| Point2::new(x, y)).collect::<Vec<_>>();
    let square = p(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    assert!(is_simple_polygon(&square));
    // Repeated vertices (a closing copy, a doubled vertex) are one vertex.
    assert!(is_simple_polygon(&p(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0)])));
    // Bow tie, figure eight touching at a vertex, a vertex on another edge,
    // an edge doubling back, a collinear overlap of non-adjacent edges.
    for bad in [
        p(&[(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)]),
        p(&[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (2.0, 2.0), (1.0, 1.0), (0.0, 2.0)]),
        p(&[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (1.0, 0.0), (0.0, 2.0)]),
        p(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0)]),
        p(&[(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (2.0, 1.0), (2.0, 0.0), (1.0, 0.0), (1.0, 2.0), (0.0, 2.0)]),
        // Vertical edges on one line, overlapping.
        p(&[(0.0, 0.0), (0.0, 3.0), (1.0, 3.0), (1.0, 1.0), (0.0, 2.0), (-1.0, 1.0)]),
    ] {
        assert!(!is_simple_polygon(&bad), "{bad:?}");
        assert!(!brute_force_simple(&bad), "{bad:?}");
    }
}

/// `n` vertices of the ellipse of semi-axes 5.5 (u) and 4.8 (v) centred at
/// (0, 3.5): a finely sampled drawn intrados around the centreline point.
fn ellipse(n: usize) -> Vec<Point2> {
    (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            Point2::new(5.5 * t.cos(), 3.5 + 4.8 * t.sin())
        })
        .collect()
}

#[test]
fn a_hundred_thousand_vertex_profile_is_accepted_and_a_planted_crossing_found() {
    let ring = ellipse(100_000);
    assert!(is_simple_polygon(&ring));
    let p = PolylineProfile::new(ring.clone(), 0.3).unwrap();
    assert_eq!(p.intrados_vertices().len(), 100_000);
    // Swap two neighbours far apart on the contour: two crossings.
    let mut crossed = ring.clone();
    crossed.swap(20_000, 20_001);
    assert!(!is_simple_polygon(&crossed));
    let e = PolylineProfile::new(crossed, 0.3).unwrap_err().to_string();
    assert!(e.contains("crosses itself"), "{e}");
    // The vertex at the left springline moved onto the right one's: the
    // contour passes there twice.
    let mut twice = ring;
    twice[50_000] = twice[0];
    assert!(!is_simple_polygon(&twice));
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

fn tunnelscan(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).current_dir(dir).output().expect("run tunnelscan")
}

fn vertex_file(ring: &[Point2]) -> String {
    ring.iter().map(|p| format!("{} {}\n", p.x, p.y)).collect()
}

#[test]
fn tunnelscan_profile_takes_a_hundred_thousand_vertices() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "v.txt", &vertex_file(&ellipse(100_000)));
    write(dir.path(), "p.toml", "kind = \"polyline\"\nfile = \"v.txt\"\nlining_thickness = 0.3\n");
    let out = tunnelscan(dir.path(), &["profile", "--profile", "p.toml", "--svg", "p.svg"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parameters"]["vertices"], 100_000);
    // π a b within the polygon's chord deficit.
    let area = v["intrados_area"].as_f64().unwrap();
    assert!((area - std::f64::consts::PI * 5.5 * 4.8).abs() < 1e-6, "{area}");
    assert!(dir.path().join("p.svg").exists());
}

/// One refused profile: its files, and what the message must say.
struct Row {
    name: &'static str,
    toml: String,
    vertices: Vec<Point2>,
    expect: Vec<&'static str>,
}

fn rows() -> Vec<Row> {
    let p = |v: &[(f64, f64)]| v.iter().map(|&(x, y)| Point2::new(x, y)).collect::<Vec<_>>();
    let polyline = |extra: &str| format!("kind = \"polyline\"\nfile = \"v.txt\"\nlining_thickness = 0.3\norder = \"as-is\"\n{extra}");
    // A 10 m × 8 m horseshoe-like box drawn in file coordinates 20..30.
    let boxed = p(&[(20.0, 0.0), (30.0, 0.0), (30.0, 6.0), (28.0, 8.0), (22.0, 8.0), (20.0, 6.0)]);
    let beside = ["p.toml", "does not surround the centreline", "the centreline point (0, 0)", "m outside it", "`origin`"];
    vec![
        // Lying beside the alignment.
        Row { name: "origin not set", toml: polyline(""), vertices: boxed.clone(), expect: beside.to_vec() },
        Row { name: "origin of the other side", toml: polyline("origin = [-25, 0]\n"), vertices: boxed.clone(), expect: beside.to_vec() },
        Row { name: "origin in millimetres", toml: polyline("origin = [25000, 0]\n"), vertices: boxed.clone(), expect: beside.to_vec() },
        Row { name: "origin above the crown", toml: polyline("origin = [25, 9]\n"), vertices: boxed.clone(), expect: beside.to_vec() },
        Row { name: "origin 5 cm under the floor", toml: polyline("origin = [25, -0.05]\n"), vertices: boxed.clone(), expect: beside.to_vec() },
        // A C-shaped profile whose centroid lies outside it.
        Row {
            name: "centre outside",
            toml: polyline(""),
            vertices: p(&[(-1.0, 0.0), (1.0, 0.0), (1.0, 1.0), (-0.5, 1.0), (-0.5, 9.0), (1.0, 9.0), (1.0, 10.0), (-1.0, 10.0)]),
            expect: vec!["p.toml", "does not surround the centreline", "the profile's centre", "m outside it"],
        },
        // Crossing itself.
        Row {
            name: "bow tie",
            toml: polyline(""),
            vertices: p(&[(-5.0, 0.0), (5.0, 8.0), (5.0, 0.0), (-5.0, 4.0)]),
            expect: vec!["v.txt", "crosses itself"],
        },
        Row {
            name: "figure eight touching at a vertex",
            toml: polyline(""),
            vertices: p(&[(-5.0, 0.0), (0.0, 4.0), (5.0, 0.0), (5.0, 8.0), (0.0, 4.0), (-5.0, 8.0)]),
            expect: vec!["v.txt", "crosses itself"],
        },
        Row {
            name: "a wall doubling back",
            toml: polyline(""),
            vertices: p(&[(-5.0, 0.0), (5.0, 0.0), (5.0, 8.0), (5.0, 4.0), (-5.0, 8.0)]),
            expect: vec!["v.txt", "crosses itself"],
        },
    ]
}

#[test]
fn refused_profiles_exit_1_say_why_and_write_nothing() {
    let mut failures = Vec::new();
    for row in rows() {
        for args in [
            vec!["model", "--piles", "piles.csv", "--profile", "p.toml", "--out", "m.ply"],
            vec!["profile", "--profile", "p.toml", "--svg", "m.svg"],
        ] {
            let dir = tempfile::tempdir().unwrap();
            write(dir.path(), "piles.csv", PILES);
            write(dir.path(), "p.toml", &row.toml);
            write(dir.path(), "v.txt", &vertex_file(&row.vertices));
            let out = tunnelscan(dir.path(), &args);
            let err = String::from_utf8_lossy(&out.stderr);
            if out.status.code() != Some(1) {
                failures.push(format!("{} / {}: exit {:?}: {err}", row.name, args[0], out.status.code()));
            }
            for s in &row.expect {
                if !err.contains(s) {
                    failures.push(format!("{} / {}: message lacks `{s}`: {err}", row.name, args[0]));
                }
            }
            if dir.path().join("m.ply").exists() || dir.path().join("m.svg").exists() {
                failures.push(format!("{} / {}: output written", row.name, args[0]));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn profiles_on_the_centreline_are_accepted() {
    // The road centre on the floor (the arch's convention), inside, and the
    // default arch.
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "piles.csv", PILES);
    write(dir.path(), "v.txt", "20 0\n30 0\n30 6\n28 8\n22 8\n20 6\n");
    for origin in ["[25, 0]", "[25, 0.0005]", "[21, 3]"] {
        write(dir.path(), "p.toml", &format!("kind = \"polyline\"\nfile = \"v.txt\"\nlining_thickness = 0.3\norigin = {origin}\n"));
        let out = tunnelscan(dir.path(), &["profile", "--profile", "p.toml", "--svg", "m.svg"]);
        assert!(out.status.success(), "{origin}: {}", String::from_utf8_lossy(&out.stderr));
    }
    write(dir.path(), "a.toml", "wall_height = 0\n");
    let out = tunnelscan(dir.path(), &["profile", "--profile", "a.toml", "--svg", "a.svg"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
