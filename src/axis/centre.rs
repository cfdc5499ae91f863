//! A slice's axis point (module doc of [`super`], "Per-slice axis point"):
//! the offset, in the slice's `(u, v)`, of where the axis is from where the
//! current estimate put it — by the circle fit, the template's rigid offset,
//! or the contour's centroid.

use super::contour::PolarContour;
use super::AxisOptions;
use crate::math::{Point2, Real, Vector2};
use crate::profile::{median, CircleParams, Profile};
use crate::rings::{fit_ring, DesignCircle};
use nalgebra::Matrix2;
use serde::Serialize;

/// How a slice's axis point was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The robust ellipse centre (`rings::fit`).
    Ellipse,
    /// The robust circle centre (`rings::fit`'s circle).
    Circle,
    /// The template's robust rigid offset.
    Template,
    /// The centroid of the section contour.
    Contour,
}

/// One slice's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Axis point minus the current axis, in the slice's `(u, v)`, metres.
    pub offset: Vector2,
    /// RMS residual of the points used, metres.
    pub rms: Real,
    /// Points used (the inliers).
    pub used: usize,
    /// Angular extent of the points used around the centre, degrees.
    pub coverage_deg: Real,
    /// How it was found.
    pub method: Method,
}

/// The axis point of the slice `points` (section coordinates about the
/// current axis) for the design `profile`, or without one the contour's
/// centroid; `Err` says why the slice gives none.
pub fn estimate(points: &[Point2], profile: Option<&Profile>, opts: &AxisOptions) -> Result<Estimate, String> {
    if points.len() < opts.min_slice_points {
        return Err(format!("{} points, fewer than {}", points.len(), opts.min_slice_points));
    }
    match profile {
        Some(Profile::Circle(c)) => circle(points, c, opts),
        Some(p) => template(points, p, opts),
        None => contour(points, Point2::origin(), opts.bin_deg, opts.support_band, opts),
    }
}

/// The circle or ellipse centre by [`fit_ring`] of the points within
/// [`AxisOptions::band`] of the design circle and above its track bed.
fn circle(points: &[Point2], c: &CircleParams, opts: &AxisOptions) -> Result<Estimate, String> {
    let design = DesignCircle::new(c.centre(), c.radius, c.invert).map_err(|e| e.to_string())?;
    let selected: Vec<Point2> = points
        .iter()
        .copied()
        .filter(|p| ((p - design.centre).norm() - design.radius).abs() <= opts.band)
        .filter(|p| design.invert.map_or(true, |i| p.y >= i + opts.bed_margin))
        .collect();
    let fit = fit_ring(&selected, &design, &opts.fit);
    let (Some(shape), Some(m), Some(kind)) = (fit.shape, fit.measures, fit.kind) else {
        return Err(fit.reason.unwrap_or_else(|| "no circle fitted".into()));
    };
    let res = shape.residuals();
    let cover = gap_coverage(selected.iter().filter(|p| res.of(p).abs() <= opts.fit.inlier_distance).map(|p| p - shape.centre));
    if cover < opts.min_coverage_deg {
        return Err(format!("the fitted points cover {cover:.0}°, less than {}°", opts.min_coverage_deg));
    }
    let method = if kind == crate::rings::FitKind::Ellipse { Method::Ellipse } else { Method::Circle };
    Ok(Estimate { offset: shape.centre - design.centre, rms: m.rms, used: fit.points, coverage_deg: cover, method })
}

/// 360° minus the widest gap between the directions `d` (degrees): a
/// scanner's density, thousands of times higher at its zenith than far
/// along the walls, does not count.
fn gap_coverage(d: impl Iterator<Item = Vector2>) -> Real {
    let mut a: Vec<Real> = d.map(|d| d.y.atan2(d.x).to_degrees()).collect();
    if a.is_empty() {
        return 0.0;
    }
    a.sort_by(Real::total_cmp);
    let wrap = a[0] + 360.0 - a[a.len() - 1];
    360.0 - a.windows(2).map(|w| w[1] - w[0]).fold(wrap, Real::max)
}

/// Tukey's biweight tuning constant (95 % efficiency under Gaussian noise).
const TUKEY: Real = 4.685;
/// The smallest robust scale of the template's residuals, metres: below a
/// scanner's noise, it only keeps a noiseless slice's weights finite.
const MIN_SCALE: Real = 5e-4;

/// The rigid offset of the template's intrados that best fits the points
/// above its floor (module doc of [`super`]): iteratively reweighted Gauss–
/// Newton on the signed distances, Tukey's biweight on the robust scale.
fn template(points: &[Point2], profile: &Profile, opts: &AxisOptions) -> Result<Estimate, String> {
    let intrados = profile.intrados();
    let floor = profile.floor_level() + opts.bed_margin;
    let mut offset = Vector2::zeros();
    // The first pass weighs every point within the band alike.
    let mut cut = opts.band;
    let mut last = (0usize, 0.0, Matrix2::zeros());
    for iteration in 0..opts.max_fit_iterations {
        let (mut a, mut b) = (Matrix2::zeros(), Vector2::zeros());
        let mut residuals = Vec::new();
        let mut sq = 0.0;
        let mut weight = 0.0;
        for p in points {
            let q = p - offset;
            if q.y < floor {
                continue;
            }
            let foot = intrados.foot(&q);
            let r = foot.deviation;
            if r.abs() > opts.band {
                continue;
            }
            let w = if iteration == 0 { 1.0 } else { tukey(r / cut) };
            residuals.push(r);
            if w > 0.0 {
                a += foot.normal * foot.normal.transpose() * w;
                b += foot.normal * (w * r);
                sq += w * r * r;
                weight += w;
            }
        }
        if weight == 0.0 {
            return Err(format!("no point within {} m of the template above its floor", opts.band));
        }
        let step = a.try_inverse().ok_or("the points do not fix the template's offset")? * b;
        if !(step.x.is_finite() && step.y.is_finite()) {
            return Err("the template's offset diverged".into());
        }
        offset += step;
        let mut abs: Vec<Real> = residuals.iter().map(|r| r.abs()).collect();
        let scale = (1.4826 * median(&mut abs).unwrap_or(0.0)).max(MIN_SCALE);
        cut = TUKEY * scale;
        last = (residuals.iter().filter(|r| r.abs() < cut).count(), (sq / weight).sqrt(), a / weight);
        if offset.norm() > 2.0 * opts.band {
            return Err(format!("the template moved {:.3} m, more than twice the band {} m", offset.norm(), opts.band));
        }
        if iteration > 1 && step.norm() < 1e-7 {
            break;
        }
    }
    let (used, rms, info) = last;
    let e = info.symmetric_eigenvalues();
    if e.min() < 0.02 * e.max() {
        return Err("the points do not fix the template's offset in every direction (one wall only?)".into());
    }
    let centre = profile.centre() + offset;
    let cover = gap_coverage(
        points.iter().filter(|p| (**p - offset).y >= floor && intrados.signed_distance(&(**p - offset)).abs() < cut).map(|p| p - centre),
    );
    if cover < opts.min_coverage_deg {
        return Err(format!("the fitted points cover {cover:.0}°, less than {}°", opts.min_coverage_deg));
    }
    Ok(Estimate { offset, rms, used, coverage_deg: cover, method: Method::Template })
}

/// Tukey's biweight of a residual in units of the cut.
fn tukey(x: Real) -> Real {
    if x.abs() >= 1.0 {
        0.0
    } else {
        (1.0 - x * x).powi(2)
    }
}

/// The centroid of the section contour, iterated until the centre the
/// contour is seen from is its centroid (module doc of [`super`]), as an
/// offset from `start`, supported by the points within `support_band` of it; used
/// by the seed too, with its own bin width and band.
pub fn contour(points: &[Point2], start: Point2, bin_deg: Real, support_band: Real, opts: &AxisOptions) -> Result<Estimate, String> {
    // Seen first from the points' mean: inside any closed contour, where
    // the axis estimate may not be (a design's road centreline on the floor).
    let mut c = Point2::from(points.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / points.len().max(1) as Real);
    let mut pc = PolarContour::of(points, c, bin_deg, opts.clutter_gap);
    for _ in 0..opts.max_fit_iterations {
        let cover = pc.coverage_deg();
        if cover < opts.min_contour_coverage_deg {
            return Err(format!(
                "the points cover {cover:.0}° around the slice's centre, less than {}° (a wall or a plane, not a tunnel?)",
                opts.min_contour_coverage_deg
            ));
        }
        let g = pc.centroid().ok_or("the section contour has no area")?;
        if (g - start).norm() > opts.reach {
            return Err(format!("the contour's centre is {:.1} m from the axis, beyond the reach {} m", (g - start).norm(), opts.reach));
        }
        let moved = (g - c).norm();
        c = g;
        pc = PolarContour::of(points, c, bin_deg, opts.clutter_gap);
        if moved < 1e-6 {
            break;
        }
    }
    let residuals: Vec<Real> = points.iter().filter_map(|p| pc.residual(p)).collect();
    let near: Vec<Real> = residuals.iter().copied().filter(|r| r.abs() <= support_band).collect();
    let support = near.len() as Real / points.len() as Real;
    if support < opts.min_support {
        return Err(format!(
            "{:.0} % of the points lie within {} m of the section contour, fewer than {:.0} % (no tunnel lining: random points or clutter?)",
            100.0 * support,
            support_band,
            100.0 * opts.min_support
        ));
    }
    let rms = (near.iter().map(|r| r * r).sum::<Real>() / near.len() as Real).sqrt();
    Ok(Estimate { offset: c - start, rms, used: near.len(), coverage_deg: pc.coverage_deg(), method: Method::Contour })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ArchParams;

    fn arch() -> Profile {
        Profile::Arch(ArchParams::PAPER)
    }

    #[test]
    fn the_template_offset_is_recovered_past_clutter_and_floor_debris() {
        let p = arch();
        let shift = Vector2::new(0.031, -0.017);
        // Every 5 mm along the intrados.
        let mut pts: Vec<Point2> = p
            .intrados()
            .segments
            .iter()
            .flat_map(|s| {
                let n = (s.length() / 0.005).ceil() as usize;
                (0..n).map(move |k| s.point_at(k as Real / n as Real) + shift)
            })
            .collect();
        // A pipe in front of the left wall and debris on the floor.
        pts.extend((0..200).map(|k| Point2::new(3.7, 1.0 + k as Real * 0.002)));
        pts.extend((0..200).map(|k| Point2::new(-1.0 + k as Real * 0.01, 0.15)));
        let e = estimate(&pts, Some(&p), &AxisOptions::default()).unwrap();
        assert!((e.offset - shift).norm() < 1e-4, "{}", e.offset);
        assert_eq!(e.method, Method::Template);
    }

    #[test]
    fn a_plane_gives_no_contour() {
        let pts: Vec<Point2> = (0..500).map(|k| Point2::new(-5.0 + k as Real * 0.02, -1.5)).collect();
        let e = estimate(&pts, None, &AxisOptions::default()).unwrap_err();
        assert!(e.contains("cover"), "{e}");
    }
}
