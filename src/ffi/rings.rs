//! C ABI of shield-tunnel rings (DESIGN.md "Shield tunnels"): the circle
//! profile, the ring layout, the per-ring fit with the joint steps over a
//! point array, and the per-point `Ring` / `Segment` labels.
//!
//! Glue over [`crate::rings`]: a point array is located and kept ring by ring
//! ([`RingCollector::collect_points`], the scan pass's ring stage, so the
//! buffers are those of a pass over a file of these points in this order)
//! and measured as `tunnelscan rings` measures them ([`measure`]: the fits,
//! the joint steps, the counts, one [`RingsResult`]); labels come from
//! [`RingCollector::label_points`] and, one point at a time with its warm
//! start, [`RingCollector::label_result`]. The options stand for the
//! library's [`RingSettings`] (and a plane), with its defaults.

use super::alignment::plane_arg;
use super::{
    boundary, copy_to_buffer, free_box, invalid, path_arg, read_points, slice_arg, to_boxed_ptr, try_mut, try_ref, Castable, Coord, Failure,
    FfiResult, Out, OutArray, tunnelscan_alignment, tunnelscan_plane, tunnelscan_profile, tunnelscan_status,
};
use crate::alignment::{Alignment, Plane};
use crate::profile::{CircleParams, Profile, ProfileTable};
use crate::rings::labels::{check_dimension_numbers, Label};
use crate::rings::{
    measure, DesignCircle, FitKind, FitOptions, JointKind, JointOptions, JointStep, LogRing, RingCollector, RingLayout, RingReport,
    RingSettings, RingsResult, Selection,
};
use crate::section::Deviator;
use std::ffi::c_char;

/// The value of a `Ring` or `Segment` label for a point that has none (not
/// located, beyond the ring layout; no segment off the lining or without
/// joints): `UINT32_MAX` (the library's `rings::labels::NO_LABEL`).
pub const TUNNELSCAN_LABEL_NONE: u32 = u32::MAX;

/// What a ring's fit is (crosses as `uint32_t`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum tunnelscan_fit_kind {
    /// Nothing could be fitted (too few points); the reason says why and the
    /// measures are NaN.
    TUNNELSCAN_FIT_NONE = 0,
    /// A circle: the fallback with too few points or too little coverage for
    /// an ellipse (the reason says why); `major_axis_deg` and `ovality` NaN.
    TUNNELSCAN_FIT_CIRCLE = 1,
    /// An ellipse.
    TUNNELSCAN_FIT_ELLIPSE = 2,
}

/// Which joint a step is measured across (crosses as `uint32_t`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum tunnelscan_joint_kind {
    /// A circumferential joint, between ring `ring` and ring `next_ring`.
    TUNNELSCAN_JOINT_RING = 0,
    /// A longitudinal joint inside ring `ring`, at `angle_deg`.
    TUNNELSCAN_JOINT_SEGMENT = 1,
}

/// The rings of a drive and their segment joints. Create with
/// `tunnelscan_ring_layout_new_regular`, `tunnelscan_ring_layout_from_arrays`
/// or `tunnelscan_ring_layout_from_csv`; release with
/// `tunnelscan_ring_layout_free`. Immutable; may be shared between threads.
pub struct tunnelscan_ring_layout {
    _private: [u8; 0],
}

impl Castable for tunnelscan_ring_layout {
    type Rust = RingLayout;
}

/// One ring of a layout: it occupies stations `[start, end)`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_ring {
    /// The project's ring number.
    pub number: i64,
    /// Station of its start face, metres.
    pub start: f64,
    /// Station of its end face (the next ring's start), metres.
    pub end: f64,
    /// Rotation of the segment joints (the key's position), crown-based
    /// degrees, positive to `+u`.
    pub key_deg: f64,
}

/// Options of the ring fit and the labels. Take `tunnelscan_ring_options_default()`
/// and change what you need: its values are the library's defaults (those of
/// `tunnelscan rings`). Metres unless stated.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct tunnelscan_ring_options {
    /// The section plane, a `tunnelscan_plane` (default `TUNNELSCAN_PLANE_NORMAL`).
    pub plane: u32,
    /// Points within this radial distance of the design circle are the
    /// lining's (`--band`, > 0).
    pub band: f64,
    /// Points below the track bed's height plus this are left out (`--bed-margin`).
    pub bed_margin: f64,
    /// Left out of each ring's fit at its faces (`--face-margin`).
    pub face_margin: f64,
    /// Left out of each ring's fit either side of its segment joints, arc
    /// length (`--joint-margin`).
    pub joint_margin: f64,
    /// Largest |radial residual| of a point the fit keeps (`--inlier-distance`, > 0).
    pub inlier_distance: f64,
    /// Fewest points for an ellipse, else a circle (`--ellipse-min-points`, ≥ 6).
    pub min_ellipse_points: usize,
    /// Least angular coverage for an ellipse, degrees, else a circle
    /// (`--ellipse-min-coverage`).
    pub min_ellipse_coverage_deg: f64,
    /// RANSAC samples of the robust fit.
    pub iterations: usize,
    /// Most points a RANSAC hypothesis is scored on.
    pub score_points: usize,
    /// Most points the robust rounds run on before the final refinement
    /// (itself on at most the larger of this and 4000 points; the ring's
    /// statistics are over all of its points).
    pub refine_points: usize,
    /// Largest relative difference of a fitted axis from the design diameter
    /// (and centre offset as a fraction of the radius) of a plausible fit.
    pub max_radius_change: f64,
    /// Seed of the sampling: the same seed gives the same fit (`--seed`).
    pub seed: u64,
    /// Levenberg–Marquardt iteration cap of the refinement.
    pub max_refine_iterations: usize,
    /// Angular sectors of the ring-joint steps, degrees (`--sector`, in (0, 360]).
    pub joint_sector_deg: f64,
    /// Window beside a joint for its steps (`--joint-window`, > 0).
    pub joint_window: f64,
    /// Left out either side of a joint for its steps, the gap (`--joint-gap`).
    pub joint_gap: f64,
    /// Fewest points on each side of a joint sector for a step (`--joint-min-points`).
    pub joint_min_points: usize,
}

/// The library's settings the options stand for.
struct Settings {
    plane: Plane,
    rings: RingSettings,
}

impl tunnelscan_ring_options {
    /// The options of the library's defaults.
    fn defaults() -> Self {
        let RingSettings { selection: s, fit: f, joints: j, .. } = RingSettings::default();
        tunnelscan_ring_options {
            plane: tunnelscan_plane::TUNNELSCAN_PLANE_NORMAL as u32,
            band: s.band,
            bed_margin: s.bed_margin,
            face_margin: s.face_margin,
            joint_margin: s.joint_margin,
            inlier_distance: f.inlier_distance,
            min_ellipse_points: f.min_ellipse_points,
            min_ellipse_coverage_deg: f.min_ellipse_coverage_deg,
            iterations: f.iterations,
            score_points: f.score_points,
            refine_points: f.refine_points,
            max_radius_change: f.max_radius_change,
            seed: f.seed,
            max_refine_iterations: f.max_refine_iterations,
            joint_sector_deg: j.sector_deg,
            joint_window: j.window,
            joint_gap: j.gap,
            joint_min_points: j.min_points,
        }
    }

    /// The settings, checked ([`RingSettings::validate`]; the tolerances
    /// are the defaults, unused here).
    fn settings(&self) -> Result<Settings, Failure> {
        let selection = Selection { band: self.band, bed_margin: self.bed_margin, face_margin: self.face_margin, joint_margin: self.joint_margin };
        let fit = FitOptions {
            min_ellipse_points: self.min_ellipse_points,
            min_ellipse_coverage_deg: self.min_ellipse_coverage_deg,
            inlier_distance: self.inlier_distance,
            iterations: self.iterations,
            score_points: self.score_points,
            refine_points: self.refine_points,
            max_radius_change: self.max_radius_change,
            seed: self.seed,
            max_refine_iterations: self.max_refine_iterations,
        };
        let joints = JointOptions { sector_deg: self.joint_sector_deg, window: self.joint_window, gap: self.joint_gap, min_points: self.joint_min_points };
        let rings = RingSettings { selection, fit, joints, ..RingSettings::default() };
        rings.validate()?;
        Ok(Settings { plane: plane_arg(self.plane)?, rings })
    }
}

/// The library's default ring options (those of `tunnelscan rings`).
#[no_mangle]
pub extern "C" fn tunnelscan_ring_options_default() -> tunnelscan_ring_options {
    tunnelscan_ring_options::defaults()
}

/// The settings of an options pointer: NULL means the defaults.
///
/// # Safety
/// `options` is NULL or valid for reads.
unsafe fn settings_arg(options: *const tunnelscan_ring_options) -> Result<Settings, Failure> {
    options.as_ref().copied().unwrap_or_else(tunnelscan_ring_options::defaults).settings()
}

/// A circle profile (`kind = "circle"`), constant along the tunnel: intrados
/// radius `radius` (the design diameter is `2·radius`), segment thickness
/// `lining_thickness`, centre at height `centre_height` above the alignment
/// (0 for a shield tunnel whose design alignment is its axis) and a flat
/// track bed at height `invert` (NaN: none; else strictly between the
/// circle's lowest point and its centre). Metres.
///
/// Fails with `TUNNELSCAN_STATUS_INVALID_PARAMETER` naming the parameter
/// (e.g. a radius not > 0).
///
/// # Safety
/// `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_profile_new_circle(
    radius: f64,
    lining_thickness: f64,
    centre_height: f64,
    invert: f64,
    out: *mut *mut tunnelscan_profile,
) -> tunnelscan_status {
    boundary(|| {
        let out = Out::required(out, "out")?;
        let c = CircleParams { radius, lining_thickness, centre_height, invert: (!invert.is_nan()).then_some(invert) };
        c.validate()?;
        out.write(to_boxed_ptr::<tunnelscan_profile>(ProfileTable::constant(Profile::Circle(c))));
        Ok(())
    })
}

/// Writes a new layout handle to `out` (checked non-NULL by the caller).
unsafe fn layout_out(out: &Out<*mut tunnelscan_ring_layout>, layout: RingLayout) -> FfiResult {
    out.write(to_boxed_ptr::<tunnelscan_ring_layout>(layout));
    Ok(())
}

/// A regular ring layout (`--ring-width`, `--first-station`, `--first-ring`):
/// rings of `width` metres from `first_station` (the start face of ring
/// `first_ring`), numbered up from it, as many as reach `last_station` (the
/// last ring holds it; `tunnelscan rings` uses the alignment's end), and
/// `joint_count` segment joints at `joints_deg` (crown-based degrees,
/// positive to `+u`, distinct modulo 360; NULL when 0).
///
/// Fails with `TUNNELSCAN_STATUS_INVALID_PARAMETER` for a width not > 0,
/// stations not finite or `last_station < first_station`, too many rings, or
/// bad joints.
///
/// # Safety
/// `joints_deg` holds `joint_count` doubles; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_layout_new_regular(
    width: f64,
    first_ring: i64,
    first_station: f64,
    last_station: f64,
    joints_deg: *const f64,
    joint_count: usize,
    out: *mut *mut tunnelscan_ring_layout,
) -> tunnelscan_status {
    boundary(|| {
        let joints = slice_arg(joints_deg, joint_count, "joints_deg")?;
        let out = Out::required(out, "out")?;
        layout_out(&out, RingLayout::regular(width, first_ring, first_station, last_station, joints)?)
    })
}

/// A ring layout from a ring build log held in arrays: `count` rings with
/// numbers `rings[i]`, start-face stations `stations[i]` (strictly
/// increasing, metres) and key rotations `key_deg[i]` (degrees; `key_deg`
/// NULL: 0 for every ring). Ring `i` ends at ring `i+1`'s start; the last
/// one `nominal_width` metres after its start (NaN: as long as the ring
/// before it). Segment joints as in `tunnelscan_ring_layout_new_regular`.
///
/// Fails with `TUNNELSCAN_STATUS_INVALID_PARAMETER` naming the ring for a
/// station not finite or not greater than the one before it, a repeated ring
/// number, an empty log, one ring without `nominal_width`, or bad joints.
///
/// # Safety
/// `rings` and `stations` hold `count` values, `key_deg` is NULL or holds
/// `count`; `joints_deg` holds `joint_count`; `out` valid for writes.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_ring_layout_from_arrays(
    rings: *const i64,
    stations: *const f64,
    key_deg: *const f64,
    count: usize,
    nominal_width: f64,
    joints_deg: *const f64,
    joint_count: usize,
    out: *mut *mut tunnelscan_ring_layout,
) -> tunnelscan_status {
    boundary(|| {
        let numbers = slice_arg(rings, count, "rings")?;
        let st = slice_arg(stations, count, "stations")?;
        let keys = if key_deg.is_null() { None } else { Some(slice_arg(key_deg, count, "key_deg")?) };
        let joints = slice_arg(joints_deg, joint_count, "joints_deg")?;
        let out = Out::required(out, "out")?;
        let log: Vec<LogRing> =
            (0..count).map(|i| LogRing { number: numbers[i], station: st[i], key_deg: keys.map(|k| k[i]) }).collect();
        layout_out(&out, RingLayout::from_log(&log, (!nominal_width.is_nan()).then_some(nominal_width), joints)?)
    })
}

/// A ring layout from a ring build log CSV `ring,station[,key_deg]` (the
/// `--rings` file of `tunnelscan rings`); `nominal_width` and the joints as
/// in `tunnelscan_ring_layout_from_arrays`.
///
/// Fails with `TUNNELSCAN_STATUS_IO_ERROR` / `TUNNELSCAN_STATUS_PARSE_ERROR`
/// naming the file (and line), or as `tunnelscan_ring_layout_from_arrays`.
///
/// # Safety
/// `path` NUL-terminated UTF-8; `joints_deg` holds `joint_count`; `out` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_layout_from_csv(
    path: *const c_char,
    nominal_width: f64,
    joints_deg: *const f64,
    joint_count: usize,
    out: *mut *mut tunnelscan_ring_layout,
) -> tunnelscan_status {
    boundary(|| {
        let path = path_arg(path, "path")?;
        let joints = slice_arg(joints_deg, joint_count, "joints_deg")?;
        let out = Out::required(out, "out")?;
        let log = crate::io::rings::read_ring_log(&path)?;
        let layout = RingLayout::from_log(&log, (!nominal_width.is_nan()).then_some(nominal_width), joints)
            .map_err(|e| invalid(format!("the ring log {}: {e}", path.display())))?;
        layout_out(&out, layout)
    })
}

/// The number of rings of `layout`.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_layout_count(layout: *const tunnelscan_ring_layout, out_count: *mut usize) -> tunnelscan_status {
    boundary(|| {
        let l = try_ref(layout, "layout")?;
        Out::required(out_count, "out_count")?.write(l.rings().len());
        Ok(())
    })
}

/// Ring `index` (0-based, in station order) of `layout`.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_layout_ring(layout: *const tunnelscan_ring_layout, index: usize, out: *mut tunnelscan_ring) -> tunnelscan_status {
    boundary(|| {
        let l = try_ref(layout, "layout")?;
        let out = Out::required(out, "out")?;
        let r = l.rings().get(index).ok_or_else(|| invalid(format!("ring index {index} is out of range (the layout has {} rings)", l.rings().len())))?;
        out.write(tunnelscan_ring { number: r.number, start: r.start, end: r.end, key_deg: r.key_deg });
        Ok(())
    })
}

/// Releases a ring layout. NULL is ignored.
///
/// # Safety
/// `layout` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_layout_free(layout: *mut tunnelscan_ring_layout) {
    free_box(layout);
}

/// The fit of one ring (a row of `rings.csv`); metres and degrees, NaN where
/// the fit gives no value.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_ring_fit {
    /// The ring number.
    pub ring: i64,
    /// The station it is measured at: its mid station.
    pub station: f64,
    /// Points fitted (the inliers).
    pub points: usize,
    /// Fitted centre minus design centre along `u` (positive left).
    pub offset_u: f64,
    /// Fitted centre minus design centre along `v` (positive up).
    pub offset_v: f64,
    /// Chord of the fit through its centre along `u`.
    pub diameter_h: f64,
    /// Chord of the fit through its centre along `v`.
    pub diameter_v: f64,
    /// Full major axis.
    pub major: f64,
    /// Full minor axis.
    pub minor: f64,
    /// Major axis from the horizontal, degrees in (−90, 90], positive when
    /// its `+u` end is higher (an ellipse only).
    pub major_axis_deg: f64,
    /// `(major − minor) / D`, dimensionless (an ellipse only).
    pub ovality: f64,
    /// RMS radial residual.
    pub rms: f64,
    /// Angular extent of its points around the design centre, degrees.
    pub coverage_deg: f64,
    /// What was fitted, a `tunnelscan_fit_kind`.
    pub fit: u32,
}

/// The steps across one joint (a joint of the `joints` JSON array); its
/// sectors are read with `tunnelscan_rings_joint_sectors`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_joint_step {
    /// Which joint, a `tunnelscan_joint_kind`.
    pub kind: u32,
    /// The ring (the earlier one of a circumferential joint).
    pub ring: i64,
    /// The later ring of a circumferential joint; `ring` itself for a
    /// segment joint.
    pub next_ring: i64,
    /// The joint's station (a segment joint's: its ring's mid station), metres.
    pub station: f64,
    /// A segment joint's crown-based angle, degrees; NaN for a ring joint.
    pub angle_deg: f64,
    /// The step of largest magnitude, signed, metres (positive: the later
    /// ring, or the segment at the larger angle, stands outward); NaN with
    /// too few points in every sector.
    pub max_step: f64,
    /// The middle angle of its sector, degrees; NaN with no step.
    pub max_step_deg: f64,
    /// The number of sectors.
    pub sector_count: usize,
}

/// One angular sector of a joint.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_joint_sector {
    /// Start angle, crown-based degrees.
    pub from_deg: f64,
    /// End angle, crown-based degrees.
    pub to_deg: f64,
    /// The step, metres; NaN with too few points.
    pub step: f64,
    /// Points on both sides.
    pub points: usize,
}

/// What the ring stage counted over the points.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct tunnelscan_ring_counts {
    /// Points kept in a ring.
    pub kept: u64,
    /// Located points beyond the layout's stations.
    pub outside_layout: u64,
    /// Points outside the band around the intrados.
    pub outside_band: u64,
    /// Points on the track bed.
    pub on_bed: u64,
    /// Points not located (outside the alignment, too far, not finite).
    pub flagged: u64,
}

/// The ring fits and joint steps of a point array. Create with
/// `tunnelscan_rings_fit_d` / `_f`, read with `tunnelscan_rings_count`,
/// `tunnelscan_rings_ring`, `tunnelscan_rings_joint`,
/// `tunnelscan_rings_json`, ...; release with `tunnelscan_rings_free`.
pub struct tunnelscan_rings {
    _private: [u8; 0],
}

impl Castable for tunnelscan_rings {
    type Rust = RingsResult;
}

fn nan(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

impl From<&RingReport> for tunnelscan_ring_fit {
    fn from(r: &RingReport) -> Self {
        let fit = match r.fit {
            Some(f) if f == FitKind::Ellipse.name() => tunnelscan_fit_kind::TUNNELSCAN_FIT_ELLIPSE,
            Some(f) if f == FitKind::Circle.name() => tunnelscan_fit_kind::TUNNELSCAN_FIT_CIRCLE,
            _ => tunnelscan_fit_kind::TUNNELSCAN_FIT_NONE,
        };
        tunnelscan_ring_fit {
            ring: r.ring,
            station: nan(r.station),
            points: r.points,
            offset_u: nan(r.offset_u),
            offset_v: nan(r.offset_v),
            diameter_h: nan(r.diameter_h),
            diameter_v: nan(r.diameter_v),
            major: nan(r.major),
            minor: nan(r.minor),
            major_axis_deg: nan(r.major_axis_deg),
            ovality: nan(r.ovality),
            rms: nan(r.rms),
            coverage_deg: r.coverage_deg,
            fit: fit as u32,
        }
    }
}

impl From<&JointStep> for tunnelscan_joint_step {
    fn from(j: &JointStep) -> Self {
        let kind = match j.kind {
            JointKind::Ring => tunnelscan_joint_kind::TUNNELSCAN_JOINT_RING,
            JointKind::Segment => tunnelscan_joint_kind::TUNNELSCAN_JOINT_SEGMENT,
        };
        tunnelscan_joint_step {
            kind: kind as u32,
            ring: j.ring,
            next_ring: j.next_ring.unwrap_or(j.ring),
            station: j.station,
            angle_deg: nan(j.angle_deg),
            max_step: nan(j.max_step),
            max_step_deg: nan(j.max_step_deg),
            sector_count: j.sectors.len(),
        }
    }
}

/// The ring stage of a fit or a labeller: the layout against the design
/// circle of `profile`.
fn collector_of(table: &ProfileTable, layout: &RingLayout, s: &Settings) -> Result<RingCollector, Failure> {
    Ok(s.rings.collector(layout.clone(), DesignCircle::of_profiles(table)?)?)
}

/// The ring stage and the deviator locating points for it (out to the
/// circle's reach, as `tunnelscan rings`).
fn ring_stage<'a>(a: &'a Alignment, table: &ProfileTable, layout: &RingLayout, s: &Settings) -> Result<(RingCollector, Deviator<'a>), Failure> {
    let collector = collector_of(table, layout, s)?;
    let deviator = Deviator::new(a, table, s.plane).with_max_distance(collector.design.reach())?;
    Ok((collector, deviator))
}

#[allow(clippy::too_many_arguments)]
unsafe fn fit_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    xyz: *const T,
    count: usize,
    stride: usize,
    out: *mut *mut tunnelscan_rings,
) -> FfiResult {
    let a = try_ref(alignment, "alignment")?;
    let table = try_ref(profile, "profile")?;
    let layout = try_ref(layout, "layout")?;
    let settings = settings_arg(options)?;
    let out = Out::required(out, "out")?;
    let points = read_points(xyz, count, stride, "xyz")?;
    let (collector, deviator) = ring_stage(a, table, layout, &settings)?;
    let result = measure(&collector, &collector.collect_points(&deviator, &points), &settings.rings)?;
    out.write(to_boxed_ptr::<tunnelscan_rings>(result));
    Ok(())
}

/// Fits every ring of `layout` to `count` scan points (`double x, y, z` at
/// the start of each `stride`-byte record, 0 = packed), as
/// `tunnelscan rings --scan` does over a file of these points in this order:
/// each point located on `alignment`, kept in its ring when on the lining of
/// the circle `profile` (within `band`, above the track bed), each ring fitted
/// (a robust ellipse, else a circle, else nothing with the reason) and the
/// joint steps measured. `options` NULL means `tunnelscan_ring_options_default()`.
/// A ring without points is in the result with NaN measures and a reason.
///
/// Fails with `TUNNELSCAN_STATUS_NULL_ARGUMENT` naming a NULL handle, and
/// `TUNNELSCAN_STATUS_INVALID_PARAMETER` for a profile that is not one circle
/// or an option out of range (the message names it).
///
/// # Safety
/// Handles live (or NULL); `options` NULL or valid; `xyz` holds `count`
/// records of `stride` bytes; `out` valid for writes.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_rings_fit_d(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out: *mut *mut tunnelscan_rings,
) -> tunnelscan_status {
    boundary(|| fit_strided(alignment, profile, layout, options, xyz, count, stride, out))
}

/// As `tunnelscan_rings_fit_d` for `float` coordinates (e.g. PCL
/// `PointXYZ`, stride 16).
///
/// # Safety
/// As `tunnelscan_rings_fit_d`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_rings_fit_f(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out: *mut *mut tunnelscan_rings,
) -> tunnelscan_status {
    boundary(|| fit_strided(alignment, profile, layout, options, xyz, count, stride, out))
}

/// The numbers of rings and joints of a result (ring joints first, then the
/// segment joints, as in its JSON). Either out-pointer may be NULL.
///
/// # Safety
/// Pointers NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_count(rings: *const tunnelscan_rings, out_rings: *mut usize, out_joints: *mut usize) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let (out_rings, out_joints) = (Out::optional(out_rings, "out_rings")?, Out::optional(out_joints, "out_joints")?);
        out_rings.write(r.rings.len());
        out_joints.write(r.joints.len());
        Ok(())
    })
}

fn index_of<T>(items: &[T], index: usize, what: &str) -> Result<usize, Failure> {
    if index < items.len() {
        Ok(index)
    } else {
        Err(invalid(format!("{what} index {index} is out of range (the result has {})", items.len())))
    }
}

/// The fit of ring `index` (0-based, in the layout's order).
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_ring(rings: *const tunnelscan_rings, index: usize, out: *mut tunnelscan_ring_fit) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let out = Out::required(out, "out")?;
        let i = index_of(&r.rings, index, "ring")?;
        out.write((&r.rings[i]).into());
        Ok(())
    })
}

/// Copies `text` and a NUL into `buf` of `len` bytes and writes its length
/// (without the NUL) to `out_len` (may be NULL). A buffer that is too small
/// (or NULL) gets nothing and the call fails with
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`; the length is still written.
///
/// # Safety
/// `buf` is NULL or valid for `len` bytes; `out_len` NULL or valid.
pub(crate) unsafe fn text_out(text: &str, buf: *mut c_char, len: usize, out_len: *mut usize, name: &str) -> FfiResult {
    Out::optional(out_len, "out_len")?.write(text.len());
    if buf.is_null() || len <= text.len() {
        return Err(Failure(
            tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL,
            format!("`{name}` holds {len} bytes but {} are needed (the text and its NUL)", text.len() + 1),
        ));
    }
    std::ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), text.len());
    *buf.add(text.len()) = 0;
    Ok(())
}

/// Why ring `index` is not an ellipse (empty for an ellipse), as UTF-8 with
/// a NUL into `buf` of `len` bytes; its length without the NUL to `out_len`
/// (may be NULL). Too small a buffer gets nothing:
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`, the length still written.
///
/// # Safety
/// `buf` NULL or valid for `len` bytes; `out_len` NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_reason(
    rings: *const tunnelscan_rings,
    index: usize,
    buf: *mut c_char,
    len: usize,
    out_len: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let i = index_of(&r.rings, index, "ring")?;
        text_out(r.rings[i].reason.as_deref().unwrap_or(""), buf, len, out_len, "buf")
    })
}

/// Joint `index` (0-based: the ring joints in station order, then each
/// ring's segment joints).
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_joint(rings: *const tunnelscan_rings, index: usize, out: *mut tunnelscan_joint_step) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let out = Out::required(out, "out")?;
        let i = index_of(&r.joints, index, "joint")?;
        out.write((&r.joints[i]).into());
        Ok(())
    })
}

/// Copies the sectors of joint `index` into `out[capacity]` and their number
/// into `out_count`. With `capacity` too small nothing is copied,
/// `out_count` is still written, and the call fails with
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`.
///
/// # Safety
/// `out` NULL or valid for `capacity` entries; `out_count` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_joint_sectors(
    rings: *const tunnelscan_rings,
    index: usize,
    out: *mut tunnelscan_joint_sector,
    capacity: usize,
    out_count: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let out_count = Out::required(out_count, "out_count")?;
        let i = index_of(&r.joints, index, "joint")?;
        let sectors: Vec<tunnelscan_joint_sector> = r.joints[i]
            .sectors
            .iter()
            .map(|s| tunnelscan_joint_sector { from_deg: s.from_deg, to_deg: s.to_deg, step: nan(s.step), points: s.points })
            .collect();
        copy_to_buffer(&sectors, out, capacity, &out_count, "out")
    })
}

/// What the ring stage counted over the points.
///
/// # Safety
/// Pointers valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_counts(rings: *const tunnelscan_rings, out: *mut tunnelscan_ring_counts) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let out = Out::required(out, "out")?;
        let c = r.counts.unwrap_or_default();
        out.write(tunnelscan_ring_counts { kept: c.kept, outside_layout: c.outside_layout, outside_band: c.outside_band, on_bed: c.on_bed, flagged: c.flagged });
        Ok(())
    })
}

/// The result as the JSON text `tunnelscan rings --scan` prints on stdout
/// (`{"rings": [...], "joints": [...], "counts": {...}}`, without the final
/// newline), UTF-8 with a NUL into `buf` of `len` bytes; its length without
/// the NUL to `out_len` (may be NULL). Call with `buf` NULL to learn the
/// length: too small a buffer gets nothing and the call fails with
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`.
///
/// # Safety
/// `buf` NULL or valid for `len` bytes; `out_len` NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_json(rings: *const tunnelscan_rings, buf: *mut c_char, len: usize, out_len: *mut usize) -> tunnelscan_status {
    boundary(|| {
        let r = try_ref(rings, "rings")?;
        let json = serde_json::to_value(r).map_err(|e| Failure(tunnelscan_status::TUNNELSCAN_STATUS_PANIC, format!("internal error (please report it): {e}")))?;
        text_out(&json.to_string(), buf, len, out_len, "buf")
    })
}

/// Releases a ring result. NULL is ignored.
///
/// # Safety
/// `rings` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_rings_free(rings: *mut tunnelscan_rings) {
    free_box(rings);
}

/// The two label arrays of `count` entries a labelling call writes.
struct LabelOutputs {
    ring: OutArray<u32>,
    segment: OutArray<u32>,
}

impl LabelOutputs {
    fn new(count: usize, out_ring: *mut u32, out_segment: *mut u32) -> Result<Self, Failure> {
        Ok(LabelOutputs { ring: OutArray::new(out_ring, count, "out_ring")?, segment: OutArray::new(out_segment, count, "out_segment")? })
    }

    /// Writes `labels` (at most `count`); returns the number with a ring.
    ///
    /// # Safety
    /// The arrays are valid for `count` writes.
    unsafe fn write(&self, labels: impl Iterator<Item = Label>) -> usize {
        let mut ringed = 0;
        for (k, l) in labels.enumerate() {
            ringed += usize::from(l.ring.is_some());
            let (ring, segment) = l.dimensions();
            self.ring.set(k, ring);
            self.segment.set(k, segment);
        }
        ringed
    }
}

#[allow(clippy::too_many_arguments)]
unsafe fn label_strided<T: Coord>(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    xyz: *const T,
    count: usize,
    stride: usize,
    out_ring: *mut u32,
    out_segment: *mut u32,
    out_labelled: *mut usize,
) -> FfiResult {
    let a = try_ref(alignment, "alignment")?;
    let table = try_ref(profile, "profile")?;
    let layout = try_ref(layout, "layout")?;
    let settings = settings_arg(options)?;
    check_dimension_numbers(layout)?;
    let points = read_points(xyz, count, stride, "xyz")?;
    let out = LabelOutputs::new(count, out_ring, out_segment)?;
    let out_labelled = Out::optional(out_labelled, "out_labelled")?;
    let (collector, deviator) = ring_stage(a, table, layout, &settings)?;
    let labels = collector.label_points(&deviator, &points);
    out_labelled.write(out.write(labels.into_iter()));
    Ok(())
}

/// The `Ring` and `Segment` labels of `count` points (`double x, y, z` at the
/// start of each `stride`-byte record, 0 = packed) into `out_ring[count]` and
/// `out_segment[count]`: the number of the ring of `layout` whose stations
/// `[start, end)` hold the located point, and, for a point on the lining of
/// the circle `profile` (within `band` of the intrados, above the track bed),
/// the segment of that ring (numbered from 1, from the first joint in
/// increasing crown-based angle, rotated by the ring's key). A point with no
/// ring or no segment gets `TUNNELSCAN_LABEL_NONE`. Points are located as by
/// `tunnelscan_rings_fit_d` (in parallel blocks, `options` NULL = defaults);
/// the number given a ring is written to `*out_labelled` (may be NULL). For
/// one point at a time, use a `tunnelscan_ring_labeller`.
///
/// Fails as `tunnelscan_rings_fit_d`, and with
/// `TUNNELSCAN_STATUS_INVALID_PARAMETER` for a layout whose ring numbers do
/// not fit a `uint32_t` below `TUNNELSCAN_LABEL_NONE`.
///
/// # Safety
/// Handles live (or NULL); `options` NULL or valid; `xyz` holds `count`
/// records of `stride` bytes; `out_ring` and `out_segment` hold `count` entries.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_rings_label_d(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out_ring: *mut u32,
    out_segment: *mut u32,
    out_labelled: *mut usize,
) -> tunnelscan_status {
    boundary(|| label_strided(alignment, profile, layout, options, xyz, count, stride, out_ring, out_segment, out_labelled))
}

/// As `tunnelscan_rings_label_d` for `float` coordinates.
///
/// # Safety
/// As `tunnelscan_rings_label_d`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn tunnelscan_rings_label_f(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out_ring: *mut u32,
    out_segment: *mut u32,
    out_labelled: *mut usize,
) -> tunnelscan_status {
    boundary(|| label_strided(alignment, profile, layout, options, xyz, count, stride, out_ring, out_segment, out_labelled))
}

/// A per-point ring labeller that keeps its warm start (the last located
/// station) between calls, for callers that pass few points at a time
/// (PDAL's stream mode). Create with `tunnelscan_ring_labeller_new`, use with
/// `tunnelscan_ring_labeller_run_d` / `_f` from one thread at a time,
/// release with `tunnelscan_ring_labeller_free`.
pub struct tunnelscan_ring_labeller {
    _private: [u8; 0],
}

/// The Rust side of [`tunnelscan_ring_labeller`].
pub(crate) struct Labeller {
    collector: RingCollector,
    deviator: Deviator<'static>,
    hint: Option<f64>,
}

impl Castable for tunnelscan_ring_labeller {
    type Rust = Labeller;
}

/// Creates a labeller over copies of `alignment`, `profile` and `layout`
/// with `options` (NULL = defaults), labelling as `tunnelscan_rings_label_d`.
/// The handles may be freed afterwards.
///
/// # Safety
/// Handles live (or NULL); `options` NULL or valid; `out` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_labeller_new(
    alignment: *const tunnelscan_alignment,
    profile: *const tunnelscan_profile,
    layout: *const tunnelscan_ring_layout,
    options: *const tunnelscan_ring_options,
    out: *mut *mut tunnelscan_ring_labeller,
) -> tunnelscan_status {
    boundary(|| {
        let a = try_ref(alignment, "alignment")?;
        let table = try_ref(profile, "profile")?;
        let layout = try_ref(layout, "layout")?;
        let settings = settings_arg(options)?;
        check_dimension_numbers(layout)?;
        let out = Out::required(out, "out")?;
        let collector = collector_of(table, layout, &settings)?;
        let deviator = Deviator::owned(a.clone(), Some(table), settings.plane).with_max_distance(collector.design.reach())?;
        out.write(to_boxed_ptr::<tunnelscan_ring_labeller>(Labeller { collector, deviator, hint: None }));
        Ok(())
    })
}

unsafe fn labeller_run<T: Coord>(
    labeller: *mut tunnelscan_ring_labeller,
    xyz: *const T,
    count: usize,
    stride: usize,
    out_ring: *mut u32,
    out_segment: *mut u32,
    out_labelled: *mut usize,
) -> tunnelscan_status {
    boundary(|| {
        let l = try_mut(labeller, "labeller")?;
        let points = read_points(xyz, count, stride, "xyz")?;
        let out = LabelOutputs::new(count, out_ring, out_segment)?;
        let out_labelled = Out::optional(out_labelled, "out_labelled")?;
        let Labeller { collector, deviator, hint } = l;
        let labels = points.iter().map(|p| collector.label_result(&deviator.next(p, hint)));
        out_labelled.write(out.write(labels));
        Ok(())
    })
}

/// As `tunnelscan_rings_label_d`, on the calling thread, each point's search
/// starting from the previous located point's station, also across calls.
///
/// # Safety
/// `labeller` is a live handle not used by another thread during the call;
/// `xyz` holds `count` records of `stride` bytes; `out_ring` and
/// `out_segment` hold `count` entries.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_labeller_run_d(
    labeller: *mut tunnelscan_ring_labeller,
    xyz: *const f64,
    count: usize,
    stride: usize,
    out_ring: *mut u32,
    out_segment: *mut u32,
    out_labelled: *mut usize,
) -> tunnelscan_status {
    labeller_run(labeller, xyz, count, stride, out_ring, out_segment, out_labelled)
}

/// As `tunnelscan_ring_labeller_run_d` for `float` coordinates.
///
/// # Safety
/// As `tunnelscan_ring_labeller_run_d`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_labeller_run_f(
    labeller: *mut tunnelscan_ring_labeller,
    xyz: *const f32,
    count: usize,
    stride: usize,
    out_ring: *mut u32,
    out_segment: *mut u32,
    out_labelled: *mut usize,
) -> tunnelscan_status {
    labeller_run(labeller, xyz, count, stride, out_ring, out_segment, out_labelled)
}

/// Releases a labeller. NULL is ignored.
///
/// # Safety
/// `labeller` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_ring_labeller_free(labeller: *mut tunnelscan_ring_labeller) {
    free_box(labeller);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::math::Point3;
    use crate::rings::labels::NO_LABEL;

    /// Along +x: station = x, u = y, v = z.
    fn straight() -> *mut tunnelscan_alignment {
        let a = Alignment::new([0.0, 50.0, 100.0].iter().map(|&s| Pile { station: s, point: Point3::new(s, 0.0, 0.0) }).collect()).unwrap();
        to_boxed_ptr::<tunnelscan_alignment>(a)
    }

    #[test]
    fn default_options_are_the_library_defaults() {
        let o = tunnelscan_ring_options_default();
        let s = o.settings().ok().unwrap();
        assert_eq!(s.plane, Plane::Normal);
        assert_eq!(s.rings, RingSettings::default());
    }

    /// Rings of an ellipse with semi-axes 2.76 (along u) and 2.74 about
    /// (0.01, −0.005) over stations 10..12: the fit finds them through the
    /// boundary (to the micrometre of the ring stage's f32 offsets), and the labeller puts each point in its ring and segment.
    #[test]
    fn fit_and_labels_through_the_boundary() {
        unsafe {
            let a = straight();
            let mut p = std::ptr::null_mut();
            assert_eq!(tunnelscan_profile_new_circle(2.75, 0.3, 0.0, f64::NAN, &mut p), tunnelscan_status::TUNNELSCAN_STATUS_OK);
            let joints = [0.0, 120.0, 240.0];
            let mut l = std::ptr::null_mut();
            assert_eq!(tunnelscan_ring_layout_new_regular(1.0, 5, 10.0, 11.5, joints.as_ptr(), 3, &mut l), tunnelscan_status::TUNNELSCAN_STATUS_OK);
            let mut xyz = Vec::new();
            for k in 0..4000 {
                let s = 10.0 + 2.0 * (k as f64 + 0.5) / 4000.0;
                let t = (k as f64 * 0.618_034 * 360.0).rem_euclid(360.0).to_radians();
                xyz.extend([s, 0.01 + 2.76 * t.cos(), -0.005 + 2.74 * t.sin()]);
            }
            let mut r = std::ptr::null_mut();
            let st = tunnelscan_rings_fit_d(a, p, l, std::ptr::null(), xyz.as_ptr(), 4000, 0, &mut r);
            assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_OK);
            let (mut n, mut nj) = (0, 0);
            assert_eq!(tunnelscan_rings_count(r, &mut n, &mut nj), tunnelscan_status::TUNNELSCAN_STATUS_OK);
            assert_eq!((n, nj), (2, 1 + 2 * 3));
            let mut f = tunnelscan_ring_fit::default();
            assert_eq!(tunnelscan_rings_ring(r, 0, &mut f), tunnelscan_status::TUNNELSCAN_STATUS_OK);
            assert_eq!((f.ring, f.fit), (5, tunnelscan_fit_kind::TUNNELSCAN_FIT_ELLIPSE as u32));
            // The ring stage keeps its points as f32 offsets: micrometres.
            assert!((f.offset_u - 0.01).abs() < 1e-6 && (f.offset_v + 0.005).abs() < 1e-6, "{f:?}");
            assert!((f.diameter_h - 5.52).abs() < 1e-6 && (f.ovality - 0.04 / 5.5).abs() < 1e-6, "{f:?}");
            let mut len = 0;
            assert_eq!(tunnelscan_rings_json(r, std::ptr::null_mut(), 0, &mut len), tunnelscan_status::TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
            let mut buf = vec![0 as c_char; len + 1];
            assert_eq!(tunnelscan_rings_json(r, buf.as_mut_ptr(), buf.len(), &mut len), tunnelscan_status::TUNNELSCAN_STATUS_OK);
            let json: serde_json::Value = serde_json::from_str(std::ffi::CStr::from_ptr(buf.as_ptr()).to_str().unwrap()).unwrap();
            assert_eq!(json["rings"][1]["ring"], 6);
            assert_eq!(json["counts"]["kept"], 4000);

            let (mut ring, mut seg) = (vec![0u32; 4000], vec![0u32; 4000]);
            let mut ringed = 0;
            let st = tunnelscan_rings_label_d(a, p, l, std::ptr::null(), xyz.as_ptr(), 4000, 0, ring.as_mut_ptr(), seg.as_mut_ptr(), &mut ringed);
            assert_eq!(st, tunnelscan_status::TUNNELSCAN_STATUS_OK);
            assert_eq!(ringed, 4000);
            let mut lab = std::ptr::null_mut();
            assert_eq!(tunnelscan_ring_labeller_new(a, p, l, std::ptr::null(), &mut lab), tunnelscan_status::TUNNELSCAN_STATUS_OK);
            for k in 0..4000 {
                let (s, u, v) = (xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
                assert_eq!(ring[k], if s < 11.0 { 5 } else { 6 });
                let deg = crate::profile::direction_angle_deg(&crate::math::Vector2::new(u, v)).rem_euclid(360.0);
                assert_eq!(seg[k], 1 + (deg / 120.0) as u32, "{deg}");
                let (mut r1, mut s1) = (0u32, 0u32);
                assert_eq!(tunnelscan_ring_labeller_run_d(lab, xyz.as_ptr().add(3 * k), 1, 0, &mut r1, &mut s1, std::ptr::null_mut()), tunnelscan_status::TUNNELSCAN_STATUS_OK);
                assert_eq!((r1, s1), (ring[k], seg[k]));
            }
            tunnelscan_ring_labeller_free(lab);
            tunnelscan_rings_free(r);
            tunnelscan_ring_layout_free(l);
            super::super::tunnelscan_profile_free(p);
            super::super::tunnelscan_alignment_free(a);
        }
    }

    #[test]
    fn the_none_label_is_the_library_s() {
        assert_eq!(TUNNELSCAN_LABEL_NONE, NO_LABEL);
    }
}
