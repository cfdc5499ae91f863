//! Epoch comparison (DESIGN.md "Monitoring conventions"): at every monitored
//! station, what each later epoch's lining did relative to the first.
//!
//! # Quantities
//! - **Sector displacement** of epoch `e` in the sector `[from, to)` (angles
//!   around the profile, [`crate::profile`]): `median(deviations of e's points
//!   in the sector) − median(deviations of the first epoch's)`, along the
//!   design normal, metres, positive outward like a deviation. The median, not
//!   the mean, so a few stray returns do not move it. A sector where either
//!   epoch has fewer than [`CompareOptions::min_points`] points gives no number
//!   but the reason ([`Change::insufficient`]).
//! - **Springline chord change**: the measured springline chord (the median
//!   `u` of the lining points within [`CompareOptions::strip`] of the
//!   springline height left of the centre minus that right of it,
//!   [`Radial::measured_chord`](crate::profile::Radial::measured_chord)) of
//!   epoch `e` minus the first's; negative = the walls close (convergence).
//! - **Crown change**: the measured crown height (median `v` of the lining
//!   points within the strip of the crown's `u`) of `e` minus the first's;
//!   negative = settlement.
//! - **Trend** (three or more epochs): the least-squares slope of each change
//!   against the epoch times (or the epoch index `0, 1, 2, …` without times),
//!   the first epoch's change being 0: `b = Σ(xᵢ − x̄)(yᵢ − ȳ) / Σ(xᵢ − x̄)²`,
//!   metres per time unit. `None` when any epoch lacks the value.

use super::samples::{LiningPoint, StationSamples};
use crate::math::Real;
use crate::profile::{median, ProfileTable, Radial};
use crate::{Error, Result};
use serde::Serialize;

/// Options of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOptions {
    /// Width of the angular sectors, degrees (default 10).
    pub sector_deg: Real,
    /// Fewest points a sector (or a springline side, or the crown strip) needs
    /// in every compared epoch to give a number (default 20).
    pub min_points: usize,
    /// Half-height of the springline strip and half-width of the crown strip,
    /// metres (default 0.1).
    pub strip: Real,
    /// Epoch times for the trends (any unit, increasing), one per epoch;
    /// `None` uses the epoch index.
    pub times: Option<Vec<Real>>,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions { sector_deg: 10.0, min_points: 20, strip: 0.1, times: None }
    }
}

/// The most comparison cells (`sectors × stations × epochs`) one comparison
/// holds: each is a median, a count and a reason in memory and a line of
/// `compare_sectors.csv`; 10⁶ cells (36 sectors at 13 888 stations in two
/// epochs) peak at about 1 GB (`compare`, measured).
pub const MAX_COMPARISON_CELLS: usize = 1_000_000;

impl CompareOptions {
    /// Checks the sector width (within `(0, 360]` degrees, at most
    /// [`MAX_SECTORS`](crate::section::stats::MAX_SECTORS) sectors) and that
    /// `stations` stations of `epochs` epochs stay within
    /// [`MAX_COMPARISON_CELLS`]; call it before reading the epochs.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the sector width, the product and the limit.
    pub fn check_size(&self, stations: usize, epochs: usize) -> Result<()> {
        if !(self.sector_deg.is_finite() && self.sector_deg > 0.0 && self.sector_deg <= 360.0) {
            return Err(Error::invalid("sector", self.sector_deg, "must be within (0, 360] degrees"));
        }
        let most = crate::section::stats::MAX_SECTORS;
        let sectors = (360.0 / self.sector_deg).ceil();
        if sectors > most as Real {
            return Err(Error::invalid("sector", self.sector_deg, format!("gives {sectors} sectors, more than the limit of {most} (at least {}°)", 360.0 / most as Real)));
        }
        let cells = (sectors as usize).saturating_mul(stations).saturating_mul(epochs);
        if cells > MAX_COMPARISON_CELLS {
            return Err(Error::invalid(
                "sector",
                self.sector_deg,
                format!("{sectors} sectors × {stations} stations × {epochs} epochs = {cells} cells, more than the limit of {MAX_COMPARISON_CELLS} (use wider sectors or fewer stations)"),
            ));
        }
        Ok(())
    }
}

/// A change of a later epoch relative to the first: a number (metres, or
/// dimensionless for an ovality), or none with the reason.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// The change, metres unless dimensionless (positive outward / wider /
    /// higher).
    pub value: Option<Real>,
    /// Why there is no value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl Change {
    /// A measured change.
    pub fn measured(value: Real) -> Change {
        Change { value: Some(value), reason: None }
    }

    /// No value, and why (too few points, nothing fitted).
    pub fn insufficient(reason: String) -> Change {
        Change { value: None, reason: Some(reason) }
    }
}

/// One sector of one station.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectorComparison {
    /// Start angle, degrees from the crown, positive left.
    pub from_deg: Real,
    /// End angle (excluded), degrees.
    pub to_deg: Real,
    /// Points in the sector, per epoch (the first included).
    pub points: Vec<usize>,
    /// Displacement of each later epoch relative to the first (module doc).
    pub displacement: Vec<Change>,
    /// Trend of the displacement, metres per time unit (three or more epochs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<Real>,
}

/// Trends of one station (three or more epochs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// The unit of the rates' denominator: `epoch` (index) or `time`.
    pub per: &'static str,
    /// Rate of the springline chord change, metres per `per`.
    pub springline_chord: Option<Real>,
    /// Rate of the crown change, metres per `per`.
    pub crown: Option<Real>,
}

/// One monitored station.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StationComparison {
    /// Station, metres.
    pub station: Real,
    /// The sectors from −180° to 180°.
    pub sectors: Vec<SectorComparison>,
    /// Measured springline chord per epoch, metres.
    pub springline_chord: Vec<Option<Real>>,
    /// Springline chord change of each later epoch, metres (negative = closing).
    pub springline_chord_change: Vec<Change>,
    /// Measured crown height per epoch, metres.
    pub crown_height: Vec<Option<Real>>,
    /// Crown height change of each later epoch, metres (negative = settlement).
    pub crown_change: Vec<Change>,
    /// Trends, with three or more epochs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trend: Option<Trend>,
}

/// The comparison of several epochs (module doc).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpochComparison {
    /// Epoch labels, the first is the reference.
    pub labels: Vec<String>,
    /// Epoch times, when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<Real>>,
    /// Sector width, degrees.
    pub sector_deg: Real,
    /// Fewest points for a value.
    pub min_points: usize,
    /// Per station.
    pub stations: Vec<StationComparison>,
}

/// Least-squares slope of `ys` against `xs` (module doc).
fn slope(xs: &[Real], ys: &[Real]) -> Option<Real> {
    let n = xs.len() as Real;
    let (mx, my) = (xs.iter().sum::<Real>() / n, ys.iter().sum::<Real>() / n);
    let sxx: Real = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: Real = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The trend of `changes` (later epochs) with the first epoch at 0.
fn trend_of(xs: Option<&[Real]>, changes: &[Change]) -> Option<Real> {
    let xs = xs?;
    let mut ys = vec![0.0];
    for c in changes {
        ys.push(c.value?);
    }
    slope(xs, &ys)
}

/// A measured figure per epoch with its support (points used), compared with
/// the first epoch.
fn changes(values: &[(Option<Real>, usize)], labels: &[String], min_points: usize, what: &str) -> Vec<Change> {
    let (first, n0) = values[0];
    values[1..]
        .iter()
        .zip(&labels[1..])
        .map(|(&(v, n), label)| {
            if n0 < min_points {
                return Change::insufficient(format!("{what}: epoch {} has {n0} points (minimum {min_points})", labels[0]));
            }
            if n < min_points {
                return Change::insufficient(format!("{what}: epoch {label} has {n} points (minimum {min_points})"));
            }
            match (first, v) {
                (Some(a), Some(b)) => Change::measured(b - a),
                _ => Change::insufficient(format!("{what}: no points")),
            }
        })
        .collect()
}

/// Compares `epochs` (the first is the reference) at their common stations,
/// with the design `profiles` (module doc). `labels` name the epochs.
///
/// # Errors
/// Fewer than two epochs, a label count that differs from the epochs', epochs
/// monitoring different stations, invalid options (sector width outside
/// `(0, 360]` or too many cells, [`CompareOptions::check_size`], a non-positive strip, times not one per epoch or not
/// increasing).
pub fn compare_epochs(profiles: &ProfileTable, epochs: &[StationSamples], labels: &[String], opts: &CompareOptions) -> Result<EpochComparison> {
    if epochs.len() < 2 {
        return Err(Error::invalid("epochs", epochs.len(), "at least two epochs are needed to compare"));
    }
    if labels.len() != epochs.len() {
        return Err(Error::invalid("labels", labels.len(), format!("give one label per epoch ({})", epochs.len())));
    }
    let stations = epochs[0].stations();
    if let Some((i, _)) = epochs.iter().enumerate().find(|(_, e)| e.stations() != stations) {
        return Err(Error::invalid(format!("epoch {}", labels[i]), "stations", "every epoch must be cut at the same stations"));
    }
    opts.check_size(stations.len(), epochs.len())?;
    if !(opts.strip.is_finite() && opts.strip > 0.0) {
        return Err(Error::invalid("strip", opts.strip, "must be > 0 metres"));
    }
    if let Some(t) = &opts.times {
        if t.len() != epochs.len() {
            return Err(Error::invalid("times", t.len(), format!("give one time per epoch ({})", epochs.len())));
        }
        if t.iter().any(|x| !x.is_finite()) || t.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::invalid("times", format!("{t:?}"), "must be finite and strictly increasing"));
        }
    }
    let index: Vec<Real> = (0..epochs.len()).map(|i| i as Real).collect();
    let xs: Option<&[Real]> = (epochs.len() >= 3).then(|| opts.times.as_deref().unwrap_or(&index));
    let n_sec = (360.0 / opts.sector_deg).ceil() as usize;
    let stations = stations
        .iter()
        .enumerate()
        .map(|(k, &station)| {
            let radial = profiles.at(station).radial();
            compare_station(&radial, station, epochs.iter().map(|e| e.points(k)).collect(), labels, n_sec, opts, xs)
        })
        .collect();
    Ok(EpochComparison { labels: labels.to_vec(), times: opts.times.clone(), sector_deg: opts.sector_deg, min_points: opts.min_points, stations })
}

fn compare_station(
    radial: &Radial,
    station: Real,
    epochs: Vec<&[LiningPoint]>,
    labels: &[String],
    n_sec: usize,
    opts: &CompareOptions,
    xs: Option<&[Real]>,
) -> StationComparison {
    // Deviations per epoch and sector (sector k: from −180 + k·w).
    let binned: Vec<Vec<Vec<Real>>> = epochs
        .iter()
        .map(|pts| {
            let mut sec = vec![Vec::new(); n_sec];
            for p in pts.iter() {
                let turn = (radial.angle_deg(&p.uv) + 180.0).rem_euclid(360.0);
                sec[((turn / opts.sector_deg) as usize).min(n_sec - 1)].push(p.deviation);
            }
            sec
        })
        .collect();
    let sectors = (0..n_sec)
        .map(|k| {
            let from_deg = -180.0 + k as Real * opts.sector_deg;
            let to_deg = (from_deg + opts.sector_deg).min(180.0);
            let medians: Vec<(Option<Real>, usize)> = binned
                .iter()
                .map(|sec| {
                    let mut d = sec[k].clone();
                    (median(&mut d), d.len())
                })
                .collect();
            let what = format!("sector {from_deg}° .. {to_deg}°");
            let displacement = changes(&medians, labels, opts.min_points.max(1), &what);
            SectorComparison {
                from_deg,
                to_deg,
                points: medians.iter().map(|m| m.1).collect(),
                rate: trend_of(xs, &displacement),
                displacement,
            }
        })
        .collect();
    let chords: Vec<(Option<Real>, usize)> = epochs
        .iter()
        .map(|pts| {
            let (l, r) = radial.springline_walls(pts.iter().map(|p| p.uv), opts.strip);
            (radial.measured_chord(pts.iter().map(|p| p.uv), opts.strip), l.len().min(r.len()))
        })
        .collect();
    let crowns: Vec<(Option<Real>, usize)> = epochs
        .iter()
        .map(|pts| {
            let strip = radial.crown_strip(pts.iter().map(|p| p.uv), opts.strip);
            (radial.measured_crown(pts.iter().map(|p| p.uv), opts.strip), strip.len())
        })
        .collect();
    let springline_chord_change = changes(&chords, labels, opts.min_points.max(1), "springline chord");
    let crown_change = changes(&crowns, labels, opts.min_points.max(1), "crown");
    let trend = xs.map(|_| Trend {
        per: if opts.times.is_some() { "time" } else { "epoch" },
        springline_chord: trend_of(xs, &springline_chord_change),
        crown: trend_of(xs, &crown_change),
    });
    StationComparison {
        station,
        sectors,
        springline_chord: chords.iter().map(|c| c.0).collect(),
        springline_chord_change,
        crown_height: crowns.iter().map(|c| c.0).collect(),
        crown_change,
        trend,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::Sample;
    use crate::profile::{ArchParams, Profile};

    /// Samples on the paper's arch every 0.25° of the arch and on both walls
    /// every 1 cm, each displaced by `dev(angle)` along the outward normal.
    fn epoch(dev: impl Fn(Real) -> Real) -> StationSamples {
        let (h, a) = (1.56, 4.0);
        let mut acc = StationSamples::new(vec![100.0], 0.5, 0.5).unwrap();
        for k in 0..720 {
            let phi: Real = -89.875 + k as Real * 0.25;
            let r = a + dev(phi);
            let t = phi.to_radians();
            acc.push(&Sample { station: 100.0, u: r * t.sin(), v: h + r * t.cos(), deviation: dev(phi) });
        }
        for k in 0..156 {
            let v = 0.005 + k as Real * 0.01;
            for side in [1.0, -1.0] {
                let d = dev(side * 90.0);
                acc.push(&Sample { station: 100.0, u: side * (a + d), v, deviation: d });
            }
        }
        acc
    }

    #[test]
    fn sector_displacement_chord_and_crown_changes_and_trend() {
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let labels: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let e0 = epoch(|_| 0.0);
        // A uniform inward move of 5 mm, then 10 mm; 2 mm outward on the
        // sector [30°, 40°) only in the last epoch.
        let e1 = epoch(|_| -0.005);
        let e2 = epoch(|phi| if (30.0..40.0).contains(&phi) { 0.002 } else { -0.010 });
        // 16 points per side in the springline strip, 12 in the crown strip.
        let opts = CompareOptions { min_points: 5, ..CompareOptions::default() };
        let c = compare_epochs(&table, &[e0, e1, e2], &labels, &opts).unwrap();
        let st = &c.stations[0];
        assert_eq!(st.sectors.len(), 36);
        let sec = |deg: Real| st.sectors.iter().find(|s| s.from_deg <= deg && deg < s.to_deg).unwrap();
        assert!((sec(35.0).displacement[1].value.unwrap() - 0.002).abs() < 1e-12);
        assert!((sec(-35.0).displacement[0].value.unwrap() + 0.005).abs() < 1e-12);
        assert!((sec(-35.0).rate.unwrap() + 0.005).abs() < 1e-12);
        // The floor has no points: no number, the reason instead.
        let floor = sec(179.0);
        assert_eq!(floor.points, vec![0, 0, 0]);
        assert!(floor.displacement[0].value.is_none() && floor.displacement[0].reason.as_ref().unwrap().contains("0 points"));
        // Both walls move 5 mm then 10 mm inward: the chord closes by 10 and 20 mm.
        // (The chord's middle points are wall points; the crown strip's arch
        // points move radially, cos 0.7° of vertically.)
        assert!((st.springline_chord_change[0].value.unwrap() + 0.010).abs() < 1e-9);
        assert!((st.springline_chord_change[1].value.unwrap() + 0.020).abs() < 1e-9);
        assert!((st.crown_change[1].value.unwrap() + 0.010).abs() < 1e-5);
        let t = st.trend.as_ref().unwrap();
        assert_eq!(t.per, "epoch");
        assert!((t.springline_chord.unwrap() + 0.010).abs() < 1e-9);
        let few = compare_epochs(&table, &[epoch(|_| 0.0), epoch(|_| 0.0)], &labels[..2], &CompareOptions::default()).unwrap();
        assert!(few.stations[0].springline_chord_change[0].reason.as_ref().unwrap().contains("minimum 20"));
        assert!(compare_epochs(&table, &[epoch(|_| 0.0)], &labels[..1], &CompareOptions::default()).is_err());
    }
}
