//! Many sections in one pass over a scan: each point is routed to the slabs it
//! falls in by exact plane-distance tests, without locating it on the
//! centreline.
//!
//! # Method
//! Sort the section planes by station, `w_j(P) = (P − O_j) · n_j` the signed
//! distance of `P` from plane `j`. The planes are cut into *runs* over which
//! the plane normal turns by at most [`MAX_RUN_TURN`] (sampled every
//! [`TURN_STEP`] metres of station between sections). Within a run and the
//! region the slabs keep (distance from `C(s_j)` at most the extent, smaller
//! than the curve radius), the planes do not cross: for `i < j`,
//! `(O_j − O_i) · n_i = ∫ t(s) · n_i ds > 0` because every tangent between
//! them is within 45° of `n_i`, so `w_j(P)` decreases with `j`. (Over a whole
//! alignment that turns by more than 90° it need not: on a curve turning
//! 190°, a point near the first section lies on the positive side of the
//! last section's plane.) In each run the point lies between planes `k` and
//! `k + 1` where `w_k ≥ 0 > w_{k+1}`. `k` is found from the previous point's
//! bracket in that run (scans are spatially coherent: usually two dot
//! products a run) or else by bisection over the run's planes; then only
//! planes walking outward from the bracket while `|w_j| ≤ thickness / 2` can
//! hold the point, and each is tested exactly (`|w_j| ≤ thickness / 2`,
//! `u² + v² ≤ extent²`). The result does not depend on the points' order.

use super::{Section, SectionPoint, SliceOptions};
use crate::alignment::{Alignment, Frame};
use crate::math::{Point3, Real, Vector3};
use crate::profile::ProfileTable;
use crate::{Error, Result};

/// Most the plane normal turns over one run of planes, radians (module doc).
pub const MAX_RUN_TURN: Real = std::f64::consts::FRAC_PI_4;

/// Station step at which the normal's turn is sampled between sections,
/// metres (module doc).
pub const TURN_STEP: Real = 5.0;

/// Routes points to the slabs of a set of sections.
#[derive(Debug, Clone)]
pub struct SectionCutter {
    /// Frames sorted by station.
    frames: Vec<Frame>,
    /// `order[k]` = caller's index of the `k`-th frame by station.
    order: Vec<usize>,
    /// The runs of planes (module doc), in station order.
    runs: Vec<Run>,
    local: Vector3,
    half: Real,
    extent2: Real,
}

/// Planes `first..first + n` of a [`SectionCutter`], over which the normal
/// turns by at most [`MAX_RUN_TURN`].
#[derive(Debug, Clone)]
struct Run {
    first: usize,
    /// Plane `first + k` as `(n, c)` with `w = n · (P − local) − c`, at index
    /// `k + 1`; index 0 and `n + 1` are sentinels with `w = +∞` and `w = −∞`.
    planes: Vec<[Real; 4]>,
}

impl Run {
    fn len(&self) -> usize {
        self.planes.len() - 2
    }

    /// `w` of the local point `q` from padded plane `j` (plane `j − 1`).
    #[inline]
    fn w(&self, j: usize, q: &Vector3) -> Real {
        let pl = &self.planes[j];
        pl[0] * q.x + pl[1] * q.y + pl[2] * q.z - pl[3]
    }
}

/// The turn of the plane normal from station `s0` to `s1`, radians: the sum
/// of the angles between normals sampled at most [`TURN_STEP`] apart.
fn turn(alignment: &Alignment, plane: crate::alignment::Plane, s0: Real, s1: Real) -> Result<Real> {
    let steps = ((s1 - s0) / TURN_STEP).ceil().max(1.0) as usize;
    let mut prev = alignment.frame(s0, plane)?.normal;
    let mut total = 0.0;
    for k in 1..=steps {
        let s = if k == steps { s1 } else { s0 + (s1 - s0) * k as Real / steps as Real };
        let n = alignment.frame(s, plane)?.normal;
        total += prev.dot(&n).clamp(-1.0, 1.0).acos();
        prev = n;
    }
    Ok(total)
}

/// Slab points per section (caller's order), filled by [`SectionCutter::route`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlabBuckets {
    /// `points[i]` holds section `i`'s points.
    pub points: Vec<Vec<SectionPoint>>,
}

impl SlabBuckets {
    /// Appends `other`'s points section by section (for merging per-thread
    /// buckets in scan order).
    pub fn append(&mut self, other: SlabBuckets) {
        for (a, b) in self.points.iter_mut().zip(other.points) {
            a.extend(b);
        }
    }
}

impl SectionCutter {
    /// A cutter for sections at `stations` (any order; repeats allowed).
    ///
    /// # Errors
    /// A station outside the alignment; invalid [`SliceOptions`].
    pub fn new(alignment: &Alignment, stations: &[Real], opts: &SliceOptions) -> Result<SectionCutter> {
        opts.validate()?;
        if stations.is_empty() {
            return Err(Error::invalid("stations", "none", "at least one section station is needed"));
        }
        let mut order: Vec<usize> = (0..stations.len()).collect();
        order.sort_by(|&a, &b| stations[a].total_cmp(&stations[b]));
        let frames: Vec<Frame> = order.iter().map(|&i| alignment.frame(stations[i], opts.plane)).collect::<Result<_>>()?;
        let local = frames[0].origin.coords;
        let plane = |f: &Frame| {
            let nrm = f.normal;
            [nrm.x, nrm.y, nrm.z, nrm.dot(&(f.origin.coords - local))]
        };
        let sentinel = |c: Real| [0.0, 0.0, 0.0, c];
        let mut runs = vec![Run { first: 0, planes: vec![sentinel(Real::NEG_INFINITY), plane(&frames[0])] }];
        let mut turned = 0.0;
        for k in 1..frames.len() {
            turned += turn(alignment, opts.plane, frames[k - 1].station, frames[k].station)?;
            if turned > MAX_RUN_TURN {
                runs.push(Run { first: k, planes: vec![sentinel(Real::NEG_INFINITY)] });
                turned = 0.0;
            }
            if let Some(r) = runs.last_mut() {
                r.planes.push(plane(&frames[k]));
            }
        }
        for r in &mut runs {
            r.planes.push(sentinel(Real::INFINITY));
        }
        Ok(SectionCutter { frames, order, runs, local, half: opts.thickness / 2.0, extent2: opts.extent * opts.extent })
    }

    /// Number of sections.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True if there are no sections (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The sections' frames, sorted by station.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Half the slab thickness, metres.
    pub fn half_thickness(&self) -> Real {
        self.half
    }

    /// The slab extent (largest distance from `C(s)` kept), metres.
    pub fn extent(&self) -> Real {
        self.extent2.sqrt()
    }

    /// Empty buckets, one per section.
    pub fn buckets(&self) -> SlabBuckets {
        SlabBuckets { points: vec![Vec::new(); self.frames.len()] }
    }

    /// Routes `points` (scan indices `first_index..`) into `out`.
    pub fn route(&self, points: &[Point3], first_index: u64, out: &mut SlabBuckets) {
        // Per run, the bracket b ∈ [0, n]: planes 0..b have w ≥ 0, planes
        // b..n have w < 0, i.e. padded planes b (below) and b + 1 (above).
        let mut brackets = vec![0usize; self.runs.len()];
        for (i, p) in points.iter().enumerate() {
            let q = p.coords - self.local;
            for (run, b) in self.runs.iter().zip(&mut brackets) {
                self.route_in_run(run, b, p, &q, first_index + i as u64, out);
            }
        }
    }

    /// Routes the point `p` (`q` = `p − local`, scan index `index`) to the
    /// slabs of `run` holding it, from the bracket `b` of the previous point.
    fn route_in_run(&self, run: &Run, b: &mut usize, p: &Point3, q: &Vector3, index: u64, out: &mut SlabBuckets) {
        let n = run.len();
        let (mut w_lo, mut w_hi) = (run.w(*b, q), run.w(*b + 1, q));
        if !(w_lo >= 0.0 && w_hi < 0.0) {
            // Bisection for the count of planes with w ≥ 0 (a non-finite
            // point ends at b = 0 and falls in no slab).
            let (mut lo, mut hi) = (0usize, n);
            while lo < hi {
                let mid = (lo + hi) / 2;
                if run.w(mid + 1, q) >= 0.0 {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
            *b = lo;
            (w_lo, w_hi) = (run.w(*b, q), run.w(*b + 1, q));
        }
        if w_lo > self.half && w_hi < -self.half {
            return;
        }
        // The routing `w` decides; the stored one is measured from the
        // plane's own origin, independent of the set of sections.
        let mut try_plane = |k: usize| {
            let f = &self.frames[run.first + k];
            let d = p - f.origin;
            let (u, v, w) = (d.dot(&f.lateral), d.dot(&f.up), d.dot(&f.normal));
            if u * u + v * v <= self.extent2 {
                out.points[self.order[run.first + k]].push(SectionPoint { index, u, v, w });
            }
        };
        let mut k = *b;
        let mut w = w_lo;
        while k > 0 && w <= self.half {
            try_plane(k - 1);
            k -= 1;
            w = run.w(k, q);
        }
        let mut k = *b;
        let mut w = w_hi;
        while k < n && w >= -self.half {
            try_plane(k);
            k += 1;
            w = run.w(k + 1, q);
        }
    }

    /// The sections from filled buckets, with the design profile at each
    /// station and every point's deviation.
    pub fn sections(&self, buckets: SlabBuckets, profiles: &ProfileTable) -> Vec<Section> {
        let mut frames: Vec<Option<Frame>> = vec![None; self.frames.len()];
        for (k, &i) in self.order.iter().enumerate() {
            frames[i] = Some(self.frames[k]);
        }
        frames
            .into_iter()
            .zip(buckets.points)
            .filter_map(|(f, pts)| f.map(|f| Section::new(f, profiles.at(f.station), pts)))
            .collect()
    }
}

/// Cuts in-memory points into sections at `stations` (returned in the same
/// order), in parallel.
///
/// # Errors
/// As [`SectionCutter::new`].
pub fn cut_scan(
    alignment: &Alignment,
    profiles: &ProfileTable,
    stations: &[Real],
    opts: &SliceOptions,
    points: &[Point3],
) -> Result<Vec<Section>> {
    use rayon::prelude::*;
    let cutter = SectionCutter::new(alignment, stations, opts)?;
    const CHUNK: usize = 1 << 16;
    let parts: Vec<SlabBuckets> = points
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut b = cutter.buckets();
            cutter.route(chunk, (c * CHUNK) as u64, &mut b);
            b
        })
        .collect();
    let mut all = cutter.buckets();
    for p in parts {
        all.append(p);
    }
    Ok(cutter.sections(all, profiles))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::section::test_support::{arc, Lcg};
    use crate::alignment::Plane;
    use crate::profile::{ArchParams, Profile};

    #[test]
    fn routing_equals_brute_force_plane_tests() {
        let a = arc(200.0, 200.0, 0.0);
        let stations: Vec<Real> = (0..40).map(|k| 3.0 + k as Real * 4.9).collect();
        let opts = SliceOptions { plane: Plane::Normal, thickness: 0.3, extent: 20.0 };
        let mut pts = Vec::new();
        let mut rng = Lcg(12345);
        for _ in 0..20000 {
            let s = rng.next() * 200.0;
            let f = a.frame(s, Plane::Normal).unwrap();
            pts.push(f.to_world(rng.next() * 30.0 - 15.0, rng.next() * 12.0 - 2.0));
        }
        let t = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let secs = cut_scan(&a, &t, &stations, &opts, &pts).unwrap();
        for (sec, &s) in secs.iter().zip(&stations) {
            let f = a.frame(s, Plane::Normal).unwrap();
            let brute: Vec<u64> = pts
                .iter()
                .enumerate()
                .filter(|(_, p)| {
                    let (u, v, w) = f.to_section(p);
                    w.abs() <= 0.15 && u * u + v * v <= 400.0
                })
                .map(|(i, _)| i as u64)
                .collect();
            let got: Vec<u64> = sec.points.iter().map(|p| p.index).collect();
            assert_eq!(got, brute, "station {s}");
        }
    }

    /// A curve turning 195°: planes far apart cross near the tunnel (a point
    /// near the first section is on the positive side of the last plane), so
    /// one bisection over all the planes would lose points; the runs keep
    /// every point of the brute-force test, for points in random order.
    #[test]
    fn routing_a_curve_turning_more_than_90_degrees_equals_brute_force() {
        let (r, length) = (100.0, 340.0);
        let a = arc(r, length, 0.0);
        let stations: Vec<Real> = (0..17).map(|k| 2.5 + k as Real * 20.0).collect();
        let opts = SliceOptions { plane: Plane::Normal, thickness: 0.5, extent: 30.0 };
        let cutter = SectionCutter::new(&a, &stations, &opts).unwrap();
        assert!(cutter.runs.len() >= 5, "{} runs", cutter.runs.len());
        let mut rng = Lcg(99);
        let pts: Vec<Point3> = (0..40000)
            .map(|_| {
                let f = a.frame(rng.next() * length, Plane::Normal).unwrap();
                f.to_world(rng.next() * 20.0 - 10.0, rng.next() * 10.0 - 2.0)
            })
            .collect();
        let t = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let secs = cut_scan(&a, &t, &stations, &opts, &pts).unwrap();
        let mut kept = 0;
        for (sec, &s) in secs.iter().zip(&stations) {
            let f = a.frame(s, Plane::Normal).unwrap();
            let brute: Vec<u64> = (0..pts.len() as u64)
                .filter(|&i| {
                    let (u, v, w) = f.to_section(&pts[i as usize]);
                    w.abs() <= 0.25 && u * u + v * v <= 900.0
                })
                .collect();
            let got: Vec<u64> = sec.points.iter().map(|p| p.index).collect();
            assert_eq!(got, brute, "station {s}");
            kept += got.len();
        }
        assert!(kept > 500, "{kept}");
    }
}
