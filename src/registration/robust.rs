//! Outlier-resistant registration: a consensus over minimal subsets of 3 pairs,
//! then the closed-form fit of paper §3.1 (eqs. 1–8) on the pairs that agree.
//!
//! 1. **Consensus.** Every triple of pairs (all of them when there are at most
//!    [`RobustOptions::exhaustive_max_pairs`], else
//!    [`RobustOptions::ransac_iterations`] random triples from a seeded
//!    generator, so runs are reproducible) gives a transform; it is scored by
//!    the median squared residual over *all* pairs (least median of squares,
//!    Rousseeuw 1984), which tolerates up to half the pairs being wrong.
//!    Triples whose scan points are nearly collinear
//!    (`σ2/σ1 <` [`RobustOptions::min_sample_ratio`]) are skipped.
//! 2. **Classification.** With the best transform, `σ_robust = median|r| /
//!    1.538` and a pair is an inlier when `|r| ≤ max(k σ_robust, floor)`
//!    ([`OutlierRule`](super::OutlierRule)).
//! 3. **Refit** on the inliers with weights, re-measure every pair against the
//!    refit, re-classify, and repeat until the inlier set is stable.

use super::{order_statistic, report, robust_sigma, solve, validate_pairs, ControlPair, Registration, RegistrationOptions, Rejection};
use crate::math::{Point3, Real};
use crate::{Error, Result};

/// The most residuals the consensus may evaluate (`pairs × triples`: every
/// triple's transform is scored on every pair). 10⁷ is a second or so and,
/// with the default 1000 random triples, 10 000 pairs, far more than any
/// survey's control points; memory is `O(pairs)` whatever the count.
pub const MAX_CONSENSUS_RESIDUALS: usize = 10_000_000;

/// Options of [`register_robust`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOptions {
    /// Up to this many pairs, every triple is tried (default 12: 220 triples).
    pub exhaustive_max_pairs: usize,
    /// Above it, this many random triples are tried (default 1000; with half
    /// the pairs wrong, 1000 triples miss an all-good one with probability
    /// `(1 − 1/8)^1000 ≈ 1e-58`).
    pub ransac_iterations: usize,
    /// Seed of the random triples (fixed default: results are reproducible).
    pub seed: u64,
    /// Skip triples whose scan points have `σ2/σ1` below this (default 1e-3).
    pub min_sample_ratio: Real,
    /// Cap on refit/re-classify rounds (default 20; it takes 1–3).
    pub max_refits: usize,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            exhaustive_max_pairs: 12,
            ransac_iterations: 1000,
            seed: 0x7475_6e6e_656c_7363,
            min_sample_ratio: 1e-3,
            max_refits: 20,
        }
    }
}

impl RobustOptions {
    fn validate(&self) -> Result<()> {
        if self.ransac_iterations == 0 {
            return Err(Error::invalid("ransac_iterations", 0, "must be ≥ 1"));
        }
        if self.max_refits == 0 {
            return Err(Error::invalid("max_refits", 0, "must be ≥ 1"));
        }
        if !(self.min_sample_ratio.is_finite() && (0.0..1.0).contains(&self.min_sample_ratio)) {
            return Err(Error::invalid("min_sample_ratio", self.min_sample_ratio, "must be finite, ≥ 0 and < 1"));
        }
        Ok(())
    }

    /// Checks that the consensus over `pairs` pairs stays within
    /// [`MAX_CONSENSUS_RESIDUALS`].
    fn check_size(&self, pairs: usize) -> Result<()> {
        let triples = if pairs <= self.exhaustive_max_pairs {
            let n = pairs as u128;
            n.saturating_mul(n.saturating_sub(1)).saturating_mul(n.saturating_sub(2)) / 6
        } else {
            self.ransac_iterations as u128
        };
        let residuals = triples.saturating_mul(pairs as u128);
        if residuals > MAX_CONSENSUS_RESIDUALS as u128 {
            return Err(Error::invalid(
                "number of pairs",
                pairs,
                format!("{pairs} pairs × {triples} triples = {residuals} residuals in the robust consensus, more than the limit of {MAX_CONSENSUS_RESIDUALS} (use fewer control pairs, or the plain fit)"),
            ));
        }
        Ok(())
    }
}

/// Like [`register`](super::register), but rejects gross outliers first and
/// fits on the rest. Rejected pairs are listed in [`Registration::rejected`]
/// with their residual against the final transform and the threshold they
/// broke; their entries in [`Registration::residuals`] have `inlier = false`;
/// RMS, max and σ0 cover the inliers only. With 3 pairs nothing can be
/// rejected, and the plain fit is returned with a warning.
///
/// # Errors
/// As [`register`](super::register), plus [`Error::InvalidParameter`] for a bad
/// [`RobustOptions`] value or more pairs than [`MAX_CONSENSUS_RESIDUALS`] allows, [`Error::Degenerate`] when no triple spans a plane or
/// fewer than 3 pairs agree, and [`Error::NoConvergence`] if the inlier set
/// keeps changing for [`RobustOptions::max_refits`] rounds.
pub fn register_robust(
    pairs: &[ControlPair],
    options: &RegistrationOptions,
    robust: &RobustOptions,
) -> Result<Registration> {
    options.validate()?;
    robust.validate()?;
    validate_pairs(pairs)?;
    robust.check_size(pairs.len())?;
    let n = pairs.len();
    if n == 3 {
        let mut reg = report(pairs, &[true; 3], options)?;
        reg.warnings.push("robust mode needs at least 4 pairs to detect a blunder; all 3 were used".to_string());
        return Ok(reg);
    }
    let mut best = consensus(pairs, options, robust)?;
    let mut inliers = classify(pairs, &best, options).0;
    for _ in 0..robust.max_refits {
        let count = inliers.iter().filter(|&&b| b).count();
        if count < 3 {
            return Err(Error::Degenerate(format!(
                "only {count} of {n} pairs agree within the outlier threshold; no consensus transform"
            )));
        }
        let mut reg = report(pairs, &inliers, options)?;
        best = reg.transform;
        let (next, threshold, sigma) = classify(pairs, &best, options);
        if next == inliers {
            finish(&mut reg, threshold, sigma, options);
            return Ok(reg);
        }
        inliers = next;
    }
    Err(Error::NoConvergence { what: "robust inlier selection".to_string(), iterations: robust.max_refits })
}

/// The transform of the best-scoring triple (least median of squares).
fn consensus(pairs: &[ControlPair], options: &RegistrationOptions, robust: &RobustOptions) -> Result<super::Transform> {
    let n = pairs.len();
    let k = n / 2;
    let mut sq = vec![0.0; n];
    let mut best: Option<(Real, super::Transform)> = None;
    let mut try_triple = |t: [usize; 3]| -> Result<()> {
        let src: [Point3; 3] = t.map(|i| pairs[i].scan);
        let dst: [Point3; 3] = t.map(|i| pairs[i].bim);
        let w: [Real; 3] = t.map(|i| pairs[i].weight);
        let sol = match solve(&src, &dst, |k| w[k], options, robust.min_sample_ratio) {
            Ok(s) => s,
            Err(Error::Degenerate(_)) => return Ok(()),
            Err(e) => return Err(e),
        };
        for (s, p) in sq.iter_mut().zip(pairs) {
            *s = (sol.transform.apply(&p.scan) - p.bim).norm_squared();
        }
        let score = order_statistic(&sq, k);
        if best.as_ref().map_or(true, |(b, _)| score < *b) {
            best = Some((score, sol.transform));
        }
        Ok(())
    };
    if n <= robust.exhaustive_max_pairs {
        for a in 0..n {
            for b in a + 1..n {
                for c in b + 1..n {
                    try_triple([a, b, c])?;
                }
            }
        }
    } else {
        let mut rng = SplitMix64(robust.seed);
        for _ in 0..robust.ransac_iterations {
            let a = rng.below(n);
            let mut b = rng.below(n);
            while b == a {
                b = rng.below(n);
            }
            let mut c = rng.below(n);
            while c == a || c == b {
                c = rng.below(n);
            }
            try_triple([a, b, c])?;
        }
    }
    best.map(|(_, t)| t).ok_or_else(|| {
        Error::Degenerate(format!(
            "no triple of the {n} pairs spans a plane (σ2/σ1 ≥ min_sample_ratio {:.0e}); the pairs are (nearly) collinear",
            robust.min_sample_ratio
        ))
    })
}

/// Inlier flags, threshold and robust σ of every pair against `t`.
fn classify(pairs: &[ControlPair], t: &super::Transform, options: &RegistrationOptions) -> (Vec<bool>, Real, Real) {
    let norms: Vec<Real> = pairs.iter().map(|p| (t.apply(&p.scan) - p.bim).norm()).collect();
    let sigma = robust_sigma(&norms);
    let threshold = options.outlier.threshold(sigma);
    (norms.iter().map(|&r| r <= threshold).collect(), threshold, sigma)
}

/// Records why each outlier was rejected.
fn finish(reg: &mut Registration, threshold: Real, sigma: Real, options: &RegistrationOptions) {
    let n = reg.residuals.len();
    let used = reg.residuals.iter().filter(|r| r.inlier).count();
    reg.rejected = reg
        .residuals
        .iter()
        .filter(|r| !r.inlier)
        .map(|r| Rejection {
            id: r.id.clone(),
            residual: r.norm,
            threshold,
            reason: format!(
                "residual {:.3} m > threshold {:.3} m (max({}·robust σ {:.4} m, {} m)) in the consensus fit on {used} of {n} pairs",
                r.norm, threshold, options.outlier.sigma_multiplier, sigma, options.outlier.min_threshold
            ),
        })
        .collect();
    if !reg.rejected.is_empty() {
        let ids: Vec<&str> = reg.rejected.iter().map(|r| r.id.as_str()).collect();
        reg.warnings.push(format!("rejected {} of {n} pairs as blunders: {}", ids.len(), ids.join(", ")));
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, seedable, well-mixed
/// generator; the robust fit needs reproducibility, not cryptography.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` by Lemire's multiply-shift (bias < n / 2⁶⁴).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector3;

    #[test]
    fn splitmix_is_reproducible_and_in_range() {
        let mut a = SplitMix64(42);
        let mut b = SplitMix64(42);
        for _ in 0..1000 {
            let x = a.below(7);
            assert_eq!(x, b.below(7));
            assert!(x < 7);
        }
        // The reference value of SplitMix64 seeded with 0.
        assert_eq!(SplitMix64(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn a_blunder_among_four_pairs_is_rejected() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(30.0, 0.0, 1.0),
            Point3::new(0.0, 20.0, 2.0),
            Point3::new(15.0, 10.0, 8.0),
        ];
        let mut pairs: Vec<ControlPair> =
            pts.iter().enumerate().map(|(i, p)| ControlPair::new(format!("P{i}"), *p, p + Vector3::new(1.0, 2.0, 3.0))).collect();
        pairs[2].bim.x += 0.4;
        let reg = register_robust(&pairs, &RegistrationOptions::default(), &RobustOptions::default()).unwrap();
        assert_eq!(reg.rejected.len(), 1);
        assert_eq!(reg.rejected[0].id, "P2");
        assert!(reg.rms < 1e-9);
    }

    #[test]
    fn bad_robust_options_are_refused_by_name() {
        let pairs: Vec<ControlPair> = (0..4)
            .map(|i| ControlPair::new(format!("P{i}"), Point3::new(i as Real, (i * i) as Real, (i % 2) as Real), Point3::origin()))
            .collect();
        let r = RobustOptions { max_refits: 0, ..Default::default() };
        let err = register_robust(&pairs, &RegistrationOptions::default(), &r).unwrap_err();
        assert!(err.to_string().contains("max_refits"));
    }
}
