//! The staged commit of a run's outputs: everything is written into a
//! directory beside the output directory and moved into it only when the
//! whole run succeeded.

use crate::io;
use anyhow::Context;
use std::path::{Path, PathBuf};

/// A directory beside the output directory where a run writes everything;
/// [`Staging::commit`] syncs its files together ([`io::SyncBatch`]) and moves
/// them into the output directory at the end, and a run that fails drops it
/// (removing only what it wrote there), so the output directory is left as
/// it was found.
pub(super) struct Staging {
    dir: PathBuf,
    batch: Option<io::SyncBatch>,
    committed: bool,
}

impl Staging {
    /// The staging directory, where the run writes.
    pub(super) fn dir(&self) -> &Path {
        &self.dir
    }

    /// Creates the staging directory in the nearest existing ancestor of `out`
    /// (the same file system, so the files move by rename).
    pub(super) fn new(out: &Path) -> anyhow::Result<Staging> {
        let out = if out.is_absolute() { out.to_path_buf() } else { std::env::current_dir()?.join(out) };
        anyhow::ensure!(!out.exists() || out.is_dir(), "--out {}: exists and is not a directory", out.display());
        let mut base = out.as_path();
        while !base.is_dir() {
            base = base.parent().with_context(|| format!("--out {}: no existing parent directory", out.display()))?;
        }
        let name = out.file_name().map_or("out".into(), |n| n.to_string_lossy().into_owned());
        let dir = base.join(format!(".{name}.tunnelscan-{}", std::process::id()));
        std::fs::create_dir(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let batch = io::SyncBatch::open(&dir)?;
        Ok(Staging { dir, batch: Some(batch), committed: false })
    }

    /// Syncs every staged file, then moves them into `out` (created if
    /// missing), replacing files of the same name, and removes the staging
    /// directory.
    pub(super) fn commit(mut self, out: &Path) -> anyhow::Result<()> {
        fn move_into(from: &Path, to: &Path) -> anyhow::Result<()> {
            std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
            for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
                let entry = entry?;
                let target = to.join(entry.file_name());
                if entry.file_type()?.is_dir() {
                    move_into(&entry.path(), &target)?;
                    std::fs::remove_dir(entry.path())?;
                } else {
                    std::fs::rename(entry.path(), &target).with_context(|| format!("moving {} to {}", entry.path().display(), target.display()))?;
                }
            }
            Ok(())
        }
        if let Some(batch) = self.batch.take() {
            batch.finish()?;
        }
        move_into(&self.dir, out)?;
        std::fs::remove_dir(&self.dir).with_context(|| format!("removing {}", self.dir.display()))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            // Only this run's own files are in it; an error here leaves them for the user to see.
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

