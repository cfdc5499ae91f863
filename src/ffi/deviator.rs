//! C ABI of the `tunnelscan_deviator` handle: the per-point deviation of
//! `ffi/deviation.rs` one point at a time, keeping the warm start (the last
//! located station) between calls, for callers such as PDAL's stream mode.

use super::alignment::plane_arg;
use super::{
    boundary, free_box, opt_ref, read_points, to_boxed_ptr, try_mut, try_ref, Castable, Coord, Out, OutArray, tunnelscan_alignment,
    tunnelscan_point_deviation, tunnelscan_profile, tunnelscan_status,
};
use crate::section::Deviator;

/// A per-point locator and deviation cursor that keeps its warm start (the
/// last located station) between calls, for callers that pass few points at
/// a time (PDAL's stream mode, a PCL filter). Create with
/// `tunnelscan_deviator_new`, use with `tunnelscan_deviator_run_d` /
/// `_f` from one thread at a time, release with `tunnelscan_deviator_free`.
pub struct tunnelscan_deviator {
    _private: [u8; 0],
}

/// The Rust side of [`tunnelscan_deviator`].
pub(crate) struct Cursor {
    deviator: Deviator<'static>,
    hint: Option<f64>,
}

impl Castable for tunnelscan_deviator {
    type Rust = Cursor;
}

/// Creates a deviator over copies of `alignment` and `profile` (NULL: locate
/// only, deviations NaN), the cutting `plane` and `max_distance` as in
/// `tunnelscan_deviation_d`. The handles may be freed afterwards.
///
/// # Safety
/// `alignment` and `profile` are NULL or live handles; `out` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_deviator_new(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    plane: u32,
    max_distance: f64,
    out: *mut *mut tunnelscan_deviator,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let out = Out::required(out, "out")?;
        let deviator = Deviator::owned(a.clone(), opt_ref(profile), plane_arg(plane)?).with_max_distance(max_distance)?;
        out.write(to_boxed_ptr::<tunnelscan_deviator>(Cursor { deviator, hint: None }));
        Ok(())
    })
}

unsafe fn cursor_run<T: Coord>(
    cursor: *mut tunnelscan_deviator,
    xyz: *const T,
    count: usize,
    stride: usize,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let c = try_mut(cursor, "deviator")?;
        let points = read_points(xyz, count, stride, "xyz")?;
        let out = OutArray::new(out, count, "out")?;
        let out_flagged = Out::optional(out_flagged, "out_flagged")?;
        let mut flagged = 0;
        for (k, p) in points.iter().enumerate() {
            let r = c.deviator.next(p, &mut c.hint);
            flagged += usize::from(!r.is_located());
            out.set(k, (&r).into());
        }
        out_flagged.write(flagged);
        Ok(())
    })
}

/// As `tunnelscan_deviation_d`, on the calling thread, each point's search
/// starting from the previous located point's station, also across calls.
///
/// # Safety
/// `deviator` is a live handle not used by another thread during the call;
/// `xyz` holds `count` records of `stride` bytes; `out` holds `count` entries.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_deviator_run_d(
    deviator: *mut tunnelscan_deviator,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    cursor_run(deviator, xyz, count, stride, out, out_flagged)
}

/// As `tunnelscan_deviator_run_d` for `float` coordinates.
///
/// # Safety
/// As `tunnelscan_deviator_run_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_deviator_run_f(
    deviator: *mut tunnelscan_deviator,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out: *mut tunnelscan_point_deviation,
    out_flagged: *mut usize,
) -> tunnelscan_status {
    cursor_run(deviator, xyz, count, stride, out, out_flagged)
}

/// Releases a deviator. NULL is ignored.
///
/// # Safety
/// `deviator` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_deviator_free(deviator: *mut tunnelscan_deviator) {
    free_box(deviator);
}
