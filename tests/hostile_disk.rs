//! A full disk under the CLI (issue 14): `deviation` and `register --apply`
//! write LAS and LAZ through the general writer (`io::las::LasWriter`: LAZ
//! out, or a transform) and the raw LAS writer, into a process whose file
//! size limit (`RLIMIT_FSIZE`, with `SIGXFSZ` ignored, so `write` fails with
//! `EFBIG` as it fails with `ENOSPC` on a full disk) stops the output in its
//! header, in its points, and in its last bytes. Every run must exit 1 (not
//! 101, a panic in the `las` crate's writer drop), name the output in its
//! message and leave the directory as it found it: no output, no temporary.
//!
//! `RLIMIT_FSIZE` needs no privileges and applies to root too, so this runs
//! the same on a user's machine and in CI.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_tunnelscan");

/// Points of the synthetic scan: enough for several LAZ chunks and writer batches.
const POINTS: usize = 120_000;

/// Runs the CLI with writes past `limit` bytes of any file failing.
fn run_limited(args: &[&str], limit: u64) -> Output {
    let mut c = Command::new(BIN);
    c.args(args);
    // SAFETY: between fork and exec only async-signal-safe calls (setrlimit, signal).
    unsafe {
        c.pre_exec(move || {
            let r = libc::rlimit { rlim_cur: limit, rlim_max: limit };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &r) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::signal(libc::SIGXFSZ, libc::SIG_IGN) == libc::SIG_ERR {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    c.output().expect("run tunnelscan")
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run tunnelscan")
}

/// A straight 100 m tunnel along x: piles and a LAS 1.2 format-3 scan of
/// points on a 4 m circle about the axis (1.5 m up).
fn write_inputs(dir: &Path) -> (PathBuf, PathBuf) {
    let piles = dir.join("piles.csv");
    std::fs::write(&piles, "station,x,y,z\n0,0,0,0\n50,50,0,0\n100,100,0,0\n").unwrap();
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(3).unwrap();
    b.transforms = las::Vector {
        x: las::Transform { scale: 1e-4, offset: 0.0 },
        y: las::Transform { scale: 1e-4, offset: 0.0 },
        z: las::Transform { scale: 1e-4, offset: 0.0 },
    };
    let scan = dir.join("scan.las");
    let mut w = las::Writer::from_path(&scan, b.into_header().unwrap()).unwrap();
    for i in 0..POINTS {
        let phi = i as f64 * 0.37;
        w.write_point(las::Point {
            x: 1.0 + 98.0 * i as f64 / POINTS as f64,
            y: 4.0 * phi.cos(),
            z: 1.5 + 4.0 * phi.sin(),
            intensity: (i % 65_536) as u16,
            gps_time: Some(i as f64),
            color: Some(las::Color::new(1, 2, 3)),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
    (piles, scan)
}

/// Pairs of a pure shift by (10, -5, 2) m, four non-coplanar points.
fn write_pairs(dir: &Path) -> PathBuf {
    let p = dir.join("pairs.csv");
    let mut text = String::from("id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n");
    for (i, (x, y, z)) in [(0.0, -4.0, 1.0), (30.0, 4.0, 1.0), (60.0, 0.0, 5.5), (90.0, -4.0, 1.0), (45.0, 4.0, 3.0)].iter().enumerate() {
        text.push_str(&format!("P{i},{x},{y},{z},{},{},{}\n", x + 10.0, y - 5.0, z + 2.0));
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Runs `args` (whose output is `out`) unlimited to learn the output's size,
/// then with limits that stop it in the header, early in the points, half
/// way and in its last bytes.
/// The message must name the output itself, not its temporary sibling, unless
/// `temp_named` (the raw LAS writer of `io::las::raw` names its temporary).
fn check_full_disk(label: &str, dir: &Path, args: &[&str], out: &Path, temp_named: bool) {
    let o = run(args);
    assert!(o.status.success(), "{label}: {}", String::from_utf8_lossy(&o.stderr));
    let size = std::fs::metadata(out).unwrap().len();
    std::fs::remove_file(out).unwrap();
    let before = listing(dir);
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    for limit in [100, 4096, size / 2, size - 1] {
        let o = run_limited(args, limit);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{label} limited to {limit} of {size} bytes: {err}");
        assert!(err.contains(&name), "{label} limited to {limit} bytes: the message names {name}: {err}");
        assert!(!err.contains("panicked"), "{label} limited to {limit} bytes: {err}");
        assert!(temp_named || !err.contains(".tmp-"), "{label} limited to {limit} bytes: the message names the temporary: {err}");
        assert_eq!(listing(dir), before, "{label} limited to {limit} bytes left files behind");
    }
}

#[test]
fn deviation_on_a_full_disk_fails_cleanly_in_las_and_laz() {
    let d = tempfile::tempdir().unwrap();
    let (piles, scan) = write_inputs(d.path());
    for ext in ["laz", "las"] {
        let out = d.path().join(format!("dev.{ext}"));
        let args = ["deviation", "--piles", piles.to_str().unwrap(), "--scan", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"];
        check_full_disk(&format!("deviation .{ext}"), d.path(), &args, &out, ext == "las");
    }
}

#[test]
fn register_apply_on_a_full_disk_fails_cleanly_in_las_and_laz() {
    let d = tempfile::tempdir().unwrap();
    let (_, scan) = write_inputs(d.path());
    let pairs = write_pairs(d.path());
    for ext in ["las", "laz"] {
        let out = d.path().join(format!("bim.{ext}"));
        let args = ["register", "--pairs", pairs.to_str().unwrap(), "--apply", scan.to_str().unwrap(), "--out", out.to_str().unwrap()];
        check_full_disk(&format!("register --apply .{ext}"), d.path(), &args, &out, false);
    }
}
