//! Profiles keyed by station along the tunnel, interpolated between them.

use super::{arc_segments, Profile};
use crate::math::{Real};
use crate::{Error, Result};
use std::f64::consts::{PI, TAU};

/// Profiles keyed by station, interpolated linearly between keys (paper: variable
/// cross-section modelling). Before the first key and after the last, the
/// nearest key's profile holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileTable {
    keys: Vec<(Real, Profile)>,
}

impl ProfileTable {
    /// A constant profile.
    pub fn constant(profile: Profile) -> Self {
        ProfileTable { keys: vec![(Real::NEG_INFINITY, profile)] }
    }

    /// Profiles at stations. Interpolation needs the same kind at adjacent keys;
    /// polyline profiles do not interpolate (each holds from its station on).
    /// Adjacent circles interpolate every parameter, so both or neither must
    /// have a track bed.
    ///
    /// # Errors
    /// No keys, a non-finite or non-increasing station, adjacent circles of
    /// which only one has a track bed.
    pub fn keyed(keys: Vec<(Real, Profile)>) -> Result<Self> {
        if keys.is_empty() {
            return Err(Error::invalid("profile", "no sections", "at least one profile is needed"));
        }
        for (i, (s, _)) in keys.iter().enumerate() {
            if !s.is_finite() {
                return Err(Error::invalid(format!("at[{}].station", i + 1), s, "must be finite"));
            }
            if i > 0 && *s <= keys[i - 1].0 {
                return Err(Error::invalid(format!("at[{}].station", i + 1), s, "stations must be strictly increasing"));
            }
            if let (Some((_, Profile::Circle(a))), (_, Profile::Circle(b))) = (i.checked_sub(1).and_then(|j| keys.get(j)), &keys[i]) {
                if a.invert.is_some() != b.invert.is_some() {
                    return Err(Error::invalid(
                        format!("at[{}].invert", i + 1),
                        b.invert.map_or("none".to_string(), |v| v.to_string()),
                        "adjacent circle profiles must both have a track bed or both have none",
                    ));
                }
            }
        }
        Ok(ProfileTable { keys })
    }

    /// The profile at station `s`.
    pub fn at(&self, s: Real) -> Profile {
        let i = self.keys.partition_point(|(k, _)| *k <= s);
        if i == 0 {
            return self.keys[0].1.clone();
        }
        if i == self.keys.len() {
            return self.keys[i - 1].1.clone();
        }
        let ((s0, p0), (s1, p1)) = (&self.keys[i - 1], &self.keys[i]);
        match (p0, p1) {
            (Profile::Arch(a), Profile::Arch(b)) => Profile::Arch(a.lerp(b, (s - s0) / (s1 - s0))),
            (Profile::Circle(a), Profile::Circle(b)) => Profile::Circle(a.lerp(b, (s - s0) / (s1 - s0))),
            _ => p0.clone(),
        }
    }

    /// Every keyed profile (for sizing the tessellation).
    pub fn profiles(&self) -> impl Iterator<Item = &Profile> {
        self.keys.iter().map(|(_, p)| p)
    }

    /// Arc chords that keep the chord error within `tolerance` on every keyed
    /// profile's largest arc.
    pub fn arc_segments(&self, tolerance: Real) -> usize {
        self.profiles()
            .map(|p| match p {
                Profile::Arch(a) => arc_segments(a.arch_radius, PI, tolerance),
                Profile::Polyline(_) => 1,
                Profile::Circle(c) => arc_segments(c.outer_radius(), TAU, tolerance),
            })
            .max()
            .unwrap_or(1)
    }
}
