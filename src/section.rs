//! Cross-sections at any station (paper §3.2, §4.5, Fig. 11): the slab of scan
//! points around a section plane in 2D section coordinates `(u, v)`, the BIM
//! model's cut and the design contour in the same frame, the signed deviation
//! of each point from the design intrados, and per-section statistics; and the
//! per-point pass that gives every point of a whole scan its station, lateral,
//! vertical and deviation (the [`crate::scan`] pass runs them over files).
//!
//! # Conventions (DESIGN.md)
//! - The plane at station `s` passes through `C(s)` with normal the tangent
//!   ([`Plane::Normal`], the paper's) or the horizontal part of it
//!   ([`Plane::Vertical`]); `(u, v, w)` come from [`Frame::to_section`]: `u`
//!   lateral (positive left looking towards increasing station), `v` up in the
//!   plane, `w` the signed distance from the plane along its normal.
//! - The **slab** at `s` holds the points with `|w| ≤ thickness / 2` and
//!   `√(u² + v²) ≤ extent`, so a plane through a curved alignment does not pick
//!   up the tunnel again far away. Slab points are projected onto the plane
//!   (their `(u, v)`); `w` is kept.
//! - **Deviation** is the signed distance in the section plane from the design
//!   intrados at `s`: positive outside (overbreak, outward displacement),
//!   negative inside (underbreak, convergence).
//!
//! # Submodules
//! - [`cut`] — plane ∩ triangle mesh → polylines in `(u, v)` (the BIM cut and
//!   the terrain line);
//! - [`coverage`] — the share of the design contour with data, by arc length;
//! - [`stats`] — per-section statistics (mean, RMS, extremes, over/underbreak
//!   areas, clear width, crown height, sectors);
//! - [`multi`] — many sections in one pass over a scan;
//! - [`region`] — the boxes of space a pass needs (slabs, station intervals),
//!   for spatially indexed reads;
//! - [`stations`] — which stations to cut (one rule for every front end).

pub mod coverage;
pub mod cut;
pub mod multi;
pub mod region;
pub mod stations;
pub mod stats;

/// What the section modules' tests share: an alignment and a random source.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::alignment::{Alignment, Pile};
    use crate::math::{Point3, Real};

    /// A circular curve of radius `r` from the origin along `+x`, turning
    /// left, `length` metres long, rising `grade` metres a metre: piles
    /// every 10 m.
    pub(crate) fn arc(r: Real, length: Real, grade: Real) -> Alignment {
        let piles = (0..=(length / 10.0) as usize)
            .map(|i| {
                let s = i as Real * 10.0;
                Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), grade * s) }
            })
            .collect();
        Alignment::new(piles).unwrap()
    }

    /// A 64-bit linear congruential generator (Knuth's MMIX constants):
    /// reproducible uniform numbers in `[0, 1)` from a seed.
    pub(crate) struct Lcg(pub(crate) u64);

    impl Lcg {
        pub(crate) fn next(&mut self) -> Real {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as Real / (1u64 << 53) as Real
        }
    }
}

pub use cut::{cut_mesh, cut_mesh_within, cut_model, Polyline2};
pub use multi::{cut_scan, SectionCutter, SlabBuckets};
pub use region::{Aabb, Region};
pub use stations::StationList;
pub use stats::{SectionStats, SectorStats, StatsOptions, DEFAULT_BAND};

use crate::alignment::{Alignment, Frame, LocateOptions, Plane};
use crate::math::{Point2, Point3, Real};
use crate::profile::{Contour, Profile, ProfileTable};
use crate::{Error, Result};

/// How a section's slab is cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceOptions {
    /// The cutting plane.
    pub plane: Plane,
    /// Slab thickness across the plane, metres (default 0.1: at a terrestrial
    /// scanner's 1° steps from setups 10 m apart, twice the points of a 5 cm
    /// slab, while a lining on a 300 m curve moves < 0.01 mm across it).
    pub thickness: Real,
    /// Largest distance from `C(s)` kept, metres (default 50).
    pub extent: Real,
}

impl Default for SliceOptions {
    fn default() -> Self {
        SliceOptions { plane: Plane::Normal, thickness: 0.1, extent: 50.0 }
    }
}

impl SliceOptions {
    /// Checks `thickness` and `extent` are finite and positive.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the parameter.
    pub fn validate(&self) -> Result<()> {
        if !(self.thickness.is_finite() && self.thickness > 0.0) {
            return Err(Error::invalid("thickness", self.thickness, "must be > 0 metres"));
        }
        if !(self.extent.is_finite() && self.extent > 0.0) {
            return Err(Error::invalid("extent", self.extent, "must be > 0 metres"));
        }
        Ok(())
    }
}

/// A scan point in a section's slab.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionPoint {
    /// Index of the point in the scan (or in the slice passed in).
    pub index: u64,
    /// Lateral coordinate, metres (positive left).
    pub u: Real,
    /// Vertical coordinate in the plane, metres.
    pub v: Real,
    /// Signed distance from the plane along its normal, metres.
    pub w: Real,
}

/// A cut section: its frame, the design profile there and the slab's points
/// with their deviations.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The frame at the section's station.
    pub frame: Frame,
    /// The design profile at the station.
    pub profile: Profile,
    /// Slab points, in scan order.
    pub points: Vec<SectionPoint>,
    /// Deviation of each point from the design intrados (same order), metres.
    pub deviations: Vec<Real>,
}

impl Section {
    /// A section from its frame, profile and slab points; computes deviations.
    pub fn new(frame: Frame, profile: Profile, points: Vec<SectionPoint>) -> Section {
        let design = Design::from_profile(profile.clone());
        let deviations = points.iter().map(|p| design.deviation(frame.station, &Point2::new(p.u, p.v))).collect();
        Section { frame, profile, points, deviations }
    }

    /// The station.
    pub fn station(&self) -> Real {
        self.frame.station
    }

    /// Statistics of the points within the band around the intrados ([`stats`]).
    pub fn stats(&self, opts: &StatsOptions) -> SectionStats {
        stats::section_stats(self, opts)
    }
}

/// The points of `points` in the slab at `station` (module doc), with their
/// `(u, v, w)`; `index` is the position in `points`. A pure function for the C
/// ABI and PDAL's `filters.tunnelsection`.
///
/// # Errors
/// Station outside the alignment, invalid thickness or extent.
///
/// # Examples
/// ```
/// use tunnelscan::alignment::{Alignment, Pile, Plane};
/// use tunnelscan::math::Point3;
/// use tunnelscan::section::slab_points;
/// let a = Alignment::new(vec![
///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
///     Pile { station: 100.0, point: Point3::new(100.0, 0.0, 0.0) },
/// ]).unwrap();
/// let pts = [Point3::new(50.01, 3.0, 4.0), Point3::new(50.2, 3.0, 4.0)];
/// let s = slab_points(&a, 50.0, Plane::Normal, 0.05, 50.0, &pts).unwrap();
/// assert_eq!(s.len(), 1);
/// assert!((s[0].u - 3.0).abs() < 1e-12 && (s[0].w - 0.01).abs() < 1e-9);
/// ```
pub fn slab_points(
    alignment: &Alignment,
    station: Real,
    plane: Plane,
    thickness: Real,
    extent: Real,
    points: &[Point3],
) -> Result<Vec<SectionPoint>> {
    let opts = SliceOptions { plane, thickness, extent };
    let cutter = SectionCutter::new(alignment, &[station], &opts)?;
    let mut buckets = cutter.buckets();
    cutter.route(points, 0, &mut buckets);
    Ok(buckets.points.swap_remove(0))
}

/// Where a point sits relative to the alignment and the design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointResult {
    /// Station whose section plane holds the point, metres.
    pub station: Real,
    /// Lateral coordinate `u` (positive left), metres.
    pub lateral: Real,
    /// Vertical coordinate `v` in the section plane, metres.
    pub vertical: Real,
    /// Signed distance from the design intrados (positive outside), metres.
    pub deviation: Real,
}

impl PointResult {
    /// The value written for a flagged point: all four fields NaN.
    pub const FLAGGED: PointResult =
        PointResult { station: Real::NAN, lateral: Real::NAN, vertical: Real::NAN, deviation: Real::NAN };

    /// True unless this is a flagged (NaN) result.
    pub fn is_located(&self) -> bool {
        !self.station.is_nan()
    }
}

/// The outcome of locating one point for the per-point pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointOutcome {
    /// The point was located within the range and distance limits.
    Located(PointResult),
    /// Its foot on the centreline is before the first or after the last station
    /// (or a coordinate is not finite).
    OutsideRange,
    /// It is farther than the maximum distance from the centreline.
    TooFar {
        /// The station whose plane holds it, metres.
        station: Real,
        /// Its distance from `C(station)`, metres.
        distance: Real,
    },
}

/// The design intrados along the tunnel, prepared for many deviation queries:
/// a constant drawn profile's contour is built once; the template's and the
/// circle's distances are closed-form ([`Profile::deviation`]); a varying table is evaluated at
/// each station.
#[derive(Debug, Clone)]
pub enum Design {
    /// No design: points are located only, their deviation is NaN.
    Absent,
    /// One template everywhere.
    Template(Profile),
    /// One drawn profile everywhere, with its intrados contour.
    Drawn(Profile, Contour),
    /// Profiles varying along the tunnel.
    Varying(ProfileTable),
}

impl Design {
    /// Prepares `profiles`.
    pub fn new(profiles: &ProfileTable) -> Design {
        if profiles.profiles().count() == 1 {
            Design::from_profile(profiles.at(0.0))
        } else {
            Design::Varying(profiles.clone())
        }
    }

    /// A design with one profile everywhere.
    pub fn from_profile(profile: Profile) -> Design {
        match profile {
            Profile::Arch(_) | Profile::Circle(_) => Design::Template(profile),
            Profile::Polyline(_) => {
                let c = profile.intrados();
                Design::Drawn(profile, c)
            }
        }
    }

    /// The profile at station `s` (`None` without a design).
    pub fn profile(&self, s: Real) -> Option<Profile> {
        match self {
            Design::Absent => None,
            Design::Template(p) | Design::Drawn(p, _) => Some(p.clone()),
            Design::Varying(t) => Some(t.at(s)),
        }
    }

    /// Whether some profile of the design has a track bed.
    pub fn has_track_bed(&self) -> bool {
        match self {
            Design::Absent | Design::Drawn(..) => false,
            Design::Template(p) => p.track_bed().is_some(),
            Design::Varying(t) => t.profiles().any(|p| p.track_bed().is_some()),
        }
    }

    /// Whether `(u, v)` at station `s` lies in a circle profile's track-bed
    /// zone ([`Profile::in_track_bed`]): fill, not lining, left out of the
    /// lining statistics.
    #[inline]
    pub fn in_track_bed(&self, s: Real, uv: &Point2) -> bool {
        match self {
            Design::Absent | Design::Drawn(..) => false,
            Design::Template(p) => p.in_track_bed(uv),
            Design::Varying(t) => t.at(s).in_track_bed(uv),
        }
    }

    /// Signed distance of `(u, v)` from the intrados at station `s`.
    #[inline]
    pub fn deviation(&self, s: Real, uv: &Point2) -> Real {
        match self {
            Design::Absent => Real::NAN,
            Design::Template(p) => p.deviation(uv),
            Design::Drawn(_, c) => c.signed_distance(uv),
            Design::Varying(t) => t.at(s).deviation(uv),
        }
    }
}

/// Points per parallel block of a batch of deviations (the scan pass's
/// chunks, [`Deviator::batch`] callers, the ring stages): each block is
/// warm-started from its own first point, so results do not depend on the
/// number of threads.
pub const BLOCK_POINTS: usize = 1 << 14;

/// The default largest distance from the centreline of a point the
/// per-point deviation locates, metres (`deviation --max-distance`, the PDAL
/// stage's `max_distance`, Python's `deviation`): the reach of a tunnel
/// scan. A point beyond it (the mountain over the portal, another tunnel of
/// the project) is flagged instead of being given a far-away station.
/// [`Deviator::new`] itself sets no limit until told ([`Deviator::with_max_distance`]).
pub const DEFAULT_MAX_DISTANCE: Real = 50.0;

/// Per-point station, offsets and deviation against an alignment and design,
/// reusable across batches and threads (it is `Sync`). It borrows its
/// alignment, or owns a copy ([`Deviator::owned`], for handles such as the C
/// ABI's that outlive the caller's borrow).
#[derive(Debug, Clone)]
pub struct Deviator<'a> {
    alignment: std::borrow::Cow<'a, Alignment>,
    design: Design,
    plane: Plane,
    max_distance: Real,
    locate: LocateOptions,
    /// Whether some profile of the design has a track bed (else no point is
    /// tested for one: the per-point pass pays nothing for it).
    track_bed: bool,
}

impl<'a> Deviator<'a> {
    /// A deviator with no distance limit.
    pub fn new(alignment: &'a Alignment, profiles: &ProfileTable, plane: Plane) -> Deviator<'a> {
        Deviator::with_design(std::borrow::Cow::Borrowed(alignment), Design::new(profiles), plane)
    }

    /// A deviator that owns `alignment`; `profiles` `None` locates points only
    /// (NaN deviations).
    pub fn owned(alignment: Alignment, profiles: Option<&ProfileTable>, plane: Plane) -> Deviator<'static> {
        Deviator::with_design(std::borrow::Cow::Owned(alignment), profiles.map_or(Design::Absent, Design::new), plane)
    }

    fn with_design(alignment: std::borrow::Cow<'a, Alignment>, design: Design, plane: Plane) -> Deviator<'a> {
        let track_bed = design.has_track_bed();
        Deviator {
            alignment,
            design,
            plane,
            max_distance: Real::INFINITY,
            locate: LocateOptions::default(),
            track_bed,
        }
    }

    /// Flags points farther than `d` metres from `C(station)`.
    ///
    /// # Errors
    /// `d` not > 0 (NaN included).
    pub fn with_max_distance(mut self, d: Real) -> Result<Self> {
        if d.is_nan() || d <= 0.0 {
            return Err(Error::invalid("max_distance", d, "must be > 0 metres"));
        }
        self.max_distance = d;
        Ok(self)
    }

    /// Locates points with `opts` instead of [`LocateOptions::default`].
    pub fn with_locate_options(mut self, opts: LocateOptions) -> Self {
        self.locate = opts;
        self
    }

    /// The prepared design.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The alignment points are located on.
    pub fn alignment(&self) -> &Alignment {
        &self.alignment
    }

    /// The distance beyond which points are flagged, metres (infinite by
    /// default).
    pub fn max_distance(&self) -> Real {
        self.max_distance
    }

    /// Locates `p` (warm-started at station `hint`) and measures its deviation.
    pub fn classify(&self, p: &Point3, hint: Option<Real>) -> PointOutcome {
        match self.alignment.locate_from(p, self.plane, hint, &self.locate) {
            Ok(loc) if loc.distance > self.max_distance => PointOutcome::TooFar { station: loc.station, distance: loc.distance },
            Ok(loc) => PointOutcome::Located(PointResult {
                station: loc.station,
                lateral: loc.lateral,
                vertical: loc.vertical,
                deviation: self.design.deviation(loc.station, &Point2::new(loc.lateral, loc.vertical)),
            }),
            Err(_) => PointOutcome::OutsideRange,
        }
    }

    /// The result of `p` warm-started at `*hint`, which is moved to its station
    /// (also for a point too far, so the next point starts near it); flagged
    /// points give [`PointResult::FLAGGED`].
    #[inline]
    pub fn next(&self, p: &Point3, hint: &mut Option<Real>) -> PointResult {
        match self.classify(p, *hint) {
            PointOutcome::Located(r) => {
                *hint = Some(r.station);
                r
            }
            PointOutcome::TooFar { station, .. } => {
                *hint = Some(station);
                PointResult::FLAGGED
            }
            PointOutcome::OutsideRange => PointResult::FLAGGED,
        }
    }

    /// Whether located result `r` lies in its profile's track-bed zone
    /// ([`Design::in_track_bed`]); false for a flagged one.
    #[inline]
    pub fn in_track_bed(&self, r: &PointResult) -> bool {
        self.track_bed && r.is_located() && self.design.in_track_bed(r.station, &Point2::new(r.lateral, r.vertical))
    }

    /// Results for a batch, each point warm-started from the previous one
    /// ([`Deviator::next`]); flagged points get [`PointResult::FLAGGED`].
    /// Returns the number flagged. `out` is cleared first.
    pub fn batch(&self, points: &[Point3], out: &mut Vec<PointResult>) -> usize {
        out.clear();
        out.reserve(points.len());
        let mut hint = None;
        out.extend(points.iter().map(|p| self.next(p, &mut hint)));
        out.iter().filter(|r| !r.is_located()).count()
    }
}

/// Station, offsets and deviation of one point (a convenience over
/// [`Deviator`]; for many points build one `Deviator` and reuse it).
///
/// # Errors
/// [`Error::OutsideAlignment`] when the point's foot is outside the alignment.
///
/// # Examples
/// ```
/// use tunnelscan::alignment::{Alignment, Pile, Plane};
/// use tunnelscan::math::Point3;
/// use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
/// use tunnelscan::section::point_deviation;
/// let a = Alignment::new(vec![
///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
///     Pile { station: 100.0, point: Point3::new(100.0, 0.0, 0.0) },
/// ]).unwrap();
/// let t = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
/// // Crown of the intrados is at v = 1.56 + 4.0; 0.1 m above it is 0.1 outside.
/// let r = point_deviation(&a, &t, Plane::Normal, &Point3::new(40.0, 0.0, 5.66), None).unwrap();
/// assert!((r.station - 40.0).abs() < 1e-9 && (r.deviation - 0.1).abs() < 1e-9);
/// ```
pub fn point_deviation(
    alignment: &Alignment,
    profiles: &ProfileTable,
    plane: Plane,
    p: &Point3,
    hint: Option<Real>,
) -> Result<PointResult> {
    match Deviator::new(alignment, profiles, plane).classify(p, hint) {
        PointOutcome::Located(r) => Ok(r),
        _ => Err(Error::OutsideAlignment { point: [p.x, p.y, p.z], min: alignment.start(), max: alignment.end() }),
    }
}
