//! C ABI of the section slab at a station (the indices and section
//! coordinates of the points it holds, with their deviations): into caller
//! buffers or as a `tunnelscan_slab` handle, glue over [`crate::section`]'s
//! [`slab_points`]. The slabs of many stations at once are the cutter's
//! (`ffi/cutter.rs`).

use super::alignment::plane_arg;
use super::{
    boundary, copy_to_buffer, free_box, null, opt_ref, read_points, to_boxed_ptr, try_ref, Castable, Coord, Failure, FfiResult, Out,
    tunnelscan_alignment, tunnelscan_profile, tunnelscan_status,
};
use crate::alignment::Alignment;
use crate::math::{Point2, Point3};
use crate::profile::ProfileTable;
use crate::section::{slab_points, Design, SectionPoint};

/// Where and how thick a section slab is.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_slab_params {
    /// The station of the cut, metres of chainage (within the alignment).
    pub station: f64,
    /// Full thickness of the slab across the cutting plane, metres (> 0):
    /// points with `|w| ≤ thickness / 2` are kept.
    pub thickness: f64,
    /// Points farther than this from `C(station)` within the cutting plane
    /// (`√(u² + v²)`) are left out, metres (> 0; 50 is the usual value), so
    /// that a plane through a curved alignment does not pick up the tunnel
    /// again far away.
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

impl Slab {
    /// The slab of the section at `station`: its points' record indices and
    /// section coordinates, each with its deviation from `design`.
    pub(super) fn from_points(points: &[SectionPoint], station: f64, design: &Design) -> Slab {
        Slab {
            indices: points.iter().map(|p| p.index as usize).collect(),
            points: points
                .iter()
                .map(|p| tunnelscan_section_point { u: p.u, v: p.v, w: p.w, deviation: design.deviation(station, &Point2::new(p.u, p.v)) })
                .collect(),
        }
    }
}

/// Cuts the slab described by `params` out of `points` ([`slab_points`]), with
/// each point's deviation from the design at the slab's station when a profile
/// table is given.
fn cut_slab(a: &Alignment, table: Option<&ProfileTable>, params: &tunnelscan_slab_params, points: &[Point3]) -> Result<Slab, Failure> {
    let plane = plane_arg(params.plane)?;
    let kept = slab_points(a, params.station, plane, params.thickness, params.extent, points)?;
    let design = table.map_or(Design::Absent, |t| Design::from_profile(t.at(params.station)));
    Ok(Slab::from_points(&kept, params.station, &design))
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
    let params = params.as_ref().ok_or_else(|| null("params"))?;
    let points = read_points(xyz, count, stride, "xyz")?;
    cut_slab(a, opt_ref(profile), params, &points)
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
    let out_count = Out::required(out_count, "out_count")?;
    let slab = slab_of(alignment, profile, params, xyz, count, stride)?;
    let n = slab.indices.len();
    if n > 0 && (out_indices.is_null() || out_points.is_null() || capacity < n) {
        out_count.write(n);
        return Err(Failure(
            tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL,
            format!("the slab holds {n} points but the buffers hold {capacity} (the count was written to out_count)"),
        ));
    }
    copy_to_buffer(&slab.indices, out_indices, capacity, &out_count, "out_indices")?;
    copy_to_buffer(&slab.points, out_points, capacity, &out_count, "out_points")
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

unsafe fn new_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    params: *const tunnelscan_slab_params,
    xyz: *const T,
    count: usize,
    stride: usize,
    out: *mut *mut tunnelscan_slab,
) -> FfiResult {
    let out = Out::required(out, "out")?;
    let slab = slab_of(alignment, profile, params, xyz, count, stride)?;
    out.write(to_boxed_ptr::<tunnelscan_slab>(slab));
    Ok(())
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
    boundary(|| new_strided(alignment, profile, params, xyz, count, stride, out))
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
    boundary(|| new_strided(alignment, profile, params, xyz, count, stride, out))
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
        let out_indices = Out::required(out_indices, "out_indices")?;
        let out_points = Out::required(out_points, "out_points")?;
        let out_count = Out::required(out_count, "out_count")?;
        let empty = s.indices.is_empty();
        out_indices.write(if empty { std::ptr::null() } else { s.indices.as_ptr() });
        out_points.write(if empty { std::ptr::null() } else { s.points.as_ptr() });
        out_count.write(s.indices.len());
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
pub(super) mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::profile::{ArchParams, Profile};

    /// Along +x: station = x, u = y, v = z.
    pub(in crate::ffi) fn straight() -> Alignment {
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
            Point3::new(40.1, 6.0, 8.0),     // on the extent: √(6² + 8²) = 10
        ];
        let slab = cut_slab(&a, Some(&table), &params, &points).ok().unwrap();
        assert_eq!(slab.indices, vec![0, 3, 4]);
        let (p, q) = (slab.points[0], slab.points[1]);
        assert_eq!(p.w, 0.125);
        assert!((p.deviation - 0.1).abs() < 1e-12 && (p.v - crown).abs() < 1e-12);
        assert!((q.w + 0.1).abs() < 1e-12 && (q.u + 9.0).abs() < 1e-12 && (q.deviation - 5.0).abs() < 1e-12);
    }

    #[test]
    fn slab_without_profile_has_nan_deviations() {
        let params = tunnelscan_slab_params { station: 40.0, thickness: 0.25, extent: 10.0, plane: 0 };
        let slab = cut_slab(&straight(), None, &params, &[Point3::new(40.0, 1.0, 2.0)]).ok().unwrap();
        assert_eq!(slab.indices, vec![0]);
        assert!(slab.points[0].deviation.is_nan() && (slab.points[0].v - 2.0).abs() < 1e-12);
    }

    #[test]
    fn slab_refuses_bad_thickness_and_station() {
        let a = straight();
        for (station, thickness, extent, plane) in
            [(40.0, 0.0, 1.0, 0), (40.0, f64::NAN, 1.0, 0), (40.0, 0.1, -1.0, 0), (140.0, 0.1, 1.0, 0), (40.0, 0.1, 1.0, 7)]
        {
            let params = tunnelscan_slab_params { station, thickness, extent, plane };
            assert!(cut_slab(&a, None, &params, &[]).is_err());
        }
    }
}
