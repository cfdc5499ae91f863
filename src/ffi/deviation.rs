//! C ABI of the deviation of every scan point from the design (station, `u`,
//! `v`, deviation) in one batch call: glue over [`crate::section`]'s
//! [`Deviator`] (warm-started locate), run in parallel by the library's one
//! parallel deviation ([`crate::scan::deviations`], the scan pass's blocks). One point at a time with the warm start kept between calls is the
//! `tunnelscan_deviator` handle (`ffi/deviator.rs`).

use super::alignment::plane_arg;
use super::{boundary, opt_ref, read_points, try_ref, Coord, Failure, Out, OutArray, tunnelscan_alignment, tunnelscan_profile, tunnelscan_status};
use crate::alignment::Alignment;
use crate::math::Point3;
use crate::section::{Deviator, PointResult};

/// Where a scan point sits against the design. All four fields are NaN for a
/// point that could not be located (outside the alignment's station range, or
/// non-finite).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_point_deviation {
    /// The station whose section plane holds the point, metres of chainage.
    pub station: f64,
    /// Lateral coordinate `u`, positive left of increasing station, metres
    /// (the LAS/PDAL dimension `Lateral`).
    pub u: f64,
    /// Up coordinate `v` in the section plane, metres above the road
    /// centreline point `C(station)` (the LAS/PDAL dimension `Vertical`).
    pub v: f64,
    /// Signed distance from the design intrados at that station, metres:
    /// positive outside (overbreak), negative inside (underbreak, intrusion);
    /// NaN when no profile was given.
    pub deviation: f64,
}

impl From<&PointResult> for tunnelscan_point_deviation {
    fn from(r: &PointResult) -> Self {
        tunnelscan_point_deviation { station: r.station, u: r.lateral, v: r.vertical, deviation: r.deviation }
    }
}

/// Writes the result of each of `points` into `out` (same length): the
/// library's one parallel deviation ([`crate::scan::deviations`], the scan
/// pass's blocks); returns the number flagged.
fn deviate_all(deviator: &Deviator, points: &[Point3], out: &mut [tunnelscan_point_deviation]) -> usize {
    let results = crate::scan::deviations(deviator, points);
    for (o, r) in out.iter_mut().zip(&results) {
        *o = r.into();
    }
    results.iter().filter(|r| !r.is_located()).count()
}

/// The deviator of a profile handle that may be NULL (located only).
unsafe fn deviator_of<'a>(
    a: &'a Alignment,
    profile: *const tunnelscan_profile,
    plane: u32,
    max_distance: f64,
) -> Result<Deviator<'a>, Failure> {
    let plane = plane_arg(plane)?;
    let d = match opt_ref(profile) {
        Some(t) => Deviator::new(a, t, plane),
        None => Deviator::owned(a.clone(), None, plane),
    };
    Ok(d.with_max_distance(max_distance)?)
}

#[allow(clippy::too_many_arguments)]
unsafe fn deviation_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    xyz: *const T,
    count: usize,
    stride: usize,
    plane: u32,
    max_distance: f64,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let deviator = deviator_of(a, profile, plane, max_distance)?;
        let points = read_points(xyz, count, stride, "xyz")?;
        let out = OutArray::new(out, count, "out")?;
        let out_flagged = Out::optional(out_flagged, "out_flagged")?;
        // Each parallel block warm-starts from its own first point; the
        // located station does not depend on the hint (to the locator's
        // 1e-9 m tolerance), so the results are those of one sequential pass.
        let mut results = vec![tunnelscan_point_deviation::default(); count];
        let flagged = deviate_all(&deviator, &points, &mut results);
        out.copy_from(&results);
        out_flagged.write(flagged);
        Ok(())
    })
}

/// The station, section coordinates and deviation from the design intrados of
/// `count` scan points (`double x, y, z` at the start of each `stride`-byte
/// record, 0 = packed) into `out[count]`, using the cutting `plane` (a
/// `tunnelscan_plane`). `profile` may be NULL: points are then located only
/// (deviation NaN). Points that cannot be located, and points farther than
/// `max_distance` metres from `C(station)` (`INFINITY`: no limit; must be
/// positive), get NaN in all four fields and are counted in `*out_flagged` (may be
/// NULL). The results do not depend on the order of the points (to 1e-9 m),
/// but scan order is fastest: each point's search starts from the previous
/// point's station. Batches of more than 16384 points are processed in
/// parallel. For one point at a time, use a `tunnelscan_deviator`.
///
/// # Safety
/// `xyz` holds `count` records of `stride` bytes; `out` holds `count` entries.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_deviation_d(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    xyz: *const f64,
    count: usize,
    stride: usize,
    plane: u32,
    max_distance: f64,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    deviation_strided(alignment, profile, xyz, count, stride, plane, max_distance, out, out_flagged)
}

/// As `tunnelscan_deviation_d` for `float` coordinates (e.g. PCL `PointXYZ`,
/// stride 16).
///
/// # Safety
/// As `tunnelscan_deviation_d`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_deviation_f(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    xyz: *const f32,
    count: usize,
    stride: usize,
    plane: u32,
    max_distance: f64,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    deviation_strided(alignment, profile, xyz, count, stride, plane, max_distance, out, out_flagged)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::{Pile, Plane};
    use crate::ffi::slab::tests::straight;
    use crate::math::Point2;
    use crate::profile::{ArchParams, Profile, ProfileTable};

    /// A 200 m alignment curving left on a 150 m radius with a 2 % grade
    /// (piles every 10 m), and points around it in scan order: rings of 25
    /// points every 0.25 m of station, inside and outside the arch, plus a few
    /// past either end.
    fn curve_and_scan() -> (Alignment, Vec<Point3>) {
        let r = 150.0;
        let on_curve = |s: f64| Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.02 * s);
        let a = Alignment::new((0..=20).map(|i| Pile { station: 10.0 * i as f64, point: on_curve(10.0 * i as f64) }).collect()).unwrap();
        let mut points = Vec::new();
        for ring in 0..796 {
            let s = 0.05 + 0.25 * ring as f64;
            let c = on_curve(s);
            let (left, up) = (Point3::new(-(s / r).sin(), (s / r).cos(), 0.0).coords, Point3::new(0.0, 0.0, 1.0).coords);
            for k in 0..25 {
                let angle = std::f64::consts::PI * k as f64 / 24.0;
                let radius = 4.0 + 0.3 * ((ring * 7 + k) % 11) as f64 / 10.0 - 0.15;
                points.push(c + left * (radius * angle.cos()) + up * (1.56 + radius * angle.sin()));
            }
        }
        points.extend([Point3::new(-3.0, 0.0, 0.0), Point3::new(f64::NAN, 1.0, 1.0), on_curve(230.0)]);
        (a, points)
    }

    #[test]
    fn unlocatable_points_are_nan_and_counted() {
        let a = straight();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let points = [Point3::new(30.0, 4.2, 1.0), Point3::new(-5.0, 0.0, 0.0), Point3::new(f64::NAN, 0.0, 0.0)];
        let mut out = [tunnelscan_point_deviation::default(); 3];
        assert_eq!(deviate_all(&Deviator::new(&a, &table, Plane::Normal), &points, &mut out), 2);
        assert!((out[0].station - 30.0).abs() < 1e-9 && (out[0].deviation - 0.2).abs() < 1e-9);
        assert!(out[1].deviation.is_nan() && out[2].station.is_nan());
    }

    /// Chunking changes only where each warm start begins, and short batches
    /// take the bracketing solver; every point must get what that solver gives
    /// it alone, cold (to 1e-9 m), for any batch, chunking and point order.
    #[test]
    fn chunked_parallel_deviation_matches_cold_locate_of_each_point() {
        let (a, mut points) = curve_and_scan();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let n = points.len();
        for plane in [Plane::Normal, Plane::Vertical] {
            let cold: Vec<Option<(f64, f64, f64)>> =
                points.iter().map(|p| a.locate(p, plane).ok().map(|l| (l.station, l.lateral, l.vertical))).collect();
            assert_eq!(cold.iter().filter(|c| c.is_none()).count(), 3);
            // Batch ranges: all of it (parallel blocks), a short batch, the
            // shortest Deviator batch, the flagged tail.
            for range in [0..n, 5000..5010, 5000..5064, n - 70..n] {
                let mut out = vec![tunnelscan_point_deviation::default(); range.len()];
                let expected = &cold[range.clone()];
                let flagged = deviate_all(&Deviator::new(&a, &table, plane), &points[range.clone()], &mut out);
                assert_eq!(flagged, expected.iter().filter(|c| c.is_none()).count());
                for (i, (o, c)) in out.iter().zip(expected).enumerate() {
                    match c {
                        None => assert!(o.station.is_nan() && o.u.is_nan() && o.v.is_nan() && o.deviation.is_nan()),
                        Some((s, u, v)) => {
                            let d = table.at(*s).deviation(&Point2::new(*u, *v));
                            let err = [o.station - s, o.u - u, o.v - v, o.deviation - d];
                            assert!(err.iter().all(|e| e.abs() <= 1e-9), "point {i} of {range:?}: {err:?}");
                        }
                    }
                }
            }
        }
        // Reversed order: the same answers, point by point.
        let mut forward = vec![tunnelscan_point_deviation::default(); n];
        deviate_all(&Deviator::new(&a, &table, Plane::Normal), &points, &mut forward);
        points.reverse();
        let mut out = vec![tunnelscan_point_deviation::default(); n];
        deviate_all(&Deviator::new(&a, &table, Plane::Normal), &points, &mut out);
        for (f, r) in forward.iter().zip(out.iter().rev()) {
            assert!(f.station.is_nan() && r.station.is_nan() || (f.station - r.station).abs() <= 1e-9);
        }
    }
}
