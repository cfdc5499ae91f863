//! The fast raw path for uncompressed LAS point records, for passes over whole
//! scans (100 M points): the header is read with the `las` crate, then point
//! records are read as raw bytes in large chunks, `X, Y, Z` decoded straight
//! from the record's first 12 bytes (`i32` little-endian, LAS 1.4 R15 §2.6:
//! `x = X · scale + offset`), and records written back byte for byte with
//! `f64` extra bytes appended.
//!
//! Files the raw path does not handle — LAZ, and files with EVLRs or with
//! extra-bytes layouts it would have to rewrite — are reported by
//! [`RawLasReader::open`] returning `None`, so callers fall back to
//! [`crate::io::las`] (slower, but complete).
//!
//! # Output layout ([`RawLasWriter`])
//! Header, VLRs (minus any LASzip record and the old extra-bytes record) and the
//! point records of the input are kept unchanged, including scale and offset
//! (the coordinates are copied, not recomputed, so nothing is rounded). The
//! point format gains `8 · k` extra bytes per record, described by a
//! `LASF_Spec` record 4 VLR (192-byte descriptors, data type 10 = `double`)
//! appended after the input's own descriptors, so laspy and PDAL see the new
//! dimensions by name.
//!
//! With new coordinates (a rigid transform applied by the caller), the writer
//! is given the output's scale and offset ([`crate::io::las::output_transforms`],
//! the policy the general writer uses), the caller rewrites each record's first
//! 12 bytes, and the writer tracks the integer bounds of what it writes and
//! patches the header's bounds in place when it finishes (the six `f64` from
//! byte 179 of the public header block, LAS 1.4 R15 Table 3, the same in
//! every LAS version).

use crate::io::las::{
    data_type_size, descriptor, is_extra_bytes_vlr, las_error, DESCRIPTOR_LEN, DOUBLE, EXTRA_BYTES_RECORD_ID, EXTRA_BYTES_USER_ID, LASZIP_USER_ID,
};
use crate::math::{Point3, Real};
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufReader, Read, Seek, Write};
use std::path::{Path, PathBuf};

/// [`RawLasWriter`] starts writing its data to disk every this many bytes
/// (`start_writeback`), so the disk works while points are computed and
/// the final sync of a multi-gigabyte output is short.
pub const SYNC_EVERY: u64 = 128 << 20;

/// Starts writing `file`'s dirty pages to disk without waiting for them
/// (Linux `sync_file_range(2)` with `SYNC_FILE_RANGE_WRITE` over the whole
/// file): the pass goes on computing while the disk writes, and the sync in
/// [`RawLasWriter::finish`] waits only for the rest. Elsewhere, a full data
/// sync.
fn start_writeback(file: &File) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: a valid open descriptor; offset 0 and length 0 mean the
        // whole file; the call only schedules I/O on it.
        let rc = unsafe { libc::sync_file_range(file.as_raw_fd(), 0, 0, libc::SYNC_FILE_RANGE_WRITE) };
        if rc == 0 { Ok(()) } else { Err(std::io::Error::last_os_error()) }
    }
    #[cfg(not(target_os = "linux"))]
    {
        file.sync_data()
    }
}

/// Reads an uncompressed LAS file's point records as raw bytes.
#[derive(Debug)]
pub struct RawLasReader {
    file: File,
    header: las::Header,
    path: PathBuf,
    record_len: usize,
    remaining: u64,
    data_start: u64,
    bytes_read: u64,
    scale: [Real; 3],
    offset: [Real; 3],
}

impl RawLasReader {
    /// Opens `path`. Returns `Ok(None)` when the file is valid but not for the
    /// raw path (compressed, or with EVLRs); use [`crate::io::las`] then.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be opened, [`Error::Las`] for an invalid
    /// header or a file shorter than its header's point count says.
    pub fn open(path: &Path) -> Result<Option<RawLasReader>> {
        let file = crate::io::open_input(path)?;
        let mut buffered = BufReader::new(file);
        // The las crate computes the end of the points without overflow checks.
        let raw = las::raw::Header::read_from(&mut buffered).map_err(|e| las_error(path, e))?;
        check_point_count(&raw, path)?;
        buffered.rewind().map_err(|e| Error::io(path, e))?;
        let header = las::Header::new(&mut buffered).map_err(|e| las_error(path, e))?;
        check_transforms(&header, path)?;
        if header.point_format().is_compressed || !header.evlrs().is_empty() {
            return Ok(None);
        }
        let start = buffered.stream_position().map_err(|e| Error::io(path, e))?;
        let mut file = buffered.into_inner();
        file.seek(std::io::SeekFrom::Start(start)).map_err(|e| Error::io(path, e))?;
        let record_len = usize::from(header.point_format().len());
        let n = header.number_of_points();
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        if (n.checked_mul(record_len as u64).and_then(|b| b.checked_add(start))).map_or(true, |end| len < end) {
            return Err(Error::Las {
                path: path.to_path_buf(),
                message: format!(
                    "file is truncated: the header declares {n} points of {record_len} bytes after byte {start}, but the file has {len} bytes"
                ),
            });
        }
        let t = header.transforms();
        Ok(Some(RawLasReader {
            file,
            path: path.to_path_buf(),
            record_len,
            remaining: n,
            data_start: start,
            bytes_read: start,
            scale: [t.x.scale, t.y.scale, t.z.scale],
            offset: [t.x.offset, t.y.offset, t.z.offset],
            header,
        }))
    }

    /// The file's header.
    pub fn header(&self) -> &las::Header {
        &self.header
    }

    /// Bytes per point record.
    pub fn record_len(&self) -> usize {
        self.record_len
    }

    /// Points not read yet.
    pub fn remaining(&self) -> u64 {
        self.remaining
    }

    /// Replaces `buf` with the next (up to) `max_points` raw records and returns
    /// how many were read: 0 at the end.
    ///
    /// # Errors
    /// [`Error::Io`] on a read failure.
    pub fn read_chunk(&mut self, max_points: usize, buf: &mut Vec<u8>) -> Result<usize> {
        let n = (max_points as u64).min(self.remaining) as usize;
        buf.resize(n * self.record_len, 0);
        self.file.read_exact(buf).map_err(|e| Error::io(&self.path, e))?;
        self.remaining -= n as u64;
        self.bytes_read += buf.len() as u64;
        Ok(n)
    }

    /// Reads the `i`-th record (0-based) into `buf` without moving the chunk
    /// position: for strided samples of a file.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] past the last record; [`Error::Io`].
    pub fn read_record_at(&mut self, i: u64, buf: &mut [u8]) -> Result<()> {
        use std::io::SeekFrom;
        let n = self.header.number_of_points();
        if i >= n || buf.len() != self.record_len {
            return Err(Error::invalid("record index", i, format!("the file has {n} records of {} bytes", self.record_len)));
        }
        let resume = self.file.stream_position().map_err(|e| Error::io(&self.path, e))?;
        self.file.seek(SeekFrom::Start(self.data_start + i * self.record_len as u64)).map_err(|e| Error::io(&self.path, e))?;
        self.file.read_exact(buf).map_err(|e| Error::io(&self.path, e))?;
        self.file.seek(SeekFrom::Start(resume)).map_err(|e| Error::io(&self.path, e))?;
        self.bytes_read += buf.len() as u64;
        Ok(())
    }

    /// Bytes read from the file so far: the header and VLRs (counted as the
    /// offset to the point data) and every record read.
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    /// A decoder of world `x, y, z` from this file's records.
    pub fn decoder(&self) -> XyzDecoder {
        XyzDecoder { scale: self.scale, offset: self.offset, record_len: self.record_len }
    }
}

/// Refuses a raw header whose point count times its record length overflows
/// (the `las` crate computes the end of the points without overflow checks).
///
/// # Errors
/// [`Error::Las`] naming `path` and the counts.
pub fn check_point_count(raw: &las::raw::Header, path: &Path) -> Result<()> {
    let counts = [u64::from(raw.number_of_point_records), raw.large_file.map_or(0, |l| l.number_of_point_records)];
    if counts.iter().any(|&n| n.checked_mul(u64::from(raw.point_data_record_length)).and_then(|b| b.checked_add(u64::from(raw.offset_to_point_data))).is_none()) {
        return Err(Error::Las { path: path.to_path_buf(), message: format!("header point count {counts:?} × record length {} overflows", raw.point_data_record_length) });
    }
    Ok(())
}

/// Refuses a header whose scale or offset cannot place a point: a scale that
/// is zero or not finite, an offset that is not finite.
///
/// # Errors
/// [`Error::Las`] naming `path`, the axis and the value.
pub fn check_transforms(header: &las::Header, path: &Path) -> Result<()> {
    let t = header.transforms();
    for (axis, t) in [("x", t.x), ("y", t.y), ("z", t.z)] {
        if !(t.scale.is_finite() && t.scale != 0.0 && t.offset.is_finite()) {
            return Err(Error::Las {
                path: path.to_path_buf(),
                message: format!("header {axis} scale {} / offset {}: the scale must be finite and non-zero, the offset finite", t.scale, t.offset),
            });
        }
    }
    Ok(())
}

/// Decodes world coordinates from raw point records.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XyzDecoder {
    scale: [Real; 3],
    offset: [Real; 3],
    record_len: usize,
}

impl XyzDecoder {
    /// The decoder of records in `header`'s (uncompressed) point format.
    pub fn for_header(header: &las::Header) -> XyzDecoder {
        let t = header.transforms();
        XyzDecoder {
            scale: [t.x.scale, t.y.scale, t.z.scale],
            offset: [t.x.offset, t.y.offset, t.z.offset],
            record_len: usize::from(header.point_format().len()),
        }
    }

    /// Bytes per record.
    pub fn record_len(&self) -> usize {
        self.record_len
    }

    /// The world point of one record (`record.len() ≥ 12`).
    #[inline]
    pub fn xyz(&self, record: &[u8]) -> Point3 {
        let int = |k: usize| i32::from_le_bytes([record[4 * k], record[4 * k + 1], record[4 * k + 2], record[4 * k + 3]]);
        Point3::new(
            Real::from(int(0)) * self.scale[0] + self.offset[0],
            Real::from(int(1)) * self.scale[1] + self.offset[1],
            Real::from(int(2)) * self.scale[2] + self.offset[2],
        )
    }

    /// Appends the world points of every record in `records` to `out`.
    pub fn decode_all(&self, records: &[u8], out: &mut Vec<Point3>) {
        out.extend(records.chunks_exact(self.record_len).map(|r| self.xyz(r)));
    }
}

/// Writes raw point records of an input file with `f64` extra bytes appended
/// (module doc), to a temporary sibling renamed into place by
/// [`RawLasWriter::finish`] (a character device is written in place,
/// [`Staged`](crate::io::output::Staged)); dropped unfinished, it removes the
/// temporary.
#[derive(Debug)]
pub struct RawLasWriter {
    file: Option<std::io::BufWriter<File>>,
    staged: crate::io::output::Staged,
    path: PathBuf,
    record_len: usize,
    expected: u64,
    written: u64,
    unsynced: u64,
    requantized: Option<Requantized>,
}

/// New coordinates: the output's scale and offset and the integer bounds of
/// the records written so far.
#[derive(Debug)]
struct Requantized {
    transforms: las::Vector<las::Transform>,
    lo: [i32; 3],
    hi: [i32; 3],
}

/// Byte offset of Max X in the public header block (LAS 1.4 R15 Table 3),
/// followed by Min X, Max Y, Min Y, Max Z, Min Z.
const BOUNDS_OFFSET: u64 = 179;

impl RawLasWriter {
    /// Starts `path` with the layout of `input` plus one `double` per
    /// `(name, description)` in `dims`, expecting exactly `input`'s point count.
    /// With `transforms`, records carry new coordinates under that scale and
    /// offset (module doc). Returns `Ok(None)` when the input's extra-bytes
    /// layout needs the general writer (a name already present, bytes the
    /// descriptors do not cover).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad name, [`Error::Las`]/[`Error::Io`].
    pub fn create(
        path: &Path,
        input: &las::Header,
        dims: &[(&str, &str)],
        transforms: Option<las::Vector<las::Transform>>,
    ) -> Result<Option<RawLasWriter>> {
        let mut records: Vec<u8> = Vec::new();
        let mut described = 0usize;
        let mut names = Vec::new();
        if let Some(v) = input.all_vlrs().find(|v| is_extra_bytes_vlr(v)) {
            for d in v.data.chunks(DESCRIPTOR_LEN) {
                let size = match (d.len() == DESCRIPTOR_LEN).then(|| data_type_size(d[2], d[3])).flatten() {
                    Some(s) => s,
                    None => return Ok(None),
                };
                described += size;
                let end = d[4..36].iter().position(|&b| b == 0).unwrap_or(32);
                names.push(String::from_utf8_lossy(&d[4..4 + end]).into_owned());
            }
            records.extend_from_slice(&v.data);
        }
        let input_extra = usize::from(input.point_format().extra_bytes);
        if described != input_extra {
            return Ok(None);
        }
        for (name, description) in dims {
            if name.is_empty() || name.len() > 32 || !name.is_ascii() {
                return Err(Error::invalid("extra dimension name", format!("'{name}'"), "must be 1–32 ASCII characters"));
            }
            if names.iter().any(|n| n == name) {
                return Ok(None);
            }
            records.extend(descriptor(DOUBLE, 0, name, description));
        }
        let mut builder = las::Builder::from(input.clone());
        builder.point_format.extra_bytes = (input_extra + 8 * dims.len()) as u16;
        builder.point_format.is_compressed = false;
        builder.generating_software = format!("tunnelscan {}", env!("CARGO_PKG_VERSION"));
        builder.point_padding.clear();
        builder.vlrs.retain(|v| !is_extra_bytes_vlr(v) && v.user_id != LASZIP_USER_ID);
        builder.vlrs.push(las::Vlr {
            user_id: EXTRA_BYTES_USER_ID.to_string(),
            record_id: EXTRA_BYTES_RECORD_ID,
            description: "Extra Bytes Record".to_string(),
            data: records,
        });
        let mut header = builder.into_header().map_err(|e| las_error(path, e))?;
        if let Some(t) = transforms {
            header = with_transforms(header, &t).map_err(|e| las_error(path, e))?;
        }
        let record_len = usize::from(header.point_format().len());
        let staged = crate::io::output::Staged::new(path);
        let file = staged.create().map_err(|e| Error::io(&staged.file, e))?;
        let mut file = std::io::BufWriter::with_capacity(1 << 22, file);
        if let Err(e) = header.write_to(&mut file) {
            drop(file);
            staged.discard();
            return Err(las_error(path, e));
        }
        let requantized = transforms.map(|transforms| Requantized { transforms, lo: [i32::MAX; 3], hi: [i32::MIN; 3] });
        Ok(Some(RawLasWriter {
            file: Some(file),
            staged,
            path: path.to_path_buf(),
            record_len,
            expected: input.number_of_points(),
            written: 0,
            unsynced: 0,
            requantized,
        }))
    }

    /// The output's scale and offset: the input's, or those given to
    /// [`RawLasWriter::create`].
    pub fn transforms(&self, input: &las::Header) -> las::Vector<las::Transform> {
        self.requantized.as_ref().map_or(*input.transforms(), |r| r.transforms)
    }

    /// Bytes per output record.
    pub fn record_len(&self) -> usize {
        self.record_len
    }

    /// Appends complete output records (`bytes.len()` a multiple of
    /// [`RawLasWriter::record_len`]).
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::InvalidParameter`] for a partial record.
    pub fn write_records(&mut self, bytes: &[u8]) -> Result<()> {
        if bytes.len() % self.record_len != 0 {
            return Err(Error::invalid("record bytes", bytes.len(), format!("not a multiple of the record length {}", self.record_len)));
        }
        let f = self.file.as_mut().ok_or_else(|| Error::invalid("LAS writer", self.path.display(), "is closed"))?;
        if let Some(r) = self.requantized.as_mut() {
            for rec in bytes.chunks_exact(self.record_len) {
                for k in 0..3 {
                    let n = i32::from_le_bytes([rec[4 * k], rec[4 * k + 1], rec[4 * k + 2], rec[4 * k + 3]]);
                    r.lo[k] = r.lo[k].min(n);
                    r.hi[k] = r.hi[k].max(n);
                }
            }
        }
        f.write_all(bytes).map_err(|e| Error::io(&self.path, e))?;
        self.written += (bytes.len() / self.record_len) as u64;
        self.unsynced += bytes.len() as u64;
        if self.unsynced >= SYNC_EVERY && !self.staged.device {
            f.flush().map_err(|e| Error::io(&self.path, e))?;
            start_writeback(f.get_ref()).map_err(|e| Error::io(&self.path, e))?;
            self.unsynced = 0;
        }
        Ok(())
    }

    /// Flushes, syncs (or leaves that to an open
    /// [`SyncBatch`](crate::io::SyncBatch)) and renames into place; returns the
    /// points written.
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::InvalidParameter`] if the count differs from
    /// the input header's (the header would lie).
    pub fn finish(mut self) -> Result<u64> {
        let f = self.file.take().ok_or_else(|| Error::invalid("LAS writer", self.path.display(), "is closed"))?;
        let result = (|| {
            if self.written != self.expected {
                return Err(Error::invalid("points written", self.written, format!("the header declares {}", self.expected)));
            }
            let mut file = f.into_inner().map_err(|e| Error::io(&self.path, e.into_error()))?;
            if let Some(r) = &self.requantized {
                file.seek(std::io::SeekFrom::Start(BOUNDS_OFFSET)).map_err(|e| Error::io(&self.path, e))?;
                file.write_all(&bounds_bytes(r)).map_err(|e| Error::io(&self.path, e))?;
            }
            if self.staged.sync_here() {
                file.sync_all().map_err(|e| Error::io(&self.path, e))?;
            }
            self.staged.commit()
        })();
        if result.is_err() {
            self.staged.discard();
        }
        result.map(|()| self.written)
    }
}

/// `header` with the scale and offset `t` and provisional bounds at the
/// offsets (the `las` crate keeps bounds private and refuses to write bounds
/// its transforms cannot represent; [`RawLasWriter::finish`] writes the real
/// ones).
fn with_transforms(header: las::Header, t: &las::Vector<las::Transform>) -> las::Result<las::Header> {
    let (vlrs, evlrs, format) = (header.vlrs().clone(), header.evlrs().clone(), *header.point_format());
    let mut raw = header.into_raw()?;
    (raw.x_scale_factor, raw.y_scale_factor, raw.z_scale_factor) = (t.x.scale, t.y.scale, t.z.scale);
    (raw.x_offset, raw.y_offset, raw.z_offset) = (t.x.offset, t.y.offset, t.z.offset);
    (raw.min_x, raw.max_x, raw.min_y, raw.max_y, raw.min_z, raw.max_z) = (t.x.offset, t.x.offset, t.y.offset, t.y.offset, t.z.offset, t.z.offset);
    let mut builder = las::Builder::new(raw)?;
    (builder.vlrs, builder.evlrs, builder.point_format) = (vlrs, evlrs, format);
    builder.into_header()
}

/// The header's six bounds (Max X, Min X, Max Y, Min Y, Max Z, Min Z) of the
/// records written, in world units; zeros when none were.
fn bounds_bytes(r: &Requantized) -> Vec<u8> {
    let t = [r.transforms.x, r.transforms.y, r.transforms.z];
    let world = |n: i32, k: usize| if r.lo[k] > r.hi[k] { 0.0 } else { Real::from(n) * t[k].scale + t[k].offset };
    (0..3).flat_map(|k| [world(r.hi[k], k), world(r.lo[k], k)]).flat_map(Real::to_le_bytes).collect()
}

impl Drop for RawLasWriter {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            self.staged.discard();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(name: &str) -> Option<PathBuf> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/pdal").join(name);
        if p.exists() {
            Some(p)
        } else {
            // Under CI (.ci/test sets TUNNELSCAN_TEST_DATA=required) nothing skips.
            assert!(std::env::var("TUNNELSCAN_TEST_DATA").map_or(true, |v| v != "required"), "{} not found", p.display());
            eprintln!("skipping: {} not found", p.display());
            None
        }
    }

    #[test]
    fn raw_xyz_matches_the_las_crate_on_real_files() {
        for name in ["las_autzen_trim.las", "las_simple.las", "las_100-points.las"] {
            let Some(path) = data(name) else { return };
            let mut raw = RawLasReader::open(&path).unwrap().expect("uncompressed LAS takes the raw path");
            let dec = raw.decoder();
            let mut buf = Vec::new();
            let mut xyz = Vec::new();
            while raw.read_chunk(10_000, &mut buf).unwrap() > 0 {
                dec.decode_all(&buf, &mut xyz);
            }
            let mut reader = las::Reader::from_path(&path).unwrap();
            let reference: Vec<las::Point> = reader.read_all().unwrap().points().map(|p| p.unwrap()).collect();
            assert_eq!(xyz.len(), reference.len(), "{name}");
            for (a, b) in xyz.iter().zip(&reference) {
                assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9 && (a.z - b.z).abs() < 1e-9, "{name}");
            }
        }
    }

    #[test]
    fn laz_is_left_to_the_general_reader() {
        let Some(path) = data("laz_autzen_trim.laz") else { return };
        assert!(RawLasReader::open(&path).unwrap().is_none());
    }

    #[test]
    fn unfinished_writer_leaves_nothing() {
        let Some(path) = data("las_simple.las") else { return };
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("o.las");
        let raw = RawLasReader::open(&path).unwrap().unwrap();
        let w = RawLasWriter::create(&out, raw.header(), &[("Station", "m")], None).unwrap().unwrap();
        drop(w);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
