//! Deviations drawn as exaggerated whiskers along the design normal:
//! per-bin medians of the points around the contour.

use crate::math::{Point2, Real, Vector2};
use crate::profile::{median, Profile};
use crate::section::coverage::ContourArc;

/// One whisker of a section drawing: the median deviation of the scan points
/// in one bin of the design intrados, drawn from the contour along its
/// outward normal (survey section plots' "deviation whiskers").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Whisker {
    /// Index of the bin along the contour.
    pub bin: usize,
    /// Arc-length position of the bin's middle along the design intrados
    /// ([`ContourArc`]), metres.
    pub arc: Real,
    /// The design intrados point at the bin's middle.
    pub foot: Point2,
    /// The outward unit normal there.
    pub normal: Vector2,
    /// Median deviation of the bin's points, metres (positive outside).
    pub median: Real,
    /// Points in the bin.
    pub count: usize,
}

impl Whisker {
    /// The tip with deviations exaggerated `k` times: `foot + k · median · normal`.
    pub fn tip(&self, k: Real) -> Point2 {
        self.foot + self.normal * (k * self.median)
    }
}

/// The whiskers of scan `points` (with their deviations) over `n` equal
/// bins of the design intrados of `profile`, by arc length from the
/// contour's start ([`ContourArc`]): each point goes to the bin of its
/// arc-length position; points with a non-finite deviation or
/// `|deviation| > band` are left out. Bins without points give no whisker;
/// the rest come in bin order. `n = 0` gives none.
pub fn whiskers(profile: &Profile, points: &[(Point2, Real)], band: Real, n: usize) -> Vec<Whisker> {
    let arc = ContourArc::new(&profile.intrados());
    if n == 0 || arc.length() <= 0.0 {
        return Vec::new();
    }
    let width = arc.length() / n as Real;
    let mut bins: Vec<Vec<Real>> = vec![Vec::new(); n];
    for (p, d) in points.iter().filter(|(_, d)| d.is_finite() && d.abs() <= band) {
        bins[((arc.position(p) / width) as usize).min(n - 1)].push(*d);
    }
    bins.iter_mut()
        .enumerate()
        .filter_map(|(k, ds)| {
            let count = ds.len();
            let median = median(ds)?;
            let s = (k as Real + 0.5) * width;
            let (foot, normal) = arc.at(s);
            Some(Whisker { bin: k, arc: s, foot, normal, median, count })
        })
        .collect()
}
