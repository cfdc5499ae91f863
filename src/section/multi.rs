//! Many sections in one pass over a scan: each point is routed to the slabs it
//! falls in by exact plane-distance tests, without locating it on the
//! centreline.
//!
//! # Method
//! Sort the section planes by station, `w_j(P) = (P − O_j) · n_j` the signed
//! distance of `P` from plane `j`. Within the region the slabs keep (distance
//! from `C(s_j)` at most the extent, smaller than the curve radius), the planes
//! do not cross, so `w_j(P)` decreases with `j`: the point lies between planes
//! `k` and `k + 1` where `w_k ≥ 0 > w_{k+1}`. `k` is found from the previous
//! point's bracket (scans are spatially coherent: usually two dot products) or
//! else by bisection over the planes; then only planes walking outward from the
//! bracket while `|w_j| ≤ thickness / 2` can hold the point, and each is tested
//! exactly (`|w_j| ≤ thickness / 2`, `u² + v² ≤ extent²`).

use super::{Section, SectionPoint, SliceOptions};
use crate::alignment::{Alignment, Frame};
use crate::math::{Point3, Real, Vector3};
use crate::profile::ProfileTable;
use crate::{Error, Result};

/// Routes points to the slabs of a set of sections.
#[derive(Debug, Clone)]
pub struct SectionCutter {
    /// Frames sorted by station.
    frames: Vec<Frame>,
    /// `order[k]` = caller's index of the `k`-th frame by station.
    order: Vec<usize>,
    /// Plane `k` as `(n, c)` with `w = n · (P − local) − c`, at index `k + 1`;
    /// index 0 and `n + 1` are sentinels with `w = +∞` and `w = −∞`.
    planes: Vec<[Real; 4]>,
    local: Vector3,
    half: Real,
    extent2: Real,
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
        let mut planes = vec![[0.0, 0.0, 0.0, Real::NEG_INFINITY]];
        planes.extend(frames.iter().map(|f| {
            let nrm = f.normal;
            [nrm.x, nrm.y, nrm.z, nrm.dot(&(f.origin.coords - local))]
        }));
        planes.push([0.0, 0.0, 0.0, Real::INFINITY]);
        Ok(SectionCutter { frames, order, planes, local, half: opts.thickness / 2.0, extent2: opts.extent * opts.extent })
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

    /// `w` of the local point `q` from padded plane `j` (plane `j − 1`).
    #[inline]
    fn w(&self, j: usize, q: &Vector3) -> Real {
        let pl = &self.planes[j];
        pl[0] * q.x + pl[1] * q.y + pl[2] * q.z - pl[3]
    }

    /// Routes `points` (scan indices `first_index..`) into `out`.
    pub fn route(&self, points: &[Point3], first_index: u64, out: &mut SlabBuckets) {
        let n = self.frames.len();
        // The bracket b ∈ [0, n]: planes 0..b have w ≥ 0, planes b..n have w < 0,
        // i.e. padded planes b (below) and b + 1 (above).
        let mut b = 0usize;
        for (i, p) in points.iter().enumerate() {
            let q = p.coords - self.local;
            let (mut w_lo, mut w_hi) = (self.w(b, &q), self.w(b + 1, &q));
            if !(w_lo >= 0.0 && w_hi < 0.0) {
                // Bisection for the count of planes with w ≥ 0 (a non-finite
                // point ends at b = 0 and falls in no slab).
                let (mut lo, mut hi) = (0usize, n);
                while lo < hi {
                    let mid = (lo + hi) / 2;
                    if self.w(mid + 1, &q) >= 0.0 {
                        lo = mid + 1;
                    } else {
                        hi = mid;
                    }
                }
                b = lo;
                (w_lo, w_hi) = (self.w(b, &q), self.w(b + 1, &q));
            }
            if w_lo > self.half && w_hi < -self.half {
                continue;
            }
            let index = first_index + i as u64;
            // The routing `w` decides; the stored one is measured from the
            // plane's own origin, independent of the set of sections.
            let mut try_plane = |k: usize| {
                let f = &self.frames[k];
                let d = p - f.origin;
                let (u, v, w) = (d.dot(&f.lateral), d.dot(&f.up), d.dot(&f.normal));
                if u * u + v * v <= self.extent2 {
                    out.points[self.order[k]].push(SectionPoint { index, u, v, w });
                }
            };
            let mut k = b;
            let mut w = w_lo;
            while k > 0 && w <= self.half {
                try_plane(k - 1);
                k -= 1;
                w = self.w(k, &q);
            }
            let mut k = b;
            let mut w = w_hi;
            while k < n && w >= -self.half {
                try_plane(k);
                k += 1;
                w = self.w(k + 1, &q);
            }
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
    use crate::alignment::{Pile, Plane};
    use crate::profile::{ArchParams, Profile};

    fn arc(r: Real, length: Real) -> Alignment {
        let piles = (0..=(length / 10.0) as usize)
            .map(|i| {
                let s = i as Real * 10.0;
                Pile { station: s, point: Point3::new(r * (s / r).sin(), r * (1.0 - (s / r).cos()), 0.0) }
            })
            .collect();
        Alignment::new(piles).unwrap()
    }

    #[test]
    fn routing_equals_brute_force_plane_tests() {
        let a = arc(200.0, 200.0);
        let stations: Vec<Real> = (0..40).map(|k| 3.0 + k as Real * 4.9).collect();
        let opts = SliceOptions { plane: Plane::Normal, thickness: 0.3, extent: 20.0 };
        let mut pts = Vec::new();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as Real / (1u64 << 53) as Real
        };
        for _ in 0..20000 {
            let s = rnd() * 200.0;
            let f = a.frame(s, Plane::Normal).unwrap();
            pts.push(f.to_world(rnd() * 30.0 - 15.0, rnd() * 12.0 - 2.0));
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
}
