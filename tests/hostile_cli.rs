//! Bad input through the CLI (issue 14): each row is a command line and the
//! files it finds. Every row must exit 1 (never 101 or 134, a panic or an
//! abort), name the offending input in its message, create no file and leave
//! every existing file byte for byte as it was.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};

const PILES: &str = "station,x,y,z\n0,0,0,0\n100,100,0,0\n";
const PAIRS: &str = "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,10,0,0\nC,0,10,0,0,10,0\nD,0,0,10,0,0,10\n";

/// A binary PLY: three vertices and one face whose list is `face` (count then indices).
fn ply(count: u32, indices: &[i32]) -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uint int vertex_indices\nend_header\n"
        .to_vec();
    for c in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        b.extend_from_slice(&c.to_le_bytes());
    }
    b.extend_from_slice(&count.to_le_bytes());
    for k in indices {
        b.extend_from_slice(&k.to_le_bytes());
    }
    b
}

/// A valid LAS 1.2 file of three points, its x scale (header byte 131) replaced by `x_scale`.
fn las_with_scale(x_scale: f64) -> Vec<u8> {
    let mut b = las_file((1, 2));
    b[131..139].copy_from_slice(&x_scale.to_le_bytes());
    b
}

/// A valid LAS 1.4 file of three points whose 64-bit point count (header byte 247) says `count`.
fn las_14_with_count(count: u64) -> Vec<u8> {
    let mut b = las_file((1, 4));
    b[247..255].copy_from_slice(&count.to_le_bytes());
    b
}

fn las_file(version: (u8, u8)) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.las");
    {
        let header = las::Builder::from(version).into_header().unwrap();
        let mut w = las::Writer::from_path(&path, header).unwrap();
        for x in [0.0, 1.0, 2.0] {
            w.write_point(las::Point { x, y: 1.0, z: 2.0, ..Default::default() }).unwrap();
        }
        w.close().unwrap();
    }
    std::fs::read(&path).unwrap()
}

struct Case {
    name: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<&'static str>,
    /// Substrings the message must contain (the named input first).
    expect: Vec<&'static str>,
    /// Substrings it must not contain.
    refuse: Vec<&'static str>,
}

fn case(name: &'static str, files: &[(&'static str, &[u8])], args: &'static str, expect: &[&'static str]) -> Case {
    Case {
        name,
        files: files.iter().map(|(n, b)| (*n, b.to_vec())).collect(),
        args: args.split_whitespace().collect(),
        expect: expect.to_vec(),
        refuse: Vec::new(),
    }
}

fn cases() -> Vec<Case> {
    let piles: &[u8] = PILES.as_bytes();
    let pairs: &[u8] = PAIRS.as_bytes();
    let arch = b"kind = \"straight-wall-arch\"\narch_radius = 4.2\n";
    let mut rows = vec![
        // crashes
        case("unit length 1e-12", &[("piles.csv", piles)], "model --piles piles.csv --unit-length 1e-12 --out m.ply", &["unit_length", "100000"]),
        case(
            "PLY face claiming 2^32-1 vertices",
            &[("piles.csv", piles), ("pairs.csv", pairs), ("scan.las", b"x"), ("m.ply", &ply(u32::MAX, &[0, 1, 2]))],
            "register --pairs pairs.csv --icp --model m.ply --scan scan.las",
            &["m.ply", "4294967295"],
        ),
        case(
            "negative PLY index",
            &[("piles.csv", piles), ("pairs.csv", pairs), ("scan.las", b"x"), ("m.ply", &ply(3, &[0, 1, -1]))],
            "register --pairs pairs.csv --icp --model m.ply --scan scan.las",
            &["m.ply", "index -1"],
        ),
        case(
            "ray grid 1e-6 degrees",
            &[("piles.csv", piles)],
            "simulate --piles piles.csv --step-deg 1e-6 --out s.las --pairs p.csv --truth t.json",
            &["step_h_deg", "rays per setup"],
        ),
        case(
            "arch radius 1e300",
            &[("piles.csv", piles), ("big.toml", b"kind = \"straight-wall-arch\"\narch_radius = 1e300\n")],
            "model --piles piles.csv --profile big.toml --out m.ply",
            &["big.toml", "arch_radius"],
        ),
        case(
            "piles spanning 1e12 m",
            &[("huge.csv", b"station,x,y,z\n0,0,0,0\n1e12,1e12,0,0\n")],
            "model --piles huge.csv --out m.ply",
            &["huge.csv", "line 3"],
        ),
        // files destroyed
        case(
            "failed simulate keeps existing scan and pairs",
            &[("piles.csv", piles), ("s.las", b"user scan"), ("p.csv", b"user pairs"), ("t.json/keep", b"x")],
            "simulate --piles piles.csv --step-deg 5 --out s.las --pairs p.csv --truth t.json",
            &["--truth", "t.json", "not a regular file"],
        ),
        case(
            "one output spelled two ways",
            &[("piles.csv", piles)],
            "simulate --piles piles.csv --step-deg 5 --out s.las --pairs ./s.las --truth t.json",
            &["--pairs", "./s.las", "--out", "same file"],
        ),
        case("profile SVG over its input", &[("profile.toml", arch)], "profile --profile profile.toml --svg profile.toml", &["--svg", "profile.toml", "same file"]),
        case(
            "unrolled map CSV over its scan",
            &[("piles.csv", piles), ("scan.las", b"user scan")],
            "unroll --piles piles.csv --scan scan.las --cell-station 1 --cell-arc 0.25 --png m.png --csv ./scan.las",
            &["--csv", "scan.las", "same file"],
        ),
        case(
            "gauge table over its gauge",
            &[("piles.csv", piles), ("scan.las", b"user scan"), ("g/gauge.csv", b"u,v\n0,0\n1,0\n1,1\n")],
            "gauge --piles piles.csv --scan scan.las --gauge g/gauge.csv --every 10 --out g",
            &["--out", "gauge.csv", "same file"],
        ),
        case(
            "register output over its pairs",
            &[("pairs.csv", pairs), ("scan.las", &las_with_scale(0.001))],
            "register --pairs pairs.csv --apply scan.las --out ./pairs.csv",
            &["--out", "pairs.csv", "same file"],
        ),
        case("model over its piles", &[("piles.csv", piles)], "model --piles piles.csv --out piles.csv", &["--out", "piles.csv", "same file"]),
        // nonsense accepted
        case("decimal comma in piles", &[("piles.csv", b"station,x,y,z\n0,0,0,0\n100,100,5,0,0\n")], "model --piles piles.csv --out m.ply", &["piles.csv", "line 3", "decimal comma"]),
        case(
            "decimal comma in pairs",
            &[("pairs.csv", b"id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,10,0,0,5\nC,0,10,0,0,10,0\n")],
            "register --pairs pairs.csv",
            &["pairs.csv", "line 3", "decimal comma"],
        ),
        case(
            "pair coordinate 1e308",
            &[("pairs.csv", b"id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,1e308,0,0,10,0,0\nC,0,10,0,0,10,0\n")],
            "register --pairs pairs.csv",
            &["pairs.csv", "line 3", "scan_x"],
        ),
        case("pile coordinate -1e308", &[("piles.csv", b"station,x,y,z\n0,0,0,0\n100,-1e308,0,0\n")], "model --piles piles.csv --out m.ply", &["piles.csv", "line 3", "`x`"]),
        case(
            "stations 1e-12 apart for piles 1 m apart",
            &[("piles.csv", b"station,x,y,z\n0,0,0,0\n1e-12,1,0,0\n2,2,0,0\n")],
            "model --piles piles.csv --out m.ply",
            &["piles.csv", "piles 1 and 2"],
        ),
        case(
            "BIM pairs in millimetres",
            &[("pairs.csv", b"id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,10000,0,0\nC,0,10,0,0,10000,0\nD,0,0,10,0,0,10000\n")],
            "register --pairs pairs.csv",
            &["pairs.csv", "1000.0000"],
        ),
        case(
            "NaN LAS scale",
            &[("pairs.csv", pairs), ("scan.las", &las_with_scale(f64::NAN))],
            "register --pairs pairs.csv --apply scan.las --out out.las",
            &["scan.las", "scale NaN"],
        ),
        case(
            "LAS 1.4 point count overflowing (found by fuzz_las_header)",
            &[("pairs.csv", pairs), ("scan.las", &las_14_with_count(u64::MAX))],
            "register --pairs pairs.csv --apply scan.las --out out.las",
            &["scan.las", "overflows"],
        ),
        // messages
        case("missing input names its cause once", &[], "model --piles nothere.csv --out m.ply", &["nothere.csv", "No such file"]),
    ];
    rows.extend(size_cases());
    rows.extend(directory_cases());
    let mut polyline = case(
        "self-intersecting polyline",
        &[("p.toml", b"kind = \"polyline\"\nfile = \"v.txt\"\norder = \"as-is\"\n"), ("v.txt", b"0 0\n4 0\n4 4\n2 -1\n0 4\n")],
        "profile --profile p.toml --svg p.svg",
        &["v.txt", "crosses itself"],
    );
    polyline.refuse = vec!["lining_thickness"];
    rows.push(polyline);
    rows
}

/// A curved centreline: a 100 m straight, then a bend.
const BEND: &str = "station,x,y,z\n0,0,0,0\n100,100,0,0\n200,195,30,0\n";

/// A pairs CSV of `n` pairs on a helix (no three collinear), the BIM frame shifted.
fn many_pairs(n: usize) -> Vec<u8> {
    let mut t = String::from("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n");
    for k in 0..n {
        let a = k as f64 * 0.37;
        let (x, y, z) = (10.0 * a.cos(), 10.0 * a.sin(), k as f64 * 0.01);
        t.push_str(&format!("P{k},{x},{y},{z},{},{},{}\n", x + 100.0, y + 200.0, z + 3.0));
    }
    t.into_bytes()
}

/// A project whose piles, pairs and scans are valid and whose `extra` TOML
/// (tables) asks for too much.
fn project(extra: &str) -> Vec<u8> {
    format!("piles = \"piles.csv\"\nscan = \"scan.las\"\npairs = \"pairs.csv\"\n{extra}").into_bytes()
}

/// Issue 26, class 1: every size the user types that multiplies into memory
/// or time is refused before anything is allocated, naming the parameter,
/// the product and the limit.
fn size_cases() -> Vec<Case> {
    let piles: &[u8] = PILES.as_bytes();
    let scan = las_file((1, 2));
    let pairs: &[u8] = PAIRS.as_bytes();
    let epoch = "[[epochs]]\nscan = \"scan.las\"\n";
    let with_run = |name: &'static str, toml: String, expect: &[&'static str]| Case {
        name,
        files: vec![("piles.csv", piles.to_vec()), ("pairs.csv", pairs.to_vec()), ("scan.las", scan.clone()), ("tunnel.toml", project(&toml))],
        args: "run tunnel.toml --out out --quiet".split_whitespace().collect(),
        expect: expect.to_vec(),
        refuse: Vec::new(),
    };
    let scan_files = [("piles.csv", piles), ("scan.las", &scan[..])];
    vec![
        case("sector 1e-12 degrees (aborted on petabytes)", &scan_files, "section --piles piles.csv --scan scan.las --at 50 --sector 1e-12 --out s", &["--sector", "sector = 0.000000000001", "3600"]),
        case("sector 0.01 degrees", &scan_files, "section --piles piles.csv --scan scan.las --at 50 --sector 0.01 --out s", &["sector", "36000 bins", "3600"]),
        case("sectors × sections", &scan_files, "section --piles piles.csv --scan scan.las --every 0.05 --sector 0.1 --out s", &["sector", "3600 sectors × 2001 sections", "1000000"]),
        case("sections drawn as files", &scan_files, "section --piles piles.csv --scan scan.las --every 0.002 --out s --dxf", &["sections", "50001 sections × 3 files", "10000"]),
        case(
            "comparison sector 1e-9 degrees",
            &scan_files,
            "compare --piles piles.csv --epoch scan.las --epoch scan.las --every 10 --sector 1e-9 --out c",
            &["--sector", "sector", "3600"],
        ),
        case(
            "comparison sectors × stations × epochs",
            &scan_files,
            "compare --piles piles.csv --epoch scan.las --epoch scan.las --every 0.1 --sector 0.5 --out c",
            &["--sector", "720 sectors × 1001 stations × 2 epochs", "1000000"],
        ),
        case(
            "unrolled map cell station 1e-12 m",
            &scan_files,
            "unroll --piles piles.csv --scan scan.las --cell-station 1e-12 --cell-arc 0.25 --png m.png --csv m.csv",
            &["cell station", "columns", "10000000"],
        ),
        case(
            "unrolled map cells",
            &scan_files,
            "unroll --piles piles.csv --scan scan.las --cell-station 0.01 --cell-arc 0.001 --png m.png --csv m.csv",
            &["cells", "cell station 0.01 m × cell arc 0.001 m", "10000000"],
        ),
        case(
            "unrolled map pixels per cell",
            &scan_files,
            "unroll --piles piles.csv --scan scan.las --cell-station 1 --cell-arc 0.25 --pixels 18446744073709551615 --png m.png --csv m.csv",
            &["--pixels", "image size", "50000000"],
        ),
        case(
            "robust pairs × triples",
            &[("pairs.csv", &many_pairs(10_001))],
            "register --pairs pairs.csv --robust",
            &["number of pairs", "10001 pairs × 1000 triples", "10000000"],
        ),
        case(
            "simulated rays over all setups",
            &[("piles.csv", piles)],
            "simulate --piles piles.csv --step-deg 0.1 --setup-every 0.5 --out s.las --pairs p.csv --truth t.json",
            &["setup_every", "200 setups", "1000000000"],
        ),
        case(
            "WKT tolerance 1e-300",
            &[("bend.csv", BEND.as_bytes())],
            "alignment bend.csv --wkt --wkt-tolerance 1e-300",
            &["--wkt-tolerance", "polyline tolerance", "10000000"],
        ),
        with_run("run: sections drawn as files", "[sections]\nevery = 0.002\n".into(), &["tunnel.toml", "[sections]", "50001 sections", "10000"]),
        with_run(
            "run: monitoring sectors × stations × epochs",
            format!("{epoch}[sections]\nevery = 0.25\n[monitoring]\nsector_deg = 0.2\n"),
            &["tunnel.toml", "[monitoring]", "1800 sectors × 401 stations × 2 epochs", "1000000"],
        ),
        with_run("run: unrolled map cells", "[sections]\nevery = 10\n[unroll]\ncell_station = 1e-9\n".into(), &["tunnel.toml", "[unroll]", "cell station", "10000000"]),
        with_run("run: unrolled map pixels", "[sections]\nevery = 10\n[unroll]\npixels = 100000\n".into(), &["tunnel.toml", "[unroll]", "image size"]),
        // Issue 26, class 3: nonsense accepted.
        case(
            "simulated scanner in the rock",
            &[("piles.csv", piles)],
            "simulate --piles piles.csv --step-deg 5 --setup-height 40 --out s.las --pairs p.csv --truth t.json",
            &["setup 1 at station", "outside the design intrados", "setup_height 40"],
        ),
    ]
}

/// Issue 26, class 4: an input that is a directory says so, wherever it is named.
fn directory_cases() -> Vec<Case> {
    let piles: &[u8] = PILES.as_bytes();
    let pairs: &[u8] = PAIRS.as_bytes();
    let dir: (&'static str, &[u8]) = ("d.csv/keep", b"x");
    let toml = |key: &str| -> String {
        [("piles", "piles.csv"), ("scan", "scan.las"), ("pairs", "pairs.csv")].iter().map(|(k, f)| format!("{k} = \"{}\"\n", if *k == key { "d.csv" } else { f })).collect()
    };
    let run_files = |key: &'static str| -> Vec<(&'static str, Vec<u8>)> {
        vec![("piles.csv", piles.to_vec()), ("pairs.csv", pairs.to_vec()), ("scan.las", las_file((1, 2))), ("d.csv/keep", b"x".to_vec()), ("tunnel.toml", toml(key).into_bytes())]
    };
    let mut rows = vec![
        case("piles a directory", &[dir], "model --piles d.csv --out m.ply", &["d.csv", "is a directory"]),
        case("pairs a directory", &[dir], "register --pairs d.csv", &["d.csv", "is a directory"]),
        case("scan a directory", &[("piles.csv", piles), dir], "deviation --piles piles.csv --scan d.csv --out o.las", &["d.csv", "is a directory"]),
        case("profile a directory", &[dir], "profile --profile d.csv --svg p.svg", &["d.csv", "is a directory"]),
    ];
    for key in ["piles", "scan", "pairs"] {
        rows.push(Case {
            name: "project input a directory",
            files: run_files(key),
            args: "run tunnel.toml --out out --quiet".split_whitespace().collect(),
            expect: vec!["tunnel.toml", key, "d.csv", "is a directory"],
            refuse: vec!["does not exist"],
        });
    }
    rows
}

/// Every file under `dir` with its bytes (`None` for what is not a regular file).
fn snapshot(dir: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let key = p.strip_prefix(dir).unwrap().display().to_string();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.is_dir() {
                stack.push(p);
                out.insert(key, None);
            } else {
                out.insert(key, meta.is_file().then(|| std::fs::read(&p).unwrap()));
            }
        }
    }
    out
}

fn run_case(c: &Case) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in &c.files {
        let p = dir.path().join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, bytes).unwrap();
    }
    let before = snapshot(dir.path());
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(&c.args).current_dir(dir.path()).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let mut problems = Vec::new();
    if out.status.code() != Some(1) {
        problems.push(format!("exit {:?} (expected 1)", out.status.code()));
    }
    for s in &c.expect {
        if !err.contains(s) {
            problems.push(format!("message lacks `{s}`"));
        }
    }
    for s in &c.refuse {
        if err.contains(s) {
            problems.push(format!("message blames `{s}`"));
        }
    }
    if err.lines().count() != 1 {
        problems.push("message is not one line".into());
    }
    let after = snapshot(dir.path());
    if after != before {
        let changed: Vec<_> = after.keys().chain(before.keys()).filter(|k| after.get(*k) != before.get(*k)).collect();
        problems.push(format!("files changed: {changed:?}"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{}: {} — stderr: {}", c.name, problems.join("; "), err.trim()))
    }
}

#[test]
fn every_bad_input_exits_1_names_the_input_and_touches_nothing() {
    let failures: Vec<String> = cases().iter().filter_map(|c| run_case(c).err()).collect();
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases().len(), failures.join("\n"));
}

#[test]
fn an_io_error_prints_its_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
        .args(["model", "--piles", "nothere.csv", "--out", "m.ply"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn a_fifo_output_is_refused_and_kept() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.svg");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).args(["profile", "--svg", "out.svg"]).current_dir(dir.path()).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("out.svg") && err.contains("not a regular file"), "{err}");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn a_closed_stdout_is_not_a_failure() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("piles.csv"), PILES).unwrap();
    // The reader is gone before the command writes: every write to stdout fails with EPIPE.
    let mut child = Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
        .args(["profile", "--svg", "p.svg"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_tunnel_of_1e12_m_of_station_is_built_without_allocating_per_metre() {
    use tunnelscan::alignment::{Alignment, Pile};
    use tunnelscan::math::Point3;
    let a = Alignment::new(vec![
        Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
        Pile { station: 1e12, point: Point3::new(1e12, 0.0, 0.0) },
    ])
    .unwrap();
    assert_eq!(a.end(), 1e12);
}

#[test]
fn a_section_grid_of_1e9_m_is_refused_not_allocated() {
    use tunnelscan::section::StationList;
    let list = StationList { at: Vec::new(), every: Some(1e-9), from: None, to: None };
    let e = list.resolve(0.0, 100.0).unwrap_err().to_string();
    assert!(e.contains("every"), "{e}");
}

#[test]
fn a_landxml_spiral_of_absurd_length_or_turning_is_refused_at_once() {
    let sample = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/alignment/landxml_road_cl_sample.xml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // Found by fuzz/run.sh: a 4.3e11 m spiral hung the import (one step per
    // radian of turning); a long spiral with tight radii turns too much.
    for (name, from, to, expect) in [
        ("long.xml", "<Spiral length=\"80.000000000000\" radiusStart=\"INF\"", "<Spiral length=\"429496729580\" radiusStart=\"INF\"", "at most 10000000 m"),
        ("turning.xml", "<Spiral length=\"80.000000000000\" radiusStart=\"INF\" radiusEnd=\"400.000000000000\"", "<Spiral length=\"9000000\" radiusStart=\"INF\" radiusEnd=\"400.000000000000\"", "turning"),
    ] {
        assert!(sample.contains(from), "{name}: the sample changed");
        let path = dir.path().join(name);
        std::fs::write(&path, sample.replacen(from, to, 1)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_tunnelscan")).arg("alignment").arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(name) && err.contains("Spiral") && err.contains(expect), "{name}: {err}");
    }
}
