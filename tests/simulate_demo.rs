//! The demo case is a complete, loadable project: every file `tunnel.toml`
//! names exists and parses with the library's own readers, the scan's point
//! count matches the summary, and the truth holds the paper's deformation.

use tunnelscan::demo::{generate, DemoOptions};
use tunnelscan::project::Project;

#[test]
fn demo_writes_a_loadable_project_with_its_truth() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("demo");
    let opts = DemoOptions { step_deg: 6.0, ..DemoOptions::default() };
    let files = generate(&dir, &opts).unwrap();
    let p = Project::load(&files.project).unwrap();
    assert_eq!(p.piles.as_ref(), Some(&files.piles));
    assert_eq!(p.scan, files.scan);
    assert_eq!(p.terrain.as_ref(), Some(&files.terrain));
    assert_eq!(p.truth.as_ref(), Some(&files.truth));
    assert_eq!(p.unit_length, 5.0);
    assert_eq!(p.deviation_tolerance, 0.01);
    let a = tunnelscan::io::piles::read_alignment(p.piles.as_ref().unwrap()).unwrap();
    assert_eq!((a.start(), a.end()), (0.0, 515.0));
    let table = tunnelscan::io::profile::read_profile(p.profile.as_ref().unwrap()).unwrap();
    assert_eq!(table.at(100.0), tunnelscan::profile::Profile::Arch(tunnelscan::profile::ArchParams::PAPER));
    let terrain = tunnelscan::io::mesh::read_mesh(p.terrain.as_ref().unwrap()).unwrap();
    assert!(terrain.triangles.len() > 1000);
    // The terrain is above the crown everywhere over the tunnel.
    let crown = a.position(257.5).unwrap().z + 5.56;
    let top = terrain.vertices.iter().map(|v| v.z).fold(f64::MIN, f64::max);
    assert!(top > crown + 40.0, "hill top {top} vs crown {crown}");
    let header = tunnelscan::io::las::LasReader::open(&p.scan).unwrap().header().number_of_points();
    assert_eq!(header, files.summary.points);
    assert_eq!(files.summary.pairs, 9);
    let truth = tunnelscan::simulate::Truth::read(p.truth.as_ref().unwrap()).unwrap();
    let defs = truth.deformations().unwrap();
    assert_eq!(defs.len(), 1);
    assert_eq!((defs[0].from, defs[0].to, defs[0].amplitude), (240.0, 280.0, -0.015));
    // Setups every 10 m from 5 m: 5, 15, …, 515.
    assert_eq!(truth.setups.len(), 52);
    assert_eq!(tunnelscan::io::pairs::read_pairs(p.pairs.as_ref().unwrap()).unwrap().len(), 9);
    // The second epoch: its own scan and pairs in the project, the first
    // epoch's settlement plus the planted movement, setups every 11 m from
    // 5.5 m (5.5, 16.5, …, 511.5), another scanner frame.
    assert_eq!(p.epochs.len(), 1);
    assert_eq!((p.epochs[0].scan.as_path(), p.epochs[0].pairs.as_deref()), (files.epoch_2.scan.as_path(), Some(files.epoch_2.pairs.as_path())));
    let truth_2 = tunnelscan::simulate::Truth::read(&files.epoch_2.truth).unwrap();
    let defs_2: Vec<(f64, f64, f64)> = truth_2.deformations().unwrap().iter().map(|d| (d.from, d.to, d.amplitude)).collect();
    assert_eq!(defs_2, vec![(240.0, 280.0, -0.015), (200.0, 260.0, -0.008), (380.0, 420.0, -0.012)]);
    assert_eq!(truth_2.setups.len(), 47);
    assert_ne!(files.summary_2.scan_to_bim, files.summary.scan_to_bim);
    assert!(p.gauge.is_some() && p.unroll.is_some());
}
