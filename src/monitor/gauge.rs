//! The clearance gauge (DESIGN.md "Monitoring conventions"): a structure or
//! vehicle gauge polygon in section coordinates `(u, v)`, checked at every
//! monitored station against the measured lining.
//!
//! # Clearance
//! The clearance of a lining point `p` is the signed distance from the gauge
//! polygon to `p` ([`Contour::signed_distance`]): positive outside the gauge
//! (room to spare), **negative inside it (an intrusion)**. Only points whose
//! foot on the design intrados lies on the walls or the arch are checked
//! ([`Developed::position`]): the road the gauge stands on is not an
//! intrusion. On a circle profile the gauge stands on the track bed
//! (`invert`): the points whose foot is on the circle below the bed's ends
//! are not checked. A circle without a track bed gives the gauge nothing to
//! stand on (its development is the whole circle), and is refused.
//!
//! A single return can be off by the scanner's noise (the minimum over raw
//! points is biased low by two to three noise σ), so clearances are taken on
//! the measured lining smoothed by a **centred running median**: each checked
//! point `p` at angle `φ` around the profile is replaced by `f + m n̂`, where
//! `f` and `n̂` are the foot of `p` on the design intrados and the outward
//! normal there ([`Contour::foot`]) and `m(φ)` the median deviation of the
//! points with angles in `[φ − w, φ + w]` ([`GaugeOptions::window_deg`],
//! default 0.5°). Being centred, the median follows a lining whose deviation
//! varies linearly across the window without bias, and the smoothed
//! curve is evaluated finely, so the sharp minimum of the clearance near a
//! gauge corner is not averaged away as a fixed angular bin would. The
//! station's **minimum clearance** is the least clearance of the smoothed
//! lining `d(φ) + m(φ) n̂(φ)` (`d(φ)` the design intrados point at angle `φ`,
//! [`Radial::design_point`](crate::profile::Radial::design_point)) sampled
//! at the multiples of [`GaugeOptions::step_deg`] (default 0.01°) within the
//! angles that were scanned (the same angles at every station and epoch);
//! the **intruding points** are the points whose smoothed
//! position `f + m n̂` is inside the gauge, reported with their measured
//! `(u, v)` and that clearance. A window holding fewer than
//! [`GaugeOptions::min_points`] points gives nothing. The windows do not wrap
//! past ±180° (the floor, never checked).
//!
//! # Cost
//! `d(φ)`, `n̂(φ)` and the clearance of `d(φ)` depend on the profile only, so
//! they are computed once per distinct profile on its stations' angles
//! (a lattice), not once per station. A sample is evaluated only when it
//! can lower the station's minimum: the clearance is a signed distance, so
//! 1-Lipschitz, and `d + m n̂` is `|m|` from `d`, hence clearance ≥
//! clearance(`d`) − `|m|`.

use super::samples::StationSamples;
use crate::math::{Point2, Real, Vector2};
use crate::profile::{is_simple_polygon, Contour, Developed, Profile, ProfileTable};
use std::ops::RangeInclusive;
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;

/// A closed gauge polygon, counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Gauge {
    vertices: Vec<Point2>,
    contour: Contour,
}

impl Gauge {
    /// A gauge through `vertices` (`(u, v)` metres, either orientation, the
    /// last joining the first).
    ///
    /// # Errors
    /// Fewer than 3 distinct vertices, a non-finite coordinate, zero area, or
    /// edges that cross.
    pub fn new(vertices: Vec<Point2>) -> Result<Gauge> {
        let mut ring: Vec<Point2> = Vec::with_capacity(vertices.len());
        for (i, p) in vertices.into_iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(Error::invalid(format!("gauge vertex {}", i + 1), format!("({}, {})", p.x, p.y), "must be finite"));
            }
            if ring.last().map_or(true, |q| (p - q).norm() > 1e-9) {
                ring.push(p);
            }
        }
        while ring.len() > 1 && (ring[0] - ring[ring.len() - 1]).norm() <= 1e-9 {
            ring.pop();
        }
        if ring.len() < 3 {
            return Err(Error::invalid("gauge", format!("{} distinct vertices", ring.len()), "needs at least 3"));
        }
        let area = Contour::polygon(&ring).area();
        if area.abs() < 1e-9 {
            return Err(Error::invalid("gauge", "zero area", "the vertices must enclose the gauge"));
        }
        if !is_simple_polygon(&ring) {
            return Err(Error::invalid("gauge", "crossing edges", "the polygon must not cross itself"));
        }
        if area < 0.0 {
            ring.reverse();
        }
        let contour = Contour::polygon(&ring);
        Ok(Gauge { vertices: ring, contour })
    }

    /// The parametric gauge: a rectangle `width` wide centred on `u = 0`, from
    /// `v = base` up to `base + height`, its two top corners cut by 45°
    /// chamfers of leg `chamfer` (0 for a plain rectangle).
    ///
    /// # Errors
    /// A non-positive width or height, a negative chamfer or one over half
    /// the width or over the height, a non-finite value.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::math::Point2;
    /// use tunnelscan::monitor::Gauge;
    /// let g = Gauge::rectangle(6.0, 4.5, 1.0, 0.0).unwrap();
    /// assert_eq!(g.vertices().len(), 6);
    /// assert!((g.clearance(&Point2::new(0.0, 5.0)) - 0.5).abs() < 1e-12);
    /// assert!((g.clearance(&Point2::new(2.9, 1.0)) + 0.1).abs() < 1e-12);
    /// ```
    pub fn rectangle(width: Real, height: Real, chamfer: Real, base: Real) -> Result<Gauge> {
        for (name, v) in [("gauge width", width), ("gauge height", height)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be > 0 metres"));
            }
        }
        if !base.is_finite() {
            return Err(Error::invalid("gauge base", base, "must be finite"));
        }
        if !(chamfer.is_finite() && chamfer >= 0.0 && chamfer < width / 2.0 && chamfer < height) {
            return Err(Error::invalid("gauge chamfer", chamfer, format!("must satisfy 0 ≤ chamfer < min(width/2, height) = {}", (width / 2.0).min(height))));
        }
        let (w, top) = (width / 2.0, base + height);
        let p = Point2::new;
        let mut v = vec![p(-w, base), p(w, base)];
        if chamfer > 0.0 {
            v.extend([p(w, top - chamfer), p(w - chamfer, top), p(-w + chamfer, top), p(-w, top - chamfer)]);
        } else {
            v.extend([p(w, top), p(-w, top)]);
        }
        Gauge::new(v)
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Point2] {
        &self.vertices
    }

    /// The clearance of `p`: signed distance from the gauge, positive outside,
    /// negative inside (an intrusion).
    pub fn clearance(&self, p: &Point2) -> Real {
        self.contour.signed_distance(p)
    }
}

/// Options of the gauge check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaugeOptions {
    /// Half-width of the running median's window, degrees (default 0.5).
    pub window_deg: Real,
    /// Angular step of the smoothed lining's samples, degrees (default 0.01).
    pub step_deg: Real,
    /// Fewest points a window needs (default 5).
    pub min_points: usize,
}

impl Default for GaugeOptions {
    fn default() -> Self {
        GaugeOptions { window_deg: 0.5, step_deg: 0.01, min_points: 5 }
    }
}

/// The running median over a window of angles moving forward over points
/// sorted by angle: [`Window::median`] at increasing `phi`. The window's
/// deviations are kept sorted as points enter and leave it, so a step costs
/// a binary search and a shift, not a selection over the whole window.
#[derive(Default)]
struct Window {
    /// The points in the window are `lo..hi`.
    lo: usize,
    hi: usize,
    /// Their deviations, in `total_cmp` order.
    sorted: Vec<Real>,
}

impl Window {
    /// Where `d` goes in [`Window::sorted`]: before the values above it, at
    /// the first equal one.
    fn rank(&self, d: Real) -> usize {
        self.sorted.partition_point(|x| x.total_cmp(&d).is_lt())
    }

    /// The median deviation of the points `pts` (sorted by angle) with angles
    /// in `[phi − w, phi + w]`, if at least `min` of them; `phi` must not
    /// decrease from one call to the next. The same value as
    /// [`crate::profile::median`] of the window's deviations.
    fn median(&mut self, pts: &[(Real, Point2, Real)], phi: Real, w: Real, min: usize) -> Option<Real> {
        while self.hi < pts.len() && pts[self.hi].0 <= phi + w {
            let d = pts[self.hi].2;
            self.sorted.insert(self.rank(d), d);
            self.hi += 1;
        }
        while self.lo < self.hi && pts[self.lo].0 < phi - w {
            let at = self.rank(pts[self.lo].2);
            self.sorted.remove(at);
            self.lo += 1;
        }
        let n = self.sorted.len();
        if n == 0 || n < min {
            return None;
        }
        Some(if n % 2 == 0 { 0.5 * (self.sorted[n / 2 - 1] + self.sorted[n / 2]) } else { self.sorted[n / 2] })
    }
}

/// A lining point inside the gauge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Intrusion {
    /// Measured lateral coordinate, metres.
    pub u: Real,
    /// Measured vertical coordinate, metres.
    pub v: Real,
    /// Its smoothed clearance, metres (negative; module doc).
    pub clearance: Real,
}

/// The gauge check at one station (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaugeCheck {
    /// Station, metres.
    pub station: Real,
    /// Lining points checked (walls and arch).
    pub points: usize,
    /// Minimum clearance, metres (negative = intrusion); `None` without a
    /// window holding enough points.
    pub min_clearance: Option<Real>,
    /// Angle around the profile of the point of the minimum clearance, degrees.
    pub at_deg: Option<Real>,
    /// The intruding points.
    pub intrusions: Vec<Intrusion>,
}

/// The design lining at the angles `k · step` of one profile (module doc,
/// "Cost"): for each, the design intrados point `d(φ)`, the outward normal
/// `n̂(φ)` at its foot, and the clearance of `d(φ)`; `None` where the ray
/// misses the intrados.
struct Lattice {
    /// The `k` of `rows[0]`.
    first: i64,
    rows: Vec<Option<(Point2, Vector2, Real)>>,
}

impl Lattice {
    fn new(profile: &Profile, gauge: &Gauge, step: Real, ks: RangeInclusive<i64>) -> Lattice {
        let (radial, intrados) = (profile.radial(), profile.intrados());
        let first = *ks.start();
        let rows = ks
            .map(|k| radial.design_point(k as Real * step).map(|d| (d, intrados.foot(&d).normal, gauge.clearance(&d))))
            .collect();
        Lattice { first, rows }
    }

    fn at(&self, k: i64) -> Option<(Point2, Vector2, Real)> {
        usize::try_from(k - self.first).ok().and_then(|i| self.rows.get(i).copied().flatten())
    }
}

/// The multiples `k · step` within `[first, last]` degrees.
fn lattice_range(first: Real, last: Real, step: Real) -> RangeInclusive<i64> {
    (first / step).ceil() as i64..=(last / step).floor() as i64
}

/// Checks `gauge` at every station of `samples` (module doc).
///
/// # Errors
/// Invalid options; a profile whose intrados does not meet the road level
/// ([`Developed::new`]); a circle profile without a track bed.
pub fn check_gauge(gauge: &Gauge, profiles: &ProfileTable, samples: &StationSamples, opts: &GaugeOptions) -> Result<Vec<GaugeCheck>> {
    if !(opts.window_deg.is_finite() && opts.window_deg > 0.0 && opts.window_deg <= 180.0) {
        return Err(Error::invalid("gauge window", opts.window_deg, "must be within (0, 180] degrees"));
    }
    if !(opts.step_deg.is_finite() && opts.step_deg >= 1e-4 && opts.step_deg <= 10.0) {
        return Err(Error::invalid("gauge step", opts.step_deg, "must be within [0.0001, 10] degrees"));
    }
    let (w, min, step) = (opts.window_deg, opts.min_points, opts.step_deg);
    // Each station's profile, its (angle, measured point, deviation) of the
    // wall and arch points, by angle, and the lattice angles `k` they span
    // (none without points). Stations are independent: one per thread.
    type Station = (Profile, Vec<(Real, Point2, Real)>, Option<RangeInclusive<i64>>);
    let stations: Vec<Station> = samples
        .stations()
        .par_iter()
        .enumerate()
        .map(|(k, &station)| {
            let profile = profiles.at(station);
            if let Profile::Circle(c) = &profile {
                if c.invert.is_none() {
                    return Err(Error::invalid(
                        format!("profile at station {station}"),
                        "circle without a track bed",
                        "a gauge stands on the track bed: give the circle profile an `invert`",
                    ));
                }
            }
            let (developed, radial) = (Developed::new(&profile)?, profile.radial());
            let mut pts: Vec<(Real, Point2, Real)> = samples
                .points(k)
                .iter()
                .filter(|p| developed.position(&p.uv).is_some())
                .map(|p| (radial.angle_deg(&p.uv), p.uv, p.deviation))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let ks = pts.first().zip(pts.last()).map(|(first, last)| lattice_range(first.0, last.0, step));
            Ok((profile, pts, ks))
        })
        .collect::<Result<_>>()?;
    // One lattice per distinct profile, over the angles of all its stations.
    let mut distinct: Vec<(&Profile, i64, i64)> = Vec::new();
    let mut lattice_of = Vec::with_capacity(stations.len());
    for (profile, _, ks) in &stations {
        let i = distinct.iter().position(|d| d.0 == profile).unwrap_or_else(|| {
            distinct.push((profile, i64::MAX, i64::MIN));
            distinct.len() - 1
        });
        if let Some(ks) = ks {
            distinct[i].1 = distinct[i].1.min(*ks.start());
            distinct[i].2 = distinct[i].2.max(*ks.end());
        }
        lattice_of.push(i);
    }
    let lattices: Vec<Lattice> = distinct.par_iter().map(|&(p, k0, k1)| Lattice::new(p, gauge, step, k0..=k1)).collect();
    stations
        .par_iter()
        .zip(samples.stations())
        .zip(lattice_of)
        .map(|(((profile, pts, ks), &station), l)| {
            let lattice = &lattices[l];
            // The smoothed lining on the lattice of angles.
            let mut best: Option<(Real, Real)> = None;
            if let Some(ks) = ks {
                let mut window = Window::default();
                for k in ks.clone() {
                    let phi = k as Real * step;
                    let Some(m) = window.median(pts, phi, w, min) else { continue };
                    let Some((d, normal, design)) = lattice.at(k) else { continue };
                    // The bound of the module doc, with a nanometre to spare
                    // for rounding: this sample cannot be the least.
                    if best.is_some_and(|(c, _)| design - m.abs() > c + 1e-9) {
                        continue;
                    }
                    let c = gauge.clearance(&(d + normal * m));
                    if best.map_or(true, |(x, _)| c < x) {
                        best = Some((c, phi));
                    }
                }
            }
            // The points whose smoothed position is inside the gauge.
            let intrados = profile.intrados();
            let mut window = Window::default();
            let mut intrusions = Vec::new();
            for &(phi, uv, _) in pts {
                let Some(m) = window.median(pts, phi, w, min) else { continue };
                let foot = intrados.foot(&uv);
                let c = gauge.clearance(&(foot.point + foot.normal * m));
                if c < 0.0 {
                    intrusions.push(Intrusion { u: uv.x, v: uv.y, clearance: c });
                }
            }
            Ok(GaugeCheck { station, points: pts.len(), min_clearance: best.map(|b| b.0), at_deg: best.map(|b| b.1), intrusions })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::Sample;
    use crate::profile::{ArchParams, Profile};

    proptest::proptest! {
        /// The running median is the median of the window's deviations at
        /// every step, whatever the angles (ties included) and step sizes.
        #[test]
        fn the_running_median_is_the_windows_median(
            angles in proptest::collection::vec(0u16..400, 0..300),
            devs in proptest::collection::vec(-20i8..20, 300),
            steps in proptest::collection::vec(0u16..30, 1..80),
            w10 in 1u16..60, min in 0usize..8,
        ) {
            let mut pts: Vec<(Real, Point2, Real)> =
                angles.iter().zip(&devs).map(|(&a, &d)| (a as Real * 0.1, Point2::origin(), d as Real * 1e-3)).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let w = w10 as Real * 0.1;
            let mut window = Window::default();
            let mut phi = -3.0;
            for s in steps {
                phi += s as Real * 0.1;
                let mut inside: Vec<Real> = pts.iter().filter(|p| p.0 >= phi - w && p.0 <= phi + w).map(|p| p.2).collect();
                let expected = if inside.len() < min.max(1) { None } else { crate::profile::median(&mut inside) };
                proptest::prop_assert_eq!(window.median(&pts, phi, w, min), expected);
            }
        }
    }

    #[test]
    fn each_station_is_checked_against_its_own_profile() {
        // Two stations, two templates (one lattice each): each station's
        // result is that of a table holding only its profile.
        let wide = ArchParams { arch_radius: 4.6, road_width: 8.6, ..ArchParams::PAPER };
        let keyed = ProfileTable::keyed(vec![(0.0, Profile::Arch(ArchParams::PAPER)), (10.0, Profile::Arch(wide))]).unwrap();
        let mut acc = StationSamples::new(vec![0.0, 20.0], 0.5, 0.5).unwrap();
        for (station, a) in [(0.0, 4.0), (20.0, 4.3)] {
            for k in 0..1800 {
                let t = (-89.95 + k as Real * 0.1).to_radians();
                let d = 0.002 * (7.0 * t).sin();
                acc.push(&Sample { station, u: (a + d) * t.sin(), v: 1.56 + (a + d) * t.cos(), deviation: d });
            }
        }
        let g = Gauge::rectangle(6.4, 4.9, 1.2, 0.0).unwrap();
        let both = check_gauge(&g, &keyed, &acc, &GaugeOptions::default()).unwrap();
        for (k, profile) in [Profile::Arch(ArchParams::PAPER), Profile::Arch(wide)].into_iter().enumerate() {
            let alone = check_gauge(&g, &ProfileTable::constant(profile), &acc, &GaugeOptions::default()).unwrap();
            assert_eq!(both[k], alone[k]);
        }
        assert!(both[1].min_clearance.unwrap() > both[0].min_clearance.unwrap() + 0.2);
    }

    #[test]
    fn gauge_validation_names_the_problem() {
        assert!(Gauge::rectangle(6.0, 4.0, 3.0, 0.0).unwrap_err().to_string().contains("chamfer"));
        assert!(Gauge::rectangle(-1.0, 4.0, 0.0, 0.0).unwrap_err().to_string().contains("width"));
        let bow = vec![Point2::new(0.0, 0.0), Point2::new(2.0, 2.0), Point2::new(2.0, 0.0), Point2::new(0.0, 1.0)];
        assert!(Gauge::new(bow).unwrap_err().to_string().contains("cross"));
        // Clockwise input is turned counter-clockwise: inside is still negative.
        let cw = Gauge::new(vec![Point2::new(0.0, 0.0), Point2::new(0.0, 1.0), Point2::new(1.0, 1.0), Point2::new(1.0, 0.0)]).unwrap();
        assert!((cw.clearance(&Point2::new(0.5, 0.5)) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn an_inward_dent_at_the_haunch_intrudes_and_the_road_does_not() {
        // Arch points every 0.1° (radius 4 about (0, 1.56)), 0.3 m inward over
        // 40°–50°; road points on v = 0 inside the gauge's footprint.
        let mut acc = StationSamples::new(vec![0.0], 0.5, 0.5).unwrap();
        for k in 0..1800 {
            let phi: Real = -89.95 + k as Real * 0.1;
            let d = if (40.0..50.0).contains(&phi) { -0.3 } else { 0.0 };
            let t = phi.to_radians();
            acc.push(&Sample { station: 0.0, u: (4.0 + d) * t.sin(), v: 1.56 + (4.0 + d) * t.cos(), deviation: d });
        }
        for k in 0..60 {
            acc.push(&Sample { station: 0.0, u: -3.0 + k as Real * 0.1, v: 0.0, deviation: 0.0 });
        }
        let g = Gauge::rectangle(6.4, 4.9, 1.2, 0.0).unwrap();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        // A window of ±0.515° holds 11 samples, its edges (odd thousandths)
        // never on a sample angle (x.x5°) nor on a lattice one (0.01°).
        let opts = GaugeOptions { window_deg: 0.515, ..GaugeOptions::default() };
        let c = &check_gauge(&g, &table, &acc, &opts).unwrap()[0];
        assert_eq!(c.points, 1800);
        // Closed form: the chamfer edge from (3.2, 3.7) to (2, 4.9) is the line
        // u + v = 6.9 with outward normal (1, 1)/√2; a dented point at radius
        // 3.7 and angle φ is (u + v − 6.9)/√2 from it, least at the dent's
        // edges (u + v is largest at 45°). The running median is −0.3 m
        // where the window holds more dented than design points: on the
        // smoothed curve from 40.04° (window 39.525°–40.555°: 6 of 11 dented)
        // to 49.96°; at the points, from 40.05° to 49.95°.
        let r: Real = 3.7;
        let at = |phi: Real| (r * phi.to_radians().sin() + 1.56 + r * phi.to_radians().cos() - 6.9) / 2f64.sqrt();
        let expect = at(40.04);
        assert!(expect < -0.08);
        assert!((c.min_clearance.unwrap() - expect).abs() < 2e-5, "{:?} vs {expect}", c.min_clearance);
        assert!([40.04, 49.96].iter().any(|d| (c.at_deg.unwrap() - d).abs() < 0.011), "{:?}", c.at_deg);
        assert_eq!(c.intrusions.len(), 100);
        assert!(c.intrusions.iter().all(|i| i.clearance < 0.0 && i.u > 0.0 && i.v > 3.0));
        // The design lining clears the gauge everywhere.
        let mut design = StationSamples::new(vec![0.0], 0.5, 0.5).unwrap();
        for k in 0..1800 {
            let t = (-89.95 + k as Real * 0.1).to_radians();
            design.push(&Sample { station: 0.0, u: 4.0 * t.sin(), v: 1.56 + 4.0 * t.cos(), deviation: 0.0 });
        }
        let d = &check_gauge(&g, &table, &design, &GaugeOptions::default()).unwrap()[0];
        assert!(d.min_clearance.unwrap() > 0.1 && d.intrusions.is_empty());
    }
}
