//! The extra-bytes dimensions of LAS 1.4 (R15 §2.5.2): their descriptors
//! in the `LASF_Spec` record 4 VLR, read and written (module doc of [`super`]).

use super::{DESCRIPTOR_LEN, DOUBLE, EXTRA_BYTES_RECORD_ID, EXTRA_BYTES_USER_ID};
use crate::math::Real;
use crate::{Error, Result};
use std::path::Path;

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

pub(super) fn c_string(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// The fields described by the header's extra-bytes VLR, with their offsets.
///
/// # Errors
/// [`crate::Error::Las`] (labelled `path`) when the record is malformed or describes
/// more bytes than the points carry.
pub fn extra_bytes_fields(header: &las::Header, path: &Path) -> Result<Vec<ExtraBytesField>> {
    Ok(parse_descriptors(header, path)?.into_iter().map(|(f, _)| f).collect())
}

/// Fields with their raw 192-byte descriptors.
pub(super) fn parse_descriptors(header: &las::Header, path: &Path) -> Result<Vec<(ExtraBytesField, Vec<u8>)>> {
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
