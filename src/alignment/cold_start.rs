//! The cold start of the point locator ([`super::Alignment::locate_from`]
//! without a usable hint, e.g. points in no particular order): a first
//! station for Newton's method in one hash lookup instead of a k-d tree query.
//!
//! Space near the centreline is cut into cubes of [`CELL`] metres. Every cube
//! whose centre `m` is within [`REACH`] of the curve holds the station `s_m`
//! of the foot of `m` and the station gradient `g = C'/|C'|²` there (found
//! once: the k-d tree, then Newton). A point `q` of the cube starts at
//! `s_m + g·(q − m)`, the first-order foot, off by about `(d/R)·|q − m|` on a
//! curve of radius `R` at distance `d` (centimetres to decimetres), so Newton
//! usually needs one or two steps, as from a warm hint.
//!
//! Where the centreline comes back near itself (a hairpin, a loop, stacked
//! tunnels), a cube may hold points whose nearest curve points lie on
//! different branches. A cube is *ambiguous* when the nearest tabulated
//! stations of its eight corners differ from its centre's by more than
//! [`AMBIGUOUS_SPREAD`]: the surface where the nearest branch changes then
//! crosses the cube. Ambiguous cubes, points farther than [`REACH`], and
//! centrelines whose tube would need more than [`MAX_CELLS`] cubes fall back
//! to the k-d tree, so the start is never worse than before.

use crate::math::{Real, Vector3};
use rustc_hash::FxHashMap;

/// Edge of a cube, metres.
pub const CELL: Real = 3.0;
/// Cubes are kept whose centre is at most this far from the centreline,
/// metres: beyond the usual maximum distance of a lining point.
pub const REACH: Real = 25.0;
/// Largest difference, metres, between the nearest tabulated stations of a
/// cube's corners and of its centre on one branch of the centreline.
pub const AMBIGUOUS_SPREAD: Real = 4.0 * CELL;
/// Cold locates answered by the k-d tree before the cubes are built: sorted
/// scans (one cold start per block of points) and small calls never pay for
/// them (tens of milliseconds for a kilometre of centreline).
pub const BUILD_AFTER: usize = 20_000;
/// Most cubes (about 40 bytes each, 40 MB): a tube of [`REACH`] around about 20 km of
/// centreline. Longer centrelines keep the k-d tree start.
pub const MAX_CELLS: usize = 1_000_000;

/// The cubes and their starting stations (module doc).
#[derive(Clone)]
pub struct ColdStart {
    /// Per cube: the foot station of its centre (NaN for an ambiguous cube)
    /// and the station gradient there.
    cells: FxHashMap<[i32; 3], (Real, [f32; 3])>,
}

impl std::fmt::Debug for ColdStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ColdStart").field("cells", &self.cells.len()).finish()
    }
}

fn cube_of(q: &Vector3) -> Option<[i32; 3]> {
    let k = |v: Real| {
        let c = (v / CELL).floor();
        (c.abs() < Real::from(i32::MAX) - 1.0).then_some(c as i32)
    };
    Some([k(q.x)?, k(q.y)?, k(q.z)?])
}

fn corner(key: [i32; 3], offset: [Real; 3]) -> Vector3 {
    Vector3::new(
        (Real::from(key[0]) + offset[0]) * CELL,
        (Real::from(key[1]) + offset[1]) * CELL,
        (Real::from(key[2]) + offset[2]) * CELL,
    )
}

impl ColdStart {
    /// The cubes around the curve from station `start` to `end`, with `at`
    /// the local curve point at a station (station ≈ arc length), `nearest`
    /// the station of the tabulated point nearest a local point, and `foot`
    /// the foot station and station gradient of a local point from a first
    /// station (`None`: use the first station, with a zero gradient).
    /// `None` when the tube would need more than [`MAX_CELLS`] cubes, or a
    /// coordinate is too large for the cube keys.
    pub fn build(
        start: Real,
        end: Real,
        at: impl Fn(Real) -> Vector3,
        nearest: impl Fn(&Vector3) -> Real,
        foot: impl Fn(&Vector3, Real) -> Option<(Real, Vector3)>,
    ) -> Option<ColdStart> {
        let spacing = REACH / 2.0;
        let radius = REACH + 0.5 * spacing + CELL;
        let per_sample = std::f64::consts::PI * radius * radius * spacing / CELL.powi(3);
        let n = ((end - start) / spacing).ceil().max(1.0);
        if !(n * per_sample <= 2.0 * MAX_CELLS as Real) {
            return None;
        }
        let n = n as usize;
        let samples = (0..=n).map(|k| at(start + (end - start) * k as Real / n as Real));
        let r = (radius / CELL).ceil() as i32;
        let mut cells: FxHashMap<[i32; 3], (Real, [f32; 3])> = FxHashMap::default();
        for c in samples {
            let centre = cube_of(&c)?;
            for di in -r..=r {
                for dj in -r..=r {
                    for dk in -r..=r {
                        let key = [centre[0] + di, centre[1] + dj, centre[2] + dk];
                        if (corner(key, [0.5; 3]) - c).norm_squared() <= radius * radius {
                            cells.insert(key, (Real::NAN, [0.0; 3]));
                        }
                    }
                }
            }
            if cells.len() > MAX_CELLS {
                return None;
            }
        }
        let mut lattice: FxHashMap<[i32; 3], Real> = FxHashMap::default();
        let keys: Vec<[i32; 3]> = cells.keys().copied().collect();
        for key in keys {
            let m = corner(key, [0.5; 3]);
            let s = nearest(&m);
            let mut spread: Real = 0.0;
            for k in 0..8 {
                let at = [key[0] + (k & 1), key[1] + ((k >> 1) & 1), key[2] + ((k >> 2) & 1)];
                let sc = *lattice.entry(at).or_insert_with(|| nearest(&corner(at, [0.0; 3])));
                spread = spread.max((sc - s).abs());
            }
            let cell = if spread > AMBIGUOUS_SPREAD {
                (Real::NAN, [0.0; 3])
            } else {
                let (s, g) = foot(&m, s).unwrap_or((s, Vector3::zeros()));
                (s, [g.x as f32, g.y as f32, g.z as f32])
            };
            cells.insert(key, cell);
        }
        Some(ColdStart { cells })
    }

    /// The starting station for the local point `q`, or `None` when the k-d
    /// tree must answer (module doc).
    #[inline]
    pub fn station(&self, q: &Vector3) -> Option<Real> {
        let key = cube_of(q)?;
        let &(s, g) = self.cells.get(&key)?;
        let d = q - corner(key, [0.5; 3]);
        let s = s + Real::from(g[0]) * d.x + Real::from(g[1]) * d.y + Real::from(g[2]) * d.z;
        s.is_finite().then_some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_near_a_line_starts_within_a_cube_of_its_foot() {
        // A straight line along +x, tabulated every metre.
        let nearest = |p: &Vector3| p.x.clamp(0.0, 200.0).round();
        let coarse = ColdStart::build(0.0, 200.0, |s| Vector3::new(s, 0.0, 0.0), nearest, |_, _| None).unwrap();
        let exact = ColdStart::build(0.0, 200.0, |s| Vector3::new(s, 0.0, 0.0), nearest, |m, _| Some((m.x, Vector3::x()))).unwrap();
        for &(x, y, z) in &[(0.3, 4.0, -2.0), (57.9, -12.0, 6.5), (123.4, 20.0, 0.0), (199.0, 0.1, 0.1)] {
            let s = coarse.station(&Vector3::new(x, y, z)).unwrap();
            assert!((s - x).abs() <= CELL * 0.5 + 0.5 + 1e-9, "({x}, {y}, {z}) starts at {s}");
            let s = exact.station(&Vector3::new(x, y, z)).unwrap();
            assert!((s - x).abs() <= 1e-12, "with the gradient, ({x}, {y}, {z}) starts at its foot, not {s}");
        }
        let cold = coarse;
        assert_eq!(cold.station(&Vector3::new(100.0, REACH + 3.0 * CELL, 0.0)), None, "beyond the reach");
        assert_eq!(cold.station(&Vector3::new(Real::NAN, 0.0, 0.0)), None);
        assert_eq!(cold.station(&Vector3::new(1e300, 0.0, 0.0)), None);
    }

    #[test]
    fn cubes_between_two_branches_are_ambiguous() {
        // A hairpin: out along y = 0, back along y = 10 (stations 0–200, 200–400).
        let at = |s: Real| if s <= 200.0 { Vector3::new(s, 0.0, 0.0) } else { Vector3::new(400.0 - s, 10.0, 0.0) };
        let nearest = |p: &Vector3| {
            let x = p.x.clamp(0.0, 200.0).round();
            if p.y < 5.0 {
                x
            } else {
                400.0 - x
            }
        };
        let cold = ColdStart::build(0.0, 400.0, at, nearest, |_, _| None).unwrap();
        assert_eq!(cold.station(&Vector3::new(100.5, 4.9, 0.5)), None, "the cube straddles y = 5");
        let s = cold.station(&Vector3::new(100.5, -6.0, 0.5)).unwrap();
        assert!((s - 100.5).abs() < 3.0, "{s}");
        let s = cold.station(&Vector3::new(100.5, 16.0, 0.5)).unwrap();
        assert!((s - 299.5).abs() < 3.0, "{s}");
    }

    #[test]
    fn a_tube_beyond_the_cell_budget_is_not_built() {
        let at = |s: Real| Vector3::new(s, 0.0, 0.0);
        assert!(ColdStart::build(0.0, 1e6, at, |p| p.x, |_, _| None).is_none());
        assert!(ColdStart::build(0.0, 1e15, at, |p| p.x, |_, _| None).is_none(), "no allocation per sample first");
    }
}
