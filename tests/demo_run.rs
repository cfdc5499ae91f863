//! The main job end to end: `tunnelscan demo` generates the paper's case
//! (simulated scan in a foreign frame, known crown settlement, nine noisy
//! control pairs) and runs the workflow on it. Checked against the simulation's
//! ground truth, not against earlier output: the registration's displacement
//! error over the whole lining, the recovered deformation at every section,
//! and the report as a browser renders it. `run` on a broken project names
//! the problem and writes nothing.

mod support;

use serde_json::Value;
use std::process::Command;

fn tunnelscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// A coarser scan than the default (1.5° steps) keeps the test quick; the
/// checks are the issue's: registration error < 3 mm along the tunnel with
/// 1 mm picking noise, and the deformation found at the right stations with
/// the right sign and amplitude (±2 mm), and ICP bringing the error under
/// 1 mm.
#[test]
fn demo_recovers_the_transform_and_the_crown_settlement() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let run = tunnelscan()
        .args(["demo", "--out", out.to_str().unwrap(), "--step-deg", "1.5", "--quiet"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stderr).contains("report.html"));
    let summary: Value = serde_json::from_slice(&run.stdout).unwrap();
    let on_disk: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, on_disk);
    for file in ["report.html", "model.ply", "deviation.las", "sections.csv"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    assert!(!out.join("registered.las").exists(), "registered.las is written only with --registered");

    // One read of the scan: what the process read in all (the kernel's count,
    // /proc/self/io rchar) is at most 1.2 × the scan plus the ICP sample's
    // records and the other (small) input files.
    let reads = &summary["scan_reads"];
    let scan_bytes = reads["scan_bytes"].as_u64().unwrap();
    let scan = out.join("input").join("scan.las");
    assert_eq!(std::fs::metadata(&scan).unwrap().len(), scan_bytes);
    let record_len = u64::from(las::Reader::from_path(&scan).unwrap().header().point_format().len());
    let others: u64 = std::fs::read_dir(out.join("input"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| *p != scan)
        .map(|p| std::fs::metadata(p).unwrap().len())
        .sum();
    let bound = 1.2 * scan_bytes as f64 + (100_000 * record_len + others) as f64;
    let process = reads["process_bytes_read"].as_u64().expect("Linux /proc/self/io") as f64;
    assert!(process <= bound, "read {process} bytes; a scan of {scan_bytes} bytes allows {bound}");
    let pass = reads["pass_bytes_read"].as_u64().unwrap() as f64;
    assert!(pass <= 1.01 * scan_bytes as f64 && pass >= scan_bytes as f64 * 0.99, "the pass read {pass} bytes of {scan_bytes}");

    let err = &summary["registration"]["error_against_truth"];
    let (max, rms, predicted) = (f(&err["pairs_max"]), f(&err["pairs_rms"]), f(&err["pairs_predicted_rms"]));
    assert!(max < 0.003, "pair registration error up to {max} m along the tunnel");
    // The pairs' error is the one the pick noise and their geometry predict.
    assert!(rms < 2.5 * predicted && rms > predicted / 5.0, "rms {rms} vs predicted {predicted}");
    // The demo refines by ICP against the design surface: under 1 mm everywhere.
    assert!(summary["registration"]["icp"]["iterations"].as_u64().is_some());
    assert!(f(&err["max"]) < 0.001, "ICP leaves up to {} m", f(&err["max"]));
    assert!(summary["registration"]["rejected"].as_array().unwrap().is_empty());

    let rows = summary["deformation"].as_array().unwrap();
    assert!(rows.len() >= 20);
    let mut settled = 0;
    for r in rows {
        let (s, truth, got) = (f(&r["station"]), f(&r["true"]), f(&r["recovered"]));
        if !got.is_finite() {
            continue;
        }
        assert!((got - truth).abs() < 0.002, "station {s}: recovered {got} m, true {truth} m");
        if truth < -0.01 {
            settled += 1;
            assert!((240.0..=280.0).contains(&s));
        }
    }
    assert!(settled >= 2, "the settlement was cut at {settled} sections");
    // Sections beyond the 10 mm tolerance are exactly the settled ones.
    for s in summary["sections"].as_array().unwrap() {
        let st = f(&s["station"]);
        if s["out_of_tolerance"].as_bool().unwrap() {
            assert!((240.0..=280.0).contains(&st), "station {st} flagged");
        }
    }
}

/// The demo's report renders in headless Chromium with its sections and
/// tables (skips when Chromium is not installed).
#[test]
fn demo_report_renders_in_chromium() {
    let Some(chromium) = support::chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let run = tunnelscan().args(["demo", "--out", out.to_str().unwrap(), "--step-deg", "3", "--quiet"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary: Value = serde_json::from_slice(&run.stdout).unwrap();
    let report = out.join("report.html");
    let url = format!("file://{}", report.display());
    let browser = |extra: &[&str]| {
        let profile = tempfile::tempdir().unwrap();
        let mut c = Command::new(chromium);
        c.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(&url);
        let o = c.output().unwrap();
        assert!(o.status.success(), "chromium: {}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let dom = String::from_utf8(browser(&["--dump-dom"]).stdout).unwrap();
    let sections = summary["sections"].as_array().unwrap();
    assert!(dom.matches("<svg").count() >= sections.len() + 2, "section drawings and the plan/long section");
    for s in sections {
        assert!(dom.contains(&format!("{:.3}", f(&s["station"]))), "station {} not in the page", s["station"]);
    }
    assert!(dom.contains("<table") && dom.contains("sigma") || dom.contains("σ"));
    let shot = dir.path().join("report.png");
    browser(&[&format!("--screenshot={}", shot.display()), "--window-size=1280,2000"]);
    let png = std::fs::read(&shot).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // A blank 1280×2000 page compresses to a few kilobytes.
    assert!(png.len() > 50_000, "screenshot only {} bytes", png.len());
}

/// `run` with a broken project file names the bad key or file and writes
/// nothing.
#[test]
fn run_with_a_broken_project_names_the_problem_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("input");
    let gen = tunnelscan().args(["demo", "--out", dir.path().join("d").to_str().unwrap(), "--step-deg", "6", "--quiet"]).output().unwrap();
    assert!(gen.status.success(), "{}", String::from_utf8_lossy(&gen.stderr));
    std::fs::rename(dir.path().join("d/input"), &input).unwrap();
    let good = std::fs::read_to_string(input.join("tunnel.toml")).unwrap();
    let cases = [
        (good.replace("unit_length = 5.0", "unit_length = 5.0\nunit_lenght = 4.0"), "unit_lenght"),
        (good.replace("scan = \"scan.las\"", "scan = \"missing.las\""), "missing.las"),
        (good.replace("pairs = \"pairs.csv\"", "pairs = \"piles.csv\""), "piles.csv"),
        (good.replace("unit_length = 5.0", "unit_length = -5.0"), "unit_length"),
        (good.replace("[sections]", "[sections]\nbogus = 1"), "bogus"),
    ];
    for (i, (text, word)) in cases.iter().enumerate() {
        let project = input.join(format!("broken{i}.toml"));
        std::fs::write(&project, text).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let r = tunnelscan().args(["run", project.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "case {i}: {stderr}");
        assert!(stderr.contains(word), "case {i}: `{word}` not in: {stderr}");
        assert!(!out.exists(), "case {i}: {} was created", out.display());
        assert!(r.stdout.is_empty());
    }
}
