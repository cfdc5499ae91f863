//! PCL's PCD point clouds (versions .5 to 0.7): `DATA ascii`, `binary` and
//! `binary_compressed`, as `pcl::PCDReader` reads them
//! (`pcl/io/src/pcd_io.cpp`). Kept: `x y z`; `intensity` rounded into the
//! LAS range 0–65535; `rgb`/`rgba` (a packed 32-bit value, float or unsigned,
//! `0x00RRGGBB`) as LAS colour, each 8-bit channel × 257; every other field
//! of `COUNT 1` a `double` extra dimension. Dropped: fields of `COUNT` > 1
//! (histograms, descriptors), PCL's `_` padding, `VIEWPOINT`, the
//! organisation (`WIDTH`×`HEIGHT` grid). A point with a NaN coordinate (PCL's
//! mark of an invalid point in an organised cloud) is skipped and counted.
//!
//! `binary_compressed` stores the whole cloud as one LZF block laid out field
//! by field (`pcl::io::lzfDecompress`), so it is decompressed whole. Before
//! anything is allocated its declared sizes are checked: the unpacked size
//! against the points and fields and against [`MAX_UNPACKED`] (2 GiB; a
//! larger cloud is to be stored as `binary`, which is streamed), the packed
//! size against the bytes the file has left, and the two against LZF's
//! largest expansion ([`LZF_MAX_RATIO`]); the other encodings are streamed.

use super::{dimension_name, Extra, ExtraKind, Layout, PointReader};
use crate::math::Real;
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// A field: name, size in bytes, type (`I`, `U`, `F`), count.
#[derive(Debug, Clone, PartialEq)]
struct Field {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

impl Field {
    fn decode(&self, b: &[u8]) -> Real {
        let mut a = [0u8; 8];
        a[..self.size].copy_from_slice(&b[..self.size]);
        match (self.kind, self.size) {
            (b'F', 4) => Real::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            (b'F', _) => f64::from_le_bytes(a),
            (b'I', 1) => Real::from(a[0] as i8),
            (b'I', 2) => Real::from(i16::from_le_bytes([a[0], a[1]])),
            (b'I', 4) => Real::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            (b'I', _) => i64::from_le_bytes(a) as Real,
            (_, 1) => Real::from(a[0]),
            (_, 2) => Real::from(u16::from_le_bytes([a[0], a[1]])),
            (_, 4) => Real::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            _ => u64::from_le_bytes(a) as Real,
        }
    }

    /// The packed `0x00RRGGBB` of an `rgb` field's bytes.
    fn packed(&self, b: &[u8]) -> u32 {
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }

    fn bytes(&self) -> usize {
        self.size * self.count
    }
}

/// What a field becomes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Use {
    Slot(usize),
    /// Packed colour into three slots from this one.
    Rgb(usize),
    Dropped,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Data {
    Ascii,
    Binary,
    Compressed,
}

/// A PCD point cloud being read (module doc).
pub struct PcdReader {
    input: BufReader<File>,
    path: PathBuf,
    data: Data,
    fields: Vec<Field>,
    uses: Vec<Use>,
    layout: Layout,
    points: u64,
    read: u64,
    skipped: u64,
    /// Byte offset (binary) or line (ASCII) reached.
    offset: u64,
    record: Vec<u8>,
    /// A decompressed `binary_compressed` body and its field offsets.
    body: Vec<u8>,
    columns: Vec<usize>,
}

/// The largest `binary_compressed` body decompressed (module doc), bytes.
pub const MAX_UNPACKED: u64 = 1 << 31;
/// LZF's largest expansion: a 3-byte back-reference copies at most 264
/// bytes, so no LZF block unpacks to more than 88 × its size.
pub const LZF_MAX_RATIO: u64 = 88;

/// The largest header line and header.
const MAX_LINE: u64 = 1 << 16;
const MAX_HEADER_LINES: u64 = 64;

impl PcdReader {
    /// Opens `path` and reads its header (and a compressed body).
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::Parse`] naming the header line, or the byte
    /// offset of a body shorter than its points.
    pub fn open(path: &Path) -> Result<PcdReader> {
        let file = crate::io::open_input(path)?;
        let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let mut input = BufReader::with_capacity(1 << 20, file);
        let mut fields: Vec<Field> = Vec::new();
        let (mut sizes, mut kinds, mut counts) = (Vec::new(), Vec::new(), None);
        let (mut width, mut height, mut points) = (None, None, None);
        let mut data = None;
        let mut offset = 0u64;
        let mut no = 0u64;
        let mut raw = Vec::new();
        while data.is_none() {
            raw.clear();
            let n = input.by_ref().take(MAX_LINE).read_until(b'\n', &mut raw).map_err(|e| Error::io(path, e))?;
            no += 1;
            if n == 0 {
                return Err(Error::parse(path, Some(no), "the header ends without a `DATA` line"));
            }
            if no > MAX_HEADER_LINES {
                return Err(Error::parse(path, Some(no), "the header does not end (no `DATA` line)"));
            }
            offset += n as u64;
            let line = std::str::from_utf8(&raw).map_err(|_| Error::parse(path, Some(no), "the header is not ASCII text"))?.trim();
            let bad = |why: &str| Error::parse(path, Some(no), format!("`{line}`: {why}"));
            let mut words = line.split_whitespace();
            let Some(key) = words.next() else { continue };
            let rest: Vec<&str> = words.collect();
            let number = |s: &str| s.parse::<u64>().map_err(|_| bad("not a non-negative integer"));
            match key {
                k if k.starts_with('#') => {}
                "VERSION" | "VIEWPOINT" => {}
                "FIELDS" | "COLUMNS" => fields = rest.iter().map(|n| Field { name: n.to_string(), size: 4, kind: b'F', count: 1 }).collect(),
                "SIZE" => sizes = rest.iter().map(|s| number(s)).collect::<Result<_>>()?,
                "TYPE" => kinds = rest.iter().map(|s| s.bytes().next().unwrap_or(b'?')).collect(),
                "COUNT" => counts = Some(rest.iter().map(|s| number(s)).collect::<Result<Vec<_>>>()?),
                "WIDTH" => width = Some(number(rest.first().copied().unwrap_or(""))?),
                "HEIGHT" => height = Some(number(rest.first().copied().unwrap_or(""))?),
                "POINTS" => points = Some(number(rest.first().copied().unwrap_or(""))?),
                "DATA" => {
                    data = Some(match rest.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                        Some("ascii") => Data::Ascii,
                        Some("binary") => Data::Binary,
                        Some("binary_compressed") => Data::Compressed,
                        _ => return Err(bad("DATA must be ascii, binary or binary_compressed")),
                    })
                }
                _ => return Err(bad("not a PCD header line")),
            }
        }
        let data = data.ok_or_else(|| Error::parse(path, None, "no DATA line"))?;
        let header_err = |why: String| Error::parse(path, None, format!("the header {why}"));
        if fields.is_empty() {
            return Err(header_err("has no FIELDS".into()));
        }
        if sizes.len() != fields.len() || kinds.len() != fields.len() || counts.as_ref().is_some_and(|c| c.len() != fields.len()) {
            return Err(header_err(format!("lists {} FIELDS but {} SIZE, {} TYPE values", fields.len(), sizes.len(), kinds.len())));
        }
        for (k, f) in fields.iter_mut().enumerate() {
            f.size = sizes[k] as usize;
            f.kind = kinds[k];
            f.count = counts.as_ref().map_or(1, |c| c[k] as usize);
            let ok = match f.kind {
                b'F' => matches!(f.size, 4 | 8),
                b'I' | b'U' => matches!(f.size, 1 | 2 | 4 | 8),
                _ => false,
            };
            if !ok || f.count == 0 || f.count > 1 << 16 {
                return Err(header_err(format!("gives field `{}` SIZE {} TYPE {} COUNT {}, not a PCD field type", f.name, f.size, f.kind as char, f.count)));
            }
        }
        let points = match (points, width, height) {
            (Some(p), _, _) => p,
            (None, Some(w), Some(h)) => w.checked_mul(h).ok_or_else(|| header_err("has WIDTH × HEIGHT beyond 2⁶⁴".into()))?,
            _ => return Err(header_err("gives no POINTS (nor WIDTH and HEIGHT)".into())),
        };
        if let (Some(w), Some(h)) = (width, height) {
            if w.checked_mul(h) != Some(points) {
                return Err(header_err(format!("has WIDTH {w} × HEIGHT {h} ≠ POINTS {points}")));
            }
        }
        let record: usize = fields.iter().map(Field::bytes).sum();
        let body = size.saturating_sub(offset);
        if data != Data::Ascii && data != Data::Compressed && points.checked_mul(record as u64).map_or(true, |need| need > body) {
            return Err(Error::parse(path, None, format!("declares {points} points of {record} bytes from byte {offset}, but the file has {body} bytes after its header")));
        }
        let (layout, uses) = layout(path, &fields)?;
        let mut r = PcdReader {
            input,
            path: path.to_path_buf(),
            data,
            fields,
            uses,
            layout,
            points,
            read: 0,
            skipped: 0,
            offset: if data == Data::Ascii { no } else { offset },
            record: vec![0; record],
            body: Vec::new(),
            columns: Vec::new(),
        };
        if data == Data::Compressed {
            r.decompress(record, size)?;
        }
        Ok(r)
    }

    /// Reads and decompresses a `binary_compressed` body (module doc).
    /// `size` is the file's length in bytes.
    fn decompress(&mut self, record: usize, size: u64) -> Result<()> {
        let mut sizes = [0u8; 8];
        self.input.read_exact(&mut sizes).map_err(|_| self.truncated("the compressed sizes"))?;
        let packed = u64::from(u32::from_le_bytes([sizes[0], sizes[1], sizes[2], sizes[3]]));
        let unpacked = u64::from(u32::from_le_bytes([sizes[4], sizes[5], sizes[6], sizes[7]]));
        let need = self.points.checked_mul(record as u64);
        if need != Some(unpacked) {
            return Err(Error::parse(
                &self.path,
                None,
                format!("byte {}: the compressed body unpacks to {unpacked} bytes, but {} points of {record} bytes need {}", self.offset + 4, self.points, need.map_or("more than 2⁶⁴".into(), |n| n.to_string())),
            ));
        }
        if unpacked > MAX_UNPACKED {
            return Err(Error::parse(&self.path, None, format!("byte {}: the compressed body unpacks to {unpacked} bytes, more than the {MAX_UNPACKED} read whole; store the cloud as DATA binary", self.offset + 4)));
        }
        let left = size.saturating_sub(self.offset + 8);
        if packed > left {
            return Err(Error::parse(&self.path, None, format!("byte {}: declares a compressed body of {packed} bytes, but the file has {left} bytes after the sizes", self.offset)));
        }
        if unpacked > packed.saturating_mul(LZF_MAX_RATIO) {
            return Err(Error::parse(&self.path, None, format!("byte {}: {packed} bytes of LZF cannot unpack to {unpacked} bytes (at most {LZF_MAX_RATIO} × as many)", self.offset)));
        }
        self.offset += 8;
        let mut input = Vec::new();
        input.try_reserve_exact(packed as usize).map_err(|_| Error::parse(&self.path, None, format!("byte {}: a compressed body of {packed} bytes cannot be held", self.offset)))?;
        let got = self.input.by_ref().take(packed).read_to_end(&mut input).map_err(|e| Error::io(&self.path, e))?;
        if (got as u64) < packed {
            return Err(Error::parse(&self.path, None, format!("ends at byte {}, within a compressed body of {packed} bytes", self.offset + got as u64)));
        }
        let mut out = Vec::new();
        out.try_reserve_exact(unpacked as usize).map_err(|_| Error::parse(&self.path, None, format!("a body of {unpacked} bytes cannot be held")))?;
        lzf_decompress(&input, &mut out, unpacked as usize)
            .map_err(|at| Error::parse(&self.path, None, format!("byte {}: the LZF data is corrupt", self.offset + at as u64)))?;
        if out.len() != unpacked as usize {
            return Err(Error::parse(&self.path, None, format!("the LZF data unpacks to {} bytes, not the declared {unpacked}", out.len())));
        }
        let mut at = 0;
        for f in &self.fields {
            self.columns.push(at);
            at += f.bytes() * self.points as usize;
        }
        self.body = out;
        Ok(())
    }

    fn truncated(&self, what: &str) -> Error {
        Error::parse(&self.path, None, format!("ends at byte {}, within {what}", self.offset))
    }

    /// The values of point `i` into the record buffer, field by field.
    fn next_record(&mut self) -> Result<Option<u64>> {
        let what = format!("point {} of {}", self.read, self.points);
        match self.data {
            Data::Binary => {
                match self.input.read_exact(&mut self.record) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Err(self.truncated(&what)),
                    Err(e) => return Err(Error::io(&self.path, e)),
                }
                self.offset += self.record.len() as u64;
                Ok(None)
            }
            Data::Compressed => {
                let i = self.read as usize;
                let mut at = 0;
                for (f, &col) in self.fields.iter().zip(&self.columns) {
                    let n = f.bytes();
                    self.record[at..at + n].copy_from_slice(&self.body[col + i * n..col + (i + 1) * n]);
                    at += n;
                }
                Ok(None)
            }
            Data::Ascii => {
                let mut raw = Vec::new();
                if self.input.read_until(b'\n', &mut raw).map_err(|e| Error::io(&self.path, e))? == 0 {
                    return Err(Error::parse(&self.path, None, format!("ends after line {}, within {what}", self.offset)));
                }
                self.offset += 1;
                let no = self.offset;
                let line = std::str::from_utf8(&raw).map_err(|_| Error::parse(&self.path, Some(no), "is not ASCII text"))?;
                let mut words = line.split_whitespace();
                let mut at = 0;
                for f in &self.fields {
                    for _ in 0..f.count {
                        let w = words.next().ok_or_else(|| Error::parse(&self.path, Some(no), format!("{what}: too few values for the FIELDS")))?;
                        let bytes = ascii_value(f, w).ok_or_else(|| Error::parse(&self.path, Some(no), format!("{what}: `{w}` is not a value of field `{}`", f.name)))?;
                        self.record[at..at + f.size].copy_from_slice(&bytes[..f.size]);
                        at += f.size;
                    }
                }
                if words.next().is_some() {
                    return Err(Error::parse(&self.path, Some(no), format!("{what}: more values than the FIELDS")));
                }
                Ok(Some(no))
            }
        }
    }
}

/// A field's bytes of an ASCII value (as PCL writes them: numbers; `rgb` as
/// the float or integer of its packed bits).
fn ascii_value(f: &Field, w: &str) -> Option<[u8; 8]> {
    let mut b = [0u8; 8];
    match (f.kind, f.size) {
        (b'F', 4) => b[..4].copy_from_slice(&w.parse::<f32>().ok()?.to_le_bytes()),
        (b'F', _) => b.copy_from_slice(&w.parse::<f64>().ok()?.to_le_bytes()),
        (b'I', _) => {
            let v: i64 = w.parse().ok()?;
            b.copy_from_slice(&v.to_le_bytes());
        }
        _ => {
            let v: u64 = w.parse().ok()?;
            b.copy_from_slice(&v.to_le_bytes());
        }
    }
    Some(b)
}

impl PointReader for PcdReader {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn read(&mut self, max: usize, rows: &mut Vec<Real>) -> Result<usize> {
        let mut n = 0;
        let width = self.layout.width();
        while n < max && self.read < self.points {
            let line = self.next_record()?;
            self.read += 1;
            let start = rows.len();
            rows.resize(start + width, 0.0);
            let mut at = 0;
            for (f, u) in self.fields.iter().zip(&self.uses) {
                let b = &self.record[at..at + f.bytes()];
                match *u {
                    Use::Slot(s) => rows[start + s] = f.decode(b),
                    Use::Rgb(s) => {
                        let c = f.packed(b);
                        for (k, shift) in [16, 8, 0].into_iter().enumerate() {
                            rows[start + s + k] = Real::from((c >> shift) & 0xff) * 257.0;
                        }
                    }
                    Use::Dropped => {}
                }
                at += f.bytes();
            }
            let xyz = &rows[start..start + 3];
            if xyz.iter().any(|v| v.is_nan()) {
                rows.truncate(start);
                self.skipped += 1;
                continue;
            }
            if let Some(k) = (0..3).find(|&k| !xyz[k].is_finite()) {
                let at = line.map_or(format!("point {}", self.read - 1), |l| format!("line {l}"));
                return Err(Error::parse(&self.path, None, format!("{at}: {} = {} is not a finite coordinate", ["x", "y", "z"][k], xyz[k])));
            }
            n += 1;
        }
        Ok(n)
    }

    fn declared(&self) -> Option<u64> {
        Some(self.points)
    }

    fn skipped(&self) -> u64 {
        self.skipped
    }
}

/// The row layout of the fields (module doc).
fn layout(path: &Path, fields: &[Field]) -> Result<(Layout, Vec<Use>)> {
    let find = |n: &str| fields.iter().position(|f| f.name == n && f.count == 1);
    let (Some(x), Some(y), Some(z)) = (find("x"), find("y"), find("z")) else {
        return Err(Error::parse(path, None, "the FIELDS have no `x`, `y` and `z`"));
    };
    let intensity = find("intensity");
    let rgb = find("rgb").or_else(|| find("rgba")).filter(|&k| fields[k].size == 4);
    let mut uses = vec![Use::Dropped; fields.len()];
    for (k, c) in [x, y, z].into_iter().enumerate() {
        uses[c] = Use::Slot(k);
    }
    let mut slot = 3;
    let mut layout = Layout { intensity: intensity.is_some(), rgb: rgb.is_some(), extra: Vec::new() };
    if let Some(i) = intensity {
        uses[i] = Use::Slot(slot);
        slot += 1;
    }
    if let Some(c) = rgb {
        uses[c] = Use::Rgb(slot);
        slot += 3;
    }
    for (k, f) in fields.iter().enumerate() {
        if uses[k] != Use::Dropped || f.count != 1 || f.name == "_" {
            continue;
        }
        let Some(dim) = dimension_name(&f.name) else { continue };
        if layout.extra.iter().any(|e| e.name == dim) {
            return Err(Error::parse(path, None, format!("the FIELDS name `{dim}` twice")));
        }
        layout.extra.push(Extra { name: dim, kind: ExtraKind::Double });
        uses[k] = Use::Slot(slot);
        slot += 1;
    }
    Ok((layout, uses))
}

/// LZF decompression (Lehmann's liblzf `lzf_d.c`, the format PCL writes):
/// appends to `out` and stops at `max` bytes; `Err` holds the input offset
/// of a corrupt control byte or back-reference.
pub fn lzf_decompress(input: &[u8], out: &mut Vec<u8>, max: usize) -> std::result::Result<(), usize> {
    let start = out.len();
    let mut i = 0;
    while i < input.len() {
        let ctrl = usize::from(input[i]);
        let at = i;
        i += 1;
        if ctrl < 32 {
            // A literal run of ctrl + 1 bytes.
            let n = ctrl + 1;
            let lit = input.get(i..i + n).ok_or(at)?;
            if out.len() - start + n > max {
                return Err(at);
            }
            out.extend_from_slice(lit);
            i += n;
        } else {
            // A back-reference: length (ctrl >> 5) + 2 (a 7 continues in the next byte), distance from 13 bits + 1.
            let mut len = ctrl >> 5;
            if len == 7 {
                len += usize::from(*input.get(i).ok_or(at)?);
                i += 1;
            }
            len += 2;
            let low = usize::from(*input.get(i).ok_or(at)?);
            i += 1;
            let back = ((ctrl & 0x1f) << 8) + low + 1;
            let produced = out.len() - start;
            if back > produced || produced + len > max {
                return Err(at);
            }
            let from = out.len() - back;
            for k in 0..len {
                let b = out[from + k];
                out.push(b);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn read(bytes: &[u8]) -> Result<(Layout, Vec<Real>, u64)> {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(bytes).unwrap();
        let mut r = PcdReader::open(f.path())?;
        let mut rows = Vec::new();
        while r.read(2, &mut rows)? > 0 {}
        Ok((r.layout.clone(), rows, r.skipped))
    }

    const HEAD: &str = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb intensity h\nSIZE 4 4 4 4 2 4\nTYPE F F F F U F\nCOUNT 1 1 1 1 1 2\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ";

    fn points() -> Vec<(f32, f32, f32, u32, u16, [f32; 2])> {
        vec![(1.0, 2.0, 3.0, 0x00ff0001, 300, [7.0, 8.0]), (f32::NAN, f32::NAN, f32::NAN, 0, 0, [0.0, 0.0]), (4.0, 5.0, 6.5, 0x00000100, 9, [1.0, 2.0])]
    }

    fn binary() -> Vec<u8> {
        points()
            .into_iter()
            .flat_map(|(x, y, z, c, i, h)| [x.to_le_bytes(), y.to_le_bytes(), z.to_le_bytes(), c.to_le_bytes()].concat().into_iter().chain(i.to_le_bytes()).chain(h.into_iter().flat_map(f32::to_le_bytes)))
            .collect()
    }

    const EXPECTED: [Real; 14] = [1.0, 2.0, 3.0, 300.0, 65535.0, 0.0, 257.0, 4.0, 5.0, 6.5, 9.0, 0.0, 257.0, 0.0];

    #[test]
    fn ascii_binary_and_compressed_read_alike_nan_points_skipped() {
        let ascii = format!("{HEAD}ascii\n1 2 3 {} 300 7 8\nnan nan nan 0 0 0 0\n4 5 6.5 {} 9 1 2\n", f32::from_bits(0x00ff0001), f32::from_bits(0x100));
        let mut bin = format!("{HEAD}binary\n").into_bytes();
        bin.extend(binary());
        // Field by field, stored as LZF literal runs of at most 32 bytes.
        let rows = binary();
        let mut soa = Vec::new();
        for (off, len) in [(0, 4), (4, 4), (8, 4), (12, 4), (16, 2), (18, 8)] {
            for p in 0..3 {
                soa.extend_from_slice(&rows[p * 26 + off..p * 26 + off + len]);
            }
        }
        let mut lzf = Vec::new();
        for c in soa.chunks(32) {
            lzf.push((c.len() - 1) as u8);
            lzf.extend_from_slice(c);
        }
        let mut comp = format!("{HEAD}binary_compressed\n").into_bytes();
        comp.extend((lzf.len() as u32).to_le_bytes());
        comp.extend((soa.len() as u32).to_le_bytes());
        comp.extend(lzf);
        for bytes in [ascii.into_bytes(), bin, comp] {
            let (layout, rows, skipped) = read(&bytes).unwrap();
            assert!(layout.intensity && layout.rgb && layout.extra.is_empty());
            assert_eq!((rows.as_slice(), skipped), (&EXPECTED[..], 1));
        }
    }

    #[test]
    fn lzf_back_references_repeat_and_corrupt_input_is_refused() {
        let mut out = Vec::new();
        // "ab" then a back-reference of length 4 at distance 2: "ababab".
        lzf_decompress(&[1, b'a', b'b', (2 << 5), 1], &mut out, 100).unwrap();
        assert_eq!(out, b"ababab");
        for bad in [&[5u8, b'a'][..], &[0x20, 5], &[0, b'a', 0xe0]] {
            assert!(lzf_decompress(bad, &mut Vec::new(), 100).is_err(), "{bad:?}");
        }
        assert!(lzf_decompress(&[1, b'a', b'b'], &mut Vec::new(), 1).is_err());
    }

    #[test]
    fn damaged_headers_are_errors() {
        let bin = format!("{HEAD}binary\n").into_bytes();
        for (bytes, what) in [
            (bin.clone(), "declares 3 points of 26 bytes"),
            (b"VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n".to_vec(), "no `x`, `y` and `z`"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n".to_vec(), "3 FIELDS but 2 SIZE"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nPOINTS 1\nDATA ascii\n".to_vec(), "not a PCD field type"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 1\nDATA ascii\n".to_vec(), "≠ POINTS"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n".to_vec(), "ends after line 7"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA lzma\n".to_vec(), "line 6"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 inf 3\n".to_vec(), "not a finite"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA binary_compressed\n\x01\x00\x00\x00\x0c\x00\x00\x00".to_vec(), "declares a compressed body of 1 bytes, but the file has 0 bytes"),
            (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA binary_compressed\n\x01\x00\x00\x00\x0d\x00\x00\x00".to_vec(), "unpacks to 13 bytes"),
        ] {
            let e = read(&bytes).unwrap_err().to_string();
            assert!(e.contains(what), "{what}: {e}");
        }
    }
}
