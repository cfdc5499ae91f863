//! Per-section statistics of scan-vs-design deviation.
//!
//! Only points whose deviation lies within a band around the design intrados
//! (`|deviation| ≤ band`, default 0.5 m) are counted, so the mountain surface
//! and scanner clutter in the slab do not pollute the numbers; the count left
//! out is reported.
//!
//! # Angles and the centre
//! Angles are measured about the profile's **centre** `c` — the template's arch
//! centre `(0, h)`, or a drawn profile's intrados centroid — counter-clockwise
//! from `+u` (degrees, `[0, 360)`): 0° is the left springing, 90° the crown,
//! 180° the right springing, 270° the floor.
//!
//! # Over/underbreak areas
//! The area between the measured and the design contours, by polar
//! integration about `c`: the circle is split into bins of
//! [`StatsOptions::area_bin_deg`]. In each bin holding at least
//! [`StatsOptions::min_bin_points`] counted points, the measured offset `δ` is
//! the **median** of the points' radial offsets `ρ_p − r_d(θ_p)` (`r_d(θ)` the
//! design intrados' distance from `c` along the ray at `θ`), and the bin
//! contributes `½((r_d + δ)² − r_d²) Δθ` with `r_d` at the bin's middle angle —
//! the exact area between two arcs of radii `r_d` and `r_d + δ` (`r_d` is
//! computed exactly on the contour's lines and arcs). Positive
//! contributions sum to the overbreak area, negative ones (as a positive
//! number) to the underbreak area. Bins without enough points contribute
//! nothing; `area_coverage` is the fraction of the circle whose bins were
//! dense enough — a density criterion, not coverage. The method assumes the
//! design intrados is star-shaped about `c` (true of the template and of
//! road-tunnel profiles).
//!
//! # Coverage
//! `coverage` is the share of the design intrados, by arc length, with at
//! least one counted point in each [`StatsOptions::coverage_cell`] of it, and
//! `largest_gap` the longest stretch without data ([`super::coverage`]).

use super::Section;
use crate::math::{Point2, Real, Vector2};
use crate::profile::{Profile, Seg};
use serde::Serialize;
use std::f64::consts::PI;

/// Options of the statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatsOptions {
    /// Half-width of the band around the intrados of the counted points, metres.
    pub band: Real,
    /// Width of the reported angular sectors, degrees (default 10).
    pub sector_deg: Real,
    /// Width of the angular bins of the area integration, degrees (default 1).
    pub area_bin_deg: Real,
    /// Fewest points an area bin needs to count (default 3).
    pub min_bin_points: usize,
    /// Half-height of the strip at springing height used for the clear width,
    /// and half-width of the strip at the crown, metres (default 0.1).
    pub strip: Real,
    /// Arc length of the contour cells of the coverage, metres (default 0.1).
    pub coverage_cell: Real,
}

impl Default for StatsOptions {
    fn default() -> Self {
        StatsOptions { band: 0.5, sector_deg: 10.0, area_bin_deg: 1.0, min_bin_points: 3, strip: 0.1, coverage_cell: 0.1 }
    }
}

impl StatsOptions {
    /// Checks every option is finite and positive.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming the option.
    pub fn validate(&self) -> crate::Result<()> {
        for (name, v) in [("band", self.band), ("sector", self.sector_deg), ("area bin", self.area_bin_deg), ("strip", self.strip), ("coverage cell", self.coverage_cell)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::Error::invalid(name, v, "must be > 0"));
            }
        }
        if self.sector_deg > 360.0 || self.area_bin_deg > 360.0 {
            return Err(crate::Error::invalid("sector", self.sector_deg.max(self.area_bin_deg), "must be ≤ 360 degrees"));
        }
        Ok(())
    }
}

/// Deviation statistics of one angular sector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectorStats {
    /// Start angle, degrees.
    pub from_deg: Real,
    /// End angle, degrees.
    pub to_deg: Real,
    /// Counted points in the sector.
    pub count: usize,
    /// Mean deviation, metres (`None` without points).
    pub mean: Option<Real>,
    /// Largest deviation, metres.
    pub max: Option<Real>,
    /// Smallest deviation, metres.
    pub min: Option<Real>,
}

/// Statistics of one section (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionStats {
    /// Station, metres.
    pub station: Real,
    /// All points in the slab (including those left out).
    pub slab_points: usize,
    /// Points within the band: the ones counted.
    pub points: usize,
    /// Points in the slab outside the band (mountain, clutter), not counted.
    pub left_out: usize,
    /// Mean deviation, metres.
    pub mean: Option<Real>,
    /// Root mean square deviation, metres.
    pub rms: Option<Real>,
    /// Largest outward deviation, `max(0, max deviation)`, metres.
    pub max_outward: Option<Real>,
    /// Largest inward deviation, `min(0, min deviation)` (≤ 0), metres.
    pub max_inward: Option<Real>,
    /// Area outside the design intrados, m².
    pub overbreak_area: Real,
    /// Area inside the design intrados, m² (positive).
    pub underbreak_area: Real,
    /// Fraction of the full circle whose bins were dense enough for the areas
    /// (density criterion, module doc).
    pub area_coverage: Real,
    /// Share of the design intrados, by arc length, with data (module doc).
    pub coverage: Real,
    /// Longest stretch of the design intrados without data, metres.
    pub largest_gap: Real,
    /// Measured clear width at springing height (median wall positions), metres.
    pub clear_width: Option<Real>,
    /// Design clear width at springing height, metres.
    pub design_clear_width: Option<Real>,
    /// Measured crown height (`v` of the intrados at the crown), metres.
    pub crown_height: Option<Real>,
    /// Design crown height, metres.
    pub design_crown_height: Option<Real>,
    /// The centre angles are measured about, `(u, v)`.
    pub centre: [Real; 2],
    /// Per-sector deviations.
    pub sectors: Vec<SectorStats>,
}

/// The centre of the angular statistics (module doc).
pub fn profile_centre(p: &Profile) -> Point2 {
    match p {
        Profile::Arch(a) => Point2::new(0.0, a.wall_height),
        Profile::Polyline(_) => {
            let pts = p.intrados().points(1e-3);
            polygon_centroid(&pts)
        }
    }
}

fn polygon_centroid(pts: &[Point2]) -> Point2 {
    let n = pts.len();
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (pts[i], pts[(i + 1) % n]);
        let cross = p.x * q.y - q.x * p.y;
        a += cross;
        cx += (p.x + q.x) * cross;
        cy += (p.y + q.y) * cross;
    }
    if a.abs() < 1e-300 {
        return pts.first().copied().unwrap_or_else(Point2::origin);
    }
    Point2::new(cx / (3.0 * a), cy / (3.0 * a))
}

/// Distances of the design intrados from a centre along rays, exact on the
/// contour's lines and arcs.
#[derive(Debug, Clone)]
pub struct RadialDesign {
    centre: Point2,
    segments: Vec<Seg>,
}

impl RadialDesign {
    /// The intrados of `p` about `centre`.
    pub fn new(p: &Profile, centre: Point2) -> RadialDesign {
        RadialDesign { centre, segments: p.intrados().segments }
    }

    /// The farthest crossing of the ray at angle `theta` (radians) with the
    /// contour, or `None` if it misses.
    pub fn radius(&self, theta: Real) -> Option<Real> {
        let d = Vector2::new(theta.cos(), theta.sin());
        let o = self.centre;
        let mut best: Option<Real> = None;
        let mut keep = |t: Real| {
            if t >= 0.0 {
                best = Some(best.map_or(t, |b: Real| b.max(t)));
            }
        };
        for seg in &self.segments {
            match *seg {
                Seg::Line { a, b } => {
                    // o + t·d = a + σ·(b − a), σ ∈ [0, 1] (Cramer's rule).
                    let e = b - a;
                    let den = e.x * d.y - e.y * d.x;
                    if den.abs() < 1e-300 {
                        continue;
                    }
                    let m = a - o;
                    let t = (e.x * m.y - e.y * m.x) / den;
                    let sigma = (d.x * m.y - d.y * m.x) / den;
                    if (-1e-12..=1.0 + 1e-12).contains(&sigma) {
                        keep(t);
                    }
                }
                Seg::Arc { center, radius, start, sweep } => {
                    // |o + t·d − centre|² = r²: t = −β ± √(β² − |m|² + r²), β = m·d.
                    let m = o - center;
                    let beta = m.dot(&d);
                    let disc = beta * beta - m.norm_squared() + radius * radius;
                    if disc < 0.0 {
                        continue;
                    }
                    for t in [-beta - disc.sqrt(), -beta + disc.sqrt()] {
                        let q = m + d * t;
                        let rel = ((q.y.atan2(q.x) - start) * sweep.signum()).rem_euclid(2.0 * PI);
                        if rel <= sweep.abs() + 1e-12 || rel >= 2.0 * PI - 1e-12 {
                            keep(t);
                        }
                    }
                }
            }
        }
        best
    }
}

pub(crate) fn median(v: &mut [Real]) -> Option<Real> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(Real::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

/// Statistics of `section` (module doc).
pub fn section_stats(section: &Section, opts: &StatsOptions) -> SectionStats {
    let c = profile_centre(&section.profile);
    let radial = RadialDesign::new(&section.profile, c);
    let counted: Vec<(Point2, Real)> = section
        .points
        .iter()
        .zip(&section.deviations)
        .filter(|(_, d)| d.abs() <= opts.band)
        .map(|(p, &d)| (Point2::new(p.u, p.v), d))
        .collect();
    let n = counted.len();
    let (mean, rms, max_out, max_in) = if n == 0 {
        (None, None, None, None)
    } else {
        let sum: Real = counted.iter().map(|(_, d)| d).sum();
        let sq: Real = counted.iter().map(|(_, d)| d * d).sum();
        let hi = counted.iter().map(|(_, d)| *d).fold(Real::NEG_INFINITY, Real::max);
        let lo = counted.iter().map(|(_, d)| *d).fold(Real::INFINITY, Real::min);
        (Some(sum / n as Real), Some((sq / n as Real).sqrt()), Some(hi.max(0.0)), Some(lo.min(0.0)))
    };
    let angle = |p: &Point2| (p.y - c.y).atan2(p.x - c.x).rem_euclid(2.0 * PI);

    // Sectors.
    let n_sec = (360.0 / opts.sector_deg).ceil().max(1.0) as usize;
    let mut sec: Vec<Vec<Real>> = vec![Vec::new(); n_sec];
    for (p, d) in &counted {
        let k = ((angle(p).to_degrees() / opts.sector_deg) as usize).min(n_sec - 1);
        sec[k].push(*d);
    }
    let sectors = sec
        .iter()
        .enumerate()
        .map(|(k, ds)| SectorStats {
            from_deg: k as Real * opts.sector_deg,
            to_deg: ((k + 1) as Real * opts.sector_deg).min(360.0),
            count: ds.len(),
            mean: (!ds.is_empty()).then(|| ds.iter().sum::<Real>() / ds.len() as Real),
            max: ds.iter().copied().reduce(Real::max),
            min: ds.iter().copied().reduce(Real::min),
        })
        .collect();

    // Areas by polar integration.
    let n_bins = (360.0 / opts.area_bin_deg).ceil().max(1.0) as usize;
    let dtheta = 2.0 * PI / n_bins as Real;
    let mut bins: Vec<Vec<Real>> = vec![Vec::new(); n_bins];
    for (p, _) in &counted {
        let th = angle(p);
        if let Some(rd) = radial.radius(th) {
            let k = ((th / dtheta) as usize).min(n_bins - 1);
            bins[k].push((p - c).norm() - rd);
        }
    }
    let (mut over, mut under, mut covered) = (0.0, 0.0, 0usize);
    for (k, offsets) in bins.iter_mut().enumerate() {
        if offsets.len() < opts.min_bin_points.max(1) {
            continue;
        }
        let (Some(delta), Some(rd)) = (median(offsets), radial.radius((k as Real + 0.5) * dtheta)) else { continue };
        covered += 1;
        let a = 0.5 * ((rd + delta).powi(2) - rd * rd) * dtheta;
        if a >= 0.0 {
            over += a;
        } else {
            under -= a;
        }
    }

    // Clear width at springing height and crown height.
    let mut left: Vec<Real> = counted.iter().filter(|(p, _)| (p.y - c.y).abs() <= opts.strip && p.x > c.x).map(|(p, _)| p.x).collect();
    let mut right: Vec<Real> = counted.iter().filter(|(p, _)| (p.y - c.y).abs() <= opts.strip && p.x < c.x).map(|(p, _)| p.x).collect();
    let mut crown: Vec<Real> = counted.iter().filter(|(p, _)| (p.x - c.x).abs() <= opts.strip && p.y > c.y).map(|(p, _)| p.y).collect();
    let clear_width = match (median(&mut left), median(&mut right)) {
        (Some(l), Some(r)) => Some(l - r),
        _ => None,
    };
    let design_clear_width = match (radial.radius(0.0), radial.radius(PI)) {
        (Some(a), Some(b)) => Some(a + b),
        _ => None,
    };
    let arc = super::coverage::ContourArc::new(&section.profile.intrados());
    let cover = super::coverage::coverage(&arc, counted.iter().map(|(p, _)| arc.position(p)), opts.coverage_cell);
    SectionStats {
        station: section.station(),
        slab_points: section.points.len(),
        points: n,
        left_out: section.points.len() - n,
        mean,
        rms,
        max_outward: max_out,
        max_inward: max_in,
        overbreak_area: over,
        underbreak_area: under,
        area_coverage: covered as Real / n_bins as Real,
        coverage: cover.fraction,
        largest_gap: cover.largest_gap,
        clear_width,
        design_clear_width,
        crown_height: median(&mut crown),
        design_crown_height: radial.radius(PI / 2.0).map(|r| c.y + r),
        centre: [c.x, c.y],
        sectors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ArchParams;

    #[test]
    fn radial_design_of_the_template_is_closed_form() {
        let p = Profile::Arch(ArchParams::PAPER);
        let r = RadialDesign::new(&p, profile_centre(&p));
        let a = ArchParams::PAPER.inner_radius();
        assert!((r.radius(PI / 3.0).unwrap() - a).abs() < 1e-12);
        // Below the springing line the ray meets the wall u = a at a / cos θ.
        let th = -0.2;
        assert!((r.radius(th).unwrap() - a / th.cos()).abs() < 1e-9);
        // Straight down it meets the floor at h.
        assert!((r.radius(1.5 * PI).unwrap() - 1.56).abs() < 1e-9);
    }

    #[test]
    fn centroid_of_a_square() {
        let c = polygon_centroid(&[Point2::new(0., 0.), Point2::new(2., 0.), Point2::new(2., 2.), Point2::new(0., 2.)]);
        assert!((c - Point2::new(1.0, 1.0)).norm() < 1e-12);
    }
}
