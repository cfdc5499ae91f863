//! Station partitions (issue 15): every per-point command run over three
//! adjacent `--range`s of a simulated scan gives, merged, exactly the one-run
//! CLI result — the per-point records byte for byte (each part is the
//! subsequence of the one-run output whose stations fall in its range, a
//! flagged point in the first), the section, epoch, gauge and map tables
//! value for value (JSON numbers print their bits). The truth is the one-run
//! output of the same binary and the range rule of `scan::StationRange`
//! applied to the one-run output's own Station values.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use tunnelscan::io::las::LasReader;
use tunnelscan::scan::DeviationSummary;

const BIN: &str = env!("CARGO_BIN_EXE_tunnelscan");
/// The demo's centreline from station 100 to 220 (straight, then the curve).
const START: f64 = 100.0;
const END: f64 = 220.0;
/// The three parts: boundaries at 137.5 and 181.25, a section on each (`--every 6.25`).
const RANGES: [&str; 3] = ["..137.5", "137.5..181.25", "181.25.."];

fn run(args: &[&str]) -> Value {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(out.status.success(), "tunnelscan {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Piles, and two simulated epochs in the BIM frame (the second with 8 mm of
/// wall convergence).
fn inputs(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let piles = dir.join("piles.csv");
    let mut text = String::from("station,x,y,z\n");
    for p in tunnelscan::demo::piles().into_iter().filter(|p| p.station >= START && p.station <= END) {
        text.push_str(&format!("{},{},{},{}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    std::fs::write(&piles, text).unwrap();
    let epoch = |name: &str, seed: &str, deform: &[&str]| {
        let path = dir.join(name);
        let (pairs, truth) = (dir.join(format!("{name}.pairs.csv")), dir.join(format!("{name}.truth.json")));
        let mut args = vec!["simulate", "--piles", s(&piles), "--out", s(&path), "--pairs", s(&pairs), "--truth", s(&truth)];
        args.extend(["--transform", "identity", "--setup-every", "30", "--step-deg", "1", "--max-range", "20", "--seed", seed]);
        args.extend(deform);
        run(&args);
        path
    };
    let e1 = epoch("e1.las", "1", &[]);
    let e2 = epoch("e2.las", "2", &["--deform", "wall:150:200:-0.008"]);
    (piles, e1, e2)
}

/// The point records of a LAS/LAZ file, decompressed, and its record length.
fn records(path: &Path) -> (Vec<u8>, usize) {
    let mut r = LasReader::open(path).unwrap();
    let len = usize::from(r.header().point_format().len());
    let mut all = Vec::new();
    loop {
        let data = r.read_records(1 << 16).unwrap();
        if data.raw_bytes().is_empty() {
            break;
        }
        all.extend_from_slice(data.raw_bytes());
    }
    (all, len)
}

/// The range rule (module doc of `tunnelscan::scan`), written here: part
/// `k` of the boundaries `b` holds stations in `[b[k-1], b[k])`, the last
/// closed at the end; a NaN station (flagged) is part 0's.
fn part_of(station: f64) -> usize {
    if station.is_nan() || station < 137.5 {
        0
    } else if station < 181.25 {
        1
    } else {
        2
    }
}

#[test]
fn deviation_parts_are_the_one_run_records_of_their_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let (piles, scan, _) = inputs(dir.path());
    let one_path = dir.path().join("one.laz");
    // Points farther than 5 m from the centreline (the upper vault) are
    // flagged, all along the tunnel: the first range takes them.
    let one = run(&["deviation", "--piles", s(&piles), "--scan", s(&scan), "--out", s(&one_path), "--max-distance", "5", "--quiet"]);
    assert!(one["flagged"].as_u64().unwrap() > 0, "the scan must hold flagged points: {one}");
    let (one_records, len) = records(&one_path);
    let mut expected: [Vec<u8>; 3] = Default::default();
    for rec in one_records.chunks_exact(len) {
        let station = f64::from_le_bytes(rec[len - 32..len - 24].try_into().unwrap());
        expected[part_of(station)].extend_from_slice(rec);
    }
    let mut parts = Vec::new();
    for (k, range) in RANGES.iter().enumerate() {
        let out = dir.path().join(format!("part{k}.laz"));
        let v = run(&["deviation", "--piles", s(&piles), "--scan", s(&scan), "--out", s(&out), "--max-distance", "5", "--range", range, "--quiet"]);
        let (got, got_len) = records(&out);
        assert_eq!(got_len, len);
        assert!(!got.is_empty(), "part {k} is empty");
        assert!(got == expected[k], "part {range}: {} records, the one run has {} in it", got.len() / len, expected[k].len() / len);
        parts.push(v);
    }
    let total = one["points"].as_u64().unwrap();
    for p in &parts {
        assert_eq!(p["points"].as_u64().unwrap() + p["outside_range"].as_u64().unwrap(), total);
    }
    assert_eq!(parts[1]["flagged"], 0);
    assert_eq!(parts[2]["flagged"], 0);
    // The library's one merge of the parts' summaries is the one run's.
    let summary = |v: &Value| serde_json::from_value::<DeviationSummary>(v.clone()).unwrap();
    let one = summary(&one);
    let merged = DeviationSummary::merge(&parts.iter().map(summary).collect::<Vec<_>>()).unwrap();
    assert_eq!((merged.points, merged.outside_range, merged.flagged, merged.in_band), (one.points, 0, one.flagged, one.in_band));
    assert_eq!((merged.max_outward, merged.max_inward), (one.max_outward, one.max_inward));
    assert_eq!((merged.raw_path, merged.skipped_invalid), (one.raw_path, one.skipped_invalid));
    // Sums of different groupings: equal to rounding only.
    let (mean, one_mean) = (merged.mean.unwrap(), one.mean.unwrap());
    assert!((mean - one_mean).abs() < 1e-12, "{mean} vs {one_mean}");
    let (rms, one_rms) = (merged.rms.unwrap(), one.rms.unwrap());
    assert!((rms - one_rms).abs() < 1e-12 * one_rms, "{rms} vs {one_rms}");
    // Parts of different scans, or overlapping parts, are refused.
    let mut other = summary(&parts[1]);
    other.outside_range += 1;
    let e = DeviationSummary::merge(&[summary(&parts[0]), other]).unwrap_err().to_string();
    assert!(e.contains("deviation summary 1") && e.contains(&format!("{total} points")), "{e}");
    let copies = (total / parts[1]["points"].as_u64().unwrap() + 1) as usize;
    let e = DeviationSummary::merge(&vec![summary(&parts[1]); copies]).unwrap_err();
    assert!(e.to_string().contains("overlap"), "{e}");
}

/// The files a command wrote into `dir`, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap())
        })
        .collect();
    out.sort();
    out
}

/// CSV `text` without its header line.
fn body(text: &[u8]) -> &[u8] {
    let at = text.iter().position(|&b| b == b'\n').unwrap() + 1;
    &text[at..]
}

/// A JSON value with the keys naming output files removed.
fn without_paths(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        for k in ["svg", "csv", "dxf", "png", "sectors_csv", "stations_csv", "gauge_csv", "intrusions_csv"] {
            o.remove(k);
        }
    }
    v
}

#[test]
fn section_parts_concatenate_to_the_one_run_sections_and_files() {
    let dir = tempfile::tempdir().unwrap();
    let (piles, scan, _) = inputs(dir.path());
    let cut = |out: &Path, range: Option<&str>| {
        let mut args = vec!["section", "--piles", s(&piles), "--scan", s(&scan), "--every", "6.25", "--at", "137.5", "--out", s(out), "--quiet"];
        if let Some(r) = range {
            args.extend(["--range", r]);
        }
        run(&args).as_array().unwrap().iter().cloned().map(without_paths).collect::<Vec<_>>()
    };
    let one_dir = dir.path().join("one");
    let one = cut(&one_dir, None);
    let mut merged = Vec::new();
    let mut merged_files = Vec::new();
    for (k, range) in RANGES.iter().enumerate() {
        let part_dir = dir.path().join(format!("part{k}"));
        let part = cut(&part_dir, Some(range));
        assert!(!part.is_empty(), "part {range} has no section");
        merged.extend(part);
        merged_files.extend(files(&part_dir));
    }
    assert_eq!(merged, one);
    assert!(one.iter().any(|v| v["station"] == 137.5), "a section on a boundary");
    merged_files.sort();
    assert_eq!(merged_files, files(&one_dir));
}

#[test]
fn epoch_gauge_and_map_tables_concatenate_to_the_one_run_tables() {
    let dir = tempfile::tempdir().unwrap();
    let (piles, e1, e2) = inputs(dir.path());
    let go = |cmd: &str, out: &Path, range: Option<&str>| -> Value {
        let mut args: Vec<&str> = vec![cmd, "--piles", s(&piles), "--quiet"];
        match cmd {
            "compare" => args.extend(["--epoch", s(&e1), "--epoch", s(&e2), "--every", "6.25", "--out", s(out)]),
            "gauge" => args.extend(["--scan", s(&e2), "--every", "6.25", "--gauge-width", "7.6", "--gauge-height", "5.5", "--out", s(out)]),
            _ => {}
        }
        let (png, csv) = (out.join("map.png"), out.join("cells.csv"));
        if cmd == "unroll" {
            std::fs::create_dir_all(out).unwrap();
            args.extend(["--scan", s(&e2), "--base", s(&e1), "--cell-station", "2.5", "--cell-arc", "0.5", "--png", s(&png), "--csv", s(&csv)]);
        }
        if let Some(r) = range {
            args.extend(["--range", r]);
        }
        without_paths(run(&args))
    };
    let tables = [("compare", &["compare_sectors.csv", "compare_stations.csv"][..], "stations"), ("gauge", &["gauge.csv", "intrusions.csv"][..], "stations"), ("unroll", &["cells.csv"][..], "")];
    for (cmd, csvs, rows) in tables {
        let one_dir = dir.path().join(format!("{cmd}_one"));
        let one = go(cmd, &one_dir, None);
        let mut merged_rows = Vec::new();
        let mut merged_csv: Vec<Vec<u8>> = csvs.iter().map(|_| Vec::new()).collect();
        for (k, range) in RANGES.iter().enumerate() {
            let part_dir = dir.path().join(format!("{cmd}_part{k}"));
            let part = go(cmd, &part_dir, Some(range));
            if !rows.is_empty() {
                merged_rows.extend(part[rows].as_array().unwrap().iter().cloned());
            }
            for (m, name) in merged_csv.iter_mut().zip(csvs) {
                m.extend_from_slice(body(&std::fs::read(part_dir.join(name)).unwrap()));
            }
        }
        if !rows.is_empty() {
            assert_eq!(&merged_rows, one[rows].as_array().unwrap(), "{cmd}");
        }
        for (m, name) in merged_csv.iter().zip(csvs) {
            let whole = std::fs::read(one_dir.join(name)).unwrap();
            assert!(!body(&whole).is_empty(), "{cmd} {name} is empty");
            assert!(m.as_slice() == body(&whole), "{cmd} {name}: the parts' rows differ from the one run's");
        }
    }
}

#[test]
fn a_bad_range_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let piles = dir.path().join("piles.csv");
    std::fs::write(&piles, "station,x,y,z\n0,0,0,0\n50,50,0,0\n100,100,0,0\n").unwrap();
    let scan = dir.path().join("none.las");
    for (range, says) in [("50", "FROM..TO"), ("60..40", "from < to"), ("a..40", "`a` is not a station"), ("nan..", "finite")] {
        let out = Command::new(BIN)
            .args(["deviation", "--piles", s(&piles), "--scan", s(&scan), "--out", s(&dir.path().join("o.las")), "--range", range])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{range}: {err}");
        assert!(err.contains("--range") && err.contains(says), "{range}: {err}");
    }
}
