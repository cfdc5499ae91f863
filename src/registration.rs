//! Scan→BIM registration: the transform that carries the point cloud (the
//! *source*, paper's `J`) onto the BIM model (the *target*, paper's `K`).
//!
//! This module owns the control-point solution of paper §3.1 and what the paper
//! leaves out: weights, the reflection fix, an optional scale, residuals and
//! conditioning checks, outlier rejection ([`register_robust`]) and a
//! surface-based refinement ([`refine_icp`]).
//!
//! # The closed-form solution (paper eqs. 1–8, Arun et al. 1987, Umeyama 1991)
//! With pairs `(J_i, K_i)` and weights `w_i > 0` (all 1 in the paper), normalised
//! to mean 1 (`ŵ_i = n w_i / Σw`, so the unit-weight case is exactly the paper's):
//!
//! 1. centroids `J_s = Σ ŵ_i J_i / n`, `K_s = Σ ŵ_i K_i / n` (eqs. 1, 2);
//! 2. demeaned points `ΔJ_i = J_i − J_s`, `ΔK_i = K_i − K_s` (eqs. 3, 4);
//! 3. the 3×3 cross-covariance `H = Σ ŵ_i ΔJ_i ΔK_iᵀ` (eq. 5, see below);
//! 4. its SVD `H = U Σ Vᵀ` (eq. 6), singular values in descending order;
//! 5. `R = V D Uᵀ` with `D = diag(1, 1, sign det(V Uᵀ))` (eq. 7 plus the
//!    reflection fix, always applied) and `t = K_s − s R J_s` (eq. 8).
//!
//! **Transpose convention of eq. 5.** We use column vectors, so `ΔJ_i ΔK_iᵀ` is
//! an outer product (source × targetᵀ), as in Arun et al. The paper prints
//! `ΔK_iᵀ ΔJ_i`; read with row vectors that is `Σ ΔK_i ΔJ_iᵀ = Hᵀ`, and `V Uᵀ`
//! of that matrix is `Rᵀ`, the BIM→scan rotation. Eq. 7 only gives the
//! scan→BIM rotation with the `H` used here.
//!
//! **Reflection fix.** Eq. 7 alone returns an orthogonal matrix that may be a
//! reflection (`det = −1`) when the pairs are coplanar or noisy. `D` flips the
//! direction of the smallest singular value, giving the best *proper* rotation
//! (Umeyama 1991, Lemma); [`Registration::reflection_corrected`] says whether
//! that changed the result.
//!
//! **Scale** (off by default, [`RegistrationOptions::estimate_scale`]):
//! `s = tr(Σ D) / Σ ŵ_i |ΔJ_i|²` (Umeyama 1991, eq. 42); otherwise `s = 1`.
//!
//! **Residuals** are `r_i = s R J_i + t − K_i` (transformed scan minus BIM),
//! metres. `σ0 = sqrt(Σ ŵ_i |r_i|² / dof)` with `dof = 3n − 6` (rigid) or
//! `3n − 7` (with scale); for `n = 3` rigid that is 3.
//!
//! **Conditioning.** The singular values `σ1 ≥ σ2 ≥ σ3` of the centred, weighted
//! scan points (rows `sqrt(ŵ_i) ΔJ_iᵀ`) measure their spread along their
//! principal axes. Pairs along a line, or nearly so (`σ2/σ1 <`
//! [`RegistrationOptions::collinear_tolerance`]), leave the rotation about that
//! line free or fixed only by noise, and are refused. A long tunnel makes
//! the roll about its axis weakly determined: a warning is issued when
//! `σ2/σ1 <` [`RegistrationOptions::weak_roll_ratio`], or when the pairs are
//! elongated (`σ2/σ1 <` [`RegistrationOptions::elongation_ratio`]) and their RMS
//! distance from the principal axis, `sqrt((σ2² + σ3²)/n)`, is below
//! [`RegistrationOptions::weak_roll_spread`] (a short stretch of tunnel with
//! all pairs near its axis; a compact object such as PCL's bunny is not
//! elongated and is not warned about).
//!
//! All arithmetic is `f64`; centroids are accumulated relative to the first
//! pair so georeferenced coordinates (x ≈ 500 000 m) lose no precision.
//!
//! **Cost.** Three passes over the pairs and no allocation but the residuals
//! ([`register_points`]): centroids; `H` with the 3×3 scatter matrices of both
//! point sets (their eigenvalues decide the refusals, their eigenvectors are
//! the principal axes); then residuals, RMS, σ0 and the singular values as
//! the spread of the points along those axes, `σ_k² = Σ ŵ_i (ΔJ_i · a_k)²`
//! (exact for the point matrix, which the scatter's own eigenvalues, squared
//! quantities, are not below ~1e-8 σ1). The rotation `V Uᵀ` of eq. 7 is the
//! orthogonal factor of `Hᵀ`'s polar decomposition, computed by a few 3×3
//! Newton steps; only a reflection (`det H < 0`) or an ill-conditioned `H`
//! (coplanar or near-collinear pairs) takes the SVD of eq. 6. [`register`]
//! adds ids, residual vectors and the median-based blunder warnings.

mod icp;
mod report;
mod robust;
mod surface;
mod transform;

pub use icp::{refine_icp, refine_icp_on, DirectionKind, IcpOptions, IcpReport, UnobservableDirection, DEFAULT_SAMPLE_POINTS};
pub use robust::{register_robust, RobustOptions, MAX_CONSENSUS_RESIDUALS};
pub use surface::{MeshSurface, SurfacePoint};
pub use transform::Transform;

use crate::math::{Matrix3, Point3, Real, Vector3};
use crate::{Error, Result};
use nalgebra::SVD;
use std::collections::HashMap;

/// Median of the norm of a 3D standard normal vector: `sqrt(χ²₃ median)`
/// = sqrt(2.365 974). The robust σ of isotropic residuals is `median|r| / this`.
const CHI3_MEDIAN: Real = 1.538_172;

/// One control-point pair: the same physical feature seen in the scan and in
/// the BIM model, in metres, in each data set's own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlPair {
    /// A unique name, reported in residuals and errors (e.g. `"portal-N-left"`).
    pub id: String,
    /// The feature in the point cloud (source, paper's `J_i`).
    pub scan: Point3,
    /// The feature in the BIM model (target, paper's `K_i`).
    pub bim: Point3,
    /// Relative weight, finite and `> 0` (1 by default). Weights are normalised
    /// to mean 1, so only their ratios matter; use `1/σ²` of each pair.
    pub weight: Real,
}

impl ControlPair {
    /// A pair with weight 1.
    pub fn new(id: impl Into<String>, scan: Point3, bim: Point3) -> Self {
        ControlPair { id: id.into(), scan, bim, weight: 1.0 }
    }
}

/// When a residual counts as a gross error: larger than
/// `max(sigma_multiplier · σ_robust, min_threshold)`, where `σ_robust` is the
/// median residual norm of the consensus fit divided by 1.538 (the median of the
/// norm of a 3D standard normal vector), i.e. a per-axis σ that ignores up to
/// half the pairs being wrong.
///
/// The defaults, `3 σ` and 5 cm: with a correct σ, a 3σ norm cut wrongly rejects
/// ~3 % of good pairs (χ²₃ > 9), so the 5 cm floor decides for survey-grade
/// control (mm to cm): only blunders — a wrong target, a swapped id, a decimetre
/// typo — are rejected, never ordinary scatter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlierRule {
    /// Multiple of the robust per-axis σ (default 3).
    pub sigma_multiplier: Real,
    /// Smallest threshold, metres (default 0.05).
    pub min_threshold: Real,
}

impl Default for OutlierRule {
    fn default() -> Self {
        OutlierRule { sigma_multiplier: 3.0, min_threshold: 0.05 }
    }
}

impl OutlierRule {
    /// The threshold for a robust σ.
    pub fn threshold(&self, robust_sigma: Real) -> Real {
        (self.sigma_multiplier * robust_sigma).max(self.min_threshold)
    }

    fn validate(&self) -> Result<()> {
        if !(self.sigma_multiplier.is_finite() && self.sigma_multiplier > 0.0) {
            return Err(Error::invalid("outlier.sigma_multiplier", self.sigma_multiplier, "must be finite and > 0"));
        }
        if !(self.min_threshold.is_finite() && self.min_threshold >= 0.0) {
            return Err(Error::invalid("outlier.min_threshold", self.min_threshold, "must be finite and ≥ 0 (metres)"));
        }
        Ok(())
    }
}

/// Options of the closed-form solution; every threshold is a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegistrationOptions {
    /// Estimate a uniform scale (Umeyama 1991) as well; off by default, since
    /// scan and BIM share the metre (paper §3.1).
    pub estimate_scale: bool,
    /// Refuse the pairs when `σ2/σ1` of the centred scan (or BIM) points is
    /// below this: they are collinear or nearly so, and the rotation about
    /// their line is free or fixed only by noise (default `1e-3`: along a
    /// 515 m tunnel, pairs all within ~15 cm of one line are refused; with
    /// 2 mm noise their roll would be uncertain by ~5 mrad).
    pub collinear_tolerance: Real,
    /// Warn that the roll about the principal axis is weakly determined when
    /// `σ2/σ1` is below this (default `1e-2`).
    pub weak_roll_ratio: Real,
    /// Warn likewise when the pairs are elongated (see
    /// [`RegistrationOptions::elongation_ratio`]) and their RMS distance from
    /// their principal axis is below this, metres (default 0.3).
    pub weak_roll_spread: Real,
    /// Pairs with `σ2/σ1` below this count as elongated (along a tunnel) for
    /// the [`RegistrationOptions::weak_roll_spread`] test (default 0.1).
    pub elongation_ratio: Real,
    /// Which residuals are flagged (plain fit: as warnings) or rejected
    /// ([`register_robust`]).
    pub outlier: OutlierRule,
    /// Iteration cap of the 3×3 SVD (default 1000; it needs a handful).
    pub svd_max_iterations: usize,
}

impl Default for RegistrationOptions {
    fn default() -> Self {
        RegistrationOptions {
            estimate_scale: false,
            collinear_tolerance: 1e-3,
            weak_roll_ratio: 1e-2,
            weak_roll_spread: 0.3,
            elongation_ratio: 0.1,
            outlier: OutlierRule::default(),
            svd_max_iterations: 1000,
        }
    }
}

impl RegistrationOptions {
    fn validate(&self) -> Result<()> {
        let unit = |name: &str, v: Real| {
            if v.is_finite() && (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must be finite, ≥ 0 and < 1 (a ratio of singular values)"))
            }
        };
        unit("collinear_tolerance", self.collinear_tolerance)?;
        unit("weak_roll_ratio", self.weak_roll_ratio)?;
        unit("elongation_ratio", self.elongation_ratio)?;
        if !(self.weak_roll_spread.is_finite() && self.weak_roll_spread >= 0.0) {
            return Err(Error::invalid("weak_roll_spread", self.weak_roll_spread, "must be finite and ≥ 0 (metres)"));
        }
        if self.svd_max_iterations == 0 {
            return Err(Error::invalid("svd_max_iterations", 0, "must be ≥ 1"));
        }
        self.outlier.validate()
    }
}

/// The residual of one pair, `r = s R J + t − K` (transformed scan minus BIM).
#[derive(Debug, Clone, PartialEq)]
pub struct PairResidual {
    /// The pair's id.
    pub id: String,
    /// The residual vector, metres.
    pub residual: Vector3,
    /// Its length, metres.
    pub norm: Real,
    /// False for a pair rejected by [`register_robust`] (its residual is still
    /// measured against the final transform).
    pub inlier: bool,
}

/// A pair left out of the final fit, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// The pair's id.
    pub id: String,
    /// Its residual norm in the final (consensus) fit, metres.
    pub residual: Real,
    /// The threshold it exceeded, metres.
    pub threshold: Real,
    /// A sentence for the report.
    pub reason: String,
}

/// How well the pairs fix the transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The pairs spread in at least two directions.
    Good,
    /// The pairs lie close to a line (a long tunnel's axis): the roll about
    /// it is weakly determined; add pairs on the walls or vault.
    WeakRoll,
}

/// Geometry of the pairs, from the centred scan points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// The verdict.
    pub verdict: Verdict,
    /// Unit direction of largest spread (the tunnel axis for pairs along a tunnel).
    pub principal_axis: Vector3,
    /// `σ2/σ1`.
    pub ratio: Real,
    /// RMS distance of the pairs from the principal axis, metres.
    pub perpendicular_spread: Real,
    /// Approximate standard deviation of the roll about the principal axis,
    /// radians: `σ0 / sqrt(σ2² + σ3²)`.
    pub roll_std_dev: Real,
}

/// The result of a registration, with its quality report.
#[derive(Debug, Clone, PartialEq)]
pub struct Registration {
    /// Scan→BIM transform.
    pub transform: Transform,
    /// `det R` of the final rotation (+1 up to rounding).
    pub det: Real,
    /// True if `V Uᵀ` was a reflection and the correction `D` changed it.
    pub reflection_corrected: bool,
    /// Residuals of every pair, in input order.
    pub residuals: Vec<PairResidual>,
    /// RMS of the residual norms over the pairs used in the fit, metres.
    pub rms: Real,
    /// Largest residual norm over the pairs used in the fit, metres.
    pub max_residual: Real,
    /// A-posteriori σ of unit weight, metres per axis: `sqrt(Σ ŵ|r|² / dof)`.
    pub sigma0: Real,
    /// Degrees of freedom: `3n − 6`, or `3n − 7` with scale (`n` pairs used).
    pub dof: usize,
    /// Weighted centroid of the scan points used (`J_s`).
    pub source_centroid: Point3,
    /// Weighted centroid of the BIM points used (`K_s`).
    pub target_centroid: Point3,
    /// `σ1 ≥ σ2 ≥ σ3` of the centred, weighted scan points, metres.
    pub singular_values: [Real; 3],
    /// Geometry verdict.
    pub conditioning: Conditioning,
    /// Pairs left out by [`register_robust`] (empty for [`register`]).
    pub rejected: Vec<Rejection>,
    /// Human-readable warnings (weak roll, suspicious residuals, …).
    pub warnings: Vec<String>,
}

/// The bare closed-form solution on a set of points, with what the residual
/// pass needs.
#[derive(Debug, Clone, Copy)]
struct Solution {
    transform: Transform,
    det: Real,
    reflection_corrected: bool,
    /// The first scan point: centroids are accumulated about it.
    source_origin: Point3,
    /// Weighted scan centroid minus `source_origin`.
    source_offset: Vector3,
    target_centroid: Point3,
    /// `n / Σw`: a pair's normalised weight is `ŵ_i = w_i · this`.
    weight_scale: Real,
    /// Principal axes of the centred scan points (columns, by descending
    /// eigenvalue of their scatter matrix).
    axes: Matrix3,
}

impl Solution {
    fn source_centroid(&self) -> Point3 {
        self.source_origin + self.source_offset
    }
}

/// The closed-form fit of pairs given as arrays, with its quality report:
/// what [`register`] computes, for callers whose pairs have no names (the C
/// ABI: pair `i` is index `i`). It leaves out what needs the median residual:
/// [`register`] adds a warning for each residual above
/// [`RegistrationOptions::outlier`]'s threshold; here every field is as in
/// [`Registration`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Scan→BIM transform.
    pub transform: Transform,
    /// `det R` of the final rotation (+1 up to rounding).
    pub det: Real,
    /// True if `V Uᵀ` was a reflection and the correction `D` changed it.
    pub reflection_corrected: bool,
    /// `|s R J_i + t − K_i|` of every pair, in input order, metres.
    pub residual_norms: Vec<Real>,
    /// RMS of the residual norms, metres.
    pub rms: Real,
    /// Largest residual norm, metres.
    pub max_residual: Real,
    /// A-posteriori σ of unit weight, metres per axis: `sqrt(Σ ŵ|r|² / dof)`.
    pub sigma0: Real,
    /// Degrees of freedom: `3n − 6`, or `3n − 7` with scale.
    pub dof: usize,
    /// Weighted centroid of the scan points (`J_s`).
    pub source_centroid: Point3,
    /// Weighted centroid of the BIM points (`K_s`).
    pub target_centroid: Point3,
    /// `σ1 ≥ σ2 ≥ σ3` of the centred, weighted scan points, metres.
    pub singular_values: [Real; 3],
    /// Geometry verdict.
    pub conditioning: Conditioning,
    /// Warnings about the geometry (weak roll, reflection, only 3 pairs).
    pub warnings: Vec<String>,
}

/// Computes the scan→BIM transform of pairs `scan[i]` ↔ `bim[i]` (weights
/// `weights[i]`, all 1 when `None`) and its quality report, in three passes
/// over the arrays and one allocation (the residual norms): the closed form of
/// the module docs, with centroids and second moments accumulated in two
/// passes, the spread of the points from the 3×3 scatter matrices instead of
/// an SVD of the `n × 3` point matrix, and residuals, RMS, σ0 and the spread
/// along the principal axes in the third pass.
///
/// ```
/// use tunnelscan::registration::{register_points, RegistrationOptions};
/// use tunnelscan::math::Point3;
/// let scan = [Point3::new(0.0, 0.0, 0.0), Point3::new(100.0, 0.0, 0.0), Point3::new(50.0, 4.0, 6.0)];
/// let bim: Vec<Point3> = scan.iter().map(|p| Point3::new(p.x + 10.0, p.y - 5.0, p.z + 1.0)).collect();
/// let fit = register_points(&scan, &bim, None, &RegistrationOptions::default()).unwrap();
/// assert!((fit.transform.translation.x - 10.0).abs() < 1e-9);
/// assert!(fit.rms < 1e-9 && fit.residual_norms.len() == 3);
/// ```
///
/// # Errors
/// As [`register`], with pairs named by their 0-based index (`pair '2'`),
/// and [`Error::InvalidParameter`] when the arrays differ in length.
pub fn register_points(scan: &[Point3], bim: &[Point3], weights: Option<&[Real]>, options: &RegistrationOptions) -> Result<Fit> {
    options.validate()?;
    if scan.len() < 3 {
        return Err(Error::invalid(
            "number of pairs",
            scan.len(),
            "at least 3 non-collinear control pairs are needed to fix a rotation and a translation",
        ));
    }
    if bim.len() != scan.len() || weights.is_some_and(|w| w.len() != scan.len()) {
        return Err(Error::invalid(
            "pair arrays",
            format!("{} scan, {} bim, {} weights", scan.len(), bim.len(), weights.map_or(scan.len(), <[Real]>::len)),
            "must have the same length",
        ));
    }
    match weights {
        None => fit(scan, bim, |_| 1.0, options),
        Some(w) => {
            if let Some(i) = w.iter().position(|w| !(w.is_finite() && *w > 0.0)) {
                return Err(Error::invalid(format!("weight of pair '{i}'"), w[i], "must be finite and > 0"));
            }
            fit(scan, bim, |i| w[i], options)
        }
    }
}

/// [`register_points`] on checked arrays: the solution, then one pass for the
/// residuals and the spread along the principal axes.
fn fit(src: &[Point3], dst: &[Point3], weight: impl Fn(usize) -> Real, options: &RegistrationOptions) -> Result<Fit> {
    let sol = solve(src, dst, &weight, options, options.collinear_tolerance)?;
    let n = src.len();
    let t = sol.transform;
    let (s_r, axes_t) = (t.rotation * t.scale, sol.axes.transpose());
    let centroid_offset = sol.source_origin.coords + sol.source_offset;
    let mut residual_norms = Vec::with_capacity(n);
    let (mut sum_sq, mut weighted_sq, mut max_residual) = (0.0, 0.0, 0.0);
    let mut spread = Vector3::zeros();
    // Sums of w_i terms, scaled to ŵ_i at the end.
    for i in 0..n {
        let w = weight(i);
        let sq = (s_r * src[i].coords + t.translation - dst[i].coords).norm_squared();
        let norm = sq.sqrt();
        residual_norms.push(norm);
        sum_sq += sq;
        weighted_sq += w * sq;
        max_residual = Real::max(max_residual, norm);
        // σ_k² = Σ ŵ (ΔJ · a_k)², with a_k the scatter matrix's eigenvectors:
        // exact singular values of the point matrix, free of the squaring
        // that limits eigenvalues of the scatter matrix to ~1e-8 σ1.
        let along = axes_t * (src[i].coords - centroid_offset);
        spread += along.component_mul(&along) * w;
    }
    weighted_sq *= sol.weight_scale;
    spread *= sol.weight_scale;
    let mut order = [(spread[0].sqrt(), 0), (spread[1].sqrt(), 1), (spread[2].sqrt(), 2)];
    order.sort_by(|a, b| b.0.total_cmp(&a.0));
    let singular_values = order.map(|(s, _)| s);
    let axis: Vector3 = sol.axes.column(order[0].1).into_owned();
    // A deterministic sign: the largest component positive.
    let principal_axis = if axis[axis.iamax()] < 0.0 { -axis } else { axis };
    let dof = 3 * n - if options.estimate_scale { 7 } else { 6 };
    let sigma0 = (weighted_sq / dof as Real).sqrt();
    let [s1, s2, s3] = singular_values;
    let ratio = s2 / s1;
    let perpendicular_spread = ((s2 * s2 + s3 * s3) / n as Real).sqrt();
    let roll_info = (s2 * s2 + s3 * s3).sqrt();
    let roll_std_dev = if roll_info > 0.0 { sigma0 / roll_info } else { Real::INFINITY };
    let mut warnings = Vec::new();
    let weak = ratio < options.weak_roll_ratio
        || (ratio < options.elongation_ratio && perpendicular_spread < options.weak_roll_spread);
    if weak {
        let a = principal_axis;
        warnings.push(format!(
            "roll about the principal axis ({:.3}, {:.3}, {:.3}) is weakly determined: σ2/σ1 = {:.2e} \
             (warn below {:.0e}), RMS spread off the axis {:.3} m (warn below {:.2} m), roll σ ≈ {:.2e} rad; \
             add pairs on the walls or vault, away from the axis",
            a.x, a.y, a.z, ratio, options.weak_roll_ratio, perpendicular_spread, options.weak_roll_spread, roll_std_dev
        ));
    }
    if sol.reflection_corrected {
        warnings.push(
            "the unconstrained SVD solution V·Uᵀ was a reflection (det −1); the best proper rotation was used \
             instead (pairs nearly coplanar or inconsistent)"
                .to_string(),
        );
    }
    if n == 3 {
        warnings.push("only 3 pairs: σ0 rests on 3 degrees of freedom and no blunder can be detected".to_string());
    }
    Ok(Fit {
        transform: t,
        det: sol.det,
        reflection_corrected: sol.reflection_corrected,
        residual_norms,
        rms: (sum_sq / n as Real).sqrt(),
        max_residual,
        sigma0,
        dof,
        source_centroid: sol.source_centroid(),
        target_centroid: sol.target_centroid,
        singular_values,
        conditioning: Conditioning {
            verdict: if weak { Verdict::WeakRoll } else { Verdict::Good },
            principal_axis,
            ratio,
            perpendicular_spread,
            roll_std_dev,
        },
        warnings,
    })
}

/// Computes the scan→BIM transform from control pairs by weighted SVD (paper
/// §3.1 with the reflection fix), with residuals and conditioning.
///
/// ```
/// use tunnelscan::registration::{register, ControlPair, RegistrationOptions};
/// use tunnelscan::math::Point3;
/// let shift = |p: Point3| Point3::new(p.x + 10.0, p.y - 5.0, p.z + 1.0);
/// let scan = [Point3::new(0.0, 0.0, 0.0), Point3::new(100.0, 0.0, 0.0), Point3::new(50.0, 4.0, 6.0)];
/// let pairs: Vec<_> = scan.iter().enumerate()
///     .map(|(i, p)| ControlPair::new(format!("P{i}"), *p, shift(*p))).collect();
/// let reg = register(&pairs, &RegistrationOptions::default()).unwrap();
/// assert!((reg.transform.translation.x - 10.0).abs() < 1e-9);
/// assert!(reg.rms < 1e-9);
/// ```
///
/// # Errors
/// - [`Error::InvalidParameter`]: fewer than 3 pairs, an empty or duplicated id,
///   a non-finite coordinate, a weight that is not finite and `> 0`, or an
///   option out of range — each message names the pair id or the option;
/// - [`Error::Degenerate`]: the scan or BIM points are collinear (or coincide);
/// - [`Error::NoConvergence`]: the SVD did not converge.
pub fn register(pairs: &[ControlPair], options: &RegistrationOptions) -> Result<Registration> {
    options.validate()?;
    validate_pairs(pairs)?;
    let all = vec![true; pairs.len()];
    let mut reg = report(pairs, &all, options)?;
    flag_suspicious(&mut reg, options);
    Ok(reg)
}

/// Checks the count, ids, finiteness and weights of the pairs.
fn validate_pairs(pairs: &[ControlPair]) -> Result<()> {
    if pairs.len() < 3 {
        return Err(Error::invalid(
            "number of pairs",
            pairs.len(),
            "at least 3 non-collinear control pairs are needed to fix a rotation and a translation",
        ));
    }
    let mut seen: HashMap<&str, usize> = HashMap::with_capacity(pairs.len());
    for (i, p) in pairs.iter().enumerate() {
        if p.id.trim().is_empty() {
            return Err(Error::invalid("pair id", format!("'' (pair #{})", i + 1), "must not be empty"));
        }
        if let Some(first) = seen.insert(p.id.as_str(), i) {
            return Err(Error::invalid(
                "pair id",
                format!("'{}'", p.id),
                format!("is used by pairs #{} and #{}; ids must be unique", first + 1, i + 1),
            ));
        }
        for (what, q) in [("scan", &p.scan), ("bim", &p.bim)] {
            if !crate::math::all_finite(q.coords.as_slice()) {
                return Err(Error::invalid(
                    format!("{what} coordinates of pair '{}'", p.id),
                    format!("({}, {}, {})", q.x, q.y, q.z),
                    "must be finite numbers",
                ));
            }
        }
        if !(p.weight.is_finite() && p.weight > 0.0) {
            return Err(Error::invalid(format!("weight of pair '{}'", p.id), p.weight, "must be finite and > 0"));
        }
    }
    Ok(())
}

/// Fits on the pairs marked in `used` and measures every pair's residual.
fn report(pairs: &[ControlPair], used: &[bool], options: &RegistrationOptions) -> Result<Registration> {
    let (mut src, mut dst, mut w) = (Vec::new(), Vec::new(), Vec::new());
    for p in pairs.iter().zip(used).filter(|(_, &u)| u).map(|(p, _)| p) {
        src.push(p.scan);
        dst.push(p.bim);
        w.push(p.weight);
    }
    let fit = fit(&src, &dst, |i| w[i], options)?;
    let residuals = pairs
        .iter()
        .zip(used)
        .map(|(p, &inlier)| {
            let r = fit.transform.apply(&p.scan) - p.bim;
            PairResidual { id: p.id.clone(), residual: r, norm: r.norm(), inlier }
        })
        .collect();
    Ok(Registration {
        transform: fit.transform,
        det: fit.det,
        reflection_corrected: fit.reflection_corrected,
        residuals,
        rms: fit.rms,
        max_residual: fit.max_residual,
        sigma0: fit.sigma0,
        dof: fit.dof,
        source_centroid: fit.source_centroid,
        target_centroid: fit.target_centroid,
        singular_values: fit.singular_values,
        conditioning: fit.conditioning,
        rejected: Vec::new(),
        warnings: fit.warnings,
    })
}

/// In a plain fit, warns about residuals above the outlier threshold.
fn flag_suspicious(reg: &mut Registration, options: &RegistrationOptions) {
    if reg.residuals.len() < 4 {
        return;
    }
    let norms: Vec<Real> = reg.residuals.iter().map(|r| r.norm).collect();
    let sigma = robust_sigma(&norms);
    let threshold = options.outlier.threshold(sigma);
    for r in reg.residuals.iter().filter(|r| r.norm > threshold) {
        reg.warnings.push(format!(
            "pair '{}' has residual {:.3} m > {:.3} m (max({}·robust σ {:.4} m, {} m)); it may be a blunder: \
             check it or run the robust mode",
            r.id, r.norm, threshold, options.outlier.sigma_multiplier, sigma, options.outlier.min_threshold
        ));
    }
}

/// Per-axis robust σ of isotropic 3D residuals: the median norm (the upper
/// median for an even count, as in least-median-of-squares) over 1.538.
fn robust_sigma(norms: &[Real]) -> Real {
    order_statistic(norms, norms.len() / 2) / CHI3_MEDIAN
}

/// The `k`-th smallest value (0-based) of finite values.
fn order_statistic(values: &[Real], k: usize) -> Real {
    let mut v = values.to_vec();
    let (_, x, _) = v.select_nth_unstable_by(k, Real::total_cmp);
    *x
}

/// Newton steps on SO(3) that maximise `F(R) = tr(R H)` from the SVD's
/// rotation. nalgebra's 3×3 SVD can lose digits when `H` is nearly rank one
/// (pairs close to a line, as in long tunnels: 1e-3 rad on pairs 3 cm off a
/// 100 m line); two steps restore full precision. With `R ← R exp([φ]×)` and
/// `M = H R`: the gradient is `g = (M₁₂ − M₂₁, M₂₀ − M₀₂, M₀₁ − M₁₀)` and the
/// Hessian `sym(M) − tr(M) I`, so `φ = (tr(M) I − sym(M))⁻¹ g`. A step that
/// does not raise `F` is not taken, nor one from a gradient at rounding level.
fn polish_rotation(mut rotation: Matrix3, h: &Matrix3) -> Matrix3 {
    for _ in 0..2 {
        let m = h * rotation;
        let g = Vector3::new(m[(1, 2)] - m[(2, 1)], m[(2, 0)] - m[(0, 2)], m[(0, 1)] - m[(1, 0)]);
        // At the optimum to rounding already (the polar factor usually is).
        if g.norm() <= Real::EPSILON * m.norm() {
            break;
        }
        let hessian = Matrix3::identity() * m.trace() - (m + m.transpose()) * 0.5;
        let Some(phi) = hessian.lu().solve(&g) else { break };
        if !crate::math::all_finite(phi.as_slice()) {
            break;
        }
        let next = rotation * nalgebra::Rotation3::new(phi).into_inner();
        if (next * h).trace() < (rotation * h).trace() {
            break;
        }
        rotation = next;
    }
    rotation
}

/// The weighted closed-form solution (paper eqs. 1–8 with the reflection fix and
/// optional scale) of pairs `src[i]` ↔ `dst[i]` with weights `weight(i)`.
/// `collinear_tolerance` is the `σ2/σ1` below which the points are refused.
/// Counts and weights are checked by the caller; coordinates here.
fn solve(
    src: &[Point3],
    dst: &[Point3],
    weight: impl Fn(usize) -> Real,
    options: &RegistrationOptions,
    collinear_tolerance: Real,
) -> Result<Solution> {
    let n = src.len();
    // Eqs. 1–2 (weighted), accumulated about the first pair for precision.
    let (o_s, o_d) = (src[0], dst[0]);
    let (mut sum_w, mut js, mut ks) = (0.0, Vector3::zeros(), Vector3::zeros());
    for i in 0..n {
        let w = weight(i);
        sum_w += w;
        js += (src[i] - o_s) * w;
        ks += (dst[i] - o_d) * w;
    }
    // A non-finite coordinate makes its sum non-finite.
    if !(crate::math::all_finite(js.as_slice()) && crate::math::all_finite(ks.as_slice())) {
        return Err(non_finite_pair(src, dst));
    }
    js /= sum_w;
    ks /= sum_w;
    let weight_scale = n as Real / sum_w;
    // Eqs. 3–5: demeaned points and H = Σ ŵ ΔJ ΔKᵀ, with the scatter
    // matrices Σ ŵ ΔJ ΔJᵀ and Σ ŵ ΔK ΔKᵀ (upper triangles), whose eigenvalues
    // are the squared singular values of the rows sqrt(ŵ) ΔJᵀ (resp. ΔKᵀ).
    // Sums of w_i terms, scaled to ŵ_i once at the end.
    let (mut hs, mut ss, mut sd) = ([0.0; 9], [0.0; 6], [0.0; 6]);
    for i in 0..n {
        let w = weight(i);
        let a = src[i] - o_s - js;
        let b = dst[i] - o_d - ks;
        let (a0, a1, a2) = (a.x * w, a.y * w, a.z * w);
        let (b0, b1, b2) = (b.x * w, b.y * w, b.z * w);
        hs[0] += a0 * b.x;
        hs[1] += a0 * b.y;
        hs[2] += a0 * b.z;
        hs[3] += a1 * b.x;
        hs[4] += a1 * b.y;
        hs[5] += a1 * b.z;
        hs[6] += a2 * b.x;
        hs[7] += a2 * b.y;
        hs[8] += a2 * b.z;
        ss[0] += a0 * a.x;
        ss[1] += a0 * a.y;
        ss[2] += a0 * a.z;
        ss[3] += a1 * a.y;
        ss[4] += a1 * a.z;
        ss[5] += a2 * a.z;
        sd[0] += b0 * b.x;
        sd[1] += b0 * b.y;
        sd[2] += b0 * b.z;
        sd[3] += b1 * b.y;
        sd[4] += b1 * b.z;
        sd[5] += b2 * b.z;
    }
    let h = Matrix3::from_row_slice(&hs) * weight_scale;
    let symmetric = |m: [Real; 6]| Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]) * weight_scale;
    let (scatter_s, scatter_d) = (symmetric(ss), symmetric(sd));
    // Rounding noise of coordinates of the size of the centroid plus the RMS
    // spread about it: spreads below it count as coincident points.
    let noise = |centroid: Point3, scatter: &Matrix3| {
        let magnitude = centroid.coords.amax() + (scatter.trace() / n as Real).sqrt();
        1e-14 * (1.0 + magnitude) * (n as Real).sqrt()
    };
    let eigen = nalgebra::SymmetricEigen::try_new(scatter_s, Real::EPSILON, options.svd_max_iterations).ok_or_else(|| {
        Error::NoConvergence { what: "eigenvalues of the centred scan points' scatter".to_string(), iterations: options.svd_max_iterations }
    })?;
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let (source_centroid, target_centroid) = (o_s + js, o_d + ks);
    check_spread(order.map(|k| eigen.eigenvalues[k]), noise(source_centroid, &scatter_s), "scan", collinear_tolerance)?;
    let axes = Matrix3::from_columns(&order.map(|k| eigen.eigenvectors.column(k).into_owned()));
    check_spread(symmetric_eigenvalues(&scatter_d), noise(target_centroid, &scatter_d), "BIM", collinear_tolerance)?;
    // Eqs. 6–7: R = V Uᵀ, the polar factor of Hᵀ when det H is clearly
    // positive, else from the SVD with D = diag(1, 1, sign det(V Uᵀ)) (the
    // singular values are in descending order, so D flips the least
    // significant direction).
    let (rotation, d) = match polar_rotation(&h) {
        Some(r) => (r, 1.0),
        None => {
            let svd = SVD::try_new(h, true, true, Real::EPSILON, options.svd_max_iterations).ok_or_else(|| {
                Error::NoConvergence {
                    what: "SVD of the 3×3 cross-covariance H".to_string(),
                    iterations: options.svd_max_iterations,
                }
            })?;
            let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
                return Err(Error::Degenerate("SVD returned no singular vectors".to_string()));
            };
            let v = v_t.transpose();
            let d = if (v * u.transpose()).determinant() < 0.0 { -1.0 } else { 1.0 };
            (v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose(), d)
        }
    };
    let rotation = polish_rotation(rotation, &h);
    let scale = if options.estimate_scale {
        // tr(R H) = σ1 + σ2 + d σ3 at the optimum (Umeyama 1991, eq. 42).
        let s = (rotation * h).trace() / scatter_s.trace();
        if !(s.is_finite() && s > 0.0) {
            return Err(Error::Degenerate(format!("estimated scale {s} is not positive")));
        }
        s
    } else {
        1.0
    };
    // Eq. 8, t = K_s − s R J_s, with both centroids relative to their origins.
    let translation = target_centroid.coords - rotation * source_centroid.coords * scale;
    Ok(Solution {
        transform: Transform { rotation, translation, scale },
        det: rotation.determinant(),
        reflection_corrected: d < 0.0,
        source_origin: o_s,
        source_offset: js,
        target_centroid,
        weight_scale,
        axes,
    })
}

/// The error naming the first pair with a non-finite coordinate (pairs named
/// by index: callers with ids check them first).
fn non_finite_pair(src: &[Point3], dst: &[Point3]) -> Error {
    let finite = |p: &Point3| crate::math::all_finite(p.coords.as_slice());
    let bad = (0..src.len())
        .find_map(|i| [("scan", &src[i]), ("bim", &dst[i])].into_iter().find(|(_, p)| !finite(p)).map(|(w, p)| (i, w, *p)));
    match bad {
        Some((i, what, q)) => Error::invalid(
            format!("{what} coordinates of pair '{i}'"),
            format!("({}, {}, {})", q.x, q.y, q.z),
            "must be finite numbers",
        ),
        None => Error::invalid("pair coordinates", "finite", "are too large to sum (beyond 1e300)"),
    }
}

/// The rotation `R = V Uᵀ` maximising `tr(R H)` as the orthogonal factor of
/// `Hᵀ`'s polar decomposition (`Hᵀ = V Σ Uᵀ = (V Uᵀ)(U Σ Uᵀ)`), by Higham's
/// scaled Newton iteration `X ← (γ X + X⁻ᵀ / γ) / 2`, `γ = sqrt(‖X⁻¹‖/‖X‖)`
/// (Frobenius norms; Higham 1986, "Computing the polar decomposition — with
/// applications", SIAM J. Sci. Stat. Comput. 7(4):1160–1174): a few 3×3
/// inverses instead of an SVD. `None` when `det H ≤ 1e-6 (‖H‖/√3)³` — a
/// reflection (`det H < 0`), coplanar pairs, or `H` too ill-conditioned for
/// the iteration — or when it does not settle: the SVD decides those.
fn polar_rotation(h: &Matrix3) -> Option<Matrix3> {
    let size = h.norm() / 3f64.sqrt();
    let det = h.determinant();
    if det.is_nan() || det <= 1e-6 * size.powi(3) {
        return None;
    }
    let mut x = h.transpose() / size;
    for _ in 0..32 {
        let inv = x.try_inverse()?;
        let gamma = (inv.norm() / x.norm()).sqrt();
        let next = (x * gamma + inv.transpose() / gamma) * 0.5;
        let change = (next - x).norm();
        x = next;
        // Quadratic convergence: after a step of 1e-9 the error is ~1e-18.
        if change <= 1e-9 {
            return Some(x);
        }
    }
    None
}

/// Eigenvalues, descending, of a symmetric 3×3 matrix in closed form: the
/// trigonometric solution of its characteristic cubic (Smith 1961,
/// "Eigenvalues of a symmetric 3 × 3 matrix", Comm. ACM 4(4):168), with
/// absolute error ~ε‖A‖ (enough to compare σ2/σ1 with 1e-3).
fn symmetric_eigenvalues(a: &Matrix3) -> [Real; 3] {
    let p1 = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    let p2 = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return [q; 3];
    }
    let b = (a - Matrix3::identity() * q) / p;
    let phi = (b.determinant() / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [l1, 3.0 * q - l1 - l3, l3]
}

/// Refuses coincident or collinear points from the eigenvalues (descending)
/// of their scatter matrix, the squared singular values of the centred,
/// weighted points. `noise` is the rounding level of the input coordinates:
/// spreads below it count as coincident points.
fn check_spread(eigenvalues: [Real; 3], noise: Real, which: &str, tol: Real) -> Result<()> {
    let sv = eigenvalues.map(|l| l.max(0.0).sqrt());
    if sv[0] <= noise {
        return Err(Error::Degenerate(format!("all {which} points of the pairs coincide: no rotation can be fixed")));
    }
    let ratio = sv[1] / sv[0];
    if ratio < tol {
        return Err(Error::Degenerate(format!(
            "the {which} points of the pairs are collinear or nearly so (σ2/σ1 = {ratio:.2e} < collinear_tolerance {tol:.0e}): \
             the rotation about their line is undetermined; add pairs off that line (walls, vault)"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn rot(axis: Vector3, angle: Real) -> Matrix3 {
        *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).matrix()
    }

    fn pairs_from(scan: &[Point3], t: &Transform) -> Vec<ControlPair> {
        scan.iter().enumerate().map(|(i, p)| ControlPair::new(format!("P{i}"), *p, t.apply(p))).collect()
    }

    fn tetra() -> Vec<Point3> {
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(10.0, 0.0, 0.0),
            Point3::new(0.0, 8.0, 0.0),
            Point3::new(0.0, 0.0, 6.0),
            Point3::new(3.0, 2.0, 1.0),
        ]
    }

    #[test]
    fn transform_algebra_round_trips() {
        let t = Transform { rotation: rot(Vector3::new(1.0, 2.0, 3.0), 0.7), translation: Vector3::new(1.0, -2.0, 3.0), scale: 1.5 };
        let p = Point3::new(0.3, -4.0, 2.0);
        assert!((t.inverse().apply(&t.apply(&p)) - p).norm() < 1e-12);
        let u = Transform { rotation: rot(Vector3::z(), -0.2), translation: Vector3::new(5.0, 0.0, 0.0), scale: 1.0 };
        assert!((t.then(&u).apply(&p) - u.apply(&t.apply(&p))).norm() < 1e-12);
        let back = Transform::from_pdal_matrix(&t.to_pdal_matrix()).unwrap();
        assert!((back.rotation - t.rotation).abs().max() < 1e-12);
        assert!((back.scale - 1.5).abs() < 1e-12);
        assert!(t.to_isometry().is_none());
        let iso = u.to_isometry().unwrap();
        assert!((Transform::from_isometry(&iso).apply(&p) - u.apply(&p)).norm() < 1e-12);
    }

    #[test]
    fn pdal_string_round_trips_exactly() {
        let t = Transform { rotation: rot(Vector3::new(0.1, 1.0, 0.0), 0.3), translation: Vector3::new(500_000.123, 4e6, 0.1), scale: 1.0 };
        let parsed: Vec<Real> = t.to_pdal_string().split(' ').map(|s| s.parse().unwrap()).collect();
        assert_eq!(parsed.as_slice(), t.to_pdal_matrix().as_slice());
    }

    #[test]
    fn from_pdal_matrix_rejects_non_rigid_matrices() {
        let mut m = Transform::identity().to_pdal_matrix();
        m[1] = 0.5;
        assert!(matches!(Transform::from_pdal_matrix(&m), Err(Error::InvalidParameter { .. })));
        let mut m = Transform::identity().to_pdal_matrix();
        m[14] = 1.0;
        assert!(Transform::from_pdal_matrix(&m).is_err());
        let mut m = Transform::identity().to_pdal_matrix();
        m[0] = -1.0;
        assert!(Transform::from_pdal_matrix(&m).is_err());
        let mut m = Transform::identity().to_pdal_matrix();
        m[5] = Real::NAN;
        assert!(Transform::from_pdal_matrix(&m).is_err());
    }

    #[test]
    fn exact_pairs_give_zero_residuals_and_full_dof() {
        let t = Transform { rotation: rot(Vector3::new(0.3, -1.0, 0.5), 2.0), translation: Vector3::new(7.0, 8.0, -9.0), scale: 1.0 };
        let reg = register(&pairs_from(&tetra(), &t), &RegistrationOptions::default()).unwrap();
        assert!((reg.transform.rotation - t.rotation).abs().max() < 1e-12);
        assert!((reg.transform.translation - t.translation).abs().max() < 1e-11);
        assert!(reg.rms < 1e-11 && reg.max_residual < 1e-11 && reg.sigma0 < 1e-11);
        assert_eq!(reg.dof, 9);
        assert!((reg.det - 1.0).abs() < 1e-12);
        assert!(!reg.reflection_corrected);
    }

    #[test]
    fn scale_is_estimated_only_when_asked() {
        let t = Transform { rotation: rot(Vector3::y(), 0.4), translation: Vector3::new(1.0, 2.0, 3.0), scale: 1.002 };
        let pairs = pairs_from(&tetra(), &t);
        let rigid = register(&pairs, &RegistrationOptions::default()).unwrap();
        assert_eq!(rigid.transform.scale, 1.0);
        assert!(rigid.rms > 1e-3);
        let opts = RegistrationOptions { estimate_scale: true, ..Default::default() };
        let sim = register(&pairs, &opts).unwrap();
        assert!((sim.transform.scale - 1.002).abs() < 1e-12);
        assert!(sim.rms < 1e-11);
        assert_eq!(sim.dof, 3 * 5 - 7);
    }

    #[test]
    fn georeferenced_coordinates_keep_precision() {
        let origin = Vector3::new(512_345.678, 4_123_456.789, 321.0);
        let scan: Vec<Point3> = tetra().iter().map(|p| p + origin).collect();
        let t = Transform { rotation: rot(Vector3::z(), 0.01), translation: Vector3::new(0.5, -0.25, 0.1), scale: 1.0 };
        // The truth about the georeferenced origin: rotate about it, then shift.
        let about = Transform { rotation: t.rotation, translation: origin - t.rotation * origin + t.translation, scale: 1.0 };
        let reg = register(&pairs_from(&scan, &about), &RegistrationOptions::default()).unwrap();
        // The BIM coordinates themselves carry ~5e-10 m of rounding at 4e6 m.
        assert!(reg.rms < 1e-8, "rms {}", reg.rms);
        assert!((reg.transform.rotation - t.rotation).abs().max() < 1e-10);
    }

    #[test]
    fn weights_act_like_repeated_pairs() {
        let t = Transform { rotation: rot(Vector3::x(), 0.2), translation: Vector3::new(0.0, 1.0, 0.0), scale: 1.0 };
        let mut pairs = pairs_from(&tetra(), &t);
        pairs[1].bim.x += 0.01;
        pairs[3].bim.z -= 0.02;
        let mut weighted = pairs.clone();
        weighted[1].weight = 2.0;
        let mut repeated = pairs.clone();
        repeated.push(ControlPair { id: "P1-again".into(), ..pairs[1].clone() });
        let a = register(&weighted, &RegistrationOptions::default()).unwrap();
        let b = register(&repeated, &RegistrationOptions::default()).unwrap();
        assert!((a.transform.rotation - b.transform.rotation).abs().max() < 1e-13);
        assert!((a.transform.translation - b.transform.translation).abs().max() < 1e-12);
    }

    #[test]
    fn invalid_pairs_are_refused_by_name() {
        let t = Transform::identity();
        let opts = RegistrationOptions::default();
        let err = register(&pairs_from(&tetra()[..2], &t), &opts).unwrap_err().to_string();
        assert!(err.contains("number of pairs"), "{err}");
        let mut dup = pairs_from(&tetra(), &t);
        dup[3].id = "P1".into();
        let err = register(&dup, &opts).unwrap_err().to_string();
        assert!(err.contains("'P1'") && err.contains("#2") && err.contains("#4"), "{err}");
        let mut nan = pairs_from(&tetra(), &t);
        nan[2].bim.y = Real::NAN;
        let err = register(&nan, &opts).unwrap_err().to_string();
        assert!(err.contains("bim coordinates of pair 'P2'"), "{err}");
        let mut w = pairs_from(&tetra(), &t);
        w[4].weight = 0.0;
        let err = register(&w, &opts).unwrap_err().to_string();
        assert!(err.contains("weight of pair 'P4'"), "{err}");
        w[4].weight = Real::INFINITY;
        assert!(register(&w, &opts).is_err());
        let mut empty = pairs_from(&tetra(), &t);
        empty[0].id = " ".into();
        assert!(register(&empty, &opts).unwrap_err().to_string().contains("pair id"));
    }

    #[test]
    fn bad_options_are_refused_by_name() {
        let pairs = pairs_from(&tetra(), &Transform::identity());
        let o = RegistrationOptions { collinear_tolerance: -1.0, ..Default::default() };
        assert!(register(&pairs, &o).unwrap_err().to_string().contains("collinear_tolerance"));
        let o = RegistrationOptions { outlier: OutlierRule { sigma_multiplier: Real::NAN, min_threshold: 0.05 }, ..Default::default() };
        assert!(register(&pairs, &o).unwrap_err().to_string().contains("sigma_multiplier"));
        let o = RegistrationOptions { svd_max_iterations: 0, ..Default::default() };
        assert!(register(&pairs, &o).unwrap_err().to_string().contains("svd_max_iterations"));
    }

    #[test]
    fn collinear_and_coincident_points_are_degenerate() {
        let line: Vec<Point3> = (0..5).map(|i| Point3::new(i as Real * 10.0, 2.0 * i as Real, 0.5)).collect();
        let err = register(&pairs_from(&line, &Transform::identity()), &RegistrationOptions::default()).unwrap_err();
        assert!(matches!(err, Error::Degenerate(ref m) if m.contains("scan points") && m.contains("collinear")), "{err}");
        let same = vec![Point3::new(1.0, 2.0, 3.0); 4];
        let mut pairs = pairs_from(&same, &Transform::identity());
        for (i, p) in pairs.iter_mut().enumerate() {
            p.bim.x += i as Real;
            p.bim.y += (i * i) as Real;
        }
        let err = register(&pairs, &RegistrationOptions::default()).unwrap_err();
        assert!(matches!(err, Error::Degenerate(ref m) if m.contains("coincide")), "{err}");
    }

    #[test]
    fn collinear_bim_points_are_degenerate_too() {
        let mut pairs = pairs_from(&tetra(), &Transform::identity());
        for (i, p) in pairs.iter_mut().enumerate() {
            p.bim = Point3::new(i as Real, 0.0, 0.0);
        }
        let err = register(&pairs, &RegistrationOptions::default()).unwrap_err();
        assert!(matches!(err, Error::Degenerate(ref m) if m.contains("BIM points")), "{err}");
    }

    #[test]
    fn arrays_fit_recovers_the_transform_and_names_bad_pairs_by_index() {
        let t = Transform { rotation: rot(Vector3::new(0.3, -1.0, 0.5), 2.0), translation: Vector3::new(7.0, 8.0, -9.0), scale: 1.0 };
        let scan = tetra();
        let bim: Vec<Point3> = scan.iter().map(|p| t.apply(p)).collect();
        let opts = RegistrationOptions::default();
        let fit = register_points(&scan, &bim, None, &opts).unwrap();
        assert!((fit.transform.rotation - t.rotation).abs().max() < 1e-12);
        assert!((fit.transform.translation - t.translation).abs().max() < 1e-11);
        assert_eq!((fit.residual_norms.len(), fit.dof), (5, 9));
        assert!(fit.residual_norms.iter().all(|&r| r < 1e-11));
        let mut bad = bim.clone();
        bad[2].y = Real::NAN;
        let err = register_points(&scan, &bad, None, &opts).unwrap_err().to_string();
        assert!(err.contains("bim coordinates of pair '2'"), "{err}");
        let err = register_points(&scan, &bim, Some(&[1.0, 1.0, 0.0, 1.0, 1.0]), &opts).unwrap_err().to_string();
        assert!(err.contains("weight of pair '2'"), "{err}");
        assert!(register_points(&scan, &bim[..4], None, &opts).unwrap_err().to_string().contains("same length"));
    }

    #[test]
    fn polar_factor_is_the_svd_rotation() {
        let h = Matrix3::new(3.0, 0.2, -0.5, 0.1, 2.0, 0.3, 0.4, -0.2, 1.0);
        let svd = SVD::new(h, true, true);
        let want = svd.v_t.unwrap().transpose() * svd.u.unwrap().transpose();
        assert!((polar_rotation(&h).unwrap() - want).abs().max() < 1e-12);
        // det H < 0: the polar factor is a reflection, left to the SVD.
        assert!(polar_rotation(&-h).is_none());
    }

    #[test]
    fn closed_form_eigenvalues_match_the_iterative_ones() {
        let a = Matrix3::new(4.0, 1.0, -2.0, 1.0, 3.0, 0.5, -2.0, 0.5, 1.0);
        let mut want: Vec<Real> = a.symmetric_eigenvalues().iter().copied().collect();
        want.sort_by(|x, y| y.total_cmp(x));
        let got = symmetric_eigenvalues(&a);
        assert!((0..3).all(|k| (got[k] - want[k]).abs() < 1e-12), "{got:?} vs {want:?}");
        assert_eq!(symmetric_eigenvalues(&(Matrix3::identity() * 2.0)), [2.0; 3]);
    }

    #[test]
    fn order_statistic_and_robust_sigma() {
        assert_eq!(order_statistic(&[3.0, 1.0, 2.0], 1), 2.0);
        assert!((robust_sigma(&[CHI3_MEDIAN; 5]) - 1.0).abs() < 1e-15);
    }
}
