//! C ABI of registration: the scan→BIM transform from control pairs given as
//! arrays, its quality report, and applying it to point arrays in place.

use std::ffi::{c_char, CStr};
use std::path::Path;

use super::{
    boundary, copy_str, copy_to_buffer, path_arg, free_box, invalid, map_points_in_place, null, read_points, slice_arg, to_boxed_ptr, try_ref,
    Castable, Coord, FfiResult, Out, OutArray, tunnelscan_status,
};
use crate::io::pairs::{parse_pairs, read_pairs};
use crate::math::Real;
use crate::registration::{
    register, register_points, register_robust, ControlPair, Fit, Registration, RegistrationOptions, RobustOptions, Transform, Verdict,
};

/// A registration result: the scan→BIM transform and its report. Create with
/// `tunnelscan_register_d` / `tunnelscan_register_f`, release with
/// `tunnelscan_registration_free`. Immutable.
pub struct tunnelscan_registration {
    _private: [u8; 0],
}

impl Castable for tunnelscan_registration {
    type Rust = Held;
}

/// What a registration handle holds: the fit of pairs given as arrays (plain
/// mode: no pair ids to store, they are the indices, and no per-pair
/// allocation), or the registration of named pairs (CSV input, robust mode).
pub(crate) enum Held {
    /// From `tunnelscan_register_d`/`_f` without `TUNNELSCAN_REGISTER_ROBUST`.
    Arrays(Fit),
    /// From the CSV entry points or robust mode.
    Pairs(Registration),
}

impl Held {
    fn transform(&self) -> &Transform {
        match self {
            Held::Arrays(f) => &f.transform,
            Held::Pairs(r) => &r.transform,
        }
    }

    fn pair_count(&self) -> usize {
        match self {
            Held::Arrays(f) => f.residual_norms.len(),
            Held::Pairs(r) => r.residuals.len(),
        }
    }
}

/// Flag of `tunnelscan_register_*`: estimate a uniform scale as well
/// (Umeyama 1991); off, the transform is rigid.
pub const TUNNELSCAN_REGISTER_SCALE: u32 = 1;
/// Flag of `tunnelscan_register_*`: reject gross outliers first (consensus
/// over triples of pairs, least median of squares) and fit on the rest.
pub const TUNNELSCAN_REGISTER_ROBUST: u32 = 2;

/// The quality report of a registration.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_registration_info {
    /// Number of pairs given.
    pub pairs: usize,
    /// Number of pairs rejected as outliers (robust mode only; else 0).
    pub rejected: usize,
    /// Degrees of freedom `3n − 6` (`3n − 7` with scale) over the `n` pairs used.
    pub dof: usize,
    /// RMS of the residual norms over the pairs used, metres.
    pub rms: f64,
    /// Largest residual norm over the pairs used, metres.
    pub max_residual: f64,
    /// A-posteriori σ of unit weight, metres per axis.
    pub sigma0: f64,
    /// `det R` of the rotation (+1 up to rounding: never a reflection).
    pub det: f64,
    /// The uniform scale (exactly 1 unless `TUNNELSCAN_REGISTER_SCALE`).
    pub scale: f64,
    /// 1 if the plain SVD solution was a reflection and was corrected.
    pub reflection_corrected: u32,
    /// 1 if the pairs lie close to a line, so the roll about it is weakly
    /// determined (add pairs on the walls or vault).
    pub weak_roll: u32,
}

#[allow(clippy::too_many_arguments)]
unsafe fn register_strided<T: Coord>(
    scan: *const T,
    scan_stride: usize,
    bim: *const T,
    bim_stride: usize,
    weights: *const f64,
    count: usize,
    flags: u32,
    out: *mut *mut tunnelscan_registration,
) -> tunnelscan_status {
    boundary(|| {
        let out = Out::required(out, "out")?;
        check_flags(flags)?;
        let scan = read_points(scan, count, scan_stride, "scan")?;
        let bim = read_points(bim, count, bim_stride, "bim")?;
        let weights: Option<&[Real]> = if weights.is_null() { None } else { Some(slice_arg(weights, count, "weights")?) };
        if flags & TUNNELSCAN_REGISTER_ROBUST == 0 {
            let fit = register_points(&scan, &bim, weights, &options(flags))?;
            out.write(to_boxed_ptr::<tunnelscan_registration>(Held::Arrays(fit)));
            return Ok(());
        }
        // Pair ids are the 0-based indices, so messages and rejections name them.
        let mut pairs: Vec<ControlPair> =
            scan.into_iter().zip(bim).enumerate().map(|(i, (s, b))| ControlPair::new(i.to_string(), s, b)).collect();
        if let Some(weights) = weights {
            for (p, &w) in pairs.iter_mut().zip(weights) {
                p.weight = w;
            }
        }
        fit(&pairs, flags, &out)
    })
}

/// Fits `pairs` as `flags` (checked) say and writes the handle to `out`.
unsafe fn fit(pairs: &[ControlPair], flags: u32, out: &Out<*mut tunnelscan_registration>) -> FfiResult {
    let options = options(flags);
    let reg = if flags & TUNNELSCAN_REGISTER_ROBUST != 0 {
        register_robust(pairs, &options, &RobustOptions::default())?
    } else {
        register(pairs, &options)?
    };
    out.write(to_boxed_ptr::<tunnelscan_registration>(Held::Pairs(reg)));
    Ok(())
}

fn options(flags: u32) -> RegistrationOptions {
    RegistrationOptions { estimate_scale: flags & TUNNELSCAN_REGISTER_SCALE != 0, ..Default::default() }
}

fn check_flags(flags: u32) -> FfiResult {
    if flags & !(TUNNELSCAN_REGISTER_SCALE | TUNNELSCAN_REGISTER_ROBUST) != 0 {
        return Err(invalid(format!("flags = {flags:#x}: only TUNNELSCAN_REGISTER_SCALE (1) and TUNNELSCAN_REGISTER_ROBUST (2) are defined")));
    }
    Ok(())
}

/// As `tunnelscan_register_d`, with the control pairs read from a CSV file
/// with header `id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight]` (scan =
/// source, BIM = target; the ids name the pairs in messages, residuals and
/// rejections: see `tunnelscan_registration_pair_id`).
///
/// # Safety
/// `path` is a NUL-terminated UTF-8 path; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_register_csv(path: *const c_char, flags: u32, out: *mut *mut tunnelscan_registration) -> tunnelscan_status {
    boundary(|| {
        let path = path_arg(path, "path")?;
        let out = Out::required(out, "out")?;
        check_flags(flags)?;
        fit(&read_pairs(&path)?, flags, &out)
    })
}

/// As `tunnelscan_register_csv`, with the CSV text itself (header line
/// included, rows separated by newlines); messages call it `<inline>`.
///
/// # Safety
/// `text` is a NUL-terminated UTF-8 string; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_register_csv_text(text: *const c_char, flags: u32, out: *mut *mut tunnelscan_registration) -> tunnelscan_status {
    boundary(|| {
        if text.is_null() {
            return Err(null("text"));
        }
        let text = CStr::from_ptr(text).to_str().map_err(|_| invalid("`text` is not valid UTF-8"))?;
        let out = Out::required(out, "out")?;
        check_flags(flags)?;
        fit(&parse_pairs(text, Path::new("<inline>"))?, flags, &out)
    })
}

/// Copies the id of pair `index` (input order; the 0-based index for pairs
/// given as arrays) into `buf` of `len` bytes, NUL-terminated and truncated to
/// fit, and its untruncated length to `out_n` (may be NULL). Fails with
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL` if it was truncated and
/// `TUNNELSCAN_STATUS_INVALID_PARAMETER` if `index` is not a pair.
///
/// # Safety
/// `buf` is valid for `len` bytes (NULL when `len` is 0).
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_pair_id(
    registration: *const tunnelscan_registration,
    index: usize,
    buf: *mut c_char,
    len: usize,
    out_n: *mut usize,
) -> tunnelscan_status {
    let mut id = String::new();
    let status = boundary(|| {
        let r = try_ref(registration, "registration")?;
        if index >= r.pair_count() {
            return Err(invalid(format!("pair index {index} is out of range: there are {} pairs", r.pair_count())));
        }
        id = match r {
            Held::Arrays(_) => index.to_string(),
            Held::Pairs(reg) => reg.residuals[index].id.clone(),
        };
        Ok(())
    });
    if status != tunnelscan_status::TUNNELSCAN_STATUS_OK {
        return status;
    }
    copy_str(&id, buf, len, out_n)
}

/// Computes the transform that carries scan points onto BIM points from
/// `count` ≥ 3 control pairs (paper §3.1: weighted SVD with the reflection
/// fix). Pair `i` is `scan[i]` (source) ↔ `bim[i]` (target), `double x, y, z`
/// at the start of each `*_stride`-byte record (0 = packed); its id in
/// messages is `i`. `weights` (NULL = all 1) holds `count` finite values > 0.
/// `flags` is 0 or a bitwise OR of `TUNNELSCAN_REGISTER_SCALE` and
/// `TUNNELSCAN_REGISTER_ROBUST`.
///
/// Fails with `TUNNELSCAN_STATUS_INVALID_PARAMETER` (fewer than 3 pairs,
/// non-finite values, bad weights or flags) or `TUNNELSCAN_STATUS_DEGENERATE`
/// (collinear or coincident points).
///
/// # Safety
/// `scan` and `bim` hold `count` records of their stride; `weights` is NULL or
/// holds `count` doubles; `out` is valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_register_d(
    scan: *const f64,
    scan_stride: usize,
    bim: *const f64,
    bim_stride: usize,
    weights: *const f64,
    count: usize,
    flags: u32,
    out: *mut *mut tunnelscan_registration,
) -> tunnelscan_status {
    register_strided(scan, scan_stride, bim, bim_stride, weights, count, flags, out)
}

/// As `tunnelscan_register_d` for `float` coordinates (e.g. two PCL
/// `PointXYZ` clouds, stride 16); the solution is computed in `double`.
///
/// # Safety
/// As `tunnelscan_register_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_register_f(
    scan: *const f32,
    scan_stride: usize,
    bim: *const f32,
    bim_stride: usize,
    weights: *const f64,
    count: usize,
    flags: u32,
    out: *mut *mut tunnelscan_registration,
) -> tunnelscan_status {
    register_strided(scan, scan_stride, bim, bim_stride, weights, count, flags, out)
}

/// Releases a registration. NULL is ignored.
///
/// # Safety
/// `registration` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_free(registration: *mut tunnelscan_registration) {
    free_box(registration);
}

/// Writes the scan→BIM transform as a 4×4 row-major matrix of 16 doubles
/// (`out[4r + c]`; the layout PDAL's `filters.transformation` takes in its
/// `matrix` option; last row `0 0 0 1`). A world point `p` maps to
/// `M · (p, 1)`.
///
/// # Safety
/// `registration` live; `out` valid for 16 doubles.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_matrix(registration: *const tunnelscan_registration, out: *mut f64) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(registration, "registration")?;
        let out = OutArray::new(out, 16, "out")?;
        out.copy_from(&r.transform().to_pdal_matrix());
        Ok(())
    })
}

/// The quality report: RMS, σ0, det, scale, counts.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_info_get(
    registration: *const tunnelscan_registration,
    out: *mut tunnelscan_registration_info,
) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(registration, "registration")?;
        let out = Out::required(out, "out")?;
        let info = match r {
            Held::Arrays(f) => tunnelscan_registration_info {
                pairs: f.residual_norms.len(),
                rejected: 0,
                dof: f.dof,
                rms: f.rms,
                max_residual: f.max_residual,
                sigma0: f.sigma0,
                det: f.det,
                scale: f.transform.scale,
                reflection_corrected: f.reflection_corrected as u32,
                weak_roll: (f.conditioning.verdict == Verdict::WeakRoll) as u32,
            },
            Held::Pairs(r) => tunnelscan_registration_info {
                pairs: r.residuals.len(),
                rejected: r.rejected.len(),
                dof: r.dof,
                rms: r.rms,
                max_residual: r.max_residual,
                sigma0: r.sigma0,
                det: r.det,
                scale: r.transform.scale,
                reflection_corrected: r.reflection_corrected as u32,
                weak_roll: (r.conditioning.verdict == Verdict::WeakRoll) as u32,
            },
        };
        out.write(info);
        Ok(())
    })
}

/// Copies the residual norm `|s R scan[i] + t − bim[i]|` (metres) of every pair,
/// in input order (rejected pairs included, measured against the final
/// transform), into `out[capacity]`, and the number of pairs into `out_count`.
/// With `capacity` too small nothing is copied, `out_count` is still written,
/// and the call fails with `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`.
///
/// # Safety
/// `out` is NULL or valid for `capacity` doubles; `out_count` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_residuals(
    registration: *const tunnelscan_registration,
    out: *mut f64,
    capacity: usize,
    out_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(registration, "registration")?;
        let out_count = Out::required(out_count, "out_count")?;
        match r {
            Held::Arrays(f) => copy_to_buffer(&f.residual_norms, out, capacity, &out_count, "out"),
            Held::Pairs(reg) => {
                let norms: Vec<f64> = reg.residuals.iter().map(|p| p.norm).collect();
                copy_to_buffer(&norms, out, capacity, &out_count, "out")
            }
        }
    })
}

/// Copies the 0-based input indices of the pairs rejected as outliers
/// (ascending; none without `TUNNELSCAN_REGISTER_ROBUST`) into
/// `out[capacity]`, and their number into `out_count`; buffer rules as
/// `tunnelscan_registration_residuals`.
///
/// # Safety
/// `out` is NULL or valid for `capacity` entries; `out_count` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_rejected(
    registration: *const tunnelscan_registration,
    out: *mut usize,
    capacity: usize,
    out_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(registration, "registration")?;
        let out_count = Out::required(out_count, "out_count")?;
        let ids: Vec<usize> = match r {
            Held::Arrays(_) => Vec::new(),
            Held::Pairs(reg) => reg.residuals.iter().enumerate().filter(|(_, p)| !p.inlier).map(|(i, _)| i).collect(),
        };
        copy_to_buffer(&ids, out, capacity, &out_count, "out")
    })
}

unsafe fn apply_strided<T: Coord>(registration: *const tunnelscan_registration, xyz: *mut T, count: usize, stride: usize) -> FfiResult {
    let r = try_ref(registration, "registration")?;
    let t = r.transform();
    map_points_in_place(xyz, count, stride, "xyz", |p| t.apply(p))
}

/// Applies the scan→BIM transform in place to `count` points (`double x, y, z`
/// at the start of each `stride`-byte record, 0 = packed; other bytes of a
/// record are left alone).
///
/// # Safety
/// `xyz` holds `count` writable records of `stride` bytes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_apply_d(
    registration: *const tunnelscan_registration,
    xyz: *mut f64,
    count: usize,
    stride: usize,
) -> tunnelscan_status {
    boundary(|| apply_strided(registration, xyz, count, stride))
}

/// As `tunnelscan_registration_apply_d` for `float` coordinates (computed in
/// `double`, rounded once; e.g. PCL `PointXYZ`, stride 16). Georeferenced
/// coordinates lose precision in `float`: prefer the double variant for them.
///
/// # Safety
/// As `tunnelscan_registration_apply_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_registration_apply_f(
    registration: *const tunnelscan_registration,
    xyz: *mut f32,
    count: usize,
    stride: usize,
) -> tunnelscan_status {
    boundary(|| apply_strided(registration, xyz, count, stride))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// bim = Rz(90°) scan + (10, −5, 1).
    fn pairs() -> (Vec<f64>, Vec<f64>) {
        let scan = [[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [50.0, 4.0, 6.0], [20.0, -4.0, 3.0], [70.0, 3.0, -1.0]];
        let bim: Vec<f64> = scan.iter().flat_map(|p| [-p[1] + 10.0, p[0] - 5.0, p[2] + 1.0]).collect();
        (scan.iter().flatten().copied().collect(), bim)
    }

    #[test]
    fn register_d_writes_the_pdal_matrix_and_rejects_a_blunder() {
        let (scan, mut bim) = pairs();
        let mut reg = std::ptr::null_mut();
        let st = unsafe { tunnelscan_register_d(scan.as_ptr(), 0, bim.as_ptr(), 0, std::ptr::null(), 5, 0, &mut reg) };
        assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_OK);
        let mut m = [0.0; 16];
        assert_eq!(unsafe { tunnelscan_registration_matrix(reg, m.as_mut_ptr()) }, tunnelscan_status::TUNNELSCAN_STATUS_OK);
        let expect = [0.0, -1.0, 0.0, 10.0, 1.0, 0.0, 0.0, -5.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert!(m.iter().zip(expect).all(|(a, b)| (a - b).abs() < 1e-12), "{m:?}");
        unsafe { tunnelscan_registration_free(reg) };

        bim[5] += 2.0; // pair 1, z
        let st = unsafe {
            tunnelscan_register_d(scan.as_ptr(), 0, bim.as_ptr(), 0, std::ptr::null(), 5, TUNNELSCAN_REGISTER_ROBUST, &mut reg)
        };
        assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_OK);
        let (mut ids, mut n) = ([9usize; 5], 0usize);
        let st = unsafe { tunnelscan_registration_rejected(reg, ids.as_mut_ptr(), 0, &mut n) };
        assert_eq!((st, n), (tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL, 1));
        assert_eq!(ids[0], 9, "nothing is written into a buffer that is too small");
        let st = unsafe { tunnelscan_registration_rejected(reg, ids.as_mut_ptr(), 5, &mut n) };
        assert_eq!((st, n, ids[0]), (tunnelscan_status::TUNNELSCAN_STATUS_OK, 1, 1));
        unsafe { tunnelscan_registration_free(reg) };
    }

    #[test]
    fn unknown_flags_and_degenerate_pairs_are_statuses() {
        let (scan, bim) = pairs();
        let mut reg = std::ptr::null_mut();
        let st = unsafe { tunnelscan_register_d(scan.as_ptr(), 0, bim.as_ptr(), 0, std::ptr::null(), 5, 8, &mut reg) };
        assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_INVALID_PARAMETER);
        let line = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0];
        let st = unsafe { tunnelscan_register_d(line.as_ptr(), 0, line.as_ptr(), 0, std::ptr::null(), 3, 0, &mut reg) };
        assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_DEGENERATE);
        assert!(reg.is_null());
    }
}
