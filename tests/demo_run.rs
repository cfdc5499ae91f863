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

/// The value of attribute `name` in the tag text `tag`.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    tag[i..].split('"').next()
}

/// The section sheets of a page as the browser serialised them, in page
/// order: each sheet's root tag and its whisker tags.
fn sheets(dom: &str) -> Vec<(&str, Vec<&str>)> {
    dom.split("<svg").filter(|s| s.contains("class=\"section-sheet\"")).map(|s| {
        let root = &s[..s.find('>').unwrap_or(s.len())];
        let whiskers = s.split("<line").filter(|t| t.contains("class=\"whisker\"")).map(|t| &t[..t.find('>').unwrap_or(t.len())]).collect();
        (root, whiskers)
    }).collect()
}

/// The median of the whiskers within 0.5 m of contour of the crown
/// (`h + πa/2` along the intrados of the paper's arch), millimetres, and the
/// colour of the one nearest the crown.
fn crown_whiskers(whiskers: &[&str]) -> (f64, String) {
    let crown = 1.56 + std::f64::consts::FRAC_PI_2 * 4.0;
    let mut near: Vec<(f64, f64, String)> = whiskers
        .iter()
        .filter_map(|w| {
            let arc: f64 = attr(w, "data-arc")?.parse().ok()?;
            let d: f64 = attr(w, "data-deviation-mm")?.parse().ok()?;
            ((arc - crown).abs() < 0.5).then(|| ((arc - crown).abs(), d, attr(w, "stroke").unwrap_or("").to_string()))
        })
        .collect();
    assert!(near.len() >= 5, "only {} whiskers at the crown", near.len());
    let mut d: Vec<f64> = near.iter().map(|x| x.1).collect();
    d.sort_by(f64::total_cmp);
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    (d[d.len() / 2], near[0].2.clone())
}

/// The demo's report, at the demo's own scan density, renders in headless
/// Chromium (skips when Chromium is not installed), and the page as the
/// browser holds it shows what a monitoring engineer reads at a glance:
/// every section covered (≥ 90 % of the design contour, in the sheet and in
/// the summary), the 15 mm crown settlement at 260 m in the whiskers and
/// their colour against the unsettled 230 m and 290 m (truth: 0 there), the
/// overview with the cover dimensioned wherever the terrain was cut (within
/// 0.5 m of the vertical cover the summary reports: the drawing measures
/// along `v` in the section plane), and the tables.
#[test]
fn demo_report_renders_in_chromium() {
    let Some(chromium) = support::chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let run = tunnelscan().args(["demo", "--out", out.to_str().unwrap(), "--quiet"]).output().unwrap();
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

    let sheets = sheets(&dom);
    assert_eq!(sheets.len(), sections.len(), "one section sheet per section");
    let mut crown = std::collections::BTreeMap::new();
    let mut dimensioned = 0;
    for ((root, whiskers), s) in sheets.iter().zip(sections) {
        let station = f(&s["station"]);
        let coverage: f64 = attr(root, "data-coverage").unwrap().parse().unwrap();
        assert!(coverage >= 0.9, "station {station}: coverage {coverage} in the sheet");
        assert!(f(&s["coverage"]) >= 0.9, "station {station}: coverage {} in the summary", s["coverage"]);
        assert!((coverage - f(&s["coverage"])).abs() < 1e-3, "station {station}: sheet and summary disagree");
        assert_eq!(attr(root, "data-tolerance-mm"), Some("10"));
        crown.insert(station as i64, crown_whiskers(whiskers));
    }
    for part in dom.split("<line").filter(|t| t.contains("class=\"cover-dimension\"")) {
        let drawn: f64 = attr(part, "data-cover-m").unwrap().parse().unwrap();
        let nearest = sections.iter().map(|s| (f(&s["cover"]) - drawn).abs()).fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.5, "cover dimension {drawn} m matches no section's cover");
        dimensioned += 1;
    }
    let cut = sections.iter().filter(|s| s["terrain_polylines"].as_u64().unwrap_or(0) > 0).count();
    assert!(cut > 0 && dimensioned == cut, "{dimensioned} cover dimensions for {cut} sections with terrain");
    let (settled, settled_colour) = &crown[&260];
    assert!((settled + 15.0).abs() < 3.0, "crown whiskers at 260 m: {settled} mm, truth −15 mm");
    for neighbour in [230, 290] {
        let (d, colour) = &crown[&neighbour];
        assert!(d.abs() < 3.0, "crown whiskers at {neighbour} m: {d} mm, truth 0");
        assert!(d - settled > 10.0, "260 m vs {neighbour} m: {settled} vs {d} mm");
        assert_ne!(colour, settled_colour, "the settled crown has the colour of {neighbour} m");
    }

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
