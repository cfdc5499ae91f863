//! The one scan pass (`tunnelscan::scan`) against the in-memory geometry it
//! streams: with a transform, a deviation stage and sections in one read, its
//! per-point values equal `Deviator` on the transformed points, its slabs
//! equal `cut_scan` on them, its output holds the transformed coordinates,
//! and LAS and LAZ inputs give the same results; the raw writer with a
//! transform changes only X, Y, Z and the header bounds; the map stage fills
//! the unrolled map as the in-memory deviator would.

use nalgebra::{Rotation3, Unit};
use std::path::{Path, PathBuf};
use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::monitor::{Sample, UnrolledMap};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::registration::Transform;
use tunnelscan::scan::{self, Stages};
use tunnelscan::section::{cut_scan, Deviator, PointResult, SectionCutter, SliceOptions};

const R: Real = 400.0;

fn alignment() -> Alignment {
    let piles = (0..=12)
        .map(|i| {
            let s = i as Real * 10.0;
            Pile { station: s, point: Point3::new(700_000.0 + R * (s / R).sin(), 5_000_000.0 + R * (1.0 - (s / R).cos()), 90.0 + 0.01 * s) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

/// A rotation of 20° about a tilted axis and a shift: the scanner frame.
fn scanner_to_bim() -> Transform {
    let r = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.05, 0.1, 1.0)), 0.35).matrix();
    Transform { rotation: r, translation: Vector3::new(12.5, -40.25, 3.0), scale: 1.0 }
}

/// Points on and around the arch in BIM coordinates, in scan order, and the
/// file holding them in the scanner's frame (LAS 1.4 format 6, or LAZ).
fn write_scan(dir: &Path, name: &str, a: &Alignment, t: &Transform) -> (PathBuf, Vec<Point3>) {
    let arch = ArchParams::PAPER;
    let (ai, h) = (arch.inner_radius(), arch.wall_height);
    let back = t.inverse();
    let mut bim = Vec::new();
    for k in 0..40_000 {
        let s = 0.5 + k as Real * 0.00295;
        let phi = -0.2 + (k % 97) as Real / 97.0 * (std::f64::consts::PI + 0.4);
        let r = ai + ((k % 13) as Real - 6.0) * 0.01;
        bim.push(a.frame(s, Plane::Normal).unwrap().to_world(r * phi.cos(), h + r * phi.sin()));
    }
    // 40 m off the axis: beyond the deviator's 20 m, flagged.
    bim.push(a.frame(60.0, Plane::Normal).unwrap().to_world(40.0, 1.0));
    let scanner: Vec<Point3> = bim.iter().map(|p| back.apply(p)).collect();
    let (lo, hi) = scanner.iter().fold((Point3::from([Real::INFINITY; 3]), Point3::from([Real::NEG_INFINITY; 3])), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    let mut b = las::Builder::from((1, 4));
    b.point_format = las::point::Format::new(6).unwrap();
    b.point_format.is_compressed = name.ends_with(".laz");
    b.transforms = las::Vector {
        x: las::Transform { scale: 1e-4, offset: (0.5 * (lo.x + hi.x)).round() },
        y: las::Transform { scale: 1e-4, offset: (0.5 * (lo.y + hi.y)).round() },
        z: las::Transform { scale: 1e-4, offset: (0.5 * (lo.z + hi.z)).round() },
    };
    let path = dir.join(name);
    let mut w = las::Writer::from_path(&path, b.into_header().unwrap()).unwrap();
    let mut stored = Vec::new();
    for (i, p) in scanner.iter().enumerate() {
        let point = las::Point { x: p.x, y: p.y, z: p.z, intensity: (i % 65_000) as u16, gps_time: Some(i as f64), ..Default::default() };
        w.write_point(point).unwrap();
    }
    w.close().unwrap();
    // The points as stored (quantised to 0.1 mm), back in BIM coordinates.
    let mut r = las::Reader::from_path(&path).unwrap();
    for p in r.read_all().unwrap().points() {
        let p = p.unwrap();
        stored.push(t.apply(&Point3::new(p.x, p.y, p.z)));
    }
    (path, stored)
}

fn run_all(scan: &Path, out: &Path, a: &Alignment, t: &Transform) -> scan::PassSummary {
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let deviator = Deviator::new(a, &table, Plane::Normal).with_max_distance(20.0).unwrap();
    let cutter = SectionCutter::new(a, &[10.0, 55.5, 100.0], &SliceOptions { thickness: 0.2, ..SliceOptions::default() }).unwrap();
    let stages = Stages { transform: Some(t), deviation: Some(&deviator), sections: Some(&cutter), ..Stages::default() };
    scan::run(scan, &stages, Some(out), &|_| ()).unwrap()
}

/// The four extra dimensions of every point of an output, read back.
fn extra_values(path: &Path) -> (Vec<Point3>, Vec<[Real; 4]>) {
    let mut r = las::Reader::from_path(path).unwrap();
    let mut xyz = Vec::new();
    let mut extra = Vec::new();
    for p in r.read_all().unwrap().points() {
        let p = p.unwrap();
        xyz.push(Point3::new(p.x, p.y, p.z));
        let e = &p.extra_bytes;
        let v = |k: usize| Real::from_le_bytes(e[8 * k..8 * k + 8].try_into().unwrap());
        extra.push([v(0), v(1), v(2), v(3)]);
    }
    (xyz, extra)
}

#[test]
fn one_pass_equals_the_in_memory_stages_on_the_transformed_points() {
    let dir = tempfile::tempdir().unwrap();
    let (a, t) = (alignment(), scanner_to_bim());
    let (las_path, bim) = write_scan(dir.path(), "scan.las", &a, &t);
    let out = dir.path().join("dev.las");
    let summary = run_all(&las_path, &out, &a, &t);
    assert_eq!(summary.points, bim.len() as u64);
    assert_eq!(summary.written, bim.len() as u64);
    assert!(summary.raw_read && summary.raw_write, "LAS to LAS with a transform takes the raw writer");

    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let deviator = Deviator::new(&a, &table, Plane::Normal).with_max_distance(20.0).unwrap();
    let mut expected: Vec<PointResult> = Vec::new();
    deviator.batch(&bim, &mut expected);
    let (xyz, extra) = extra_values(&out);
    for (i, ((p, e), x)) in xyz.iter().zip(&extra).zip(&expected).enumerate() {
        assert!((p - bim[i]).norm() < 1e-4, "point {i}: written at {p}, transformed {}", bim[i]);
        let want = [x.station, x.lateral, x.vertical, x.deviation];
        for k in 0..4 {
            assert!(
                (e[k] - want[k]).abs() < 1e-9 || (e[k].is_nan() && want[k].is_nan()),
                "point {i} value {k}: {} vs {}",
                e[k],
                want[k]
            );
        }
    }
    let d = summary.deviation.unwrap();
    assert_eq!(d.flagged, 1, "the point 40 m off the axis is flagged");

    let secs = cut_scan(&a, &table, &[10.0, 55.5, 100.0], &SliceOptions { thickness: 0.2, ..SliceOptions::default() }, &bim).unwrap();
    let slabs = summary.slabs.unwrap();
    for (k, sec) in secs.iter().enumerate() {
        assert!(sec.points.len() > 50, "section {k}: {} points", sec.points.len());
        assert_eq!(slabs.points[k], sec.points, "section {k}");
    }
}

#[test]
fn laz_and_las_inputs_give_the_same_pass() {
    let dir = tempfile::tempdir().unwrap();
    let (a, t) = (alignment(), scanner_to_bim());
    let (las_path, _) = write_scan(dir.path(), "scan.las", &a, &t);
    let (laz_path, _) = write_scan(dir.path(), "scan.laz", &a, &t);
    let from_las = run_all(&las_path, &dir.path().join("a.las"), &a, &t);
    let from_laz = run_all(&laz_path, &dir.path().join("b.laz"), &a, &t);
    assert!(!from_laz.raw_read);
    assert_eq!(from_las.deviation.map(|d| (d.points, d.flagged, d.in_band)), from_laz.deviation.map(|d| (d.points, d.flagged, d.in_band)));
    assert_eq!(from_las.slabs, from_laz.slabs);
    let (xa, ea) = extra_values(&dir.path().join("a.las"));
    let (xb, eb) = extra_values(&dir.path().join("b.laz"));
    assert_eq!(xa, xb);
    assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
}

#[test]
fn without_a_transform_records_are_copied_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let a = alignment();
    let (las_path, _) = write_scan(dir.path(), "scan.las", &a, &Transform::identity());
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let deviator = Deviator::new(&a, &table, Plane::Normal);
    let out = dir.path().join("dev.las");
    let s = scan::run(&las_path, &Stages { deviation: Some(&deviator), ..Stages::default() }, Some(&out), &|_| ()).unwrap();
    assert!(s.raw_read && s.raw_write);
    let input = las::Reader::from_path(&las_path).unwrap();
    let output = las::Reader::from_path(&out).unwrap();
    let (hi, ho) = (input.header(), output.header());
    let (li, lo) = (usize::from(hi.point_format().len()), usize::from(ho.point_format().len()));
    assert_eq!(lo, li + 32);
    let bi = std::fs::read(&las_path).unwrap();
    let bo = std::fs::read(&out).unwrap();
    let (oi, oo) = (bi.len() - li * s.points as usize, bo.len() - lo * s.points as usize);
    for k in 0..s.points as usize {
        assert_eq!(&bi[oi + k * li..oi + (k + 1) * li], &bo[oo + k * lo..oo + k * lo + li], "record {k}");
    }
}

#[test]
fn a_failed_pass_leaves_no_output_and_keeps_an_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = alignment();
    let (las_path, _) = write_scan(dir.path(), "scan.las", &a, &Transform::identity());
    let out = dir.path().join("dev.las");
    std::fs::write(&out, "precious").unwrap();
    // A transform sending points beyond what 32-bit LAS integers hold at the
    // output's scale fails mid-pass.
    let far = Transform { rotation: nalgebra::Matrix3::identity(), translation: Vector3::new(0.0, 0.0, 0.0), scale: 1e6 };
    let e = scan::run(&las_path, &Stages { transform: Some(&far), ..Stages::default() }, Some(&out), &|_| ());
    assert!(e.is_err());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
    let e = scan::run(&las_path, &Stages::default(), Some(&las_path), &|_| ()).unwrap_err().to_string();
    assert!(e.contains("input"), "{e}");
}

#[test]
fn the_icp_sample_reads_every_kth_point() {
    let dir = tempfile::tempdir().unwrap();
    let (a, t) = (alignment(), Transform::identity());
    let (las_path, stored) = write_scan(dir.path(), "scan.las", &a, &t);
    let (laz_path, _) = write_scan(dir.path(), "scan.laz", &a, &t);
    for path in [&las_path, &laz_path] {
        let s = scan::sample(path, 1000, &Default::default()).unwrap();
        let k = stored.len().div_ceil(1000);
        let want: Vec<Point3> = stored.iter().step_by(k).copied().collect();
        assert_eq!(s.len(), want.len());
        for (p, q) in s.iter().zip(&want) {
            assert!((p - q).norm() < 1e-9);
        }
    }
    assert!(scan::sample(&las_path, 0, &Default::default()).is_err());
}

#[test]
fn with_a_transform_the_raw_writer_rewrites_only_xyz_and_the_header_bounds_hold_the_points() {
    let dir = tempfile::tempdir().unwrap();
    let (a, t) = (alignment(), scanner_to_bim());
    let (las_path, bim) = write_scan(dir.path(), "scan.las", &a, &t);
    let out = dir.path().join("dev.las");
    let s = run_all(&las_path, &out, &a, &t);
    assert!(s.raw_write);
    // The las crate's reading of the output: the header's bounds are the
    // points' own, and the transformed coordinates within half the scale.
    let mut r = las::Reader::from_path(&out).unwrap();
    let h = r.header().clone();
    let points: Vec<las::Point> = r.read_all().unwrap().points().map(|p| p.unwrap()).collect();
    let (lo, hi) = points.iter().fold(([Real::INFINITY; 3], [Real::NEG_INFINITY; 3]), |(lo, hi), p| {
        ([lo[0].min(p.x), lo[1].min(p.y), lo[2].min(p.z)], [hi[0].max(p.x), hi[1].max(p.y), hi[2].max(p.z)])
    });
    let b = h.bounds();
    assert_eq!([b.min.x, b.min.y, b.min.z], lo);
    assert_eq!([b.max.x, b.max.y, b.max.z], hi);
    let t_out = h.transforms();
    // Offsets near the data (the centre of the transformed input box).
    for (k, t) in [t_out.x, t_out.y, t_out.z].iter().enumerate() {
        assert!(t.scale <= 1e-4 && t.offset > lo[k] - 10.0 && t.offset < hi[k] + 10.0, "{t_out:?}");
    }
    for (p, q) in points.iter().zip(&bim) {
        assert!((p.x - q.x).abs() <= 0.5 * t_out.x.scale + 1e-9 && (p.y - q.y).abs() <= 0.5 * t_out.y.scale + 1e-9);
        assert!((p.z - q.z).abs() <= 0.5 * t_out.z.scale + 1e-9);
    }
    // Every byte of a record after X, Y, Z is the input's.
    let (li, lo_len) = (usize::from(las::Reader::from_path(&las_path).unwrap().header().point_format().len()), usize::from(h.point_format().len()));
    let (bi, bo) = (std::fs::read(&las_path).unwrap(), std::fs::read(&out).unwrap());
    let n = s.points as usize;
    let (oi, oo) = (bi.len() - li * n, bo.len() - lo_len * n);
    for k in 0..n {
        assert_eq!(&bi[oi + k * li + 12..oi + (k + 1) * li], &bo[oo + k * lo_len + 12..oo + k * lo_len + li], "record {k}");
    }
}

#[test]
fn the_map_stage_counts_every_located_point_at_its_own_station_and_needs_the_deviation_stage() {
    let dir = tempfile::tempdir().unwrap();
    let (a, t) = (alignment(), scanner_to_bim());
    let (las_path, bim) = write_scan(dir.path(), "scan.las", &a, &t);
    let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
    let deviator = Deviator::new(&a, &table, Plane::Normal).with_max_distance(20.0).unwrap();
    let empty = UnrolledMap::new(&table, 0.0, 120.0, 2.0, 0.5, 0.5).unwrap();
    let stages = Stages { transform: Some(&t), deviation: Some(&deviator), map: Some(&empty), ..Stages::default() };
    let got = scan::run(&las_path, &stages, None, &|_| ()).unwrap().map.unwrap();

    // The same map filled point by point from the in-memory deviator (whose
    // warm starts differ from the pass's blocks, hence the tolerance).
    let mut results: Vec<PointResult> = Vec::new();
    deviator.batch(&bim, &mut results);
    let mut want = empty.clone();
    for r in &results {
        want.push(&Sample { station: r.station, u: r.lateral, v: r.vertical, deviation: r.deviation });
    }
    for (g, w) in got.cells().iter().zip(want.cells()) {
        assert_eq!((g.station, g.arc, g.count), (w.station, w.arc, w.count));
        assert!(g.value.zip(w.value).map_or(g.value == w.value, |(x, y)| (x - y).abs() < 1e-9), "{g:?} vs {w:?}");
    }
    // Every point is on the arch or the walls within ±6 cm of the intrados
    // (module `write_scan`), so each is counted but the flagged one.
    let counted: u64 = got.cells().iter().map(|c| c.count).sum();
    assert_eq!(counted, bim.len() as u64 - 1);

    let alone = Stages { map: Some(&empty), ..Stages::default() };
    let e = scan::run(&las_path, &alone, None, &|_| ()).unwrap_err().to_string();
    assert!(e.contains("unrolled map") && e.contains("deviation stage"), "{e}");
}
