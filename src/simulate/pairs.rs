//! Control-point pairs of a simulated scan: feature points of the design
//! intrados (the BIM side, target) and where a surveyor picks them in the scan
//! (the source), with optional picking noise — the paper's nine pairs "at the
//! entrance, exit, tunnel centreline, etc." (§4.4).
//!
//! Features are placed on the design contour by direction from the profile's
//! centre ([`Profile::centre`](crate::profile::Profile::centre): the arch
//! centre `(0, h)` of the template, the intrados centroid of a drawn profile):
//! the crown straight up (0°), the springings level left and right (±90°),
//! the road centre straight down (180°). Targets are taken as stable: a
//! feature inside a deformed range is **not** displaced, so the pairs carry
//! only the transform and the picking noise.

use super::rng::Rng;
use super::{xyz, STREAM_PICK};
use crate::alignment::{Alignment, Plane};
use crate::math::{Point3, Real, Vector3};
use crate::profile::ProfileTable;
use crate::registration::{ControlPair, Transform};
use crate::{Error, Result};

/// Distance of the portal features inside the end stations, metres.
pub const PORTAL_INSET: Real = 1.0;

/// A feature point of the design intrados, in section coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Feature {
    /// Unique name, e.g. `portal-start-crown`.
    pub id: String,
    /// Station, metres.
    pub station: Real,
    /// Lateral coordinate `u` (positive left), metres.
    pub u: Real,
    /// Vertical coordinate `v`, metres.
    pub v: Real,
}

/// One simulated pair with its truth.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimulatedPair {
    /// The feature's name.
    pub id: String,
    /// Station of the feature, metres.
    pub station: Real,
    /// Lateral coordinate `u`, metres.
    pub u: Real,
    /// Vertical coordinate `v`, metres.
    pub v: Real,
    /// The feature in the BIM frame (target), metres.
    #[serde(serialize_with = "xyz")]
    pub bim: Point3,
    /// The picked point in the scan frame (source), metres: the exact image
    /// `T⁻¹(bim)` plus [`SimulatedPair::pick_error`].
    #[serde(serialize_with = "xyz")]
    pub scan: Point3,
    /// The picking error added in the scan frame, metres.
    #[serde(serialize_with = "xyz")]
    pub pick_error: Vector3,
}

impl SimulatedPair {
    /// The pair as registration takes it (scan = source, BIM = target, weight 1).
    pub fn to_control_pair(&self) -> ControlPair {
        ControlPair::new(self.id.clone(), self.scan, self.bim)
    }
}

/// The default nine features, spread along the tunnel and not collinear: at
/// both portals ([`PORTAL_INSET`] inside the first and last station) the crown and both springings; the
/// crown at one and two thirds of the length; the road centre at mid-length.
///
/// # Errors
/// A profile on which a feature direction does not meet the intrados (a drawn
/// profile whose centroid lies outside it).
pub fn default_features(alignment: &Alignment, profiles: &ProfileTable) -> Result<Vec<Feature>> {
    let (start, end) = (alignment.start(), alignment.end());
    let l = end - start;
    // Portal features sit just inside the tunnel, so that every feature
    // locates on the alignment (a point at the very first station may fall a
    // rounding error before it).
    let inset = PORTAL_INSET.min(l / 10.0);
    let (s0, s1) = (start + inset, end - inset);
    let (up, left, right, down) = (0.0, 90.0, -90.0, 180.0);
    let plan = [
        ("portal-start-crown", s0, up),
        ("portal-start-springing-left", s0, left),
        ("portal-start-springing-right", s0, right),
        ("vault-crown-1", start + l / 3.0, up),
        ("road-centre", start + l / 2.0, down),
        ("vault-crown-2", start + 2.0 * l / 3.0, up),
        ("portal-end-crown", s1, up),
        ("portal-end-springing-left", s1, left),
        ("portal-end-springing-right", s1, right),
    ];
    plan.iter()
        .map(|&(id, station, dir)| {
            let profile = profiles.at(station);
            let q = profile.radial().design_point(dir).ok_or_else(|| {
                Error::Degenerate(format!(
                    "cannot place feature `{id}` at station {station}: the ray from the profile's centre does not meet its intrados"
                ))
            })?;
            Ok(Feature { id: id.to_string(), station, u: q.x, v: q.y })
        })
        .collect()
}

/// Places `features` in the BIM frame and picks them in the scan frame:
/// `bim = C(s) + u·û + v·v̂` (the section frame at the feature's station,
/// [`Plane::Normal`]), `scan = T⁻¹(bim) + e` with `T` the scan→BIM
/// `transform` and `e` isotropic Gaussian with standard deviation
/// `pick_noise` (metres) per axis, drawn from `seed` (one stream per feature, so
/// the pairs do not change with the scan's options).
///
/// # Errors
/// A non-finite or negative `pick_noise`; a feature with an empty or repeated
/// id, a non-finite coordinate, or a station outside the alignment.
///
/// # Examples
/// ```
/// use tunnelscan::alignment::{Alignment, Pile};
/// use tunnelscan::math::{Matrix3, Point3, Vector3};
/// use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
/// use tunnelscan::registration::Transform;
/// use tunnelscan::simulate::{control_pairs, default_features};
/// let a = Alignment::new(vec![
///     Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) },
///     Pile { station: 90.0, point: Point3::new(90.0, 0.0, 0.9) },
/// ]).unwrap();
/// let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
/// let t = Transform { rotation: Matrix3::identity(), translation: Vector3::new(100.0, 200.0, 10.0), scale: 1.0 };
/// let pairs = control_pairs(&a, &default_features(&a, &table).unwrap(), &t, 0.0, 7).unwrap();
/// assert_eq!(pairs.len(), 9);
/// assert!((t.apply(&pairs[0].scan) - pairs[0].bim).norm() < 1e-9);
/// ```
pub fn control_pairs(
    alignment: &Alignment,
    features: &[Feature],
    transform: &Transform,
    pick_noise: Real,
    seed: u64,
) -> Result<Vec<SimulatedPair>> {
    if !(pick_noise.is_finite() && pick_noise >= 0.0) {
        return Err(Error::invalid("pick_noise", pick_noise, "must be a finite number of metres ≥ 0"));
    }
    let inverse = transform.inverse();
    let mut seen = std::collections::HashSet::new();
    features
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if f.id.is_empty() || !seen.insert(f.id.as_str()) {
                return Err(Error::invalid("feature id", format!("`{}`", f.id), "ids must be non-empty and unique"));
            }
            if !(f.u.is_finite() && f.v.is_finite()) {
                return Err(Error::invalid(format!("feature `{}`", f.id), format!("({}, {})", f.u, f.v), "u and v must be finite"));
            }
            let frame = alignment.frame(f.station, Plane::Normal)?;
            let bim = frame.to_world(f.u, f.v);
            let exact = inverse.apply(&bim);
            let mut rng = Rng::stream(seed, STREAM_PICK, i as u64);
            let pick_error = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * pick_noise;
            Ok(SimulatedPair { id: f.id.clone(), station: f.station, u: f.u, v: f.v, bim, scan: exact + pick_error, pick_error })
        })
        .collect()
}
