//! C ABI of the centreline and the design profile: handles, frames, batched
//! `locate` and per-point deviation.

use super::{
    boundary, free_box, invalid, null, path_arg, read_points, read_records, slice_arg, to_boxed_ptr, try_ref, Castable, Coord, Failure, Out,
    OutArray, tunnelscan_plane, tunnelscan_status,
};
use crate::alignment::{Alignment, LocateOptions, Pile, Plane};
use crate::math::{Point2, Point3};
use crate::profile::{ArchParams, Profile, ProfileTable};
use std::ffi::c_char;

/// A tunnel centreline (piecewise cubic Hermite through piles). Create with
/// `tunnelscan_alignment_from_piles_csv`, `tunnelscan_alignment_from_file` or
/// `tunnelscan_alignment_from_arrays`, release with `tunnelscan_alignment_free`.
/// Immutable and safe to share between threads once built.
pub struct tunnelscan_alignment {
    _private: [u8; 0],
}

impl Castable for tunnelscan_alignment {
    type Rust = Alignment;
}

/// A design profile, possibly varying by station. Create with
/// `tunnelscan_profile_from_toml` or `tunnelscan_profile_new_arch`, release
/// with `tunnelscan_profile_free`.
pub struct tunnelscan_profile {
    _private: [u8; 0],
}

impl Castable for tunnelscan_profile {
    type Rust = ProfileTable;
}

/// The section frame at a station (world coordinates, metres; unit vectors).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_frame {
    /// The station.
    pub station: f64,
    /// `C(s)`, the road-centreline point.
    pub origin: [f64; 3],
    /// Unit tangent, towards increasing station.
    pub tangent: [f64; 3],
    /// Lateral axis `u`: horizontal, pointing left.
    pub lateral: [f64; 3],
    /// Up axis `v` of the section plane.
    pub up: [f64; 3],
    /// Normal of the section plane.
    pub normal: [f64; 3],
}

/// Where a point sits relative to the centreline. All fields are NaN for a
/// point that could not be located (outside the alignment, non-finite).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_location {
    /// The station whose section plane holds the point.
    pub station: f64,
    /// Lateral coordinate `u`, positive left, metres.
    pub u: f64,
    /// Up coordinate `v` in the section plane, metres.
    pub v: f64,
    /// Distance from `C(station)`, metres.
    pub distance: f64,
}

pub(crate) fn plane_arg(plane: u32) -> Result<Plane, Failure> {
    match plane {
        x if x == tunnelscan_plane::TUNNELSCAN_PLANE_NORMAL as u32 => Ok(Plane::Normal),
        x if x == tunnelscan_plane::TUNNELSCAN_PLANE_VERTICAL as u32 => Ok(Plane::Vertical),
        other => Err(invalid(format!("plane = {other}: expected TUNNELSCAN_PLANE_NORMAL (0) or TUNNELSCAN_PLANE_VERTICAL (1)"))),
    }
}

/// Reads a piles CSV (`station,x,y,z`) and builds the centreline into `*out`.
///
/// # Safety
/// `path` is a NUL-terminated UTF-8 path; `out` is valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_from_piles_csv(
    path: *const c_char,
    out: *mut *mut tunnelscan_alignment,
) -> tunnelscan_status {
    boundary(|| {
        let path = path_arg(path, "path")?;
        let out = Out::required(out, "out")?;
        let a = crate::io::piles::read_alignment(&path)?;
        out.write(to_boxed_ptr::<tunnelscan_alignment>(a));
        Ok(())
    })
}

/// Reads a centreline file — piles CSV, LandXML 1.2 or IFC 4.3, recognised by
/// content — into `*out`. `name` picks the alignment of a design file holding
/// several (NULL: the file must hold one). A design alignment without a
/// vertical profile is level at z = 0. Consecutive elements that do not meet
/// exactly (a gap, a kink, a clothoid's curvature jump) are read past, each
/// element from its own start, as `tunnelscan alignment` does (which lists
/// them); a gap longer than its element is still an error.
///
/// # Safety
/// `path` is a NUL-terminated UTF-8 path; `name` is NULL or one; `out` is
/// valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_from_file(
    path: *const c_char,
    name: *const c_char,
    out: *mut *mut tunnelscan_alignment,
) -> tunnelscan_status {
    boundary(|| {
        let path = path_arg(path, "path")?;
        let name = if name.is_null() { None } else { Some(path_arg(name, "name")?.to_string_lossy().into_owned()) };
        let out = Out::required(out, "out")?;
        let a = crate::io::alignment::read_alignment(&path, name.as_deref(), None)?.alignment;
        out.write(to_boxed_ptr::<tunnelscan_alignment>(a));
        Ok(())
    })
}

/// Builds the centreline from `count` piles: `stations[i]` (strictly
/// increasing) and `xyz[3i..3i+3]`.
///
/// # Safety
/// `stations` holds `count` doubles, `xyz` holds `3·count`; `out` is valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_from_arrays(
    stations: *const f64,
    xyz: *const f64,
    count: usize,
    out: *mut *mut tunnelscan_alignment,
) -> tunnelscan_status {
    boundary(|| {
        if stations.is_null() {
            return Err(null("stations"));
        }
        let out = Out::required(out, "out")?;
        let points = read_points(xyz, count, 0, "xyz")?;
        let s = slice_arg(stations, count, "stations")?;
        let limit = crate::math::MAX_COORDINATE;
        if let Some(i) = (0..count).find(|&i| s[i].abs() > limit || points[i].coords.iter().any(|v| v.abs() > limit)) {
            let p = points[i];
            return Err(invalid(format!(
                "pile {} = ({:?}, {:?}, {:?}, {:?}) is beyond ±{limit:e} m (not a plausible station or coordinate)",
                i + 1,
                s[i],
                p.x,
                p.y,
                p.z
            )));
        }
        let piles = s.iter().zip(points).map(|(&station, point)| Pile { station, point }).collect();
        let a = Alignment::new(piles)?;
        out.write(to_boxed_ptr::<tunnelscan_alignment>(a));
        Ok(())
    })
}

/// Releases an alignment. NULL is ignored.
///
/// # Safety
/// `alignment` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_free(alignment: *mut tunnelscan_alignment) {
    free_box(alignment);
}

/// Writes the first and last stations.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_range(
    alignment: *const tunnelscan_alignment,
    out_start: *mut f64,
    out_end: *mut f64,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let (out_start, out_end) = (Out::required(out_start, "out_start")?, Out::required(out_end, "out_end")?);
        out_start.write(a.start());
        out_end.write(a.end());
        Ok(())
    })
}

/// The section frame at `station` for `plane` (a `tunnelscan_plane`).
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_frame(
    alignment: *const tunnelscan_alignment,
    station: f64,
    plane: u32,
    out: *mut tunnelscan_frame,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let out = Out::required(out, "out")?;
        let f = a.frame(station, plane_arg(plane)?)?;
        let v = |v: crate::math::Vector3| [v.x, v.y, v.z];
        out.write(tunnelscan_frame {
            station: f.station,
            origin: [f.origin.x, f.origin.y, f.origin.z],
            tangent: v(f.tangent),
            lateral: v(f.lateral),
            up: v(f.up),
            normal: v(f.normal),
        });
        Ok(())
    })
}

fn locate_all(a: &Alignment, points: &[Point3], plane: Plane, out: &mut [tunnelscan_location]) -> usize {
    let opts = LocateOptions::default();
    let mut hint = None;
    let mut located = 0;
    for (p, o) in points.iter().zip(out.iter_mut()) {
        *o = match a.locate_from(p, plane, hint, &opts) {
            Ok(l) => {
                hint = Some(l.station);
                located += 1;
                tunnelscan_location { station: l.station, u: l.lateral, v: l.vertical, distance: l.distance }
            }
            Err(_) => tunnelscan_location { station: f64::NAN, u: f64::NAN, v: f64::NAN, distance: f64::NAN },
        };
    }
    located
}

unsafe fn locate_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    xyz: *const T,
    count: usize,
    stride: usize,
    plane: u32,
    out: *mut tunnelscan_location,
    out_located: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let plane = plane_arg(plane)?;
        let points = read_points(xyz, count, stride, "xyz")?;
        let out = OutArray::new(out, count, "out")?;
        let out_located = Out::optional(out_located, "out_located")?;
        let mut results = vec![tunnelscan_location::default(); count];
        let located = locate_all(a, &points, plane, &mut results);
        out.copy_from(&results);
        out_located.write(located);
        Ok(())
    })
}

/// Locates `count` points (`double x, y, z` at the start of each `stride`-byte
/// record; `stride` 0 means packed) into `out[count]`. Points that cannot be
/// located get NaN fields; the number located is written to `out_located`
/// (may be NULL). Consecutive points warm-start each other, so pass scan order.
///
/// # Safety
/// `xyz` holds `count` records of `stride` bytes; `out` holds `count` entries.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_locate_d(
    alignment: *const tunnelscan_alignment,
    xyz: *const f64,
    count: usize,
    stride: usize,
    plane: u32,
    out: *mut tunnelscan_location,
    out_located: *mut usize,
) -> tunnelscan_status {
    locate_strided(alignment, xyz, count, stride, plane, out, out_located)
}

/// As `tunnelscan_alignment_locate_d` for `float` coordinates (e.g. PCL
/// `PointXYZ`, stride 16).
///
/// # Safety
/// As `tunnelscan_alignment_locate_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_alignment_locate_f(
    alignment: *const tunnelscan_alignment,
    xyz: *const f32,
    count: usize,
    stride: usize,
    plane: u32,
    out: *mut tunnelscan_location,
    out_located: *mut usize,
) -> tunnelscan_status {
    locate_strided(alignment, xyz, count, stride, plane, out, out_located)
}

/// Reads a profile TOML file (see README) into `*out`.
///
/// # Safety
/// `path` NUL-terminated UTF-8; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_profile_from_toml(path: *const c_char, out: *mut *mut tunnelscan_profile) -> tunnelscan_status {
    boundary(|| {
        let path = path_arg(path, "path")?;
        let out = Out::required(out, "out")?;
        let t = crate::io::profile::read_profile(&path)?;
        out.write(to_boxed_ptr::<tunnelscan_profile>(t));
        Ok(())
    })
}

/// The straight-wall arch template with wall height `h`, outer arch radius `r`,
/// road width `l` and lining thickness `d` (metres; the paper's values are
/// 1.56, 4.2, 7.0, 0.2), constant along the tunnel.
///
/// # Safety
/// `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_profile_new_arch(
    h: f64,
    r: f64,
    l: f64,
    d: f64,
    out: *mut *mut tunnelscan_profile,
) -> tunnelscan_status {
    boundary(|| {
        let out = Out::required(out, "out")?;
        let p = ArchParams { wall_height: h, arch_radius: r, road_width: l, lining_thickness: d };
        p.validate()?;
        out.write(to_boxed_ptr::<tunnelscan_profile>(ProfileTable::constant(Profile::Arch(p))));
        Ok(())
    })
}

/// Releases a profile. NULL is ignored.
///
/// # Safety
/// `profile` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_profile_free(profile: *mut tunnelscan_profile) {
    free_box(profile);
}

/// Signed distance of `count` section points `(u, v)` (packed or strided
/// doubles) from the design intrados at `station`: positive outside.
///
/// # Safety
/// `uv` holds `count` records of `stride` bytes; `out` holds `count` doubles.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_profile_deviation(
    profile: *const tunnelscan_profile,
    station: f64,
    uv: *const f64,
    count: usize,
    stride: usize,
    out: *mut f64,
) -> tunnelscan_status {
    boundary(|| {
        let t = try_ref(profile, "profile")?;
        if count == 0 {
            return Ok(());
        }
        let uv = read_records::<f64, 2, _>(uv, count, stride, "uv", |[u, v]| Point2::new(u, v))?;
        let out = OutArray::new(out, count, "out")?;
        if !station.is_finite() {
            return Err(invalid(format!("station {station} is not a finite number")));
        }
        let p = t.at(station);
        out.copy_from(&uv.iter().map(|q| p.deviation(q)).collect::<Vec<_>>());
        Ok(())
    })
}
