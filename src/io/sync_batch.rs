//! Outputs made durable together: a [`SyncBatch`] open over a directory takes
//! the per-file sync out of [`write_atomic`](super::write_atomic) and of the
//! point-cloud writers ([`RawLasWriter`](super::las::raw::RawLasWriter),
//! [`LasWriter`](super::las::LasWriter)) for the files written under it and
//! syncs them all at once, concurrently, in [`SyncBatch::finish`]. (The raw
//! writer starts the disk writing as it goes, so little of a scan-sized
//! output is left to sync by then.)
//!
//! A workflow that writes a hundred small files (27 sections × SVG, CSV and
//! DXF, the report, the tables) otherwise waits for the disk a hundred times
//! in a row, each `fsync` a journal commit: on a virtual disk that is most of
//! the time spent writing them. Syncing them from many threads at once lets
//! the file system commit them together.
//!
//! The batch is meant for a **staging directory**: the files are renamed into
//! their final place only after [`SyncBatch::finish`] has returned, so a crash
//! before it leaves the final place untouched, as the per-file sync would.
//! Files written elsewhere, by any thread, are synced one by one as always;
//! batches over different directories are independent.

use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The open batches: each directory with the files written under it so far.
static OPEN: Mutex<Vec<(PathBuf, Vec<PathBuf>)>> = Mutex::new(Vec::new());

/// At most this many threads sync a batch's files.
const SYNC_THREADS: usize = 16;

/// An open batch over one directory (module doc). Dropping it without
/// [`SyncBatch::finish`] closes it without syncing (the staged files are
/// about to be discarded).
#[derive(Debug)]
pub struct SyncBatch {
    dir: PathBuf,
}

impl SyncBatch {
    /// Opens a batch over `dir` (absolute, as the paths written under it).
    ///
    /// # Errors
    /// A relative `dir`, or one that already has an open batch.
    pub fn open(dir: &Path) -> Result<SyncBatch> {
        if !dir.is_absolute() {
            return Err(Error::invalid("sync batch directory", dir.display(), "must be an absolute path"));
        }
        let mut open = OPEN.lock().unwrap_or_else(|e| e.into_inner());
        if open.iter().any(|(d, _)| d == dir) {
            return Err(Error::invalid("sync batch directory", dir.display(), "already has an open batch"));
        }
        open.push((dir.to_path_buf(), Vec::new()));
        Ok(SyncBatch { dir: dir.to_path_buf() })
    }

    /// Syncs every file written under the directory since [`SyncBatch::open`]
    /// (module doc), from up to 16 threads at
    /// once, and closes the batch; returns how many files it synced.
    ///
    /// # Errors
    /// The first file that could not be opened or synced, named.
    pub fn finish(self) -> Result<usize> {
        let files = self.close();
        let chunk = files.len().div_ceil(SYNC_THREADS).max(1);
        std::thread::scope(|s| {
            let workers: Vec<_> = files
                .chunks(chunk)
                .map(|part| {
                    s.spawn(move || {
                        part.iter().try_for_each(|p| std::fs::File::open(p).and_then(|f| f.sync_all()).map_err(|e| Error::io(p, e)))
                    })
                })
                .collect();
            workers.into_iter().try_for_each(|w| w.join().unwrap_or_else(|_| Err(Error::invalid("sync batch", "a thread", "panicked"))))
        })?;
        Ok(files.len())
    }

    /// Removes the batch from the open ones; returns its files.
    fn close(&self) -> Vec<PathBuf> {
        let mut open = OPEN.lock().unwrap_or_else(|e| e.into_inner());
        match open.iter().position(|(d, _)| *d == self.dir) {
            Some(i) => open.swap_remove(i).1,
            None => Vec::new(),
        }
    }
}

impl Drop for SyncBatch {
    fn drop(&mut self) {
        self.close();
    }
}

/// Called by the writers (module doc) once `path` is complete: `true` if a
/// batch takes over its sync (the caller then skips it).
pub(super) fn defer(path: &Path) -> bool {
    let mut open = OPEN.lock().unwrap_or_else(|e| e.into_inner());
    match open.iter_mut().find(|(d, _)| path.starts_with(d)) {
        Some((_, files)) => {
            files.push(path.to_path_buf());
            true
        }
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn write(path: &Path) {
        super::super::write_atomic(path, |w| w.write_all(b"x").map_err(|e| Error::io(path, e))).unwrap();
    }

    #[test]
    fn a_batch_syncs_the_files_under_its_directory_only() {
        let tmp = tempfile::tempdir().unwrap();
        let (staged, elsewhere) = (tmp.path().join("staged"), tmp.path().join("elsewhere"));
        std::fs::create_dir_all(staged.join("sections")).unwrap();
        std::fs::create_dir(&elsewhere).unwrap();
        let batch = SyncBatch::open(&staged).unwrap();
        assert!(SyncBatch::open(&staged).unwrap_err().to_string().contains("already"));
        let other = SyncBatch::open(&elsewhere.join("sub")).unwrap();
        write(&staged.join("a.csv"));
        write(&staged.join("sections").join("b.svg"));
        write(&elsewhere.join("c.csv"));
        assert_eq!(other.finish().unwrap(), 0);
        assert_eq!(batch.finish().unwrap(), 2);
        // Closed: later files are synced by write_atomic itself.
        let again = SyncBatch::open(&staged).unwrap();
        drop(again);
        write(&staged.join("d.csv"));
        assert_eq!(SyncBatch::open(&staged).unwrap().finish().unwrap(), 0);
        assert_eq!(std::fs::read(staged.join("sections").join("b.svg")).unwrap(), b"x");
    }

    #[test]
    fn the_point_writers_leave_their_sync_to_the_batch() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("staged");
        std::fs::create_dir(&dir).unwrap();
        let header = las::Builder::from((1, 4)).into_header().unwrap();
        let batch = SyncBatch::open(&dir).unwrap();
        let raw = crate::io::las::raw::RawLasWriter::create(&dir.join("raw.las"), &header, &[("Station", "m")], None).unwrap().unwrap();
        assert_eq!(raw.finish().unwrap(), 0);
        let general = super::super::las::LasWriter::create(&dir.join("general.las"), &header, &Default::default()).unwrap();
        assert_eq!(general.finish().unwrap(), 0);
        assert_eq!(batch.finish().unwrap(), 2);
        for name in ["raw.las", "general.las"] {
            assert_eq!(las::Reader::from_path(dir.join(name)).unwrap().header().number_of_points(), 0);
        }
    }

    #[test]
    fn a_file_gone_before_the_sync_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("gone");
        std::fs::create_dir(&dir).unwrap();
        let batch = SyncBatch::open(&dir).unwrap();
        write(&dir.join("lost.csv"));
        std::fs::remove_file(dir.join("lost.csv")).unwrap();
        let e = batch.finish().unwrap_err().to_string();
        assert!(e.contains("lost.csv"), "{e}");
        assert!(SyncBatch::open(Path::new("relative")).unwrap_err().to_string().contains("absolute"));
    }
}
