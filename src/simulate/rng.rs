//! Deterministic random numbers for the simulator: SplitMix64 (Steele, Lea &
//! Flood, *Fast splittable pseudorandom number generators*, OOPSLA 2014) and
//! Gaussian deviates by the Box–Muller transform (Box & Muller, 1958).
//!
//! Every random quantity of a simulation is drawn from its own stream,
//! `Rng::stream(seed, kind, index)`, so a value depends only on the seed and
//! on what it is for (the range noise of ray 12 345 of setup 7), never on the
//! order in which threads run or on the other options.

use crate::math::Real;
use std::f64::consts::TAU;

/// The SplitMix64 increment (the golden-ratio constant `⌊2⁶⁴/φ⌋`, odd).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The SplitMix64 output function (a 64-bit finaliser: bijective mixing).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A SplitMix64 generator.
#[derive(Debug, Clone)]
pub(crate) struct Rng {
    state: u64,
}

impl Rng {
    /// The generator for stream `(kind, index)` under `seed`.
    pub(crate) fn stream(seed: u64, kind: u64, index: u64) -> Self {
        let state = mix(mix(seed ^ mix(kind.wrapping_mul(GAMMA))) ^ index.wrapping_mul(GAMMA).rotate_left(17));
        Rng { state }
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`, 53 bits.
    pub(crate) fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }

    /// A standard normal deviate (Box–Muller, cosine branch):
    /// `√(−2 ln u₁) · cos(2π u₂)` with `u₁ ∈ (0, 1]`.
    pub(crate) fn normal(&mut self) -> Real {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_have_zero_mean_and_unit_variance() {
        let mut r = Rng::stream(1, 2, 3);
        let n = 200_000;
        let xs: Vec<Real> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<Real>() / n as Real;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1) as Real;
        // Standard errors: 1/√n ≈ 0.0022 for the mean, √(2/n) ≈ 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        let within = xs.iter().filter(|x| x.abs() < 1.0).count() as Real / n as Real;
        assert!((within - 0.682_689).abs() < 0.005, "P(|x|<1) = {within}");
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = { let mut r = Rng::stream(7, 1, 0); (0..4).map(|_| r.next_u64()).collect() };
        let b: Vec<u64> = { let mut r = Rng::stream(7, 1, 0); (0..4).map(|_| r.next_u64()).collect() };
        let c: Vec<u64> = { let mut r = Rng::stream(7, 1, 1); (0..4).map(|_| r.next_u64()).collect() };
        let d: Vec<u64> = { let mut r = Rng::stream(8, 1, 0); (0..4).map(|_| r.next_u64()).collect() };
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}
