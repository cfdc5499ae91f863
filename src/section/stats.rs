//! Per-section statistics of scan-vs-design deviation.
//!
//! Only points whose deviation lies within a band around the design intrados
//! (`|deviation| ≤ band`, default 0.5 m) are counted, so the mountain surface
//! and scanner clutter in the slab do not pollute the numbers; the count left
//! out is reported. For a circle profile with a track bed the points of the
//! bed zone ([`Profile::in_track_bed`](crate::profile::Profile::in_track_bed):
//! below the bed's height plus [`TRACK_BED_MARGIN`](crate::profile::TRACK_BED_MARGIN))
//! are left out too, whatever their deviation: the bed, rails and sleepers
//! are not lining (the lining below the bed is buried under it).
//!
//! # Angles and the centre
//! Angles follow the one convention around the profile
//! ([`crate::profile`]): about the profile's centre `c` (the template's arch
//! centre `(0, h)`, a drawn profile's intrados centroid, a circle's centre),
//! degrees from the crown, positive to the left: 0° the crown, +90° the left
//! springing, −90° the right one, ±180° the floor. Sectors are `[from_deg, to_deg)` bins
//! starting at −180°.
//!
//! # Over/underbreak areas
//! The area between the measured and the design contours, by polar
//! integration about `c`: the circle is split into bins of
//! [`StatsOptions::area_bin_deg`]. In each bin holding at least
//! [`StatsOptions::min_bin_points`] counted points, the measured offset `δ` is
//! the **median** of the points' radial offsets `ρ_p − r_d(θ_p)` (`r_d(θ)` the
//! design intrados' distance from `c` along the ray at `θ`,
//! [`Radial::radius`]), and the bin
//! contributes `½((r_d + δ)² − r_d²) Δθ` with `r_d` at the bin's middle angle —
//! the exact area between two arcs of radii `r_d` and `r_d + δ`. Positive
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
//!
//! # Sizes
//! Every option that multiplies into memory is bounded before anything is
//! allocated ([`StatsOptions::validate`], [`StatsOptions::check_sections`]):
//! at most [`MAX_SECTORS`] sectors and [`MAX_AREA_BINS`] area bins a
//! section, coverage cells of at least [`MIN_COVERAGE_CELL`], and at most
//! [`MAX_SECTOR_ROWS`] sectors over all the sections of one call.

use super::Section;
use crate::math::{Point2, Real};
use crate::profile::{median, Radial};
use serde::Serialize;

/// The most sectors a section is split into (sectors of at least 0.1°):
/// finer than any lining inspection reads, and `sectors × sections` stays
/// within [`MAX_SECTOR_ROWS`] for thousands of sections.
pub const MAX_SECTORS: usize = 3600;
/// The most area bins a section is integrated over (bins of at least
/// 0.01°); the bins are per section and thread, freed after it.
pub const MAX_AREA_BINS: usize = 36_000;
/// The finest coverage cell, metres: a millimetre, the order of a scan's
/// noise; a 6 km contour (the largest plausible profile) is then 6·10⁶ cells.
pub const MIN_COVERAGE_CELL: Real = 1e-3;
/// The most sector rows (`sectors × sections`) the statistics of one call may
/// hold: every row is a JSON object and a CSV line of the summary; 10⁶ rows
/// (36 sectors at 27 777 sections, 3600 at 277) peak at about 0.9 GB
/// (`section`, measured), and the default 36 sectors at
/// [`MAX_DRAWN_SECTIONS`](super::stations::MAX_DRAWN_SECTIONS) fit.
pub const MAX_SECTOR_ROWS: usize = 1_000_000;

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

/// The default half-width of the band around the design intrados within
/// which points are counted by the statistics, metres (DESIGN.md, "What a
/// section holds"): the lining's deformation and the scan's noise are well
/// inside it, the mountain and the clutter outside. Every command, the
/// project file, the pass ([`crate::scan::Stages::band`]) and monitoring
/// take it from here.
pub const DEFAULT_BAND: Real = 0.5;

impl Default for StatsOptions {
    fn default() -> Self {
        StatsOptions { band: DEFAULT_BAND, sector_deg: 10.0, area_bin_deg: 1.0, min_bin_points: 3, strip: 0.1, coverage_cell: 0.1 }
    }
}

impl StatsOptions {
    /// Checks every option is finite and positive, and the sizes they give
    /// within their bounds (module doc).
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming the option (and, for a
    /// width, the count it gives and the limit).
    pub fn validate(&self) -> crate::Result<()> {
        for (name, v) in [("band", self.band), ("sector", self.sector_deg), ("area bin", self.area_bin_deg), ("strip", self.strip), ("coverage cell", self.coverage_cell)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::Error::invalid(name, v, "must be > 0"));
            }
        }
        for (name, v, most) in [("sector", self.sector_deg, MAX_SECTORS), ("area bin", self.area_bin_deg, MAX_AREA_BINS)] {
            if v > 360.0 {
                return Err(crate::Error::invalid(name, v, "must be ≤ 360 degrees"));
            }
            if bins(v) > most {
                return Err(crate::Error::invalid(name, v, format!("gives {} bins of 360°, more than the limit of {most} (at least {}°)", bins(v), 360.0 / most as Real)));
            }
        }
        if self.coverage_cell < MIN_COVERAGE_CELL {
            return Err(crate::Error::invalid("coverage cell", self.coverage_cell, format!("is finer than the limit of {MIN_COVERAGE_CELL} m")));
        }
        Ok(())
    }

    /// Checks that `sections` sections' sectors stay within
    /// [`MAX_SECTOR_ROWS`] (module doc); call it before cutting them.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming the sector width, the
    /// product and the limit.
    pub fn check_sections(&self, sections: usize) -> crate::Result<()> {
        let rows = bins(self.sector_deg).saturating_mul(sections);
        if rows > MAX_SECTOR_ROWS {
            return Err(crate::Error::invalid(
                "sector",
                self.sector_deg,
                format!("{} sectors × {sections} sections = {rows} sector rows, more than the limit of {MAX_SECTOR_ROWS} (use wider sectors or fewer sections)", bins(self.sector_deg)),
            ));
        }
        Ok(())
    }
}

/// The number of bins of `width` degrees in the full circle (saturating for
/// widths too small to count).
fn bins(width: Real) -> usize {
    let n = (360.0 / width).ceil();
    if n < usize::MAX as Real { (n as usize).max(1) } else { usize::MAX }
}

/// Deviation statistics of one angular sector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectorStats {
    /// Start angle, degrees from the crown, positive left (module doc).
    pub from_deg: Real,
    /// End angle (excluded), degrees.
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
    /// Points in the slab outside the band (mountain, clutter) or in a circle's
    /// track bed zone, not counted.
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

/// Statistics of `section` (module doc).
pub fn section_stats(section: &Section, opts: &StatsOptions) -> SectionStats {
    let radial: Radial = section.profile.radial();
    let c = radial.centre();
    let counted: Vec<(Point2, Real)> = section
        .points
        .iter()
        .zip(&section.deviations)
        .map(|(p, &d)| (Point2::new(p.u, p.v), d))
        .filter(|(p, d)| d.abs() <= opts.band && !section.profile.in_track_bed(p))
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
    // Degrees past −180°, in [0, 360).
    let turn = |p: &Point2| (radial.angle_deg(p) + 180.0).rem_euclid(360.0);

    // Sectors.
    // Clamped for options that skipped `validate`: never a runaway allocation.
    let n_sec = bins(opts.sector_deg).min(MAX_SECTORS);
    let mut sec: Vec<Vec<Real>> = vec![Vec::new(); n_sec];
    for (p, d) in &counted {
        let k = ((turn(p) / opts.sector_deg) as usize).min(n_sec - 1);
        sec[k].push(*d);
    }
    let sectors = sec
        .iter()
        .enumerate()
        .map(|(k, ds)| SectorStats {
            from_deg: -180.0 + k as Real * opts.sector_deg,
            to_deg: (-180.0 + (k + 1) as Real * opts.sector_deg).min(180.0),
            count: ds.len(),
            mean: (!ds.is_empty()).then(|| ds.iter().sum::<Real>() / ds.len() as Real),
            max: ds.iter().copied().reduce(Real::max),
            min: ds.iter().copied().reduce(Real::min),
        })
        .collect();

    // Areas by polar integration.
    let n_bins = bins(opts.area_bin_deg).min(MAX_AREA_BINS);
    let dtheta = 360.0 / n_bins as Real;
    let mut bins: Vec<Vec<Real>> = vec![Vec::new(); n_bins];
    for (p, _) in &counted {
        let t = turn(p);
        if let Some(rd) = radial.radius(t - 180.0) {
            let k = ((t / dtheta) as usize).min(n_bins - 1);
            bins[k].push((p - c).norm() - rd);
        }
    }
    let (mut over, mut under, mut covered) = (0.0, 0.0, 0usize);
    for (k, offsets) in bins.iter_mut().enumerate() {
        if offsets.len() < opts.min_bin_points.max(1) {
            continue;
        }
        let (Some(delta), Some(rd)) = (median(offsets), radial.radius((k as Real + 0.5) * dtheta - 180.0)) else { continue };
        covered += 1;
        let a = 0.5 * ((rd + delta).powi(2) - rd * rd) * dtheta.to_radians();
        if a >= 0.0 {
            over += a;
        } else {
            under -= a;
        }
    }

    // Clear width at springing height and crown height.
    let lining = || counted.iter().map(|(p, _)| *p);
    let arc = super::coverage::ContourArc::new(&section.profile.intrados());
    let cover = super::coverage::coverage(&arc, counted.iter().map(|(p, _)| arc.position(p)), opts.coverage_cell.max(MIN_COVERAGE_CELL));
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
        clear_width: radial.measured_chord(lining(), opts.strip),
        design_clear_width: radial.clear_width(),
        crown_height: radial.measured_crown(lining(), opts.strip),
        design_crown_height: radial.crown().map(|q| q.y),
        centre: [c.x, c.y],
        sectors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Frame;
    use crate::math::{Point3, Vector3};
    use crate::profile::{ArchParams, Profile};
    use crate::section::SectionPoint;

    /// A section of the paper's template at station 0 whose points lie on the
    /// design arch every 0.5° (at −89.75°, −89.25°, …, 89.75° from the crown)
    /// plus one point `dev` outside the arch's circle at `at_deg`.
    fn arch_section(at_deg: Real, dev: Real) -> Section {
        let (h, a) = (1.56, 4.0);
        let mut pts = Vec::new();
        for k in 0..360 {
            let phi = (-89.75 + k as Real * 0.5).to_radians();
            pts.push((a * phi.sin(), h + a * phi.cos()));
        }
        let phi = at_deg.to_radians();
        pts.push(((a + dev) * phi.sin(), h + (a + dev) * phi.cos()));
        let frame = Frame {
            station: 0.0,
            origin: Point3::origin(),
            tangent: Vector3::x(),
            lateral: Vector3::y(),
            up: Vector3::z(),
            normal: Vector3::x(),
        };
        let points = pts.iter().enumerate().map(|(i, &(u, v))| SectionPoint { index: i as u64, u, v, w: 0.0 }).collect();
        Section::new(frame, Profile::Arch(ArchParams::PAPER), points)
    }

    #[test]
    fn sectors_count_from_the_crown_positive_left() {
        // A point 0.1 m outside at 35° (left of the crown on the arch) falls in
        // the sector [30°, 40°); its mirror image at −35° in [−40°, −30°).
        // 20 design points every 0.5° in an arch sector, none below the springing.
        for (deg, from, count) in [(35.0, 30.0, 21), (-35.0, -40.0, 21), (95.0, 90.0, 1)] {
            let st = arch_section(deg, 0.1).stats(&StatsOptions::default());
            assert_eq!(st.sectors.len(), 36);
            assert_eq!((st.sectors[0].from_deg, st.sectors[35].to_deg), (-180.0, 180.0));
            let hit: Vec<&SectorStats> = st.sectors.iter().filter(|x| x.max.is_some_and(|m| m > 0.05)).collect();
            assert_eq!(hit.len(), 1, "{deg}");
            assert_eq!((hit[0].from_deg, hit[0].to_deg), (from, from + 10.0), "{deg}");
            assert_eq!(hit[0].count, count, "{deg}");
        }
    }
}
