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
mod extra_bytes;
mod reader;
mod writer;

pub use extra_bytes::{extra_bytes_fields, ExtraBytesField, ExtraDimension};
pub(crate) use extra_bytes::{data_type_size, descriptor, is_extra_bytes_vlr};
pub use reader::LasReader;
pub(crate) use writer::unrepresentable;
pub use writer::{output_transforms, LasWriter, LasWriterOptions};

use crate::math::{Point3, Real};
use crate::Error;
use std::path::Path;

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
pub(crate) const LASZIP_RECORD_ID: u16 = 22204;

pub(crate) fn las_error(path: &Path, e: las::Error) -> Error {
    Error::Las { path: path.to_path_buf(), message: e.to_string() }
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

/// The header's bounds as points, when they describe a non-empty box.
pub fn header_bounds(header: &las::Header) -> Option<(Point3, Point3)> {
    let b = header.bounds();
    let lo = Point3::new(b.min.x, b.min.y, b.min.z);
    let hi = Point3::new(b.max.x, b.max.y, b.max.z);
    (header.number_of_points() > 0).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::extra_bytes::c_string;
    use super::writer::Target;
    use super::*;
    use crate::Result;
    use std::fs::File;
    use std::io::{BufWriter, Seek, SeekFrom, Write};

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
