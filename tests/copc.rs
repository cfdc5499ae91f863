//! COPC input (issue 15): a simulated tunnel scan (LAS) is turned into COPC
//! by PDAL's `writers.copc` with the LAS's own scale and offset, so both files
//! hold the same integer coordinates. The truth is the LAS read in full by
//! the raw path: sections cut from the COPC file, which reads only the octree
//! nodes the slabs meet, must hold exactly the same points (as sets: the
//! orders differ) and equal statistics to 1e-9 (only summation order
//! differs). PDAL's layout is checked against the reader's node cubes, and a
//! damaged hierarchy is refused with the file named.
//!
//! PDAL is a prerequisite (`tests/support`): missing, the tests skip with a
//! note, and fail under `TUNNELSCAN_TEST_DATA=required`.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use tunnelscan::alignment::{Alignment, Plane};
use tunnelscan::io::copc::CopcReader;
use tunnelscan::math::{Point3, Real};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::scan::{self, PassSummary, Source, Stages};
use tunnelscan::section::{Deviator, Region, Section, SectionCutter, SectionPoint, SliceOptions, StatsOptions};

fn tunnelscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(args).output().expect("run tunnelscan")
}

/// A georeferenced centreline (x ≈ 512 000 m, y ≈ 4 100 000 m): straight at
/// 30° north of east for the first half, then a left-hand curve of radius
/// 600 m, rising 1 %; piles every 20 m.
fn write_piles(dir: &Path, length: Real) -> PathBuf {
    let (h, r, straight) = (30f64.to_radians(), 600.0, length / 2.0);
    let mut csv = String::from("station,x,y,z\n");
    let mut s = 0.0;
    while s <= length + 1e-9 {
        let (x, y) = if s <= straight {
            (s * h.cos(), s * h.sin())
        } else {
            let th = h + (s - straight) / r;
            (straight * h.cos() + r * (th.sin() - h.sin()), straight * h.sin() - r * (th.cos() - h.cos()))
        };
        csv.push_str(&format!("{s},{:.6},{:.6},{:.6}\n", 512_000.0 + x, 4_100_000.0 + y, 300.0 + 0.01 * s));
        s += 20.0;
    }
    let path = dir.join("piles.csv");
    std::fs::write(&path, csv).unwrap();
    path
}

/// The files of one simulated scan.
struct Scan {
    piles: PathBuf,
    las: PathBuf,
    copc: PathBuf,
    truth: PathBuf,
}

/// `pdal translate las copc` through `writers.copc` with the LAS's scale and
/// offset.
fn to_copc(pdal: &Path, las: &Path, copc: &Path) {
    let header = las::Reader::from_path(las).unwrap().header().clone();
    let t = header.transforms();
    let mut args = vec!["translate".to_string(), las.display().to_string(), copc.display().to_string(), "--writer".into(), "writers.copc".into()];
    for (axis, t) in [("x", t.x), ("y", t.y), ("z", t.z)] {
        args.push(format!("--writers.copc.scale_{axis}={}", t.scale));
        args.push(format!("--writers.copc.offset_{axis}={}", t.offset));
    }
    let out = Command::new(pdal).args(&args).output().expect("run pdal");
    assert!(out.status.success(), "pdal translate failed: {}", String::from_utf8_lossy(&out.stderr));
}

/// Simulates a scan of a tunnel `length` metres long (`transform`:
/// `identity` or `random`) and converts it to COPC; `None` without PDAL.
fn make_scan(name: &str, length: Real, step_deg: &str, transform: &str) -> Option<Scan> {
    let pdal = support::pdal()?;
    // In the target directory under a fixed name, replaced by each run, so
    // runs do not pile up copies of the files.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("copc-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let piles = write_piles(&dir, length);
    let (las, copc, truth) = (dir.join("scan.las"), dir.join("scan.copc.laz"), dir.join("truth.json"));
    let out = tunnelscan(&[
        "simulate",
        "--piles",
        piles.to_str().unwrap(),
        "--out",
        las.to_str().unwrap(),
        "--pairs",
        dir.join("pairs.csv").to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--step-deg",
        step_deg,
        "--transform",
        transform,
    ]);
    assert!(out.status.success(), "simulate failed: {}", String::from_utf8_lossy(&out.stderr));
    to_copc(&pdal, &las, &copc);
    Some(Scan { piles, las, copc, truth })
}

/// A 1.2 km tunnel in the piles' frame (3.2 M points: PDAL writes nodes of
/// up to 10⁵ points, so about 60 nodes), made once.
fn straight_scan() -> Option<&'static Scan> {
    static SCAN: OnceLock<Option<Scan>> = OnceLock::new();
    SCAN.get_or_init(|| make_scan("bim", 1200.0, "1", "identity")).as_ref()
}

/// A 600 m tunnel in a scanner frame (random transform; 0.7 M points),
/// made once.
fn scanner_frame_scan() -> Option<&'static Scan> {
    static SCAN: OnceLock<Option<Scan>> = OnceLock::new();
    SCAN.get_or_init(|| make_scan("scanner", 600.0, "1.5", "random")).as_ref()
}

fn alignment(scan: &Scan) -> Alignment {
    tunnelscan::io::piles::read_alignment(&scan.piles).unwrap()
}

fn profiles() -> ProfileTable {
    ProfileTable::constant(Profile::Arch(ArchParams::PAPER))
}

/// The CLI's slab defaults but 0.5 m thick: 10 sections spread along the
/// whole tunnel.
fn cutter(a: &Alignment, stations: &[Real]) -> SectionCutter {
    SectionCutter::new(a, stations, &SliceOptions { plane: Plane::Normal, thickness: 0.5, extent: 50.0 }).unwrap()
}

fn cut(path: &Path, stages: &Stages) -> PassSummary {
    scan::run(path, stages, None, &|_| ()).unwrap()
}

/// A section's points as a sorted list of their `(u, v, w)` bits.
fn point_set(points: &[SectionPoint]) -> Vec<[u64; 3]> {
    let mut v: Vec<[u64; 3]> = points.iter().map(|p| [p.u.to_bits(), p.v.to_bits(), p.w.to_bits()]).collect();
    v.sort_unstable();
    v
}

/// Every number of two JSON values equal within `tol`, everything else equal.
fn assert_close(a: &serde_json::Value, b: &serde_json::Value, tol: Real, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= tol, "{at}: {x} vs {y}");
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (k, (x, y)) in x.iter().zip(y).enumerate() {
                assert_close(x, y, tol, &format!("{at}[{k}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>(), "{at}");
            for (k, x) in x {
                assert_close(x, &y[k], tol, &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

fn sections(cutter: &SectionCutter, pass: PassSummary) -> Vec<Section> {
    cutter.sections(pass.slabs.unwrap(), &profiles())
}

/// The bench's case (benches/copc.sh): `TUNNELSCAN_COPC_BENCH` names a
/// directory with `piles.csv`, `scan.las` and `scan.copc.laz` (10 M points);
/// the ten sections from both files hold the same points, and the share of
/// the COPC file decoded is printed.
#[test]
#[ignore = "run by benches/copc.sh on its 10 M-point files"]
fn ten_sections_of_the_bench_files() {
    let dir = PathBuf::from(std::env::var("TUNNELSCAN_COPC_BENCH").expect("TUNNELSCAN_COPC_BENCH names the bench directory"));
    let scan = Scan { piles: dir.join("piles.csv"), las: dir.join("scan.las"), copc: dir.join("scan.copc.laz"), truth: PathBuf::new() };
    let a = alignment(&scan);
    let stations = ten_stations(&a);
    for (thickness, extent) in [(0.05, 50.0), (0.5, 50.0), (0.5, 12.0)] {
        let cutter = SectionCutter::new(&a, &stations, &SliceOptions { plane: Plane::Normal, thickness, extent }).unwrap();
        let stages = Stages { sections: Some(&cutter), ..Stages::default() };
        let (full, part) = (cut(&scan.las, &stages), cut(&scan.copc, &stages));
        let (read, nodes) = part.copc_nodes.unwrap();
        println!(
            "| {thickness} | {extent} | {} | {} | {:.1} % | {read} / {nodes} |",
            part.file_points,
            part.decoded,
            100.0 * part.decoded as Real / part.file_points as Real
        );
        let opts = StatsOptions::default();
        for (l, c) in sections(&cutter, full).iter().zip(&sections(&cutter, part)) {
            assert_eq!(point_set(&l.points), point_set(&c.points), "station {}", l.station());
            let (ls, cs) = (serde_json::to_value(l.stats(&opts)).unwrap(), serde_json::to_value(c.stats(&opts)).unwrap());
            assert_close(&ls, &cs, 1e-9, &format!("station {}", l.station()));
        }
    }
}

/// Ten stations 10 % of the tunnel apart, on the straight and on the curve.
fn ten_stations(a: &Alignment) -> Vec<Real> {
    let l = a.end() - a.start();
    (0..10).map(|k| a.start() + l * (0.05 + 0.1 * k as Real) + 0.37).collect()
}

#[test]
fn copc_sections_hold_exactly_the_points_of_the_las_full_pass() {
    let Some(scan) = straight_scan() else { return };
    let a = alignment(scan);
    let cutter = cutter(&a, &ten_stations(&a));
    let stages = Stages { sections: Some(&cutter), ..Stages::default() };
    let full = cut(&scan.las, &stages);
    assert!(full.raw_read && full.decoded == full.file_points);
    let part = cut(&scan.copc, &stages);
    let (read, nodes) = part.copc_nodes.unwrap();
    eprintln!(
        "COPC: {} of {} points decoded ({:.1} %), {read} of {nodes} nodes, {} of the LAS pass's bytes",
        part.decoded,
        part.file_points,
        100.0 * part.decoded as Real / part.file_points as Real,
        part.bytes_read.unwrap(),
    );
    assert_eq!(part.file_points, full.file_points);
    // PDAL's nodes hold up to 10⁵ points, so ten sections of a 3 M-point file
    // still need most of it (benches/copc.sh measures 10 M points); what is
    // checked here is that nodes are skipped and that no needed point is.
    assert!(read < nodes && part.decoded < part.file_points, "{} of {}", part.decoded, part.file_points);
    assert_eq!(part.points, part.decoded);
    let (las_sections, copc_sections) = (sections(&cutter, full), sections(&cutter, part));
    let opts = StatsOptions::default();
    for (l, c) in las_sections.iter().zip(&copc_sections) {
        assert!(l.points.len() > 100, "station {}: {} points", l.station(), l.points.len());
        assert_eq!(point_set(&l.points), point_set(&c.points), "station {}", l.station());
        let (ls, cs) = (serde_json::to_value(l.stats(&opts)).unwrap(), serde_json::to_value(c.stats(&opts)).unwrap());
        assert_close(&ls, &cs, 1e-9, &format!("station {}", l.station()));
    }
}

#[test]
fn a_region_read_gives_the_file_indices_of_a_full_read() {
    let Some(scan) = straight_scan() else { return };
    let a = alignment(scan);
    let cutter = cutter(&a, &ten_stations(&a));
    let part = cut(&scan.copc, &Stages { sections: Some(&cutter), ..Stages::default() });
    // A deviation stage needs every point: every node is read, in file order.
    let deviator = Deviator::new(&a, &profiles(), Plane::Normal);
    let all = cut(&scan.copc, &Stages { sections: Some(&cutter), deviation: Some(&deviator), ..Stages::default() });
    assert_eq!(all.decoded, all.file_points);
    let (read, nodes) = all.copc_nodes.unwrap();
    assert_eq!(read, nodes);
    assert_eq!(part.slabs.unwrap(), all.slabs.unwrap());
}

#[test]
fn deviation_of_a_copc_file_equals_the_las_deviation() {
    let Some(scan) = scanner_frame_scan() else { return };
    let a = alignment(scan);
    let t = tunnelscan::simulate::Truth::read(&scan.truth).unwrap().transform().unwrap();
    let deviator = Deviator::new(&a, &profiles(), Plane::Normal).with_max_distance(10.0).unwrap();
    let stages = Stages { transform: Some(&t), deviation: Some(&deviator), ..Stages::default() };
    let (las, copc) = (cut(&scan.las, &stages), cut(&scan.copc, &stages));
    assert_eq!(copc.decoded, copc.file_points);
    let (l, c) = (las.deviation.unwrap(), copc.deviation.unwrap());
    assert_eq!((l.points, l.flagged, l.in_band), (c.points, c.flagged, c.in_band));
    for (x, y) in [(l.mean, c.mean), (l.rms, c.rms), (l.max_outward, c.max_outward), (l.max_inward, c.max_inward)] {
        assert!((x.unwrap() - y.unwrap()).abs() <= 1e-9, "{x:?} vs {y:?}");
    }
}

#[test]
fn through_a_transform_the_slabs_map_back_to_the_scanner_frame() {
    let Some(scan) = scanner_frame_scan() else { return };
    let a = alignment(scan);
    let t = tunnelscan::simulate::Truth::read(&scan.truth).unwrap().transform().unwrap();
    assert!(t.rotation_angle() > 0.1, "the simulated scanner frame is turned");
    let cutter = cutter(&a, &[60.3, 333.3, 555.5]);
    let stages = Stages { transform: Some(&t), sections: Some(&cutter), ..Stages::default() };
    let (full, part) = (cut(&scan.las, &stages), cut(&scan.copc, &stages));
    assert!(part.decoded < part.file_points);
    for (l, c) in sections(&cutter, full).iter().zip(&sections(&cutter, part)) {
        assert!(l.points.len() > 100, "station {}", l.station());
        assert_eq!(point_set(&l.points), point_set(&c.points), "station {}", l.station());
    }
}

#[test]
fn every_pdal_node_holds_only_points_of_its_cube_and_the_nodes_hold_every_point() {
    let Some(scan) = scanner_frame_scan() else { return };
    let mut r = CopcReader::open(&scan.copc, None).unwrap().expect("a COPC file");
    let nodes: Vec<_> = r.nodes().copied().collect();
    let (cube, header) = (r.cube(), r.header().clone());
    let t = header.transforms();
    let dec = tunnelscan::io::points::XyzDecoder::for_header(&header);
    let mut buf = Vec::new();
    let mut total = 0u64;
    for node in &nodes {
        // One node per read when a single record is asked for.
        let n = r.read_chunk(1, &mut buf).unwrap();
        assert_eq!(n as u64, node.points);
        let b = cube.node(node.key).grown(t.x.scale.max(t.y.scale).max(t.z.scale));
        for rec in buf.chunks_exact(dec.record_len()) {
            let p = dec.xyz(rec);
            assert!(b.contains(&p), "node {:?}: {p} outside {b:?}", node.key);
        }
        total += n as u64;
    }
    assert_eq!(r.read_chunk(1, &mut buf).unwrap(), 0);
    assert_eq!(total, header.number_of_points());
    assert_eq!(total, las::Reader::from_path(&scan.las).unwrap().header().number_of_points());
}

fn bits(p: &Point3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

#[test]
fn a_station_range_region_reads_every_point_located_in_the_range() {
    let Some(scan) = straight_scan() else { return };
    let a = alignment(scan);
    let (from, to, radius) = (410.0, 530.0, 10.0);
    let region = Region::from_station_range(&a, from, to, radius).unwrap();
    let mut source = Source::open_within(&scan.copc, Some(&region)).unwrap();
    let dec = source.decoder();
    let mut buf = Vec::new();
    let mut read: Vec<[u64; 3]> = Vec::new();
    while source.read_chunk(1 << 18, &mut buf).unwrap() > 0 {
        read.extend(buf.chunks_exact(dec.record_len()).map(|r| bits(&dec.xyz(r))));
    }
    let total = source.header().number_of_points();
    assert!((read.len() as u64) < total / 2, "{} of {total}", read.len());
    read.sort_unstable();
    // Truth: every LAS point located in [from, to] within the radius.
    let deviator = Deviator::new(&a, &profiles(), Plane::Normal).with_max_distance(radius).unwrap();
    let mut las = Source::open(&scan.las).unwrap();
    let ldec = las.decoder();
    let mut wanted = 0;
    while las.read_chunk(1 << 18, &mut buf).unwrap() > 0 {
        let pts: Vec<Point3> = buf.chunks_exact(ldec.record_len()).map(|r| ldec.xyz(r)).collect();
        let mut results = Vec::new();
        deviator.batch(&pts, &mut results);
        for (p, r) in pts.iter().zip(&results) {
            if r.is_located() && (from..=to).contains(&r.station) {
                wanted += 1;
                assert!(read.binary_search(&bits(p)).is_ok(), "{p} at station {} was not read", r.station);
            }
        }
    }
    assert!(wanted > 10_000, "{wanted} points in the range");
}

/// A copy of the small COPC file with `edit` applied to its bytes.
fn damaged(scan: &Scan, name: &str, edit: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let mut bytes = std::fs::read(&scan.copc).unwrap();
    edit(&mut bytes);
    let path = scan.copc.with_file_name(format!("{name}.copc.laz"));
    std::fs::write(&path, bytes).unwrap();
    path
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

#[test]
fn a_damaged_hierarchy_is_refused_naming_the_file() {
    let Some(scan) = scanner_frame_scan() else { return };
    // The info VLR's payload follows its 54-byte header at byte 375.
    const INFO: usize = 375 + 54;
    let root = |b: &[u8]| u64_at(b, INFO + 40) as usize;
    let cases: Vec<(PathBuf, &str)> = vec![
        (
            damaged(scan, "root-outside", |b| {
                let far = (b.len() as u64 + 1000).to_le_bytes();
                b[INFO + 40..INFO + 48].copy_from_slice(&far);
            }),
            "root hierarchy page",
        ),
        (damaged(scan, "truncated", |b| b.truncate(b.len() * 3 / 5)), ""),
        (
            damaged(scan, "node-outside", |b| {
                let (r, far) = (root(b), (b.len() as u64 * 2).to_le_bytes());
                b[r + 16..r + 24].copy_from_slice(&far);
            }),
            "lies outside",
        ),
        (
            damaged(scan, "node-short", |b| {
                // A node's chunk said to be 40 bytes long: it cannot decompress.
                let r = root(b);
                b[r + 24..r + 28].copy_from_slice(&40i32.to_le_bytes());
            }),
            "do not decompress",
        ),
        (
            damaged(scan, "count", |b| {
                let r = root(b);
                let n = i32::from_le_bytes(b[r + 28..r + 32].try_into().unwrap());
                b[r + 28..r + 32].copy_from_slice(&(n + 7).to_le_bytes());
            }),
            "header declares",
        ),
    ];
    for (path, what) in &cases {
        let e = scan::run(path, &Stages::default(), None, &|_| ()).unwrap_err().to_string();
        assert!(e.contains(&path.display().to_string()) && e.contains(what), "{}: {e}", path.display());
    }
    // Through the CLI: exit 1, the message names the file, nothing written.
    let (path, _) = &cases[0];
    let out_dir = path.with_file_name("sections-out");
    let out = tunnelscan(&[
        "section",
        "--piles",
        scan.piles.to_str().unwrap(),
        "--scan",
        path.to_str().unwrap(),
        "--at",
        "200",
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&path.display().to_string()) && stderr.contains("root hierarchy page"), "{stderr}");
    assert!(!out_dir.exists() || std::fs::read_dir(&out_dir).unwrap().next().is_none());
}

#[test]
fn a_station_range_reads_only_its_nodes_and_equals_the_las_range() {
    let Some(scan) = scanner_frame_scan() else { return };
    let a = alignment(scan);
    let t = tunnelscan::simulate::Truth::read(&scan.truth).unwrap().transform().unwrap();
    let deviator = Deviator::new(&a, &profiles(), Plane::Normal).with_max_distance(10.0).unwrap();
    let (s0, s1) = (a.start(), a.end());
    // The middle third: it holds no flagged points (they belong to the range
    // holding the start), so the pass reads only the nodes near its stations.
    let range = tunnelscan::scan::StationRange::new(Some(s0 + (s1 - s0) / 3.0), Some(s0 + 2.0 * (s1 - s0) / 3.0), s0, s1).unwrap();
    let stages = Stages { transform: Some(&t), deviation: Some(&deviator), range: Some(&range), ..Stages::default() };
    let (las, copc) = (cut(&scan.las, &stages), cut(&scan.copc, &stages));
    assert!(copc.decoded < copc.file_points * 2 / 3, "decoded {} of {}", copc.decoded, copc.file_points);
    let (l, c) = (las.deviation.unwrap(), copc.deviation.unwrap());
    assert!(l.points > 0);
    assert_eq!((l.points, l.flagged, l.in_band), (c.points, c.flagged, c.in_band));
    for (x, y) in [(l.mean, c.mean), (l.rms, c.rms), (l.max_outward, c.max_outward), (l.max_inward, c.max_inward)] {
        assert!((x.unwrap() - y.unwrap()).abs() <= 1e-9, "{x:?} vs {y:?}");
    }
}
