//! PLY point clouds (Turk's format as Stanford and most tools write it):
//! `ascii`, `binary_little_endian` and `binary_big_endian`, the points being
//! the `vertex` element. Kept: `x y z`; `intensity` (or `scalar_intensity`)
//! rounded into the LAS range 0–65535; `red green blue` (or `r g b`,
//! `diffuse_red` …) as LAS colour (8-bit types × 257, 16-bit as they are,
//! floats as fractions × 65535); every other scalar vertex property a
//! `double` extra dimension. Dropped: list properties of the vertex, and
//! every other element (faces, edges; the elements before `vertex` are
//! skipped, those after it not read).
//!
//! Errors name the file and the header line, the vertex, or the byte offset.

use super::{dimension_name, Extra, ExtraKind, Layout, PointReader};
use crate::math::Real;
use crate::{Error, Result};
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// A PLY scalar type (the point reader's and the mesh reader's,
/// [`crate::io::mesh`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// The type of a PLY type name (`uchar`, `float32`, ...).
    pub(crate) fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Its size in bytes.
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// The value at the start of `b` (at least [`Scalar::size`] bytes),
    /// little- or big-endian.
    pub(crate) fn decode(self, b: &[u8], little: bool) -> Real {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                Real::from(if little { <$t>::from_le_bytes(a) } else { <$t>::from_be_bytes(a) })
            }};
        }
        match self {
            Scalar::I8 => Real::from(b[0] as i8),
            Scalar::U8 => Real::from(b[0]),
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        }
    }

    /// The factor to the LAS 16-bit colour range.
    fn colour_scale(self) -> Real {
        match self {
            Scalar::I8 | Scalar::U8 => 257.0,
            Scalar::F32 | Scalar::F64 => 65535.0,
            _ => 1.0,
        }
    }
}

/// A property of an element.
#[derive(Debug, Clone, PartialEq)]
enum Property {
    Scalar(Scalar, String),
    /// `list COUNT_TYPE ITEM_TYPE NAME`.
    List(Scalar, Scalar),
}

#[derive(Debug, Clone, PartialEq)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Binary { little: bool },
}

/// Where a vertex property goes in the row.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slot {
    slot: usize,
    scale: Real,
}

/// A PLY point cloud being read (module doc).
pub struct PlyReader {
    input: BufReader<File>,
    path: PathBuf,
    encoding: Encoding,
    vertex: Element,
    /// Per vertex property; `None` for a list (dropped).
    slots: Vec<Option<Slot>>,
    layout: Layout,
    /// Vertices read so far.
    read: u64,
    /// Byte offset (binary) or line number (ASCII) reached.
    offset: u64,
    record: Vec<u8>,
    line: String,
}

impl PlyReader {
    /// Opens `path`, reads its header and skips the elements before `vertex`.
    ///
    /// # Errors
    /// [`Error::Io`]; [`Error::Parse`] for a malformed header (naming its
    /// line), no `vertex` element or no `x y z`, a vertex count the file's
    /// size cannot hold, or a file ending within the skipped elements.
    pub fn open(path: &Path) -> Result<PlyReader> {
        let file = crate::io::open_input(path)?;
        let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let mut input = BufReader::with_capacity(1 << 20, file);
        let (encoding, elements, header_len, lines) = read_header(&mut input, path)?;
        let Some(at) = elements.iter().position(|e| e.name == "vertex") else {
            return Err(Error::parse(path, None, "has no `vertex` element (not a point cloud)"));
        };
        let vertex = elements[at].clone();
        let (layout, slots) = vertex_layout(path, &vertex)?;
        let mut r = PlyReader {
            input,
            path: path.to_path_buf(),
            encoding,
            vertex,
            slots,
            layout,
            read: 0,
            offset: if encoding == Encoding::Ascii { lines } else { header_len },
            record: Vec::new(),
            line: String::new(),
        };
        for e in &elements[..at] {
            for i in 0..e.count {
                r.skip_item(e, i)?;
            }
        }
        if let (Encoding::Binary { .. }, Some(len)) = (encoding, fixed_len(&r.vertex)) {
            let need = r.vertex.count.checked_mul(len as u64).and_then(|n| n.checked_add(r.offset));
            if need.map_or(true, |need| need > size) {
                return Err(Error::parse(
                    path,
                    None,
                    format!("declares {} vertices of {len} bytes from byte {}, but the file has {size} bytes", r.vertex.count, r.offset),
                ));
            }
        }
        Ok(r)
    }

    fn truncated(&self, what: &str) -> Error {
        let at = match self.encoding {
            Encoding::Ascii => format!("after line {}", self.offset),
            Encoding::Binary { .. } => format!("at byte {}", self.offset),
        };
        Error::parse(&self.path, None, format!("ends {at}, within {what}"))
    }

    /// Reads exactly `n` bytes into `self.record`.
    fn bytes(&mut self, n: usize, what: &str) -> Result<()> {
        self.record.resize(n, 0);
        match self.input.read_exact(&mut self.record) {
            Ok(()) => {
                self.offset += n as u64;
                Ok(())
            }
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Err(self.truncated(what)),
            Err(e) => Err(Error::io(&self.path, e)),
        }
    }

    /// Reads the next ASCII line into `self.line`.
    fn ascii_line(&mut self, what: &str) -> Result<()> {
        self.line.clear();
        let mut raw = Vec::new();
        let n = self.input.read_until(b'\n', &mut raw).map_err(|e| Error::io(&self.path, e))?;
        if n == 0 {
            return Err(self.truncated(what));
        }
        self.offset += 1;
        self.line = String::from_utf8(raw).map_err(|_| Error::parse(&self.path, Some(self.offset), "is not ASCII text"))?;
        Ok(())
    }

    /// Skips item `i` of element `e`.
    fn skip_item(&mut self, e: &Element, i: u64) -> Result<()> {
        let what = format!("{} {i} of {}", e.name, e.count);
        match self.encoding {
            Encoding::Ascii => self.ascii_line(&what),
            Encoding::Binary { little } => {
                for p in &e.properties {
                    match p {
                        Property::Scalar(t, _) => self.bytes(t.size(), &what)?,
                        Property::List(ct, it) => {
                            self.bytes(ct.size(), &what)?;
                            let n = list_len(ct.decode(&self.record, little)).ok_or_else(|| self.bad_count(&what))?;
                            self.bytes(n * it.size(), &what)?;
                        }
                    }
                }
                Ok(())
            }
        }
    }

    fn bad_count(&self, what: &str) -> Error {
        Error::parse(&self.path, None, format!("byte {}: {what} has a list count that is not a small non-negative integer", self.offset))
    }

    /// Reads one vertex into `rows`.
    fn vertex(&mut self, rows: &mut Vec<Real>) -> Result<()> {
        let what = format!("vertex {} of {}", self.read, self.vertex.count);
        let start = rows.len();
        rows.resize(start + self.layout.width(), 0.0);
        let props = std::mem::take(&mut self.vertex.properties);
        let slots = std::mem::take(&mut self.slots);
        let result = (|| {
            match self.encoding {
                Encoding::Ascii => {
                    self.ascii_line(&what)?;
                    let line = std::mem::take(&mut self.line);
                    let mut fields = line.split_whitespace();
                    let no = self.offset;
                    let mut next = |name: &str| -> Result<Real> {
                        let f = fields.next().ok_or_else(|| Error::parse(&self.path, Some(no), format!("{what}: too few values (no `{name}`)")))?;
                        f.parse().map_err(|_| Error::parse(&self.path, Some(no), format!("{what}: `{f}` is not a number")))
                    };
                    for (p, slot) in props.iter().zip(&slots) {
                        match p {
                            Property::Scalar(_, name) => {
                                let v = next(name)?;
                                if let Some(s) = slot {
                                    rows[start + s.slot] = v * s.scale;
                                }
                            }
                            Property::List(..) => {
                                let n = list_len(next("list count")?).ok_or_else(|| Error::parse(&self.path, Some(no), format!("{what}: a bad list count")))?;
                                for _ in 0..n {
                                    next("list item")?;
                                }
                            }
                        }
                    }
                    if fields.next().is_some() {
                        return Err(Error::parse(&self.path, Some(no), format!("{what}: more values than the header's properties")));
                    }
                }
                Encoding::Binary { little } => {
                    for (p, slot) in props.iter().zip(&slots) {
                        match p {
                            Property::Scalar(t, _) => {
                                self.bytes(t.size(), &what)?;
                                if let Some(s) = slot {
                                    rows[start + s.slot] = t.decode(&self.record, little) * s.scale;
                                }
                            }
                            Property::List(ct, it) => {
                                self.bytes(ct.size(), &what)?;
                                let n = list_len(ct.decode(&self.record, little)).ok_or_else(|| self.bad_count(&what))?;
                                self.bytes(n * it.size(), &what)?;
                            }
                        }
                    }
                }
            }
            if let Some(k) = (0..3).find(|&k| !rows[start + k].is_finite()) {
                let at = match self.encoding {
                    Encoding::Ascii => format!("line {}", self.offset),
                    Encoding::Binary { .. } => format!("before byte {}", self.offset),
                };
                return Err(Error::parse(&self.path, None, format!("{at}: {what} has {} = {}, not a finite coordinate", ["x", "y", "z"][k], rows[start + k])));
            }
            Ok(())
        })();
        self.vertex.properties = props;
        self.slots = slots;
        result
    }
}

impl PointReader for PlyReader {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn read(&mut self, max: usize, rows: &mut Vec<Real>) -> Result<usize> {
        let mut n = 0;
        while n < max && self.read < self.vertex.count {
            self.vertex(rows)?;
            self.read += 1;
            n += 1;
        }
        Ok(n)
    }

    fn declared(&self) -> Option<u64> {
        Some(self.vertex.count)
    }

    fn exact(&self) -> bool {
        true
    }
}

/// A list count read as a number: a non-negative integer below 2¹⁶.
fn list_len(v: Real) -> Option<usize> {
    ((0.0..65536.0).contains(&v) && v.fract() == 0.0).then_some(v as usize)
}

/// Bytes per item of an element without lists.
fn fixed_len(e: &Element) -> Option<usize> {
    e.properties
        .iter()
        .map(|p| match p {
            Property::Scalar(t, _) => Some(t.size()),
            Property::List(..) => None,
        })
        .sum()
}

/// Header lines are at most this long, and the header at most this many.
const MAX_LINE: usize = 4096;
const MAX_HEADER_LINES: u64 = 100_000;

/// The header: encoding, elements, its length in bytes and lines.
fn read_header(input: &mut BufReader<File>, path: &Path) -> Result<(Encoding, Vec<Element>, u64, u64)> {
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut len = 0u64;
    let mut no = 0u64;
    let mut raw = Vec::new();
    loop {
        raw.clear();
        let n = input.by_ref().take(MAX_LINE as u64).read_until(b'\n', &mut raw).map_err(|e| Error::io(path, e))?;
        no += 1;
        if n == 0 {
            return Err(Error::parse(path, Some(no), "the header ends without `end_header`"));
        }
        if !raw.ends_with(b"\n") || no > MAX_HEADER_LINES {
            return Err(Error::parse(path, Some(no), "is not a PLY header line (too long, or the header does not end)"));
        }
        len += n as u64;
        let line = std::str::from_utf8(&raw).map_err(|_| Error::parse(path, Some(no), "the header is not ASCII text"))?.trim();
        let bad = |why: &str| Error::parse(path, Some(no), format!("`{line}`: {why}"));
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ply"] if no == 1 => {}
            _ if no == 1 => return Err(bad("a PLY file starts with `ply`")),
            ["format", f, "1.0"] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Binary { little: true },
                    "binary_big_endian" => Encoding::Binary { little: false },
                    _ => return Err(bad("unknown format")),
                })
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count.parse().map_err(|_| bad("the count is not a non-negative integer"))?;
                elements.push(Element { name: name.to_string(), count, properties: Vec::new() });
            }
            ["property", "list", ct, it, _] => {
                let (Some(ct), Some(it)) = (Scalar::parse(ct), Scalar::parse(it)) else { return Err(bad("unknown type")) };
                if matches!(ct, Scalar::F32 | Scalar::F64) {
                    return Err(bad("a list count must have an integer type"));
                }
                elements.last_mut().ok_or_else(|| bad("a property before any element"))?.properties.push(Property::List(ct, it));
            }
            ["property", t, name] => {
                let t = Scalar::parse(t).ok_or_else(|| bad("unknown type"))?;
                elements.last_mut().ok_or_else(|| bad("a property before any element"))?.properties.push(Property::Scalar(t, name.to_string()));
            }
            ["end_header"] => break,
            _ => return Err(bad("not a PLY header line")),
        }
    }
    let encoding = encoding.ok_or_else(|| Error::parse(path, None, "the header has no `format` line"))?;
    Ok((encoding, elements, len, no))
}

/// The row layout of the vertex properties (module doc).
fn vertex_layout(path: &Path, vertex: &Element) -> Result<(Layout, Vec<Option<Slot>>)> {
    let names: Vec<Option<(Scalar, &str)>> = vertex
        .properties
        .iter()
        .map(|p| match p {
            Property::Scalar(t, n) => Some((*t, n.as_str())),
            Property::List(..) => None,
        })
        .collect();
    let find = |want: &[&str]| names.iter().position(|p| p.is_some_and(|(_, n)| want.contains(&n)));
    let (Some(x), Some(y), Some(z)) = (find(&["x"]), find(&["y"]), find(&["z"])) else {
        return Err(Error::parse(path, None, "the vertex element has no `x`, `y` and `z` properties"));
    };
    let intensity = find(&["intensity", "scalar_intensity"]);
    let rgb = match (find(&["red", "r", "diffuse_red"]), find(&["green", "g", "diffuse_green"]), find(&["blue", "b", "diffuse_blue"])) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    let mut layout = Layout { intensity: intensity.is_some(), rgb: rgb.is_some(), extra: Vec::new() };
    let mut slots = vec![None; names.len()];
    for (k, c) in [x, y, z].into_iter().enumerate() {
        slots[c] = Some(Slot { slot: k, scale: 1.0 });
    }
    let mut slot = 3;
    if let Some(i) = intensity {
        slots[i] = Some(Slot { slot, scale: 1.0 });
        slot += 1;
    }
    if let Some(rgb) = rgb {
        for (k, c) in rgb.into_iter().enumerate() {
            let scale = names[c].map_or(1.0, |(t, _)| t.colour_scale());
            slots[c] = Some(Slot { slot: slot + k, scale });
        }
        slot += 3;
    }
    for (k, p) in names.iter().enumerate() {
        let Some((_, name)) = p else { continue };
        if slots[k].is_some() {
            continue;
        }
        let dim = dimension_name(name).unwrap_or_else(|| format!("property_{}", k + 1));
        if layout.extra.iter().any(|e| e.name == dim) {
            return Err(Error::parse(path, None, format!("the vertex element has the property `{dim}` twice")));
        }
        layout.extra.push(Extra { name: dim, kind: ExtraKind::Double });
        slots[k] = Some(Slot { slot, scale: 1.0 });
        slot += 1;
    }
    Ok((layout, slots))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn read(bytes: &[u8]) -> Result<(Layout, Vec<Real>)> {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(bytes).unwrap();
        let mut r = PlyReader::open(f.path())?;
        let mut rows = Vec::new();
        while r.read(3, &mut rows)? > 0 {}
        Ok((r.layout.clone(), rows))
    }

    #[test]
    fn ascii_and_both_binary_orders_read_alike() {
        let head = |f: &str| format!("ply\nformat {f} 1.0\ncomment c\nelement vertex 2\nproperty float x\nproperty float y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty list uchar int idx\nproperty short t\nelement face 0\nend_header\n");
        let ascii = format!("{}1 2 3 255 0 1 2 7 8 -4\n4 5 6 0 0 0 0 5\n", head("ascii"));
        let mut le = head("binary_little_endian").into_bytes();
        let mut be = head("binary_big_endian").into_bytes();
        for (x, y, z, c, list, t) in [(1f32, 2f32, 3f64, [255u8, 0, 1], &[7i32, 8][..], -4i16), (4.0, 5.0, 6.0, [0, 0, 0], &[][..], 5)] {
            le.extend(x.to_le_bytes().iter().chain(&y.to_le_bytes()).chain(&z.to_le_bytes()).chain(&c).chain(&[list.len() as u8]));
            be.extend(x.to_be_bytes().iter().chain(&y.to_be_bytes()).chain(&z.to_be_bytes()).chain(&c).chain(&[list.len() as u8]));
            for v in list {
                le.extend(v.to_le_bytes());
                be.extend(v.to_be_bytes());
            }
            le.extend(t.to_le_bytes());
            be.extend(t.to_be_bytes());
        }
        for bytes in [ascii.into_bytes(), le, be] {
            let (layout, rows) = read(&bytes).unwrap();
            assert!(layout.rgb && !layout.intensity);
            assert_eq!(layout.extra, vec![Extra { name: "t".into(), kind: ExtraKind::Double }]);
            assert_eq!(rows, [1.0, 2.0, 3.0, 65535.0, 0.0, 257.0, -4.0, 4.0, 5.0, 6.0, 0.0, 0.0, 0.0, 5.0]);
        }
    }

    #[test]
    fn damaged_headers_and_bodies_are_errors() {
        let head = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        for (bytes, what) in [
            (head.as_bytes().to_vec(), "declares 2 vertices"),
            (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n".to_vec(), "no `x`, `y` and `z`"),
            (b"ply\nformat ascii 2.0\n".to_vec(), "line 2"),
            (b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n".to_vec(), "ends after line"),
            (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 nan 3\n".to_vec(), "not a finite"),
            (b"ply\nformat ascii 1.0\nelement vertex -1\n".to_vec(), "not a non-negative"),
            (b"ply\nformat ascii 1.0\nelement vertex 1\n".to_vec(), "without `end_header`"),
        ] {
            let e = read(&bytes).unwrap_err().to_string();
            assert!(e.contains(what), "{what}: {e}");
        }
    }
}
