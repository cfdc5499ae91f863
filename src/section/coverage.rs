//! Coverage of a section: the share of the design intrados that has scan
//! data, by **arc length** along the contour — what a user means by
//! "coverage". It is separate from the density criterion of the area
//! integration ([`super::SectionStats::area_coverage`]: 1° bins with at least
//! `min_bin_points` points), which measures slab density, not coverage.
//!
//! # Positions along the contour
//! A point's position is the arc length, counter-clockwise from the start of
//! the contour's first segment, to the point's closest point on the contour
//! (exact on lines and arcs: an arc's length is proportional to its
//! parameter). For the straight-wall arch the contour starts at the foot of
//! the left (`+u`) wall, runs up it, over the crown, down the right wall and
//! back along the floor.
//!
//! # Coverage
//! The contour of length `L` is cut into `n = ⌈L / cell⌉` cells of equal arc
//! length `L / n`. A cell is covered when at least one point's position falls
//! in it; coverage is the covered share `covered / n` of the length, and the
//! largest gap is the longest run of consecutive empty cells (around the
//! closed contour) times `L / n`.

use crate::math::{Point2, Real, Vector2};
use crate::profile::{Contour, Seg};

/// Arc-length positions on a closed contour (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct ContourArc {
    segments: Vec<Seg>,
    /// Arc length at the start of each segment.
    starts: Vec<Real>,
    length: Real,
}

impl ContourArc {
    /// The arc-length parametrisation of `contour`.
    pub fn new(contour: &Contour) -> ContourArc {
        let mut starts = Vec::with_capacity(contour.segments.len());
        let mut length = 0.0;
        for s in &contour.segments {
            starts.push(length);
            length += s.length();
        }
        ContourArc { segments: contour.segments.clone(), starts, length }
    }

    /// The contour's length, metres.
    pub fn length(&self) -> Real {
        self.length
    }

    /// The arc-length position of the closest contour point to `p`, in
    /// `[0, length)` (module doc).
    pub fn position(&self, p: &Point2) -> Real {
        let mut best = (Real::INFINITY, 0.0);
        for (s, start) in self.segments.iter().zip(&self.starts) {
            let (q, t) = s.closest(p);
            let d2 = (p - q).norm_squared();
            if d2 < best.0 {
                best = (d2, start + t * s.length());
            }
        }
        best.1.rem_euclid(self.length.max(Real::MIN_POSITIVE))
    }

    /// The contour point at arc-length position `s` (taken modulo the
    /// length) and the outward unit normal there (the tangent turned
    /// clockwise: the contour is counter-clockwise).
    pub fn at(&self, s: Real) -> (Point2, Vector2) {
        let s = s.rem_euclid(self.length.max(Real::MIN_POSITIVE));
        let i = self.starts.partition_point(|&x| x <= s).saturating_sub(1);
        let seg = &self.segments[i];
        let len = seg.length();
        let t = if len > 0.0 { ((s - self.starts[i]) / len).clamp(0.0, 1.0) } else { 0.0 };
        let tangent = seg.tangent_at(t);
        (seg.point_at(t), Vector2::new(tangent.y, -tangent.x))
    }
}

/// How much of a contour has data (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Covered share of the contour's length, `0..=1`.
    pub fraction: Real,
    /// Longest stretch of contour without data, metres.
    pub largest_gap: Real,
    /// Whether each cell, in arc order from position 0, has data.
    pub cells: Vec<bool>,
    /// Arc length of one cell, metres.
    pub cell_length: Real,
}

/// The coverage of `arc` by points at arc-length `positions`, in cells of
/// about `cell` metres (module doc). A non-positive or non-finite `cell`, or
/// an empty contour, gives no coverage.
pub fn coverage(arc: &ContourArc, positions: impl IntoIterator<Item = Real>, cell: Real) -> Coverage {
    let length = arc.length();
    if !(cell.is_finite() && cell > 0.0 && length > 0.0) {
        return Coverage { fraction: 0.0, largest_gap: length, cells: Vec::new(), cell_length: length };
    }
    let n = (length / cell).ceil().max(1.0) as usize;
    let width = length / n as Real;
    let mut hit = vec![false; n];
    for s in positions {
        if s.is_finite() {
            hit[((s.rem_euclid(length) / width) as usize).min(n - 1)] = true;
        }
    }
    let covered = hit.iter().filter(|&&h| h).count();
    // Longest run of empty cells around the closed contour: walk twice round.
    let (mut run, mut longest) = (0usize, 0usize);
    for k in 0..2 * n {
        if hit[k % n] {
            run = 0;
        } else {
            run += 1;
            longest = longest.max(run);
        }
    }
    Coverage { fraction: covered as Real / n as Real, largest_gap: longest.min(n) as Real * width, cells: hit, cell_length: width }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ArchParams, Profile};
    use std::f64::consts::PI;

    fn arch() -> (ArchParams, ContourArc) {
        let p = ArchParams::PAPER;
        (p, ContourArc::new(&Profile::Arch(p).intrados()))
    }

    #[test]
    fn arch_positions_and_normals_are_closed_form() {
        let (p, arc) = arch();
        let (h, a) = (p.wall_height, p.inner_radius());
        assert!((arc.length() - (2.0 * h + PI * a + 2.0 * a)).abs() < 1e-12);
        // Up the left wall, then the arch: the crown is h + πa/2 along.
        let crown = h + 0.5 * PI * a;
        assert!((arc.position(&Point2::new(0.0, h + a + 0.3)) - crown).abs() < 1e-12);
        assert!((arc.position(&Point2::new(a + 0.01, 0.7)) - 0.7).abs() < 1e-12);
        let (q, n) = arc.at(crown);
        assert!((q - Point2::new(0.0, h + a)).norm() < 1e-12 && (n - Vector2::new(0.0, 1.0)).norm() < 1e-12);
        let (q, n) = arc.at(0.7);
        assert!((q - Point2::new(a, 0.7)).norm() < 1e-12 && (n - Vector2::new(1.0, 0.0)).norm() < 1e-12);
        // 30° from the crown towards the right wall.
        let (q, n) = arc.at(crown + a * PI / 6.0);
        let th = PI / 2.0 + PI / 6.0;
        assert!((q - Point2::new(a * th.cos(), h + a * th.sin())).norm() < 1e-12);
        assert!((n - Vector2::new(th.cos(), th.sin())).norm() < 1e-12);
        // The floor runs back from the right wall's foot: its normal is down.
        let (_, n) = arc.at(arc.length() - 1.0);
        assert!((n - Vector2::new(0.0, -1.0)).norm() < 1e-12);
        assert!((arc.at(arc.length() + 0.7).0 - arc.at(0.7).0).norm() < 1e-12);
    }

    #[test]
    fn coverage_counts_covered_cells_by_length() {
        let (_, arc) = arch();
        let l = arc.length();
        // Points over the first quarter of the contour only.
        let cov = coverage(&arc, (0..1000).map(|k| 0.25 * l * k as Real / 1000.0), 0.1);
        let n = (l / 0.1).ceil();
        let covered = (0.25 * n).ceil();
        assert!((cov.fraction - covered / n).abs() < 1e-12, "{}", cov.fraction);
        assert!((cov.largest_gap - (n - covered) * l / n).abs() < 1e-9);
        // A gap that wraps round the contour's start is one gap.
        let cov = coverage(&arc, (0..1000).map(|k| 0.3 * l + 0.4 * l * k as Real / 1000.0), 0.1);
        assert!((cov.largest_gap - l * (1.0 - cov.fraction)).abs() < 1e-9);
        let none = coverage(&arc, std::iter::empty(), 0.1);
        assert!(none.fraction == 0.0 && (none.largest_gap - l).abs() < 1e-9);
        assert_eq!(coverage(&arc, [1.0], 0.0).fraction, 0.0);
    }
}
