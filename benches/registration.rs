//! Speed of the registration: the closed-form fit on 9 and 1000 pairs (plain
//! and robust), on arrays of 9 to 1 M pairs (`register_points`, the C ABI's
//! path; `tests/cpp/pcl_svd_benchmark.cpp` times it against PCL), point-to-plane ICP of a tunnel scan, and applying a transform
//! to a real LAS/LAZ file (points per second).
//!
//! Run: `cargo bench --bench registration`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{Rotation3, Unit};
use std::path::PathBuf;
use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::mesh::TriMesh;
use tunnelscan::registration::{
    refine_icp_on, register, register_points, register_robust, ControlPair, IcpOptions, MeshSurface, RegistrationOptions, RobustOptions,
    Transform,
};

fn truth() -> Transform {
    let rotation = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.1, -0.2, 1.0)), 2.0).matrix();
    Transform { rotation, translation: Vector3::new(512_000.0, 4_113_000.0, 300.0), scale: 1.0 }
}

/// `n` pairs spread along a 515 m tunnel's walls and vault, with a small
/// deterministic scatter on the BIM side.
fn pairs(n: usize) -> Vec<ControlPair> {
    let t = truth();
    (0..n)
        .map(|i| {
            let s = 515.0 * i as Real / (n - 1) as Real;
            let th = std::f64::consts::PI * ((i * 7) % 13) as Real / 12.0;
            let scan = Point3::new(s, 4.0 * th.cos(), 1.56 + 4.0 * th.sin());
            let wiggle = Vector3::new(((i * 31) % 7) as Real - 3.0, ((i * 17) % 5) as Real - 2.0, ((i * 13) % 3) as Real - 1.0);
            ControlPair::new(format!("P{i}"), scan, t.apply(&scan) + wiggle * 5e-4)
        })
        .collect()
}

fn bench_register(c: &mut Criterion) {
    let opts = RegistrationOptions::default();
    let mut g = c.benchmark_group("register");
    for n in [9usize, 1000] {
        let p = pairs(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("svd_{n}_pairs"), |b| b.iter(|| register(black_box(&p), &opts).unwrap()));
        g.bench_function(format!("robust_{n}_pairs"), |b| {
            b.iter(|| register_robust(black_box(&p), &opts, &RobustOptions::default()).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("register_points");
    g.sample_size(10);
    for n in [9usize, 1000, 100_000, 1_000_000] {
        let p = pairs(n);
        let (scan, bim): (Vec<Point3>, Vec<Point3>) = p.iter().map(|p| (p.scan, p.bim)).unzip();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("{n}_pairs"), |b| b.iter(|| register_points(black_box(&scan), &bim, None, &opts).unwrap()));
    }
    g.finish();
}

/// A straight-wall arch (inner radius 4 m) swept along a 100 m curve of
/// radius 250 m, portals closed; and `n` scan points on its surface.
fn tunnel(n: usize) -> (TriMesh, Vec<Point3>) {
    let arc = 24;
    let mut contour = vec![(-4.0, 0.0), (0.0, 0.0), (4.0, 0.0), (4.0, 1.56)];
    contour.extend((1..arc).map(|k| {
        let th = std::f64::consts::PI * k as Real / arc as Real;
        (4.0 * th.cos(), 1.56 + 4.0 * th.sin())
    }));
    contour.push((-4.0, 1.56));
    let (r, length, rings) = (250.0, 100.0, 51);
    let m = contour.len();
    let mut mesh = TriMesh::default();
    for j in 0..rings {
        let th = length * j as Real / (rings - 1) as Real / r;
        let o = Point3::new(r * th.sin(), r * (1.0 - th.cos()), 0.0);
        let u = Vector3::new(-th.sin(), th.cos(), 0.0);
        for &(a, b) in &contour {
            mesh.vertices.push(o + u * a + Vector3::z() * b);
        }
    }
    for j in 0..rings - 1 {
        for k in 0..m {
            let (a, b) = ((j * m + k) as u32, (j * m + (k + 1) % m) as u32);
            mesh.triangles.push([a, b, b + m as u32]);
            mesh.triangles.push([a, b + m as u32, a + m as u32]);
        }
    }
    for (j, flip) in [(0, true), (rings - 1, false)] {
        let centre = mesh.vertices.len() as u32;
        let ring: Vec<Point3> = mesh.vertices[j * m..(j + 1) * m].to_vec();
        mesh.vertices.push(Point3::from(ring.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / m as Real));
        for k in 0..m {
            let (a, b) = ((j * m + k) as u32, (j * m + (k + 1) % m) as u32);
            mesh.triangles.push(if flip { [centre, b, a] } else { [centre, a, b] });
        }
    }
    // Points on a regular (ring, contour-fraction) grid of the lining.
    let points = (0..n)
        .map(|i| {
            let j = i % (rings - 1);
            let k = (i / (rings - 1)) % m;
            let f = ((i * 7919) % 1000) as Real / 1000.0;
            let [a, b, c] = mesh.triangle(2 * (j * m + k));
            a + (b - a) * (0.5 * f) + (c - a) * (0.5 * (1.0 - f))
        })
        .collect();
    (mesh, points)
}

fn bench_icp(c: &mut Criterion) {
    let (mesh, bim_points) = tunnel(20_000);
    let surface = MeshSurface::new(&mesh, 0.5).unwrap();
    let t = truth();
    let scan: Vec<Point3> = bim_points.iter().map(|p| t.inverse().apply(p)).collect();
    let r = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, 0.5, 0.8)), 0.2f64.to_radians()).matrix();
    let c0 = Vector3::new(50.0, 5.0, 3.0);
    let off = Transform { rotation: r, translation: c0 - r * c0 + Vector3::new(0.03, -0.03, 0.02), scale: 1.0 };
    let start = t.then(&off);
    let rep = refine_icp_on(&scan, &surface, &start, &IcpOptions::default()).unwrap();
    eprintln!(
        "icp: {} samples, {} iterations, rms {:.2e} m, {} unobservable",
        surface.sample_count(),
        rep.iterations,
        rep.rms,
        rep.unobservable.len()
    );
    let mut g = c.benchmark_group("icp");
    g.sample_size(10);
    g.throughput(Throughput::Elements(scan.len() as u64));
    g.bench_function("surface_build_100m_tunnel", |b| b.iter(|| MeshSurface::new(black_box(&mesh), 0.5).unwrap()));
    g.bench_function("point_to_plane_20k_points", |b| {
        b.iter(|| refine_icp_on(black_box(&scan), &surface, &start, &IcpOptions::default()).unwrap())
    });
    g.finish();
}

fn bench_apply(c: &mut Criterion) {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/pdal");
    let dir = tempfile::tempdir().unwrap();
    let t = truth();
    let mut g = c.benchmark_group("apply_las");
    g.sample_size(10);
    for (input, output) in [("las_autzen_trim.las", "out.las"), ("laz_autzen_trim.laz", "out.laz")] {
        let path = data.join(input);
        if !path.exists() {
            eprintln!("note: {} not found; skipping", path.display());
            continue;
        }
        let n = tunnelscan::io::las::LasReader::open(&path).unwrap().header().number_of_points();
        let out = dir.path().join(output);
        g.throughput(Throughput::Elements(n));
        g.bench_function(format!("{input}_to_{output}"), |b| {
            let stages = tunnelscan::scan::Stages { transform: Some(&t), ..Default::default() };
            b.iter(|| tunnelscan::scan::run(black_box(&path), &stages, Some(&out), &|_| ()).unwrap().written)
        });
    }
    g.finish();
}

criterion_group!(benches, bench_register, bench_icp, bench_apply);
criterion_main!(benches);
