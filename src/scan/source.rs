//! Which reader a scan file takes (LAS/LAZ through the raw path or the `las`
//! crate, COPC by its octree, E57/PCD/PLY/text through `io::formats`), opened
//! once by name and content.

use crate::io::las::copc::{CopcReader, IndexMap};
use crate::io::formats::{Foreign, Format, ReadOptions};
use crate::io::las::LasReader;
use crate::io::las::raw::{RawLasReader, XyzDecoder};
use crate::section::Region;
use crate::Result;
use std::path::Path;

/// A scan file opened for the pass (module doc, "Reading").
#[derive(Debug)]
pub enum Source {
    /// Uncompressed LAS read as raw records.
    Raw(RawLasReader),
    /// COPC, by octree node.
    Copc(CopcReader, XyzDecoder),
    /// Anything else, through the `las` crate.
    Las(LasReader, XyzDecoder),
    /// A point cloud that is not LAS, as LAS records (module doc).
    Foreign(Foreign),
}

impl Source {
    /// Opens `path` (LAS, LAZ or COPC, by content) to read every record.
    ///
    /// # Errors
    /// [`Error::Io`](crate::Error::Io) if it cannot be opened, [`Error::Las`](crate::Error::Las) for an invalid or
    /// truncated file.
    pub fn open(path: &Path) -> Result<Source> {
        Source::open_within(path, None)
    }

    /// Opens `path` to read at least the records in `region` (module doc,
    /// "Reading part of a COPC file"): a COPC file only the nodes that meet
    /// it, any other file every record.
    ///
    /// # Errors
    /// As [`Source::open`].
    pub fn open_within(path: &Path, region: Option<&Region>) -> Result<Source> {
        Source::open_with(path, region, &ReadOptions::default())
    }

    /// [`Source::open_within`] with the options of the formats that are not
    /// LAS (module doc).
    ///
    /// # Errors
    /// As [`Source::open`], and the foreign format's reader's.
    pub fn open_with(path: &Path, region: Option<&Region>, options: &ReadOptions) -> Result<Source> {
        match crate::io::formats::sniff(path)? {
            Format::Las => {}
            format => return Ok(Source::Foreign(crate::io::formats::open(path, format, options)?)),
        }
        if let Some(raw) = RawLasReader::open(path)? {
            return Ok(Source::Raw(raw));
        }
        if let Some(copc) = CopcReader::open(path, region)? {
            let decoder = XyzDecoder::for_header(copc.header());
            return Ok(Source::Copc(copc, decoder));
        }
        let reader = LasReader::open(path)?;
        let decoder = XyzDecoder::for_header(reader.header());
        Ok(Source::Las(reader, decoder))
    }

    /// The file's header.
    pub fn header(&self) -> &las::Header {
        match self {
            Source::Raw(r) => r.header(),
            Source::Copc(r, _) => r.header(),
            Source::Las(r, _) => r.header(),
            Source::Foreign(r) => r.header(),
        }
    }

    /// The decoder of the records' world coordinates.
    pub fn decoder(&self) -> XyzDecoder {
        match self {
            Source::Raw(r) => r.decoder(),
            Source::Copc(_, d) | Source::Las(_, d) => *d,
            Source::Foreign(r) => r.decoder(),
        }
    }

    /// Whether records are read raw from the file.
    pub fn is_raw(&self) -> bool {
        matches!(self, Source::Raw(_))
    }

    /// Whether the header's point count is the number of records that will
    /// be read (a foreign format's may be an upper bound, or 0 when unknown).
    pub fn count_is_exact(&self) -> bool {
        match self {
            Source::Foreign(r) => r.count_is_exact(),
            _ => true,
        }
    }

    /// Points skipped as invalid so far (a foreign format's reader).
    pub fn skipped(&self) -> u64 {
        match self {
            Source::Foreign(r) => r.skipped(),
            _ => 0,
        }
    }

    /// Replaces `buf` with the next (up to) `max` records and returns how many
    /// were read: 0 at the end.
    ///
    /// # Errors
    /// [`Error::Io`](crate::Error::Io)/[`Error::Las`](crate::Error::Las) on a read failure or corrupt record.
    pub fn read_chunk(&mut self, max: usize, buf: &mut Vec<u8>) -> Result<usize> {
        match self {
            Source::Raw(r) => r.read_chunk(max, buf),
            Source::Copc(r, _) => r.read_chunk(max, buf),
            Source::Las(r, d) => {
                let records = r.read_records(max)?;
                buf.clear();
                buf.extend_from_slice(records.raw_bytes());
                Ok(buf.len() / d.record_len())
            }
            Source::Foreign(r) => r.read_chunk(max, buf),
        }
    }

    /// Bytes read from the file so far, where the reader counts them (the
    /// raw path; a COPC file's point chunks); `None` for the `las` crate's
    /// path.
    pub fn bytes_read(&self) -> Option<u64> {
        match self {
            Source::Raw(r) => Some(r.bytes_read()),
            Source::Copc(r, _) => Some(r.bytes_read()),
            Source::Las(..) | Source::Foreign(_) => None,
        }
    }

    /// The file index of each record read, when records are not read in
    /// file order from the first (part of a COPC file).
    pub fn index_map(&self) -> Option<&IndexMap> {
        match self {
            Source::Copc(r, _) if !r.index_map().is_identity() => Some(r.index_map()),
            _ => None,
        }
    }

    /// `(nodes chosen, nodes with points)` of a COPC file.
    pub fn copc_nodes(&self) -> Option<(usize, usize)> {
        match self {
            Source::Copc(r, _) => Some((r.nodes().count(), r.total_nodes())),
            _ => None,
        }
    }
}
