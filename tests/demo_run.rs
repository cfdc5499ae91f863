//! The main job end to end: `tunnelscan demo` generates the paper's case
//! (simulated scan in a foreign frame, known crown settlement, nine noisy
//! control pairs; a second epoch from other setups in another frame with a
//! planted wall convergence and crown settlement) and runs the workflow on
//! it. Checked against the simulation's ground truth, not against earlier
//! output: the registration's displacement error over the whole lining, the
//! recovered deformation at every section, the epoch changes against the
//! planted movement in closed form, and the report as a browser renders it.
//! `run` on a broken project names the problem and writes nothing.

mod support;

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn tunnelscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// The simulator's taper window (`simulate::deformation`): 0 outside
/// `from..to`, 1 beyond `taper` from both ends, a raised cosine between.
fn window(s: f64, from: f64, to: f64, taper: f64) -> f64 {
    if s < from || s > to {
        return 0.0;
    }
    let x = (s - from).min(to - s);
    if x >= taper { 1.0 } else { 0.5 * (1.0 - (std::f64::consts::PI * x / taper).cos()) }
}

/// The demo's planted movement between the epochs (`tunnelscan demo --help`):
/// 8 mm per wall over 200–260 m (15 m tapers) and 12 mm at the crown over
/// 380–420 m (10 m tapers), inward. Returns (wall displacement, springline
/// chord change, crown change) at station `s`, metres.
fn planted(s: f64) -> (f64, f64, f64) {
    let wall = -0.008 * window(s, 200.0, 260.0, 15.0);
    (wall, 2.0 * wall, -0.012 * window(s, 380.0, 420.0, 10.0))
}

/// The epoch comparison in `summary.json` against [`planted`]: per station
/// the springline chord change within 1 mm, the crown change within 1 mm
/// where it moved and 1.5 mm elsewhere, the wall
/// sectors next to the springlines (±90°…±100°, all wall: `n_u² = 1`)
/// within 1 mm of the wall displacement, and no sector beyond 1.5 mm where
/// nothing moved. Returns the stations with a full-amplitude movement seen.
fn check_epochs(summary: &Value) -> usize {
    let cmp = &summary["monitoring"]["epochs"]["comparison"];
    assert_eq!(cmp["labels"], serde_json::json!(["epoch 1", "epoch 2"]));
    let mut moved = 0;
    for st in cmp["stations"].as_array().unwrap() {
        let s = f(&st["station"]);
        let (wall, chord, crown) = planted(s);
        let got_chord = f(&st["springline_chord_change"][0]["value"]);
        let got_crown = f(&st["crown_change"][0]["value"]);
        assert!((got_chord - chord).abs() <= 0.001, "station {s}: chord change {got_chord} m, planted {chord} m ({})", st["springline_chord_change"][0]);
        // The bounds: ±1 mm where the crown moved, nothing beyond ±1.5 mm elsewhere.
        let bound = if crown == 0.0 { 0.0015 } else { 0.001 };
        assert!((got_crown - crown).abs() <= bound, "station {s}: crown change {got_crown} m, planted {crown} m");
        for sec in st["sectors"].as_array().unwrap() {
            let (from, d) = (f(&sec["from_deg"]), &sec["displacement"][0]["value"]);
            let Some(d) = d.as_f64() else { continue };
            if from == 90.0 || from == -100.0 {
                assert!((d - wall).abs() <= 0.001, "station {s} sector {from}: {d} m, planted {wall} m");
            }
            if wall == 0.0 && crown == 0.0 {
                assert!(d.abs() <= 0.0015, "station {s} sector {from}: {d} m where nothing moved");
            }
        }
        if chord <= -0.016 + 1e-12 || crown <= -0.012 + 1e-12 {
            moved += 1;
        }
    }
    moved
}

/// The demo at its own density; the checks are the issue's: registration
/// error < 3 mm along the tunnel with 1 mm picking noise, the deformation
/// found at the right stations with the right sign and amplitude (±2 mm),
/// ICP bringing the error under 1 mm, the epochs' planted movement recovered
/// ([`check_epochs`]), the gauge and the maps written; stdout holds the
/// short record (paths and headline figures), summary.json the whole one.
#[test]
fn demo_recovers_the_transform_the_settlement_and_the_epoch_movement() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let run = tunnelscan().args(["demo", "--out", out.to_str().unwrap(), "--quiet"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("report.html") && stderr.contains("springline chord"), "{stderr}");
    assert!(run.stdout.len() < 4000, "stdout holds {} bytes", run.stdout.len());
    let headline: Value = serde_json::from_slice(&run.stdout).unwrap();
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(headline["summary"].as_str().map(std::path::PathBuf::from), Some(out.join("summary.json")));
    assert_eq!(headline["rms"], summary["deviation"]["rms"]);
    assert_eq!(headline["points"], summary["deviation"]["points"]);
    for file in [
        "report.html",
        "model.ply",
        "deviation.las",
        "sections.csv",
        "compare_sectors.csv",
        "compare_stations.csv",
        "gauge.csv",
        "intrusions.csv",
        "unrolled.png",
        "unrolled.csv",
        "unrolled_displacement.png",
        "unrolled_displacement.csv",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // Every path in the record is where the file is (none in the staging directory).
    assert!(!std::fs::read_to_string(out.join("summary.json")).unwrap().contains(".tunnelscan-"));
    for s in summary["sections"].as_array().unwrap() {
        assert!(Path::new(s["svg"].as_str().unwrap()).is_file(), "{}", s["svg"]);
    }
    assert!(check_epochs(&summary) >= 3, "the full movement was cut at too few stations");
    // The headline's largest convergence is the planted chord closure at full amplitude.
    let conv = &headline["max_convergence"];
    assert!((f(&conv["value"]) + 0.016).abs() <= 0.001 && (215.0..=245.0).contains(&f(&conv["station"])), "{conv}");
    let settle = &headline["max_settlement"];
    assert!((f(&settle["value"]) + 0.012).abs() <= 0.001 && (390.0..=410.0).contains(&f(&settle["station"])), "{settle}");
    // The gauge (6.4 m × 4.9 m, 1.2 m chamfers) clears the arch (radius 4 m
    // about (0, 1.56)) by 4 − |(2.0, 4.9) − (0, 1.56)| = 0.106 m at its top
    // corners, less the settlement where the crown came down; no intrusion.
    let g = &headline["worst_clearance"];
    let design = 4.0 - (2.0f64.powi(2) + (4.9f64 - 1.56).powi(2)).sqrt();
    assert!(f(&g["min_clearance"]) > design - 0.03 && f(&g["min_clearance"]) < design + 0.005, "{g}");
    assert!(g["intruding_stations"].as_array().unwrap().is_empty());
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
    // The second epoch's scan is among the others (read once too) and has its own ICP sample.
    let bound = 1.2 * scan_bytes as f64 + (2 * 100_000 * record_len + others) as f64;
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
    check_report_in_chromium(dir.path(), &out, &summary);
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
/// along `v` in the section plane), the tables, the epoch table with the
/// planted chord closure at 230 m and the crown settlement at 390 m, the
/// gauge table, and both unrolled maps with their millimetre colour bars.
fn check_report_in_chromium(dir: &Path, out: &Path, summary: &Value) {
    let Some(chromium) = support::chromium() else { return };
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
    // The epoch table: one row per station, the chord change in the first
    // numeric column, the crown change in the second (millimetres).
    let table = dom.split("<table class=\"epoch-table\" data-epoch=\"epoch 2\">").nth(1).expect("the epoch table").split("</table>").next().unwrap();
    let row = |station: &str| -> Vec<f64> {
        let r = table.split("<tr").find(|r| r.contains(&format!("data-station=\"{station}\""))).unwrap_or_else(|| panic!("no row for {station}"));
        r.split("<td").skip(1).map(|c| c.split('>').nth(1).unwrap().split('<').next().unwrap().parse().unwrap_or(f64::NAN)).collect()
    };
    let (r230, r390) = (row("230"), row("390"));
    assert!((r230[1] + 16.0).abs() <= 1.0, "chord change at 230 m in the table: {}", r230[1]);
    assert!((r390[2] + 12.0).abs() <= 1.0, "crown change at 390 m in the table: {}", r390[2]);
    assert!(r230.len() > 20, "sector columns in the epoch table: {}", r230.len());
    assert!(dom.contains("class=\"gauge-table\""), "the gauge table");
    let maps: Vec<&str> = dom.split("<svg").filter(|s| s.contains("class=\"unrolled-map\"")).collect();
    assert_eq!(maps.len(), 2, "the deviation and displacement maps");
    for m in &maps {
        let cells: usize = attr(m, "data-cells").unwrap().parse().unwrap();
        assert!(cells > 1000, "{cells} map cells drawn");
        assert!(m.contains("class=\"scale-bar\"") && m.contains(" mm</text>"), "the map's mm colour bar");
    }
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

    let shot = dir.join("report.png");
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

/// `tunnelscan demo --shield` at a coarse step: the ring-lined metro tunnel
/// is generated with its ring truth and the whole workflow runs on it; the
/// project carries the `[rings]` table (as a table when the project format
/// reads it, else as a comment) with the layout and tolerances.
#[test]
fn shield_demo_generates_its_rings_and_runs_the_workflow() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shield");
    let run = tunnelscan().args(["demo", "--shield", "--out", out.to_str().unwrap(), "--step-deg", "3", "--quiet"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let headline: Value = serde_json::from_slice(&run.stdout).unwrap();
    let points = headline["points"].as_u64().unwrap();
    assert!((50_000..400_000).contains(&points), "{points} points");
    assert!(f(&headline["registration_rms"]) < 0.003, "{headline}");
    for file in ["report.html", "summary.json", "model.ply", "deviation.las", "sections.csv", "unrolled.png", "unrolled.csv", "input/truth.json", "input/pairs.csv"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let project = std::fs::read_to_string(out.join("input/tunnel.toml")).unwrap();
    let rings: String = project.lines().skip_while(|l| !l.trim_start_matches("# ").starts_with("[rings]")).map(|l| format!("{}\n", l.trim_start_matches("# "))).collect();
    assert_eq!(
        rings,
        "[rings]\nwidth = 1.2\nfirst_station = 0.0\nfirst_ring = 1\njoints_deg = [0.0, 67.5, 135.0, -135.0, -67.5]\noffset_tolerance = 0.05\novality_tolerance = 0.005\nstep_tolerance = 0.005\n"
    );
    let truth = tunnelscan::simulate::Truth::read(&out.join("input/truth.json")).unwrap();
    let shield = truth.shield.expect("the ring truth");
    assert_eq!(shield.rings.len(), 250);
    assert_eq!((shield.radius, shield.invert), (2.75, Some(-2.0)));
    // The planted zones: rings 58–64 ovalised beyond 5 ‰, 196–206 sunk, ring 150's stepped segment.
    assert!((shield.ring(61).unwrap().ovality - 0.007).abs() < 1e-12);
    assert!(shield.ring(201).unwrap().offset_v < -0.045);
    assert!(shield.steps.iter().any(|s| s.ring == 150 && s.segment == Some(2) && s.step == 0.006));
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("class=\"unrolled-map\""));
}
