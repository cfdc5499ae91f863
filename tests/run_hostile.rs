//! `run` on hostile input (issue 14): a truncated scan, a corrupt LAZ,
//! collinear control pairs, a bad gauge, a bad epoch (garbage scan, truncated
//! scan, collinear pairs). Every row must exit 1 with a message naming the
//! input, and leave the output directory exactly as it found it: an existing
//! one byte for byte (its old report kept, nothing added), a missing one not
//! created, and no staging directory left beside it. Most of these inputs
//! pass the up-front checks (their headers are valid) and fail only in the
//! registration or in a pass over a scan, after outputs were written.

mod support;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn tunnelscan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tunnelscan"))
}

/// Every file and directory under `dir` with its bytes (`None` for a directory).
fn snapshot(dir: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    let mut out = BTreeMap::new();
    if !dir.exists() {
        return out;
    }
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let key = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                stack.push(p);
                out.insert(key, None);
            } else {
                out.insert(key, Some(std::fs::read(&p).unwrap()));
            }
        }
    }
    out
}

/// The names in `dir` (not recursive).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

const COLLINEAR: &str = "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,512000,3400000,300\nB,10,0,0,512010,3400000,300\nC,20,0,0,512020,3400000,300\nD,30,0,0,512030,3400000,300\n";

#[test]
fn run_leaves_the_output_directory_as_it_found_it_on_every_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("input");
    let gen = tunnelscan().args(["demo", "--out", dir.path().join("d").to_str().unwrap(), "--step-deg", "6", "--quiet"]).output().unwrap();
    assert!(gen.status.success(), "{}", String::from_utf8_lossy(&gen.stderr));
    std::fs::rename(dir.path().join("d/input"), &input).unwrap();
    let good = std::fs::read_to_string(input.join("tunnel.toml")).unwrap();
    let scan = std::fs::read(input.join("scan.las")).unwrap();
    let scan_2 = std::fs::read(input.join("scan_2.las")).unwrap();
    // Truncated scans: the header is intact, the points end early.
    std::fs::write(input.join("truncated.las"), &scan[..scan.len() * 2 / 3]).unwrap();
    std::fs::write(input.join("truncated_2.las"), &scan_2[..scan_2.len() / 2]).unwrap();
    std::fs::write(input.join("garbage.las"), b"this is not a LAS file at all, only text\n".repeat(10)).unwrap();
    std::fs::write(input.join("collinear.csv"), COLLINEAR).unwrap();
    std::fs::write(input.join("gauge_bad.csv"), "u,v\n-3,0\n3,0\n").unwrap();
    std::fs::write(input.join("gauge_nan.csv"), "u,v\n-3,0\n3,0\n3,NaN\n-3,4\n").unwrap();
    let mut cases: Vec<(String, String, &str)> = vec![
        ("truncated scan".into(), good.replace("scan = \"scan.las\"", "scan = \"truncated.las\""), "truncated.las"),
        ("collinear pairs".into(), good.replace("pairs = \"pairs.csv\"", "pairs = \"collinear.csv\""), "collinear.csv"),
        ("gauge of two vertices".into(), good.replace("[gauge]\nwidth = 6.4\nheight = 4.9\nchamfer = 1.2\n", "[gauge]\nfile = \"gauge_bad.csv\"\n"), "gauge_bad.csv"),
        ("gauge with NaN".into(), good.replace("[gauge]\nwidth = 6.4\nheight = 4.9\nchamfer = 1.2\n", "[gauge]\nfile = \"gauge_nan.csv\"\n"), "gauge_nan.csv"),
        ("gauge chamfer too large".into(), good.replace("chamfer = 1.2", "chamfer = 9.0"), "gauge"),
        ("epoch scan not a LAS".into(), good.replace("scan = \"scan_2.las\"", "scan = \"garbage.las\""), "garbage.las"),
        ("epoch scan truncated".into(), good.replace("scan = \"scan_2.las\"", "scan = \"truncated_2.las\""), "truncated_2.las"),
        ("epoch pairs collinear".into(), good.replace("pairs = \"pairs_2.csv\"", "pairs = \"collinear.csv\""), "collinear.csv"),
        ("epoch scan missing".into(), good.replace("scan = \"scan_2.las\"", "scan = \"gone.las\""), "gone.las"),
    ];
    // A LAZ whose compressed points are overwritten in the middle.
    if support::python("laspy, lazrs") {
        let laz = input.join("corrupt.laz");
        let conv = Command::new("python3")
            .args(["-c", "import laspy,sys; laspy.read(sys.argv[1]).write(sys.argv[2])", input.join("scan.las").to_str().unwrap(), laz.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(conv.status.success(), "{}", String::from_utf8_lossy(&conv.stderr));
        let mut b = std::fs::read(&laz).unwrap();
        let n = b.len();
        for x in &mut b[n / 3..n / 2] {
            *x = 0xA5;
        }
        std::fs::write(&laz, b).unwrap();
        cases.push(("corrupt LAZ".into(), good.replace("scan = \"scan.las\"", "scan = \"corrupt.laz\""), "corrupt.laz"));
    }
    let outs = dir.path().join("outs");
    std::fs::create_dir(&outs).unwrap();
    for (i, (name, text, word)) in cases.iter().enumerate() {
        assert_ne!(text, &good, "{name}: the case did not change the project");
        let project = input.join(format!("bad{i}.toml"));
        std::fs::write(&project, text).unwrap();
        // An existing output directory with an earlier run's report and a file of the user's.
        let existing = outs.join(format!("existing{i}"));
        std::fs::create_dir_all(existing.join("sections")).unwrap();
        std::fs::write(existing.join("report.html"), "an earlier report").unwrap();
        std::fs::write(existing.join("sections/section_10.000.svg"), "<svg/>").unwrap();
        std::fs::write(existing.join("notes.txt"), "mine").unwrap();
        let missing = outs.join(format!("missing{i}"));
        for out in [&existing, &missing] {
            let before = snapshot(out);
            let around = names(&outs);
            let r = tunnelscan().args(["run", project.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]).output().unwrap();
            let stderr = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(1), "{name}: {stderr}");
            assert!(stderr.contains(word), "{name}: `{word}` not in: {stderr}");
            assert!(r.stdout.is_empty(), "{name}: stdout {}", String::from_utf8_lossy(&r.stdout));
            assert_eq!(snapshot(out), before, "{name}: {} changed", out.display());
            assert_eq!(names(&outs), around, "{name}: something was left beside {}", out.display());
            assert_eq!(out.exists(), out == &existing, "{name}: {} created", out.display());
        }
    }
}

/// An output directory that holds one of the project's inputs under a name
/// `run` writes is refused before anything is written.
#[test]
fn run_refuses_to_write_over_its_own_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let gen = tunnelscan().args(["demo", "--out", dir.path().join("d").to_str().unwrap(), "--step-deg", "6", "--quiet"]).output().unwrap();
    assert!(gen.status.success(), "{}", String::from_utf8_lossy(&gen.stderr));
    let input = dir.path().join("d/input");
    let text = std::fs::read_to_string(input.join("tunnel.toml")).unwrap();
    std::fs::rename(input.join("pairs.csv"), input.join("gauge.csv")).unwrap();
    std::fs::write(input.join("tunnel.toml"), text.replace("pairs = \"pairs.csv\"", "pairs = \"gauge.csv\"")).unwrap();
    let before = snapshot(&input);
    let r = tunnelscan().args(["run", input.join("tunnel.toml").to_str().unwrap(), "--out", input.to_str().unwrap(), "--quiet"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("gauge.csv"), "{stderr}");
    assert_eq!(snapshot(&input), before);
}
