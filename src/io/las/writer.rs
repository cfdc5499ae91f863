//! The LAS/LAZ writer that never leaves a partial file: output scale and
//! offsets, extra dimensions, compression (module doc of [`super`]).

use super::extra_bytes::parse_descriptors;
use super::{descriptor, header_bounds, is_extra_bytes_vlr, las_error, quantize, CHUNK_POINTS, DOUBLE, EXTRA_BYTES_RECORD_ID, EXTRA_BYTES_USER_ID, ExtraDimension, LASZIP_RECORD_ID, LASZIP_USER_ID, LAZ_BATCH_POINTS};
use crate::math::{Point3, Real};
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// How [`super::LasWriter::create`] lays out the output.
#[derive(Debug, Clone, PartialEq)]
pub struct LasWriterOptions {
    /// `double` dimensions appended to every point, in this order; values are
    /// passed to [`super::LasWriter::write`].
    pub extra_dimensions: Vec<ExtraDimension>,
    /// Expected bounds `(min, max)` of the points to write, used to place the
    /// offsets; `None` uses the template header's bounds. A point outside the
    /// representable range is refused by [`super::LasWriter::write`].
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
/// [`crate::Error::InvalidParameter`] when `finest_scale` is not finite and `> 0`, or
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
pub(super) trait Target: Write + Seek + Send {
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
/// ([`crate::io::temp_path`]) and renames it into place in [`super::LasWriter::finish`]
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
    /// [`crate::Error::InvalidParameter`] for an extra dimension name that is empty,
    /// longer than 32 bytes, not ASCII, repeated, or already present in the
    /// input with a type other than `double`, or too many extra bytes;
    /// [`crate::Error::Io`]/[`crate::Error::Las`] if the file cannot be created.
    pub fn create(path: &Path, template: &las::Header, options: &LasWriterOptions) -> Result<LasWriter> {
        LasWriter::create_on(path, template, options, |staged| {
            let file = staged.create()?;
            Ok(Box::new(BufWriter::with_capacity(1 << 20, file)))
        })
    }

    /// [`super::LasWriter::create`] writing into the stream `open` makes of the
    /// temporary path.
    pub(super) fn create_on(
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
    /// decoding is not lossless (see [`super::LasReader::read_records`]); to copy
    /// records exactly, use [`super::LasWriter::write_record`].
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] for a wrong number of extra values, a
    /// non-finite coordinate or one outside the representable range, or a point
    /// whose attributes do not match the format; [`crate::Error::Las`]/[`crate::Error::Io`]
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

    /// Writes one point record exactly as read by [`super::LasReader::read_records`]
    /// from a file with the template's point format, with its `X, Y, Z` set
    /// from `xyz` (quantized with [`super::LasWriter::transforms`]) and `extra`
    /// holding one value per [`LasWriterOptions::extra_dimensions`]. Every
    /// other byte, input extra bytes included, is copied unchanged.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] for a record of the wrong length, a wrong
    /// number of extra values, or a coordinate that is not finite or outside
    /// the representable range; [`crate::Error::Las`]/[`crate::Error::Io`] from the writer.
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
    /// [`SyncBatch`](crate::io::SyncBatch)) and renames it over the target;
    /// returns the number of points written.
    ///
    /// # Errors
    /// [`crate::Error::Las`]/[`crate::Error::Io`]; the temporary file is removed on error.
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
