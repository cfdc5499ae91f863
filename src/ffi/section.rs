//! C ABI of per-point results: the deviation of every scan point from the
//! design (station, lateral, vertical, deviation), and the section slab at a
//! station (indices and section coordinates of the points it holds).
//!
//! The slab test is glue over [`Frame::to_section`](crate::alignment::Frame::to_section):
//! a point is in the slab at `s` when `|w| ≤ thickness/2` (distance to the
//! cutting plane) and `|P − C(s)| ≤ extent` (DESIGN.md, "What a section holds").

use super::{
    boundary, copy_to_buffer, free_box, invalid, null, read_points, to_boxed_ptr, try_ref, write_out, Castable, Coord,
    Failure, FfiResult, tunnelscan_alignment, tunnelscan_profile, tunnelscan_status,
};
use super::alignment::plane_arg;
use crate::alignment::{Alignment, LocateOptions, Plane};
use crate::math::{Point2, Point3};
use crate::profile::ProfileTable;

/// Where a scan point sits against the design. All four fields are NaN for a
/// point that could not be located (outside the alignment's station range, or
/// non-finite).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_point_deviation {
    /// The station whose section plane holds the point, metres of chainage.
    pub station: f64,
    /// Lateral coordinate `u`, positive left of increasing station, metres.
    pub lateral: f64,
    /// Vertical coordinate `v` in the section plane, metres above the road
    /// centreline point `C(station)`.
    pub vertical: f64,
    /// Signed distance from the design intrados at that station, metres:
    /// positive outside (overbreak), negative inside (underbreak, intrusion).
    pub deviation: f64,
}

/// Where and how thick a section slab is.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_slab_params {
    /// The station of the cut, metres of chainage (within the alignment).
    pub station: f64,
    /// Full thickness of the slab across the cutting plane, metres (> 0):
    /// points with `|w| ≤ thickness / 2` are kept.
    pub thickness: f64,
    /// Points farther than this from `C(station)` are left out, metres (> 0;
    /// 50 is the usual value), so that a plane through a curved alignment does
    /// not pick up the tunnel again far away.
    pub extent: f64,
    /// The cutting plane, a `tunnelscan_plane` (`TUNNELSCAN_PLANE_NORMAL` is the paper's).
    pub plane: u32,
}

/// A point of a section slab in the section frame at the slab's station.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_section_point {
    /// Lateral coordinate `u`, positive left of increasing station, metres.
    pub u: f64,
    /// Up coordinate `v` in the cutting plane, metres above `C(station)`.
    pub v: f64,
    /// Signed distance from the cutting plane along its normal (positive
    /// towards increasing station), metres.
    pub w: f64,
    /// Signed distance of `(u, v)` from the design intrados at the slab's
    /// station, positive outside; NaN when no profile was given.
    pub deviation: f64,
}

/// The points of a section slab, owned by the library. Create with
/// `tunnelscan_slab_new_d` / `tunnelscan_slab_new_f`, read with
/// `tunnelscan_slab_get`, release with `tunnelscan_slab_free`.
pub struct tunnelscan_slab {
    _private: [u8; 0],
}

/// The Rust side of [`tunnelscan_slab`].
pub(crate) struct Slab {
    indices: Vec<usize>,
    points: Vec<tunnelscan_section_point>,
}

impl Castable for tunnelscan_slab {
    type Rust = Slab;
}

fn deviate_all(a: &Alignment, table: &ProfileTable, points: &[Point3], plane: Plane, out: &mut [tunnelscan_point_deviation]) -> usize {
    let opts = LocateOptions::default();
    let mut hint = None;
    let mut flagged = 0;
    for (p, o) in points.iter().zip(out.iter_mut()) {
        *o = match a.locate_from(p, plane, hint, &opts) {
            Ok(l) => {
                hint = Some(l.station);
                let deviation = table.at(l.station).deviation(&Point2::new(l.lateral, l.vertical));
                tunnelscan_point_deviation { station: l.station, lateral: l.lateral, vertical: l.vertical, deviation }
            }
            Err(_) => {
                flagged += 1;
                tunnelscan_point_deviation { station: f64::NAN, lateral: f64::NAN, vertical: f64::NAN, deviation: f64::NAN }
            }
        };
    }
    flagged
}

#[allow(clippy::too_many_arguments)]
unsafe fn deviation_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    xyz: *const T,
    count: usize,
    stride: usize,
    plane: u32,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let t = try_ref(profile, "profile")?;
        let plane = plane_arg(plane)?;
        let points = read_points(xyz, count, stride, "xyz")?;
        if out.is_null() && count > 0 {
            return Err(null("out"));
        }
        let mut results = vec![tunnelscan_point_deviation::default(); count];
        let flagged = deviate_all(a, t, &points, plane, &mut results);
        if count > 0 {
            std::ptr::copy_nonoverlapping(results.as_ptr(), out, count);
        }
        if !out_flagged.is_null() {
            write_out(out_flagged, flagged);
        }
        Ok(())
    })
}

/// The station, section coordinates and deviation from the design intrados of
/// `count` scan points (`double x, y, z` at the start of each `stride`-byte
/// record, 0 = packed) into `out[count]`, using the cutting `plane` (a
/// `tunnelscan_plane`). Points that cannot be located get NaN in all four
/// fields and are counted in `*out_flagged` (may be NULL). Each point's search
/// starts from the previous point's station, so pass points in scan order.
///
/// # Safety
/// `xyz` holds `count` records of `stride` bytes; `out` holds `count` entries.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_deviation_d(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    xyz: *const f64,
    count: usize,
    stride: usize,
    plane: u32,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    deviation_strided(alignment, profile, xyz, count, stride, plane, out, out_flagged)
}

/// As `tunnelscan_deviation_d` for `float` coordinates (e.g. PCL `PointXYZ`,
/// stride 16).
///
/// # Safety
/// As `tunnelscan_deviation_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_deviation_f(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    xyz: *const f32,
    count: usize,
    stride: usize,
    plane: u32,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    deviation_strided(alignment, profile, xyz, count, stride, plane, out, out_flagged)
}

/// Cuts the slab described by `params` out of `points`. The lead should route
/// this through `crate::section` once it provides the slab.
fn cut_slab(a: &Alignment, table: Option<&ProfileTable>, params: &tunnelscan_slab_params, points: &[Point3]) -> Result<Slab, Failure> {
    if !(params.thickness.is_finite() && params.thickness > 0.0) {
        return Err(invalid(format!("thickness = {}: must be finite and > 0 (metres)", params.thickness)));
    }
    if !(params.extent.is_finite() && params.extent > 0.0) {
        return Err(invalid(format!("extent = {}: must be finite and > 0 (metres)", params.extent)));
    }
    let frame = a.frame(params.station, plane_arg(params.plane)?)?;
    let profile = table.map(|t| t.at(params.station));
    let half = params.thickness / 2.0;
    let mut slab = Slab { indices: Vec::new(), points: Vec::new() };
    for (i, p) in points.iter().enumerate() {
        let (u, v, w) = frame.to_section(p);
        if w.abs() <= half && (p - frame.origin).norm() <= params.extent {
            let deviation = profile.as_ref().map_or(f64::NAN, |pr| pr.deviation(&Point2::new(u, v)));
            slab.indices.push(i);
            slab.points.push(tunnelscan_section_point { u, v, w, deviation });
        }
    }
    Ok(slab)
}

unsafe fn slab_of<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const T,
    count: usize,
    stride: usize,
) -> Result<Slab, Failure> {
    let a = try_ref(alignment, "alignment")?;
    let table = if profile.is_null() { None } else { Some(try_ref(profile, "profile")?) };
    let params = params.as_ref().ok_or_else(|| null("params"))?;
    let points = read_points(xyz, count, stride, "xyz")?;
    cut_slab(a, table, params, &points)
}

#[allow(clippy::too_many_arguments)]
unsafe fn extract_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const T,
    count: usize,
    stride: usize,
    out_indices: *mut usize,
    out_points: *mut tunnelscan_section_point,
    capacity: usize,
    out_count: *mut usize,
) -> FfiResult {
    if out_count.is_null() {
        return Err(null("out_count"));
    }
    let slab = slab_of(alignment, profile, params, xyz, count, stride)?;
    let n = slab.indices.len();
    if n > 0 && (out_indices.is_null() || out_points.is_null() || capacity < n) {
        write_out(out_count, n);
        return Err(Failure(
            tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL,
            format!("the slab holds {n} points but the buffers hold {capacity} (the count was written to out_count)"),
        ));
    }
    copy_to_buffer(&slab.indices, out_indices, capacity, out_count, "out_indices")?;
    copy_to_buffer(&slab.points, out_points, capacity, out_count, "out_points")
}

/// Cuts the section slab `params` out of `count` points (`double x, y, z` at
/// the start of each `stride`-byte record, 0 = packed) into caller buffers of
/// `capacity` entries: the 0-based input index of each kept point, ascending,
/// and its section coordinates. `profile` may be NULL (deviations are then
/// NaN). The number of kept points is always written to `*out_count`; if it
/// exceeds `capacity`, nothing else is written and the call fails with
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL` (call again with larger buffers, or
/// use `tunnelscan_slab_new_d`).
///
/// Fails with `TUNNELSCAN_STATUS_OUT_OF_RANGE` for a station outside the
/// alignment and `TUNNELSCAN_STATUS_INVALID_PARAMETER` for a thickness or
/// extent that is not finite and > 0.
///
/// # Safety
/// `xyz` holds `count` records; `out_indices` and `out_points` are NULL or
/// valid for `capacity` entries; `out_count` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_slab_extract_d(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out_indices: *mut usize,
    out_points: *mut tunnelscan_section_point,
    capacity: usize,
    out_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| extract_strided(alignment, profile, params, xyz, count, stride, out_indices, out_points, capacity, out_count))
}

/// As `tunnelscan_slab_extract_d` for `float` coordinates (e.g. PCL
/// `PointXYZ`, stride 16).
///
/// # Safety
/// As `tunnelscan_slab_extract_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_slab_extract_f(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out_indices: *mut usize,
    out_points: *mut tunnelscan_section_point,
    capacity: usize,
    out_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| extract_strided(alignment, profile, params, xyz, count, stride, out_indices, out_points, capacity, out_count))
}

/// As `tunnelscan_slab_extract_d`, but the result is a library-owned handle
/// `*out` (read it with `tunnelscan_slab_get`, release it with
/// `tunnelscan_slab_free`).
///
/// # Safety
/// `xyz` holds `count` records; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_slab_new_d(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out: *mut *mut tunnelscan_slab,
) -> tunnelscan_status {
    boundary(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        let slab = slab_of(alignment, profile, params, xyz, count, stride)?;
        write_out(out, to_boxed_ptr::<tunnelscan_slab>(slab));
        Ok(())
    })
}

/// As `tunnelscan_slab_new_d` for `float` coordinates.
///
/// # Safety
/// As `tunnelscan_slab_new_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_slab_new_f(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out: *mut *mut tunnelscan_slab,
) -> tunnelscan_status {
    boundary(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        let slab = slab_of(alignment, profile, params, xyz, count, stride)?;
        write_out(out, to_boxed_ptr::<tunnelscan_slab>(slab));
        Ok(())
    })
}

/// Borrows the slab's contents: `*out_count` points, their input indices
/// (ascending) at `*out_indices` and section coordinates at `*out_points`.
/// The arrays stay valid until the slab is freed (they are NULL when the slab
/// is empty); do not free them.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_slab_get(
    slab: *const tunnelscan_slab,
    out_indices: *mut *const usize,
    out_points: *mut *const tunnelscan_section_point,
    out_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let s = try_ref(slab, "slab")?;
        for (p, name) in [(out_indices.is_null(), "out_indices"), (out_points.is_null(), "out_points"), (out_count.is_null(), "out_count")] {
            if p {
                return Err(null(name));
            }
        }
        let empty = s.indices.is_empty();
        write_out(out_indices, if empty { std::ptr::null() } else { s.indices.as_ptr() });
        write_out(out_points, if empty { std::ptr::null() } else { s.points.as_ptr() });
        write_out(out_count, s.indices.len());
        Ok(())
    })
}

/// Releases a slab. NULL is ignored.
///
/// # Safety
/// `slab` is NULL or a live handle, not used afterwards (nor the arrays
/// borrowed from it).
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_slab_free(slab: *mut tunnelscan_slab) {
    free_box(slab);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::profile::{ArchParams, Profile};

    /// Along +x: station = x, u = y, v = z.
    fn straight() -> Alignment {
        let piles = [0.0, 50.0, 100.0].iter().map(|&s| Pile { station: s, point: Point3::new(s, 0.0, 0.0) }).collect();
        Alignment::new(piles).unwrap()
    }

    #[test]
    fn slab_keeps_points_within_half_thickness_and_extent() {
        let a = straight();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let params = tunnelscan_slab_params { station: 40.0, thickness: 0.25, extent: 10.0, plane: 0 };
        let crown = ArchParams::PAPER.wall_height + 4.0 + 0.1;
        let points = [
            Point3::new(40.125, 0.0, crown), // on the boundary, 0.1 above the crown
            Point3::new(40.126, 0.0, 1.0),   // just beyond
            Point3::new(40.0, 10.5, 0.0),    // beyond the extent
            Point3::new(39.9, -9.0, 0.0),    // within: mountain side, 5 m outside the wall
        ];
        let slab = cut_slab(&a, Some(&table), &params, &points).ok().unwrap();
        assert_eq!(slab.indices, vec![0, 3]);
        let (p, q) = (slab.points[0], slab.points[1]);
        assert_eq!(p.w, 0.125);
        assert!((p.deviation - 0.1).abs() < 1e-12 && (p.v - crown).abs() < 1e-12);
        assert!((q.w + 0.1).abs() < 1e-12 && (q.u + 9.0).abs() < 1e-12 && (q.deviation - 5.0).abs() < 1e-12);
    }

    #[test]
    fn slab_refuses_bad_thickness_and_station() {
        let a = straight();
        for (station, thickness, extent) in [(40.0, 0.0, 1.0), (40.0, f64::NAN, 1.0), (40.0, 0.1, -1.0), (140.0, 0.1, 1.0)] {
            let params = tunnelscan_slab_params { station, thickness, extent, plane: 0 };
            assert!(cut_slab(&a, None, &params, &[]).is_err());
        }
    }

    #[test]
    fn unlocatable_points_are_nan_and_counted() {
        let a = straight();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let points = [Point3::new(30.0, 4.2, 1.0), Point3::new(-5.0, 0.0, 0.0), Point3::new(f64::NAN, 0.0, 0.0)];
        let mut out = [tunnelscan_point_deviation::default(); 3];
        assert_eq!(deviate_all(&a, &table, &points, Plane::Normal, &mut out), 2);
        assert!((out[0].station - 30.0).abs() < 1e-9 && (out[0].deviation - 0.2).abs() < 1e-9);
        assert!(out[1].deviation.is_nan() && out[2].station.is_nan());
    }
}
