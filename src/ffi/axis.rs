//! C ABI of the as-built axis ([`crate::axis`]): the axis of a tunnel's
//! scan points as a new centreline handle.

use super::{boundary, opt_ref, read_points, to_boxed_ptr, tunnelscan_alignment, tunnelscan_profile, tunnelscan_status, Coord, Out};
use crate::axis::{derive, AxisOptions, Design};

unsafe fn axis_strided<T: Coord>(
    xyz: *const T,
    count: usize,
    stride: usize,
    design: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    every: f64,
    out: *mut *mut tunnelscan_alignment,
) -> tunnelscan_status {
    boundary(|| {
        let out = Out::required(out, "out")?;
        let points = read_points(xyz, count, stride, "xyz")?;
        let (alignment, profiles) = (opt_ref(design), opt_ref(profile));
        let opts = AxisOptions { every, ..AxisOptions::default() };
        let built = derive(&points, Design { alignment, profiles }, &opts)?;
        out.write(to_boxed_ptr::<tunnelscan_alignment>(built.alignment));
        Ok(())
    })
}

/// Derives the as-built axis of the tunnel in `count` scan points (`double`
/// x, y, z at the start of each `stride`-byte record; 0 = packed) into a new
/// centreline `*out` (free with `tunnelscan_alignment_free`): axis points
/// every `every` metres of station (1.0 is the command line's default),
/// every other option at its default (README "As-built axis"). `design`
/// (the seed and the stations) and `profile` (circle: circle centres; other:
/// the template's offset; NULL: contour centroids) may be NULL.
///
/// # Safety
/// `xyz` points to `count` records of `stride` bytes; `design` and
/// `profile` are NULL or valid handles; `out` is valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_axis_from_points_d(
    xyz: *const f64,
    count: usize,
    stride: usize,
    design: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    every: f64,
    out: *mut *mut tunnelscan_alignment,
) -> tunnelscan_status {
    axis_strided(xyz, count, stride, design, profile, every, out)
}

/// [`tunnelscan_axis_from_points_d`] for `float` points (PCL's `PointXYZ`:
/// stride 16).
///
/// # Safety
/// As [`tunnelscan_axis_from_points_d`].
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_axis_from_points_f(
    xyz: *const f32,
    count: usize,
    stride: usize,
    design: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    every: f64,
    out: *mut *mut tunnelscan_alignment,
) -> tunnelscan_status {
    axis_strided(xyz, count, stride, design, profile, every, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi::tunnelscan_alignment_free;
    use crate::math::Point3;

    #[test]
    fn the_axis_of_a_tube_is_its_centreline() {
        // A tube of radius 3 m along x at y = 2, z = 5, points every 2° and 5 cm.
        let mut xyz = Vec::new();
        for i in 0..400 {
            for k in 0..180 {
                let t = (2.0 * k as f64).to_radians();
                xyz.extend([0.05 * i as f64, 2.0 + 3.0 * t.cos(), 5.0 + 3.0 * t.sin()]);
            }
        }
        let mut out = std::ptr::null_mut();
        let s = unsafe { tunnelscan_axis_from_points_d(xyz.as_ptr(), xyz.len() / 3, 0, std::ptr::null(), std::ptr::null(), 1.0, &mut out) };
        assert_eq!(s, tunnelscan_status::TUNNELSCAN_STATUS_OK);
        let a = unsafe { opt_ref(out) }.unwrap();
        let p = a.position((a.start() + a.end()) / 2.0).unwrap();
        assert!((p - Point3::new(p.x, 2.0, 5.0)).norm() < 1e-3, "{p}");
        unsafe { tunnelscan_alignment_free(out) };
        let s = unsafe { tunnelscan_axis_from_points_d(xyz.as_ptr(), 10, 0, std::ptr::null(), std::ptr::null(), 1.0, &mut out) };
        assert_eq!(s, tunnelscan_status::TUNNELSCAN_STATUS_DEGENERATE);
    }
}
