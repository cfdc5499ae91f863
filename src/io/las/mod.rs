//! LAS/LAZ point clouds through the `las` crate (0.11): a streaming reader, a
//! writer that never leaves a partial file, and `f64` extra-bytes dimensions.
//! The scan→BIM transform of paper §3.1 (eq. 8 and the rotation of eq. 7) is
//! applied to every point by the scan pass ([`crate::scan`]) through them.
//!
//! # What is preserved
//! The scan pass copies every point record byte for byte (intensity,
//! returns, classification and all flags, scan angle, user data, point source
//! id, GPS time, colour, NIR, waveform packet, extra bytes) and rewrites only
//! its `X, Y, Z` integers; it works on the raw records because the `las`
//! crate's decoded [`las::Point`] is not lossless (classification 12 becomes
//! the overlap flag in point formats 6–10). Any command that adds dimensions to
//! a cloud can do the same: [`LasReader::read_records`] then
//! [`LasWriter::write_record`] (new `x, y, z`, extra values). The header keeps
//! the version, point
//! format, GPS time type, GUID, file source id, system identifier, date and every
//! VLR/EVLR (the `las` crate sets the WKT bit of the global encoding, which
//! LAS 1.4 requires with formats 6–10; CRS records are copied as they are: after a scan→BIM transform the
//! points are in the BIM's frame, so re-assign the CRS if that frame differs).
//! The LASzip record is rebuilt, and the output is compressed when its name ends
//! in `.laz`.
//!
//! # LAZ
//! Through the `las` crate's `laz-parallel` feature (the `laz` crate's
//! `ParLasZipDecompressor`/`ParLasZipCompressor`): LASzip chunks are
//! independent, so [`LasReader`] decompresses [`LAZ_BATCH_POINTS`] (about ten
//! chunks) at a time on all cores and hands them out in the chunks asked for,
//! and [`LasWriter`] hands the compressor as many at a time.
//!
//! # Scale and offset (DESIGN.md)
//! Output keeps the input's scale per axis unless it is coarser than
//! [`LasWriterOptions::finest_scale`] (0.1 mm), which is then used instead, so a
//! transformed point is rounded by at most 0.05 mm. Offsets are the centre of the
//! expected output bounds rounded to whole metres, so georeferenced coordinates
//! (x ≈ 500 000 m) keep their resolution. If the span does not fit the 32-bit
//! integers at that scale, the scale is coarsened by powers of ten, never beyond
//! the coarser of the input scale and `finest_scale`.
//!
//! # Extra bytes
//! [`LasWriterOptions::extra_dimensions`] adds named `double` dimensions
//! (LAS 1.4 R15 §2.5.2, data type 10) after any extra bytes the input already
//! has, and describes them in the `LASF_Spec` record 4 VLR (192 bytes per
//! field), so laspy and PDAL see them by name. A dimension whose name already
//! exists as a `double` in the input is overwritten in place. Input extra bytes
//! without a description are described as undocumented bytes (data type 0) so
//! the offsets of the new fields stay right.

pub mod copc;
pub mod raw;

use crate::math::{Point3, Real};
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Points per chunk the writer buffers (and the reader's default request).
pub const CHUNK_POINTS: usize = 65_536;
/// Points decompressed (LAZ in) or compressed (LAZ out) per batch: about ten
/// LASzip chunks of the usual 50 000 points, which the `laz` crate's parallel
/// (de)compressor spreads over the cores. Batches of fewer points than a
/// chunk, like [`CHUNK_POINTS`], leave it one chunk at a time on one core.
pub const LAZ_BATCH_POINTS: usize = 1 << 19;

pub(crate) const EXTRA_BYTES_USER_ID: &str = "LASF_Spec";
pub(crate) const EXTRA_BYTES_RECORD_ID: u16 = 4;
pub(crate) const DESCRIPTOR_LEN: usize = 192;
pub(crate) const DOUBLE: u8 = 10;
pub(crate) const LASZIP_USER_ID: &str = "laszip encoded";
const LASZIP_RECORD_ID: u16 = 22204;

pub(crate) fn las_error(path: &Path, e: las::Error) -> Error {
    Error::Las { path: path.to_path_buf(), message: e.to_string() }
}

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
    /// [`Error::Io`] if the file cannot be opened, [`Error::Las`] if its header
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
    /// [`Error::Las`] for a truncated or corrupt point record.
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
    /// the file. Unlike [`LasReader::read_chunk`], nothing is reinterpreted, so
    /// records copied through [`LasWriter::write_record`] stay byte-identical
    /// (the `las` crate's [`las::Point`] folds classification 12 into the
    /// overlap flag, for instance).
    ///
    /// # Errors
    /// [`Error::Las`] for a truncated or corrupt point record.
    pub fn read_records(&mut self, max: usize) -> Result<&las::PointData> {
        self.next_records(max)
    }
}

/// The 32-bit integer of coordinate `v` under `t` (`((v − offset) / scale)`
/// rounded half away from zero, as the `las` crate's `Transform::inverse`),
/// or `None` when it is not finite or out of range.
pub(crate) fn quantize(v: Real, t: &las::Transform) -> Option<i32> {
    let x = (v - t.offset) / t.scale;
    // `f64::round` is a libm call on baseline x86-64 (no SSE4.1), once per
    // coordinate of a transformed scan: truncate and correct instead, exact
    // below 2³¹ (the cast truncates, the remainder is exact).
    if !(x.abs() < Real::from(i32::MAX)) {
        return None;
    }
    let whole = x as i64;
    let r = x - whole as Real;
    let n = whole + i64::from(r >= 0.5) - i64::from(r <= -0.5);
    (n.abs() < i64::from(i32::MAX)).then_some(n as i32)
}

/// One described extra-bytes field of a point record.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraBytesField {
    /// The field's name (`""` for undocumented bytes).
    pub name: String,
    /// Its description.
    pub description: String,
    /// LAS data type (0 undocumented, 1–10 scalars, 10 = `double`, 11–30 arrays).
    pub data_type: u8,
    /// Byte offset within the point's extra bytes.
    pub offset: usize,
    /// Size in bytes.
    pub size: usize,
}

impl ExtraBytesField {
    /// The field's value in `point` when it is a `double` (data type 10).
    pub fn read_f64(&self, point: &las::Point) -> Option<Real> {
        if self.data_type != DOUBLE {
            return None;
        }
        let bytes = point.extra_bytes.get(self.offset..self.offset + 8)?;
        Some(Real::from_le_bytes(bytes.try_into().ok()?))
    }
}

/// Size of a LAS extra-bytes data type; `options` is the byte count of type 0.
pub(crate) fn data_type_size(data_type: u8, options: u8) -> Option<usize> {
    const BASE: [usize; 10] = [1, 1, 2, 2, 4, 4, 8, 8, 4, 8];
    match data_type {
        0 => Some(usize::from(options)),
        1..=10 => Some(BASE[usize::from(data_type - 1)]),
        11..=20 => Some(2 * BASE[usize::from(data_type - 11)]),
        21..=30 => Some(3 * BASE[usize::from(data_type - 21)]),
        _ => None,
    }
}

pub(crate) fn is_extra_bytes_vlr(v: &las::Vlr) -> bool {
    v.user_id == EXTRA_BYTES_USER_ID && v.record_id == EXTRA_BYTES_RECORD_ID
}

fn c_string(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// The fields described by the header's extra-bytes VLR, with their offsets.
///
/// # Errors
/// [`Error::Las`] (labelled `path`) when the record is malformed or describes
/// more bytes than the points carry.
pub fn extra_bytes_fields(header: &las::Header, path: &Path) -> Result<Vec<ExtraBytesField>> {
    Ok(parse_descriptors(header, path)?.into_iter().map(|(f, _)| f).collect())
}

/// Fields with their raw 192-byte descriptors.
fn parse_descriptors(header: &las::Header, path: &Path) -> Result<Vec<(ExtraBytesField, Vec<u8>)>> {
    let bad = |message: String| Error::Las { path: path.to_path_buf(), message };
    let Some(vlr) = header.all_vlrs().find(|v| is_extra_bytes_vlr(v)) else { return Ok(Vec::new()) };
    if vlr.data.len() % DESCRIPTOR_LEN != 0 {
        return Err(bad(format!("extra-bytes VLR has {} bytes, not a multiple of 192", vlr.data.len())));
    }
    let mut offset = 0;
    let mut fields = Vec::new();
    for d in vlr.data.chunks_exact(DESCRIPTOR_LEN) {
        let size = data_type_size(d[2], d[3]).ok_or_else(|| bad(format!("extra-bytes data type {} is unknown", d[2])))?;
        fields.push((
            ExtraBytesField { name: c_string(&d[4..36]), description: c_string(&d[160..192]), data_type: d[2], offset, size },
            d.to_vec(),
        ));
        offset += size;
    }
    let available = usize::from(header.point_format().extra_bytes);
    if offset > available {
        return Err(bad(format!("extra-bytes VLR describes {offset} bytes but each point has {available}")));
    }
    Ok(fields)
}

/// A 192-byte extra-bytes descriptor.
pub(crate) fn descriptor(data_type: u8, options: u8, name: &str, description: &str) -> Vec<u8> {
    let mut d = vec![0u8; DESCRIPTOR_LEN];
    d[2] = data_type;
    d[3] = options;
    let n = name.len().min(32);
    d[4..4 + n].copy_from_slice(&name.as_bytes()[..n]);
    let desc: Vec<u8> = description.bytes().filter(u8::is_ascii).take(32).collect();
    d[160..160 + desc.len()].copy_from_slice(&desc);
    d
}

/// A named `double` dimension to add to every written point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExtraDimension {
    /// Name as tools show it (ASCII, 1–32 bytes), e.g. `"Station"`.
    pub name: String,
    /// Free text, up to 32 ASCII bytes (longer text is cut), e.g. `"chainage (m)"`.
    pub description: String,
}

impl ExtraDimension {
    /// A dimension with a name and description.
    pub fn new(name: impl Into<String>, description: impl Into<String>) -> Self {
        ExtraDimension { name: name.into(), description: description.into() }
    }
}

/// How [`LasWriter::create`] lays out the output.
#[derive(Debug, Clone, PartialEq)]
pub struct LasWriterOptions {
    /// `double` dimensions appended to every point, in this order; values are
    /// passed to [`LasWriter::write`].
    pub extra_dimensions: Vec<ExtraDimension>,
    /// Expected bounds `(min, max)` of the points to write, used to place the
    /// offsets; `None` uses the template header's bounds. A point outside the
    /// representable range is refused by [`LasWriter::write`].
    pub bounds: Option<(Point3, Point3)>,
    /// The coarsest scale kept from the input, metres (default 1e-4).
    pub finest_scale: Real,
    /// Compress as LAZ; `None` decides from the extension (`.laz`).
    pub compress: Option<bool>,
}

impl Default for LasWriterOptions {
    fn default() -> Self {
        LasWriterOptions { extra_dimensions: Vec::new(), bounds: None, finest_scale: 1e-4, compress: None }
    }
}

/// Scale and offset per axis under the DESIGN.md policy (module docs).
///
/// # Errors
/// [`Error::InvalidParameter`] when `finest_scale` is not finite and `> 0`, or
/// the bounds do not fit 32-bit integers even at the coarsest allowed scale.
pub fn output_transforms(
    input: &las::Vector<las::Transform>,
    bounds: Option<(Point3, Point3)>,
    finest_scale: Real,
) -> Result<las::Vector<las::Transform>> {
    if !(finest_scale.is_finite() && finest_scale > 0.0) {
        return Err(Error::invalid("finest_scale", finest_scale, "must be finite and > 0 (metres)"));
    }
    let valid = bounds.filter(|(lo, hi)| {
        crate::math::all_finite(lo.coords.as_slice()) && crate::math::all_finite(hi.coords.as_slice())
            && (0..3).all(|k| lo[k] <= hi[k])
    });
    let axis = |t: &las::Transform, k: usize, name: &str| -> Result<las::Transform> {
        let input_scale = if t.scale.is_finite() && t.scale > 0.0 { t.scale } else { finest_scale };
        let mut scale = input_scale.min(finest_scale);
        let coarsest = input_scale.max(finest_scale);
        let Some((lo, hi)) = valid else {
            let offset = if t.offset.is_finite() { t.offset } else { 0.0 };
            return Ok(las::Transform { scale, offset });
        };
        let offset = (0.5 * (lo[k] + hi[k])).round();
        let reach = (hi[k] - offset).abs().max((lo[k] - offset).abs());
        let limit = Real::from(i32::MAX) - 1.0;
        while reach / scale > limit {
            if scale * 10.0 > coarsest * (1.0 + 1e-9) {
                return Err(Error::invalid(
                    format!("{name} range"),
                    format!("{} .. {}", lo[k], hi[k]),
                    format!("does not fit 32-bit LAS integers at scale {coarsest} about offset {offset}"),
                ));
            }
            scale *= 10.0;
        }
        Ok(las::Transform { scale, offset })
    };
    Ok(las::Vector { x: axis(&input.x, 0, "x")?, y: axis(&input.y, 1, "y")?, z: axis(&input.z, 2, "z")? })
}

/// What the `las` writer writes into: the temporary file, buffered, with a
/// way to sync it. A trait so the tests can put a failing stream under the
/// writer.
trait Target: Write + Seek + Send {
    /// Flushes the buffer and syncs the file to disk.
    fn sync(&mut self) -> std::io::Result<()>;
}

impl Target for BufWriter<File> {
    fn sync(&mut self) -> std::io::Result<()> {
        self.flush()?;
        self.get_ref().sync_all()
    }
}

/// The `las` writer's stream: the [`Target`] until the output is abandoned,
/// then nothing (a null stream that keeps a position), so the `las` writer can
/// then be closed without I/O errors: its `Drop` panics on a failed close
/// (las 0.11, `Writer::drop`). The target is shared with [`LasWriter`], which
/// takes it out (closing the file) when it abandons the output and to sync it
/// when it finishes.
struct Sink {
    target: Arc<Mutex<Option<Box<dyn Target>>>>,
    /// The stream position, followed through writes and seeks so the null
    /// stream answers seeks as the file did.
    pos: u64,
    /// The end of the stream.
    end: u64,
}

impl Sink {
    fn target(&self) -> std::sync::MutexGuard<'_, Option<Box<dyn Target>>> {
        self.target.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = match self.target().as_mut() {
            Some(t) => t.write(buf)?,
            None => buf.len(),
        };
        self.pos += n as u64;
        self.end = self.end.max(self.pos);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.target().as_mut() {
            Some(t) => t.flush(),
            None => Ok(()),
        }
    }
}

impl Seek for Sink {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        let at = match self.target().as_mut() {
            Some(t) => t.seek(pos)?,
            None => {
                let base = match pos {
                    SeekFrom::Start(n) => Some(n),
                    SeekFrom::Current(d) => self.pos.checked_add_signed(d),
                    SeekFrom::End(d) => self.end.checked_add_signed(d),
                };
                base.ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "seek before the start"))?
            }
        };
        self.pos = at;
        self.end = self.end.max(at);
        Ok(at)
    }
}

/// A LAS/LAZ writer that writes to a hidden temporary sibling of the target
/// ([`crate::io::temp_path`]) and renames it into place in [`LasWriter::finish`]
/// (a character device such as `/dev/null` is written in place,
/// [`Staged`](crate::io::output::Staged)).
/// Dropped without `finish` (or after an error), it removes the temporary file
/// and leaves the target untouched.
pub struct LasWriter {
    writer: Option<las::Writer<Sink>>,
    /// The temporary file under the writer's [`Sink`].
    target: Arc<Mutex<Option<Box<dyn Target>>>>,
    staged: crate::io::output::Staged,
    path: PathBuf,
    transforms: las::Vector<las::Transform>,
    /// The output's point format, uncompressed (the record layout).
    format: las::point::Format,
    input_extra: usize,
    output_extra: usize,
    /// Bytes of a record before its extra bytes.
    base_len: usize,
    slots: Vec<usize>,
    /// Encoded output records not yet handed to the `las` writer.
    buffer: Vec<u8>,
    buffered: usize,
    /// Records per hand-over: [`LAZ_BATCH_POINTS`] when compressing, so the
    /// parallel compressor gets whole chunks to share out, else [`CHUNK_POINTS`].
    batch: usize,
    written: u64,
}

impl std::fmt::Debug for LasWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LasWriter").field("path", &self.path).field("written", &self.written).finish()
    }
}

impl LasWriter {
    /// Starts writing `path` with the layout of `template` (usually the input's
    /// header), the scale/offset policy and the extra dimensions of `options`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an extra dimension name that is empty,
    /// longer than 32 bytes, not ASCII, repeated, or already present in the
    /// input with a type other than `double`, or too many extra bytes;
    /// [`Error::Io`]/[`Error::Las`] if the file cannot be created.
    pub fn create(path: &Path, template: &las::Header, options: &LasWriterOptions) -> Result<LasWriter> {
        LasWriter::create_on(path, template, options, |staged| {
            let file = staged.create()?;
            Ok(Box::new(BufWriter::with_capacity(1 << 20, file)))
        })
    }

    /// [`LasWriter::create`] writing into the stream `open` makes of the
    /// temporary path.
    fn create_on(
        path: &Path,
        template: &las::Header,
        options: &LasWriterOptions,
        open: impl FnOnce(&crate::io::output::Staged) -> std::io::Result<Box<dyn Target>>,
    ) -> Result<LasWriter> {
        let transforms = output_transforms(template.transforms(), options.bounds.or_else(|| header_bounds(template)), options.finest_scale)?;
        let existing = parse_descriptors(template, path)?;
        let input_extra = usize::from(template.point_format().extra_bytes);
        let described: usize = existing.iter().map(|(f, _)| f.size).sum();
        let mut records: Vec<Vec<u8>> = existing.iter().map(|(_, raw)| raw.clone()).collect();
        let mut rest = input_extra - described;
        while rest > 0 {
            let n = rest.min(255);
            records.push(descriptor(0, n as u8, "", "undocumented extra bytes"));
            rest -= n;
        }
        let mut slots = Vec::with_capacity(options.extra_dimensions.len());
        let mut output_extra = input_extra;
        for (i, dim) in options.extra_dimensions.iter().enumerate() {
            let name = &dim.name;
            if name.is_empty() || name.len() > 32 || !name.is_ascii() || name.contains('\0') {
                return Err(Error::invalid("extra dimension name", format!("'{name}'"), "must be 1–32 ASCII characters"));
            }
            if options.extra_dimensions[..i].iter().any(|d| &d.name == name) {
                return Err(Error::invalid("extra dimension name", format!("'{name}'"), "is listed twice"));
            }
            match existing.iter().find(|(f, _)| &f.name == name) {
                Some((f, _)) if f.data_type == DOUBLE => slots.push(f.offset),
                Some((f, _)) => {
                    return Err(Error::invalid(
                        "extra dimension name",
                        format!("'{name}'"),
                        format!("exists in the input with LAS data type {} (not double)", f.data_type),
                    ))
                }
                None => {
                    slots.push(output_extra);
                    output_extra += 8;
                    records.push(descriptor(DOUBLE, 0, name, &dim.description));
                }
            }
        }
        let record_len = usize::from(template.point_format().len()) - input_extra + output_extra;
        if record_len > usize::from(u16::MAX) {
            return Err(Error::invalid("extra dimensions", options.extra_dimensions.len(), "make the point record longer than 65535 bytes"));
        }
        let compress = options.compress.unwrap_or_else(|| {
            path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("laz"))
        });
        let mut builder = las::Builder::from(template.clone());
        builder.point_format.extra_bytes = output_extra as u16;
        builder.point_format.is_compressed = compress;
        builder.transforms = transforms;
        builder.generating_software = format!("tunnelscan {}", env!("CARGO_PKG_VERSION"));
        builder.point_padding.clear();
        let keep = |v: &las::Vlr| !is_extra_bytes_vlr(v) && (v.user_id != LASZIP_USER_ID || v.record_id != LASZIP_RECORD_ID);
        builder.vlrs.retain(keep);
        builder.evlrs.retain(keep);
        if !records.is_empty() {
            builder.vlrs.push(las::Vlr {
                user_id: EXTRA_BYTES_USER_ID.to_string(),
                record_id: EXTRA_BYTES_RECORD_ID,
                description: "Extra Bytes Record".to_string(),
                data: records.concat(),
            });
        }
        let header = builder.into_header().map_err(|e| las_error(path, e))?;
        let mut format = *header.point_format();
        format.is_compressed = false;
        let batch = if compress { LAZ_BATCH_POINTS } else { CHUNK_POINTS };
        let staged = crate::io::output::Staged::new(path);
        let target = open(&staged).map_err(|e| Error::io(&staged.file, e))?;
        let target = Arc::new(Mutex::new(Some(target)));
        let sink = Sink { target: Arc::clone(&target), pos: 0, end: 0 };
        let writer = match las::Writer::new(sink, header) {
            Ok(w) => w,
            Err(e) => {
                // The `las` writer was never built, so nothing can panic: close and remove.
                drop(target.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take());
                staged.discard();
                return Err(las_error(path, e));
            }
        };
        Ok(LasWriter {
            writer: Some(writer),
            target,
            staged,
            path: path.to_path_buf(),
            transforms,
            format,
            input_extra,
            output_extra,
            base_len: record_len - output_extra,
            slots,
            buffer: Vec::with_capacity(batch * record_len),
            buffered: 0,
            batch,
            written: 0,
        })
    }

    /// The output's scale and offset per axis.
    pub fn transforms(&self) -> &las::Vector<las::Transform> {
        &self.transforms
    }

    /// Writes one decoded point; `extra` holds one value per
    /// [`LasWriterOptions::extra_dimensions`], in order. The point's own
    /// attributes must match the template's point format. The `las` crate's
    /// decoding is not lossless (see [`LasReader::read_records`]); to copy
    /// records exactly, use [`LasWriter::write_record`].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a wrong number of extra values, a
    /// non-finite coordinate or one outside the representable range, or a point
    /// whose attributes do not match the format; [`Error::Las`]/[`Error::Io`]
    /// from the writer. After an error the output is abandoned.
    pub fn write(&mut self, mut point: las::Point, extra: &[Real]) -> Result<()> {
        let index = self.written;
        if extra.len() != self.slots.len() {
            return Err(Error::invalid(
                "extra values",
                extra.len(),
                format!("point {index} needs one value per extra dimension ({})", self.slots.len()),
            ));
        }
        let t = &self.transforms;
        for (v, tr, axis) in [(point.x, &t.x, "x"), (point.y, &t.y, "y"), (point.z, &t.z, "z")] {
            if quantize(v, tr).is_none() {
                return Err(unrepresentable(axis, index, v, tr));
            }
        }
        if point.extra_bytes.len() != self.input_extra {
            return Err(Error::invalid(
                format!("extra bytes of point {index}"),
                point.extra_bytes.len(),
                format!("the template's points carry {}", self.input_extra),
            ));
        }
        point.extra_bytes.resize(self.output_extra, 0);
        for (&slot, v) in self.slots.iter().zip(extra) {
            point.extra_bytes[slot..slot + 8].copy_from_slice(&v.to_le_bytes());
        }
        self.check_open()?;
        if !point.matches(&self.format) {
            return Err(Error::invalid(
                format!("attributes of point {index}"),
                format!("{point:?}"),
                format!("do not match point format {}", self.format),
            ));
        }
        let raw = point.into_raw(&self.transforms).map_err(|e| las_error(&self.path, e))?;
        raw.write_to(&mut self.buffer, &self.format).map_err(|e| las_error(&self.path, e))?;
        self.record_done()
    }

    /// Writes one point record exactly as read by [`LasReader::read_records`]
    /// from a file with the template's point format, with its `X, Y, Z` set
    /// from `xyz` (quantized with [`LasWriter::transforms`]) and `extra`
    /// holding one value per [`LasWriterOptions::extra_dimensions`]. Every
    /// other byte, input extra bytes included, is copied unchanged.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a record of the wrong length, a wrong
    /// number of extra values, or a coordinate that is not finite or outside
    /// the representable range; [`Error::Las`]/[`Error::Io`] from the writer.
    /// After a write error the output is abandoned.
    pub fn write_record(&mut self, record: &[u8], xyz: &Point3, extra: &[Real]) -> Result<()> {
        let index = self.written;
        let input_len = self.base_len + self.input_extra;
        if record.len() != input_len {
            return Err(Error::invalid(
                format!("record of point {index}"),
                record.len(),
                format!("must be {input_len} bytes, the template's point record length"),
            ));
        }
        if extra.len() != self.slots.len() {
            return Err(Error::invalid(
                "extra values",
                extra.len(),
                format!("point {index} needs one value per extra dimension ({})", self.slots.len()),
            ));
        }
        let t = &self.transforms;
        let mut ints = [0i32; 3];
        for (k, (tr, axis)) in [(&t.x, "x"), (&t.y, "y"), (&t.z, "z")].into_iter().enumerate() {
            ints[k] = quantize(xyz[k], tr).ok_or_else(|| unrepresentable(axis, index, xyz[k], tr))?;
        }
        self.check_open()?;
        let start = self.buffer.len();
        self.buffer.extend_from_slice(record);
        // X, Y, Z are the first 12 bytes of every point format.
        for (k, n) in ints.iter().enumerate() {
            self.buffer[start + 4 * k..start + 4 * k + 4].copy_from_slice(&n.to_le_bytes());
        }
        self.buffer.resize(start + self.base_len + self.output_extra, 0);
        let extra_start = start + self.base_len;
        for (&slot, v) in self.slots.iter().zip(extra) {
            self.buffer[extra_start + slot..extra_start + slot + 8].copy_from_slice(&v.to_le_bytes());
        }
        self.record_done()
    }

    fn check_open(&self) -> Result<()> {
        if self.writer.is_none() {
            return Err(Error::invalid("LAS writer", self.path.display(), "was abandoned after an earlier error"));
        }
        Ok(())
    }

    /// Counts a record appended to the buffer, flushing a full chunk.
    fn record_done(&mut self) -> Result<()> {
        self.written += 1;
        self.buffered += 1;
        if self.buffered >= self.batch {
            self.flush()?;
        }
        Ok(())
    }

    /// Hands the buffered records to the `las` writer (which also updates the
    /// header's bounds and return counts).
    fn flush(&mut self) -> Result<()> {
        if self.buffered == 0 {
            return Ok(());
        }
        let bytes = std::mem::replace(&mut self.buffer, Vec::with_capacity(self.batch * (self.base_len + self.output_extra)));
        self.buffered = 0;
        let result = las::PointDataBuilder::new()
            .with_format(self.format)
            .with_transforms(self.transforms)
            .build_from_bytes(bytes)
            .and_then(|data| match self.writer.as_mut() {
                Some(w) => w.write_points(&data),
                None => Err(las::Error::ClosedWriter),
            });
        if let Err(e) = result {
            self.abandon();
            return Err(las_error(&self.path, e));
        }
        Ok(())
    }

    /// Closes the file, syncs it (or leaves that to an open
    /// [`SyncBatch`](super::SyncBatch)) and renames it over the target;
    /// returns the number of points written.
    ///
    /// # Errors
    /// [`Error::Las`]/[`Error::Io`]; the temporary file is removed on error.
    pub fn finish(mut self) -> Result<u64> {
        self.flush()?;
        let Some(mut w) = self.writer.take() else {
            return Err(Error::invalid("LAS writer", self.path.display(), "was abandoned after an earlier error"));
        };
        let closed = w.close().map_err(|e| las_error(&self.path, e));
        if let Err(e) = closed {
            self.writer = Some(w);
            self.abandon();
            return Err(e);
        }
        drop(w);
        let result = (|| {
            let target = self.take_target();
            let mut target = target.ok_or_else(|| Error::invalid("LAS writer", self.path.display(), "lost its file"))?;
            // Under a batch only flushed: the batch syncs it (`SyncBatch`).
            if self.staged.sync_here() { target.sync() } else { target.flush() }.map_err(|e| Error::io(&self.path, e))?;
            drop(target);
            self.staged.commit()
        })();
        match result {
            Ok(()) => Ok(self.written),
            Err(e) => {
                self.staged.discard();
                Err(e)
            }
        }
    }

    /// Takes the temporary file from under the `las` writer, which then
    /// writes into nothing.
    fn take_target(&self) -> Option<Box<dyn Target>> {
        self.target.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take()
    }

    /// Gives up the output: the temporary file is closed and removed, and the
    /// `las` writer closed into the null stream left in its place (should even
    /// that fail, it is leaked rather than dropped, since its `Drop` would
    /// panic).
    fn abandon(&mut self) {
        // Dropping the buffered file may try to write its buffer once more; the file goes anyway.
        drop(self.take_target());
        if let Some(mut w) = self.writer.take() {
            if w.close().is_err() {
                std::mem::forget(w);
            }
        }
        self.staged.discard();
    }
}

impl Drop for LasWriter {
    fn drop(&mut self) {
        if self.writer.is_some() {
            self.abandon();
        }
    }
}

pub(crate) fn unrepresentable(axis: &str, index: u64, v: Real, t: &las::Transform) -> Error {
    Error::invalid(
        format!("{axis} of point {index}"),
        v,
        format!("is not representable with scale {} and offset {} (outside the expected bounds)", t.scale, t.offset),
    )
}

/// The header's bounds as points, when they describe a non-empty box.
pub fn header_bounds(header: &las::Header) -> Option<(Point3, Point3)> {
    let b = header.bounds();
    let lo = Point3::new(b.min.x, b.min.y, b.min.z);
    let hi = Point3::new(b.max.x, b.max.y, b.max.z);
    (header.number_of_points() > 0).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The old definition, by libm's `round`.
    fn quantize_by_round(v: Real, t: &las::Transform) -> Option<i32> {
        let n = ((v - t.offset) / t.scale).round();
        (n.is_finite() && n.abs() < Real::from(i32::MAX)).then_some(n as i32)
    }

    proptest::proptest! {
        /// Truncate-and-correct is `f64::round` everywhere: halves (both
        /// signs), the largest values below a half, the edges of the i32
        /// range, non-finite input.
        #[test]
        fn quantize_rounds_as_f64_round(n in -2_200_000_000i64..2_200_000_000, frac in 0usize..7, scale in 0usize..3) {
            let t = las::Transform { scale: [1.0, 0.001, 0.25][scale], offset: 0.0 };
            let half_below = 0.5 - Real::EPSILON / 4.0;
            let f = [0.0, 0.5, -0.5, half_below, -half_below, 0.25, 0.999_999_9][frac];
            let v = (n as Real + f) * t.scale;
            proptest::prop_assert_eq!(quantize(v, &t), quantize_by_round(v, &t));
        }
    }

    #[test]
    fn quantize_at_the_edges() {
        let t = las::Transform { scale: 1.0, offset: 0.0 };
        for v in [0.49999999999999994, -0.49999999999999994, 2147483646.5, -2147483646.5, 2147483646.4, 2147483647.0, Real::NAN, Real::INFINITY, -0.0] {
            assert_eq!(quantize(v, &t), quantize_by_round(v, &t), "{v}");
        }
    }

    #[test]
    fn policy_refines_coarse_scales_and_centres_offsets() {
        let input = las::Vector {
            x: las::Transform { scale: 0.01, offset: 0.0 },
            y: las::Transform { scale: 1e-5, offset: 0.0 },
            z: las::Transform { scale: 0.001, offset: 0.0 },
        };
        let lo = Point3::new(500_000.2, 4_100_000.0, 300.0);
        let hi = Point3::new(500_515.7, 4_100_010.0, 310.0);
        let t = output_transforms(&input, Some((lo, hi)), 1e-4).unwrap();
        assert_eq!((t.x.scale, t.y.scale, t.z.scale), (1e-4, 1e-5, 1e-4));
        assert_eq!((t.x.offset, t.y.offset, t.z.offset), (500_258.0, 4_100_005.0, 305.0));
    }

    #[test]
    fn policy_coarsens_only_up_to_the_input_scale() {
        let input = las::Vector {
            x: las::Transform { scale: 0.01, offset: 0.0 },
            y: las::Transform { scale: 0.01, offset: 0.0 },
            z: las::Transform { scale: 1e-4, offset: 0.0 },
        };
        let lo = Point3::new(0.0, 0.0, 0.0);
        let hi = Point3::new(1.0e6, 1.0, 1.0);
        let t = output_transforms(&input, Some((lo, hi)), 1e-4).unwrap();
        assert_eq!(t.x.scale, 1e-3);
        // z may not be coarsened beyond its input scale of 1e-4.
        let err = output_transforms(&input, Some((lo, Point3::new(1.0, 1.0, 1.0e6))), 1e-4).unwrap_err();
        assert!(err.to_string().contains("z range"), "{err}");
        let keep = output_transforms(&input, None, 1e-4).unwrap();
        assert_eq!(keep.x.scale, 1e-4);
        assert!(output_transforms(&input, None, 0.0).is_err());
    }

    /// The temporary file, refusing (like a full disk) to grow beyond `budget` bytes.
    struct FullDisk {
        file: BufWriter<File>,
        budget: u64,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let room = self.budget.saturating_sub(self.file.stream_position()?);
            if room == 0 && !buf.is_empty() {
                return Err(std::io::Error::other("no space left on device"));
            }
            let n = buf.len().min(usize::try_from(room).unwrap_or(usize::MAX));
            self.file.write(&buf[..n])
        }

        fn flush(&mut self) -> std::io::Result<()> {
            self.file.flush()
        }
    }

    impl Seek for FullDisk {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            self.file.seek(pos)
        }
    }

    impl Target for FullDisk {
        fn sync(&mut self) -> std::io::Result<()> {
            self.file.sync()
        }
    }

    /// Writes `n` records of point format `format` (LAZ when `compress`) onto a
    /// disk that fills at `budget` bytes.
    fn write_onto(dir: &Path, format: u8, compress: bool, n: usize, budget: u64) -> Result<u64> {
        let mut b = las::Builder::from((1, 4));
        b.point_format = las::point::Format::new(format).unwrap();
        let template = b.into_header().unwrap();
        let path = dir.join(if compress { "out.laz" } else { "out.las" });
        let options = LasWriterOptions {
            extra_dimensions: vec![ExtraDimension::new("Deviation", "m")],
            bounds: Some((Point3::new(0.0, 0.0, 0.0), Point3::new(100.0, 100.0, 100.0))),
            ..LasWriterOptions::default()
        };
        let mut w = LasWriter::create_on(&path, &template, &options, |staged| {
            Ok(Box::new(FullDisk { file: BufWriter::with_capacity(1 << 16, staged.create()?), budget }))
        })?;
        let len = usize::from(template.point_format().len());
        for i in 0..n {
            let record: Vec<u8> = (0..len).map(|j| (i * 7 + j * 13) as u8).collect();
            let x = i as Real * 1e-3;
            w.write_record(&record, &Point3::new(x, 50.0 - x, 2.0 * x), &[x])?;
        }
        w.finish()
    }

    #[test]
    fn a_full_disk_ends_in_an_error_naming_the_output_and_no_file() {
        let n = 150_000;
        for format in [0, 3, 6, 8, 10] {
            for compress in [false, true] {
                let d = tempfile::tempdir().unwrap();
                let size = {
                    assert_eq!(write_onto(d.path(), format, compress, n, u64::MAX).unwrap(), n as u64);
                    let out = std::fs::read_dir(d.path()).unwrap().next().unwrap().unwrap().path();
                    let r = LasReader::open(&out).unwrap();
                    assert_eq!(r.header().number_of_points(), n as u64);
                    let size = std::fs::metadata(&out).unwrap().len();
                    std::fs::remove_file(out).unwrap();
                    size
                };
                for budget in [0, 100, 375, 4096, size / 3, size / 2, size - 8, size - 1] {
                    let e = write_onto(d.path(), format, compress, n, budget)
                        .expect_err(&format!("format {format}, LAZ {compress}: {size} bytes fit in {budget}"));
                    let m = e.to_string();
                    assert!(m.contains("out.la"), "format {format}, LAZ {compress}, budget {budget}: {m}");
                    let left: Vec<_> = std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
                    assert!(left.is_empty(), "format {format}, LAZ {compress}, budget {budget}: left {left:?}");
                }
            }
        }
    }

    #[test]
    fn descriptors_have_the_spec_layout() {
        let d = descriptor(DOUBLE, 0, "Deviation", "signed distance (m)");
        assert_eq!(d.len(), 192);
        assert_eq!(d[2], 10);
        assert_eq!(c_string(&d[4..36]), "Deviation");
        assert_eq!(c_string(&d[160..192]), "signed distance (m)");
        assert_eq!(data_type_size(10, 0), Some(8));
        assert_eq!(data_type_size(0, 7), Some(7));
        assert_eq!(data_type_size(23, 0), Some(6));
        assert_eq!(data_type_size(31, 0), None);
    }
}
