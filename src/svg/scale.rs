//! The deviation colour scale, tied to the tolerance.

use crate::math::Real;
use crate::project::DEFAULT_TOLERANCE;
use crate::{Error, Result};

/// The colour of a deviation on a diverging scale: blue (inward, `−range`)
/// through green (0) to red (outward, `+range`), all visible on white;
/// saturating beyond `±range`.
pub fn deviation_colour(d: Real, range: Real) -> String {
    let t = (d / range).clamp(-1.0, 1.0);
    let mix = |a: [Real; 3], b: [Real; 3], f: Real| [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * f);
    let (blue, green, red) = ([33.0, 64.0, 230.0], [26.0, 152.0, 80.0], [215.0, 25.0, 28.0]);
    let c = if t >= 0.0 { mix(green, red, t) } else { mix(green, blue, -t) };
    format!("#{:02x}{:02x}{:02x}", c[0].round() as u8, c[1].round() as u8, c[2].round() as u8)
}

/// The scale deviations are drawn on, tied to the deviation tolerance:
/// colours run from `−2 × tolerance` (blue, inward) through 0 (green) to
/// `+2 × tolerance` (red, outward) and saturate beyond, so a deviation of
/// the tolerance is half-way to full colour; whiskers are exaggerated by a
/// round factor that draws a full-scale deviation at most a tenth of the
/// lining's size long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviationScale {
    tolerance: Real,
}

impl Default for DeviationScale {
    /// The scale of the default tolerance ([`crate::project::DEFAULT_TOLERANCE`], 10 mm).
    fn default() -> Self {
        DeviationScale { tolerance: DEFAULT_TOLERANCE }
    }
}

impl DeviationScale {
    /// The scale of `tolerance` metres.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `tolerance` is finite and > 0.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::svg::DeviationScale;
    /// let s = DeviationScale::new(0.01).unwrap();
    /// assert_eq!(s.range(), 0.02);
    /// assert_eq!(s.colour(0.05), s.colour(0.02)); // saturates
    /// assert_eq!(s.exaggeration(8.4), 20.0); // 0.02 m × 20 ≤ 0.84 m < 0.02 m × 50
    /// ```
    pub fn new(tolerance: Real) -> Result<DeviationScale> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(Error::invalid("deviation tolerance", tolerance, "must be > 0 metres"));
        }
        Ok(DeviationScale { tolerance })
    }

    /// The tolerance, metres.
    pub fn tolerance(&self) -> Real {
        self.tolerance
    }

    /// Where the colours saturate, `2 × tolerance`, metres.
    pub fn range(&self) -> Real {
        2.0 * self.tolerance
    }

    /// The colour of deviation `d` metres ([`deviation_colour`] over `±range`).
    pub fn colour(&self, d: Real) -> String {
        deviation_colour(d, self.range())
    }

    /// The whisker exaggeration for a drawing of a lining `size` metres
    /// across: the largest factor `m × 10ⁿ`, `m ∈ {1, 2, 5}`, with
    /// `factor × range ≤ size / 10`, and 1 when even that is too long.
    pub fn exaggeration(&self, size: Real) -> Real {
        let raw = 0.1 * size / self.range();
        if !(raw.is_finite() && raw >= 1.0) {
            return 1.0;
        }
        let mag = 10f64.powf(raw.log10().floor());
        [5.0, 2.0, 1.0].iter().map(|m| m * mag).find(|k| *k <= raw * (1.0 + 1e-12)).unwrap_or(mag)
    }
}
