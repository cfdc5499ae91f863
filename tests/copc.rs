//! COPC input (issue 15): a simulated tunnel scan (LAS) is turned into COPC
//! by PDAL's `writers.copc` or by the `copc-rs` crate (two independent
//! writers; copc-rs's nodes can be small) with the LAS's own scale and
//! offset, so both files hold the same integer coordinates. The truth is the LAS read in full by
//! the raw path: sections cut from the COPC file, which reads only the octree
//! nodes the slabs meet, must hold exactly the same points (as sets: the
//! orders differ) and equal statistics to 1e-9 (only summation order
//! differs). PDAL's layout is checked against the reader's node cubes, and a
//! damaged hierarchy is refused with the file named.
//!
//! PDAL is a prerequisite of the PDAL tests (`tests/support`): missing, they
//! skip with a note, and fail under `TUNNELSCAN_TEST_DATA=required`; the
//! copc-rs tests need nothing installed.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use tunnelscan::alignment::{Alignment, Plane};
use tunnelscan::io::las::copc::CopcReader;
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

/// A WKT coordinate system for copc-rs, which requires one (the simulated
/// LAS has none; the readers ignore it).
const WKT: &str = "PROJCS[\"WGS 84 / UTM zone 33N\",GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],\
PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"latitude_of_origin\",0],\
PARAMETER[\"central_meridian\",15],PARAMETER[\"scale_factor\",0.9996],PARAMETER[\"false_easting\",500000],PARAMETER[\"false_northing\",0],\
UNIT[\"metre\",1],AUTHORITY[\"EPSG\",\"32633\"]]";

/// Writes `las` as COPC with the `copc-rs` crate (an independent writer:
/// its own octree, LASzip 0.9 and point format 6), nodes of at most
/// `max_node` points, the LAS's scale and offset. The points are spread over
/// the levels at random (copc-rs's stochastic filling), seeded so that runs
/// write the same file.
fn to_copc_rs(las: &Path, copc: &Path, max_node: i32) {
    let mut reader = las09::Reader::from_path(las).unwrap();
    let mut builder = las09::Builder::from(reader.header().clone());
    builder.vlrs.push(las09::Vlr { user_id: "LASF_Projection".into(), record_id: 2112, description: "OGC WKT".into(), data: WKT.as_bytes().to_vec() });
    let mut header = builder.into_header().unwrap();
    let n = i32::try_from(header.number_of_points()).unwrap();
    // copc-rs centres its root cube on the header's bounds, and rounding can
    // put the cube's lower face past the lowest point (which it then refuses
    // as out of bounds): the bounds are grown by a metre. (copc-rs resets
    // the point counts.)
    let (b, pad) = (header.bounds(), 1.0);
    for (x, y, z) in [(b.min.x - pad, b.min.y - pad, b.min.z - pad), (b.max.x + pad, b.max.y + pad, b.max.z + pad)] {
        header.add_point(&las09::Point { x, y, z, ..Default::default() });
    }
    let mut writer = copc_rs::CopcWriter::from_path(copc, header, max_node / 8, max_node).unwrap();
    fastrand::seed(15);
    writer.write(reader.points().map(|p| p.unwrap()), n).unwrap();
}

/// Simulates a scan of a tunnel `length` metres long (`transform`:
/// `identity` or `random`) into `copc-{name}` in the target directory,
/// replaced by each run so that runs do not pile up copies of the files;
/// `copc` is named, not written.
fn simulate(name: &str, length: Real, step_deg: &str, transform: &str) -> Scan {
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
    Scan { piles, las, copc, truth }
}

/// A simulated scan converted to COPC by PDAL; `None` without PDAL.
fn make_scan(name: &str, length: Real, step_deg: &str, transform: &str) -> Option<Scan> {
    let pdal = support::pdal()?;
    let scan = simulate(name, length, step_deg, transform);
    to_copc(&pdal, &scan.las, &scan.copc);
    Some(scan)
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

/// Most points of a node in the bench's copc-rs file (the crate's default is
/// 16 384): ten sections of a 10 M-point tunnel then decode under 5 % of it.
const BENCH_NODE: i32 = 2048;

/// Nodes of `copc` whose points include one of a slab of `cutter`: the
/// nodes a reader that knew the points would have to read (a node's cube
/// meeting a slab is necessary, not sufficient, for this).
fn nodes_holding_slab_points(copc: &Path, cutter: &SectionCutter) -> usize {
    let mut r = CopcReader::open(copc, None).unwrap().expect("a COPC file");
    let dec = tunnelscan::io::las::raw::XyzDecoder::for_header(r.header());
    let (half, extent) = (cutter.half_thickness(), cutter.extent());
    let in_slab = |p: &Point3| {
        cutter.frames().iter().any(|f| {
            let d = p - f.origin;
            let w = f.normal.dot(&d);
            w.abs() <= half && d.norm_squared() - w * w <= extent * extent
        })
    };
    let mut buf = Vec::new();
    let mut holding = 0;
    while r.read_chunk(1, &mut buf).unwrap() > 0 {
        holding += usize::from(buf.chunks_exact(dec.record_len()).any(|rec| in_slab(&dec.xyz(rec))));
    }
    holding
}

/// Whether the closed box `b` meets the oriented box of a slab of `frame`
/// (the square `|u|, |v| ≤ extent`, `|w| ≤ half`, which holds the slab's
/// disc): no separating axis among the 15 of two boxes (the faces of each,
/// the cross products of their edges).
fn meets_slab_box(f: &tunnelscan::alignment::Frame, half: Real, extent: Real, b: &tunnelscan::section::Aabb) -> bool {
    use tunnelscan::math::Vector3;
    let (c, e) = ((b.min.coords + b.max.coords) / 2.0, (b.max - b.min) / 2.0);
    let d = c - f.origin.coords;
    let frame_axes = [(f.lateral, extent), (f.up, extent), (f.normal, half)];
    let world = [Vector3::x(), Vector3::y(), Vector3::z()];
    let mut axes: Vec<Vector3> = world.to_vec();
    axes.extend(frame_axes.iter().map(|(a, _)| *a));
    for w in &world {
        axes.extend(frame_axes.iter().map(|(a, _)| w.cross(a)).filter(|x| x.norm() > 1e-9));
    }
    axes.iter().all(|l| {
        let r = e.dot(&l.abs()) + frame_axes.iter().map(|(a, h)| h * a.dot(l).abs()).sum::<Real>();
        d.dot(l).abs() <= r
    })
}

/// Nodes of `copc` whose cube meets a slab box of `cutter`
/// ([`meets_slab_box`]): what a selection by the slabs' oriented boxes
/// would read.
fn nodes_meeting_slab_boxes(copc: &Path, cutter: &SectionCutter) -> usize {
    let r = CopcReader::open(copc, None).unwrap().expect("a COPC file");
    let (cube, t) = (r.cube(), r.header().transforms());
    let quantum = t.x.scale.max(t.y.scale).max(t.z.scale);
    let (half, extent) = (cutter.half_thickness(), cutter.extent());
    r.nodes()
        .filter(|n| {
            let b = cube.node(n.key).grown(quantum);
            cutter.frames().iter().any(|f| meets_slab_box(f, half, extent, &b))
        })
        .count()
}

/// The bench's case (benches/copc.sh): `TUNNELSCAN_COPC_BENCH` names one or
/// more directories (`:`-separated, e.g. a 2 km and a 4 km tunnel of the
/// same density), each with `piles.csv`, `scan.las` and PDAL's
/// `scan.copc.laz` (when PDAL is installed); the test writes `scan-rs.copc.laz` beside them with
/// copc-rs (nodes of at most [`BENCH_NODE`] points) unless it is there. For
/// each tunnel, COPC file and slab shape, the ten sections hold the points
/// of the LAS full pass (statistics to 1e-9), and a table row gives the
/// points decoded and the nodes read against those whose cube meets a
/// slab's oriented box and those holding a slab point.
#[test]
#[ignore = "run by benches/copc.sh on its 10 M-point files"]
fn ten_sections_of_the_bench_files() {
    let dirs = std::env::var_os("TUNNELSCAN_COPC_BENCH").expect("TUNNELSCAN_COPC_BENCH names the bench directories");
    for dir in std::env::split_paths(&dirs) {
        let scan = Scan { piles: dir.join("piles.csv"), las: dir.join("scan.las"), copc: dir.join("scan.copc.laz"), truth: PathBuf::new() };
        let rs = dir.join("scan-rs.copc.laz");
        if !rs.exists() {
            to_copc_rs(&scan.las, &rs, BENCH_NODE);
        }
        let a = alignment(&scan);
        let stations = ten_stations(&a);
        // PDAL's file is absent when the bench runs without PDAL.
        let writers: Vec<(&str, &PathBuf)> =
            [("PDAL writers.copc", &scan.copc), ("copc-rs, nodes ≤ 2 048", &rs)].into_iter().filter(|(_, p)| p.exists()).collect();
        for (thickness, extent) in [(0.05, 50.0), (0.5, 50.0), (0.5, 12.0)] {
            let cutter = SectionCutter::new(&a, &stations, &SliceOptions { plane: Plane::Normal, thickness, extent }).unwrap();
            let stages = Stages { sections: Some(&cutter), ..Stages::default() };
            let las_sections = sections(&cutter, cut(&scan.las, &stages));
            for &(writer, copc) in &writers {
                let part = cut(copc, &stages);
                let (read, nodes) = part.copc_nodes.unwrap();
                println!(
                    "| {:.0} | {writer} | {thickness} | {extent} | {} | {} | {:.2} % | {read} / {nodes} | {} | {} |",
                    a.end() - a.start(),
                    part.file_points,
                    part.decoded,
                    100.0 * part.decoded as Real / part.file_points as Real,
                    nodes_meeting_slab_boxes(copc, &cutter),
                    nodes_holding_slab_points(copc, &cutter),
                );
                let opts = StatsOptions::default();
                for (l, c) in las_sections.iter().zip(&sections(&cutter, part)) {
                    assert!(!l.points.is_empty(), "station {}", l.station());
                    assert_eq!(point_set(&l.points), point_set(&c.points), "{writer}, station {}", l.station());
                    let (ls, cs) = (serde_json::to_value(l.stats(&opts)).unwrap(), serde_json::to_value(c.stats(&opts)).unwrap());
                    assert_close(&ls, &cs, 1e-9, &format!("{writer}, station {}", l.station()));
                }
            }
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

/// A 300 m tunnel (about 130 k points) written by copc-rs with nodes of at
/// most 2 000 points, made once: a second writer, independent of PDAL and
/// needing nothing installed.
fn copc_rs_scan() -> &'static Scan {
    static SCAN: OnceLock<Scan> = OnceLock::new();
    SCAN.get_or_init(|| {
        let mut scan = simulate("copc-rs", 300.0, "2.5", "identity");
        scan.copc = scan.copc.with_file_name("scan-rs.copc.laz");
        to_copc_rs(&scan.las, &scan.copc, 2000);
        scan
    })
}

#[test]
fn sections_of_a_copc_rs_file_hold_exactly_the_points_of_the_las_full_pass() {
    let scan = copc_rs_scan();
    let a = alignment(scan);
    // Three sections: on a file this small copc-rs puts a third of the
    // points in the nodes of levels 0 to 3 (cubes of 32 m or more), which
    // ten sections 30 m apart would all meet.
    let cutter = cutter(&a, &[a.start() + 40.3, a.start() + 150.2, a.start() + 260.7]);
    let stages = Stages { sections: Some(&cutter), ..Stages::default() };
    let (full, part) = (cut(&scan.las, &stages), cut(&scan.copc, &stages));
    assert_eq!(part.file_points, full.file_points);
    let (read, nodes) = part.copc_nodes.unwrap();
    assert!(nodes > 50 && read < nodes / 2 && part.decoded < part.file_points * 3 / 5, "{read} of {nodes} nodes, {} points", part.decoded);
    let opts = StatsOptions::default();
    for (l, c) in sections(&cutter, full).iter().zip(&sections(&cutter, part)) {
        assert!(l.points.len() > 20, "station {}: {} points", l.station(), l.points.len());
        assert_eq!(point_set(&l.points), point_set(&c.points), "station {}", l.station());
        let (ls, cs) = (serde_json::to_value(l.stats(&opts)).unwrap(), serde_json::to_value(c.stats(&opts)).unwrap());
        assert_close(&ls, &cs, 1e-9, &format!("station {}", l.station()));
    }
}

#[test]
fn every_copc_rs_node_holds_only_points_of_its_cube_and_the_nodes_hold_every_point() {
    check_nodes(copc_rs_scan());
}

/// Writes the C ABI test's files (tests/c/test_scan_file.c) into
/// `tests/data/copc/`: a simulated 100 m tunnel (about 11 000 points) as LAS
/// and as COPC by copc-rs (nodes of at most 256 points), and its piles.
#[test]
#[ignore = "rewrites tests/data/copc; run by hand when the files must change"]
fn the_c_abi_test_files() {
    let scan = simulate("c-abi", 100.0, "5", "identity");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/copc");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(&scan.piles, dir.join("piles.csv")).unwrap();
    std::fs::copy(&scan.las, dir.join("tunnel.las")).unwrap();
    to_copc_rs(&scan.las, &dir.join("tunnel.copc.laz"), 256);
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
    check_nodes(scan);
}

/// Every node of `scan`'s COPC file holds only points of its cube, and the
/// nodes hold the LAS's points.
fn check_nodes(scan: &Scan) {
    let mut r = CopcReader::open(&scan.copc, None).unwrap().expect("a COPC file");
    let nodes: Vec<_> = r.nodes().copied().collect();
    let (cube, header) = (r.cube(), r.header().clone());
    let t = header.transforms();
    let dec = tunnelscan::io::las::raw::XyzDecoder::for_header(&header);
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
