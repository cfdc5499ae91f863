//! The per-point records of monitoring and the accumulator that keeps them at
//! the monitored stations.
//!
//! A [`Sample`] is one scan point as the per-point pass sees it: its station,
//! section coordinates `(u, v)` and deviation from the design intrados
//! (positive outside). [`StationSamples`] keeps, for each monitored station
//! `S_k`, the samples whose station is within `half_width` of it (the nearest
//! station when two qualify) and whose `|deviation| ≤ band`; the others are
//! counted and dropped. It is fed point by point ([`StationSamples::push`]),
//! chunk by chunk ([`StationSamples::extend`]), from cut sections
//! ([`StationSamples::push_section`]: the slab already is the selection, every
//! point counts at the section's station), and per-thread accumulators merge
//! ([`StationSamples::merge`]).

use crate::math::{Point2, Real};
use crate::section::Section;
use crate::{Error, Result};

pub use crate::section::DEFAULT_BAND;

/// The default thickness of the slabs at the monitored stations, metres:
/// the lining samples that epochs are compared on and the clearance gauge is
/// checked against (`compare`, `gauge`, and the project file's
/// `[monitoring] thickness`). A metre holds ten times a section's points, so
/// every 10° sector has its median in each epoch; deformations shorter than
/// it along the tunnel are averaged over it.
pub const MONITORING_THICKNESS: Real = 1.0;

/// One measured point: station, section coordinates and deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Station whose section plane holds the point, metres.
    pub station: Real,
    /// Lateral coordinate, metres, positive left.
    pub u: Real,
    /// Vertical coordinate, metres, up.
    pub v: Real,
    /// Signed distance from the design intrados, metres, positive outside.
    pub deviation: Real,
}

/// A kept lining point of one station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiningPoint {
    /// Section coordinates `(u, v)`, metres.
    pub uv: Point2,
    /// Deviation from the design intrados, metres, positive outside.
    pub deviation: Real,
}

/// One epoch's lining points at the monitored stations (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct StationSamples {
    stations: Vec<Real>,
    half_width: Real,
    band: Real,
    points: Vec<Vec<LiningPoint>>,
    left_out: usize,
}

impl StationSamples {
    /// An empty accumulator for `stations` (strictly increasing), keeping
    /// samples within `half_width` of a station and within `band` of the
    /// design intrados.
    ///
    /// # Errors
    /// No stations, a non-finite or non-increasing station, a negative or
    /// non-finite `half_width`, a non-positive `band`.
    pub fn new(stations: Vec<Real>, half_width: Real, band: Real) -> Result<StationSamples> {
        if stations.is_empty() {
            return Err(Error::invalid("stations", "none", "at least one monitored station is needed"));
        }
        for (i, s) in stations.iter().enumerate() {
            if !s.is_finite() {
                return Err(Error::invalid("station", s, "must be finite"));
            }
            if i > 0 && *s <= stations[i - 1] {
                return Err(Error::invalid("station", s, format!("stations must be strictly increasing (after {})", stations[i - 1])));
            }
        }
        if !(half_width.is_finite() && half_width >= 0.0) {
            return Err(Error::invalid("half_width", half_width, "must be ≥ 0 metres"));
        }
        if !(band.is_finite() && band > 0.0) {
            return Err(Error::invalid("band", band, "must be > 0 metres"));
        }
        let points = vec![Vec::new(); stations.len()];
        Ok(StationSamples { stations, half_width, band, points, left_out: 0 })
    }

    /// The accumulator of cut `sections` (one monitored station per section,
    /// in the sections' order, which must be by increasing station), with
    /// every slab point counted at its section's station.
    ///
    /// # Errors
    /// As [`StationSamples::new`].
    pub fn from_sections(sections: &[Section], band: Real) -> Result<StationSamples> {
        let mut acc = StationSamples::new(sections.iter().map(Section::station).collect(), 0.0, band)?;
        for s in sections {
            acc.push_section(s);
        }
        Ok(acc)
    }

    /// The monitored stations.
    pub fn stations(&self) -> &[Real] {
        &self.stations
    }

    /// The band around the design intrados, metres.
    pub fn band(&self) -> Real {
        self.band
    }

    /// The kept points of station `k`.
    pub fn points(&self, k: usize) -> &[LiningPoint] {
        &self.points[k]
    }

    /// Samples near a station but outside the band (not kept).
    pub fn left_out(&self) -> usize {
        self.left_out
    }

    /// The index of the monitored station nearest `s` within `half_width`.
    fn station_index(&self, s: Real) -> Option<usize> {
        let i = self.stations.partition_point(|&x| x < s);
        let near = |k: usize| (s - self.stations[k]).abs();
        let k = match (i.checked_sub(1), (i < self.stations.len()).then_some(i)) {
            (Some(a), Some(b)) => {
                if near(a) <= near(b) {
                    a
                } else {
                    b
                }
            }
            (Some(a), None) => a,
            (None, Some(b)) => b,
            (None, None) => return None,
        };
        (near(k) <= self.half_width).then_some(k)
    }

    /// Adds one sample (ignored unless near a monitored station; counted as
    /// left out when outside the band; NaN samples — flagged points — are
    /// ignored).
    pub fn push(&mut self, s: &Sample) {
        let Some(k) = self.station_index(s.station) else { return };
        self.keep(k, Point2::new(s.u, s.v), s.deviation);
    }

    fn keep(&mut self, k: usize, uv: Point2, deviation: Real) {
        if deviation.abs() <= self.band {
            self.points[k].push(LiningPoint { uv, deviation });
        } else if !deviation.is_nan() {
            self.left_out += 1;
        }
    }

    /// Adds a chunk of samples.
    pub fn extend(&mut self, samples: &[Sample]) {
        for s in samples {
            self.push(s);
        }
    }

    /// Adds every slab point of `section` at the section's station (when it is
    /// within `half_width` of a monitored one).
    pub fn push_section(&mut self, section: &Section) {
        let Some(k) = self.station_index(section.station()) else { return };
        for (p, &d) in section.points.iter().zip(&section.deviations) {
            self.keep(k, Point2::new(p.u, p.v), d);
        }
    }

    /// Appends `other`'s points station by station.
    ///
    /// # Errors
    /// `other` monitors different stations.
    pub fn merge(&mut self, other: StationSamples) -> Result<()> {
        if other.stations != self.stations {
            return Err(Error::invalid("stations", format!("{} stations", other.stations.len()), "the accumulators monitor different stations"));
        }
        for (a, b) in self.points.iter_mut().zip(other.points) {
            a.extend(b);
        }
        self.left_out += other.left_out;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_go_to_the_nearest_station_within_the_half_width_and_band() {
        let mut acc = StationSamples::new(vec![10.0, 20.0], 0.5, 0.5).unwrap();
        let s = |station, deviation| Sample { station, u: 1.0, v: 2.0, deviation };
        acc.extend(&[s(10.2, 0.01), s(19.6, 0.0), s(15.0, 0.0), s(20.1, 0.9), s(10.0, Real::NAN), s(9.5, -0.5)]);
        assert_eq!(acc.points(0).len(), 2);
        assert_eq!(acc.points(1).len(), 1);
        assert_eq!(acc.left_out(), 1);
        let mut other = StationSamples::new(vec![10.0, 20.0], 0.5, 0.5).unwrap();
        other.push(&s(20.0, 0.0));
        acc.merge(other).unwrap();
        assert_eq!(acc.points(1).len(), 2);
        assert!(acc.merge(StationSamples::new(vec![10.0], 0.5, 0.5).unwrap()).is_err());
        assert!(StationSamples::new(vec![20.0, 10.0], 0.5, 0.5).unwrap_err().to_string().contains("increasing"));
    }
}
