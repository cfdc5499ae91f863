//! The as-built axis's files: the scan's points read for it, the axis as a
//! piles CSV (`station,x,y,z`, what every command takes as `--alignment`),
//! the as-built profile as a polyline profile TOML and its `u v` vertex
//! file (what `profile` and every command read), and the one call that
//! derives both from a scan file ([`from_scan`], for `run`'s
//! `[axis] from_scan`).
//! All outputs of one command are staged and renamed together
//! ([`write_together`]).

use super::output::Staged;
use crate::alignment::Alignment;
use crate::axis::workflow::{self, Derived, FromScan};
use crate::axis::{AxisOptions, Design};
use crate::io::formats::ReadOptions;
use crate::math::Point3;
use crate::profile::PolylineProfile;
use crate::registration::Transform;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The scan's points for the axis: an even stride through the file, at
/// most [`AxisOptions::max_points`] ([`crate::scan::sample`]).
///
/// # Errors
/// As [`crate::scan::sample`].
pub fn read_points(path: &Path, read: &ReadOptions, opts: &AxisOptions) -> Result<Vec<Point3>> {
    crate::scan::sample(path, opts.max_points, read)
}

/// The axis stage of a run ([`workflow::run`]) on the scan in `path`, its
/// points moved by `transform` first (the registration of a scan not in the
/// frame of the design or of its own axis).
///
/// # Errors
/// As [`read_points`] and [`workflow::run`].
pub fn from_scan(path: &Path, read: &ReadOptions, transform: Option<&Transform>, design: Design, settings: &FromScan) -> Result<Derived> {
    let mut points = read_points(path, read, &settings.options)?;
    if let Some(t) = transform {
        points.iter_mut().for_each(|p| *p = t.apply(p));
    }
    workflow::run(&points, design, settings)
}

/// The axis's piles CSV: `station,x,y,z`, one row per pile, every number
/// in the shortest form that reads back exactly.
pub fn piles_csv(alignment: &Alignment) -> String {
    let mut s = String::from("station,x,y,z\n");
    for p in alignment.piles() {
        let _ = writeln!(s, "{},{},{},{}", p.station, p.point.x, p.point.y, p.point.z);
    }
    s
}

/// The vertex file beside a profile TOML `toml`: `STEM_vertices.txt`.
pub fn vertex_path(toml: &Path) -> PathBuf {
    let stem = toml.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "profile".into());
    toml.with_file_name(format!("{stem}_vertices.txt"))
}

/// The polyline profile TOML naming `vertices` (a file name beside it) and
/// the vertex file's text, for `profile` ([`super::profile`]).
pub fn profile_files(profile: &PolylineProfile, vertices: &str) -> (String, String) {
    let toml = format!(
        "# As-built profile: the median section contour of the scan about its axis (tunnelscan axis).\nkind = \"polyline\"\nfile = \"{}\"\nlining_thickness = {}\norder = \"as-is\"\n",
        vertices.replace('\\', "\\\\").replace('"', "\\\""),
        profile.thickness()
    );
    let mut text = String::from("# u v (metres), counter-clockwise\n");
    for p in profile.intrados_vertices() {
        let _ = writeln!(text, "{} {}", p.x, p.y);
    }
    (toml, text)
}

/// Writes every `(path, contents)` to a staged temporary file, then renames
/// them all into place; on any failure every temporary file is removed and
/// no output is touched ([`Staged`]).
///
/// # Errors
/// [`Error::Io`] naming the file that failed.
pub fn write_together(files: &[(&Path, String)]) -> Result<()> {
    let staged: Vec<Staged> = files.iter().map(|(p, _)| Staged::new(p)).collect();
    let result = (|| {
        for ((_, text), s) in files.iter().zip(&staged) {
            super::output::check_target("output", &s.path)?;
            let mut f = s.create().map_err(|e| Error::io(&s.file, e))?;
            f.write_all(text.as_bytes()).map_err(|e| Error::io(&s.file, e))?;
            if s.sync_here() {
                f.sync_all().map_err(|e| Error::io(&s.file, e))?;
            }
        }
        staged.iter().try_for_each(Staged::commit)
    })();
    if result.is_err() {
        staged.iter().for_each(Staged::discard);
    }
    result
}
