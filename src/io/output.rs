//! Output paths, checked before anything is written: no output may be an
//! input or another output of the same command (however the two are
//! spelled: `s.las`, `./s.las`, a symlink), its directory must exist, and an
//! existing output must be a regular file.
//!
//! Outputs that exist but are not regular files (FIFOs, block devices,
//! sockets, directories) are *refused*, never replaced: every writer renames
//! a temporary sibling over its target ([`super::write_atomic`]), which would
//! swap the node for a regular file, and the LAS writer must seek, which a
//! FIFO cannot.
//!
//! A **character device** (`/dev/null`, where a timing run sends its output)
//! is the exception: it is written in place ([`Staged`]), with no temporary
//! file, no sync and no rename, and is never compared with the other inputs
//! and outputs (writing `/dev/null` twice harms nothing). A device that cannot
//! seek (a terminal) fails the LAS writer with an error, never a panic.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// One input or output of a command: how the user names it (`--out`) and its path.
pub type Named<'a> = (&'a str, &'a Path);

/// Checks `outputs` against `inputs` and against each other (module doc).
///
/// # Errors
/// [`Error::InvalidParameter`] naming both options and paths when an output
/// is an input or another output, when an output's directory does not exist,
/// or when an output exists and is not a regular file.
pub fn check_outputs(inputs: &[Named], outputs: &[Named]) -> Result<()> {
    let mut seen: Vec<(&str, &Path, PathBuf)> = Vec::new();
    for &(name, path) in inputs {
        // An input that cannot be resolved cannot be overwritten by an output either;
        // reading it reports the problem.
        if is_char_device(path) {
            continue;
        }
        if let Ok(c) = std::fs::canonicalize(path) {
            seen.push((name, path, c));
        }
    }
    for &(name, path) in outputs {
        check_target(name, path)?;
        if is_char_device(path) {
            continue;
        }
        let c = canonical_output(name, path)?;
        if let Some((other, other_path, _)) = seen.iter().find(|(_, _, q)| *q == c) {
            return Err(Error::invalid(
                name,
                path.display(),
                format!("is the same file as {other} {} (choose another output)", other_path.display()),
            ));
        }
        seen.push((name, path, c));
    }
    Ok(())
}

/// Refuses an output `path` that exists and is neither a regular file nor a
/// character device (module doc).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name` and the path.
pub fn check_target(name: &str, path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() && !is_char_device(path) => Err(Error::invalid(
            name,
            path.display(),
            "exists and is not a regular file (a FIFO, block device or directory is never replaced; write to a regular file or a character device such as /dev/null)",
        )),
        _ => Ok(()),
    }
}

/// Whether `path` is an existing character device (`/dev/null`, a terminal).
pub fn is_char_device(path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        std::fs::metadata(path).is_ok_and(|m| m.file_type().is_char_device())
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        false
    }
}

/// Where a writer puts an output until it is complete (module doc): a hidden
/// temporary sibling ([`super::temp_path`]) renamed over the target by
/// [`Staged::commit`], or a character device itself, written in place.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Staged {
    /// The output.
    pub path: PathBuf,
    /// The file written: the temporary sibling, or `path` for a device.
    pub file: PathBuf,
    /// Whether `path` is a character device (no temporary file, sync or rename).
    pub device: bool,
}

impl Staged {
    /// The staging of `path`.
    pub fn new(path: &Path) -> Staged {
        let device = is_char_device(path);
        let file = if device { path.to_path_buf() } else { super::temp_path(path) };
        Staged { path: path.to_path_buf(), file, device }
    }

    /// Opens [`Staged::file`] for writing: created (or truncated), or the
    /// device opened as it is.
    ///
    /// # Errors
    /// The open's failure.
    pub fn create(&self) -> std::io::Result<std::fs::File> {
        if self.device {
            std::fs::OpenOptions::new().write(true).open(&self.file)
        } else {
            std::fs::File::create(&self.file)
        }
    }

    /// Whether the written file is to be synced here: not for a device, nor
    /// under an open [`SyncBatch`](super::SyncBatch), which syncs it later.
    pub fn sync_here(&self) -> bool {
        !self.device && !super::sync_batch::defer(&self.path)
    }

    /// Renames the temporary file over the output (nothing for a device).
    ///
    /// # Errors
    /// [`Error::Io`] naming the output.
    pub fn commit(&self) -> Result<()> {
        if self.device {
            return Ok(());
        }
        std::fs::rename(&self.file, &self.path).map_err(|e| Error::io(&self.path, e))
    }

    /// Removes the temporary file of a failed output (never a device).
    pub fn discard(&self) {
        if !self.device {
            let _ = std::fs::remove_file(&self.file);
        }
    }
}

/// The canonical form of an output that may not exist yet: its canonical
/// directory joined with its file name.
fn canonical_output(name: &str, path: &Path) -> Result<PathBuf> {
    if let Ok(c) = std::fs::canonicalize(path) {
        return Ok(c);
    }
    let file = path
        .file_name()
        .ok_or_else(|| Error::invalid(name, path.display(), "does not name a file"))?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let dir = std::fs::canonicalize(dir)
        .map_err(|e| Error::invalid(name, path.display(), format!("directory {} does not exist or cannot be used ({e})", dir.display())))?;
    Ok(dir.join(file))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_spellings_of_one_file_collide() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("s.las");
        let b = d.path().join(".").join("s.las");
        let e = check_outputs(&[], &[("--out", &a), ("--pairs", &b)]).unwrap_err().to_string();
        assert!(e.contains("--pairs") && e.contains("--out") && e.contains("same file"), "{e}");
        assert!(check_outputs(&[], &[("--out", &a), ("--pairs", &d.path().join("p.csv"))]).is_ok());
    }

    #[test]
    fn an_output_equal_to_an_input_collides() {
        let d = tempfile::tempdir().unwrap();
        let input = d.path().join("pairs.csv");
        std::fs::write(&input, "x").unwrap();
        let sub = d.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let spelled = sub.join("..").join("pairs.csv");
        let e = check_outputs(&[("--pairs", &input)], &[("--out", &spelled)]).unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("--pairs") && e.contains("pairs.csv"), "{e}");
    }

    #[test]
    fn missing_directory_and_fifo_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let e = check_outputs(&[], &[("--svg", &d.path().join("no/such/x.svg"))]).unwrap_err().to_string();
        assert!(e.contains("--svg") && e.contains("directory"), "{e}");
        let fifo = d.path().join("fifo");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        let e = check_outputs(&[], &[("--out", &fifo)]).unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("not a regular file"), "{e}");
    }
}
