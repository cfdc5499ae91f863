//! Prerequisites of the integration tests that this crate does not ship: the
//! real data in `../shared/data`, Python readers (laspy, IfcOpenShell, ezdxf)
//! and headless Chromium.
//!
//! On a user's machine a test whose prerequisite is missing prints a note and
//! passes without checking anything. With `TUNNELSCAN_TEST_DATA=required`
//! (set by `.ci/test`) a missing prerequisite fails the test instead, so CI
//! can never pass by skipping.

// Each test crate that includes this module uses only part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The environment switch that turns skips into failures.
pub const REQUIRE_VAR: &str = "TUNNELSCAN_TEST_DATA";

/// Whether missing prerequisites must fail (`TUNNELSCAN_TEST_DATA=required`).
pub fn required() -> bool {
    std::env::var(REQUIRE_VAR).is_ok_and(|v| v == "required")
}

/// Reports a missing prerequisite: a note on a user's machine, a test failure
/// under `TUNNELSCAN_TEST_DATA=required`.
///
/// # Panics
/// When prerequisites are required.
pub fn missing(what: &str) {
    if required() {
        panic!("{what} is missing and {REQUIRE_VAR}=required is set");
    }
    eprintln!("note: {what} is missing; skipping this check");
}

/// `../shared/data/<rel>` beside the crate, or `None` after [`missing`].
pub fn shared_data(rel: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(rel);
    if p.exists() {
        Some(p)
    } else {
        missing(&p.display().to_string());
        None
    }
}

/// Whether `python3` imports every module of `modules` (comma separated, as
/// in an `import` statement); otherwise [`missing`].
pub fn python(modules: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        missing(&format!("python3 with {modules}"));
    }
    ok
}

/// Debian's headless Chromium, or `None` after [`missing`].
pub fn chromium() -> Option<&'static Path> {
    let p = Path::new("/usr/bin/chromium");
    if p.exists() {
        Some(p)
    } else {
        missing("/usr/bin/chromium");
        None
    }
}

/// PDAL's `pdal` program: `$PDAL`, else `pdal` on `PATH`, else
/// `/opt/pdal/bin/pdal` (where `.ci/setup` builds it); `None` after
/// [`missing`].
pub fn pdal() -> Option<PathBuf> {
    let candidates = [std::env::var_os("PDAL").map(PathBuf::from), Some(PathBuf::from("pdal")), Some(PathBuf::from("/opt/pdal/bin/pdal"))];
    let found = candidates.into_iter().flatten().find(|p| Command::new(p).arg("--version").output().is_ok_and(|o| o.status.success()));
    if found.is_none() {
        missing("PDAL (`pdal` on PATH, $PDAL or /opt/pdal/bin/pdal)");
    }
    found
}

/// Writes points as a LAS 1.2 file (format 0) through the library's writer.
pub fn write_las(path: &Path, points: &[tunnelscan::math::Point3]) {
    use tunnelscan::io::las::{LasWriter, LasWriterOptions};
    use tunnelscan::math::{Point3, Real};
    let lo = points.iter().fold(Point3::from([Real::INFINITY; 3]), |a, p| a.inf(p));
    let hi = points.iter().fold(Point3::from([Real::NEG_INFINITY; 3]), |a, p| a.sup(p));
    let header = las::Builder::from((1, 2)).into_header().unwrap();
    let opts = LasWriterOptions { bounds: Some((lo, hi)), ..Default::default() };
    let mut w = LasWriter::create(path, &header, &opts).unwrap();
    for p in points {
        w.write(las::Point { x: p.x, y: p.y, z: p.z, ..Default::default() }, &[]).unwrap();
    }
    w.finish().unwrap();
}
