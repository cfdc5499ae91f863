//! Hot-path benchmarks: per-point locate + deviation, the whole deviation pass
//! over a LAS file, a bare read of the same file against reading its bytes
//! (`cat`), and 500 sections cut in one pass.
//!
//! The scan is synthetic: `TUNNELSCAN_BENCH_POINTS` points (default 1 000 000)
//! on the paper's arch along a 1 km curve (R = 500 m, grade 2 %), written once
//! to a temporary LAS 1.2 format-1 file.
//!
//! Run: `cargo bench --bench deviation` (throughput is reported in points/s).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::io::Read;
use std::path::Path;
use tunnelscan::alignment::{Alignment, LocateOptions, Pile, Plane};
use tunnelscan::math::{Point3, Real};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::scan::{self, Stages};
use tunnelscan::section::{Deviator, SectionCutter, SliceOptions};

const R: Real = 500.0;

fn alignment() -> Alignment {
    let piles = (0..=50)
        .map(|i| {
            let s = i as Real * 20.0;
            Pile { station: s, point: Point3::new(512_000.0 + R * (s / R).sin(), 3_456_000.0 + R * (1.0 - (s / R).cos()), 300.0 + 0.02 * s) }
        })
        .collect();
    Alignment::new(piles).expect("valid piles")
}

/// Scan-like points: stations increasing, each profile swept around the arch.
fn points(a: &Alignment, n: usize) -> Vec<Point3> {
    let arch = ArchParams::PAPER;
    (0..n)
        .map(|i| {
            let s = 1.0 + 998.0 * i as Real / n as Real;
            let phi = (i % 1000) as Real / 1000.0 * std::f64::consts::PI;
            let r = arch.inner_radius() + 0.01 * ((i % 7) as Real - 3.0);
            a.frame(s, Plane::Normal).expect("in range").to_world(r * phi.cos(), arch.wall_height + r * phi.sin())
        })
        .collect()
}

fn write_las(path: &Path, pts: &[Point3]) {
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(1).expect("format 1");
    b.transforms = las::Vector {
        x: las::Transform { scale: 1e-3, offset: 512_000.0 },
        y: las::Transform { scale: 1e-3, offset: 3_456_000.0 },
        z: las::Transform { scale: 1e-3, offset: 300.0 },
    };
    let mut w = las::Writer::from_path(path, b.into_header().expect("header")).expect("create");
    for (i, p) in pts.iter().enumerate() {
        w.write_point(las::Point { x: p.x, y: p.y, z: p.z, intensity: i as u16, gps_time: Some(i as f64), ..Default::default() })
            .expect("write");
    }
    w.close().expect("close");
}

fn bench(c: &mut Criterion) {
    let n: usize = std::env::var("TUNNELSCAN_BENCH_POINTS").ok().and_then(|v| v.parse().ok()).unwrap_or(1_000_000);
    let a = alignment();
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let dir = tempfile::tempdir().expect("tempdir");
    let scan = dir.path().join("scan.las");
    let pts = points(&a, n);
    write_las(&scan, &pts);

    let mut g = c.benchmark_group("locate");
    let sample = &pts[..100_000.min(n)];
    g.throughput(Throughput::Elements(sample.len() as u64));
    let dev = Deviator::new(&a, &table, Plane::Normal);
    g.bench_function("deviator_warm_batch", |b| {
        let mut out = Vec::new();
        b.iter(|| dev.batch(sample, &mut out))
    });
    g.bench_function("alignment_locate_from_warm", |b| {
        b.iter(|| {
            let mut hint = None;
            for p in sample {
                let l = a.locate_from(p, Plane::Normal, hint, &LocateOptions::default()).expect("located");
                hint = Some(l.station);
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("pass");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("cat_bytes", |b| {
        let mut buf = vec![0u8; 1 << 22];
        b.iter(|| {
            let mut f = std::fs::File::open(&scan).expect("open");
            while f.read(&mut buf).expect("read") > 0 {}
        })
    });
    g.bench_function("bare_read_xyz", |b| b.iter(|| scan::run(&scan, &Stages::default(), None, &|_| ()).expect("read").points));
    let stations: Vec<Real> = (0..500).map(|k| 1.0 + k as Real * 1.996).collect();
    let cutter = SectionCutter::new(&a, &stations, &SliceOptions::default()).expect("stations");
    g.bench_function("sections_500_one_pass", |b| {
        let stages = Stages { sections: Some(&cutter), ..Stages::default() };
        b.iter(|| scan::run(&scan, &stages, None, &|_| ()).expect("cut").points)
    });
    let out = dir.path().join("dev.las");
    let deviator = Deviator::new(&a, &table, Plane::Normal);
    g.bench_function("deviation_pass", |b| {
        let stages = Stages { deviation: Some(&deviator), ..Stages::default() };
        b.iter(|| scan::run(&scan, &stages, Some(&out), &|_| ()).expect("pass").points)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
