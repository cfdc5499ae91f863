//! A warm-started point locator for the per-point pass: the same curve and the
//! same answer as [`Alignment::locate_from`], at a fraction of the cost when
//! consecutive points are near each other (as in any scan).
//!
//! # Method
//! The centreline is re-expressed from the alignment's public accessors: on each
//! piece between piles `i` and `i + 1` the two-point cubic Hermite curve is
//! fixed by `C(s_i)`, `C(s_{i+1})` and the (C¹, hence one-valued) derivatives
//! there, so the power form `a + bτ + cτ² + dτ³`, `τ = (s − s_i)/h`, rebuilt
//! from them is the alignment's own curve. The foot of `P` solves
//! `f(s) = (P − C(s)) · C'(s) = 0` (horizontal components only for the vertical
//! plane); Newton's method `s ← s − f/f'` with `f' = −|C'|² + (P − C) · C''`
//! starts at the hint (the previous point's station) and runs at most
//! [`MAX_STEPS`] steps of at most [`MAX_STEP`] metres; it stops after a step
//! `δ` with `δ² ≤ tolerance` (Newton's next error is about `C δ²`,
//! `C = |f''| / 2|f'|` well under 1 m⁻¹ on road curves). Whenever that does not
//! converge cleanly (no hint, `f' ≥ 0`, a long step, leaving the alignment) the
//! caller falls back to [`Alignment::locate_from`], which brackets the root on
//! its station table. Section coordinates then come from the frame of
//! DESIGN.md: `u = normalize(ẑ × t)`, `v = t × u` (or `ẑ` for the vertical
//! plane).

use crate::alignment::{Alignment, Location, Plane};
use crate::math::{Point3, Real, Vector3};

/// Newton steps before giving up to the bracketing solver.
pub const MAX_STEPS: usize = 8;
/// Longest Newton step accepted, metres.
pub const MAX_STEP: Real = 5.0;

#[derive(Debug, Clone, Copy)]
struct Piece {
    s0: Real,
    inv_h: Real,
    a: Vector3,
    b: Vector3,
    c: Vector3,
    d: Vector3,
}

impl Piece {
    #[inline]
    fn eval(&self, s: Real) -> (Vector3, Vector3, Vector3) {
        let t = (s - self.s0) * self.inv_h;
        let p = self.a + (self.b + (self.c + self.d * t) * t) * t;
        let d1 = (self.b + (self.c * 2.0 + self.d * (3.0 * t)) * t) * self.inv_h;
        let d2 = (self.c * 2.0 + self.d * (6.0 * t)) * (self.inv_h * self.inv_h);
        (p, d1, d2)
    }
}

/// The warm-started locator (module doc).
#[derive(Debug, Clone)]
pub struct FastLocator {
    origin: Vector3,
    pieces: Vec<Piece>,
    start: Real,
    end: Real,
    pieces_per_metre: Real,
    tolerance: Real,
}

impl FastLocator {
    /// Rebuilds `alignment`'s pieces; `tolerance` is the station convergence
    /// tolerance, metres.
    pub fn new(alignment: &Alignment, tolerance: Real) -> FastLocator {
        let origin = alignment.origin().coords;
        let piles = alignment.piles();
        let pieces = piles
            .windows(2)
            .map(|w| {
                let (s0, s1) = (w[0].station, w[1].station);
                let h = s1 - s0;
                let p0 = w[0].point.coords - origin;
                let p1 = w[1].point.coords - origin;
                let m0 = alignment.derivative(s0).unwrap_or_else(|_| (p1 - p0) / h) * h;
                let m1 = alignment.derivative(s1).unwrap_or_else(|_| (p1 - p0) / h) * h;
                Piece { s0, inv_h: 1.0 / h, a: p0, b: m0, c: (p1 - p0) * 3.0 - m0 * 2.0 - m1, d: (p0 - p1) * 2.0 + m0 + m1 }
            })
            .collect();
        let (start, end) = (alignment.start(), alignment.end());
        let pieces_per_metre = (piles.len() - 1) as Real / (end - start);
        FastLocator { origin, pieces, start, end, pieces_per_metre, tolerance }
    }

    #[inline]
    fn piece_index(&self, s: Real, mut k: usize) -> usize {
        let last = self.pieces.len() - 1;
        k = k.min(last);
        while k > 0 && s < self.pieces[k].s0 {
            k -= 1;
        }
        while k < last && s >= self.pieces[k + 1].s0 {
            k += 1;
        }
        k
    }

    /// Locates `p` by Newton from `hint`; `None` means "use the bracketing
    /// solver" (module doc), not that the point is outside.
    #[inline]
    pub fn locate(&self, p: &Point3, plane: Plane, hint: Real) -> Option<Location> {
        if !(self.start..=self.end).contains(&hint) {
            return None;
        }
        let q = p.coords - self.origin;
        let mut s = hint;
        // Start the piece walk at the guess for evenly spaced piles.
        let guess = ((s - self.start) * self.pieces_per_metre) as usize;
        let mut k = self.piece_index(s, guess);
        for _ in 0..MAX_STEPS {
            let (c, d1, d2) = self.pieces[k].eval(s);
            let r = q - c;
            let (f, slope) = match plane {
                Plane::Normal => (r.dot(&d1), -d1.norm_squared() + r.dot(&d2)),
                Plane::Vertical => (r.xy().dot(&d1.xy()), -d1.xy().norm_squared() + r.xy().dot(&d2.xy())),
            };
            if slope.is_nan() || slope >= 0.0 {
                return None;
            }
            let step = f / slope;
            if step.is_nan() || step.abs() > MAX_STEP {
                return None;
            }
            s -= step;
            if !(self.start..=self.end).contains(&s) {
                return None;
            }
            // Newton's error after a step δ is about C·δ² with C = |f''| / 2|f'|,
            // under 1 m⁻¹ for any road curve: once δ² ≤ tolerance the new
            // station is converged and needs no confirming step, and C and C'
            // there follow from a second-order Taylor step (error O(δ³),
            // below 1e-13 m).
            if step * step <= self.tolerance {
                let c = c - d1 * step + d2 * (0.5 * step * step);
                let d1 = d1 - d2 * step;
                let t = d1.try_normalize(1e-300)?;
                let lateral = Vector3::z().cross(&t).try_normalize(1e-12)?;
                let up = match plane {
                    Plane::Normal => t.cross(&lateral),
                    Plane::Vertical => Vector3::z(),
                };
                let r = q - c;
                let (u, v) = (r.dot(&lateral), r.dot(&up));
                return Some(Location { station: s, lateral: u, vertical: v, distance: (u * u + v * v).sqrt() });
            }
            k = self.piece_index(s, k);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;

    #[test]
    fn warm_newton_agrees_with_the_bracketing_solver() {
        let r = 120.0;
        let piles = (0..=12)
            .map(|i| {
                let s = i as Real * 10.0 + (i % 3) as Real;
                Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.04 * s) }
            })
            .collect();
        let a = Alignment::new(piles).unwrap();
        let fast = FastLocator::new(&a, 1e-9);
        for plane in [Plane::Normal, Plane::Vertical] {
            let mut hint = 1.0;
            let mut used = 0;
            for i in 0..5000 {
                let s = 1.0 + i as Real * 0.023;
                let th = i as Real * 0.37;
                let p = a.frame(s, plane).unwrap().to_world(5.0 * th.cos(), 1.5 + 5.0 * th.sin().abs());
                let exact = a.locate(&p, plane).unwrap();
                if let Some(l) = fast.locate(&p, plane, hint) {
                    used += 1;
                    assert!((l.station - exact.station).abs() < 1e-9, "{plane:?} station {} vs {}", l.station, exact.station);
                    assert!((l.lateral - exact.lateral).abs() < 1e-9 && (l.vertical - exact.vertical).abs() < 1e-9);
                }
                hint = exact.station;
            }
            assert!(used > 4900, "{plane:?}: the warm path answered only {used} of 5000");
        }
    }
}
