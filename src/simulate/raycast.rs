//! First-hit ray casting against a set of triangles: a bounding-volume
//! hierarchy built by the binned surface-area heuristic, traversed nearest
//! child first with early termination.
//!
//! Coordinates are whatever frame the caller builds the hierarchy in; the
//! simulator builds one hierarchy over the whole lining in coordinates
//! relative to a local origin (the first setup), so georeferenced magnitudes
//! (x ≈ 500 000 m) never enter the intersection arithmetic.
//!
//! The ray–triangle test is Möller & Trumbore (1997), two-sided, with the
//! barycentric bounds inclusive so a ray through a shared edge is not lost.

use crate::math::{Real, Vector3};

/// A triangle with a caller-defined tag (the simulator stores the lining unit).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Triangle {
    a: Vector3,
    e1: Vector3,
    e2: Vector3,
    tag: u32,
}

impl Triangle {
    /// The triangle `(a, b, c)` with `tag`.
    pub(crate) fn new(a: Vector3, b: Vector3, c: Vector3, tag: u32) -> Self {
        Triangle { a, e1: b - a, e2: c - a, tag }
    }

    fn bounds(&self) -> Aabb {
        let mut b = Aabb::empty();
        for k in 0..3 {
            let (a, e1, e2) = (self.a[k], self.e1[k], self.e2[k]);
            b.min[k] = a.min(a + e1).min(a + e2);
            b.max[k] = a.max(a + e1).max(a + e2);
        }
        b
    }

    fn centroid(&self) -> [Real; 3] {
        [0, 1, 2].map(|k| self.a[k] + (self.e1[k] + self.e2[k]) / 3.0)
    }

    /// Möller–Trumbore: the ray parameter of the hit, if any, in `(T_MIN, t_max)`.
    #[inline]
    fn intersect(&self, o: &Vector3, d: &Vector3, t_max: Real) -> Option<Real> {
        let p = d.cross(&self.e2);
        let det = self.e1.dot(&p);
        if det.abs() < 1e-15 {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - self.a;
        let u = s.dot(&p) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = s.cross(&self.e1);
        let v = d.dot(&q) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = self.e2.dot(&q) * inv;
        (t > T_MIN && t < t_max).then_some(t)
    }
}

/// Hits closer than this to the ray origin are ignored, metres.
const T_MIN: Real = 1e-9;
/// Leaves hold at most this many triangles.
const LEAF_SIZE: usize = 4;
/// Bins of the surface-area heuristic.
const BINS: usize = 12;

/// An axis-aligned box. Plain arrays rather than nalgebra vectors: the build
/// touches every box many times, and this keeps unoptimised (test) builds fast.
#[derive(Debug, Clone, Copy)]
struct Aabb {
    min: [Real; 3],
    max: [Real; 3],
}

impl Aabb {
    fn empty() -> Self {
        Aabb { min: [Real::INFINITY; 3], max: [Real::NEG_INFINITY; 3] }
    }

    fn grow(&mut self, other: &Aabb) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(other.min[k]);
            self.max[k] = self.max[k].max(other.max[k]);
        }
    }

    fn grow_point(&mut self, p: &[Real; 3]) {
        for (k, &c) in p.iter().enumerate() {
            self.min[k] = self.min[k].min(c);
            self.max[k] = self.max[k].max(c);
        }
    }

    fn half_area(&self) -> Real {
        let e = [self.max[0] - self.min[0], self.max[1] - self.min[1], self.max[2] - self.min[2]];
        if e[0] < 0.0 {
            return 0.0;
        }
        e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
    }

    /// Slab test: the entry parameter if the ray meets the box before `t_max`.
    #[inline]
    fn entry(&self, o: &Vector3, inv_d: &Vector3, t_max: Real) -> Option<Real> {
        let mut t0: Real = 0.0;
        let mut t1 = t_max;
        for k in 0..3 {
            let a = (self.min[k] - o[k]) * inv_d[k];
            let b = (self.max[k] - o[k]) * inv_d[k];
            // `min`/`max` drop a NaN (0 · ∞ for a ray in the slab's plane).
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some(t0)
    }
}

/// A node: a leaf holds `count > 0` triangles from `first`; an interior node's
/// children are the next node and node `first`.
#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// A bounding-volume hierarchy over triangles.
#[derive(Debug, Clone)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    triangles: Vec<Triangle>,
}

/// The nearest hit of a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Hit {
    /// Ray parameter (distance along a unit direction).
    pub(crate) t: Real,
    /// The tag of the triangle hit.
    pub(crate) tag: u32,
    /// Index of the triangle hit inside the hierarchy (the input order is
    /// not kept; pass the hit to [`Bvh::normal`]).
    pub(crate) triangle: u32,
}

impl Bvh {
    /// Builds the hierarchy (binned SAH, leaves of at most four triangles).
    /// Triangle bounds and centroids are computed once and the build works on
    /// indices; the triangles are reordered to the leaves' order at the end.
    pub(crate) fn new(triangles: Vec<Triangle>) -> Self {
        let boxes: Vec<Aabb> = triangles.iter().map(Triangle::bounds).collect();
        let centroids: Vec<[Real; 3]> = triangles.iter().map(Triangle::centroid).collect();
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1);
        if !triangles.is_empty() {
            let n = order.len();
            build(&mut nodes, &Prims { boxes: &boxes, centroids: &centroids }, &mut order, 0, n);
        }
        let triangles = order.iter().map(|&i| triangles[i as usize]).collect();
        Bvh { nodes, triangles }
    }

    /// The unit normal `e1 × e2` of the triangle of a [`Hit`] (the winding
    /// given to [`Triangle::new`] decides its side).
    pub(crate) fn normal(&self, hit: &Hit) -> Vector3 {
        let t = &self.triangles[hit.triangle as usize];
        t.e1.cross(&t.e2).normalize()
    }

    /// Number of triangles held.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.triangles.len()
    }

    /// The nearest triangle hit by the ray `o + t d`, `0 < t < t_max` (`d` need
    /// not be unit; `t` is then in units of `|d|`).
    pub(crate) fn first_hit(&self, o: &Vector3, d: &Vector3, t_max: Real) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv_d = Vector3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let mut best: Option<Hit> = None;
        let mut limit = t_max;
        let mut stack = [0u32; 64];
        let mut top = 0usize;
        let mut node = 0usize;
        self.nodes[0].bounds.entry(o, &inv_d, limit)?;
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                let first = n.first as usize;
                for (k, tri) in self.triangles[first..first + n.count as usize].iter().enumerate() {
                    if let Some(t) = tri.intersect(o, d, limit) {
                        limit = t;
                        best = Some(Hit { t, tag: tri.tag, triangle: (first + k) as u32 });
                    }
                }
            } else {
                let (l, r) = (node + 1, n.first as usize);
                let el = self.nodes[l].bounds.entry(o, &inv_d, limit);
                let er = self.nodes[r].bounds.entry(o, &inv_d, limit);
                match (el, er) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b { (l, r) } else { (r, l) };
                        // The depth of a SAH tree over a few thousand triangles
                        // is far below the stack size; guard anyway.
                        if top < stack.len() {
                            stack[top] = far as u32;
                            top += 1;
                        }
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next subtree that can still hold a nearer hit.
            loop {
                if top == 0 {
                    return best;
                }
                top -= 1;
                let candidate = stack[top] as usize;
                if self.nodes[candidate].bounds.entry(o, &inv_d, limit).is_some() {
                    node = candidate;
                    break;
                }
            }
        }
    }
}

/// Precomputed bounds and centroids of the triangles, by input index.
struct Prims<'a> {
    boxes: &'a [Aabb],
    centroids: &'a [[Real; 3]],
}

/// Builds the subtree over `order[lo..hi]`, returning its node index.
fn build(nodes: &mut Vec<Node>, prims: &Prims, order: &mut [u32], lo: usize, hi: usize) -> usize {
    let mut bounds = Aabb::empty();
    let mut centroids = Aabb::empty();
    for &i in &order[lo..hi] {
        bounds.grow(&prims.boxes[i as usize]);
        centroids.grow_point(&prims.centroids[i as usize]);
    }
    let index = nodes.len();
    nodes.push(Node { bounds, first: lo as u32, count: (hi - lo) as u32 });
    let count = hi - lo;
    if count <= LEAF_SIZE {
        return index;
    }
    let Some((axis, split)) = best_split(prims, &order[lo..hi], &centroids, bounds.half_area() * count as Real) else {
        return index;
    };
    // Partition by the chosen bin boundary.
    let (cmin, extent) = (centroids.min[axis], centroids.max[axis] - centroids.min[axis]);
    let bin_of = |i: u32| (((prims.centroids[i as usize][axis] - cmin) / extent * BINS as Real) as usize).min(BINS - 1);
    let mut mid = lo;
    for i in lo..hi {
        if bin_of(order[i]) < split {
            order.swap(i, mid);
            mid += 1;
        }
    }
    if mid == lo || mid == hi {
        return index;
    }
    build(nodes, prims, order, lo, mid);
    let right = build(nodes, prims, order, mid, hi);
    nodes[index].first = right as u32;
    nodes[index].count = 0;
    index
}

/// The axis and bin boundary (triangles in bins `< split` go left) minimising
/// the surface-area cost `A_L n_L + A_R n_R`, if it beats the leaf cost `leaf`.
fn best_split(prims: &Prims, order: &[u32], centroids: &Aabb, leaf: Real) -> Option<(usize, usize)> {
    let mut best: Option<(Real, usize, usize)> = None;
    for axis in 0..3 {
        let (cmin, extent) = (centroids.min[axis], centroids.max[axis] - centroids.min[axis]);
        if extent.is_nan() || extent <= 0.0 {
            continue;
        }
        let mut bins = [(Aabb::empty(), 0usize); BINS];
        for &i in order {
            let b = (((prims.centroids[i as usize][axis] - cmin) / extent * BINS as Real) as usize).min(BINS - 1);
            bins[b].0.grow(&prims.boxes[i as usize]);
            bins[b].1 += 1;
        }
        // Sweep from the right for suffix areas and counts, then from the left.
        let mut right = [(0.0, 0usize); BINS];
        let (mut acc, mut n) = (Aabb::empty(), 0usize);
        for b in (1..BINS).rev() {
            acc.grow(&bins[b].0);
            n += bins[b].1;
            right[b] = (acc.half_area(), n);
        }
        let (mut acc, mut n) = (Aabb::empty(), 0usize);
        for split in 1..BINS {
            acc.grow(&bins[split - 1].0);
            n += bins[split - 1].1;
            let (ra, rn) = right[split];
            if n == 0 || rn == 0 {
                continue;
            }
            let cost = acc.half_area() * n as Real + ra * rn as Real;
            if best.map_or(true, |(c, _, _)| cost < c) {
                best = Some((cost, axis, split));
            }
        }
    }
    best.filter(|&(cost, _, _)| cost < leaf).map(|(_, axis, split)| (axis, split))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic scatter of small triangles in a 20 m cube.
    fn soup(n: usize) -> Vec<Triangle> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as Real / (1u64 << 53) as Real
        };
        (0..n)
            .map(|i| {
                let c = Vector3::new(next() * 20.0 - 10.0, next() * 20.0 - 10.0, next() * 20.0 - 10.0);
                let mut r = || Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 2.0;
                Triangle::new(c + r(), c + r(), c + r(), i as u32)
            })
            .collect()
    }

    fn brute(tris: &[Triangle], o: &Vector3, d: &Vector3, t_max: Real) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for t in tris {
            if let Some(tt) = t.intersect(o, d, best.map_or(t_max, |h| h.t)) {
                best = Some(Hit { t: tt, tag: t.tag, triangle: 0 });
            }
        }
        best
    }

    #[test]
    fn first_hit_matches_brute_force() {
        let tris = soup(2000);
        let bvh = Bvh::new(tris.clone());
        assert_eq!(bvh.len(), 2000);
        let mut hits = 0;
        for i in 0..2000 {
            let a = i as Real * 0.618_033_988_75 * std::f64::consts::TAU;
            let e = (i as Real * 0.414_213_562_37).fract() * std::f64::consts::PI - std::f64::consts::FRAC_PI_2;
            let d = Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin());
            let o = Vector3::new(0.3, -0.2, 0.1);
            let expect = brute(&tris, &o, &d, 50.0);
            let got = bvh.first_hit(&o, &d, 50.0);
            assert_eq!(got.map(|h| h.tag), expect.map(|h| h.tag), "ray {i}");
            if let (Some(g), Some(x)) = (got, expect) {
                assert!((g.t - x.t).abs() < 1e-12);
                hits += 1;
            }
        }
        assert!(hits > 500, "only {hits} hits: the test scene is too sparse");
    }

    #[test]
    fn axis_parallel_rays_and_range_limit() {
        // A unit square in the plane z = 2, two triangles.
        let p = |x: Real, y: Real| Vector3::new(x, y, 2.0);
        let tris = vec![
            Triangle::new(p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), 7),
            Triangle::new(p(-1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0), 8),
        ];
        let bvh = Bvh::new(tris);
        let up = Vector3::z();
        let h = bvh.first_hit(&Vector3::zeros(), &up, 10.0).unwrap();
        assert!((h.t - 2.0).abs() < 1e-15);
        assert!((bvh.normal(&h) - up).norm() < 1e-15);
        assert!(bvh.first_hit(&Vector3::zeros(), &up, 1.5).is_none());
        assert!(bvh.first_hit(&Vector3::zeros(), &-up, 10.0).is_none());
        assert!(bvh.first_hit(&Vector3::zeros(), &Vector3::x(), 10.0).is_none());
        assert!(Bvh::new(Vec::new()).first_hit(&Vector3::zeros(), &up, 10.0).is_none());
    }
}
