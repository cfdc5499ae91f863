//! Output paths, checked before anything is written: no output may be an
//! input or another output of the same command (however the two are
//! spelled: `s.las`, `./s.las`, a symlink), its directory must exist, and an
//! existing output must be a regular file.
//!
//! Outputs that exist but are not regular files (FIFOs, devices, sockets,
//! directories) are *refused*, never replaced: every writer renames a
//! temporary sibling over its target ([`super::write_atomic`]), which would
//! swap the node for a regular file, and the LAS writer must seek, which a
//! FIFO cannot.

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
        if let Ok(c) = std::fs::canonicalize(path) {
            seen.push((name, path, c));
        }
    }
    for &(name, path) in outputs {
        check_target(name, path)?;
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

/// Refuses an output `path` that exists and is not a regular file (module doc).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name` and the path.
pub fn check_target(name: &str, path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Err(Error::invalid(
            name,
            path.display(),
            "exists and is not a regular file (a FIFO, device or directory is never replaced; write to a regular file)",
        )),
        _ => Ok(()),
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
