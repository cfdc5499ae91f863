//! The axis as a stage of a workflow: what `tunnelscan axis` prints and what
//! a monitoring run with `[axis] from_scan = true` needs from the scan — the
//! derived axis ([`super::derive`]) as the centreline every later stage
//! uses, optionally the as-built profile ([`super::built_profile`]) as the
//! design profile, and the record of both (per-slice points, residuals,
//! dropped slices and, with a design, the built axis against it) for the
//! summary. Geometry only: the caller reads the scan's points
//! (`io::axis::read_points`) and writes the files.

use super::{AsBuilt, AxisOptions, Design, DesignOffset, Dropped, Slice};
use crate::alignment::Alignment;
use crate::math::{Point3, Real};
use crate::profile::{PolylineProfile, Profile, ProfileTable};
use crate::Result;
use serde::Serialize;

/// How a workflow derives its centreline from the scan (`[axis]` of a
/// project, `crate::project`).
#[derive(Debug, Clone, PartialEq)]
pub struct FromScan {
    /// The axis's parameters.
    pub options: AxisOptions,
    /// Derive the as-built profile too, and measure against it.
    pub profile: bool,
}

/// What the axis stage gives a workflow.
#[derive(Debug, Clone)]
pub struct Derived {
    /// The derived axis, its slices and, with a design, the built axis
    /// against it.
    pub built: AsBuilt,
    /// The as-built profile, when asked for.
    pub profile: Option<PolylineProfile>,
}

impl Derived {
    /// The centreline: the Hermite curve through the axis points, the very
    /// curve its piles CSV (`io::axis::piles_csv`) reads back as.
    pub fn alignment(&self) -> &Alignment {
        &self.built.alignment
    }

    /// The as-built profile as the profile table of every station.
    pub fn profiles(&self) -> Option<ProfileTable> {
        self.profile.as_ref().map(|p| ProfileTable::constant(Profile::Polyline(p.clone())))
    }

    /// The built axis against the design, per kept slice (with a design).
    pub fn against_design(&self) -> Option<&[DesignOffset]> {
        self.built.against_design.as_deref()
    }

    /// The record of the stage ([`Record::new`]).
    ///
    /// # Errors
    /// As [`Record::new`].
    pub fn record(&self) -> Result<Record> {
        Record::new(&self.built, self.profile.as_ref())
    }
}

/// Derives the axis of `points` against `design` and, with
/// [`FromScan::profile`], the as-built profile about it.
///
/// # Errors
/// As [`super::derive`] and [`super::built_profile`].
pub fn run(points: &[Point3], design: Design, settings: &FromScan) -> Result<Derived> {
    let built = super::derive(points, design, &settings.options)?;
    let profile = settings.profile.then(|| super::built_profile(points, &built, design, &settings.options)).transpose()?;
    Ok(Derived { built, profile })
}

/// The axis's headline figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Overview {
    /// First station.
    pub start: Real,
    /// Last station.
    pub end: Real,
    /// Horizontal length, metres.
    pub length: Real,
    /// Slices kept.
    pub slices: usize,
    /// Slices dropped.
    pub dropped: usize,
    /// Iterations run.
    pub iterations: usize,
    /// The last iteration's largest move, metres.
    pub moved: Real,
    /// Whether every slice settled within its tolerance.
    pub converged: bool,
    /// Points the scan's sample held.
    pub points: usize,
}

/// The as-built profile's headline figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProfileOverview {
    /// Intrados vertices.
    pub vertices: usize,
    /// Lining thickness, metres.
    pub lining_thickness: Real,
}

/// The record of an axis (the JSON `tunnelscan axis` prints, the `"axis"`
/// of a run's summary).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// Headline figures.
    pub axis: Overview,
    /// The kept slices.
    pub slices: Vec<Slice>,
    /// The dropped slices, and why.
    pub dropped: Vec<Dropped>,
    /// With a design, the built axis against it.
    pub against_design: Option<Vec<DesignOffset>>,
    /// The as-built profile, if derived.
    pub profile: Option<ProfileOverview>,
}

impl Record {
    /// The record of `built` and its as-built `profile`.
    ///
    /// # Errors
    /// As [`Alignment::horizontal_length`].
    pub fn new(built: &AsBuilt, profile: Option<&PolylineProfile>) -> Result<Record> {
        let a = &built.alignment;
        Ok(Record {
            axis: Overview {
                start: a.start(),
                end: a.end(),
                length: a.horizontal_length(a.start(), a.end())?,
                slices: built.slices.len(),
                dropped: built.dropped.len(),
                iterations: built.iterations,
                moved: built.moved,
                converged: built.converged,
                points: built.points,
            },
            slices: built.slices.clone(),
            dropped: built.dropped.clone(),
            against_design: built.against_design.clone(),
            profile: profile.map(|p| ProfileOverview { vertices: p.intrados_vertices().len(), lining_thickness: p.thickness() }),
        })
    }
}
