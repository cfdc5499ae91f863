//! Issue 26: the largest value of each bounded size runs to the end within a
//! memory limit (the refusals past the bounds are rows of hostile_cli.rs),
//! outputs to character devices (`/dev/null`), and write errors on stdout.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use tunnelscan::monitor::compare::MAX_COMPARISON_CELLS;
use tunnelscan::monitor::unroll::MAX_CELLS;
use tunnelscan::profile::{ArchParams, Developed, Profile};
use tunnelscan::registration::{RobustOptions, MAX_CONSENSUS_RESIDUALS};
use tunnelscan::section::stats::{MAX_SECTORS, MAX_SECTOR_ROWS};

const PILES: &str = "station,x,y,z\n0,0,0,0\n100,100,0,0\n";

/// The address space every run below is limited to, bytes: the whole
/// process (code, thread stacks, allocator arenas), not only its data.
const MEMORY_LIMIT: u64 = 2 << 30;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_tunnelscan")
}

/// A LAS scan of the paper's arch along the straight centreline of [`PILES`]
/// (x = station, y = u, z = v): 500 points on the arch every 0.2 m.
fn arch_scan(path: &Path) {
    let header = las::Builder::from((1, 2)).into_header().unwrap();
    let mut w = las::Writer::from_path(path, header).unwrap();
    let (h, r) = (ArchParams::PAPER.wall_height, ArchParams::PAPER.inner_radius());
    for k in 0..500 {
        let t = std::f64::consts::PI * (k % 50) as f64 / 49.0;
        w.write_point(las::Point { x: 0.2 * k as f64, y: r * t.cos(), z: h + r * t.sin(), ..Default::default() }).unwrap();
    }
    w.close().unwrap();
}

/// `n` pairs on a helix (no three collinear), the BIM frame shifted.
fn pairs(n: usize) -> String {
    let mut t = String::from("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n");
    for k in 0..n {
        let a = k as f64 * 0.37;
        let (x, y, z) = (10.0 * a.cos(), 10.0 * a.sin(), k as f64 * 0.01);
        t.push_str(&format!("P{k},{x},{y},{z},{},{},{}\n", x + 100.0, y + 200.0, z + 3.0));
    }
    t
}

fn limited(dir: &Path, args: &[String]) -> Output {
    Command::new("prlimit").arg(format!("--as={MEMORY_LIMIT}")).arg(bin()).args(args).current_dir(dir).output().unwrap()
}

fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(String::from).collect()
}

#[test]
fn the_largest_accepted_sizes_finish_within_the_memory_limit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("piles.csv"), PILES).unwrap();
    arch_scan(&d.join("scan.las"));
    let pair_count = MAX_CONSENSUS_RESIDUALS / RobustOptions::default().ransac_iterations;
    std::fs::write(d.join("pairs.csv"), pairs(pair_count)).unwrap();
    // The finest sectors at as many sections as their rows allow.
    let sector = 360.0 / MAX_SECTORS as f64;
    let sections = MAX_SECTOR_ROWS / MAX_SECTORS;
    // A hair under the spacing that puts `sections` stations on 0 ..= 100 m.
    let every = 100.0 / (sections - 1) as f64 * (1.0 - 1e-9);
    // The finest comparison sectors at as many stations as the cells allow, two epochs.
    let stations = MAX_COMPARISON_CELLS / MAX_SECTORS / 2;
    let compare_every = 100.0 / (stations - 1) as f64 * (1.0 - 1e-9);
    // The most cells of an unrolled map: 1 cm rows, as many 100 m / n columns as fit.
    let rows = (Developed::new(&Profile::Arch(ArchParams::PAPER)).unwrap().length() / 0.01).ceil() as usize;
    let columns = MAX_CELLS / rows;
    let cell_station = 100.0 / columns as f64;
    let runs: Vec<(String, Vec<String>)> = vec![
        (format!("{MAX_SECTORS} sectors × {sections} sections"), words(&format!("section --piles piles.csv --scan scan.las --every {every} --sector {sector} --out sections --quiet"))),
        (format!("{MAX_SECTORS} sectors × {stations} stations × 2 epochs"), words(&format!("compare --piles piles.csv --epoch scan.las --epoch scan.las --every {compare_every} --sector {sector} --out compare --quiet"))),
        (format!("{columns} × {rows} map cells"), words(&format!("unroll --piles piles.csv --scan scan.las --cell-station {cell_station} --cell-arc 0.01 --pixels 1 --png m.png --csv m.csv --quiet"))),
        (format!("{pair_count} robust pairs"), words("register --pairs pairs.csv --robust")),
    ];
    for (name, args) in &runs {
        let out = limited(d, args);
        assert_eq!(out.status.code(), Some(0), "{name} under {MEMORY_LIMIT} bytes: {}", String::from_utf8_lossy(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!json.is_null(), "{name}");
    }
    let written = std::fs::read_dir(d.join("sections")).unwrap().count();
    assert_eq!(written, 2 * sections, "one SVG and one CSV per section");
}

/// A character device of its own for the outputs: a copy of `/dev/null`'s
/// node in `dir` when this user may make one (so a writer that replaced its
/// output could not harm the system's), else `/dev/null` itself.
fn null_device(dir: &Path) -> std::path::PathBuf {
    let node = dir.join("null");
    let made = Command::new("mknod").arg("-m").arg("666").arg(&node).args(["c", "1", "3"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    if made { node } else { "/dev/null".into() }
}

/// `--out /dev/null` (what a timing run does) writes in place: the command
/// succeeds and the device stays a device; a directory output is refused.
#[test]
fn outputs_to_a_character_device_are_written_in_place() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("piles.csv"), PILES).unwrap();
    std::fs::write(d.join("pairs.csv"), pairs(6)).unwrap();
    arch_scan(&d.join("scan.las"));
    let null = null_device(d);
    let null = null.to_str().unwrap();
    let before: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name()).collect();
    for args in [
        format!("profile --svg {null}"),
        format!("deviation --piles piles.csv --scan scan.las --out {null} --quiet"),
        format!("register --pairs pairs.csv --apply scan.las --out {null}"),
        format!("simulate --piles piles.csv --step-deg 5 --out {null} --pairs {null} --truth {null}"),
    ] {
        let out = Command::new(bin()).args(args.split_whitespace()).current_dir(d).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(std::fs::metadata(null).unwrap().file_type().is_char_device(), "{args} replaced the device");
    }
    let out = Command::new(bin()).args(words(&format!("section --piles piles.csv --scan scan.las --at 50 --out {null} --quiet"))).current_dir(d).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let after: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(after, before, "nothing written beside the inputs");
}

/// A full stdout (`> /dev/full`) is an error exit with a message on stderr,
/// for the JSON of every command and for the WKT line.
#[test]
fn a_full_stdout_fails_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("piles.csv"), PILES).unwrap();
    for args in ["profile --svg p.svg", "alignment piles.csv", "alignment piles.csv --wkt", "locate --piles piles.csv --point 10,1,2"] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let out = Command::new(bin()).args(args.split_whitespace()).current_dir(d).stdout(Stdio::from(full)).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args}: {err}");
        assert!(err.contains("stdout") && err.contains("No space left on device"), "{args}: {err}");
    }
}
