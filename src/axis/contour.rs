//! The section contour of a slice's points seen from a centre (module doc of
//! [`super`], "Contour"): one radius per angular bin, the lining's, with
//! the clutter in front of it left out.
//!
//! A bin of [`PolarContour::bin_deg`] degrees holds the points whose polar
//! angle about the centre (from `+u` towards `+v`) falls in it. Of those,
//! the points within [`super::AxisOptions::clutter_gap`] of the bin's 90th
//! percentile radius are the lining's (clutter — pipes, vehicles, people —
//! stands in front of it, at smaller radii); of those, the ones within
//! `max(3 × 1.4826 MAD, 2 cm)` of the total-least-squares line (Pearson,
//! *On lines and planes of closest fit*, Phil. Mag. 2(11), 1901) through
//! their outer half (a pipe a few decimetres in front of the wall is
//! trimmed here). The bin's radius is the one on its central ray, so that
//! a wall the ray meets obliquely gives the radius there and not the bin's
//! mean: the median radius of the [`NEAREST`] lining points nearest the ray
//! in angle when the bin holds that many (a corner inside the bin is then
//! no bias), else where their line meets the ray, else their median radius
//! (fewer than 3 points, a line within 17° of the ray, a crossing outside
//! the points' radii). The line (when there is one) also gives the points'
//! residuals ([`PolarContour::residual`]).

use crate::math::{Point2, Real, Vector2};
use crate::profile::{median, Contour};
use nalgebra::Matrix2;

/// Lining points nearest a bin's central ray whose median radius is the
/// bin's (module doc).
pub const NEAREST: usize = 9;

/// A bin's lining line: a point on it and its unit normal.
type Line = (Point2, Vector2);

/// The contour of a slice's points about a centre, one radius per bin.
#[derive(Debug, Clone, PartialEq)]
pub struct PolarContour {
    /// The centre the angles are taken at.
    pub centre: Point2,
    /// Bin width, degrees (360 / bin count).
    pub bin_deg: Real,
    /// Radius per bin (bin `k` covers polar angles `[k, k+1)·bin_deg`);
    /// `None` for a bin with no lining point.
    pub radii: Vec<Option<Real>>,
    lines: Vec<Option<Line>>,
}

impl PolarContour {
    /// The contour of `points` about `centre` in bins of about `bin_deg`
    /// degrees, clutter more than `clutter_gap` in front of the lining left
    /// out (module doc).
    pub fn of(points: &[Point2], centre: Point2, bin_deg: Real, clutter_gap: Real) -> PolarContour {
        let n = bins(bin_deg);
        let bin_deg = 360.0 / n as Real;
        let mut members: Vec<Vec<(Real, Point2)>> = vec![Vec::new(); n];
        for p in points {
            let d = p - centre;
            let r = d.norm();
            if r > 0.0 && r.is_finite() {
                members[bin_of(d, n)].push((r, *p));
            }
        }
        let mut radii = Vec::with_capacity(n);
        let mut lines = Vec::with_capacity(n);
        for (k, m) in members.iter_mut().enumerate() {
            let (r, line) = bin_radius(m, centre, ray(k, bin_deg), clutter_gap);
            radii.push(r);
            lines.push(line);
        }
        PolarContour { centre, bin_deg, radii, lines }
    }

    /// The contour of the given per-bin radii (bins of `360° / radii.len()`)
    /// about `centre`, with no lining lines.
    pub fn from_radii(centre: Point2, radii: Vec<Option<Real>>) -> PolarContour {
        let n = radii.len().max(1);
        PolarContour { centre, bin_deg: 360.0 / n as Real, lines: vec![None; radii.len()], radii }
    }

    /// 360° minus the widest run of empty bins (cyclic), degrees.
    pub fn coverage_deg(&self) -> Real {
        let n = self.radii.len();
        if self.radii.iter().all(Option::is_none) {
            return 0.0;
        }
        let (mut widest, mut run) = (0usize, 0usize);
        for k in 0..2 * n {
            if self.radii[k % n].is_none() {
                run += 1;
                widest = widest.max(run.min(n));
            } else {
                run = 0;
            }
        }
        360.0 - widest as Real * self.bin_deg
    }

    /// Every bin's radius, the empty bins' interpolated linearly in angle
    /// between the nearest filled bins either side; `None` when every bin is
    /// empty.
    pub fn filled(&self) -> Option<Vec<Real>> {
        fill(&self.radii)
    }

    /// The contour's vertices for `radii` (one per bin, on the bins' central
    /// rays), counter-clockwise.
    pub fn vertices(&self, radii: &[Real]) -> Vec<Point2> {
        radii.iter().enumerate().map(|(k, r)| self.centre + ray(k, self.bin_deg) * *r).collect()
    }

    /// The signed distance of `p` from its bin's lining (its line, else its
    /// radius; positive outward), `None` in an empty bin.
    pub fn residual(&self, p: &Point2) -> Option<Real> {
        let d = p - self.centre;
        let k = bin_of(d, self.radii.len());
        match (self.lines[k], self.radii[k]) {
            (Some((m, nrm)), _) => Some((p - m).dot(&nrm)),
            (None, Some(r)) => Some(d.norm() - r),
            _ => None,
        }
    }

    /// The area centroid of the filled contour, `None` when every bin is
    /// empty or the contour has no area.
    pub fn centroid(&self) -> Option<Point2> {
        let v = self.vertices(&self.filled()?);
        let c = Contour::polygon(&v);
        (c.area() > 0.0).then(|| c.centroid())
    }
}

/// The number of bins of about `bin_deg` degrees (at least 8).
pub fn bins(bin_deg: Real) -> usize {
    ((360.0 / bin_deg).round() as usize).clamp(8, 36_000)
}

/// The bin of direction `d` among `n`.
fn bin_of(d: Vector2, n: usize) -> usize {
    let a = d.y.atan2(d.x).to_degrees().rem_euclid(360.0);
    ((a / 360.0 * n as Real) as usize).min(n - 1)
}

/// The central ray of bin `k`.
fn ray(k: usize, bin_deg: Real) -> Vector2 {
    let a = ((k as Real + 0.5) * bin_deg).to_radians();
    Vector2::new(a.cos(), a.sin())
}

/// One bin's radius and line (module doc).
fn bin_radius(m: &mut [(Real, Point2)], centre: Point2, dir: Vector2, gap: Real) -> (Option<Real>, Option<Line>) {
    if m.is_empty() {
        return (None, None);
    }
    let q = ((m.len() as Real - 1.0) * 0.9).round() as usize;
    m.select_nth_unstable_by(q, |a, b| a.0.total_cmp(&b.0));
    let hi = m[q].0;
    let mut kept: Vec<(Real, Point2)> = m.iter().copied().filter(|(r, _)| *r >= hi - gap).collect();
    let mut radii: Vec<Real> = kept.iter().map(|k| k.0).collect();
    let med = median(&mut radii).unwrap_or(hi);
    // The lining's line: through the outer half (clutter stands in front),
    // then through every point near it.
    let outer: Vec<Point2> = kept.iter().filter(|(r, _)| *r >= med).map(|k| k.1).collect();
    let mut line = tls(&outer, dir);
    if let Some((m0, n)) = line {
        let mut d: Vec<Real> = kept.iter().map(|(_, p)| (p - m0).dot(&n).abs()).collect();
        let cut = (3.0 * 1.4826 * median(&mut d).unwrap_or(0.0)).max(TRIM);
        kept.retain(|(_, p)| (p - m0).dot(&n).abs() <= cut);
        let pts: Vec<Point2> = kept.iter().map(|k| k.1).collect();
        line = tls(&pts, dir).or(line);
    }
    if kept.len() >= NEAREST {
        let mut by_angle: Vec<(Real, Real)> = kept.iter().map(|(r, p)| (-(p - centre).normalize().dot(&dir), *r)).collect();
        by_angle.select_nth_unstable_by(NEAREST - 1, |a, b| a.0.total_cmp(&b.0));
        let mut r: Vec<Real> = by_angle[..NEAREST].iter().map(|a| a.1).collect();
        return (median(&mut r), line);
    }
    let (lo, top) = kept.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, top), k| (lo.min(k.0), top.max(k.0)));
    if let Some((m0, n)) = line {
        let t = n.dot(&(m0 - centre)) / n.dot(&dir);
        if t > 0.0 && t >= lo - 0.05 && t <= top + 0.05 {
            return (Some(t), line);
        }
    }
    (Some(med), None)
}

/// The least distance from a bin's lining line of a point trimmed as
/// clutter, metres (module doc).
const TRIM: Real = 0.02;

/// The total-least-squares line through `pts` (at least 3), its normal
/// towards `dir`; `None` when it runs within 17° of the ray (it could not
/// cross it well).
fn tls(pts: &[Point2], dir: Vector2) -> Option<Line> {
    if pts.len() < 3 {
        return None;
    }
    let mean = pts.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / pts.len() as Real;
    let cov = pts.iter().fold(Matrix2::zeros(), |a, p| {
        let d = p.coords - mean;
        a + d * d.transpose()
    });
    let e = cov.symmetric_eigen();
    let i = if e.eigenvalues[0] <= e.eigenvalues[1] { 0 } else { 1 };
    let nrm: Vector2 = e.eigenvectors.column(i).into_owned();
    let nrm = if nrm.dot(&dir) < 0.0 { -nrm } else { nrm };
    (nrm.dot(&dir) > 0.3).then(|| (Point2::from(mean), nrm))
}

/// `radii` with the empty bins interpolated cyclically (module doc of
/// [`PolarContour::filled`]).
pub fn fill(radii: &[Option<Real>]) -> Option<Vec<Real>> {
    let n = radii.len();
    let known: Vec<usize> = (0..n).filter(|&k| radii[k].is_some()).collect();
    let first = *known.first()?;
    let mut out = vec![0.0; n];
    for (j, &k) in known.iter().enumerate() {
        let next = known.get(j + 1).copied().unwrap_or(first + n);
        let (r0, r1) = (radii[k].unwrap_or(0.0), radii[next % n].unwrap_or(0.0));
        for i in k..next {
            let t = (i - k) as Real / (next - k) as Real;
            out[i % n] = r0 + (r1 - r0) * t;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_with_clutter_and_a_gap_has_its_radius_and_centre() {
        let c = Point2::new(0.3, -0.2);
        let mut pts: Vec<Point2> =
            (0..3600).map(|k| (k as Real * 0.1).to_radians()).filter(|a| !(1.0..1.6).contains(a)).map(|a| c + Vector2::new(a.cos(), a.sin()) * 3.0).collect();
        // Clutter half a metre in front of the lining.
        pts.extend((0..50).map(|k| c + Vector2::new(2.5, 0.0) + Vector2::new(0.0, k as Real * 0.001)));
        let pc = PolarContour::of(&pts, Point2::new(0.0, 0.0), 2.0, 0.3);
        assert!(pc.coverage_deg() > 320.0 && pc.coverage_deg() < 330.0, "{}", pc.coverage_deg());
        let pc = PolarContour::of(&pts, c, 2.0, 0.3);
        for r in pc.radii.iter().flatten() {
            assert!((r - 3.0).abs() < 2e-3, "{r}");
        }
        let g = pc.centroid().unwrap();
        assert!((g - c).norm() < 0.02, "{g}");
    }

    #[test]
    fn fill_interpolates_cyclically() {
        let f = fill(&[Some(1.0), None, Some(3.0), None]).unwrap();
        assert_eq!(f, vec![1.0, 2.0, 3.0, 2.0]);
        assert!(fill(&[None, None]).is_none());
    }
}
