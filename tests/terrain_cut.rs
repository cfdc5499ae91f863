//! Terrain cut and cover against closed forms: a tilted plane and a pyramid
//! hill (planar faces, so the TIN is exact).

use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real};
use tunnelscan::mesh::TriMesh;
use tunnelscan::profile::{ArchParams, Profile};
use tunnelscan::terrain::{Cover, Terrain};

fn straight() -> Alignment {
    Alignment::new(vec![
        Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
        Pile { station: 100.0, point: Point3::new(100.0, 0.0, 0.0) },
    ])
    .unwrap()
}

/// A regular TIN of `z = f(x, y)` on a grid (exact where `f` is planar per cell).
fn grid(f: impl Fn(Real, Real) -> Real, x0: Real, x1: Real, y0: Real, y1: Real, n: usize) -> TriMesh {
    let mut m = TriMesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (x0 + (x1 - x0) * i as Real / n as Real, y0 + (y1 - y0) * j as Real / n as Real);
            m.vertices.push(Point3::new(x, y, f(x, y)));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            m.triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            m.triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    m
}

#[test]
fn tilted_plane_terrain_cuts_to_its_line_and_gives_closed_form_cover() {
    let (z0, alpha, beta) = (30.0, 0.1, -0.2);
    let plane = |x: Real, y: Real| z0 + alpha * x + beta * y;
    let t = Terrain::new(grid(plane, -10.0, 110.0, -60.0, 60.0, 24)).unwrap();
    let a = straight();
    let s = 37.0;
    let f = a.frame(s, Plane::Normal).unwrap();
    let lines = t.cut(&f, 50.0);
    assert_eq!(lines.len(), 1);
    // Frame: u = y, v = z, so the line is v = z0 + α s + β u.
    for q in &lines[0].points {
        assert!((q.y - (z0 + alpha * s + beta * q.x)).abs() < 1e-9, "{q:?}");
    }
    let span = lines[0].points.iter().map(|q| q.x).fold(Real::NEG_INFINITY, Real::max)
        - lines[0].points.iter().map(|q| q.x).fold(Real::INFINITY, Real::min);
    // Kept within 50 m of C(s) (the terrain is ~33 m up): about ±37 m, cut at grid cells.
    assert!(span > 70.0 && span < 90.0, "the line spans the extent ({span})");
    let p = ArchParams::PAPER;
    let cover = t.cover(&f, &Profile::Arch(p));
    let expected = z0 + alpha * s - (p.wall_height + p.arch_radius);
    assert!(matches!(cover, Cover::Depth(d) if (d - expected).abs() < 1e-9), "{cover:?} vs {expected}");
}

#[test]
fn pyramid_hill_gives_the_piecewise_linear_line_and_cover() {
    // z = H (1 − max(|x − 50|, |y|) / 50): four planar faces from the apex.
    let h = 30.0;
    let m = TriMesh {
        vertices: vec![
            Point3::new(50.0, 0.0, h),
            Point3::new(0.0, -50.0, 0.0),
            Point3::new(100.0, -50.0, 0.0),
            Point3::new(100.0, 50.0, 0.0),
            Point3::new(0.0, 50.0, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]],
    };
    let t = Terrain::new(m).unwrap();
    let a = straight();
    let hill = |x: Real, y: Real| h * (1.0 - ((x - 50.0).abs().max(y.abs())) / 50.0);
    for s in [20.0, 50.0, 71.5] {
        let f = a.frame(s, Plane::Normal).unwrap();
        let lines = t.cut(&f, 100.0);
        assert_eq!(lines.len(), 1, "station {s}");
        assert!(!lines[0].closed);
        for q in &lines[0].points {
            assert!((q.y - hill(s, q.x)).abs() < 1e-9, "station {s}: {q:?}");
        }
        let ends: Vec<Real> = [lines[0].points[0].x, lines[0].points[lines[0].points.len() - 1].x].to_vec();
        assert!(ends.iter().all(|u| (u.abs() - 50.0).abs() < 1e-9), "line runs to the base edges: {ends:?}");
        let p = ArchParams::PAPER;
        let d = t.cover(&f, &Profile::Arch(p)).depth().unwrap();
        assert!((d - (hill(s, 0.0) - p.wall_height - p.arch_radius)).abs() < 1e-9);
    }
    let off = a.frame(0.0, Plane::Normal).unwrap();
    assert!(t.cut(&off, 100.0).iter().all(|l| l.points.iter().all(|q| q.y.abs() < 1e-9)));
    let mut shifted = a.frame(50.0, Plane::Normal).unwrap();
    shifted.origin.y = 80.0;
    assert_eq!(t.cover(&shifted, &Profile::Arch(ArchParams::PAPER)), Cover::OffTerrain);
}
