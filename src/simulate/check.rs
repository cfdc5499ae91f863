//! How well a workflow run recovered a simulation's truth: the error of the
//! recovered scan→BIM transform over the whole lining against the error the
//! pick noise predicts, and the deformation recovered at the crown of each
//! section against the planted one.

use super::Truth;
use crate::alignment::{Alignment, Plane};
use crate::math::{Matrix3, Point2, Point3, Real};
use crate::profile::{Profile, ProfileTable};
use crate::registration::{ControlPair, Transform};
use crate::section::SectionStats;
use crate::{Error, Result};

/// How far a recovered transform puts the lining from where the true one does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegistrationError {
    /// Largest displacement over the lining, metres.
    pub max: Real,
    /// RMS displacement over the lining, metres.
    pub rms: Real,
    /// RMS predicted from the pick noise and the pairs' geometry, metres.
    pub predicted_rms: Real,
}

/// The error of `recovered` over the whole tunnel (every 5 m, around the
/// intrados), against the RMS predicted from the pick noise σ and the pairs'
/// geometry by first-order propagation of the rigid fit: with `xᵢ` the BIM
/// pair points about their centroid `c`, the translation error has variance
/// `σ²/n` per axis and the rotation error covariance `σ² J⁻¹`,
/// `J = Σ (|xᵢ|² I − xᵢxᵢᵀ)`, so at `q` (`r = q − c`)
/// `E|δ|² = 3σ²/n + σ² tr(J⁻¹ (|r|² I − r rᵀ))`.
///
/// # Errors
/// Collinear pairs (no rotation error bound); an invalid truth transform.
pub fn registration_error(
    alignment: &Alignment,
    profiles: &ProfileTable,
    truth: &Truth,
    recovered: &Transform,
    pairs: &[ControlPair],
) -> Result<RegistrationError> {
    let n = pairs.len() as Real;
    let centroid = pairs.iter().fold(Point3::origin().coords, |acc, p| acc + p.bim.coords) / n;
    let inertia = pairs.iter().fold(Matrix3::zeros(), |acc, p| {
        let x = p.bim.coords - centroid;
        acc + Matrix3::identity() * x.norm_squared() - x * x.transpose()
    });
    let j_inv = inertia
        .try_inverse()
        .ok_or_else(|| Error::Degenerate("the control pairs are collinear: no rotation error bound".into()))?;
    let sigma2 = truth.pick_noise * truth.pick_noise;
    let back = truth.transform()?.inverse();
    let (mut max, mut sum, mut predicted, mut count) = (0.0_f64, 0.0, 0.0, 0usize);
    let mut s = alignment.start();
    while s <= alignment.end() {
        let frame = alignment.frame(s, Plane::Normal)?;
        for q in profiles.at(s).intrados().points(0.05) {
            let bim = frame.to_world(q.x, q.y);
            let err = (recovered.apply(&back.apply(&bim)) - bim).norm();
            max = max.max(err);
            sum += err * err;
            let r = bim.coords - centroid;
            predicted += sigma2 * (3.0 / n + (j_inv * (Matrix3::identity() * r.norm_squared() - r * r.transpose())).trace());
            count += 1;
        }
        s += 5.0;
    }
    let count = count.max(1) as Real;
    Ok(RegistrationError { max, rms: (sum / count).sqrt(), predicted_rms: (predicted / count).sqrt() })
}

/// The design crown of the intrados, `(u, v)`: where the vertical ray from
/// the profile's centre leaves it, as the section statistics measure the
/// crown height.
pub fn crown(profile: &Profile) -> Point2 {
    profile.radial().crown().unwrap_or_else(|| profile.centre())
}

/// The planted and the recovered deformation at the crown of a section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrownDeformation {
    /// The section's station, metres.
    pub station: Real,
    /// The truth's deformation at the design crown, metres (+ outward).
    pub planted: Real,
    /// The mean deviation of the section's points in the sectors over the
    /// crown (−10° to 10°, the angle convention of [`crate::profile`]),
    /// metres; NaN without points there.
    pub recovered: Real,
}

/// The deformation planted at the crown of the section whose statistics are
/// `stats` (at the profile of `profiles` there), and the one recovered.
///
/// # Errors
/// As [`Truth::deformation_at`].
pub fn crown_deformation(truth: &Truth, stats: &SectionStats, profiles: &ProfileTable) -> Result<CrownDeformation> {
    let profile = profiles.at(stats.station);
    let planted = truth.deformation_at(&profile, stats.station, &crown(&profile))?;
    let (sum, n) = stats
        .sectors
        .iter()
        .filter(|x| x.from_deg >= -10.0 - 1e-9 && x.to_deg <= 10.0 + 1e-9)
        .filter_map(|x| x.mean.map(|m| (m, x.count)))
        .fold((0.0, 0usize), |(s, n), (m, c)| (s + m * c as Real, n + c));
    let recovered = if n > 0 { sum / n as Real } else { Real::NAN };
    Ok(CrownDeformation { station: stats.station, planted, recovered })
}
