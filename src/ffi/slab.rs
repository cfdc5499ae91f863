//! C ABI of per-point results: the deviation of every scan point from the
//! design (station, `u`, `v`, deviation), the section slab at a station
//! (indices and section coordinates of the points it holds), and the routing
//! of points to the slabs of many stations at once.
//!
//! All are glue over [`crate::section`]: the per-point pass over
//! [`Deviator`] (warm-started locate; a batch call runs in parallel over
//! chunks of 16384 points, a `tunnelscan_deviator` handle keeps the warm
//! start between calls for one-point-at-a-time callers such as PDAL's stream
//! mode), the slab over [`slab_points`] and the routing over
//! [`SectionCutter`] (a point is in the slab at `s` when `|w| ≤ thickness/2`
//! and `√(u² + v²) ≤ extent`; DESIGN.md, "What a section holds"), stations
//! from a [`StationList`], and the cutting of a scan file over the library's
//! pass ([`crate::scan::run`]; a COPC file is read by octree node).

use super::{
    boundary, copy_to_buffer, free_box, invalid, null, opt_ref, path_arg, read_points, slice_arg, to_boxed_ptr, try_mut, try_ref, Castable,
    Coord, Failure, FfiResult, Out, OutArray, tunnelscan_alignment, tunnelscan_profile, tunnelscan_status,
};
use super::alignment::plane_arg;
use crate::alignment::Alignment;
use crate::math::{Point2, Point3};
use crate::profile::ProfileTable;
use crate::scan::Stages;
use crate::section::{slab_points, Design, Deviator, PointResult, SectionCutter, SectionPoint, SliceOptions, StationList};
use rayon::prelude::*;
use std::ffi::c_char;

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
    fn from_points(points: &[SectionPoint], station: f64, design: &Design) -> Slab {
        Slab {
            indices: points.iter().map(|p| p.index as usize).collect(),
            points: points
                .iter()
                .map(|p| tunnelscan_section_point { u: p.u, v: p.v, w: p.w, deviation: design.deviation(station, &Point2::new(p.u, p.v)) })
                .collect(),
        }
    }
}

impl From<&PointResult> for tunnelscan_point_deviation {
    fn from(r: &PointResult) -> Self {
        tunnelscan_point_deviation { station: r.station, u: r.lateral, v: r.vertical, deviation: r.deviation }
    }
}

/// Writes the result of each of `points` into `out` (same length), one
/// warm-started pass reusing the buffer `results`; returns the number flagged.
fn deviate_chunk(deviator: &Deviator, points: &[Point3], out: &mut [tunnelscan_point_deviation], results: &mut Vec<PointResult>) -> usize {
    let flagged = deviator.batch(points, results);
    for (o, r) in out.iter_mut().zip(results.iter()) {
        *o = r.into();
    }
    flagged
}

/// Writes the result of each of `points` into `out` (same length); returns
/// the number flagged. In parallel over chunks of `chunk` points when there is
/// more than one; a single chunk runs on the calling thread.
fn deviate_all(deviator: &Deviator, points: &[Point3], chunk: usize, out: &mut [tunnelscan_point_deviation]) -> usize {
    if points.len() <= chunk {
        return deviate_chunk(deviator, points, out, &mut Vec::new());
    }
    points
        .par_chunks(chunk)
        .zip(out.par_chunks_mut(chunk))
        .map_init(Vec::new, |results, (p, o)| deviate_chunk(deviator, p, o, results))
        .sum()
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
        // Points per parallel chunk. Each chunk warm-starts from its own first
        // point; the located station does not depend on the hint (to the
        // locator's 1e-9 m tolerance), so the results are those of one
        // sequential pass.
        const CHUNK: usize = 16384;
        let mut results = vec![tunnelscan_point_deviation::default(); count];
        let flagged = deviate_all(&deviator, &points, CHUNK, &mut results);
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
mod tests {
    use super::*;
    use crate::alignment::{Pile, Plane};
    use crate::profile::{ArchParams, Profile};

    /// Along +x: station = x, u = y, v = z.
    fn straight() -> Alignment {
        let piles = [0.0, 50.0, 100.0].iter().map(|&s| Pile { station: s, point: Point3::new(s, 0.0, 0.0) }).collect();
        Alignment::new(piles).unwrap()
    }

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

    #[test]
    fn unlocatable_points_are_nan_and_counted() {
        let a = straight();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let points = [Point3::new(30.0, 4.2, 1.0), Point3::new(-5.0, 0.0, 0.0), Point3::new(f64::NAN, 0.0, 0.0)];
        let mut out = [tunnelscan_point_deviation::default(); 3];
        assert_eq!(deviate_all(&Deviator::new(&a, &table, Plane::Normal), &points, 16384, &mut out), 2);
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
            // (batch range, chunk): one sequential chunk, parallel chunks, a
            // short batch, the shortest Deviator batch, the flagged tail.
            for (range, chunk) in [(0..n, n), (0..n, 1000), (0..n, 37), (5000..5010, 16384), (5000..5064, 16384), (n - 70..n, 16384)] {
                let mut out = vec![tunnelscan_point_deviation::default(); range.len()];
                let expected = &cold[range.clone()];
                let flagged = deviate_all(&Deviator::new(&a, &table, plane), &points[range.clone()], chunk, &mut out);
                assert_eq!(flagged, expected.iter().filter(|c| c.is_none()).count());
                for (i, (o, c)) in out.iter().zip(expected).enumerate() {
                    match c {
                        None => assert!(o.station.is_nan() && o.u.is_nan() && o.v.is_nan() && o.deviation.is_nan()),
                        Some((s, u, v)) => {
                            let d = table.at(*s).deviation(&Point2::new(*u, *v));
                            let err = [o.station - s, o.u - u, o.v - v, o.deviation - d];
                            assert!(err.iter().all(|e| e.abs() <= 1e-9), "point {i} of {range:?}, chunk {chunk}: {err:?}");
                        }
                    }
                }
            }
        }
        // Reversed order: the same answers, point by point.
        let mut forward = vec![tunnelscan_point_deviation::default(); n];
        deviate_all(&Deviator::new(&a, &table, Plane::Normal), &points, 500, &mut forward);
        points.reverse();
        let mut out = vec![tunnelscan_point_deviation::default(); n];
        deviate_all(&Deviator::new(&a, &table, Plane::Normal), &points, 500, &mut out);
        for (f, r) in forward.iter().zip(out.iter().rev()) {
            assert!(f.station.is_nan() && r.station.is_nan() || (f.station - r.station).abs() <= 1e-9);
        }
    }
}
