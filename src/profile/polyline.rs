//! A user-drawn profile: an intrados polygon and an extrados offset or
//! drawn, and the simple-polygon check (a sweep over the edges).

use super::{Contour};
use crate::math::{Point2, Real, Vector2};
use crate::{Error, Result};

/// A user-drawn profile: an intrados polygon and an extrados with one vertex
/// per intrados vertex (the intrados offset outward by the lining thickness).
#[derive(Debug, Clone, PartialEq)]
pub struct PolylineProfile {
    pub(super) intrados: Vec<Point2>,
    pub(super) extrados: Vec<Point2>,
    thickness: Real,
}

impl PolylineProfile {
    /// Builds a profile from intrados vertices (`u v`, any orientation; a closed
    /// ring, the last vertex joining the first) and a lining thickness; the
    /// extrados is the mitred outward offset by `thickness`.
    ///
    /// # Errors
    /// Fewer than 3 distinct vertices, non-finite values, zero area, a
    /// non-positive thickness, or an offset that folds over itself (thickness
    /// too large for the contour's tightest bend).
    pub fn new(vertices: Vec<Point2>, thickness: Real) -> Result<Self> {
        if !(thickness.is_finite() && thickness > 0.0) {
            return Err(Error::invalid("lining_thickness", thickness, "must be > 0"));
        }
        let mut ring: Vec<Point2> = Vec::with_capacity(vertices.len());
        for (i, p) in vertices.into_iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(Error::invalid(format!("profile vertex {}", i + 1), format!("({}, {})", p.x, p.y), "must be finite"));
            }
            if ring.last().map_or(true, |q| (p - q).norm() > 1e-9) {
                ring.push(p);
            }
        }
        while ring.len() > 1 && (ring[0] - ring[ring.len() - 1]).norm() <= 1e-9 {
            ring.pop();
        }
        if ring.len() < 3 {
            return Err(Error::invalid("profile", format!("{} distinct vertices", ring.len()), "needs at least 3"));
        }
        let area = Contour::polygon(&ring).area();
        if area.abs() < 1e-9 {
            return Err(Error::invalid("profile", "zero area", "the vertices must enclose the tunnel's clear section"));
        }
        if !is_simple_polygon(&ring) {
            return Err(Error::invalid("profile", format!("{} vertices", ring.len()), "the intrados polyline crosses itself"));
        }
        if area < 0.0 {
            ring.reverse();
        }
        let n = ring.len();
        let mut extrados = Vec::with_capacity(n);
        for i in 0..n {
            let prev = ring[(i + n - 1) % n];
            let next = ring[(i + 1) % n];
            let e0 = (ring[i] - prev).normalize();
            let e1 = (next - ring[i]).normalize();
            let n0 = Vector2::new(e0.y, -e0.x);
            let n1 = Vector2::new(e1.y, -e1.x);
            let bis = n0 + n1;
            let cos_half = (bis.norm() / 2.0).max(0.25);
            let dir = bis.try_normalize(1e-12).unwrap_or(n0);
            extrados.push(ring[i] + dir * (thickness / cos_half));
        }
        let outer = Contour::polygon(&extrados);
        if (outer.area() - area.abs()) <= 0.0 || !is_simple_polygon(&extrados) {
            return Err(Error::invalid(
                "lining_thickness",
                thickness,
                "the outward offset of the drawn intrados folds over itself; use a smaller thickness or a smoother profile",
            ));
        }
        Ok(PolylineProfile { intrados: ring, extrados, thickness })
    }

    /// Intrados vertices, counter-clockwise.
    pub fn intrados_vertices(&self) -> &[Point2] {
        &self.intrados
    }

    /// Extrados vertices, one per intrados vertex.
    pub fn extrados_vertices(&self) -> &[Point2] {
        &self.extrados
    }

    /// Lining thickness used for the offset.
    pub fn thickness(&self) -> Real {
        self.thickness
    }
}

/// True if the closed polygon `ring` (the last vertex joining the first) is
/// simple: no two edges share a point other than the common vertex of
/// adjacent edges. A proper crossing, a vertex on another edge, a vertex
/// visited twice and an edge doubling back over the one before it (collinear
/// overlap) all make it non-simple; repeated consecutive vertices
/// (zero-length edges) are read as one. Fewer than 3 distinct vertices is not
/// a polygon (false).
///
/// O(n log n): the Shamos–Hoey sweep (M. I. Shamos and D. Hoey, *Geometric
/// intersection problems*, 17th FOCS (1976); de Berg et al., *Computational
/// Geometry*, 3rd ed., §2.1), which decides whether any two of n segments
/// intersect by testing only segments that become neighbours in the
/// sweep-line order: the leftmost intersection is between two neighbours
/// before the sweep passes it. Endpoints are swept in lexicographic `(u, v)`
/// order (a vertical edge is read as turned infinitesimally), removals before
/// insertions at the same point; with distinct vertices (checked first, by
/// sorting) two edges sharing an endpoint are adjacent, whose only allowed
/// common point is that vertex (their overlap is checked first, in O(n)).
/// The order of two edges in the sweep is the side of the one inserted later's
/// left endpoint from the other's line, which does not change while they are
/// both in it unless they cross. Orientations are f64 cross products, exact
/// for coordinates on a common grid; an edge touching another within rounding
/// may read as touching (not simple).
pub fn is_simple_polygon(ring: &[Point2]) -> bool {
    let mut v: Vec<Point2> = Vec::with_capacity(ring.len());
    for &p in ring {
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    let n = v.len();
    if n < 3 || !vertices_distinct(&v) {
        return false;
    }
    // Adjacent edges overlap where the second doubles back along the first.
    let doubles_back = (0..n).any(|i| {
        let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
        orient(a, b, c) == 0.0 && (b - a).dot(&(c - b)) < 0.0
    });
    if doubles_back {
        return false;
    }
    let edges: Vec<SweepEdge> = (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            if lex_less(a, b) {
                SweepEdge { l: a, r: b }
            } else {
                SweepEdge { l: b, r: a }
            }
        })
        .collect();
    let mut events: Vec<(Point2, bool, usize)> = Vec::with_capacity(2 * n);
    for (i, e) in edges.iter().enumerate() {
        events.push((e.l, true, i));
        events.push((e.r, false, i));
    }
    // Lexicographic points; at one point removals (false) before insertions.
    events.sort_by(|a, b| a.0.x.total_cmp(&b.0.x).then(a.0.y.total_cmp(&b.0.y)).then(a.1.cmp(&b.1)));
    let sweep = Sweep { edges: &edges, n, touched: std::cell::Cell::new(false) };
    // The keys' `Cell` is the touch flag, not part of their order.
    #[allow(clippy::mutable_key_type)]
    let mut status = std::collections::BTreeSet::new();
    let neighbours = |status: &std::collections::BTreeSet<SweepKey>, key: SweepKey| {
        use std::ops::Bound::{Excluded, Unbounded};
        (status.range(..key).next_back().map(|k| k.edge), status.range((Excluded(key), Unbounded)).next().map(|k| k.edge))
    };
    for (_, insert, i) in events {
        let key = SweepKey { edge: i, sweep: &sweep };
        if insert {
            status.insert(key);
            let (below, above) = neighbours(&status, key);
            if sweep.touched.get() || [below, above].into_iter().flatten().any(|j| sweep.meet(i, j)) {
                return false;
            }
        } else {
            let (below, above) = neighbours(&status, key);
            // An edge not found again: the order broke, i.e. edges crossed
            // within rounding.
            if !status.remove(&key) || sweep.touched.get() {
                return false;
            }
            if let (Some(a), Some(b)) = (below, above) {
                if sweep.meet(a, b) {
                    return false;
                }
            }
        }
    }
    true
}

/// `(b − a) × (c − a)`: positive when `c` is left of `a → b`.
pub(super) fn orient(a: Point2, b: Point2, c: Point2) -> Real {
    (b - a).perp(&(c - a))
}

pub(super) fn lex_less(a: Point2, b: Point2) -> bool {
    a.x < b.x || (a.x == b.x && a.y < b.y)
}

/// No vertex twice (by sorting, O(n log n)).
pub(super) fn vertices_distinct(v: &[Point2]) -> bool {
    let mut sorted: Vec<(Real, Real)> = v.iter().map(|p| (p.x, p.y)).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    sorted.windows(2).all(|w| w[0] != w[1])
}

/// An edge with its endpoints in sweep order (`l` lexicographically first).
struct SweepEdge {
    l: Point2,
    r: Point2,
}

/// The edges of the sweep of [`is_simple_polygon`] and whether two of them
/// were found touching while ordering them.
struct Sweep<'a> {
    edges: &'a [SweepEdge],
    n: usize,
    touched: std::cell::Cell<bool>,
}

impl Sweep<'_> {
    /// Whether edges `i` and `j` (not adjacent) share a point: closed
    /// segments by orientations, collinear overlaps included.
    fn meet(&self, i: usize, j: usize) -> bool {
        if (i + 1) % self.n == j || (j + 1) % self.n == i {
            return false;
        }
        let (a, b) = (&self.edges[i], &self.edges[j]);
        let (o1, o2) = (orient(a.l, a.r, b.l), orient(a.l, a.r, b.r));
        let (o3, o4) = (orient(b.l, b.r, a.l), orient(b.l, b.r, a.r));
        if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
            return true;
        }
        let within = |e: &SweepEdge, p: Point2| !lex_less(p, e.l) && !lex_less(e.r, p);
        (o1 == 0.0 && within(a, b.l)) || (o2 == 0.0 && within(a, b.r)) || (o3 == 0.0 && within(b, a.l)) || (o4 == 0.0 && within(b, a.r))
    }

    /// The sweep order of edges `i` and `j` (below = Less), from the side of
    /// the later-starting edge's left endpoint; a tie that is no shared start
    /// vertex is a touch (recorded, and ordered by index to stay total).
    fn order(&self, i: usize, j: usize) -> std::cmp::Ordering {
        use std::cmp::Ordering;
        if i == j {
            return Ordering::Equal;
        }
        let (a, b) = (&self.edges[i], &self.edges[j]);
        // `later` is above `earlier` when `side` > 0.
        let (earlier, later, flip) = if lex_less(b.l, a.l) || b.l == a.l { (b, a, false) } else { (a, b, true) };
        let mut side = orient(earlier.l, earlier.r, later.l);
        if side == 0.0 && later.l == earlier.l {
            side = orient(earlier.l, earlier.r, later.r);
        }
        if side == 0.0 {
            self.touched.set(true);
            return i.cmp(&j);
        }
        let above = if side > 0.0 { Ordering::Greater } else { Ordering::Less };
        if flip {
            above.reverse()
        } else {
            above
        }
    }
}

/// An edge in the sweep status, ordered by [`Sweep::order`].
#[derive(Clone, Copy)]
struct SweepKey<'a> {
    edge: usize,
    sweep: &'a Sweep<'a>,
}

impl PartialEq for SweepKey<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.edge == other.edge
    }
}

impl Eq for SweepKey<'_> {}

impl PartialOrd for SweepKey<'_> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for SweepKey<'_> {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.sweep.order(self.edge, other.edge)
    }
}
