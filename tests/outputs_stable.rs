//! Outputs do not depend on how the work is scheduled (issue 25: outputs
//! byte-identical before and after each speed change). `tunnelscan demo`
//! writes the workflow's results in-process on every core; `tunnelscan run`
//! on the project the demo generated, on one thread
//! (`RAYON_NUM_THREADS=1`), must write the same files byte for byte. The
//! scan spans more than one of the pass's 65 536-point chunks, so blocks may
//! finish out of order on two threads and finish in order on one.
//!
//! Compared as bytes: the deviation LAS, the model PLY, every CSV, SVG and
//! PNG. Three kinds of file carry what legitimately differs, and only that is
//! masked: the DXF header's creation and update dates (`$TDCREATE`,
//! `$TDUCREATE`, `$TDUPDATE`, `$TDUUPDATE`, `$TDINDWG`, Julian days of the
//! wall clock) and its `$FINGERPRINTGUID` / `$VERSIONGUID` (random per
//! drawing); `summary.json` and `report.html` name the input and output
//! directories, each replaced by one token in both, and `summary.json`'s
//! `scan_reads.process_bytes_read` is what the whole process read (the demo
//! also wrote and read its inputs), set to null in both.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tunnelscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
}

/// Every file under `dir`, as paths relative to it, `input/` left out.
fn files(dir: &Path) -> BTreeSet<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeSet<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p != root.join("input") {
                    walk(root, &p, out);
                }
            } else {
                out.insert(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

/// The DXF header variables whose values are the wall clock or random.
const DXF_VOLATILE: [&str; 7] =
    ["$TDCREATE", "$TDUCREATE", "$TDUPDATE", "$TDUUPDATE", "$TDINDWG", "$FINGERPRINTGUID", "$VERSIONGUID"];

/// A DXF with the value of each volatile header variable (the line after the
/// variable's name and its group code) replaced by `*`.
fn dxf_masked(text: &str) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    for i in 0..lines.len() {
        if DXF_VOLATILE.contains(&lines[i].trim()) && i + 2 < lines.len() {
            lines[i + 2] = "*";
        }
    }
    lines.join("\n")
}

/// The file's content as compared: bytes, or masked text (see the module doc);
/// `input` is the project's directory, `dir` the output directory.
fn comparable(input: &Path, dir: &Path, rel: &Path) -> Vec<u8> {
    let bytes = std::fs::read(dir.join(rel)).unwrap();
    match rel.extension().and_then(|e| e.to_str()) {
        Some("dxf") => dxf_masked(&String::from_utf8(bytes).unwrap()).into_bytes(),
        Some(kind @ ("json" | "html")) => {
            let text = String::from_utf8(bytes).unwrap();
            let text = text.replace(input.to_str().unwrap(), "<IN>").replace(dir.to_str().unwrap(), "<OUT>");
            if kind == "html" {
                return text.into_bytes();
            }
            let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
            if let Some(read) = v.pointer_mut("/scan_reads/process_bytes_read") {
                *read = serde_json::Value::Null;
            }
            serde_json::to_vec(&v).unwrap()
        }
        _ => bytes,
    }
}

#[test]
fn run_on_one_thread_writes_the_demos_files_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let demo = tmp.path().join("demo");
    let gen = tunnelscan()
        .args(["demo", "--out", demo.to_str().unwrap(), "--step-deg", "6", "--quiet"])
        .output()
        .unwrap();
    assert!(gen.status.success(), "demo failed: {}", String::from_utf8_lossy(&gen.stderr));
    let again = tmp.path().join("again");
    let run = tunnelscan()
        .env("RAYON_NUM_THREADS", "1")
        .args(["run", demo.join("input/tunnel.toml").to_str().unwrap(), "--out", again.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert!(run.status.success(), "run failed: {}", String::from_utf8_lossy(&run.stderr));

    let (a, b) = (files(&demo), files(&again));
    assert_eq!(a, b, "the demo and run wrote different sets of files");
    let points: u64 = serde_json::from_slice::<serde_json::Value>(&run.stdout).unwrap()["points"].as_u64().unwrap();
    assert!(points > 65_536, "{points} points: one chunk, the schedule is not exercised");
    for kind in ["las", "ply", "csv", "svg", "png", "dxf", "json", "html"] {
        assert!(a.iter().any(|p| p.extension().is_some_and(|e| e == kind)), "no .{kind} output to compare");
    }
    let input = demo.join("input");
    let differ: Vec<_> =
        a.iter().filter(|rel| comparable(&input, &demo, rel) != comparable(&input, &again, rel)).collect();
    assert!(differ.is_empty(), "files that differ between the demo and run on one thread: {differ:?}");
}

#[test]
fn the_dxf_mask_touches_only_the_volatile_values() {
    let a = "  9\n$ACADVER\n  1\nAC1015\n  9\n$TDCREATE\n 40\n2461397.4285\n  9\n$FINGERPRINTGUID\n  2\nabc\n  0\nENDSEC";
    assert_eq!(dxf_masked(a), "  9\n$ACADVER\n  1\nAC1015\n  9\n$TDCREATE\n 40\n*\n  9\n$FINGERPRINTGUID\n  2\n*\n  0\nENDSEC");
}
