//! The as-built axis and profile of a tunnel from its scan alone: for old
//! tunnels and mines without design data, and for the built axis against
//! the design. This module is geometry: it takes the scan's points in memory
//! (`io::axis` reads them) and reads no files. [`workflow`] makes it a stage
//! of a workflow: the axis, optionally the as-built profile, and their record
//! (what `tunnelscan axis` prints, and `run` takes for `[axis] from_scan`).
//!
//! # Seed
//! With a design alignment, the design is the first estimate. Without one
//! ([`seed`]): the principal axis of a thinned sample
//! ([`AxisOptions::seed_points`]) gives one end of the scan (its extreme
//! point along that axis); the principal axes of the sample within
//! [`AxisOptions::seed_window`] of that end (twice, re-centred on the local
//! mean) give the first slice's direction — the first of them, longest
//! first, whose slice shows a tunnel. From there the drift is followed both
//! ways, slice by slice every [`AxisOptions::track_step`] (slab
//! [`AxisOptions::track_thickness`] of the sample, supported within
//! [`AxisOptions::track_support_band`]): each slice's contour centre
//! (below) is the next axis point and the direction from the previous point
//! the next slice's normal, so a curved drift of any length
//! is tracked rather than cut by one straight line; the walk ends after
//! [`AxisOptions::track_misses`] + 1 slices in a row without a tunnel. With
//! a design profile the seed is moved from the contour centre to where the
//! profile's origin then is (minus the profile's intrados centroid).
//!
//! # Slices
//! Every iteration locates every point on the current axis estimate
//! ([`crate::alignment::Alignment::locate_from`], the crate's one point
//! locator: each point in the section plane normal to the axis that holds
//! it, in that plane's `(u, v)`), keeps those within [`AxisOptions::reach`]
//! of the axis, and cuts slices every [`AxisOptions::every`] metres of
//! station (on multiples of it with a design, from the axis's start
//! without), each the points within [`AxisOptions::slice_thickness`]/2 of
//! its station.
//!
//! # Per-slice axis point
//! [`centre::estimate`], in the slice's `(u, v)` about the current axis:
//! - **circle profile**: the centre of the robust ellipse or circle fit
//!   ([`crate::rings::fit_ring`]) of the points within [`AxisOptions::band`]
//!   of the design circle and above its track bed (`v ≥ invert +`
//!   [`AxisOptions::bed_margin`]), minus the design centre;
//! - **another design profile** (the arch template, a drawn polyline): the
//!   2D offset (a translation: the section frames are levelled, so no roll is
//!   fitted) of the design intrados that best fits the points above its
//!   floor (`v ≥ floor +` [`AxisOptions::bed_margin`]: road, track bed and
//!   floor debris left out) and within the band of it, by iteratively
//!   reweighted Gauss–Newton on their signed distances with Tukey's biweight
//!   (`c = 4.685 σ̂`, `σ̂ = 1.4826 MAD`; Holland & Welsch, *Robust regression
//!   using iteratively reweighted least-squares*, Commun. Stat. 6(9), 1977),
//!   so clutter in front of the lining carries no weight; the offset must be
//!   fixed in both directions (the normals' information matrix not near
//!   singular);
//! - **no profile**: the area centroid of the section contour
//!   ([`contour::PolarContour`]: per angular bin of [`AxisOptions::bin_deg`]
//!   the lining's radius, clutter in front of it left out), seen from the
//!   centre itself (iterated until the centre the bins are taken about is
//!   the contour's centroid). **Gaps** (occlusions, a missing floor) are
//!   bridged by interpolating the radius linearly in angle between the bins
//!   either side, which keeps a circular arc exact and cuts a corner or a
//!   niche inside the gap. **Limits**: the contour must be star-shaped from
//!   its centroid (every tunnel and drift is; a cross-passage opening in the
//!   slice is a gap or clutter); it must cover at least
//!   [`AxisOptions::min_contour_coverage_deg`] (a wall or a plane covers
//!   little);
//!   at least [`AxisOptions::min_support`] of the slice's points must lie
//!   within [`AxisOptions::support_band`] of it (random points, a cloud of
//!   clutter do not); a gap wider than a corner moves the centroid by the
//!   area it cuts off (an interpolated chord across a 90° gap of a 5 m
//!   circle shifts it by some centimetres), so gaps under about 30° keep it
//!   within millimetres. The axis is then the contour centroid — not a road
//!   centreline — and the as-built profile is drawn about it.
//!
//! A slice whose estimate fails, or whose RMS residual exceeds
//! [`AxisOptions::max_rms`], is dropped with its reason.
//!
//! # Iteration and smoothing
//! The axis points are the current axis moved by each slice's offset. A
//! slice off the trend of its neighbours (a quadratic in station through up
//! to [`OUTLIER_NEIGHBOURS`] kept slices either side, the slice itself left
//! out) by more than [`AxisOptions::outlier_distance`] and
//! [`AxisOptions::outlier_k`] robust standard deviations (1.4826 × the
//! median of those distances) is dropped, the worst first, and named. The
//! new axis is the Hermite curve ([`Alignment`]) through the kept points at
//! the slices' spacing. The iteration stops once no slice moved more than
//! [`AxisOptions::tolerance`] ([`AxisOptions::contour_tolerance`] for a
//! contour centroid), or after [`AxisOptions::max_iterations`].
//!
//! # Stations
//! With a design, each axis point's station is its design chainage (where
//! the design locates it). Without one, the horizontal length along the
//! axis from its first slice plus [`AxisOptions::start_station`], in the
//! scan's main direction — the order its points were recorded in (the mean
//! station of the first half of the sample below that of the second half;
//! a handheld or tripod scan walks along the drift) — or against it with
//! [`AxisOptions::reverse`].
//!
//! # The as-built axis against the design
//! [`DesignOffset`] per kept slice: where the design locates the built axis
//! point (its design station, its lateral `u` and vertical `v` offsets from
//! the design axis in the design's section frame) and the **station shift**,
//! the built axis's own horizontal length from its first slice minus the
//! design chainage covered (the chainage the built axis gains or loses by
//! running off the design).
//!
//! # As-built profile
//! [`as_built_profile`]: the median, per angular bin about the profile
//! centre (the design profile's, else the axis itself), of the slices'
//! contour radii (those more than twice [`AxisOptions::support_band`] in
//! front of the bin's upper quartile left out: a vehicle parked or a pipe
//! run along part of the window; clutter along the whole window is the
//! contour there, as the lining behind it is never seen) over [`AxisOptions::profile_window`] metres of station
//! around [`AxisOptions::profile_station`] (default the axis's middle), as
//! a drawn polyline profile.

pub mod centre;
pub mod contour;
pub mod seed;
pub mod workflow;

pub use centre::{Estimate, Method};

use crate::alignment::{Alignment, LocateOptions, Pile, Plane};
use crate::math::{Matrix3, Point2, Point3, Real, Vector2, Vector3};
use crate::profile::{median, PolylineProfile, Profile, ProfileTable};
use crate::rings::FitOptions;
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;

/// Neighbouring slices either side in a slice's trend (module doc).
pub const OUTLIER_NEIGHBOURS: usize = 4;

/// Every parameter of the axis (module doc); metres and degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisOptions {
    /// Station spacing of the slices and of the axis points (default 1).
    pub every: Real,
    /// Thickness of a slice along the axis (default 0.5).
    pub slice_thickness: Real,
    /// Farthest a point may be from the axis and be used (default 15).
    pub reach: Real,
    /// Fewest points a scan must hold (default 1000).
    pub min_points: usize,
    /// Most points of the scan kept in memory, an even stride through it
    /// (default 8 000 000; `io::axis`).
    pub max_points: usize,
    /// Points of the thinned sample the seed uses (default 100 000).
    pub seed_points: usize,
    /// Radius of the seed's local principal axes (default 20).
    pub seed_window: Real,
    /// Step of the seed's walk along the drift (default 2).
    pub track_step: Real,
    /// Slab thickness of the seed's slices (default 2).
    pub track_thickness: Real,
    /// Angular bin of the seed's contours (default 10).
    pub track_bin_deg: Real,
    /// Distance from the contour of a point that supports a seed slice
    /// (default 0.2: a seed slice may be tilted against a bend).
    pub track_support_band: Real,
    /// Fewest sample points in a seed slice (default 30).
    pub min_track_points: usize,
    /// Seed slices in a row without a tunnel that the walk steps over
    /// (default 2; one more ends it).
    pub track_misses: usize,
    /// The iteration stops when no slice moves more than this (default 0.0005).
    pub tolerance: Real,
    /// The same for a slice whose point is its contour's centroid (default
    /// 0.005: re-binning the contour about a moved centre moves its
    /// centroid by millimetres).
    pub contour_tolerance: Real,
    /// Most iterations (default 8).
    pub max_iterations: usize,
    /// Largest distance from the design intrados of a point fitted (default 0.3).
    pub band: Real,
    /// Points below the design floor (or track bed) plus this are left out
    /// of template and circle fits (default 0.3).
    pub bed_margin: Real,
    /// Fewest points in a slice (default 50).
    pub min_slice_points: usize,
    /// Least angular coverage of a slice's fitted points (default 180).
    pub min_coverage_deg: Real,
    /// Least angular coverage of a section contour, without a profile and
    /// in the seed's slices (default 270: a tunnel is seen all round, floor
    /// included; a plane or a wall is not).
    pub min_contour_coverage_deg: Real,
    /// Least fraction of a slice's points near its contour (default 0.5).
    pub min_support: Real,
    /// Distance from the contour of a point that supports it (default 0.05).
    pub support_band: Real,
    /// Angular bin of the section contour (default 2).
    pub bin_deg: Real,
    /// Points more than this in front of a bin's lining are clutter (default 0.3).
    pub clutter_gap: Real,
    /// Slices whose RMS residual exceeds this are dropped (default 0.05).
    pub max_rms: Real,
    /// A slice off its neighbours' trend by more than this (and
    /// [`AxisOptions::outlier_k`] robust σ) is dropped (default 0.02).
    pub outlier_distance: Real,
    /// Robust standard deviations of the trend test (default 5).
    pub outlier_k: Real,
    /// Iteration cap of a slice's fit (default 30).
    pub max_fit_iterations: usize,
    /// Station of the first slice without a design (default 0).
    pub start_station: Real,
    /// Stations against the scan's main direction, without a design.
    pub reverse: bool,
    /// The circle and ellipse fit's options (default the ring fit's, but a
    /// fitted centre may be up to 0.2 R off the axis estimate: a seed moved
    /// by clutter).
    pub fit: FitOptions,
    /// Station window of the as-built profile (default 10).
    pub profile_window: Real,
    /// Middle of the as-built profile's window (default: the axis's middle).
    pub profile_station: Option<Real>,
    /// Lining thickness of an as-built profile without a design profile
    /// (default 0.3; it only draws the extrados).
    pub profile_thickness: Real,
}

impl Default for AxisOptions {
    fn default() -> Self {
        AxisOptions {
            every: 1.0,
            slice_thickness: 0.5,
            reach: 15.0,
            min_points: 1000,
            max_points: 8_000_000,
            seed_points: 100_000,
            seed_window: 20.0,
            track_step: 2.0,
            track_thickness: 2.0,
            track_bin_deg: 10.0,
            track_support_band: 0.2,
            min_track_points: 30,
            track_misses: 2,
            tolerance: 5e-4,
            contour_tolerance: 0.005,
            max_iterations: 8,
            band: 0.3,
            bed_margin: 0.3,
            min_slice_points: 50,
            min_coverage_deg: 180.0,
            min_contour_coverage_deg: 270.0,
            min_support: 0.5,
            support_band: 0.05,
            bin_deg: 2.0,
            clutter_gap: 0.3,
            max_rms: 0.05,
            outlier_distance: 0.02,
            outlier_k: 5.0,
            max_fit_iterations: 30,
            start_station: 0.0,
            reverse: false,
            fit: FitOptions { max_radius_change: 0.2, ..FitOptions::default() },
            profile_window: 10.0,
            profile_station: None,
            profile_thickness: 0.3,
        }
    }
}

impl AxisOptions {
    /// The largest move of a slice of `method` in a converged iteration.
    pub fn tolerance_of(&self, method: Method) -> Real {
        if method == Method::Contour {
            self.contour_tolerance
        } else {
            self.tolerance
        }
    }

    /// Checks every value, naming the first bad one.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the option.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("every", self.every),
            ("slice_thickness", self.slice_thickness),
            ("reach", self.reach),
            ("seed_window", self.seed_window),
            ("track_step", self.track_step),
            ("track_thickness", self.track_thickness),
            ("track_bin_deg", self.track_bin_deg),
            ("tolerance", self.tolerance),
            ("contour_tolerance", self.contour_tolerance),
            ("band", self.band),
            ("support_band", self.support_band),
            ("track_support_band", self.track_support_band),
            ("bin_deg", self.bin_deg),
            ("clutter_gap", self.clutter_gap),
            ("max_rms", self.max_rms),
            ("outlier_distance", self.outlier_distance),
            ("outlier_k", self.outlier_k),
            ("profile_window", self.profile_window),
            ("profile_thickness", self.profile_thickness),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be a finite number > 0"));
            }
        }
        for (name, v) in [("bin_deg", self.bin_deg), ("track_bin_deg", self.track_bin_deg)] {
            if v > 45.0 {
                return Err(Error::invalid(name, v, "must be at most 45 degrees"));
            }
        }
        if !(self.bed_margin.is_finite()) {
            return Err(Error::invalid("bed_margin", self.bed_margin, "must be a finite number of metres"));
        }
        for (name, v) in [("min_coverage_deg", self.min_coverage_deg), ("min_contour_coverage_deg", self.min_contour_coverage_deg)] {
            if !(0.0..=360.0).contains(&v) {
                return Err(Error::invalid(name, v, "must be within 0 ..= 360 degrees"));
            }
        }
        if !(0.0..=1.0).contains(&self.min_support) {
            return Err(Error::invalid("min_support", self.min_support, "must be a fraction within 0 ..= 1"));
        }
        if !self.start_station.is_finite() {
            return Err(Error::invalid("start_station", self.start_station, "must be a finite station"));
        }
        if let Some(s) = self.profile_station.filter(|s| !s.is_finite()) {
            return Err(Error::invalid("profile_station", s, "must be a finite station"));
        }
        for (name, v) in [("max_points", self.max_points), ("seed_points", self.seed_points), ("max_iterations", self.max_iterations), ("max_fit_iterations", self.max_fit_iterations)] {
            if v == 0 {
                return Err(Error::invalid(name, v, "must be ≥ 1"));
            }
        }
        if self.min_slice_points < 5 || self.min_track_points < 5 {
            return Err(Error::invalid("min_slice_points", self.min_slice_points.min(self.min_track_points), "must be at least 5"));
        }
        self.fit.validate()
    }
}

/// The design the axis is derived against; either part may be missing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Design<'a> {
    /// The design alignment: the seed, and the stations.
    pub alignment: Option<&'a Alignment>,
    /// The design profile: how a slice's axis point is found.
    pub profiles: Option<&'a ProfileTable>,
}

/// One slice of the final iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Slice {
    /// Station of the axis point.
    pub station: Real,
    /// The axis point, world metres.
    #[serde(serialize_with = "xyz")]
    pub point: Point3,
    /// The last iteration's move of the axis along `u` there, metres.
    pub moved_u: Real,
    /// The last iteration's move along `v`, metres.
    pub moved_v: Real,
    /// RMS residual of the slice's fit, metres.
    pub rms: Real,
    /// Points in the slice.
    pub points: usize,
    /// Points fitted.
    pub used: usize,
    /// Angular coverage of the points fitted, degrees.
    pub coverage_deg: Real,
    /// How the point was found.
    pub method: Method,
}

/// A slice left out of the axis, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dropped {
    /// Its station (on the axis it was cut from).
    pub station: Real,
    /// Why.
    pub reason: String,
}

/// The built axis against the design at one slice (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignOffset {
    /// Design station of the built axis point.
    pub station: Real,
    /// Lateral offset from the design axis, metres (positive left).
    pub u: Real,
    /// Vertical offset in the design's section plane, metres (positive up).
    pub v: Real,
    /// The built axis's horizontal length from its first slice minus the
    /// design chainage covered, metres.
    pub station_shift: Real,
}

/// The derived axis.
#[derive(Debug, Clone)]
pub struct AsBuilt {
    /// The axis: the Hermite curve through the kept slices' points.
    pub alignment: Alignment,
    /// The kept slices, in station order.
    pub slices: Vec<Slice>,
    /// The slices left out, and why.
    pub dropped: Vec<Dropped>,
    /// Iterations run.
    pub iterations: usize,
    /// The last iteration's largest move, metres.
    pub moved: Real,
    /// Whether every slice's last move was within its tolerance
    /// ([`AxisOptions::tolerance_of`]).
    pub converged: bool,
    /// With a design alignment, the built axis against it.
    pub against_design: Option<Vec<DesignOffset>>,
    /// Points the scan held (of which the axis used the sample given).
    pub points: usize,
}

fn xyz<S: serde::Serializer>(p: &Point3, s: S) -> std::result::Result<S::Ok, S::Error> {
    [p.x, p.y, p.z].serialize(s)
}

/// A slice's station, its point count, and its axis point and estimate or
/// why it has none.
type SliceOutcome = (Real, usize, std::result::Result<(Point3, Estimate), String>);

/// Every point's station and `(u, v)` on `axis` within `reach`, by station.
type Located = Vec<(Real, Point2)>;

/// Locates `points` on `axis` (module doc, "Slices"), sorted by station.
fn locate_all(points: &[Point3], axis: &Alignment, reach: Real) -> Located {
    let opts = LocateOptions::default();
    let mut out: Located = points
        .par_chunks(4096)
        .map(|chunk| {
            let mut hint = None;
            let mut v = Vec::with_capacity(chunk.len());
            for p in chunk {
                if let Ok(loc) = axis.locate_from(p, Plane::Normal, hint, &opts) {
                    hint = Some(loc.station);
                    if loc.distance <= reach {
                        v.push((loc.station, Point2::new(loc.lateral, loc.vertical)));
                    }
                }
            }
            v
        })
        .flatten_iter()
        .collect();
    out.par_sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The points of `located` within `half` of station `s`.
fn slab(located: &Located, s: Real, half: Real) -> Vec<Point2> {
    let lo = located.partition_point(|p| p.0 < s - half);
    let hi = located.partition_point(|p| p.0 <= s + half);
    located[lo..hi].iter().map(|p| p.1).collect()
}

/// An even stride through `points`, at most `max` of them.
pub fn thin(points: &[Point3], max: usize) -> Vec<Point3> {
    let stride = points.len().div_ceil(max.max(1)).max(1);
    points.iter().step_by(stride).copied().collect()
}

/// The slices' stations on `axis`: multiples of `every` with a design,
/// from the axis's start without.
/// A station within half a spacing beyond an end is cut at the end, so the
/// axis does not lose its last slice to a rounding of its length.
fn slice_stations(axis: &Alignment, on_multiples: bool, every: Real) -> Vec<Real> {
    let (start, end) = (axis.start(), axis.end());
    let first = if on_multiples { ((start - every / 2.0) / every).ceil() * every } else { start };
    let n = ((end + every / 2.0 - first) / every).floor();
    if n < 0.0 {
        return Vec::new();
    }
    let mut out: Vec<Real> = (0..=n as usize).map(|k| (first + k as Real * every).clamp(start, end)).collect();
    out.dedup_by(|b, a| *b - *a < 1e-9);
    out
}

/// The Hermite curve through `points` in order, stations the horizontal
/// length from the first plus `start` (points within 1 mm of the previous
/// one are skipped).
fn through(points: &[Point3], start: Real) -> Result<Alignment> {
    let mut kept: Vec<Point3> = Vec::with_capacity(points.len());
    for p in points {
        if kept.last().map_or(true, |q| (p - q).norm() > 1e-3) {
            kept.push(*p);
        }
    }
    if kept.len() < 2 {
        return Err(Error::Degenerate("fewer than two distinct axis points".into()));
    }
    let mut s = 0.0;
    let mut piles = Vec::with_capacity(kept.len());
    for (i, p) in kept.iter().enumerate() {
        if i > 0 {
            s += (p - kept[i - 1]).norm();
        }
        piles.push(Pile { station: s, point: *p });
    }
    let provisional = Alignment::new(piles)?;
    let piles = provisional
        .piles()
        .iter()
        .map(|p| Ok(Pile { station: start + provisional.horizontal_length(provisional.start(), p.station)?, point: p.point }))
        .collect::<Result<Vec<_>>>()?;
    if piles.windows(2).any(|w| w[1].station <= w[0].station) {
        return Err(Error::Degenerate("the axis has a vertical stretch (a shaft): its horizontal length does not increase".into()));
    }
    Alignment::new(piles)
}

/// The design profile at station `s`, if any.
fn profile_at(profiles: Option<&ProfileTable>, s: Real) -> Option<Profile> {
    profiles.map(|t| t.at(s))
}

/// Derives the as-built axis of the tunnel in `points` (module doc).
///
/// # Errors
/// [`Error::InvalidParameter`] for bad options; [`Error::Degenerate`] when
/// the scan holds too few points, shows no tunnel, or too short a one.
pub fn derive(points: &[Point3], design: Design, opts: &AxisOptions) -> Result<AsBuilt> {
    opts.validate()?;
    let points: Vec<Point3> = points.iter().copied().filter(|p| p.coords.iter().all(|c| c.is_finite())).collect();
    if points.len() < opts.min_points {
        return Err(Error::Degenerate(format!("the scan holds {} points, fewer than {} for an axis", points.len(), opts.min_points)));
    }
    let mut axis = match design.alignment {
        Some(a) => a.clone(),
        None => seed_axis(&points, design.profiles, opts)?,
    };
    let half = opts.slice_thickness / 2.0;
    let mut iterations = 0;
    let mut moved = Real::INFINITY;
    let mut kept: Vec<Slice> = Vec::new();
    let mut dropped: Vec<Dropped> = Vec::new();
    let mut settled = false;
    while iterations < opts.max_iterations && !settled {
        iterations += 1;
        let located = locate_all(&points, &axis, opts.reach);
        let stations = slice_stations(&axis, design.alignment.is_some(), opts.every);
        let results: Vec<SliceOutcome> = stations
            .par_iter()
            .map(|&s| {
                let pts = slab(&located, s, half);
                let n = pts.len();
                let est = centre::estimate(&pts, profile_at(design.profiles, s).as_ref(), opts).and_then(|e| {
                    if e.rms > opts.max_rms {
                        return Err(format!("RMS residual {:.4} m, more than {} m", e.rms, opts.max_rms));
                    }
                    let f = axis.frame(s, Plane::Normal).map_err(|e| e.to_string())?;
                    Ok((f.to_world(e.offset.x, e.offset.y), e))
                });
                (s, n, est)
            })
            .collect();
        // Slices before the first and after the last with points enough are
        // outside the scan, not dropped.
        let has = |r: &(Real, usize, _)| r.1 >= opts.min_slice_points;
        let (Some(lo), Some(hi)) = (results.iter().position(has), results.iter().rposition(has)) else {
            return Err(Error::Degenerate(format!(
                "no slice of the axis holds {} points within {} m (is the scan in the alignment's frame?)",
                opts.min_slice_points, opts.reach
            )));
        };
        dropped.clear();
        let mut good: Vec<(Real, Point3, Estimate, usize)> = Vec::new();
        for (s, n, r) in results.into_iter().take(hi + 1).skip(lo) {
            match r {
                Ok((p, e)) => good.push((s, p, e, n)),
                Err(reason) => dropped.push(Dropped { station: s, reason }),
            }
        }
        for (k, dev, limit) in trend_outliers(&good.iter().map(|g| (g.0, g.1)).collect::<Vec<_>>(), opts) {
            dropped.push(Dropped { station: good[k].0, reason: format!("{dev:.4} m off the neighbouring slices' trend (limit {limit:.4} m)") });
        }
        let outliers: Vec<Real> = dropped.iter().map(|d| d.station).collect();
        good.retain(|g| !outliers.contains(&g.0));
        dropped.sort_by(|a, b| a.station.total_cmp(&b.station));
        let why = || dropped.first().map(|d| format!(" (at station {:.3}: {})", d.station, d.reason)).unwrap_or_default();
        if good.is_empty() {
            return Err(Error::Degenerate(format!("no tunnel found in the scan: no slice gives an axis point{}", why())));
        }
        if good.len() < 2 {
            return Err(Error::Degenerate(format!(
                "one slice of the tunnel gives an axis point: the tunnel found is shorter than one slice spacing of {} m{}",
                opts.every,
                why()
            )));
        }
        moved = good.iter().map(|g| g.2.offset.norm()).fold(0.0, Real::max);
        settled = good.iter().all(|g| g.2.offset.norm() < opts.tolerance_of(g.2.method));
        if !settled && iterations < opts.max_iterations {
            // Not the last iteration: a slice dropped beyond the first or
            // the last good one keeps the current axis point, so the axis
            // keeps its extent while a poor seed improves (module doc).
            let (first, last) = (good[0].0, good[good.len() - 1].0);
            let hold = Estimate { offset: Vector2::zeros(), ..good[0].2 };
            for d in dropped.iter().filter(|d| d.station < first || d.station > last) {
                good.push((d.station, axis.position(d.station)?, hold, 0));
            }
            good.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let (new_axis, stations) = match design.alignment {
            Some(d) => on_design(d, &mut good, &mut dropped)?,
            None => {
                let pts: Vec<Point3> = good.iter().map(|g| g.1).collect();
                let a = through(&pts, opts.start_station)?;
                let st = good.iter().map(|g| a.locate(&g.1, Plane::Normal).map(|l| l.station).unwrap_or(g.0)).collect();
                (a, st)
            }
        };
        kept = good
            .iter()
            .zip(stations)
            .map(|((_, p, e, n), station)| Slice {
                station,
                point: *p,
                moved_u: e.offset.x,
                moved_v: e.offset.y,
                rms: e.rms,
                points: *n,
                used: e.used,
                coverage_deg: e.coverage_deg,
                method: e.method,
            })
            .collect();
        axis = new_axis;
    }
    let against_design = design.alignment.map(|d| against(d, &axis, &kept)).transpose()?;
    Ok(AsBuilt { alignment: axis, slices: kept, dropped, iterations, moved, converged: settled, against_design, points: points.len() })
}

/// The axis through `good` in design chainage (module doc, "Stations"):
/// a point whose design station does not increase is dropped.
fn on_design(design: &Alignment, good: &mut Vec<(Real, Point3, Estimate, usize)>, dropped: &mut Vec<Dropped>) -> Result<(Alignment, Vec<Real>)> {
    let mut piles: Vec<Pile> = Vec::with_capacity(good.len());
    let mut keep = Vec::with_capacity(good.len());
    for g in good.iter() {
        match design.locate(&g.1, Plane::Normal) {
            Ok(l) if piles.last().map_or(true, |q| l.station > q.station + 1e-6) => {
                piles.push(Pile { station: l.station, point: g.1 });
                keep.push(true);
            }
            Ok(l) => {
                dropped.push(Dropped { station: g.0, reason: format!("its design station {:.4} does not increase", l.station) });
                keep.push(false);
            }
            Err(e) => {
                dropped.push(Dropped { station: g.0, reason: format!("off the design alignment ({e})") });
                keep.push(false);
            }
        }
    }
    let mut k = keep.into_iter();
    good.retain(|_| k.next().unwrap_or(false));
    let stations = piles.iter().map(|p| p.station).collect();
    if piles.len() < 2 {
        return Err(Error::Degenerate("fewer than two axis points lie along the design alignment".into()));
    }
    Ok((Alignment::new(piles)?, stations))
}

/// The seed axis from the scan alone (module doc, "Seed"), oriented.
fn seed_axis(points: &[Point3], profiles: Option<&ProfileTable>, opts: &AxisOptions) -> Result<Alignment> {
    let sample = thin(points, opts.seed_points);
    let seeds = seed::seed(&sample, opts)?;
    // With a profile, from the contour centre to the profile's origin.
    let shift = profiles.map(|t| t.at(opts.start_station).intrados().centroid().coords).unwrap_or_else(Vector2::zeros);
    let mut pts: Vec<Point3> = seeds.iter().map(|s| s.point - s.lateral * shift.x - s.up * shift.y).collect();
    let provisional = through(&pts, 0.0)?;
    // The scan's main direction: the order its points were recorded in.
    let half = sample.len() / 2;
    let mean_station = |pts: &[Point3]| {
        let s: Vec<Real> = pts.iter().filter_map(|p| provisional.locate(p, Plane::Normal).ok()).map(|l| l.station).collect();
        s.iter().sum::<Real>() / s.len().max(1) as Real
    };
    let backwards = mean_station(&sample[..half]) > mean_station(&sample[half..]);
    if backwards != opts.reverse {
        pts.reverse();
    }
    through(&pts, opts.start_station)
}

/// The slices off their neighbours' trend (module doc), worst first:
/// `(index, distance, limit)`.
fn trend_outliers(slices: &[(Real, Point3)], opts: &AxisOptions) -> Vec<(usize, Real, Real)> {
    let n = slices.len();
    let mut alive = vec![true; n];
    let mut out = Vec::new();
    loop {
        let devs: Vec<Option<Real>> = (0..n).map(|k| if alive[k] { trend_distance(slices, &alive, k) } else { None }).collect();
        let mut all: Vec<Real> = devs.iter().flatten().copied().collect();
        let Some(med) = median(&mut all) else { break };
        let limit = opts.outlier_distance.max(opts.outlier_k * 1.4826 * med);
        let worst = devs.iter().enumerate().filter_map(|(k, d)| d.map(|d| (k, d))).max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((k, d)) if d > limit => {
                alive[k] = false;
                out.push((k, d, limit));
            }
            _ => break,
        }
    }
    out
}

/// The distance of slice `k` from the quadratic in station through its
/// kept neighbours (module doc), `None` with fewer than 4 of them.
fn trend_distance(slices: &[(Real, Point3)], alive: &[bool], k: usize) -> Option<Real> {
    let before = (0..k).rev().filter(|&i| alive[i]).take(OUTLIER_NEIGHBOURS);
    let after = (k + 1..slices.len()).filter(|&i| alive[i]).take(OUTLIER_NEIGHBOURS);
    let nb: Vec<usize> = before.chain(after).collect();
    if nb.len() < 4 {
        return None;
    }
    let s0 = slices[k].0;
    let mut m = Matrix3::zeros();
    let mut b = [Vector3::zeros(); 3];
    for &i in &nb {
        let t = slices[i].0 - s0;
        let phi = Vector3::new(1.0, t, t * t);
        m += phi * phi.transpose();
        for (axis, bb) in b.iter_mut().enumerate() {
            *bb += phi * slices[i].1[axis];
        }
    }
    let inv = m.try_inverse()?;
    let pred = Point3::new((inv * b[0]).x, (inv * b[1]).x, (inv * b[2]).x);
    Some((slices[k].1 - pred).norm())
}

/// The built axis against the design at every kept slice (module doc).
fn against(design: &Alignment, built: &Alignment, slices: &[Slice]) -> Result<Vec<DesignOffset>> {
    let Some(first) = slices.first() else { return Ok(Vec::new()) };
    slices
        .iter()
        .map(|s| {
            let l = design.locate(&s.point, Plane::Normal)?;
            let along = built.horizontal_length(first.station, s.station)?;
            Ok(DesignOffset { station: l.station, u: l.lateral, v: l.vertical, station_shift: along - (s.station - first.station) })
        })
        .collect()
}

/// The as-built profile (module doc): the median contour of `points` about
/// `centre` (section coordinates on `axis`) over the options' station
/// window, as a polyline profile of lining thickness `thickness`.
///
/// # Errors
/// [`Error::Degenerate`] when the window holds no slice with a contour or
/// the contour covers less than [`AxisOptions::min_coverage_deg`]; the
/// polyline's own errors ([`PolylineProfile::new`]).
pub fn as_built_profile(points: &[Point3], axis: &Alignment, centre: Point2, thickness: Real, opts: &AxisOptions) -> Result<PolylineProfile> {
    opts.validate()?;
    let mid = opts.profile_station.unwrap_or((axis.start() + axis.end()) / 2.0);
    let (from, to) = ((mid - opts.profile_window / 2.0).max(axis.start()), (mid + opts.profile_window / 2.0).min(axis.end()));
    if from > to {
        return Err(Error::invalid("profile_station", mid, format!("the window lies outside the axis's stations {} .. {}", axis.start(), axis.end())));
    }
    let located = locate_all(points, axis, opts.reach);
    let n = contour::bins(opts.bin_deg);
    let mut per_bin: Vec<Vec<Real>> = vec![Vec::new(); n];
    let mut slices = 0;
    let mut s = from;
    while s <= to + 1e-9 {
        let pts = slab(&located, s, opts.slice_thickness / 2.0);
        if pts.len() >= opts.min_slice_points {
            let pc = contour::PolarContour::of(&pts, centre, opts.bin_deg, opts.clutter_gap);
            slices += 1;
            for (k, r) in pc.radii.iter().enumerate() {
                if let Some(r) = r {
                    per_bin[k].push(*r);
                }
            }
        }
        s += opts.every;
    }
    if slices == 0 {
        return Err(Error::Degenerate(format!("no slice between stations {from:.3} and {to:.3} holds {} points", opts.min_slice_points)));
    }
    // Per bin, the median of the slices' lining radii: clutter in front of
    // the lining in some slices (a parked vehicle) left out.
    let radii: Vec<Option<Real>> = per_bin
        .iter_mut()
        .map(|v| {
            if v.is_empty() {
                return None;
            }
            let q = ((v.len() as Real - 1.0) * 0.75).round() as usize;
            let (_, &mut top, _) = v.select_nth_unstable_by(q, Real::total_cmp);
            let mut kept: Vec<Real> = v.iter().copied().filter(|r| *r >= top - 2.0 * opts.support_band).collect();
            median(&mut kept)
        })
        .collect();
    let shape = contour::PolarContour::from_radii(centre, radii);
    let cover = shape.coverage_deg();
    if cover < opts.min_coverage_deg {
        return Err(Error::Degenerate(format!("the median contour covers {cover:.0}°, less than {}°", opts.min_coverage_deg)));
    }
    let filled = shape.filled().ok_or_else(|| Error::Degenerate("the median contour is empty".into()))?;
    PolylineProfile::new(shape.vertices(&filled), thickness)
}

/// The as-built profile of `built` ([`as_built_profile`]) about the design
/// profile's centre at the window's middle with its lining thickness, or
/// without a design profile about the axis itself with
/// [`AxisOptions::profile_thickness`].
///
/// # Errors
/// As [`as_built_profile`].
pub fn built_profile(points: &[Point3], built: &AsBuilt, design: Design, opts: &AxisOptions) -> Result<PolylineProfile> {
    let a = &built.alignment;
    let mid = opts.profile_station.unwrap_or((a.start() + a.end()) / 2.0);
    let (centre, thickness) = match profile_at(design.profiles, mid) {
        Some(p) => (p.centre(), lining_thickness(&p)),
        None => (Point2::origin(), opts.profile_thickness),
    };
    as_built_profile(points, a, centre, thickness, opts)
}

/// A design profile's lining thickness.
fn lining_thickness(p: &Profile) -> Real {
    match p {
        Profile::Arch(a) => a.lining_thickness,
        Profile::Polyline(p) => p.thickness(),
        Profile::Circle(c) => c.lining_thickness,
    }
}
