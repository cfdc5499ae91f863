//! Simulated shield-tunnel rings with planted truth, from closed forms, for
//! the ring tests: an independent generator (its own SplitMix64 and
//! Box–Muller), not the library's.

// Each test crate that includes this module uses only part of it.
#![allow(dead_code)]

use std::f64::consts::PI;

/// SplitMix64 with Box–Muller normals.
pub struct Gen(u64);

impl Gen {
    pub fn new(seed: u64) -> Gen {
        Gen(seed ^ 0x5DEE_CE66_D1CE_4E5B)
    }
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// A planted ring: ellipse centre (u, v), full axes, major-axis angle
/// (degrees from +u towards +v).
#[derive(Debug, Clone, Copy)]
pub struct Planted {
    pub cu: f64,
    pub cv: f64,
    pub major: f64,
    pub minor: f64,
    pub angle_deg: f64,
}

impl Planted {
    /// The ellipse's point at crown-based angle `deg` around its own centre
    /// (polar form r(θ) = ab / √((b cos α)² + (a sin α)²)).
    pub fn at(&self, deg: f64) -> (f64, f64) {
        // Crown-based (from +v, positive to +u) to the math angle from +u.
        let theta = (90.0 - deg).to_radians();
        let (a, b) = (self.major / 2.0, self.minor / 2.0);
        let al = theta - self.angle_deg.to_radians();
        let r = a * b / ((b * al.cos()).powi(2) + (a * al.sin()).powi(2)).sqrt();
        (self.cu + r * theta.cos(), self.cv + r * theta.sin())
    }

    /// Its chord through the centre along the direction `theta` (radians from +u).
    pub fn chord(&self, theta: f64) -> f64 {
        let (a, b) = (self.major / 2.0, self.minor / 2.0);
        let al = theta - self.angle_deg.to_radians();
        2.0 * a * b / ((b * al.cos()).powi(2) + (a * al.sin()).powi(2)).sqrt()
    }
}

/// Whether the crown-based angle `deg` is in one of the `gaps` (from, to).
pub fn occluded(deg: f64, gaps: &[(f64, f64)]) -> bool {
    gaps.iter().any(|&(a, b)| deg >= a && deg < b)
}

/// Shortest signed difference of two angles, degrees.
pub fn angle_diff(a: f64, b: f64) -> f64 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}
