//! The streaming LAS/LAZ reader over the `las` crate (module doc of [`super`]).

use super::{las_error, LAZ_BATCH_POINTS};
use crate::Result;
use std::path::{Path, PathBuf};

/// A streaming LAS/LAZ reader: points come in chunks through a reused buffer.
/// LAZ is decompressed [`LAZ_BATCH_POINTS`] at a time, in parallel, and
/// handed out in the chunks asked for.
pub struct LasReader {
    reader: las::Reader,
    /// The records of the last read from the file.
    buffer: las::PointData,
    /// How many of them were handed out.
    served: usize,
    /// Records handed out from `buffer` when it holds more than asked for.
    window: las::PointData,
    /// Points per read from the file at least ([`LAZ_BATCH_POINTS`] for LAZ, else 0).
    batch: usize,
    path: PathBuf,
}

impl std::fmt::Debug for LasReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LasReader").field("path", &self.path).finish()
    }
}

impl LasReader {
    /// Opens a LAS or LAZ file (compression is read from the header).
    ///
    /// # Errors
    /// [`crate::Error::Io`] if the file cannot be opened, [`crate::Error::Las`] if its header
    /// is invalid.
    pub fn open(path: &Path) -> Result<LasReader> {
        let file = crate::io::open_input(path)?;
        let reader = las::Reader::new(std::io::BufReader::with_capacity(1 << 20, file)).map_err(|e| las_error(path, e))?;
        let buffer = las::PointDataBuilder::new().for_header(reader.header()).build();
        let window = las::PointDataBuilder::new().for_header(reader.header()).build();
        let batch = if reader.header().point_format().is_compressed { LAZ_BATCH_POINTS } else { 0 };
        Ok(LasReader { reader, buffer, served: 0, window, batch, path: path.to_path_buf() })
    }

    /// The next (up to) `max` records: straight from the file when it is read
    /// `max` at a time, else a window of the last batch.
    fn next_records(&mut self, max: usize) -> Result<&las::PointData> {
        if self.served >= self.buffer.len() {
            self.reader.fill_points(max.max(self.batch) as u64, &mut self.buffer).map_err(|e| las_error(&self.path, e))?;
            self.served = 0;
            if self.buffer.len() <= max {
                self.served = self.buffer.len();
                return Ok(&self.buffer);
            }
        }
        let take = max.min(self.buffer.len() - self.served);
        let len = self.buffer.record_len();
        let src = &self.buffer.raw_bytes()[self.served * len..(self.served + take) * len];
        self.window.resize_for(take).copy_from_slice(src);
        self.served += take;
        Ok(&self.window)
    }

    /// The file's header.
    pub fn header(&self) -> &las::Header {
        self.reader.header()
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Replaces the contents of `out` with the next (up to) `max` points and
    /// returns how many were read: 0 at the end of the file.
    ///
    /// # Errors
    /// [`crate::Error::Las`] for a truncated or corrupt point record.
    pub fn read_chunk(&mut self, max: usize, out: &mut Vec<las::Point>) -> Result<usize> {
        out.clear();
        let path = self.path.clone();
        let records = self.next_records(max)?;
        out.reserve(records.len());
        for p in records.points() {
            out.push(p.map_err(|e| las_error(&path, e))?);
        }
        Ok(out.len())
    }
}

impl LasReader {
    /// Reads the next (up to) `max` point records without decoding them and
    /// returns them: the file's own record bytes (decompressed for LAZ) in the
    /// header's point format, with its scale and offset. Empty at the end of
    /// the file. Unlike [`super::LasReader::read_chunk`], nothing is reinterpreted, so
    /// records copied through [`super::LasWriter::write_record`] stay byte-identical
    /// (the `las` crate's [`las::Point`] folds classification 12 into the
    /// overlap flag, for instance).
    ///
    /// # Errors
    /// [`crate::Error::Las`] for a truncated or corrupt point record.
    pub fn read_records(&mut self, max: usize) -> Result<&las::PointData> {
        self.next_records(max)
    }
}
