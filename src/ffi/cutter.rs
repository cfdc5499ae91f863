//! C ABI of the `tunnelscan_cutter` handle: the slabs of many sections at
//! once over [`crate::section`]'s [`SectionCutter`] (a point is in the slab at
//! `s` when `|w| ≤ thickness/2` and `√(u² + v²) ≤ extent`; DESIGN.md, "What a
//! section holds"), stations from a [`StationList`], the routing of point
//! arrays to them, and the cutting of a scan file over the library's pass
//! ([`crate::scan::run`]; a COPC file is read by octree node) into slabs.

use super::alignment::plane_arg;
use super::slab::Slab;
use super::{
    boundary, free_box, invalid, null, opt_ref, path_arg, read_points, slice_arg, to_boxed_ptr, try_ref, Castable, Coord, Out, OutArray,
    tunnelscan_alignment, tunnelscan_profile, tunnelscan_section_point, tunnelscan_slab, tunnelscan_status,
};
use crate::math::Point2;
use crate::scan::Stages;
use crate::section::{Design, SectionCutter, SliceOptions, StationList};
use std::ffi::c_char;

/// Which stations to cut: `at_count` explicit stations at `at` (may be NULL
/// when 0) and, when `every` > 0, a grid `from, from + every, … ≤ to`
/// (`from`/`to` NaN: the alignment's ends). Stations outside the alignment
/// (beyond 1e-6 m) are an error naming them; the result is sorted, with
/// stations closer than 1 mm merged (the crate's `StationList`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct tunnelscan_station_list {
    /// Explicit stations, metres (NULL when `at_count` is 0).
    pub at: *const f64,
    /// Number of explicit stations.
    pub at_count: usize,
    /// Grid spacing, metres; 0 for no grid.
    pub every: f64,
    /// First grid station, metres; NaN for the alignment's start.
    pub from: f64,
    /// Last grid station, metres; NaN for the alignment's end.
    pub to: f64,
}

/// The slabs of many sections, for routing points to them in one call per
/// batch. Create with `tunnelscan_cutter_new`, release with
/// `tunnelscan_cutter_free`.
pub struct tunnelscan_cutter {
    _private: [u8; 0],
}

/// The Rust side of [`tunnelscan_cutter`].
pub(crate) struct Cutter {
    cutter: SectionCutter,
    stations: Vec<f64>,
    design: Design,
}

impl Castable for tunnelscan_cutter {
    type Rust = Cutter;
}

/// Creates the slabs at the stations of `list`, `thickness` and `extent`
/// metres and the cutting `plane` (as in `tunnelscan_slab_params`); `profile`
/// may be NULL (deviations NaN). Sections are numbered 0, 1, … in increasing
/// station (`tunnelscan_cutter_station`).
///
/// # Safety
/// Handles NULL or live; `list` valid, its `at` valid for `at_count`
/// doubles; `out` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_new(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    list: *const tunnelscan_station_list,
    thickness: f64,
    extent: f64,
    plane: u32,
    out: *mut *mut tunnelscan_cutter,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let list = list.as_ref().ok_or_else(|| null("list"))?;
        let out = Out::required(out, "out")?;
        let at = slice_arg(list.at, list.at_count, "list.at")?.to_vec();
        let stations = StationList {
            at,
            every: (list.every != 0.0).then_some(list.every),
            from: (!list.from.is_nan()).then_some(list.from),
            to: (!list.to.is_nan()).then_some(list.to),
        }
        .resolve(a.start(), a.end())?;
        let opts = SliceOptions { plane: plane_arg(plane)?, thickness, extent };
        let cutter = SectionCutter::new(a, &stations, &opts)?;
        let design = opt_ref(profile).map_or(Design::Absent, Design::new);
        out.write(to_boxed_ptr::<tunnelscan_cutter>(Cutter { cutter, stations, design }));
        Ok(())
    })
}

/// The number of sections of `cutter` into `*out`.
///
/// # Safety
/// `cutter` a live handle; `out` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_count(cutter: *const tunnelscan_cutter, out: *mut usize) -> tunnelscan_status {
    boundary(|| {
        let c = try_ref(cutter, "cutter")?;
        Out::required(out, "out")?.write(c.stations.len());
        Ok(())
    })
}

/// The station of section `index` into `*out`.
///
/// # Safety
/// `cutter` a live handle; `out` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_station(
    cutter: *const tunnelscan_cutter,
    index: usize,
    out: *mut f64,
) -> tunnelscan_status {
    boundary(|| {
        let c = try_ref(cutter, "cutter")?;
        let out = Out::required(out, "out")?;
        let s = c.stations.get(index).ok_or_else(|| {
            invalid(format!("section index {index} is out of range: the cutter has {} sections", c.stations.len()))
        })?;
        out.write(*s);
        Ok(())
    })
}

unsafe fn route_strided<T: Coord>(
    cutter: *const tunnelscan_cutter,
    xyz: *const T,
    count: usize,
    stride: usize,
    out_section: *mut i64,
    out_points: *mut tunnelscan_section_point,
) -> tunnelscan_status {
    boundary(|| {
        let c = try_ref(cutter, "cutter")?;
        let points = read_points(xyz, count, stride, "xyz")?;
        let (out_section, out_points) = (OutArray::new(out_section, count, "out_section")?, OutArray::new(out_points, count, "out_points")?);
        let mut buckets = c.cutter.buckets();
        c.cutter.route(&points, 0, &mut buckets);
        let mut section = vec![-1i64; count];
        let none = tunnelscan_section_point { u: f64::NAN, v: f64::NAN, w: f64::NAN, deviation: f64::NAN };
        let mut coords = vec![none; count];
        // Sections are in increasing station; the first that holds a point wins.
        for (k, pts) in buckets.points.iter().enumerate() {
            for p in pts {
                let i = p.index as usize;
                if section[i] < 0 {
                    section[i] = k as i64;
                    let deviation = c.design.deviation(c.stations[k], &Point2::new(p.u, p.v));
                    coords[i] = tunnelscan_section_point { u: p.u, v: p.v, w: p.w, deviation };
                }
            }
        }
        out_section.copy_from(&section);
        out_points.copy_from(&coords);
        Ok(())
    })
}

/// Routes `count` points (`double x, y, z` at the start of each
/// `stride`-byte record, 0 = packed) to the cutter's slabs: `out_section[i]`
/// is the index of the lowest-station section whose slab holds point `i`, or
/// -1, and `out_points[i]` its section coordinates there (NaN for -1).
///
/// # Safety
/// `cutter` a live handle; `xyz` holds `count` records; both outputs hold
/// `count` entries.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_route_d(
    cutter: *const tunnelscan_cutter,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out_section: *mut i64,
    out_points: *mut tunnelscan_section_point,
) -> tunnelscan_status {
    route_strided(cutter, xyz, count, stride, out_section, out_points)
}

/// As `tunnelscan_cutter_route_d` for `float` coordinates.
///
/// # Safety
/// As `tunnelscan_cutter_route_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_route_f(
    cutter: *const tunnelscan_cutter,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out_section: *mut i64,
    out_points: *mut tunnelscan_section_point,
) -> tunnelscan_status {
    route_strided(cutter, xyz, count, stride, out_section, out_points)
}

/// Cuts the cutter's sections from the scan file at `path` (LAS, LAZ or
/// COPC) in one pass of the library's scan reader, as the CLI's `section`
/// does: of a COPC file only the octree nodes that meet the slabs are read.
/// `out_slabs[k]` (the array holds `capacity` handles, at least the
/// cutter's count) receives the slab of section `k`: the 0-based index of
/// each of its points among the file's records (ascending) and its section
/// coordinates, with its deviation when the cutter has a profile. Release
/// each with `tunnelscan_slab_free`. `*out_decoded` (may be NULL) receives
/// the number of point records decoded: all of a LAS or LAZ file, those of
/// the nodes read of a COPC file.
///
/// Fails with `TUNNELSCAN_STATUS_IO_ERROR` for a file that cannot be read and
/// `TUNNELSCAN_STATUS_LAS_ERROR` for one that is not a valid LAS/LAZ/COPC
/// file, both naming it; nothing is written then.
///
/// # Safety
/// `cutter` a live handle; `path` NULL or a NUL-terminated string;
/// `out_slabs` NULL or valid for `capacity` handles; `out_decoded` NULL or
/// valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_scan_file(
    cutter: *const tunnelscan_cutter,
    path: *const c_char,
    out_slabs: *mut *mut tunnelscan_slab,
    capacity: usize,
    out_decoded: *mut u64,
) -> tunnelscan_status {
    boundary(|| {
        let c = try_ref(cutter, "cutter")?;
        let path = path_arg(path, "path")?;
        let out_slabs = OutArray::new(out_slabs, capacity, "out_slabs")?;
        let out_decoded = Out::optional(out_decoded, "out_decoded")?;
        let n = c.stations.len();
        if capacity < n {
            return Err(invalid(format!("out_slabs holds {capacity} handles but the cutter has {n} sections")));
        }
        let stages = Stages { sections: Some(&c.cutter), ..Stages::default() };
        let pass = crate::scan::run(&path, &stages, None, &|_| ())?;
        let buckets = pass.slabs.unwrap_or_else(|| c.cutter.buckets());
        for (k, (points, station)) in buckets.points.iter().zip(&c.stations).enumerate() {
            out_slabs.set(k, to_boxed_ptr::<tunnelscan_slab>(Slab::from_points(points, *station, &c.design)));
        }
        out_decoded.write(pass.decoded);
        Ok(())
    })
}

/// Releases a cutter. NULL is ignored.
///
/// # Safety
/// `cutter` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_cutter_free(cutter: *mut tunnelscan_cutter) {
    free_box(cutter);
}
