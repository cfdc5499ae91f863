//! Shield tunnels: circular linings built of precast segment rings
//! (DESIGN.md "Shield tunnels"). This module owns the ring geometry; it reads
//! no files (`io::rings` does) and takes the design circle as plain numbers
//! ([`DesignCircle`]), so it works for any profile that is a circle.
//!
//! - [`layout`] — which ring a station belongs to: a regular layout or a ring
//!   build log, the rings' faces and mid stations, the segment joints rotated
//!   by each ring's key;
//! - [`collect`] — the scan pass's ring stage: each located point kept, as
//!   compact offsets, in its ring's buffer;
//! - [`fit`] — the robust per-ring ellipse fit (RANSAC over the Halir–Flusser
//!   direct fit, then Levenberg–Marquardt on radial residuals), its circle
//!   fallback, and what is reported from it (offsets, chords, axes, ovality);
//! - [`joints`] — radial steps across the circumferential (ring-to-ring) and
//!   longitudinal (segment) joints;
//! - [`survey`] — the wriggle survey: rings from a few total-station points
//!   each;
//! - [`workflow`] — what every front end calls: the settings in one place,
//!   the measurement from the pass's buffers or a survey to one result, the
//!   tolerances;
//! - [`epochs`] — the change of each ring and joint step between epochs.
//!
//! # Conventions
//! Section coordinates `(u, v)` are the points' own (u left, v up); a ring's
//! points are taken in the section planes their stations give them, which on
//! a curve of radius `Rc` differ from a projection onto the ring's mid plane
//! by `O(w²/Rc)` for a ring of width `w` (0.5 mm for 1.2 m rings on a 300 m
//! curve), and exactly follow the swept design circle. Angles around the
//! design centre are crown-based degrees, positive to `+u`
//! ([`crate::profile::direction_angle_deg`]), in `(−180, 180]`. The radial
//! distance of a point is its distance from the design centre.

pub mod collect;
pub mod epochs;
pub mod fit;
pub mod joints;
pub mod labels;
pub mod layout;
pub mod survey;
pub mod workflow;

pub use collect::{RingBuffers, RingCollector, RingCounts, RingPoint, Selection};
pub use epochs::{compare_rings, JointChange, JointChanges, RingChange, RingChanges, RingEpochs, SectorChange};
pub use fit::{fit_ring, Ellipse, FitKind, FitOptions, RingFit, RingMeasures};
pub use joints::{ring_joint_steps, segment_joint_steps, JointKind, JointOptions, JointStep, Sector};
pub use layout::{LayoutSpec, LogRing, Ring, RingLayout, DEFAULT_FIRST_RING};
pub use survey::{survey_ring, SurveyRing};
pub use workflow::{measure, measure_survey, BeyondTolerance, RingSettings, RingsResult, Tolerances};

use crate::math::{Point2, Real};
use crate::{Error, Result};

/// The design circle of a shield tunnel in section coordinates: its centre,
/// the intrados radius `R` and an optional flat track bed at `v = invert`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignCircle {
    /// Centre `(u, v)`, metres (usually `(0, centre_height)`).
    pub centre: Point2,
    /// Intrados radius `R`, metres; the design diameter is `D = 2R`.
    pub radius: Real,
    /// Height `v` of the track bed, metres, if there is one.
    pub invert: Option<Real>,
}

impl DesignCircle {
    /// The design circle, checked.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when the centre is not finite, the radius
    /// is not a finite number > 0, or the invert is not finite.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::math::Point2;
    /// use tunnelscan::rings::DesignCircle;
    /// let c = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, Some(-2.0)).unwrap();
    /// assert_eq!(c.diameter(), 5.5);
    /// assert_eq!(c.angle_deg(&Point2::new(1.0, 0.0)), 90.0);
    /// assert!(DesignCircle::new(Point2::new(0.0, 0.0), 0.0, None).is_err());
    /// ```
    pub fn new(centre: Point2, radius: Real, invert: Option<Real>) -> Result<DesignCircle> {
        if !(centre.x.is_finite() && centre.y.is_finite()) {
            return Err(Error::invalid("design centre", format!("({}, {})", centre.x, centre.y), "must be finite (metres)"));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Error::invalid("radius", radius, "must be a finite number > 0 (metres)"));
        }
        if let Some(i) = invert.filter(|i| !i.is_finite()) {
            return Err(Error::invalid("invert", i, "must be finite (metres)"));
        }
        Ok(DesignCircle { centre, radius, invert })
    }

    /// The design circle of a profile table whose profiles are all one
    /// circle (`kind = "circle"`, [`crate::profile::Profile::Circle`]):
    /// centre `(0, centre_height)`, its radius and invert.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the profile when a profile is not
    /// a circle or the circles differ along the drive.
    pub fn of_profiles(profiles: &crate::profile::ProfileTable) -> Result<DesignCircle> {
        use crate::profile::Profile;
        let circles: Vec<_> = profiles.profiles().map(|p| if let Profile::Circle(c) = p { Some(*c) } else { None }).collect();
        let Some(first) = circles.first().copied().flatten() else {
            return Err(Error::invalid("profile", "not a circle", "ring fits need kind = \"circle\""));
        };
        if !circles.iter().all(|c| *c == Some(first)) {
            return Err(Error::invalid("profile", "several profiles", "ring fits need one circle along the drive"));
        }
        DesignCircle::new(Point2::new(0.0, first.centre_height), first.radius, first.invert)
    }

    /// The farthest a lining point can be from the centreline, metres
    /// (`2R` plus the centre's distance from it): the deviation stage's
    /// largest distance for a ring pass.
    pub fn reach(&self) -> Real {
        2.0 * self.radius + self.centre.coords.norm()
    }

    /// The design diameter `D = 2R`, metres.
    pub fn diameter(&self) -> Real {
        2.0 * self.radius
    }

    /// The distance of `p` from the design centre (its radial distance), metres.
    pub fn radial(&self, p: &Point2) -> Real {
        (p - self.centre).norm()
    }

    /// The crown-based angle of `p` around the design centre, degrees in
    /// `(−180, 180]`, positive to `+u`.
    pub fn angle_deg(&self, p: &Point2) -> Real {
        crate::profile::direction_angle_deg(&(p - self.centre))
    }

    /// Whether `p` is on or below the track bed raised by `margin` (always
    /// false without a bed).
    pub fn on_bed(&self, p: &Point2, margin: Real) -> bool {
        self.invert.is_some_and(|i| p.y < i + margin)
    }
}

/// `deg` wrapped into `(−180, 180]`.
pub fn wrap_deg(deg: Real) -> Real {
    let w = deg.rem_euclid(360.0);
    if w > 180.0 {
        w - 360.0
    } else {
        w
    }
}

/// The angular extent covered by `angles` (degrees, any range): 360° minus
/// the largest empty gap between consecutive angles around the circle, over
/// the angles in *dense* 5° sectors only: those holding at least a quarter of
/// the count of the sector of a typical angle (the point-weighted mean count
/// `Σc²/Σc`), so that sparse clutter (a few cable points around an otherwise
/// empty part of the ring) does not count as coverage, while few points
/// spread evenly (a survey's 8) all do. 0 for fewer than two distinct
/// angles. Reorders `angles`.
///
/// # Examples
/// ```
/// use tunnelscan::rings::coverage_deg;
/// assert_eq!(coverage_deg(&mut [0.0, 90.0, 180.0, -90.0]), 270.0);
/// assert_eq!(coverage_deg(&mut [10.0]), 0.0);
/// // 50 points a degree over 0°..100°, a stray point at 200°: 100° covered.
/// let mut a: Vec<f64> = (0..5000).map(|k| k as f64 * 0.02).chain([200.0]).collect();
/// assert!((coverage_deg(&mut a) - 100.0).abs() < 0.1);
/// ```
pub fn coverage_deg(angles: &mut [Real]) -> Real {
    const SECTOR: Real = 5.0;
    let mut counts = [0u64; 72];
    for a in angles.iter_mut() {
        *a = a.rem_euclid(360.0);
        if let Some(c) = counts.get_mut((*a / SECTOR) as usize) {
            *c += 1;
        }
    }
    let (sum, sq) = counts.iter().fold((0u64, 0u64), |(s, q), &c| (s + c, q + c * c));
    // A sector is dense when 4c ≥ Σc²/Σc.
    let dense = |a: &Real| counts.get((*a / SECTOR) as usize).is_some_and(|&c| 4 * c * sum >= sq);
    let mut kept: Vec<Real> = angles.iter().copied().filter(dense).collect();
    kept.sort_by(Real::total_cmp);
    let (Some(&first), Some(&last)) = (kept.first(), kept.last()) else { return 0.0 };
    let wrap = first + 360.0 - last;
    let gap = kept.windows(2).map(|w| w[1] - w[0]).fold(wrap, Real::max);
    (360.0 - gap).max(0.0)
}

/// One row of the ring table (DESIGN.md "Shield tunnels"; README "Shield
/// tunnels"): metres, degrees, ovality dimensionless; `None` where the fit
/// gives no value.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RingReport {
    /// The ring number.
    pub ring: i64,
    /// The station it is measured at: a layout ring's mid station, a
    /// surveyed ring's points' mean.
    pub station: Option<Real>,
    /// Points fitted.
    pub points: usize,
    /// Fitted centre minus design centre along `u` (positive left).
    pub offset_u: Option<Real>,
    /// Fitted centre minus design centre along `v` (positive up).
    pub offset_v: Option<Real>,
    /// Chord through the fitted centre along `u`.
    pub diameter_h: Option<Real>,
    /// Chord through the fitted centre along `v`.
    pub diameter_v: Option<Real>,
    /// Full major axis.
    pub major: Option<Real>,
    /// Full minor axis.
    pub minor: Option<Real>,
    /// Major axis from the horizontal, degrees, positive when the `+u` end
    /// is higher, in `(−90, 90]` (an ellipse only).
    pub major_axis_deg: Option<Real>,
    /// `(major − minor) / D` (an ellipse only).
    pub ovality: Option<Real>,
    /// RMS radial residual.
    pub rms: Option<Real>,
    /// Angular extent of its points, degrees.
    pub coverage_deg: Real,
    /// `ellipse`, `circle`, or `None` when nothing was fitted.
    pub fit: Option<&'static str>,
    /// Why it is not an ellipse.
    pub reason: Option<String>,
}

impl RingReport {
    /// The row of ring `ring` measured at `station` with `fit`.
    pub fn new(ring: i64, station: Option<Real>, fit: &RingFit) -> RingReport {
        let m = fit.measures;
        RingReport {
            ring,
            station,
            points: fit.points,
            offset_u: m.map(|m| m.offset_u),
            offset_v: m.map(|m| m.offset_v),
            diameter_h: m.map(|m| m.diameter_h),
            diameter_v: m.map(|m| m.diameter_v),
            major: m.map(|m| m.major),
            minor: m.map(|m| m.minor),
            major_axis_deg: m.and_then(|m| m.major_axis_deg),
            ovality: m.and_then(|m| m.ovality),
            rms: m.map(|m| m.rms),
            coverage_deg: fit.coverage_deg,
            fit: fit.kind.map(FitKind::name),
            reason: fit.reason.clone(),
        }
    }
}

/// Fits every ring of `collector`'s layout from `buffers` (the ring stage's
/// output, [`RingCollector::fit_points`] of each), in parallel; a ring
/// with no points has nulls and says so.
pub fn fit_rings(collector: &RingCollector, buffers: &RingBuffers, opts: &FitOptions) -> Vec<RingReport> {
    use rayon::prelude::*;
    collector
        .layout
        .rings()
        .par_iter()
        .zip(buffers.rings.par_iter())
        .map(|(ring, points)| {
            let fit = if points.is_empty() {
                RingFit::empty(0, 0.0, "no points (the scan does not reach this ring, or none is within the band)")
            } else {
                fit_ring(&collector.fit_points(ring, points), &collector.design, opts)
            };
            RingReport::new(ring.number, Some(ring.mid()), &fit)
        })
        .collect()
}
