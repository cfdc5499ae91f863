//! The seed of an axis from the scan alone (module doc of [`super`],
//! "Seed"): a local principal axis at one end of a thinned sample, then the
//! drift followed slice by slice.

use super::centre::contour;
use super::AxisOptions;
use crate::math::{Point2, Point3, Real, Vector3};
use crate::{Error, Result};

/// A point of the seed and the slice frame it was found in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedPoint {
    /// The centre of the section contour, world metres.
    pub point: Point3,
    /// The slice's lateral axis (horizontal, left of the direction).
    pub lateral: Vector3,
    /// The slice's up axis.
    pub up: Vector3,
}

/// The principal axes of `pts` about their mean: the mean, then the
/// eigenvectors from the largest eigenvalue down, with their eigenvalues.
fn principal(pts: &[&Point3]) -> (Point3, [(Real, Vector3); 3]) {
    let n = pts.len().max(1) as Real;
    let mean = pts.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let cov = pts.iter().fold(crate::math::Matrix3::zeros(), |a, p| {
        let d = p.coords - mean;
        a + d * d.transpose()
    }) / n;
    let e = cov.symmetric_eigen();
    let mut axes: Vec<(Real, Vector3)> = (0..3).map(|i| (e.eigenvalues[i], e.eigenvectors.column(i).into_owned())).collect();
    axes.sort_by(|a, b| b.0.total_cmp(&a.0));
    (Point3::from(mean), [axes[0], axes[1], axes[2]])
}

/// The slice frame normal to `dir`: lateral `ẑ × dir` normalised, up
/// `dir × lateral`; `None` for a vertical direction.
fn frame(dir: &Vector3) -> Option<(Vector3, Vector3)> {
    let lateral = Vector3::z().cross(dir).try_normalize(1e-6)?;
    Some((lateral, dir.cross(&lateral)))
}

/// The contour centre of the slab of `sample` through `at` normal to `dir`
/// (thickness [`AxisOptions::track_thickness`], within
/// [`AxisOptions::reach`]).
fn slice_centre(sample: &[Point3], at: &Point3, dir: &Vector3, opts: &AxisOptions) -> std::result::Result<SeedPoint, String> {
    let (lateral, up) = frame(dir).ok_or("the drift is vertical here (a shaft)")?;
    let half = opts.track_thickness / 2.0;
    let pts: Vec<Point2> = sample
        .iter()
        .filter_map(|p| {
            let d = p - at;
            let (u, v) = (d.dot(&lateral), d.dot(&up));
            (d.dot(dir).abs() <= half && u * u + v * v <= opts.reach * opts.reach).then(|| Point2::new(u, v))
        })
        .collect();
    if pts.len() < opts.min_track_points {
        return Err(format!("{} sample points in the slab, fewer than {}", pts.len(), opts.min_track_points));
    }
    let e = contour(&pts, Point2::origin(), opts.track_bin_deg, opts.track_support_band, opts)?;
    Ok(SeedPoint { point: at + lateral * e.offset.x + up * e.offset.y, lateral, up })
}

/// The seed: contour centres every [`AxisOptions::track_step`] along the
/// drift in `sample`, in order along it (module doc of [`super`]).
///
/// # Errors
/// [`Error::Degenerate`] when no slice of the sample shows a tunnel (a
/// plane, random points), or the tunnel found is shorter than one step.
pub fn seed(sample: &[Point3], opts: &AxisOptions) -> Result<Vec<SeedPoint>> {
    let all: Vec<&Point3> = sample.iter().collect();
    let (_, [(_, e1), _, _]) = principal(&all);
    // One end of the scan: its extreme point along the principal axis.
    let end = sample.iter().min_by(|a, b| a.coords.dot(&e1).total_cmp(&b.coords.dot(&e1))).copied().ok_or_else(|| Error::Degenerate("the scan is empty".into()))?;
    let mut centre = end;
    let mut axes = principal(&all).1;
    for _ in 0..2 {
        let local: Vec<&Point3> = sample.iter().filter(|p| (*p - centre).norm() <= opts.seed_window).collect();
        let (m, a) = principal(&local);
        centre = m;
        axes = a;
    }
    // The first slice: along whichever local axis shows a tunnel (the
    // longest first; a short piece of tunnel is wider than it is long).
    let mut why = Vec::new();
    let mut first = None;
    for (_, dir) in axes {
        let dir = if dir.dot(&e1) < 0.0 { -dir } else { dir };
        match slice_centre(sample, &centre, &dir, opts) {
            Ok(s) => {
                first = Some((s, dir));
                break;
            }
            Err(e) => why.push(e),
        }
    }
    let Some((start, dir)) = first else {
        return Err(Error::Degenerate(format!(
            "no tunnel found in the scan: no slice through its end at ({:.3}, {:.3}, {:.3}) shows a section contour ({})",
            centre.x,
            centre.y,
            centre.z,
            why.join("; ")
        )));
    };
    let forward = follow(sample, start, dir, opts);
    let backward = follow(sample, start, -dir, opts);
    let mut out: Vec<SeedPoint> = backward.into_iter().skip(1).rev().collect();
    out.extend(forward);
    if out.len() < 2 {
        let extent = sample.iter().filter(|p| (*p - start.point).norm() <= opts.reach).map(|p| (p - start.point).dot(&dir)).fold((0.0f64, 0.0f64), |(lo, hi), t| (lo.min(t), hi.max(t)));
        return Err(Error::Degenerate(format!(
            "the tunnel found is {:.2} m long along its axis, shorter than one slice step ({} m): too short a scan for an axis",
            extent.1 - extent.0,
            opts.track_step
        )));
    }
    Ok(out)
}

/// The contour centres from `start` onwards in direction `dir`, until a
/// slice shows no tunnel (module doc of [`super`]).
fn follow(sample: &[Point3], start: SeedPoint, dir: Vector3, opts: &AxisOptions) -> Vec<SeedPoint> {
    let mut out = vec![start];
    let mut dir = dir;
    // A drift may not be longer than the sample's extent, so this bounds a
    // walk that goes round in circles.
    let (lo, hi) = sample.iter().fold((Vector3::repeat(Real::INFINITY), Vector3::repeat(Real::NEG_INFINITY)), |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)));
    let max_steps = (3.0 * (hi - lo).norm() / opts.track_step).ceil() as usize + 2;
    let mut misses = 0;
    let mut at = start.point;
    for _ in 0..max_steps {
        at += dir * opts.track_step;
        match slice_centre(sample, &at, &dir, opts) {
            Ok(s) => {
                misses = 0;
                let back = out[out.len() - 1].point;
                if let Some(d) = (s.point - back).try_normalize(1e-9) {
                    dir = d;
                }
                at = s.point;
                out.push(s);
            }
            Err(_) if misses < opts.track_misses => misses += 1,
            Err(_) => break,
        }
    }
    out
}
