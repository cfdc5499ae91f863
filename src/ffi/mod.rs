//! The C ABI: opaque handles, status codes and the panic boundary, over the
//! library's modules. No geometry lives here.
//!
//! # Conventions (DESIGN.md, after rustls-ffi)
//! - Every export is `tunnelscan_<object>_<verb>`; the object comes first,
//!   outputs last. A `const` handle pointer means the call does not mutate it.
//! - Handles are opaque. `*_new` / `*_from_*` create them and the matching
//!   `*_free` releases them; `*_free(NULL)` does nothing. The `Castable`
//!   trait ties each handle to its Rust type and fixes that C owns it as a
//!   `Box`.
//! - Every fallible call returns a [`tunnelscan_status`]; out-parameters are
//!   written only on success. [`tunnelscan_last_error`] copies the calling
//!   thread's last message into a caller-owned buffer.
//! - No panic crosses the boundary: it becomes `TUNNELSCAN_STATUS_PANIC`.
//! - Point arrays are pointer + count + byte stride, in `double` (`_d`) and
//!   `float` (`_f`) variants, so PDAL (doubles) and PCL (`PointXYZ`: floats
//!   with padding, stride 16) layouts pass without copies. Enums cross as
//!   `uint32_t`.

#![allow(non_camel_case_types)]

mod alignment;
mod axis;
mod defaults;
mod model;
mod registration;
mod rings;
mod run;
mod section;

pub use alignment::*;
pub use axis::*;
pub use defaults::*;
pub use model::*;
pub use registration::*;
pub use rings::*;
pub use run::*;
pub use section::*;

use crate::Error;
use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// Result of every fallible call. The numbers are fixed forever: a retired
/// code stays reserved and is never reused; an unknown code means
/// `TUNNELSCAN_STATUS_INVALID_PARAMETER`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum tunnelscan_status {
    /// Success.
    TUNNELSCAN_STATUS_OK = 0,
    /// A required pointer argument was NULL.
    TUNNELSCAN_STATUS_NULL_ARGUMENT = 1,
    /// A parameter is out of range (see the message).
    TUNNELSCAN_STATUS_INVALID_PARAMETER = 2,
    /// A file or text input is malformed (the message names file and line).
    TUNNELSCAN_STATUS_PARSE_ERROR = 3,
    /// A file could not be read or written.
    TUNNELSCAN_STATUS_IO_ERROR = 4,
    /// A station or point lies outside the alignment.
    TUNNELSCAN_STATUS_OUT_OF_RANGE = 5,
    /// The input geometry is degenerate for the operation (e.g. collinear pairs).
    TUNNELSCAN_STATUS_DEGENERATE = 6,
    /// An iterative solver did not converge.
    TUNNELSCAN_STATUS_NO_CONVERGENCE = 7,
    /// A caller-provided buffer is too small; the required size was written.
    TUNNELSCAN_STATUS_BUFFER_TOO_SMALL = 8,
    /// An internal error (a bug) was caught at the boundary.
    TUNNELSCAN_STATUS_PANIC = 9,
    /// A LAS/LAZ file could not be processed.
    TUNNELSCAN_STATUS_LAS_ERROR = 10,
}

/// Which plane cuts a section at a station (crosses as `uint32_t`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum tunnelscan_plane {
    /// Through `C(s)`, normal to the tangent (the paper's).
    TUNNELSCAN_PLANE_NORMAL = 0,
    /// Vertical, normal to the horizontal part of the tangent.
    TUNNELSCAN_PLANE_VERTICAL = 1,
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

pub(crate) fn set_last_error(message: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
}

pub(crate) fn status_of(err: &Error) -> tunnelscan_status {
    use tunnelscan_status::*;
    match err {
        Error::Io { .. } => TUNNELSCAN_STATUS_IO_ERROR,
        Error::Parse { .. } => TUNNELSCAN_STATUS_PARSE_ERROR,
        Error::InvalidParameter { .. } => TUNNELSCAN_STATUS_INVALID_PARAMETER,
        Error::StationOutOfRange { .. } | Error::OutsideAlignment { .. } => TUNNELSCAN_STATUS_OUT_OF_RANGE,
        Error::Degenerate(_) => TUNNELSCAN_STATUS_DEGENERATE,
        Error::NoConvergence { .. } => TUNNELSCAN_STATUS_NO_CONVERGENCE,
        Error::Las { .. } => TUNNELSCAN_STATUS_LAS_ERROR,
        // Variants added later map here until they get their own code.
        #[allow(unreachable_patterns)]
        _ => TUNNELSCAN_STATUS_INVALID_PARAMETER,
    }
}

/// The outcome of an export body: a status with its message.
pub(crate) struct Failure(tunnelscan_status, String);

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure(status_of(&e), e.to_string())
    }
}

pub(crate) type FfiResult = Result<(), Failure>;

pub(crate) fn null(name: &str) -> Failure {
    Failure(tunnelscan_status::TUNNELSCAN_STATUS_NULL_ARGUMENT, format!("argument `{name}` is NULL"))
}

pub(crate) fn invalid(message: impl Into<String>) -> Failure {
    Failure(tunnelscan_status::TUNNELSCAN_STATUS_INVALID_PARAMETER, message.into())
}

/// Runs an export body: catches panics, records the message of any failure for
/// [`tunnelscan_last_error`], and returns the status.
pub(crate) fn boundary(body: impl FnOnce() -> FfiResult) -> tunnelscan_status {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => tunnelscan_status::TUNNELSCAN_STATUS_OK,
        Ok(Err(Failure(status, message))) => {
            set_last_error(message);
            status
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(format!("internal error (please report it): {what}"));
            tunnelscan_status::TUNNELSCAN_STATUS_PANIC
        }
    }
}

/// Ties an opaque C handle type to the Rust value it stands for. C owns every
/// handle as a `Box<Self::Rust>` created by [`to_boxed_ptr`] and released by
/// [`free_box`].
pub(crate) trait Castable {
    type Rust;
}

pub(crate) fn to_boxed_ptr<C: Castable>(value: C::Rust) -> *mut C {
    Box::into_raw(Box::new(value)).cast()
}

/// # Safety
/// `ptr` is NULL or came from [`to_boxed_ptr`] for the same `C` and was not freed.
pub(crate) unsafe fn free_box<C: Castable>(ptr: *mut C) {
    if !ptr.is_null() {
        drop(Box::from_raw(ptr.cast::<C::Rust>()));
    }
}

/// # Safety
/// `ptr` is NULL or a live handle of type `C`.
pub(crate) unsafe fn try_ref<'a, C: Castable>(ptr: *const C, name: &str) -> Result<&'a C::Rust, Failure> {
    ptr.cast::<C::Rust>().as_ref().ok_or_else(|| null(name))
}

/// Writes `value` through the out-pointer `out` (checked non-NULL first by the caller).
///
/// # Safety
/// `out` is valid for writes.
pub(crate) unsafe fn write_out<T>(out: *mut T, value: T) {
    out.write(value);
}

/// A UTF-8 path from a C string.
///
/// # Safety
/// `ptr` is NULL or a NUL-terminated string.
pub(crate) unsafe fn path_arg(ptr: *const c_char, name: &str) -> Result<PathBuf, Failure> {
    if ptr.is_null() {
        return Err(null(name));
    }
    let s = CStr::from_ptr(ptr).to_str().map_err(|_| invalid(format!("`{name}` is not valid UTF-8")))?;
    Ok(PathBuf::from(s))
}

/// A coordinate type of the strided point arrays: `double` or `float`.
pub(crate) trait Coord: Copy + Into<f64> {
    /// Rounds an `f64` result back to the array's type.
    fn from_f64(v: f64) -> Self;
}

impl Coord for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl Coord for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

/// Checks a strided array (`count` records of `stride` bytes, each starting
/// with three `T`; `stride` 0 means packed) and returns the effective stride.
fn check_strided<T>(ptr: *const T, count: usize, stride: usize, name: &str) -> Result<usize, Failure> {
    if count > 0 && ptr.is_null() {
        return Err(null(name));
    }
    let min = 3 * std::mem::size_of::<T>();
    let stride = if stride == 0 { min } else { stride };
    if stride < min || stride % std::mem::align_of::<T>() != 0 {
        return Err(invalid(format!("stride {stride} of `{name}` is below {min} bytes or not a multiple of {}", std::mem::align_of::<T>())));
    }
    if count > 0 && (ptr as usize) % std::mem::align_of::<T>() != 0 {
        return Err(invalid(format!("`{name}` is not aligned for its element type")));
    }
    check_size(count, stride, name)?;
    Ok(stride)
}

/// Refuses `count` records of `size` bytes that no array can hold (more than
/// `isize::MAX` bytes, the most Rust and C allow in one object), so an absurd
/// count fails before anything is read or allocated.
pub(crate) fn check_size(count: usize, size: usize, name: &str) -> Result<(), Failure> {
    match count.checked_mul(size) {
        Some(bytes) if isize::try_from(bytes).is_ok() => Ok(()),
        _ => Err(invalid(format!("count {count} of `{name}` is larger than any array ({size}-byte entries)"))),
    }
}

/// The `count` values at `ptr` as a slice (empty for 0, whatever `ptr`).
///
/// # Safety
/// `ptr` is NULL or valid for `count` reads of `T`.
pub(crate) unsafe fn slice_arg<'a, T>(ptr: *const T, count: usize, name: &str) -> Result<&'a [T], Failure> {
    if count == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(null(name));
    }
    if (ptr as usize) % std::mem::align_of::<T>() != 0 {
        return Err(invalid(format!("`{name}` is not aligned for its element type")));
    }
    check_size(count, std::mem::size_of::<T>(), name)?;
    Ok(std::slice::from_raw_parts(ptr, count))
}

/// Reads `count` points `xyz` from a strided array of `T` (`double` or `float`).
///
/// # Safety
/// `ptr` points to `count` records of `stride` bytes, each starting with three `T`.
pub(crate) unsafe fn read_points<T: Coord>(
    ptr: *const T,
    count: usize,
    stride: usize,
    name: &str,
) -> Result<Vec<crate::math::Point3>, Failure> {
    let stride = check_strided(ptr, count, stride, name)?;
    if count == 0 {
        return Ok(Vec::new());
    }
    let base = ptr.cast::<u8>();
    Ok((0..count)
        .map(|i| {
            let p = base.add(i * stride).cast::<T>();
            crate::math::Point3::new((*p).into(), (*p.add(1)).into(), (*p.add(2)).into())
        })
        .collect())
}

/// Replaces each of `count` strided points by `f(point)` (computed in `f64`,
/// rounded back to `T`).
///
/// # Safety
/// `ptr` points to `count` writable records of `stride` bytes, each starting with three `T`.
pub(crate) unsafe fn map_points_in_place<T: Coord>(
    ptr: *mut T,
    count: usize,
    stride: usize,
    name: &str,
    f: impl Fn(&crate::math::Point3) -> crate::math::Point3,
) -> FfiResult {
    let stride = check_strided(ptr, count, stride, name)?;
    let base = ptr.cast::<u8>();
    for i in 0..count {
        let p = base.add(i * stride).cast::<T>();
        let q = f(&crate::math::Point3::new((*p).into(), (*p.add(1)).into(), (*p.add(2)).into()));
        *p = T::from_f64(q.x);
        *p.add(1) = T::from_f64(q.y);
        *p.add(2) = T::from_f64(q.z);
    }
    Ok(())
}

/// Copies `items` into a caller buffer of `capacity` entries and writes the
/// number of items to `out_count`. A buffer that is too small (or NULL with a
/// non-zero need) gets nothing and the call fails with
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`; `out_count` still tells the size needed.
///
/// # Safety
/// `buf` is NULL or valid for `capacity` writes; `out_count` is valid for writes.
pub(crate) unsafe fn copy_to_buffer<T: Copy>(items: &[T], buf: *mut T, capacity: usize, out_count: *mut usize, name: &str) -> FfiResult {
    write_out(out_count, items.len());
    if items.is_empty() {
        return Ok(());
    }
    if buf.is_null() || capacity < items.len() {
        return Err(Failure(
            tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL,
            format!("`{name}` holds {capacity} entries but {} are needed (written to the count out-parameter)", items.len()),
        ));
    }
    std::ptr::copy_nonoverlapping(items.as_ptr(), buf, items.len());
    Ok(())
}

/// The library version, e.g. `"0.1.0"` (static storage; never free it).
#[no_mangle]
pub extern "C" fn tunnelscan_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// Copies the calling thread's last error message (UTF-8, NUL-terminated,
/// truncated to fit) into `buf` of `len` bytes and writes the untruncated
/// message length (without the NUL) to `out_n` if it is not NULL. An empty
/// message means no call has failed on this thread.
///
/// Returns `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL` if the message was truncated.
///
/// # Safety
/// `buf` is valid for `len` bytes (it may be NULL when `len` is 0).
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_last_error(buf: *mut c_char, len: usize, out_n: *mut usize) -> tunnelscan_status {
    LAST_ERROR.with(|e| copy_str(&e.borrow(), buf, len, out_n))
}

/// Copies `msg` (truncated on a char boundary to fit, NUL-terminated) into
/// `buf` of `len` bytes and its untruncated length to `out_n` (may be NULL);
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL` if it was truncated.
///
/// # Safety
/// `buf` is valid for `len` bytes (it may be NULL when `len` is 0).
pub(crate) unsafe fn copy_str(msg: &str, buf: *mut c_char, len: usize, out_n: *mut usize) -> tunnelscan_status {
    if !out_n.is_null() {
        *out_n = msg.len();
    }
    if len == 0 || buf.is_null() {
        return if msg.is_empty() { tunnelscan_status::TUNNELSCAN_STATUS_OK } else { tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL };
    }
    let mut n = msg.len().min(len - 1);
    while !msg.is_char_boundary(n) {
        n -= 1;
    }
    std::ptr::copy_nonoverlapping(msg.as_ptr(), buf.cast::<u8>(), n);
    *buf.add(n) = 0;
    if n < msg.len() { tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL } else { tunnelscan_status::TUNNELSCAN_STATUS_OK }
}

/// Always fails with `TUNNELSCAN_STATUS_PANIC` after an internal panic, so
/// bindings can test that internal errors become a status (never an abort).
#[no_mangle]
pub extern "C" fn tunnelscan_debug_force_panic() -> tunnelscan_status {
    boundary(|| panic!("forced by tunnelscan_debug_force_panic"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panic_becomes_status_and_message() {
        assert_eq!(tunnelscan_debug_force_panic(), tunnelscan_status::TUNNELSCAN_STATUS_PANIC);
        let mut buf = [0 as c_char; 128];
        let mut n = 0usize;
        let st = unsafe { tunnelscan_last_error(buf.as_mut_ptr(), buf.len(), &mut n) };
        assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_OK);
        let s = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_str().unwrap();
        assert!(s.contains("forced by") && s.len() == n);
    }

    #[test]
    fn last_error_truncates_on_a_char_boundary() {
        set_last_error("déjà vu".into());
        let mut buf = [0 as c_char; 3];
        let mut n = 0usize;
        let st = unsafe { tunnelscan_last_error(buf.as_mut_ptr(), buf.len(), &mut n) };
        assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
        assert_eq!(n, "déjà vu".len());
        assert_eq!(unsafe { CStr::from_ptr(buf.as_ptr()) }.to_str().unwrap(), "d");
    }

    #[test]
    fn strided_float_points_are_read() {
        #[repr(C)]
        struct PointXyz {
            x: f32,
            y: f32,
            z: f32,
            pad: f32,
        }
        let pts = [PointXyz { x: 1.0, y: 2.0, z: 3.0, pad: 9.0 }, PointXyz { x: 4.0, y: 5.0, z: 6.0, pad: 9.0 }];
        let v = unsafe { read_points(pts.as_ptr().cast::<f32>(), 2, 16, "p") }.ok().unwrap();
        assert_eq!(v[1], crate::math::Point3::new(4.0, 5.0, 6.0));
        assert!(unsafe { read_points(pts.as_ptr().cast::<f32>(), 2, 8, "p") }.is_err());
    }

    /// The version macros of the committed header (written by cbindgen.toml)
    /// and the CMake project version must follow Cargo.toml.
    #[test]
    fn header_and_cmake_versions_match_cargo_toml() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let header = std::fs::read_to_string(root.join("include/tunnelscan.h")).unwrap();
        for (name, value) in [
            ("MAJOR", env!("CARGO_PKG_VERSION_MAJOR")),
            ("MINOR", env!("CARGO_PKG_VERSION_MINOR")),
            ("PATCH", env!("CARGO_PKG_VERSION_PATCH")),
        ] {
            let line = format!("#define TUNNELSCAN_VERSION_{name} {value}\n");
            assert!(header.contains(&line), "include/tunnelscan.h lacks `{}`", line.trim());
        }
        let string = format!("#define TUNNELSCAN_VERSION_STRING \"{}\"", env!("CARGO_PKG_VERSION"));
        assert!(header.contains(&string), "include/tunnelscan.h lacks `{string}`");
        let cmake = std::fs::read_to_string(root.join("CMakeLists.txt")).unwrap();
        let project = format!("project(tunnelscan VERSION {} ", env!("CARGO_PKG_VERSION"));
        assert!(cmake.contains(&project), "CMakeLists.txt lacks `{project}`");
    }
}
