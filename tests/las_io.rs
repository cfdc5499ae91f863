//! Applying a transform to real LAS/LAZ files (PDAL's test data), checked by
//! an independent reader: laspy 2 with the lazrs backend, run as `python3 -c`.
//! Tests skip (with a note) when the data or laspy is missing.

mod support;

use nalgebra::{Rotation3, Unit};
use support::shared_data;
use std::path::Path;
use std::process::Command;
use tunnelscan::io::las::LasReader;
use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::registration::Transform;

/// What applying a transform wrote: points, output scale and offset.
#[derive(Debug)]
struct Applied {
    points: u64,
    scale: [Real; 3],
    offset: [Real; 3],
}

/// `register --apply`: the scan pass with a transform stage only.
fn transform_las(input: &Path, output: &Path, t: &Transform) -> tunnelscan::Result<Applied> {
    let stages = tunnelscan::scan::Stages { transform: Some(t), ..Default::default() };
    let s = tunnelscan::scan::run(input, &stages, Some(output), &|_| ())?;
    let o = s.output_transforms.expect("an output was written");
    Ok(Applied { points: s.written, scale: [o.x.scale, o.y.scale, o.z.scale], offset: [o.x.offset, o.y.offset, o.z.offset] })
}

/// Compares `input` and `output` with laspy. argv: input, output, the 16
/// row-major matrix numbers. Every field of the point records except X, Y, Z
/// must be byte-identical; x, y, z of the output must equal the matrix applied
/// to the input's scaled coordinates within half the output scale; the output
/// scale is the input's or 0.1 mm, whichever is finer; the header keeps its
/// identity and VLRs (the WKT bit aside, which LAS 1.4 requires with point
/// formats 6–10), and its bounds enclose the points.
const LASPY_CHECK: &str = r#"
import sys, json
import numpy as np
import laspy
src, dst = sys.argv[1], sys.argv[2]
m = np.array([float(v) for v in sys.argv[3:19]]).reshape(4, 4)
a, b = laspy.read(src), laspy.read(dst)
ha, hb = a.header, b.header
assert len(a.points) == len(b.points) > 0, (len(a.points), len(b.points))
assert ha.point_format.id == hb.point_format.id
assert a.points.array.dtype == b.points.array.dtype, (a.points.array.dtype, b.points.array.dtype)
for name in a.points.array.dtype.names:
    if name in ("X", "Y", "Z"):
        continue
    assert a.points.array[name].tobytes() == b.points.array[name].tobytes(), "field %s differs" % name
assert (ha.major_version, ha.minor_version) == (hb.major_version, hb.minor_version)
# LAS 1.4 R15 requires the WKT bit (16) with point formats 6-10; the writer sets it.
wkt = 16 if ha.point_format.id >= 6 else 0
assert ha.global_encoding.value | wkt == hb.global_encoding.value, (ha.global_encoding.value, hb.global_encoding.value)
assert ha.file_source_id == hb.file_source_id
assert ha.system_identifier == hb.system_identifier
assert str(ha.uuid) == str(hb.uuid)
assert [(v.user_id, v.record_id) for v in ha.vlrs] == [(v.user_id, v.record_id) for v in hb.vlrs]
xyz = np.vstack([np.asarray(a.x), np.asarray(a.y), np.asarray(a.z)])
want = m[:3, :3] @ xyz + m[:3, 3:4]
got = np.vstack([np.asarray(b.x), np.asarray(b.y), np.asarray(b.z)])
err = np.abs(got - want).max(axis=1)
half = np.asarray(hb.scales) * 0.5
assert np.all(err <= half * (1 + 1e-6) + 1e-9), (err, hb.scales)
assert np.all(np.asarray(hb.scales) == np.minimum(np.asarray(ha.scales), 1e-4)), hb.scales
# Header bounds enclose the points, rounded outwards by at most one scale step.
step = np.asarray(hb.scales) * 1.01
lo, hi = np.asarray(hb.mins), np.asarray(hb.maxs)
assert np.all((lo <= got.min(axis=1) + 1e-9) & (lo >= got.min(axis=1) - step)), (lo, got.min(axis=1))
assert np.all((hi >= got.max(axis=1) - 1e-9) & (hi <= got.max(axis=1) + step)), (hi, got.max(axis=1))
print(json.dumps({"points": len(b.points), "max_error": err.tolist(), "scales": list(hb.scales),
                  "offsets": list(hb.offsets), "mins": list(hb.mins), "compressed": dst.endswith(".laz")}))
"#;

fn laspy_available() -> bool {
    support::python("laspy, lazrs, numpy")
}

fn laspy_check(input: &Path, output: &Path, t: &Transform) -> serde_json::Value {
    let mut args = vec![input.display().to_string(), output.display().to_string()];
    args.extend(t.to_pdal_matrix().iter().map(|v| format!("{v:?}")));
    let out = Command::new("python3").arg("-c").arg(LASPY_CHECK).args(&args).output().expect("run python3");
    assert!(out.status.success(), "laspy check failed:\n{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("laspy check prints JSON")
}

/// The centre of a file's header bounds.
fn centre(path: &Path) -> Point3 {
    let r = LasReader::open(path).unwrap();
    let b = r.header().bounds();
    Point3::new(0.5 * (b.min.x + b.max.x), 0.5 * (b.min.y + b.max.y), 0.5 * (b.min.z + b.max.z))
}

/// A 25° turn (slightly tilted axis) about the file's centre, then a shift:
/// georeferenced coordinates stay georeferenced.
fn transform_about(c: Point3) -> Transform {
    let r = *Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.1, -0.05, 1.0)), 25f64.to_radians()).matrix();
    Transform { rotation: r, translation: c.coords - r * c.coords + Vector3::new(1234.5678, -987.6543, 12.345), scale: 1.0 }
}

fn apply_and_check(input_name: &str, output_name: &str) {
    let Some(input) = shared_data(&format!("pdal/{input_name}")) else { return };
    if !laspy_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join(output_name);
    let t = transform_about(centre(&input));
    let summary = transform_las(&input, &output, &t).unwrap();
    let report = laspy_check(&input, &output, &t);
    assert_eq!(report["points"].as_u64(), Some(summary.points));
    assert_eq!(summary.scale, [1e-4; 3]);
    // Offsets sit near the data (whole metres), so the 32-bit integers keep 0.1 mm.
    let mins: Vec<Real> = report["mins"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    for (offset, min) in summary.offset.iter().zip(&mins) {
        assert_eq!(*offset, offset.round());
        assert!((offset - min).abs() < 1e5, "offset {offset} vs min {min}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file is left behind");
}

#[test]
fn simple_las_transformed_keeps_every_attribute_and_half_scale_xyz() {
    apply_and_check("las_simple.las", "simple-bim.las");
}

#[test]
fn georeferenced_autzen_las_to_laz_keeps_every_attribute_and_precision() {
    apply_and_check("las_autzen_trim.las", "autzen-bim.laz");
}

#[test]
fn autzen_laz_to_las_keeps_every_attribute_and_precision() {
    apply_and_check("laz_autzen_trim.laz", "autzen-bim.las");
}

/// Applying `T` then `T⁻¹` gives back the input coordinates to the output
/// rounding (0.05 mm per pass), whatever the georeferencing.
#[test]
fn transform_then_inverse_round_trips_georeferenced_points() {
    let Some(input) = shared_data("pdal/las_autzen_trim.las") else { return };
    let dir = tempfile::tempdir().unwrap();
    let (mid, back) = (dir.path().join("mid.laz"), dir.path().join("back.las"));
    let t = transform_about(centre(&input));
    transform_las(&input, &mid, &t).unwrap();
    transform_las(&mid, &back, &t.inverse()).unwrap();
    let (mut a, mut b) = (LasReader::open(&input).unwrap(), LasReader::open(&back).unwrap());
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    let mut worst: Real = 0.0;
    let mut count = 0;
    while a.read_chunk(10_000, &mut pa).unwrap() > 0 {
        assert_eq!(b.read_chunk(10_000, &mut pb).unwrap(), pa.len());
        for (p, q) in pa.iter().zip(&pb) {
            worst = worst.max((p.x - q.x).abs()).max((p.y - q.y).abs()).max((p.z - q.z).abs());
            assert_eq!((p.intensity, p.gps_time, p.color), (q.intensity, q.gps_time, q.color));
            count += 1;
        }
    }
    assert_eq!(count, 110_000);
    // Two roundings of at most 0.05 mm each, carried through a rotation (√3 per axis at worst).
    assert!(worst < 2.0 * 0.5e-4 * 3f64.sqrt() + 1e-9, "worst {worst}");
}

#[test]
fn bad_transforms_and_overwriting_the_input_leave_nothing() {
    let Some(input) = shared_data("pdal/las_simple.las") else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.las");
    let mut t = Transform::identity();
    t.translation.x = Real::NAN;
    let err = transform_las(&input, &out, &t).unwrap_err().to_string();
    assert!(err.contains("transform"), "{err}");
    t = Transform { scale: 0.0, ..Transform::identity() };
    assert!(transform_las(&input, &out, &t).is_err());
    assert!(!out.exists());
    let copy = dir.path().join("copy.las");
    std::fs::copy(&input, &copy).unwrap();
    let err = transform_las(&copy, &copy, &Transform::identity()).unwrap_err().to_string();
    assert!(err.contains("is the input file"), "{err}");
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(&input).unwrap());
    // A transform that throws points out of 32-bit range at the kept scale fails cleanly.
    let far = Transform { scale: 1e9, ..Transform::identity() };
    assert!(transform_las(&input, &out, &far).is_err());
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Writes a LAS 1.4 point format 7 file with laspy: every standard field
/// random (flags, classification, scan angle, channel, GPS time, colour) plus
/// two extra-bytes dimensions (a float and a 3-byte array), georeferenced.
const LASPY_MAKE_14: &str = r#"
import sys
import numpy as np
import laspy
h = laspy.LasHeader(point_format=7, version="1.4")
h.add_extra_dim(laspy.ExtraBytesParams(name="Temperature", type=np.float32, description="deg C"))
h.add_extra_dim(laspy.ExtraBytesParams(name="Codes", type="3u1", description="three codes"))
h.scales = np.array([0.001, 0.001, 0.001])
h.offsets = np.array([500000.0, 4100000.0, 300.0])
n = 5000
rng = np.random.default_rng(7)
las = laspy.LasData(h)
las.points = laspy.ScaleAwarePointRecord.zeros(n, header=h)
las.x = 500000.0 + rng.uniform(0, 500, n)
las.y = 4100000.0 + rng.uniform(0, 20, n)
las.z = 300.0 + rng.uniform(0, 10, n)
las.intensity = rng.integers(0, 65536, n)
las.return_number = rng.integers(1, 16, n)
las.number_of_returns = rng.integers(1, 16, n)
las.synthetic = rng.integers(0, 2, n)
las.key_point = rng.integers(0, 2, n)
las.withheld = rng.integers(0, 2, n)
las.overlap = rng.integers(0, 2, n)
las.scanner_channel = rng.integers(0, 4, n)
las.scan_direction_flag = rng.integers(0, 2, n)
las.edge_of_flight_line = rng.integers(0, 2, n)
las.classification = rng.integers(0, 256, n)
las.user_data = rng.integers(0, 256, n)
las.scan_angle = rng.integers(-30000, 30001, n)
las.point_source_id = rng.integers(0, 65536, n)
las.gps_time = rng.uniform(0, 1e6, n)
las.red = rng.integers(0, 65536, n)
las.green = rng.integers(0, 65536, n)
las.blue = rng.integers(0, 65536, n)
las.Temperature = rng.normal(12, 3, n).astype(np.float32)
las.Codes = rng.integers(0, 256, (n, 3)).astype(np.uint8)
las.write(sys.argv[1])
"#;

#[test]
fn las14_format7_with_extra_bytes_keeps_every_attribute() {
    if !laspy_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in14.las");
    let made = Command::new("python3").arg("-c").arg(LASPY_MAKE_14).arg(&input).output().expect("run python3");
    assert!(made.status.success(), "laspy could not write the input:\n{}", String::from_utf8_lossy(&made.stderr));
    for name in ["out14.las", "out14.laz"] {
        let output = dir.path().join(name);
        let t = transform_about(centre(&input));
        let summary = transform_las(&input, &output, &t).unwrap();
        assert_eq!(summary.points, 5000);
        laspy_check(&input, &output, &t);
    }
}

/// argv: input, output. The output holds every field of the input unchanged
/// (x, y, z to half the output scale, which may be finer than the input's)
/// plus `Station` = point index and `Deviation` = −index/1000 (doubles).
const LASPY_CHECK_EXTRA: &str = r#"
import sys
import numpy as np
import laspy
a, b = laspy.read(sys.argv[1]), laspy.read(sys.argv[2])
assert len(a.points) == len(b.points)
for name in a.points.array.dtype.names:
    if name in ("X", "Y", "Z"):
        continue
    assert a.points.array[name].tobytes() == b.points.array[name].tobytes(), "field %s differs" % name
for k, axis in enumerate("xyz"):
    assert np.abs(np.asarray(a[axis]) - np.asarray(b[axis])).max() <= b.header.scales[k] / 2 + 1e-9, axis
i = np.arange(len(b.points), dtype=np.float64)
assert b.points.array["Station"].dtype == np.float64
assert np.array_equal(np.asarray(b["Station"]), i)
assert np.array_equal(np.asarray(b["Deviation"]), -i / 1000.0)
print("ok")
"#;

#[test]
fn records_copied_with_new_extra_dimensions_keep_every_input_byte() {
    use tunnelscan::io::las::{ExtraDimension, LasWriter, LasWriterOptions};
    if !laspy_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in14.las");
    let made = Command::new("python3").arg("-c").arg(LASPY_MAKE_14).arg(&input).output().expect("run python3");
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let output = dir.path().join("with-extra.laz");
    let mut reader = LasReader::open(&input).unwrap();
    let t = *reader.header().transforms();
    let options = LasWriterOptions {
        extra_dimensions: vec![ExtraDimension::new("Station", "chainage (m)"), ExtraDimension::new("Deviation", "(m)")],
        ..Default::default()
    };
    let mut writer = LasWriter::create(&output, reader.header(), &options).unwrap();
    let mut index = 0u32;
    loop {
        let records = reader.read_records(1000).unwrap();
        if records.is_empty() {
            break;
        }
        for (record, ((x, y), z)) in records.raw_bytes().chunks_exact(records.record_len()).zip(records.x().zip(records.y()).zip(records.z())) {
            assert!((x - t.x.direct(i32::from_le_bytes(record[0..4].try_into().unwrap()))).abs() < 1e-9);
            let i = Real::from(index);
            writer.write_record(record, &Point3::new(x, y, z), &[i, -i / 1000.0]).unwrap();
            index += 1;
        }
    }
    assert!(writer.write_record(&[0u8; 3], &Point3::origin(), &[0.0, 0.0]).unwrap_err().to_string().contains("bytes"));
    assert_eq!(writer.finish().unwrap(), 5000);
    let out = Command::new("python3").arg("-c").arg(LASPY_CHECK_EXTRA).arg(&input).arg(&output).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// LAZ is decompressed in batches of many LASzip chunks and handed out in
/// the chunks asked for: small and odd chunk sizes give the points of one
/// whole read.
#[test]
fn laz_read_in_small_chunks_gives_the_points_of_one_read() {
    let Some(input) = shared_data("pdal/laz_autzen_trim.laz") else { return };
    let mut whole = Vec::new();
    LasReader::open(&input).unwrap().read_chunk(usize::MAX, &mut whole).unwrap();
    assert_eq!(whole.len(), 110_000);
    let mut reader = LasReader::open(&input).unwrap();
    let (mut chunk, mut all) = (Vec::new(), Vec::new());
    while reader.read_chunk(7_777, &mut chunk).unwrap() > 0 {
        assert!(chunk.len() <= 7_777);
        all.append(&mut chunk);
    }
    assert_eq!(all, whole);
}
