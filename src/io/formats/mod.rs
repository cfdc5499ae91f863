//! Point clouds that are not LAS: E57, PCD, PLY and text, recognised by
//! content ([`sniff`]) and turned into LAS point records chunk by chunk, so
//! the scan pass ([`crate::scan`]) reads them through the same
//! [`Source`](crate::scan::Source) as a LAS file and every stage and writer
//! works unchanged.
//!
//! # Recognition
//! By the first bytes, never the extension: `LASF` is LAS/LAZ/COPC, `ASTM-E57`
//! E57, `# .PCD` or `VERSION` PCD, `ply` and a line end PLY; anything else is
//! read as text ([`text`]).
//!
//! # The synthesized LAS records
//! Each reader ([`PointReader`]) yields rows of `f64`: `x, y, z`, then the
//! intensity (already on the LAS `u16` scale) if the file has one, then red,
//! green, blue (on the LAS `u16` scale) if it has colour, then its other
//! attributes ([`Layout`]). [`Foreign`] encodes them as LAS point format 0
//! (no colour) or 2 (colour), return 1 of 1, with every other attribute an
//! extra-bytes dimension (`double`, or `unsigned short` for E57's `Setup`).
//!
//! Coordinates are quantized at [`SCALE`] (0.1 mm) about an offset chosen
//! without a second pass: the middle of the first chunk's bounding box,
//! rounded to the metre; the header's bounds are that chunk's too (the
//! output writer's own bounds are the points'). 32-bit integers then reach
//! ±214 km from the offset; a point beyond is an error naming it.
//!
//! # Memory
//! One chunk of rows at a time (a reader never holds the whole file; E57
//! reads its setups one after another on its own thread).

pub mod e57;
pub mod pcd;
pub mod ply;
pub mod text;

use crate::io::las::{descriptor, DOUBLE, EXTRA_BYTES_RECORD_ID, EXTRA_BYTES_USER_ID};
use crate::io::las::raw::XyzDecoder;
use crate::math::Real;
use crate::{Error, Result};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The quantum of the synthesized LAS coordinates, metres.
pub const SCALE: Real = 1e-4;

/// LAS extra-bytes data type of `unsigned short` (LAS 1.4 R15 Table 24).
const UNSIGNED_SHORT: u8 = 3;

/// A point-cloud file format, as recognised by [`sniff`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// LAS, LAZ or COPC (`LASF`).
    Las,
    /// ASTM E2807 (`ASTM-E57`).
    E57,
    /// PCL's PCD (`# .PCD` or `VERSION`).
    Pcd,
    /// Stanford PLY (`ply` and a line end).
    Ply,
    /// Anything else: text XYZ.
    Text,
}

/// Recognises `path`'s format by its first bytes (module doc).
///
/// # Errors
/// [`Error::Io`] if it cannot be opened or read.
pub fn sniff(path: &Path) -> Result<Format> {
    let mut head = [0u8; 16];
    let mut file = crate::io::open_input(path)?;
    let mut n = 0;
    while n < head.len() {
        match file.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(Error::io(path, e)),
        }
    }
    Ok(sniff_bytes(&head[..n]))
}

/// [`sniff`] of a file's first (up to 16) bytes.
pub fn sniff_bytes(head: &[u8]) -> Format {
    if head.starts_with(b"LASF") {
        Format::Las
    } else if head.starts_with(b"ASTM-E57") {
        Format::E57
    } else if head.starts_with(b"# .PCD") || head.starts_with(b"VERSION") {
        Format::Pcd
    } else if head.starts_with(b"ply\n") || head.starts_with(b"ply\r\n") {
        Format::Ply
    } else {
        Format::Text
    }
}

/// How an extra attribute is stored in the LAS record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtraKind {
    /// `double`, 8 bytes.
    Double,
    /// `unsigned short`, 2 bytes (values are rounded and must fit).
    UnsignedShort,
}

impl ExtraKind {
    fn len(self) -> usize {
        match self {
            ExtraKind::Double => 8,
            ExtraKind::UnsignedShort => 2,
        }
    }
}

/// An attribute kept as an extra-bytes dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Extra {
    /// Its name (1–32 ASCII bytes).
    pub name: String,
    /// Its storage.
    pub kind: ExtraKind,
}

/// The columns of a reader's rows (module doc).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// Column 3 is the LAS intensity (0–65535).
    pub intensity: bool,
    /// Three columns of LAS red, green, blue (0–65535) follow.
    pub rgb: bool,
    /// The other attributes, in column order.
    pub extra: Vec<Extra>,
}

impl Layout {
    /// Columns per row.
    pub fn width(&self) -> usize {
        3 + usize::from(self.intensity) + 3 * usize::from(self.rgb) + self.extra.len()
    }

    fn base_len(&self) -> usize {
        if self.rgb {
            26
        } else {
            20
        }
    }

    fn record_len(&self) -> usize {
        self.base_len() + self.extra.iter().map(|e| e.kind.len()).sum::<usize>()
    }
}

/// A reader of one foreign format (module doc).
pub trait PointReader: Send {
    /// The columns of its rows.
    fn layout(&self) -> &Layout;
    /// Appends the rows of up to `max` points to `rows`; returns how many:
    /// 0 at the end.
    ///
    /// # Errors
    /// A malformed or truncated file, naming it and the line or byte offset.
    fn read(&mut self, max: usize, rows: &mut Vec<Real>) -> Result<usize>;
    /// The points the file declares (its header's count, at most the valid
    /// points read), when it does.
    fn declared(&self) -> Option<u64>;
    /// Whether exactly [`PointReader::declared`] points will be read (none
    /// can be skipped).
    fn exact(&self) -> bool {
        false
    }
    /// Points skipped as invalid so far (E57's invalid flags, PCD's NaN).
    fn skipped(&self) -> u64 {
        0
    }
}

/// Opens a foreign point cloud of format `format` (not [`Format::Las`]).
///
/// # Errors
/// As the format's reader.
pub fn open(path: &Path, format: Format, options: &ReadOptions) -> Result<Foreign> {
    let reader: Box<dyn PointReader> = match format {
        Format::E57 => Box::new(e57::E57Reader::open(path, options.e57)?),
        Format::Pcd => Box::new(pcd::PcdReader::open(path)?),
        Format::Ply => Box::new(ply::PlyReader::open(path)?),
        Format::Text => Box::new(text::TextReader::open(path)?),
        Format::Las => return Err(Error::invalid("point format", "LAS", "is read by io::las, not as a foreign format")),
    };
    Foreign::new(path, reader)
}

/// Which E57 setups are read, and in which frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum E57Setups {
    /// Every Data3D scan, its pose applied (the registered project).
    #[default]
    All,
    /// Only the setup of this index (0-based, file order), its pose applied.
    One(usize),
    /// Every scan in its own frame (poses not applied).
    Local,
}

/// How foreign formats are read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// E57's setups.
    pub e57: E57Setups,
}

/// A foreign point cloud read as LAS records (module doc).
pub struct Foreign {
    reader: Box<dyn PointReader>,
    path: PathBuf,
    layout: Layout,
    header: las::Header,
    decoder: XyzDecoder,
    /// Rows read and not yet encoded, from `next`.
    rows: Vec<Real>,
    next: usize,
    /// Points encoded so far.
    done: u64,
    offset: [Real; 3],
}

impl std::fmt::Debug for Foreign {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Foreign").field("path", &self.path).field("layout", &self.layout).finish_non_exhaustive()
    }
}

impl Foreign {
    /// Reads the first chunk of `reader` to place the offset and builds the
    /// LAS header (module doc).
    ///
    /// # Errors
    /// The reader's; a file with no valid point.
    pub fn new(path: &Path, mut reader: Box<dyn PointReader>) -> Result<Foreign> {
        let layout = reader.layout().clone();
        let width = layout.width();
        let mut rows = Vec::new();
        reader.read(crate::scan::CHUNK_POINTS, &mut rows)?;
        if rows.len() < width {
            return Err(Error::parse(path, None, "holds no valid point"));
        }
        let mut lo = [Real::INFINITY; 3];
        let mut hi = [Real::NEG_INFINITY; 3];
        for row in rows.chunks_exact(width) {
            for k in 0..3 {
                lo[k] = lo[k].min(row[k]);
                hi[k] = hi[k].max(row[k]);
            }
        }
        let offset = [0, 1, 2].map(|k| (0.5 * (lo[k] + hi[k])).round());
        let header = header(path, &layout, offset, lo, hi, reader.declared())?;
        let decoder = XyzDecoder::for_header(&header);
        Ok(Foreign { reader, path: path.to_path_buf(), layout, header, decoder, rows, next: 0, done: 0, offset })
    }

    /// The synthesized header.
    pub fn header(&self) -> &las::Header {
        &self.header
    }

    /// The decoder of the synthesized records.
    pub fn decoder(&self) -> XyzDecoder {
        self.decoder
    }

    /// Whether the header's point count is the number of records that will be
    /// read (no point skipped, a declared count).
    pub fn count_is_exact(&self) -> bool {
        self.reader.declared().is_some() && self.reader.exact()
    }

    /// Points skipped as invalid so far.
    pub fn skipped(&self) -> u64 {
        self.reader.skipped()
    }

    /// Replaces `buf` with the records of the next (up to) `max` points;
    /// returns how many: 0 at the end.
    ///
    /// # Errors
    /// The reader's; a coordinate the 32-bit integers cannot hold.
    pub fn read_chunk(&mut self, max: usize, buf: &mut Vec<u8>) -> Result<usize> {
        let width = self.layout.width();
        if self.next >= self.rows.len() {
            self.rows.clear();
            self.next = 0;
            self.reader.read(max, &mut self.rows)?;
        }
        let available = (self.rows.len() - self.next) / width;
        let n = available.min(max);
        let record_len = self.layout.record_len();
        buf.clear();
        buf.resize(n * record_len, 0);
        let rows = &self.rows[self.next..self.next + n * width];
        for (k, (row, rec)) in rows.chunks_exact(width).zip(buf.chunks_exact_mut(record_len)).enumerate() {
            self.encode(row, rec, self.done + k as u64)?;
        }
        self.next += n * width;
        self.done += n as u64;
        Ok(n)
    }

    /// One record from one row.
    fn encode(&self, row: &[Real], rec: &mut [u8], index: u64) -> Result<()> {
        for k in 0..3 {
            let v = ((row[k] - self.offset[k]) / SCALE).round();
            if !(v.is_finite() && v.abs() < Real::from(i32::MAX)) {
                return Err(Error::parse(
                    &self.path,
                    None,
                    format!(
                        "point {index}: {} = {} is not representable at scale {SCALE} m about offset {} (more than 214 km from the first points, or not finite)",
                        ["x", "y", "z"][k],
                        row[k],
                        self.offset[k]
                    ),
                ));
            }
            rec[4 * k..4 * k + 4].copy_from_slice(&(v as i32).to_le_bytes());
        }
        let mut col = 3;
        if self.layout.intensity {
            rec[12..14].copy_from_slice(&to_u16(row[col]).to_le_bytes());
            col += 1;
        }
        // Return 1 of 1 (bits 0–2 and 3–5).
        rec[14] = 0b0000_1001;
        if self.layout.rgb {
            for c in 0..3 {
                rec[20 + 2 * c..22 + 2 * c].copy_from_slice(&to_u16(row[col + c]).to_le_bytes());
            }
            col += 3;
        }
        let mut at = self.layout.base_len();
        for (e, v) in self.layout.extra.iter().zip(&row[col..]) {
            match e.kind {
                ExtraKind::Double => rec[at..at + 8].copy_from_slice(&v.to_le_bytes()),
                ExtraKind::UnsignedShort => rec[at..at + 2].copy_from_slice(&to_u16(*v).to_le_bytes()),
            }
            at += e.kind.len();
        }
        Ok(())
    }
}

/// `v` rounded and clamped to `0..=65535` (NaN is 0).
fn to_u16(v: Real) -> u16 {
    if v.is_nan() {
        0
    } else {
        v.round().clamp(0.0, 65535.0) as u16
    }
}

/// The LAS header of the synthesized records (module doc).
fn header(path: &Path, layout: &Layout, offset: [Real; 3], lo: [Real; 3], hi: [Real; 3], declared: Option<u64>) -> Result<las::Header> {
    let las_error = |e: las::Error| Error::Las { path: path.to_path_buf(), message: format!("cannot describe its points as LAS: {e}") };
    let count = declared.unwrap_or(0);
    let raw = las::raw::Header {
        version: las::Version::new(1, 4),
        point_data_record_format: if layout.rgb { 2 } else { 0 },
        point_data_record_length: layout.record_len() as u16,
        number_of_point_records: u32::try_from(count).unwrap_or(0),
        large_file: Some(las::raw::header::LargeFile { number_of_point_records: count, number_of_points_by_return: [0; 15] }),
        x_scale_factor: SCALE,
        y_scale_factor: SCALE,
        z_scale_factor: SCALE,
        x_offset: offset[0],
        y_offset: offset[1],
        z_offset: offset[2],
        min_x: lo[0],
        max_x: hi[0],
        min_y: lo[1],
        max_y: hi[1],
        min_z: lo[2],
        max_z: hi[2],
        ..las::raw::Header::default()
    };
    let mut builder = las::Builder::new(raw).map_err(las_error)?;
    builder.generating_software = format!("tunnelscan {}", env!("CARGO_PKG_VERSION"));
    if !layout.extra.is_empty() {
        let data = layout
            .extra
            .iter()
            .flat_map(|e| {
                let t = match e.kind {
                    ExtraKind::Double => DOUBLE,
                    ExtraKind::UnsignedShort => UNSIGNED_SHORT,
                };
                descriptor(t, 0, &e.name, "")
            })
            .collect();
        builder.vlrs.push(las::Vlr {
            user_id: EXTRA_BYTES_USER_ID.to_string(),
            record_id: EXTRA_BYTES_RECORD_ID,
            description: "Extra Bytes Record".to_string(),
            data,
        });
    }
    builder.into_header().map_err(las_error)
}

/// A name from a file usable as an extra dimension: ASCII, 1–32 bytes, no NUL.
pub(crate) fn dimension_name(name: &str) -> Option<String> {
    let clean: String = name.chars().filter(|c| c.is_ascii_graphic()).take(32).collect();
    (!clean.is_empty()).then_some(clean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniff_recognises_each_format_by_its_first_bytes() {
        for (head, format) in [
            (&b"LASF\x00\x00"[..], Format::Las),
            (b"ASTM-E57\x00", Format::E57),
            (b"# .PCD v0.7", Format::Pcd),
            (b"VERSION 0.7\n", Format::Pcd),
            (b"ply\nformat", Format::Ply),
            (b"ply\r\nformat", Format::Ply),
            (b"plyx", Format::Text),
            (b"1 2 3\n", Format::Text),
            (b"", Format::Text),
        ] {
            assert_eq!(sniff_bytes(head), format, "{head:?}");
        }
    }

    #[test]
    fn to_u16_rounds_and_clamps() {
        assert_eq!([to_u16(-3.0), to_u16(0.4), to_u16(0.6), to_u16(70000.0), to_u16(Real::NAN)], [0, 0, 1, 65535, 0]);
    }
}
