//! The tunnel road centreline (paper §2.3, Fig. 1): a piecewise two-point cubic
//! Hermite curve through surveyed piles `(station, x, y, z)`, parameterised by
//! station, with its section frames and the inverse map from a 3D point to its
//! `(station, u, v)`.
//!
//! # Conventions (DESIGN.md)
//! - The curve parameter is the station (chainage, metres): `position(s_i)` is
//!   pile `i`. Stations must be strictly increasing.
//! - Pile tangents `m_i = dC/ds` default to the derivative at `s_i` of the
//!   parabola through piles `i-1, i, i+1` (the centred finite difference on
//!   non-uniform knots), and to the one-sided three-point parabola at the ends;
//!   with two piles the curve is the straight segment. The curve is C¹ and
//!   passes through every pile.
//! - Section frame at `s`: origin `C(s)` (road-surface centreline), `t` the unit
//!   tangent, `u = normalize(ẑ × t)` (horizontal, pointing **left** of increasing
//!   station), `v = t × u` (up, tilted with the grade). With [`Plane::Vertical`]
//!   the section plane is vertical, its normal the horizontal part of `t`, and
//!   `v = ẑ`.
//! - Coordinates are stored relative to the first pile (a local origin), so
//!   georeferenced inputs keep full `f64` precision.
//!
//! # Locating points
//! [`Alignment::locate_from`] is the one point locator of the crate (the
//! per-point pass, sections, the C ABI and the PDAL stages all call it). Its
//! set-up is part of [`Alignment::new`]: a table of stations at most
//! [`TABLE_SPACING`] apart and a k-d tree (kiddo) of the curve points there.
//! A point starts at its hint (warm: the previous point's station) or, cold,
//! at the station the [`cold_start`] cubes give (one hash lookup; built once
//! there are enough cold locates to repay it), else at the station of the
//! nearest tabulated curve point; Newton's method then
//! usually converges in one to three steps, and whenever it does not converge
//! cleanly the root is bracketed on the table and found by safeguarded Newton.

use crate::math::{Point3, Real, Vector3};
use crate::{Error, Result};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

pub mod cold_start;
pub mod design;
use cold_start::ColdStart;

/// A surveyed pile: a station and the centreline point there (world metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pile {
    /// Station (chainage), metres.
    pub station: Real,
    /// Centreline point at road-surface level.
    pub point: Point3,
}

/// Which plane cuts a section at a station.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plane {
    /// The paper's plane: through `C(s)` with normal the tangent `t`.
    #[default]
    Normal,
    /// Road practice: the vertical plane whose normal is the horizontal part of `t`.
    Vertical,
}

impl std::str::FromStr for Plane {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "normal" => Ok(Plane::Normal),
            "vertical" => Ok(Plane::Vertical),
            other => Err(Error::invalid("plane", other, "expected `normal` or `vertical`")),
        }
    }
}

/// The section frame at a station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The station.
    pub station: Real,
    /// Origin `C(s)`, world coordinates.
    pub origin: Point3,
    /// Unit tangent (direction of increasing station).
    pub tangent: Vector3,
    /// Unit lateral axis `u`, horizontal, pointing left.
    pub lateral: Vector3,
    /// Unit up axis `v` of the section plane.
    pub up: Vector3,
    /// Unit normal of the section plane (`t` for [`Plane::Normal`], the
    /// normalised horizontal part of `t` for [`Plane::Vertical`]).
    pub normal: Vector3,
}

impl Frame {
    /// Section coordinates `(u, v)` of `p` and its signed distance along the
    /// plane normal.
    pub fn to_section(&self, p: &Point3) -> (Real, Real, Real) {
        let d = p - self.origin;
        (d.dot(&self.lateral), d.dot(&self.up), d.dot(&self.normal))
    }

    /// The world point with section coordinates `(u, v)` in this frame's plane.
    pub fn to_world(&self, u: Real, v: Real) -> Point3 {
        self.origin + self.lateral * u + self.up * v
    }
}

/// Where a point sits relative to the centreline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    /// The station whose section plane holds the point.
    pub station: Real,
    /// Lateral coordinate `u` (positive left), metres.
    pub lateral: Real,
    /// Vertical coordinate `v` in the section plane, metres.
    pub vertical: Real,
    /// Distance from `C(station)`, `√(u² + v²)`, metres.
    pub distance: Real,
}

/// Tolerances and caps of [`Alignment::locate_from`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocateOptions {
    /// Convergence tolerance on the station, metres (default 1e-9). The
    /// bracketed solve stops once a step or the bracket is this small; the
    /// unbracketed Newton steps stop after a step `δ` with `δ² ≤` this times
    /// 1 m, since Newton's next error is about `C δ²` with `C = |f''| / 2|f'|`
    /// well under 1 m⁻¹ on any road or rail curve.
    pub station_tolerance: Real,
    /// Iteration cap of the safeguarded Newton solve.
    pub max_iterations: usize,
}

impl Default for LocateOptions {
    fn default() -> Self {
        LocateOptions { station_tolerance: 1e-9, max_iterations: 60 }
    }
}

/// One cubic piece in power form in the station offset `σ = s − s0`:
/// `C(σ) = a + bσ + cσ² + dσ³` (local coordinates), so evaluation needs no
/// division (it runs several times per located scan point).
#[derive(Debug, Clone, Copy)]
struct Segment {
    s0: Real,
    h: Real,
    a: Vector3,
    b: Vector3,
    c: Vector3,
    d: Vector3,
}

impl Segment {
    /// Hermite basis → power form:
    /// `C = h00 P0 + h10 h m0 + h01 P1 + h11 h m1` with
    /// `h00 = 2τ³−3τ²+1, h10 = τ³−2τ²+τ, h01 = −2τ³+3τ², h11 = τ³−τ²`.
    fn hermite(s0: Real, s1: Real, p0: Vector3, p1: Vector3, m0: Vector3, m1: Vector3) -> Self {
        let h = s1 - s0;
        let (hm0, hm1) = (m0 * h, m1 * h);
        // Coefficients of τ = σ / h, then rescaled to σ.
        let c = (p1 - p0) * 3.0 - hm0 * 2.0 - hm1;
        let d = (p0 - p1) * 2.0 + hm0 + hm1;
        Segment { s0, h, a: p0, b: m0, c: c / (h * h), d: d / (h * h * h) }
    }

    /// Position, first and second derivatives with respect to the station.
    #[inline]
    fn eval(&self, s: Real) -> (Vector3, Vector3, Vector3) {
        let t = s - self.s0;
        let p = self.a + (self.b + (self.c + self.d * t) * t) * t;
        let d1 = self.b + (self.c * 2.0 + self.d * (3.0 * t)) * t;
        let d2 = self.c * 2.0 + self.d * (6.0 * t);
        (p, d1, d2)
    }
}

/// The centreline: a C¹ piecewise cubic Hermite curve through piles.
#[derive(Debug, Clone)]
pub struct Alignment {
    origin: Vector3,
    piles: Vec<Pile>,
    segments: Vec<Segment>,
    /// Sample stations for bracketing in [`Alignment::locate_from`].
    table: Vec<Real>,
    /// The local curve points at the table's stations, for the cold start.
    tree: Arc<ImmutableKdTree<Real, 3>>,
    /// The cold-start cubes, built after [`cold_start::BUILD_AFTER`] cold
    /// locates (`None` inside: too long a centreline for them), and the count
    /// of cold locates until then.
    cold: Arc<(OnceLock<Option<ColdStart>>, AtomicUsize)>,
}

/// Gauss–Legendre 8-point nodes and weights on [−1, 1] (Abramowitz & Stegun 25.4.30).
// The digits as published; the compiler rounds them to the nearest f64.
#[allow(clippy::excessive_precision)]
const GAUSS_8: [(Real, Real); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// Spacing of the locate table, metres (also at least 4 samples per segment),
/// unless the alignment is so long that [`MAX_TABLE`] samples must do.
pub const TABLE_SPACING: Real = 1.0;

/// Most samples in the locate table: a centreline of 10 000 km at 1 m. Longer
/// ones are tabulated more coarsely (the table only seeds the solver).
pub const MAX_TABLE: usize = 10_000_000;

/// Most tangent-projection jumps towards the foot before the table walk in
/// [`Alignment::locate_from`].
const MAX_JUMPS: usize = 8;

/// Unbracketed Newton steps from the starting station before
/// [`Alignment::locate_from`] brackets the root instead.
const NEWTON_STEPS: usize = 8;

/// Longest unbracketed Newton step accepted, metres.
const NEWTON_MAX_STEP: Real = 5.0;

/// Farthest a warm (or cube) start's answer may be from the start, metres;
/// beyond it the cold start is asked which foot is the nearest.
const WARM_REACH: Real = 2.0 * NEWTON_MAX_STEP;

impl Alignment {
    /// Builds the centreline through `piles` with the default tangents (module doc).
    ///
    /// # Errors
    /// Fewer than two piles, a non-finite coordinate, or stations that are not
    /// strictly increasing (the message names the pile by 1-based index).
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::alignment::{Alignment, Pile};
    /// use tunnelscan::math::Point3;
    /// let a = Alignment::new(vec![
    ///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
    ///     Pile { station: 10.0, point: Point3::new(10.0, 0.0, 1.0) },
    /// ]).unwrap();
    /// let p = a.position(5.0).unwrap();
    /// assert!((p.x - 5.0).abs() < 1e-12 && (p.z - 0.5).abs() < 1e-12);
    /// ```
    pub fn new(piles: Vec<Pile>) -> Result<Self> {
        Self::build(piles, None)
    }

    /// Builds the centreline through `piles` with the given tangents
    /// `m_i = dC/ds` at each pile (e.g. the exact tangents of a design layout,
    /// [`crate::alignment::design::Layout::to_alignment`]) instead of the default ones.
    ///
    /// # Errors
    /// As [`Alignment::new`], and a tangent count other than the pile count or
    /// a non-finite tangent (named by 1-based pile index).
    pub fn with_tangents(piles: Vec<Pile>, tangents: Vec<Vector3>) -> Result<Self> {
        if tangents.len() != piles.len() {
            return Err(Error::invalid("tangents", tangents.len(), format!("one per pile ({}) is needed", piles.len())));
        }
        if let Some(i) = tangents.iter().position(|t| !t.iter().all(|c| c.is_finite())) {
            let t = tangents[i];
            return Err(Error::invalid(format!("pile {} tangent", i + 1), format!("({}, {}, {})", t.x, t.y, t.z), "must be finite"));
        }
        Self::build(piles, Some(tangents))
    }

    fn build(piles: Vec<Pile>, tangents: Option<Vec<Vector3>>) -> Result<Self> {
        if piles.len() < 2 {
            return Err(Error::invalid("piles", piles.len(), "at least 2 piles are needed"));
        }
        for (i, p) in piles.iter().enumerate() {
            if !(p.station.is_finite() && p.point.iter().all(|c| c.is_finite())) {
                return Err(Error::invalid(
                    format!("pile {}", i + 1),
                    format!("({}, {}, {}, {})", p.station, p.point.x, p.point.y, p.point.z),
                    "all values must be finite",
                ));
            }
            if i > 0 && p.station <= piles[i - 1].station {
                return Err(Error::invalid(
                    format!("pile {} station", i + 1),
                    p.station,
                    format!(
                        "stations must be strictly increasing (previous pile is at {})",
                        piles[i - 1].station
                    ),
                ));
            }
        }
        let origin = piles[0].point.coords;
        let local: Vec<Vector3> = piles.iter().map(|p| p.point.coords - origin).collect();
        let s: Vec<Real> = piles.iter().map(|p| p.station).collect();
        let tangents = tangents.unwrap_or_else(|| default_tangents(&s, &local));
        let segments: Vec<Segment> = (0..piles.len() - 1)
            .map(|i| Segment::hermite(s[i], s[i + 1], local[i], local[i + 1], tangents[i], tangents[i + 1]))
            .collect();
        let spacing = TABLE_SPACING.max((s[s.len() - 1] - s[0]) / MAX_TABLE as Real);
        let per_segment = if 4 * segments.len() <= MAX_TABLE { 4 } else { 1 };
        let mut table = Vec::new();
        for seg in &segments {
            let n = ((seg.h / spacing).ceil() as usize).max(per_segment);
            table.extend((0..n).map(|k| seg.s0 + seg.h * k as Real / n as Real));
        }
        table.push(s[s.len() - 1]);
        let points: Vec<[Real; 3]> = table
            .iter()
            .map(|&t| {
                let i = piles.partition_point(|p| p.station <= t).saturating_sub(1).min(segments.len() - 1);
                let c = segments[i].eval(t).0;
                [c.x, c.y, c.z]
            })
            .collect();
        let tree = Arc::new(
            ImmutableKdTree::new_from_slice(&points)
                .map_err(|e| Error::Degenerate(format!("cannot index the centreline for point location: {e:?}")))?,
        );
        let alignment = Alignment { origin, piles, segments, table, tree, cold: Arc::default() };
        for (i, seg) in alignment.segments.iter().enumerate() {
            let degenerate = (0..=4).any(|k| seg.eval(seg.s0 + seg.h * k as Real / 4.0).1.norm() < 1e-9);
            if degenerate {
                return Err(Error::Degenerate(format!(
                    "the centreline has zero speed between piles {} and {} (coincident piles?)",
                    i + 1,
                    i + 2
                )));
            }
        }
        Ok(alignment)
    }

    /// The piles the curve passes through.
    pub fn piles(&self) -> &[Pile] {
        &self.piles
    }

    /// First station.
    pub fn start(&self) -> Real {
        self.piles[0].station
    }

    /// Last station.
    pub fn end(&self) -> Real {
        self.piles[self.piles.len() - 1].station
    }

    /// The local origin (the first pile), subtracted from all stored coordinates.
    pub fn origin(&self) -> Point3 {
        Point3::from(self.origin)
    }

    fn check_station(&self, s: Real) -> Result<()> {
        if s.is_finite() && s >= self.start() && s <= self.end() {
            Ok(())
        } else {
            Err(Error::StationOutOfRange { station: s, min: self.start(), max: self.end() })
        }
    }

    fn segment_index(&self, s: Real) -> usize {
        let i = self.piles.partition_point(|p| p.station <= s);
        i.saturating_sub(1).min(self.segments.len() - 1)
    }

    /// Local position and derivatives at `s` (no range check; extrapolates).
    #[inline]
    fn eval_local(&self, s: Real) -> (Vector3, Vector3, Vector3) {
        self.segments[self.segment_index(s)].eval(s)
    }

    /// `C(s)`, world coordinates.
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] outside `[start, end]`.
    pub fn position(&self, s: Real) -> Result<Point3> {
        self.check_station(s)?;
        Ok(Point3::from(self.eval_local(s).0 + self.origin))
    }

    /// `dC/ds` at `s` (not normalised; its norm is the speed, ≈ 1 when stations
    /// are arc length).
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] outside `[start, end]`.
    pub fn derivative(&self, s: Real) -> Result<Vector3> {
        self.check_station(s)?;
        Ok(self.eval_local(s).1)
    }

    /// Unit tangent at `s`.
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] outside `[start, end]`.
    pub fn tangent(&self, s: Real) -> Result<Vector3> {
        Ok(self.derivative(s)?.normalize())
    }

    /// The section frame at `s` for the given cutting plane (module doc).
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] outside `[start, end]`; [`Error::Degenerate`]
    /// where the tangent is vertical (no lateral direction).
    pub fn frame(&self, s: Real, plane: Plane) -> Result<Frame> {
        self.check_station(s)?;
        let (p, d1, _) = self.eval_local(s);
        frame_from(s, Point3::from(p + self.origin), d1, plane)
            .ok_or_else(|| Error::Degenerate(format!("the centreline is vertical at station {s}")))
    }

    /// 3D arc length between stations `a ≤ b` (8-point Gauss–Legendre per piece,
    /// each Hermite segment split at its ends).
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] if either station is outside the alignment.
    pub fn arc_length(&self, a: Real, b: Real) -> Result<Real> {
        self.integrate_speed(a, b, |d| d.norm())
    }

    /// Horizontal (plan) length between stations `a ≤ b`.
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] if either station is outside the alignment.
    pub fn horizontal_length(&self, a: Real, b: Real) -> Result<Real> {
        self.integrate_speed(a, b, |d| d.xy().norm())
    }

    fn integrate_speed(&self, a: Real, b: Real, speed: impl Fn(&Vector3) -> Real) -> Result<Real> {
        self.check_station(a)?;
        self.check_station(b)?;
        let (lo, hi, sign) = if a <= b { (a, b, 1.0) } else { (b, a, -1.0) };
        let mut total = 0.0;
        for seg in &self.segments {
            let (x0, x1) = (seg.s0.max(lo), (seg.s0 + seg.h).min(hi));
            if x1 <= x0 {
                continue;
            }
            // Split each piece in four so GL-8 is exact far beyond mm for any
            // practical pile spacing.
            let parts = 4;
            for k in 0..parts {
                let p0 = x0 + (x1 - x0) * k as Real / parts as Real;
                let p1 = x0 + (x1 - x0) * (k + 1) as Real / parts as Real;
                let (mid, half) = ((p0 + p1) / 2.0, (p1 - p0) / 2.0);
                total += GAUSS_8.iter().map(|&(x, w)| w * speed(&seg.eval(mid + half * x).1)).sum::<Real>() * half;
            }
        }
        Ok(sign * total)
    }

    /// Locates `p`: the station whose section plane holds it, and its `(u, v)`
    /// there. See [`Alignment::locate_from`] for a warm start.
    ///
    /// # Errors
    /// [`Error::OutsideAlignment`] if the point's foot is before the first or
    /// after the last station; [`Error::NoConvergence`] if the solver fails.
    pub fn locate(&self, p: &Point3, plane: Plane) -> Result<Location> {
        self.locate_from(p, plane, None, &LocateOptions::default())
    }

    /// Locates `p`, starting the search at station `hint` (e.g. the previous
    /// point's station in a scan, which makes the search one to three curve
    /// evaluations); without a hint, or when Newton cannot converge from it,
    /// at the cold start (module doc). Once the cold-start cubes are built
    /// (after many points without a usable hint), they start every point and
    /// the hint is only a fallback. A start is trusted when Newton converges
    /// within 10 m of it; a hint from an unrelated point can still give a
    /// perpendicular foot that is not the nearest where the centreline comes
    /// back within about 10 m of itself (a hairpin): locate such points
    /// without a hint.
    ///
    /// Solves `f(s) = (P − C(s)) · C'(s) = 0` (for [`Plane::Vertical`], the same
    /// with horizontal components only), `f` decreasing through the foot, by
    /// Newton's method `s ← s − f/f'` with `f' = −|C'|² + (P − C)·C''`: at most
    /// a few steps of at most 5 m each, stopping after a step `δ` with
    /// `δ² ≤ station_tolerance · 1 m` (see [`LocateOptions`]); the position and
    /// tangent at the converged station then come from a second-order Taylor
    /// step (error O(δ³), below 1e-13 m). When Newton does not converge cleanly
    /// (`f' ≥ 0`, a long step, leaving the alignment), a bracket
    /// `[s_k, s_{k+1}]` with `f(s_k) ≥ 0 > f(s_{k+1})` is found on the station
    /// table, walking from the start after a few tangent-projection jumps, and
    /// safeguarded Newton (bisection whenever a step leaves the bracket)
    /// converges to `station_tolerance`.
    ///
    /// # Errors
    /// As [`Alignment::locate`].
    pub fn locate_from(
        &self,
        p: &Point3,
        plane: Plane,
        hint: Option<Real>,
        opts: &LocateOptions,
    ) -> Result<Location> {
        let outside = || Error::OutsideAlignment { point: [p.x, p.y, p.z], min: self.start(), max: self.end() };
        let q = p.coords - self.origin;
        if !crate::math::all_finite(q.as_slice()) {
            return Err(outside());
        }
        // Once the cold-start cubes exist (many points came without a usable
        // hint: no particular order), they start every point: as close as a
        // warm hint, and never far as a hint from an unrelated point is.
        let cubes = self.cold.0.get().and_then(Option::as_ref).and_then(|c| c.station(&q));
        let warm = hint.filter(|h| h.is_finite()).map(|h| h.clamp(self.start(), self.end()));
        if let Some(s) = cubes.or(warm) {
            // A foot far from the start is a foot, but maybe not the nearest
            // one (another branch of a hairpin): only a cold start decides.
            if let Some(loc) = self.newton(&q, plane, s, opts).filter(|l| (l.station - s).abs() <= WARM_REACH) {
                return Ok(loc);
            }
        }
        // A start Newton cannot use is replaced by the cold start before
        // bracketing, so an unordered point costs a cold locate, not a walk
        // along the table.
        let s0 = if cubes.is_some() { self.tabulated_nearest(&q) } else { self.nearest_station(&q) };
        if let Some(loc) = self.newton(&q, plane, s0, opts) {
            return Ok(loc);
        }
        self.bracketed(&q, plane, s0, opts)?.ok_or_else(outside)
    }

    /// The cold start for the local point `q` (module doc): the cubes'
    /// station, else that of the tabulated curve point nearest `q`.
    fn nearest_station(&self, q: &Vector3) -> Real {
        let (cubes, count) = &*self.cold;
        if cubes.get().is_none() && count.fetch_add(1, Ordering::Relaxed) < cold_start::BUILD_AFTER {
            return self.tabulated_nearest(q);
        }
        let cold = cubes.get_or_init(|| {
            let foot = |m: &Vector3, s: Real| {
                let loc = self.newton(m, Plane::Normal, s, &LocateOptions::default())?;
                let d1 = self.eval_local(loc.station).1;
                Some((loc.station, d1 / d1.norm_squared()))
            };
            ColdStart::build(self.start(), self.end(), |s| self.eval_local(s).0, |p| self.tabulated_nearest(p), foot)
        });
        cold.as_ref().and_then(|c| c.station(q)).unwrap_or_else(|| self.tabulated_nearest(q))
    }

    /// The station of the tabulated curve point nearest the local point `q`.
    fn tabulated_nearest(&self, q: &Vector3) -> Real {
        let nearest = self.tree.query(&[q.x, q.y, q.z]).nearest_one::<SquaredEuclidean<Real>>().execute();
        self.table.get(nearest.item as usize).copied().unwrap_or(self.start())
    }

    /// `f(s)` and `f'(s)` of [`Alignment::locate_from`] at the local point `q`,
    /// from `C`, `C'`, `C''` at `s`.
    #[inline]
    fn foot_equation(q: &Vector3, plane: Plane, (c, d1, d2): (Vector3, Vector3, Vector3)) -> (Real, Real) {
        let r = q - c;
        match plane {
            Plane::Normal => (r.dot(&d1), -d1.norm_squared() + r.dot(&d2)),
            Plane::Vertical => (r.xy().dot(&d1.xy()), -d1.xy().norm_squared() + r.xy().dot(&d2.xy())),
        }
    }

    /// The segment holding `s`, walking from segment `k` (a neighbour of the
    /// answer during Newton steps).
    #[inline]
    fn segment_near(&self, s: Real, mut k: usize) -> usize {
        let last = self.segments.len() - 1;
        k = k.min(last);
        while k > 0 && s < self.segments[k].s0 {
            k -= 1;
        }
        while k < last && s >= self.segments[k + 1].s0 {
            k += 1;
        }
        k
    }

    /// Unbracketed Newton from `s0` (doc of [`Alignment::locate_from`]);
    /// `None` means "bracket instead", not that the point is outside.
    #[inline]
    fn newton(&self, q: &Vector3, plane: Plane, s0: Real, opts: &LocateOptions) -> Option<Location> {
        let mut s = s0;
        let mut k = self.segment_index(s);
        for _ in 0..NEWTON_STEPS {
            let (c, d1, d2) = self.segments[k].eval(s);
            let (f, slope) = Self::foot_equation(q, plane, (c, d1, d2));
            if !(slope < 0.0) {
                return None;
            }
            let step = f / slope;
            if !(step.abs() <= NEWTON_MAX_STEP) {
                return None;
            }
            s -= step;
            if !(s >= self.start() && s <= self.end()) {
                return None;
            }
            if step * step <= opts.station_tolerance {
                let c = c - d1 * step + d2 * (0.5 * step * step);
                let d1 = d1 - d2 * step;
                return location(s, q, c, d1, plane);
            }
            k = self.segment_near(s, k);
        }
        None
    }

    /// The bracketing solve of [`Alignment::locate_from`] from `s0`: `Ok(None)`
    /// when the foot is outside the alignment.
    fn bracketed(&self, q: &Vector3, plane: Plane, mut s0: Real, opts: &LocateOptions) -> Result<Option<Location>> {
        let f = |s: Real| -> (Real, Vector3, Vector3, Vector3) {
            let (c, d1, d2) = self.eval_local(s);
            (Self::foot_equation(q, plane, (c, d1, d2)).0, c, d1, d2)
        };
        let n = self.table.len();
        // Up to `MAX_JUMPS` tangent projections `s ← s + f(s)/|C'(s)|²` (exact
        // on a straight line, a few steps on any tunnel curve) bring the start
        // next to the foot, so a far or stale start costs a few evaluations
        // instead of a long walk along the table.
        for _ in 0..MAX_JUMPS {
            let (value, _, d1, _) = f(s0);
            let speed2 = match plane {
                Plane::Normal => d1.norm_squared(),
                Plane::Vertical => d1.xy().norm_squared(),
            };
            let next = (s0 + value / speed2).clamp(self.start(), self.end());
            if !next.is_finite() {
                break;
            }
            let step = (next - s0).abs();
            s0 = next;
            if step < TABLE_SPACING {
                break;
            }
        }
        let start = self.table.partition_point(|&t| t <= s0).saturating_sub(1).min(n - 2);
        // Walk the table to a bracket k with f(t_k) >= 0 > f(t_{k+1}).
        let mut k = start;
        while f(self.table[k]).0 < 0.0 {
            if k == 0 {
                return Ok(None);
            }
            k -= 1;
        }
        let mut fk1 = f(self.table[k + 1]).0;
        while fk1 >= 0.0 {
            if k + 2 >= n {
                if fk1 == 0.0 {
                    break;
                }
                return Ok(None);
            }
            k += 1;
            fk1 = f(self.table[k + 1]).0;
        }
        let (mut lo, mut hi) = (self.table[k], self.table[k + 1]);
        let mut s = if fk1 == 0.0 {
            hi
        } else if s0 > lo && s0 < hi {
            s0
        } else {
            0.5 * (lo + hi)
        };
        for _ in 0..opts.max_iterations {
            let (value, c, d1, d2) = f(s);
            if value >= 0.0 {
                lo = s;
            } else {
                hi = s;
            }
            let slope = Self::foot_equation(q, plane, (c, d1, d2)).1;
            let newton = s - value / slope;
            // A converged Newton step is taken even when rounding puts it a
            // hair outside the (now one-sided) bracket; otherwise a step that
            // leaves the bracket is replaced by bisection.
            let converged = slope < 0.0 && (newton - s).abs() <= opts.station_tolerance;
            let next = if converged {
                newton.clamp(lo, hi)
            } else if slope < 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let step = (next - s).abs();
            s = next;
            if converged || step <= opts.station_tolerance || hi - lo <= opts.station_tolerance {
                let (_, c, d1, _) = f(s);
                return location(s, q, c, d1, plane)
                    .map(Some)
                    .ok_or_else(|| Error::Degenerate(format!("the centreline is vertical at station {s}")));
            }
        }
        Err(Error::NoConvergence { what: "locate (station of a point)".into(), iterations: opts.max_iterations })
    }
}

/// The location of the local point `q` in the frame at station `s` with local
/// curve point `c` and derivative `d1` (DESIGN.md: `u = normalize(ẑ × t)`,
/// `v = t × u`, or `ẑ` for the vertical plane); `None` for a vertical tangent.
#[inline]
fn location(s: Real, q: &Vector3, c: Vector3, d1: Vector3, plane: Plane) -> Option<Location> {
    let t = d1.try_normalize(1e-300)?;
    let lateral = Vector3::z().cross(&t).try_normalize(1e-12)?;
    let up = match plane {
        Plane::Normal => t.cross(&lateral),
        Plane::Vertical => Vector3::z(),
    };
    let r = q - c;
    let (u, v) = (r.dot(&lateral), r.dot(&up));
    Some(Location { station: s, lateral: u, vertical: v, distance: (u * u + v * v).sqrt() })
}

/// The frame at `s` from position and derivative; `None` for a vertical tangent.
fn frame_from(s: Real, origin: Point3, d1: Vector3, plane: Plane) -> Option<Frame> {
    let tangent = d1.try_normalize(1e-300)?;
    let lateral = Vector3::z().cross(&tangent).try_normalize(1e-12)?;
    let (up, normal) = match plane {
        Plane::Normal => (tangent.cross(&lateral), tangent),
        Plane::Vertical => (Vector3::z(), lateral.cross(&Vector3::z())),
    };
    Some(Frame { station: s, origin, tangent, lateral, up, normal })
}

/// Default pile tangents: derivative of the interpolating parabola through three
/// consecutive piles, at the middle pile inside and at the end pile at the ends:
/// `m_i = (h_{i−1} δ_i + h_i δ_{i−1}) / (h_{i−1} + h_i)`,
/// `m_0 = ((2h_0 + h_1) δ_0 − h_0 δ_1) / (h_0 + h_1)` (and mirrored at the end),
/// with `δ_i = (P_{i+1} − P_i) / h_i`.
fn default_tangents(s: &[Real], p: &[Vector3]) -> Vec<Vector3> {
    let n = s.len();
    let h: Vec<Real> = (0..n - 1).map(|i| s[i + 1] - s[i]).collect();
    let delta: Vec<Vector3> = (0..n - 1).map(|i| (p[i + 1] - p[i]) / h[i]).collect();
    if n == 2 {
        return vec![delta[0], delta[0]];
    }
    let mut m = Vec::with_capacity(n);
    m.push((delta[0] * (2.0 * h[0] + h[1]) - delta[1] * h[0]) / (h[0] + h[1]));
    for i in 1..n - 1 {
        m.push((delta[i] * h[i - 1] + delta[i - 1] * h[i]) / (h[i - 1] + h[i]));
    }
    let (a, b) = (h[n - 3], h[n - 2]);
    m.push((delta[n - 2] * (2.0 * b + a) - delta[n - 3] * b) / (a + b));
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piles(points: &[(Real, Real, Real, Real)]) -> Vec<Pile> {
        points.iter().map(|&(s, x, y, z)| Pile { station: s, point: Point3::new(x, y, z) }).collect()
    }

    /// Piles on a circle of radius `r` (centre at the origin's left), graded.
    fn arc(r: Real, spacing: Real, length: Real, grade: Real) -> Alignment {
        let n = (length / spacing).round() as usize;
        let p: Vec<Pile> = (0..=n)
            .map(|i| {
                let s = i as Real * spacing;
                let th = s / r;
                Pile { station: s, point: Point3::new(r * th.sin(), r * (1.0 - th.cos()), grade * s) }
            })
            .collect();
        Alignment::new(p).unwrap()
    }

    #[test]
    fn passes_through_every_pile_and_is_c1() {
        let a = arc(300.0, 20.0, 200.0, 0.02);
        for (i, pile) in a.piles().iter().enumerate() {
            assert!((a.position(pile.station).unwrap() - pile.point).norm() < 1e-9);
            if i > 0 && i + 1 < a.piles().len() {
                let left = a.segments[i - 1].eval(pile.station).1;
                let right = a.segments[i].eval(pile.station).1;
                assert!((left - right).norm() < 1e-12, "C1 broken at pile {i}");
            }
        }
    }

    #[test]
    fn collinear_piles_give_a_straight_line() {
        let a = Alignment::new(piles(&[(0., 0., 0., 0.), (7., 7., 7., 0.7), (30., 30., 30., 3.), (31., 31., 31., 3.1)]))
            .unwrap();
        for k in 0..=310 {
            let s = k as Real * 0.1;
            let p = a.position(s).unwrap();
            let t = p.x;
            assert!((p.y - t).abs() < 1e-9 && (p.z - 0.1 * t).abs() < 1e-9, "off the line at {s}");
        }
    }

    #[test]
    fn circle_of_radius_500_is_reproduced_within_a_millimetre() {
        // Piles every 20 m on R = 500 m. Geometric (radial) error everywhere,
        // and position at the same station between interior piles, under 1 mm;
        // the one-sided end tangents shift the end segments slightly along the
        // circle (reported, not hidden).
        let r = 500.0;
        let a = arc(r, 20.0, 400.0, 0.0);
        let (mut max_radial, mut max_interior, mut max_end) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..=4000 {
            let s = k as Real * 0.1;
            let p = a.position(s).unwrap();
            max_radial = max_radial.max(((p.x).hypot(p.y - r) - r).abs());
            let th = s / r;
            let exact = Point3::new(r * th.sin(), r * (1.0 - th.cos()), 0.0);
            let e = (p - exact).norm();
            if (20.0..=380.0).contains(&s) {
                max_interior = max_interior.max(e);
            } else {
                max_end = max_end.max(e);
            }
        }
        assert!(max_radial < 1e-3, "radial error {max_radial}");
        assert!(max_interior < 1e-3, "interior position error {max_interior}");
        assert!(max_end < 2.5e-3, "end-segment position error {max_end}");
    }

    #[test]
    fn arc_length_of_a_graded_circle_matches_closed_form() {
        let (r, g) = (300.0, 0.03);
        let a = arc(r, 10.0, 300.0, g);
        let l = a.arc_length(0.0, 300.0).unwrap();
        let exact = 300.0 * (1.0 + g * g).sqrt();
        assert!((l - exact).abs() < 1e-3, "{l} vs {exact}");
        let hl = a.horizontal_length(0.0, 300.0).unwrap();
        assert!((hl - 300.0).abs() < 1e-3, "{hl}");
        assert!((a.arc_length(300.0, 0.0).unwrap() + l).abs() < 1e-12);
    }

    #[test]
    fn frame_is_right_handed_with_lateral_left_and_horizontal() {
        let a = arc(200.0, 10.0, 100.0, 0.05);
        for s in [0.0, 13.7, 55.0, 100.0] {
            let f = a.frame(s, Plane::Normal).unwrap();
            assert!(f.lateral.z.abs() < 1e-12);
            assert!((f.tangent.cross(&f.lateral) - f.up).norm() < 1e-12);
            assert!(f.up.z > 0.0);
            // Left of the direction of travel: z · (t × u) > 0.
            assert!(f.tangent.cross(&f.lateral).z > 0.0);
            let fv = a.frame(s, Plane::Vertical).unwrap();
            assert_eq!(fv.up, Vector3::z());
            assert!(fv.normal.z.abs() < 1e-15);
        }
    }

    #[test]
    fn locate_inverts_frame_on_a_curved_graded_alignment() {
        let a = arc(250.0, 20.0, 300.0, 0.04);
        for plane in [Plane::Normal, Plane::Vertical] {
            for &(s, u, v) in &[(3.0, 4.0, 5.5), (150.2, -3.9, 0.1), (299.0, 0.0, 7.0), (77.7, 6.0, -0.5)] {
                let f = a.frame(s, plane).unwrap();
                let p = f.to_world(u, v);
                let loc = a.locate(&p, plane).unwrap();
                assert!((loc.station - s).abs() < 1e-6, "{plane:?} station {} vs {s}", loc.station);
                assert!((loc.lateral - u).abs() < 1e-6 && (loc.vertical - v).abs() < 1e-6);
                let warm = a.locate_from(&p, plane, Some(s + 40.0), &LocateOptions::default()).unwrap();
                assert!((warm.station - s).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn locate_reports_points_beyond_the_ends() {
        let a = arc(250.0, 20.0, 100.0, 0.0);
        let before = Point3::new(-5.0, 0.0, 1.0);
        assert!(matches!(a.locate(&before, Plane::Normal), Err(Error::OutsideAlignment { .. })));
        let nan = Point3::new(Real::NAN, 0.0, 0.0);
        assert!(a.locate(&nan, Plane::Normal).is_err());
    }

    #[test]
    fn georeferenced_coordinates_keep_precision() {
        let (x0, y0) = (512_345.678, 3_456_789.012);
        let a = Alignment::new(piles(&[(1000., x0, y0, 300.), (1100., x0 + 100., y0, 301.), (1200., x0 + 200., y0 + 5., 302.)]))
            .unwrap();
        let f = a.frame(1150.0, Plane::Normal).unwrap();
        let p = f.to_world(3.25, 4.5);
        let loc = a.locate(&p, Plane::Normal).unwrap();
        assert!((loc.station - 1150.0).abs() < 1e-7 && (loc.lateral - 3.25).abs() < 1e-7);
    }

    #[test]
    fn invalid_piles_are_rejected_with_their_index() {
        let e = Alignment::new(piles(&[(0., 0., 0., 0.)])).unwrap_err().to_string();
        assert!(e.contains("at least 2"), "{e}");
        let e = Alignment::new(piles(&[(0., 0., 0., 0.), (10., 1., 0., 0.), (10., 2., 0., 0.)])).unwrap_err().to_string();
        assert!(e.contains("pile 3") && e.contains("strictly increasing"), "{e}");
        let e = Alignment::new(piles(&[(0., 0., 0., 0.), (10., Real::NAN, 0., 0.)])).unwrap_err().to_string();
        assert!(e.contains("pile 2") && e.contains("finite"), "{e}");
        let a = arc(250.0, 20.0, 100.0, 0.0);
        let e = a.position(100.5).unwrap_err().to_string();
        assert!(e.contains("0 .. 100"), "{e}");
    }
    #[test]
    fn warm_newton_agrees_with_the_bracketing_solver() {
        // Uneven pile spacing on a graded R = 120 m curve: the unbracketed
        // Newton answer equals the bracketed solve's to 1e-9 and is the one
        // taken for almost every warm-started point.
        let r = 120.0;
        let p = (0..=12)
            .map(|i| {
                let s = i as Real * 10.0 + (i % 3) as Real;
                Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.04 * s) }
            })
            .collect();
        let a = Alignment::new(p).unwrap();
        let opts = LocateOptions::default();
        for plane in [Plane::Normal, Plane::Vertical] {
            let mut hint = 1.0;
            let mut used = 0;
            for i in 0..5000 {
                let s = 1.0 + i as Real * 0.023;
                let th = i as Real * 0.37;
                let p = a.frame(s, plane).unwrap().to_world(5.0 * th.cos(), 1.5 + 5.0 * th.sin().abs());
                let q = p.coords - a.origin;
                let exact = a.bracketed(&q, plane, s, &opts).unwrap().unwrap();
                if let Some(l) = a.newton(&q, plane, hint, &opts) {
                    used += 1;
                    assert!((l.station - exact.station).abs() < 1e-9, "{plane:?} station {} vs {}", l.station, exact.station);
                    assert!((l.lateral - exact.lateral).abs() < 1e-9 && (l.vertical - exact.vertical).abs() < 1e-9);
                }
                hint = exact.station;
            }
            assert!(used > 4900, "{plane:?}: the warm path answered only {used} of 5000");
        }
    }

    #[test]
    fn cold_start_is_the_nearest_tabulated_station() {
        let a = arc(300.0, 20.0, 400.0, 0.01);
        for s in [0.0, 17.3, 200.0, 399.5] {
            let p = a.frame(s, Plane::Normal).unwrap().to_world(3.0, 4.0);
            let guess = a.nearest_station(&(p.coords - a.origin));
            assert!((guess - s).abs() <= 1.0, "guess {guess} for {s}");
            let loc = a.locate(&p, Plane::Normal).unwrap();
            assert!((loc.station - s).abs() < 1e-6);
        }
    }

    #[test]
    fn points_in_no_order_start_from_the_cubes_and_find_the_bracketed_foot() {
        // A graded R = 150 m curve and a hairpin (out along y = 0, a half
        // circle of radius 9 m, back along y = 18): points 2–8 m from the
        // curve in a scrambled order, each with the previous point's station
        // as hint, as the scan pass gives them once the cubes are built. (Before,
        // a hint from a point on the other branch may find a farther foot: a
        // hint is trusted within WARM_REACH of its answer.)
        let r = 150.0;
        let curve: Vec<Pile> = (0..=30)
            .map(|i| {
                let s = i as Real * 10.0;
                Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.02 * s) }
            })
            .collect();
        let rh = 9.0;
        let turn = std::f64::consts::PI * rh;
        let hairpin: Vec<Pile> = (0..=60)
            .map(|i| {
                let s = i as Real * 5.0 * (200.0 + turn + 200.0) / 300.0;
                let p = if s <= 200.0 {
                    Point3::new(s, 0.0, 0.0)
                } else if s <= 200.0 + turn {
                    let th = (s - 200.0) / rh;
                    Point3::new(200.0 + rh * th.sin(), rh * (1.0 - th.cos()), 0.0)
                } else {
                    Point3::new(200.0 - (s - 200.0 - turn), 2.0 * rh, 0.0)
                };
                Pile { station: s, point: p }
            })
            .collect();
        let opts = LocateOptions::default();
        for piles in [curve, hairpin] {
            let a = Alignment::new(piles).unwrap();
            let (s0, s1) = (a.start() + 1.0, a.end() - 1.0);
            let n = 3 * cold_start::BUILD_AFTER;
            let points: Vec<Point3> = (0..n)
                .map(|i| {
                    let k = (i * 7919) % n;
                    let s = s0 + (s1 - s0) * k as Real / n as Real;
                    let th = k as Real * 0.61;
                    let d = 2.0 + 6.0 * ((k % 13) as Real / 12.0);
                    // Stay on the outer side of the hairpin's branches (y < 0
                    // out, y > 18 back), where the nearest foot is unique.
                    a.frame(s, Plane::Normal).unwrap().to_world(-d * th.cos().abs(), d * th.sin())
                })
                .collect();
            let mut hint = None;
            let mut exact = Vec::with_capacity(n);
            // Cold locates until the cubes are built; then hints too.
            for p in &points[..cold_start::BUILD_AFTER + 1] {
                a.locate(p, Plane::Normal).unwrap();
            }
            assert!(a.cold.0.get().is_some_and(Option::is_some), "the cubes were built");
            for p in &points {
                let l = a.locate_from(p, Plane::Normal, hint, &opts).unwrap();
                hint = Some(l.station);
                let q = p.coords - a.origin;
                let b = a.bracketed(&q, Plane::Normal, l.station, &opts).unwrap().unwrap();
                assert!((l.station - b.station).abs() < 1e-9, "{p}: {} vs {}", l.station, b.station);
                exact.push(l);
            }
            // The same points on a fresh alignment (no cubes) give the same feet.
            let fresh = Alignment::new(a.piles.clone()).unwrap();
            for (p, e) in points.iter().zip(&exact).take(5000) {
                let l = fresh.locate(p, Plane::Normal).unwrap();
                assert!((l.station - e.station).abs() < 1e-9 && (l.lateral - e.lateral).abs() < 1e-9, "{p}: fresh {l:?}, cubes {e:?}");
            }
        }
    }

    #[test]
    fn a_huge_station_span_allocates_a_bounded_table() {
        let a = Alignment::new(piles(&[(0., 0., 0., 0.), (1e12, 1e12, 0., 0.)])).unwrap();
        assert!(a.table.len() <= MAX_TABLE + 1, "{}", a.table.len());
        let loc = a.locate(&Point3::new(5e11, 3.0, 1.0), Plane::Normal).unwrap();
        assert!((loc.station - 5e11).abs() < 1e-3 && (loc.lateral - 3.0).abs() < 1e-3);
    }
}
