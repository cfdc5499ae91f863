//! The robust per-ring fit in a ring's `(u, v)` plane (module doc of
//! [`super`]): an ellipse where the points allow it, else a circle, else
//! nothing, always with the reason.
//!
//! # Method
//! 1. **Hypotheses (RANSAC**, Fischler & Bolles, *Random sample consensus*,
//!    CACM 24(6), 1981): minimal samples of 5 points (3 for a circle) drawn
//!    by a seeded SplitMix64 generator ([`FitOptions::seed`]: the same input
//!    gives the same fit), each fitted exactly, kept if it is an ellipse
//!    whose axes are within [`FitOptions::max_radius_change`] of the design
//!    radius, and scored by the number of points within
//!    [`FitOptions::inlier_distance`] of it (on an evenly strided subsample of
//!    at most [`FitOptions::score_points`] points; ties go to the smaller sum
//!    of squared residuals). A hypothesis's scoring stops as soon as it can
//!    no longer reach the best count (which leaves the winner unchanged), and
//!    the sampling stops once the best hypothesis's inlier fraction `w` makes
//!    a better one unlikely: after `ln(1 − p) / ln(1 − wᵏ)` samples of `k`
//!    points, `p` = [`RANSAC_CONFIDENCE`] (the standard adaptive stop of
//!    Hartley & Zisserman, *Multiple View Geometry*, 2nd ed., §4.7.1), at
//!    least [`MIN_RANSAC_SAMPLES`], at most [`FitOptions::iterations`].
//! 2. **Algebraic fit** of the best hypothesis's inliers: for an ellipse the
//!    numerically stable direct least-squares fit of Halíř & Flusser
//!    (*Numerically stable direct least squares fitting of ellipses*, WSCG
//!    1998), itself Fitzgibbon, Pilu & Fisher's constrained fit (*Direct
//!    least square fitting of ellipses*, IEEE PAMI 21(5), 1999) split into
//!    its quadratic and linear parts; the generalised eigenproblem
//!    `M a = λ C a` is solved as the symmetric one `L⁻¹ C L⁻ᵀ y = λ⁻¹ y`
//!    (`M = LLᵀ`, Cholesky), whose one positive eigenvalue is the ellipse.
//!    Coordinates are centred and scaled first (Hartley's normalisation).
//!    For a circle Kåsa's linear fit (*A circle fitting procedure and its
//!    error analysis*, IEEE Trans. Instrum. Meas. 25(1), 1976).
//! 3. **Geometric refinement** by Levenberg–Marquardt (Marquardt, SIAM J.
//!    Appl. Math. 11(2), 1963) on the radial residuals
//!    `rᵢ = |pᵢ − c| − ρ(θᵢ)`, the distance from the centre minus the
//!    ellipse's radius in that direction, with the ellipse written as
//!    `(p − c)ᵀ Q (p − c) = 1` (`Q` symmetric positive definite, so
//!    `ρ(θ) = (dᵀ Q d)^(−½)` for the unit direction `d`): five smooth
//!    parameters, regular also for a circle, where an axes-and-angle form
//!    loses its angle. For a lining (ovality of a few ‰) the radial residual
//!    equals the orthogonal distance to within a factor `1 − O(ovality²)`.
//!    The inliers are chosen again from the refined fit and it is refined
//!    once more. The circle's residual `|pᵢ − c| − r` is its exact
//!    orthogonal distance.
//! 4. **Subsamples, then every point once**: steps 1–3 (and the choice
//!    between ellipse and circle) run on a subsample of at most
//!    [`FitOptions::refine_points`] points, one drawn at random from each of
//!    as many equal runs of the points; the chosen shape is then refined once
//!    more by step 3 on its inliers (within the last round's distance) among
//!    a second such subsample of at most [`POLISH_POINTS`] points (or
//!    `refine_points`, if more), and its inliers, their RMS and their
//!    coverage are taken in one pass over all the points. The cost per ring
//!    is bounded plus one pass over its points; a ring of no more points
//!    than the subsample is fitted on all of them. The subsample's fit
//!    differs from the least-squares fit of all inliers by its sampling
//!    noise, `σ √(2/N)` in the centre for noise `σ` and `N` points (0.05 mm
//!    for 2 mm noise and 4000 points, a twentieth of the millimetre the
//!    reports resolve).
//!
//! # Fallbacks
//! An ellipse needs at least [`FitOptions::min_ellipse_points`] points (20)
//! covering at least [`FitOptions::min_ellipse_coverage_deg`] (180°: with
//! less of the ring, the five parameters are poorly determined at the mm
//! level); otherwise, or when the ellipse fit fails, or when its inliers
//! fall short of either (clutter may widen the points' coverage), a circle
//! is fitted and the reason given. A circle needs 3 points not on one line; otherwise the
//! fit is empty and says why.

use super::DesignCircle;
use crate::math::{Point2, Real, Vector2};
use crate::simulate::rng::Rng;
use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector3};
use serde::Serialize;

/// Options of the ring fit (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Fewest points for an ellipse (default 20).
    pub min_ellipse_points: usize,
    /// Least coverage for an ellipse, degrees (default 180).
    pub min_ellipse_coverage_deg: Real,
    /// Largest |residual| of an inlier, metres (default 0.015).
    pub inlier_distance: Real,
    /// RANSAC samples (default 256).
    pub iterations: usize,
    /// Most points a RANSAC hypothesis is scored on (default 500).
    pub score_points: usize,
    /// Most points the robust rounds run on before the final refinement
    /// over all points (module doc, step 4; default 1000).
    pub refine_points: usize,
    /// Largest relative difference of a fitted axis from the design
    /// diameter for a plausible fit, and largest centre offset as a
    /// fraction of the design radius (default 0.1).
    pub max_radius_change: Real,
    /// Seed of the sampling.
    pub seed: u64,
    /// Levenberg–Marquardt iteration cap (default 100).
    pub max_refine_iterations: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            min_ellipse_points: 20,
            min_ellipse_coverage_deg: 180.0,
            inlier_distance: 0.015,
            iterations: 256,
            score_points: 500,
            refine_points: 1000,
            max_radius_change: 0.1,
            seed: 21,
            max_refine_iterations: 100,
        }
    }
}

impl FitOptions {
    /// Checks the options a caller sets.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming the option when the inlier
    /// distance is not > 0, fewer than 6 points are asked of an ellipse, or
    /// the least coverage is not a number.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error;
        if !(self.inlier_distance.is_finite() && self.inlier_distance > 0.0) {
            return Err(Error::invalid("inlier distance", self.inlier_distance, "must be > 0 metres"));
        }
        if self.min_ellipse_points < 6 {
            return Err(Error::invalid("ellipse min points", self.min_ellipse_points, "must be at least 6"));
        }
        if !self.min_ellipse_coverage_deg.is_finite() {
            return Err(Error::invalid("ellipse min coverage", self.min_ellipse_coverage_deg, "must be a number of degrees"));
        }
        Ok(())
    }
}

/// What was fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FitKind {
    /// An ellipse.
    Ellipse,
    /// A circle (the fallback, or a survey's choice).
    Circle,
}

impl FitKind {
    /// The name printed (`ellipse`, `circle`).
    pub fn name(self) -> &'static str {
        match self {
            FitKind::Ellipse => "ellipse",
            FitKind::Circle => "circle",
        }
    }
}

/// An ellipse in section coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre `(u, v)`, metres.
    pub centre: Point2,
    /// Semi-major axis, metres.
    pub semi_major: Real,
    /// Semi-minor axis, metres (≤ `semi_major`).
    pub semi_minor: Real,
    /// Angle of the major axis from `+u` towards `+v`, radians in
    /// `(−π/2, π/2]`.
    pub angle: Real,
}

impl Ellipse {
    /// The circle of radius `r` about `centre`.
    pub fn circle(centre: Point2, r: Real) -> Ellipse {
        Ellipse { centre, semi_major: r, semi_minor: r, angle: 0.0 }
    }

    /// The ellipse `(p − c)ᵀ Q (p − c) = 1`, `None` unless `Q` is positive
    /// definite and finite.
    pub fn from_quadratic(centre: Point2, q: &Matrix2<Real>) -> Option<Ellipse> {
        let e = q.symmetric_eigen();
        let (i, j) = if e.eigenvalues[0] <= e.eigenvalues[1] { (0, 1) } else { (1, 0) };
        let (lo, hi) = (e.eigenvalues[i], e.eigenvalues[j]);
        if !(lo > 0.0 && hi.is_finite() && centre.x.is_finite() && centre.y.is_finite()) {
            return None;
        }
        let d = e.eigenvectors.column(i);
        // The major axis is along the smaller eigenvalue; its angle folded into (−π/2, π/2].
        let mut angle = d[1].atan2(d[0]);
        if angle > std::f64::consts::FRAC_PI_2 {
            angle -= std::f64::consts::PI;
        } else if angle <= -std::f64::consts::FRAC_PI_2 {
            angle += std::f64::consts::PI;
        }
        Some(Ellipse { centre, semi_major: 1.0 / lo.sqrt(), semi_minor: 1.0 / hi.sqrt(), angle })
    }

    /// The quadratic form `Q` of `(p − c)ᵀ Q (p − c) = 1`.
    pub fn quadratic(&self) -> Matrix2<Real> {
        let (s, c) = self.angle.sin_cos();
        let r = Matrix2::new(c, -s, s, c);
        let d = Matrix2::new(self.semi_major.powi(-2), 0.0, 0.0, self.semi_minor.powi(-2));
        r * d * r.transpose()
    }

    /// The distance from the centre to the ellipse along the direction at
    /// `theta` radians from `+u` towards `+v` (closed form
    /// `ab / √((b cos α)² + (a sin α)²)`, `α = θ − angle`).
    pub fn radius_along(&self, theta: Real) -> Real {
        let (s, c) = (theta - self.angle).sin_cos();
        let (a, b) = (self.semi_major, self.semi_minor);
        a * b / ((b * c).powi(2) + (a * s).powi(2)).sqrt()
    }

    /// The radial residual of `p` (module doc, step 3), metres.
    pub fn radial_residual(&self, p: &Point2) -> Real {
        self.residuals().of(p)
    }

    /// The radial residual prepared for many points ([`Residuals`]).
    pub fn residuals(&self) -> Residuals {
        Residuals { centre: self.centre, q: self.quadratic() }
    }
}

/// An ellipse's radial residual without trigonometry: with `v = p − c`,
/// `n = |v|` and `g = vᵀQv`, the ellipse's radius along `v` is `n / √g`
/// (`Q` is [`Ellipse::quadratic`]), so the residual is `n (1 − g^(−½))`,
/// the same closed form [`Ellipse::radius_along`] gives along `v`'s angle.
#[derive(Debug, Clone, Copy)]
pub struct Residuals {
    centre: Point2,
    q: Matrix2<Real>,
}

impl Residuals {
    /// The radial residual of `p`, metres (at the centre itself, minus the
    /// semi-minor axis: the nearest the ellipse comes).
    pub fn of(&self, p: &Point2) -> Real {
        let v = p - self.centre;
        let g = v.dot(&(self.q * v));
        let n = v.norm();
        if g > 0.0 { n * (1.0 - 1.0 / g.sqrt()) } else { -self.q.symmetric_eigenvalues().max().recip().sqrt() }
    }
}

/// What a ring's fit reports, in the ring's section coordinates (DESIGN.md
/// "Shield tunnels"); metres unless stated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RingMeasures {
    /// Fitted centre minus design centre along `u` (positive left).
    pub offset_u: Real,
    /// Fitted centre minus design centre along `v` (positive up).
    pub offset_v: Real,
    /// Chord of the fit through its centre along `u`.
    pub diameter_h: Real,
    /// Chord of the fit through its centre along `v`.
    pub diameter_v: Real,
    /// Full major axis.
    pub major: Real,
    /// Full minor axis.
    pub minor: Real,
    /// Major axis from the horizontal, degrees in `(−90, 90]`, positive when
    /// its `+u` end is higher; `None` for a circle.
    pub major_axis_deg: Option<Real>,
    /// `(major − minor) / D` (dimensionless); `None` for a circle.
    pub ovality: Option<Real>,
    /// RMS radial residual of the points fitted.
    pub rms: Real,
}

/// The outcome of a ring's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct RingFit {
    /// What was fitted; `None` when nothing could be.
    pub kind: Option<FitKind>,
    /// Why the fit is not an ellipse (or is empty).
    pub reason: Option<String>,
    /// The fitted shape (a circle as an ellipse of equal axes).
    pub shape: Option<Ellipse>,
    /// The measures reported from it.
    pub measures: Option<RingMeasures>,
    /// Points given to the fit.
    pub selected: usize,
    /// Points fitted (the inliers).
    pub points: usize,
    /// Angular extent around the design centre of the points fitted (with
    /// no fit: of the points given), degrees ([`super::coverage_deg`]).
    pub coverage_deg: Real,
}

impl RingFit {
    /// A fit with no result and its reason.
    pub fn empty(selected: usize, coverage_deg: Real, reason: impl Into<String>) -> RingFit {
        RingFit { kind: None, reason: Some(reason.into()), shape: None, measures: None, selected, points: 0, coverage_deg }
    }
}

/// Fits the ring through `points` (section coordinates of its selected
/// points) against `design` (module doc).
///
/// # Examples
/// ```
/// use tunnelscan::math::Point2;
/// use tunnelscan::rings::{fit_ring, DesignCircle, FitKind, FitOptions};
/// let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, None).unwrap();
/// let pts: Vec<Point2> = (0..100)
///     .map(|k| { let t = k as f64 * 0.0628; Point2::new(0.01 + 2.76 * t.cos(), 2.74 * t.sin()) })
///     .collect();
/// let f = fit_ring(&pts, &design, &FitOptions::default());
/// assert_eq!(f.kind, Some(FitKind::Ellipse));
/// let m = f.measures.unwrap();
/// assert!((m.offset_u - 0.01).abs() < 1e-9 && (m.diameter_h - 5.52).abs() < 1e-9 && (m.diameter_v - 5.48).abs() < 1e-9);
/// ```
pub fn fit_ring(points: &[Point2], design: &DesignCircle, opts: &FitOptions) -> RingFit {
    let finite = |p: &Point2| p.x.is_finite() && p.y.is_finite();
    let pts: std::borrow::Cow<[Point2]> =
        if points.iter().all(finite) { points.into() } else { points.iter().copied().filter(finite).collect::<Vec<_>>().into() };
    let coverage = |pts: &[Point2]| coverage_of(pts, design);
    let n = pts.len();
    let sub = subsample(&pts, opts.refine_points, opts.seed);
    let sub = sub.as_deref().unwrap_or(&pts);
    let too_little = |n: usize, cover: Real, what: &str| {
        if n < opts.min_ellipse_points {
            Some(format!("{n} {what}, fewer than {} for an ellipse", opts.min_ellipse_points))
        } else if cover < opts.min_ellipse_coverage_deg {
            Some(format!("{what} cover {cover:.1}°, less than {}° for an ellipse", opts.min_ellipse_coverage_deg))
        } else {
            None
        }
    };
    let circle = robust_circle(sub, design, opts);
    let reason = match too_little(n, coverage(sub), "points") {
        None => match robust_ellipse(sub, circle.as_ref().ok(), design, opts) {
            // Clutter may widen the points' coverage: the inliers' must
            // suffice too, and an ellipse keeps at least the circle's
            // points within the inlier distance (counted on the subsample).
            Ok(fitted) => match (fitted.kept, circle.as_ref().map_or(0, |c| c.kept)) {
                (kept, circle_kept) if kept < circle_kept => {
                    format!("the ellipse keeps {kept} of {} points within {} m, fewer than the circle's {circle_kept}", sub.len(), opts.inlier_distance)
                }
                _ => match polish(fitted, &pts, sub.len() == n, design, opts, &ELLIPSE) {
                    Ok(fitted) => match too_little(fitted.points, fitted.coverage, "inliers") {
                        None => return finish(FitKind::Ellipse, None, fitted, design, n),
                        Some(r) => r,
                    },
                    Err(why) => format!("ellipse fit failed ({why})"),
                },
            },
            Err(why) => format!("ellipse fit failed ({why})"),
        },
        Some(r) => r,
    };
    match circle.and_then(|c| polish(c, &pts, sub.len() == n, design, opts, &CIRCLE)) {
        Ok(fitted) => finish(FitKind::Circle, Some(reason), fitted, design, n),
        Err(why) => RingFit::empty(n, coverage(&pts), why),
    }
}

/// The coverage of `pts` around the design centre ([`super::coverage_deg`]).
fn coverage_of(pts: &[Point2], design: &DesignCircle) -> Real {
    let mut angles: Vec<Real> = pts.iter().map(|p| design.angle_deg(p)).collect();
    super::coverage_deg(&mut angles)
}

/// The most points of a ring the final refinement runs on (module doc,
/// step 4).
pub const POLISH_POINTS: usize = 4000;

/// At most `m` of `pts` (module doc, step 4): one at random from each of `m`
/// equal runs; `None` when there are no more than `m`.
fn subsample(pts: &[Point2], m: usize, seed: u64) -> Option<Vec<Point2>> {
    let (n, m) = (pts.len(), m.max(1));
    if n <= m {
        return None;
    }
    let mut rng = Rng::stream(seed, 7, n as u64);
    Some(
        (0..m)
            .map(|k| {
                let (lo, hi) = (k * n / m, (k + 1) * n / m);
                pts[lo + (rng.next_u64() % (hi - lo) as u64) as usize]
            })
            .collect(),
    )
}

/// The reported fit (module doc, step 4): the shape, its inliers among all
/// points, their RMS radial residual and their coverage.
#[derive(Debug, Clone, Copy)]
struct Final {
    shape: Ellipse,
    points: usize,
    rms: Real,
    coverage: Real,
}

/// The final refinement of a fit on the subsample of all points `pts`
/// (module doc, step 4); `fitted` itself when the subsample was all of them.
fn polish(fitted: Fitted, pts: &[Point2], whole: bool, design: &DesignCircle, opts: &FitOptions, st: &Stage) -> Result<Final, String> {
    if whole {
        let coverage = coverage_of(&fitted.inliers, design);
        return Ok(Final { shape: fitted.shape, points: fitted.inliers.len(), rms: fitted.rms, coverage });
    }
    let sub = subsample(pts, POLISH_POINTS.max(opts.refine_points), opts.seed);
    let inl = inliers_of(&fitted.shape, sub.as_deref().unwrap_or(pts), fitted.threshold);
    st.enough(inl.len(), || non_collinear(&inl), opts)?;
    let e = (st.geometric)(&fitted.shape, &inl, opts.max_refine_iterations).ok_or("the geometric refinement did not converge")?;
    if !plausible(&e, design, opts) {
        return Err(format!("the refined {} is implausible", st.what));
    }
    let s = InlierPass::over(&e, pts, fitted.threshold, design, st.spread);
    st.enough(s.points, || s.non_collinear(), opts)?;
    let rms = (s.sum_sq / s.points.max(1) as Real).sqrt();
    let coverage = s.coverage.deg().unwrap_or_else(|| coverage_of(&inliers_of(&e, pts, fitted.threshold), design));
    Ok(Final { shape: e, points: s.points, rms, coverage })
}

/// One pass over a ring's points gathering what is reported of a shape's
/// inliers (within `threshold` of it) without keeping them: their count,
/// their sum of squared radial residuals (summed in the points' order, as
/// [`rms`]), their angles' [`super::Coverage`] and, with `spread`, their
/// moments about the shape's centre (for [`non_collinear`]).
struct InlierPass {
    points: usize,
    sum_sq: Real,
    coverage: super::Coverage,
    sum: Vector2,
    sum_outer: Matrix2<Real>,
}

impl InlierPass {
    fn over(e: &Ellipse, pts: &[Point2], threshold: Real, design: &DesignCircle, spread: bool) -> InlierPass {
        let res = e.residuals();
        let mut s = InlierPass { points: 0, sum_sq: 0.0, coverage: super::Coverage::new(), sum: Vector2::zeros(), sum_outer: Matrix2::zeros() };
        for p in pts {
            let r = res.of(p);
            if r.abs() <= threshold {
                s.points += 1;
                s.sum_sq += r.powi(2);
                s.coverage.add(design.angle_deg(p));
                if spread {
                    let d = p - e.centre;
                    s.sum += d;
                    s.sum_outer += d * d.transpose();
                }
            }
        }
        s
    }

    /// [`non_collinear`] of the inliers, from their moments (gathered with
    /// `spread`).
    fn non_collinear(&self) -> bool {
        let n = self.points as Real;
        self.points >= 3 && spread_is_planar(&(self.sum_outer - self.sum * self.sum.transpose() / n))
    }
}

/// The fit of `kind` from its final refinement.
fn finish(kind: FitKind, reason: Option<String>, fitted: Final, design: &DesignCircle, selected: usize) -> RingFit {
    let ellipse = kind == FitKind::Ellipse;
    let (e, rms, inliers) = (fitted.shape, fitted.rms, fitted.points);
    let measures = RingMeasures {
        offset_u: e.centre.x - design.centre.x,
        offset_v: e.centre.y - design.centre.y,
        diameter_h: 2.0 * e.radius_along(0.0),
        diameter_v: 2.0 * e.radius_along(std::f64::consts::FRAC_PI_2),
        major: 2.0 * e.semi_major,
        minor: 2.0 * e.semi_minor,
        major_axis_deg: ellipse.then(|| e.angle.to_degrees()),
        ovality: ellipse.then(|| 2.0 * (e.semi_major - e.semi_minor) / design.diameter()),
        rms,
    };
    RingFit { kind: Some(kind), reason, shape: Some(e), measures: Some(measures), selected, points: inliers, coverage_deg: fitted.coverage }
}

/// Centre and scale of Hartley's normalisation: the mean and the RMS
/// distance from it (1 when the points coincide).
fn normalisation(pts: &[Point2]) -> (Vector2, Real) {
    let n = pts.len().max(1) as Real;
    let m = pts.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n;
    let s = (pts.iter().map(|p| (p.coords - m).norm_squared()).sum::<Real>() / n).sqrt();
    (m, if s > 0.0 { s } else { 1.0 })
}

/// Halíř–Flusser direct ellipse fit (module doc, step 2) of `pts`, which
/// should be normalised; `None` when no ellipse results.
fn direct_ellipse(pts: &[Point2]) -> Option<Ellipse> {
    let (mut s1, mut s2, mut s3) = (Matrix3::<Real>::zeros(), Matrix3::<Real>::zeros(), Matrix3::<Real>::zeros());
    for p in pts {
        let q = Vector3::new(p.x * p.x, p.x * p.y, p.y * p.y);
        let l = Vector3::new(p.x, p.y, 1.0);
        s1 += q * q.transpose();
        s2 += q * l.transpose();
        s3 += l * l.transpose();
    }
    let t = -s3.try_inverse()? * s2.transpose();
    let m = s1 + s2 * t;
    let m = 0.5 * (m + m.transpose());
    // A tiny ridge keeps the Cholesky factor of an exact (singular) fit, as
    // for a minimal sample of 5 points.
    let ridge = 1e-12 * (m.trace().abs() + Real::MIN_POSITIVE);
    let l = (m + Matrix3::identity() * ridge).cholesky()?.l();
    let l_inv = l.try_inverse()?;
    let c = Matrix3::new(0.0, 0.0, 2.0, 0.0, -1.0, 0.0, 2.0, 0.0, 0.0);
    let k = l_inv * c * l_inv.transpose();
    let eig = (0.5 * (k + k.transpose())).symmetric_eigen();
    let (i, mu) = eig.eigenvalues.iter().copied().enumerate().max_by(|a, b| a.1.total_cmp(&b.1))?;
    if mu.is_nan() || mu <= 0.0 {
        return None;
    }
    let a1 = l_inv.transpose() * eig.eigenvectors.column(i);
    let a2 = t * a1;
    conic_to_ellipse([a1[0], a1[1], a1[2], a2[0], a2[1], a2[2]])
}

/// The ellipse of the conic `A x² + B xy + C y² + D x + E y + F = 0`.
fn conic_to_ellipse([a, b, c, d, e, f]: [Real; 6]) -> Option<Ellipse> {
    let q0 = Matrix2::new(a, 0.5 * b, 0.5 * b, c);
    let centre = (2.0 * q0).try_inverse()? * -Vector2::new(d, e);
    let at_centre = a * centre.x * centre.x + b * centre.x * centre.y + c * centre.y * centre.y + d * centre.x + e * centre.y + f;
    if at_centre == 0.0 || !at_centre.is_finite() {
        return None;
    }
    Ellipse::from_quadratic(Point2::from(centre), &(q0 / -at_centre))
}

/// Maps an ellipse fitted in normalised coordinates back.
fn denormalise(e: Ellipse, m: &Vector2, s: Real) -> Ellipse {
    Ellipse { centre: Point2::from(m + e.centre.coords * s), semi_major: e.semi_major * s, semi_minor: e.semi_minor * s, ..e }
}

/// Kåsa's circle fit: the least-squares `x² + y² + D x + E y + F = 0` of
/// (normalised) `pts`; `None` when they are (nearly) on one line.
fn kasa_circle(pts: &[Point2]) -> Option<(Point2, Real)> {
    let (mut ata, mut atb) = (Matrix3::<Real>::zeros(), Vector3::<Real>::zeros());
    for p in pts {
        let row = Vector3::new(p.x, p.y, 1.0);
        ata += row * row.transpose();
        atb -= row * (p.x * p.x + p.y * p.y);
    }
    let x = ata.cholesky()?.solve(&atb);
    let c = Point2::new(-0.5 * x[0], -0.5 * x[1]);
    let r2 = c.coords.norm_squared() - x[2];
    (r2 > 0.0 && r2.is_finite()).then(|| (c, r2.sqrt()))
}

/// Whether `e`'s axes are within the plausible band around the design.
fn plausible(e: &Ellipse, design: &DesignCircle, opts: &FitOptions) -> bool {
    let (lo, hi) = (design.radius * (1.0 - opts.max_radius_change), design.radius * (1.0 + opts.max_radius_change));
    e.semi_minor >= lo && e.semi_major <= hi && (e.centre - design.centre).norm() <= design.radius * opts.max_radius_change
}

/// Whether `pts` has 3 points not on one line (relative to its spread).
fn non_collinear(pts: &[Point2]) -> bool {
    if pts.len() < 3 {
        return false;
    }
    let (m, _) = normalisation(pts);
    let cov = pts.iter().fold(Matrix2::<Real>::zeros(), |a, p| {
        let d = p.coords - m;
        a + d * d.transpose()
    });
    spread_is_planar(&cov)
}

/// Whether a scatter matrix `Σ (p − m)(p − m)ᵀ` spreads in two directions:
/// its smaller eigenvalue above `1e-12` of the larger.
fn spread_is_planar(cov: &Matrix2<Real>) -> bool {
    let e = cov.symmetric_eigen().eigenvalues;
    let (lo, hi) = (e.min(), e.max());
    hi > 0.0 && lo > 1e-12 * hi
}

/// The confidence `p` of RANSAC's adaptive stop (module doc, step 1).
pub const RANSAC_CONFIDENCE: Real = 0.999;

/// The fewest RANSAC samples before the adaptive stop (module doc, step 1).
pub const MIN_RANSAC_SAMPLES: usize = 16;

/// Inlier count and sum of squared residuals of `e` over `pts`; `None` as
/// soon as the count can no longer reach `reach` (it would lose).
fn score(e: &Ellipse, pts: &[Point2], threshold: Real, reach: usize) -> Option<(usize, Real)> {
    let res = e.residuals();
    let mut n = 0;
    let mut sq = 0.0;
    for (k, p) in pts.iter().enumerate() {
        let r = res.of(p);
        if r.abs() <= threshold {
            n += 1;
            sq += r * r;
        } else if n + (pts.len() - k - 1) < reach {
            return None;
        }
    }
    Some((n, sq))
}

/// The RANSAC stage (module doc, step 1): the best hypothesis from samples
/// of `k` points fitted by `fit` (normalised coordinates).
fn ransac(pts: &[Point2], k: usize, kind: u64, design: &DesignCircle, opts: &FitOptions, fit: impl Fn(&[Point2]) -> Option<Ellipse>) -> Option<Ellipse> {
    let (m, s) = normalisation(pts);
    let norm: Vec<Point2> = pts.iter().map(|p| Point2::from((p.coords - m) / s)).collect();
    let stride = pts.len().div_ceil(opts.score_points.max(1)).max(1);
    let scored: Vec<Point2> = pts.iter().step_by(stride).copied().collect();
    let mut rng = Rng::stream(opts.seed, kind, pts.len() as u64);
    let mut best: Option<(Ellipse, usize, Real)> = None;
    let mut needed = opts.iterations;
    let mut sample: Vec<Point2> = Vec::with_capacity(k);
    let mut picked: Vec<usize> = Vec::with_capacity(k);
    for iteration in 0..opts.iterations {
        if iteration >= needed.max(MIN_RANSAC_SAMPLES) {
            break;
        }
        picked.clear();
        while picked.len() < k {
            let i = (rng.next_u64() % pts.len() as u64) as usize;
            if !picked.contains(&i) {
                picked.push(i);
            }
        }
        sample.clear();
        sample.extend(picked.iter().filter_map(|&i| norm.get(i)));
        let Some(e) = fit(&sample).map(|e| denormalise(e, &m, s)) else { continue };
        if !plausible(&e, design, opts) {
            continue;
        }
        let reach = best.as_ref().map_or(0, |b| b.1);
        let Some((n, sq)) = score(&e, &scored, opts.inlier_distance, reach) else { continue };
        if best.as_ref().map_or(true, |&(_, bn, bsq)| n > bn || (n == bn && sq < bsq)) {
            best = Some((e, n, sq));
            // The adaptive stop: samples needed for one all-inlier sample with probability p.
            let w = (n as Real / scored.len().max(1) as Real).powi(k as i32);
            needed = if w >= 1.0 {
                0
            } else if w > 0.0 {
                ((1.0 - RANSAC_CONFIDENCE).ln() / (1.0 - w).ln()).ceil().min(opts.iterations as Real) as usize
            } else {
                opts.iterations
            };
        }
    }
    best.map(|(e, _, _)| e)
}

/// The points of `pts` within `threshold` of `e`.
fn inliers_of(e: &Ellipse, pts: &[Point2], threshold: Real) -> Vec<Point2> {
    let res = e.residuals();
    pts.iter().copied().filter(|p| res.of(p).abs() <= threshold).collect()
}

fn rms(e: &Ellipse, pts: &[Point2]) -> Real {
    let res = e.residuals();
    (pts.iter().map(|p| res.of(p).powi(2)).sum::<Real>() / pts.len().max(1) as Real).sqrt()
}

/// A robust fit: the shape, its inliers and their RMS radial residual, the
/// distance that chose them, and how many points it keeps within the
/// inlier distance.
#[derive(Debug, Clone)]
struct Fitted {
    shape: Ellipse,
    inliers: Vec<Point2>,
    rms: Real,
    threshold: Real,
    kept: usize,
}

/// The robust ellipse (module doc): the ellipse, its inliers and RMS;
/// `circle` is the robust circle, one of its starts.
fn robust_ellipse(pts: &[Point2], circle: Option<&Fitted>, design: &DesignCircle, opts: &FitOptions) -> Result<Fitted, String> {
    // Two starts: the best RANSAC ellipse, and the robust circle with inliers
    // first taken twice as wide (an ovalised ring leaves its best circle by
    // ±(a − b)/2). The one with more inliers (then the smaller RMS) wins; the
    // second is not tried when the first keeps at least the circle's points
    // within the inlier distance.
    let from_ransac = ransac(pts, 5, 5, design, opts, direct_ellipse)
        .ok_or_else(|| "no plausible ellipse among the samples".to_string())
        .and_then(|e| refine_robust(e, pts, 1.0, design, opts, &ELLIPSE));
    if let (Ok(a), Some(c)) = (&from_ransac, circle) {
        if a.kept >= c.kept {
            return from_ransac;
        }
    }
    let from_circle = circle.ok_or_else(|| "no circle to start from".to_string()).and_then(|c| refine_robust(c.shape, pts, 2.0, design, opts, &ELLIPSE));
    match (from_ransac, from_circle) {
        (Ok(a), Ok(b)) => Ok(if (b.inliers.len(), -b.rms) > (a.inliers.len(), -a.rms) { b } else { a }),
        (Ok(f), Err(_)) | (Err(_), Ok(f)) => Ok(f),
        (Err(e), Err(_)) => Err(e),
    }
}

/// The circle as an ellipse from Kåsa's fit (normalised coordinates).
fn kasa_ellipse(s: &[Point2]) -> Option<Ellipse> {
    kasa_circle(s).map(|(c, r)| Ellipse::circle(c, r))
}

/// The ellipse's fits (module doc, steps 2 and 3).
const ELLIPSE: Stage = Stage { algebraic: direct_ellipse, geometric: refine_ellipse, spread: false, what: "ellipse" };

/// The circle's fits (module doc, steps 2 and 3).
const CIRCLE: Stage = Stage { algebraic: kasa_ellipse, geometric: refine_circle, spread: true, what: "circle" };

/// The robust circle (module doc): the circle (as an ellipse), its inliers
/// and RMS; the reason when there is none.
fn robust_circle(pts: &[Point2], design: &DesignCircle, opts: &FitOptions) -> Result<Fitted, String> {
    if !non_collinear(pts) {
        return Err(format!("{} points, too few for a circle (at least 3 not on one line)", pts.len()));
    }
    let e = ransac(pts, 3, 3, design, opts, kasa_ellipse).ok_or("no plausible circle among the samples")?;
    refine_robust(e, pts, 1.0, design, opts, &CIRCLE)
}

/// One shape's fits for [`refine_robust`].
struct Stage {
    /// The algebraic fit (normalised coordinates).
    algebraic: fn(&[Point2]) -> Option<Ellipse>,
    /// The geometric refinement.
    geometric: fn(&Ellipse, &[Point2], usize) -> Option<Ellipse>,
    /// Whether its inliers must not be on one line (a circle's), rather
    /// than at least [`FitOptions::min_ellipse_points`] (an ellipse's).
    spread: bool,
    /// The shape's name, for messages.
    what: &'static str,
}

impl Stage {
    /// Whether `n` inliers suffice (`non_collinear`: whether 3 of them are
    /// not on one line, asked of a circle's only), else why not.
    fn enough(&self, n: usize, non_collinear: impl FnOnce() -> bool, opts: &FitOptions) -> Result<(), String> {
        if self.spread {
            non_collinear().then_some(()).ok_or_else(|| format!("{n} inliers, too few for a circle (at least 3 not on one line)"))
        } else {
            (n >= opts.min_ellipse_points).then_some(()).ok_or_else(|| format!("{n} inliers, fewer than {}", opts.min_ellipse_points))
        }
    }
}

/// The least inlier distance of the robust refinement's rounds at the noise's
/// own scale, metres: below it a few points (a survey's 8) would lose good
/// ones to an unsteady scale estimate.
pub const MIN_SCALE_THRESHOLD: Real = 0.003;

/// The most rounds of [`refine_robust`] at the noise's own threshold.
const SCALE_ROUNDS: usize = 5;

/// Refines `e` on the inliers of `pts`: first within `widen` ×
/// [`FitOptions::inlier_distance`], then within it (each round the
/// algebraic fit of the inliers starts the geometric one), then within
/// three times the residuals' robust scale (1.4826 × their median absolute
/// value, at most the inlier distance, at least [`MIN_SCALE_THRESHOLD`]) until the inliers
/// no longer change: a hypothesis within the wide distance may still lean
/// on clutter near the lining, the noise's own scale leaves it out.
fn refine_robust(mut e: Ellipse, pts: &[Point2], widen: Real, design: &DesignCircle, opts: &FitOptions, st: &Stage) -> Result<Fitted, String> {
    let d = opts.inlier_distance;
    let mut threshold = widen * d;
    let mut last = usize::MAX;
    let mut kept = 0;
    for round in 0..2 + SCALE_ROUNDS {
        let inl = inliers_of(&e, pts, threshold);
        st.enough(inl.len(), || non_collinear(&inl), opts)?;
        if round >= 2 && inl.len() == last {
            break;
        }
        last = inl.len();
        let start = if round < 2 {
            let (m, s) = normalisation(&inl);
            let norm: Vec<Point2> = inl.iter().map(|p| Point2::from((p.coords - m) / s)).collect();
            (st.algebraic)(&norm).map(|a| denormalise(a, &m, s)).filter(|a| plausible(a, design, opts)).unwrap_or(e)
        } else {
            e
        };
        e = (st.geometric)(&start, &inl, opts.max_refine_iterations).ok_or("the geometric refinement did not converge")?;
        if !plausible(&e, design, opts) {
            return Err(format!("the refined {} is implausible", st.what));
        }
        let res = e.residuals();
        let mut abs: Vec<Real> = pts.iter().map(|p| res.of(p).abs()).filter(|r| *r <= d).collect();
        kept = abs.len();
        let scale = crate::profile::median(&mut abs).unwrap_or(d) * 1.4826;
        threshold = if round == 0 { d } else { (3.0 * scale).clamp(MIN_SCALE_THRESHOLD.min(d), d) };
    }
    let inliers = inliers_of(&e, pts, threshold);
    st.enough(inliers.len(), || non_collinear(&inliers), opts)?;
    let rms = rms(&e, &inliers);
    Ok(Fitted { shape: e, inliers, rms, threshold, kept })
}

/// The relative decrease of the cost below which [`levenberg_marquardt`]
/// has converged: the Gauss–Newton step's predicted decrease of `Σr²` at most
/// this fraction of it (a change of the fit far below a micrometre).
const LM_CONVERGED: Real = 1e-12;

/// Levenberg–Marquardt over `N` parameters: `model(x, p)` gives the
/// residual of point `p` and its gradient. `None` without convergence
/// (relative step below 1e-12, a predicted decrease below [`LM_CONVERGED`]
/// of the cost, or no decrease possible) within `max_iter`.
fn levenberg_marquardt<const N: usize>(
    x0: SVector<Real, N>,
    pts: &[Point2],
    max_iter: usize,
    model: impl Fn(&SVector<Real, N>, &Point2) -> (Real, SVector<Real, N>),
) -> Option<SVector<Real, N>> {
    // One pass gives the cost and the normal equations at `x`: those of an
    // accepted step are the next iteration's. `JᵀJ` is summed on and above
    // its diagonal and mirrored (`gᵢgⱼ = gⱼgᵢ`: the same sums).
    let eval = |x: &SVector<Real, N>| {
        let mut jtj = SMatrix::<Real, N, N>::zeros();
        let mut jtr = SVector::<Real, N>::zeros();
        let mut c = 0.0;
        for p in pts {
            let (r, g) = model(x, p);
            for j in 0..N {
                for i in 0..=j {
                    jtj[(i, j)] += g[i] * g[j];
                }
            }
            jtr += g * r;
            c += r * r;
        }
        for j in 0..N {
            for i in 0..j {
                jtj[(j, i)] = jtj[(i, j)];
            }
        }
        (c, jtj, jtr)
    };
    let mut x = x0;
    let (mut c, mut jtj, mut jtr) = eval(&x);
    let mut mu = 1e-3;
    for _ in 0..max_iter {
        // The undamped Gauss–Newton step δ would lower Σr² by −δᵀJᵀr: below
        // [`LM_CONVERGED`] of the cost, no step gains anything.
        if let Some(gn) = jtj.cholesky() {
            if -gn.solve(&-jtr).dot(&jtr) <= LM_CONVERGED * c {
                return x.iter().all(|v| v.is_finite()).then_some(x);
            }
        }
        let mut stepped = false;
        for _ in 0..30 {
            let mut a = jtj;
            for i in 0..N {
                a[(i, i)] += mu * jtj[(i, i)].max(1e-30);
            }
            let Some(chol) = a.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let dx = chol.solve(&-jtr);
            let xn = x + dx;
            let (cn, jn, rn) = eval(&xn);
            if cn.is_finite() && cn <= c {
                let small = dx.norm() <= 1e-12 * (x.norm() + 1e-12) || c - cn <= 1e-15 * c.max(Real::MIN_POSITIVE);
                x = xn;
                (c, jtj, jtr) = (cn, jn, rn);
                mu = (mu / 3.0).max(1e-15);
                stepped = true;
                if small {
                    return Some(x);
                }
                break;
            }
            mu *= 4.0;
        }
        if !stepped {
            // No step decreases the cost: at the minimum to rounding.
            return x.iter().all(|v| v.is_finite()).then_some(x);
        }
    }
    None
}

/// Refines `e` on `pts` (module doc, step 3), in coordinates about their mean.
fn refine_ellipse(e: &Ellipse, pts: &[Point2], max_iter: usize) -> Option<Ellipse> {
    let (m, _) = normalisation(pts);
    let local: Vec<Point2> = pts.iter().map(|p| Point2::from(p.coords - m)).collect();
    let q = e.quadratic();
    let c = e.centre.coords - m;
    let x0 = SVector::<Real, 5>::from([c.x, c.y, q[(0, 0)], q[(0, 1)], q[(1, 1)]]);
    // r = n (1 − g^(−½)) with v = p − c, n = |v|, g = vᵀQv (derivation in the module doc).
    let x = levenberg_marquardt(x0, &local, max_iter, |x, p| {
        let v = Vector2::new(p.x - x[0], p.y - x[1]);
        let qv = Vector2::new(x[2] * v.x + x[3] * v.y, x[3] * v.x + x[4] * v.y);
        let g = v.dot(&qv).max(1e-300);
        let n = v.norm().max(1e-300);
        let gi = 1.0 / g.sqrt();
        let k = n * gi * gi * gi;
        let dc = -(v / n) * (1.0 - gi) - qv * k;
        (n * (1.0 - gi), SVector::<Real, 5>::from([dc.x, dc.y, 0.5 * k * v.x * v.x, k * v.x * v.y, 0.5 * k * v.y * v.y]))
    })?;
    Ellipse::from_quadratic(Point2::new(x[0] + m.x, x[1] + m.y), &Matrix2::new(x[2], x[3], x[3], x[4]))
}

/// Refines the circle `e` on `pts`: residual `|p − c| − r`.
fn refine_circle(e: &Ellipse, pts: &[Point2], max_iter: usize) -> Option<Ellipse> {
    let (m, _) = normalisation(pts);
    let local: Vec<Point2> = pts.iter().map(|p| Point2::from(p.coords - m)).collect();
    let c = e.centre.coords - m;
    let x0 = SVector::<Real, 3>::from([c.x, c.y, e.semi_major]);
    let x = levenberg_marquardt(x0, &local, max_iter, |x, p| {
        let v = Vector2::new(p.x - x[0], p.y - x[1]);
        let n = v.norm().max(1e-300);
        (n - x[2], SVector::<Real, 3>::from([-v.x / n, -v.y / n, -1.0]))
    })?;
    (x[2] > 0.0).then(|| Ellipse::circle(Point2::new(x[0] + m.x, x[1] + m.y), x[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipse_points(e: &Ellipse, n: usize) -> Vec<Point2> {
        let (s, c) = e.angle.sin_cos();
        (0..n)
            .map(|k| {
                let t = k as Real / n as Real * std::f64::consts::TAU;
                let (x, y) = (e.semi_major * t.cos(), e.semi_minor * t.sin());
                Point2::new(e.centre.x + c * x - s * y, e.centre.y + s * x + c * y)
            })
            .collect()
    }

    #[test]
    fn direct_fit_recovers_an_exact_ellipse() {
        let truth = Ellipse { centre: Point2::new(0.3, -0.2), semi_major: 2.0, semi_minor: 1.5, angle: 0.4 };
        let pts = ellipse_points(&truth, 40);
        let (m, s) = normalisation(&pts);
        let norm: Vec<Point2> = pts.iter().map(|p| Point2::from((p.coords - m) / s)).collect();
        let e = denormalise(direct_ellipse(&norm).unwrap(), &m, s);
        assert!((e.centre - truth.centre).norm() < 1e-9, "{e:?}");
        assert!((e.semi_major - 2.0).abs() < 1e-9 && (e.semi_minor - 1.5).abs() < 1e-9 && (e.angle - 0.4).abs() < 1e-9, "{e:?}");
        let r = refine_ellipse(&Ellipse { centre: Point2::new(0.31, -0.19), ..truth }, &pts, 100).unwrap();
        assert!((r.centre - truth.centre).norm() < 1e-9 && (r.semi_major - 2.0).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn residuals_are_the_radius_along_the_points_angle() {
        let e = Ellipse { centre: Point2::new(0.3, -0.2), semi_major: 2.8, semi_minor: 2.7, angle: 0.4 };
        let res = e.residuals();
        for k in 0..360 {
            let t = (k as Real).to_radians();
            let p = Point2::new(0.3 + (1.0 + k as Real / 90.0) * t.cos(), -0.2 + (1.0 + k as Real / 90.0) * t.sin());
            let v = p - e.centre;
            let by_angle = v.norm() - e.radius_along(v.y.atan2(v.x));
            assert!((res.of(&p) - by_angle).abs() < 1e-12, "{k}: {} vs {by_angle}", res.of(&p));
        }
        assert!((res.of(&e.centre) + 2.7).abs() < 1e-12);
    }

    #[test]
    fn radius_along_is_the_chord_half() {
        let e = Ellipse { centre: Point2::origin(), semi_major: 3.0, semi_minor: 2.0, angle: 0.0 };
        assert!((e.radius_along(0.0) - 3.0).abs() < 1e-12 && (e.radius_along(std::f64::consts::FRAC_PI_2) - 2.0).abs() < 1e-12);
        let q = e.quadratic();
        let back = Ellipse::from_quadratic(e.centre, &q).unwrap();
        assert!((back.semi_major - 3.0).abs() < 1e-12 && back.angle.abs() < 1e-12);
    }

    #[test]
    fn collinear_or_two_points_give_no_circle() {
        let design = DesignCircle::new(Point2::origin(), 2.75, None).unwrap();
        let f = fit_ring(&[Point2::new(2.75, 0.0), Point2::new(0.0, 2.75)], &design, &FitOptions::default());
        assert!(f.kind.is_none() && f.reason.as_deref().unwrap_or("").contains("2 points"), "{f:?}");
        let line: Vec<Point2> = (0..5).map(|k| Point2::new(k as Real, 2.75)).collect();
        assert!(fit_ring(&line, &design, &FitOptions::default()).kind.is_none());
    }
}
