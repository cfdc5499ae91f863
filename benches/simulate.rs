//! Simulator throughput on the demo tunnel (515 m, curved and graded): one
//! scanner setup at 0.5° (216 000 rays) and the preparation of the deformed
//! lining with its ray-casting hierarchy.

use criterion::{criterion_group, criterion_main, Criterion};
use tunnelscan::alignment::Alignment;
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::simulate::{SimulationOptions, Simulator};

fn bench(c: &mut Criterion) {
    let alignment = Alignment::new(tunnelscan::demo::piles()).unwrap();
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let opts = SimulationOptions { deformations: tunnelscan::demo::DemoOptions::default().deformations, ..SimulationOptions::default() };
    let mut g = c.benchmark_group("simulate");
    g.sample_size(10);
    g.bench_function("prepare_demo_lining", |b| b.iter(|| Simulator::new(&alignment, &table, &opts).unwrap()));
    let sim = Simulator::new(&alignment, &table, &opts).unwrap();
    g.bench_function("scan_one_setup_0.5deg", |b| b.iter(|| sim.scan_setup(12).len()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
