//! Byte-mutation fuzzing of every parser and two C ABI entry points (issue 14).
//!
//! Not coverage-guided: `cargo fuzz` needs cargo-fuzz and libFuzzer, which
//! this machine cannot build in time, so each target mutates a small seed
//! corpus of valid inputs (bit flips, byte swaps, deletions, duplicated runs,
//! and splices of hostile tokens: huge and negative numbers, NaN, commas,
//! NUL) with a seeded generator, and feeds every case to the parser. A crash
//! is a panic (caught and reported with its input), an abort or a hang (the
//! run dies; `fuzz/run.sh` reports it). Each target runs for
//! `TUNNELSCAN_FUZZ_SECONDS` (default 60) and is `#[ignore]`d: run them with
//! `fuzz/run.sh`. Inputs that crashed are kept in `tests/hostile_cli.rs` and the
//! modules' unit tests as regressions.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::{Duration, Instant};

/// SplitMix64 (Steele, Lea & Flood 2014): a small, seeded, reproducible stream.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&[u8]] = &[
    b"1e308", b"-1e308", b"NaN", b"inf", b"-1", b"0", b"4294967295", b"18446744073709551615", b"1e-12", b",", b",,", b"\n",
    b"\r\n", b"#", b"\0", b"\"", b"=", b"[", b"]", b"1,5", b"\xef\xbb\xbf", b"\xff\xff\xff\xff", b"\x00\x00\x00\x80",
];

fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(8) {
        let at = rng.below(b.len() + 1);
        match rng.below(6) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] ^= 1 << rng.below(8);
            }
            1 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] = rng.next() as u8;
            }
            2 => {
                let end = (at + rng.below(16)).min(b.len());
                b.drain(at..end);
            }
            3 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                b.splice(at..at, t.iter().copied());
            }
            4 => {
                let end = (at + rng.below(64)).min(b.len());
                let run = b[at..end].to_vec();
                b.splice(at..at, run);
            }
            _ => {
                // Overwrite 4 or 8 bytes with an extreme little-endian value (binary headers).
                let v: [u8; 8] = [u64::MAX, 0, 1 << 63, f64::NAN.to_bits(), 1e300f64.to_bits()][rng.below(5)].to_le_bytes();
                let n = if rng.below(2) == 0 { 4 } else { 8 };
                for (k, byte) in v.iter().take(n).enumerate() {
                    if let Some(slot) = b.get_mut(at + k) {
                        *slot = *byte;
                    }
                }
            }
        }
    }
    b
}

/// Runs `target` on mutations of `seeds` for the configured time; panics
/// with the first crashing input (escaped) if any case panics.
fn fuzz(name: &str, seeds: &[Vec<u8>], target: impl Fn(&[u8])) {
    let seconds: u64 = std::env::var("TUNNELSCAN_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(60);
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let mut rng = Rng(0x7475_6e6e_656c ^ name.len() as u64);
    let mut cases = 0u64;
    if std::env::var_os("TUNNELSCAN_FUZZ_VERBOSE").is_none() {
        std::panic::set_hook(Box::new(|_| {}));
    }
    while Instant::now() < deadline {
        let seed = &seeds[rng.below(seeds.len())];
        let input = mutate(&mut rng, seed);
        if catch_unwind(AssertUnwindSafe(|| target(&input))).is_err() {
            let _ = std::panic::take_hook();
            panic!("{name}: crash after {cases} cases on input {:?}", String::from_utf8_lossy(&input));
        }
        cases += 1;
    }
    let _ = std::panic::take_hook();
    println!("fuzz target {name}: {cases} cases in {seconds} s, 0 crashes");
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_piles_csv() {
    let seeds = [b"station,x,y,z\n0,0,0,0\n50,50,1,0\n100,100,0,0\n".to_vec(), b"id,Z,x,y,station\na,1,2,3,0\n# c\nb,4,5,6,10\n".to_vec()];
    fuzz("piles_csv", &seeds, |b| {
        if let Ok(piles) = tunnelscan::io::piles::parse_piles(&text(b), Path::new("<fuzz>")) {
            if tunnelscan::io::piles::check_spacing(&piles, Path::new("<fuzz>")).is_ok() {
                if let Ok(a) = tunnelscan::alignment::Alignment::new(piles) {
                    let _ = a.frame(0.5 * (a.start() + a.end()), tunnelscan::alignment::Plane::Normal);
                }
            }
        }
    });
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_pairs_csv() {
    let seeds = [
        b"id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z,weight\nA,0,0,0,1,2,3,1\nB,10,0,0,11,2,3,2\nC,0,10,0,1,12,3,\nD,0,0,10,1,2,13,1\n".to_vec(),
    ];
    fuzz("pairs_csv", &seeds, |b| {
        if let Ok(pairs) = tunnelscan::io::pairs::parse_pairs(&text(b), Path::new("<fuzz>")) {
            let _ = tunnelscan::io::pairs::check_units(&pairs, Path::new("<fuzz>"));
            let _ = tunnelscan::registration::register(&pairs, &Default::default());
        }
    });
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_profile_toml_and_polyline() {
    let dir = tempfile::tempdir().unwrap();
    let seeds = [
        b"kind = \"straight-wall-arch\"\nwall_height = 1.56\narch_radius = 4.2\nroad_width = 7.0\nlining_thickness = 0.2\n[[at]]\nstation = 100\narch_radius = 4.5\n".to_vec(),
        b"kind = \"polyline\"\nfile = \"v.txt\"\norigin = [0, 0]\nlining_thickness = 0.3\norder = \"auto\"\n".to_vec(),
        b"VERTS\n-3 0\n3 0\n3 3\n0 5\n-3 3\n".to_vec(),
    ];
    let toml = dir.path().join("p.toml");
    let vertices = dir.path().join("v.txt");
    std::fs::write(&vertices, "-3 0\n3 0\n3 3\n0 5\n-3 3\n").unwrap();
    fuzz("profile_toml_polyline", &seeds, |b| {
        if let Some(v) = b.strip_prefix(b"VERTS\n") {
            std::fs::write(&vertices, v).unwrap();
            std::fs::write(&toml, "kind = \"polyline\"\nfile = \"v.txt\"\n").unwrap();
        } else {
            std::fs::write(&toml, b).unwrap();
        }
        if let Ok(table) = tunnelscan::io::profile::read_profile(&toml) {
            let p = table.at(0.0);
            let _ = (p.lining_area(), p.rings(table.arc_segments(1e-3)));
        }
    });
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_ply_and_obj() {
    let mut binary = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    for c in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        binary.extend_from_slice(&c.to_le_bytes());
    }
    binary.push(3);
    for k in [0i32, 1, 2] {
        binary.extend_from_slice(&k.to_le_bytes());
    }
    let seeds = [
        binary,
        b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n".to_vec(),
        b"OBJ\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 -1//1\n".to_vec(),
    ];
    fuzz("ply_obj", &seeds, |b| {
        let mesh = match b.strip_prefix(b"OBJ\n") {
            Some(obj) => tunnelscan::io::mesh::parse_obj(&text(obj), Path::new("<fuzz>")),
            None => tunnelscan::io::mesh::parse_ply(b, Path::new("<fuzz>")),
        };
        if let Ok(m) = mesh {
            let _ = (m.is_watertight(), m.volume());
        }
    });
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_las_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.las");
    let mut seeds = Vec::new();
    for (version, format) in [((1, 2), 1u8), ((1, 4), 6u8)] {
        let mut b = las::Builder::from(version);
        b.point_format = las::point::Format::new(format).unwrap();
        let mut w = las::Writer::from_path(&path, b.into_header().unwrap()).unwrap();
        for x in [0.0, 1.0, 2.0] {
            w.write_point(las::Point { x, y: 1.0, z: 2.0, gps_time: Some(1.0), ..Default::default() }).unwrap();
        }
        w.close().unwrap();
        seeds.push(std::fs::read(&path).unwrap());
    }
    let file = dir.path().join("f.las");
    fuzz("las_header", &seeds, |b| read_scan(&file, b));
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_landxml_and_ifc() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/alignment");
    let seeds: Vec<Vec<u8>> = ["landxml_road_cl_sample.xml", "pass-alb012-correct_radius_parabolic_curve_type.ifc", "pass-alb022-helmert_curve.ifc"]
        .iter()
        .map(|n| std::fs::read(data.join(n)).unwrap())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("design.txt");
    fuzz("landxml_and_ifc", &seeds, |b| {
        std::fs::write(&file, b).unwrap();
        if let Ok(imported) = tunnelscan::io::alignment::read_alignment(&file, None, Some(0.0)) {
            let a = imported.alignment;
            let _ = a.frame(0.5 * (a.start() + a.end()), tunnelscan::alignment::Plane::Normal);
        }
    });
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_gauge_csv() {
    let seeds = [b"u,v\n-3.2,0\n3.2,0\n3.2,3.7\n2,4.9\n-2,4.9\n-3.2,3.7\n".to_vec(), b"# gauge\nu,v\n0,0\n1,0\n0.5,1\n".to_vec()];
    fuzz("gauge_csv", &seeds, |b| {
        let _ = tunnelscan::io::gauge::parse_gauge(&text(b), Path::new("<fuzz>"));
    });
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_c_abi() {
    use tunnelscan::ffi::*;
    let seeds = [
        b"CSV\nid,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,1,2,3\nB,10,0,0,11,2,3\nC,0,10,0,1,12,3\nD,0,0,10,1,2,13\n".to_vec(),
        {
            let mut b = b"ARR\n".to_vec();
            for v in [0.0f64, 50.0, 100.0, 0., 0., 0., 50., 1., 0., 100., 0., 0.] {
                b.extend_from_slice(&v.to_le_bytes());
            }
            b
        },
    ];
    fuzz("c_abi", &seeds, |b| {
        if let Some(csv) = b.strip_prefix(b"CSV\n") {
            let mut text: Vec<u8> = csv.iter().copied().filter(|&c| c != 0).collect();
            text.push(0);
            let mut out = std::ptr::null_mut();
            let status = unsafe { tunnelscan_register_csv_text(text.as_ptr().cast(), 0, &mut out) };
            assert!(status != tunnelscan_status::TUNNELSCAN_STATUS_PANIC, "tunnelscan_register_csv_text panicked");
            unsafe { tunnelscan_registration_free(out) };
        } else if let Some(raw) = b.strip_prefix(b"ARR\n") {
            let values: Vec<f64> = raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
            let count = values.len() / 4;
            let (stations, xyz) = values.split_at(count);
            let mut out = std::ptr::null_mut();
            let status = unsafe { tunnelscan_alignment_from_arrays(stations.as_ptr(), xyz.as_ptr(), count, &mut out) };
            assert!(status != tunnelscan_status::TUNNELSCAN_STATUS_PANIC, "tunnelscan_alignment_from_arrays panicked");
            unsafe { tunnelscan_alignment_free(out) };
        }
    });
}

/// Reads a scan of bytes `b` through [`tunnelscan::scan::Source`] (the
/// format recognised by content), a few chunks deep.
fn read_scan(file: &Path, b: &[u8]) {
    std::fs::write(file, b).unwrap();
    if let Ok(mut source) = tunnelscan::scan::Source::open(file) {
        let decoder = source.decoder();
        let (mut buf, mut points) = (Vec::new(), Vec::new());
        for _ in 0..4 {
            match source.read_chunk(1024, &mut buf) {
                Ok(0) | Err(_) => break,
                Ok(_) => decoder.decode_all(&buf, &mut points),
            }
        }
    }
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_point_text() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.xyz");
    let seeds = [
        b"1 2 3\n4 5 6\n".to_vec(),
        b"X,Y,Z,intensity,r,g,b,t\n1,2,3,40,1,2,3,0.5\n4,5,6,50,4,5,6,0.25\n".to_vec(),
        b"2\n1 2 3 -100 10 20 30\n4 5 6 100 40 50 60\n".to_vec(),
        b"# c\n1;2;3;9\n4;5;6;8\n".to_vec(),
    ];
    fuzz("point_text", &seeds, |b| read_scan(&file, b));
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_point_ply() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.ply");
    let mut binary = b"ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int idx\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty float intensity\nend_header\n".to_vec();
    binary.push(2);
    binary.extend([0i32, 1].iter().flat_map(|k| k.to_be_bytes()));
    for k in 0..2 {
        binary.extend([1.0f64, 2.0, k as f64].iter().flat_map(|v| v.to_be_bytes()));
        binary.extend([10u8, 20, 30]);
        binary.extend(7.5f32.to_be_bytes());
    }
    let seeds = [binary, b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty list uchar int l\nend_header\n1 2 3 2 5 6\n4 5 6 0\n".to_vec()];
    fuzz("point_ply", &seeds, |b| read_scan(&file, b));
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_point_pcd() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.pcd");
    let head = |data: &str| format!("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb intensity\nSIZE 4 4 4 4 2\nTYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA {data}\n").into_bytes();
    let record: Vec<u8> = [1.0f32, 2.0, 3.0].iter().flat_map(|v| v.to_le_bytes()).chain(0x00ff_0080u32.to_le_bytes()).chain(9u16.to_le_bytes()).collect();
    let binary = [head("binary"), record.clone(), record.clone()].concat();
    // Field by field, as LZF literal runs.
    let soa: Vec<u8> = [(0, 4), (4, 4), (8, 4), (12, 4), (16, 2)].iter().flat_map(|&(o, n)| [&record[o..o + n], &record[o..o + n]].concat()).collect();
    let lzf: Vec<u8> = soa.chunks(32).flat_map(|c| std::iter::once((c.len() - 1) as u8).chain(c.iter().copied())).collect();
    let compressed = [head("binary_compressed"), (lzf.len() as u32).to_le_bytes().to_vec(), (soa.len() as u32).to_le_bytes().to_vec(), lzf].concat();
    let ascii = [head("ascii"), b"1 2 3 16711808 9\n4 5 6 0 1\n".to_vec()].concat();
    fuzz("point_pcd", &[binary, compressed, ascii], |b| read_scan(&file, b));
}

#[test]
#[ignore = "fuzzing: run with fuzz/run.sh"]
fn fuzz_point_e57() {
    let dir = tempfile::tempdir().unwrap();
    let seed = dir.path().join("seed.e57");
    {
        let mut w = e57::E57Writer::from_file(&seed, "{b8a2c7b0-0000-4000-8000-000000000001}").unwrap();
        let prototype = vec![
            e57::Record { name: e57::RecordName::CartesianX, data_type: e57::RecordDataType::F64 },
            e57::Record { name: e57::RecordName::CartesianY, data_type: e57::RecordDataType::F64 },
            e57::Record { name: e57::RecordName::CartesianZ, data_type: e57::RecordDataType::F64 },
            e57::Record { name: e57::RecordName::Intensity, data_type: e57::RecordDataType::F32 },
        ];
        let mut pc = w.add_pointcloud("{b8a2c7b0-0000-4000-8000-000000000002}", prototype).unwrap();
        for k in 0..50 {
            let v = k as f64 * 0.1;
            pc.add_point(vec![e57::RecordValue::Double(v), e57::RecordValue::Double(1.0), e57::RecordValue::Double(2.0), e57::RecordValue::Single(v as f32)]).unwrap();
        }
        pc.finalize().unwrap();
        w.finalize().unwrap();
    }
    let seeds = [std::fs::read(&seed).unwrap()];
    let file = dir.path().join("s.e57");
    fuzz("point_e57", &seeds, |b| read_scan(&file, b));
}
