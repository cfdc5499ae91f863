//! Files in and out. Each submodule converts one format's raw records into
//! domain types (or back); geometry modules never touch files.
//!
//! Every writer goes through [`write_atomic`]: output is written to a temporary
//! file beside the target and renamed into place only when complete, so a
//! failed run never leaves a half-written file. A workflow staging many
//! outputs syncs them together ([`SyncBatch`]).

pub mod alignment;
pub mod axis;
pub mod dxf;
pub mod formats;
pub mod ifc;
pub mod ifc_export;
pub mod landxml;
pub mod gauge;
pub mod las;
pub mod mesh;
pub mod output;
pub mod pairs;
pub mod piles;
pub mod png;
pub mod profile;
pub mod rings;
pub mod step;
pub mod sync_batch;

pub use sync_batch::SyncBatch;

use crate::math::MAX_COORDINATE;
use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `path` atomically: `write` fills a buffered temporary file in the same
/// directory, which is flushed, synced and renamed over `path` only if `write`
/// succeeds. On any error the temporary file is removed and `path` is untouched.
/// Under an open [`SyncBatch`] the sync is left to the batch.
/// An existing `path` that is not a regular file (a FIFO, a directory) is
/// refused, never replaced; a character device (`/dev/null`) is written in
/// place, without staging ([`output::Staged`]).
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<std::fs::File>) -> Result<()>,
{
    output::check_target("output", path)?;
    let staged = output::Staged::new(path);
    let tmp = &staged.file;
    let result = (|| {
        let file = staged.create().map_err(|e| Error::io(tmp, e))?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        w.flush().map_err(|e| Error::io(tmp, e))?;
        let file = w.into_inner().map_err(|e| Error::io(tmp, e.into_error()))?;
        if staged.sync_here() {
            file.sync_all().map_err(|e| Error::io(tmp, e))?;
        }
        staged.commit()
    })();
    if result.is_err() {
        staged.discard();
    }
    result
}

/// The temporary name used by [`write_atomic`] for `path`: a hidden sibling.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}


/// Refuses a CSV record with more fields than its header (a decimal comma
/// such as `12,5` splits one value into two).
///
/// # Errors
/// [`Error::Parse`] naming `path` and `line`.
pub fn check_field_count(record: &csv::StringRecord, header: &csv::StringRecord, path: &Path, line: Option<u64>) -> Result<()> {
    if record.len() > header.len() {
        return Err(Error::parse(
            path,
            line,
            format!(
                "{} fields but the header has {} (a decimal comma? write decimals with a point, `12.5`)",
                record.len(),
                header.len()
            ),
        ));
    }
    Ok(())
}

/// Parses a coordinate or station cell: a finite number within ±[`MAX_COORDINATE`].
///
/// # Errors
/// A message naming `name` and the cell, for the caller to place.
pub fn coordinate(cell: &str, name: &str) -> std::result::Result<f64, String> {
    match cell.parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= MAX_COORDINATE => Ok(v),
        Ok(v) if v.is_finite() => Err(format!("{name} = '{cell}' is beyond ±{MAX_COORDINATE:e} m (not a plausible coordinate)")),
        Ok(_) => Err(format!("{name} = '{cell}' is not a finite number")),
        Err(_) => Err(format!("{name} = '{cell}' is not a number")),
    }
}

/// Checks that an input path names something to read: it exists and is not a
/// directory (which Unix opens for reading; only the first read fails, with a
/// bare "Is a directory"). Every input is opened through this check
/// ([`open_input`], [`read_input`], [`read_text`], the project's inputs).
///
/// # Errors
/// [`Error::Io`] naming `path`: its cause (not found, permission), or that it
/// is a directory.
pub fn check_input(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            Err(Error::io(path, std::io::Error::other("is a directory, not a file (name the file inside it)")))
        }
        Ok(_) => Ok(()),
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Opens an input file for reading ([`check_input`]).
///
/// # Errors
/// As [`check_input`], or the open's failure, naming `path`.
pub fn open_input(path: &Path) -> Result<std::fs::File> {
    check_input(path)?;
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// Reads a whole input file ([`check_input`]).
///
/// # Errors
/// As [`open_input`], or the read's failure, naming `path`.
pub fn read_input(path: &Path) -> Result<Vec<u8>> {
    check_input(path)?;
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Reads a whole text file, mapping failure to an error naming the file. Bytes
/// that are not UTF-8 (e.g. comments in a legacy encoding) are replaced, not fatal.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_input(path)?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.txt");
        let r = write_atomic(&out, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::Degenerate("boom".into()))
        });
        assert!(r.is_err());
        assert!(!out.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_fifo_is_refused_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        let e = write_atomic(&fifo, |w| w.write_all(b"x").map_err(|e| Error::io("x", e))).unwrap_err().to_string();
        assert!(e.contains("fifo") && e.contains("not a regular file"), "{e}");
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn successful_write_replaces_target() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.txt");
        std::fs::write(&out, "old").unwrap();
        write_atomic(&out, |w| w.write_all(b"new").map_err(|e| Error::io("x", e))).unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
