//! Speed of the centreline and the sweep: `locate` per point (warm and cold)
//! and the paper's 515 m model (Revit/Dynamo took 20.36 s, paper §4.3).
//!
//! Run: `cargo bench --bench geometry`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use tunnelscan::alignment::{Alignment, LocateOptions, Pile, Plane};
use tunnelscan::math::Point3;
use tunnelscan::model::{sweep, SweepOptions};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};

/// The paper's tunnel length on a curve of radius 600 m with a 2 % grade, piles every 20 m.
fn curved_515() -> Alignment {
    let r = 600.0;
    let piles = (0..=26)
        .map(|i| {
            let s = (i as f64 * 20.0).min(515.0);
            let th = s / r;
            Pile { station: s, point: Point3::new(500_000.0 + r * th.sin(), 3_000_000.0 + r * (1.0 - th.cos()), 300.0 + 0.02 * s) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

fn bench_locate(c: &mut Criterion) {
    let a = curved_515();
    // Points as a scanner sweeps them: along the tunnel, around the lining.
    let n = 100_000;
    let points: Vec<Point3> = (0..n)
        .map(|i| {
            let s = 1.0 + 513.0 * (i as f64 / n as f64);
            let th = (i % 360) as f64 * std::f64::consts::PI / 360.0;
            a.frame(s, Plane::Normal).unwrap().to_world(4.0 * th.cos(), 1.56 + 4.0 * th.sin())
        })
        .collect();
    let opts = LocateOptions::default();
    let mut g = c.benchmark_group("locate");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("warm_start_100k", |b| {
        b.iter(|| {
            let mut hint = None;
            for p in &points {
                let l = a.locate_from(black_box(p), Plane::Normal, hint, &opts).unwrap();
                hint = Some(l.station);
            }
        })
    });
    // The same points in no order (merged setups, tiles, a sort on another
    // key), each warm-started from the previous one as the scan pass does.
    let shuffled: Vec<Point3> = (0..n).map(|i| points[(i * 7919) % n]).collect();
    g.bench_function("random_order_100k", |b| {
        b.iter(|| {
            let mut hint = None;
            for p in &shuffled {
                let l = a.locate_from(black_box(p), Plane::Normal, hint, &opts).unwrap();
                hint = Some(l.station);
            }
        })
    });
    g.bench_function("cold_start_100k", |b| {
        b.iter(|| {
            for p in &points {
                black_box(a.locate_from(black_box(p), Plane::Normal, None, &opts).unwrap());
            }
        })
    });
    g.finish();
}

fn bench_sweep(c: &mut Criterion) {
    let a = curved_515();
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let opts = SweepOptions::default();
    c.bench_function("sweep_paper_515m_S5", |b| b.iter(|| black_box(sweep(&a, &table, &opts).unwrap())));
}

criterion_group!(benches, bench_locate, bench_sweep);
criterion_main!(benches);
