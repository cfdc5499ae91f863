//! Synthetic terrestrial laser scans of a BIM tunnel with known truth, for
//! tests and the demo: what a real scanner on a tripod sees, in its own frame.
//!
//! # What is simulated
//! 1. **Setups** every [`ScanOptions::setup_every`] metres of station, the
//!    first half a spacing after the start, the scanner
//!    [`ScanOptions::setup_height`] above the floor's centre (`F(s) + h ẑ`, a
//!    levelled tripod; `F(s)` the section point `(0, floor)`,
//!    [`Profile::floor_level`](crate::profile::Profile::floor_level): the road
//!    centreline `C(s)` of a road tunnel, a circle's track bed or its lowest
//!    point).
//! 2. **The lining as built**: the design intrados swept along the centreline
//!    in rings at every unit boundary (unit length `S`), subdivided to at most
//!    [`ScanOptions::ring_spacing`] along the tunnel and
//!    [`ScanOptions::edge_length`] around the section, arcs tessellated to
//!    [`ScanOptions::chord_tolerance`] (0.1 mm: far below the range noise),
//!    each ring vertex moved along its outward normal by the
//!    [`Deformation`]s. A circle profile's track bed is a flat strip between
//!    its ends on the (undeformed) intrados at every ring, hiding the lining
//!    below it as the fill of a real bed does. A **shield tunnel**
//!    ([`SimulationOptions::shield`], [`shield`]) is lined with segment rings
//!    instead: each ring the ellipse of its planted ovalisation and centre
//!    offset in its section plane, with radial steps over angular sectors
//!    and occluders in front, cast in closed form (no triangles); the truth
//!    then holds every ring's shape ([`ShieldTruth`]).
//! 3. **Rays** on a regular angular grid per setup: azimuth `j·Δh` over the
//!    full circle (from world `+x`, counter-clockwise), elevation
//!    `e_min + i·Δv` up to (not including) `e_max`; the first hit on the
//!    deformed intrados within [`ScanOptions::min_range`] ..
//!    [`ScanOptions::max_range`] (BVH ray casting, [`raycast`](self)) is a
//!    return.
//! 4. **Range noise**: Gaussian, standard deviation
//!    [`ScanOptions::range_noise`], **along the beam** (`p = o + (t + σ ε) d̂`),
//!    as a time-of-flight or phase scanner errs; the deviation normal to the
//!    lining is then `σ ε cos α` (`α` the incidence angle).
//! 5. **Attributes**: GPS time `T₀ + 600 s · setup + ray index · 10 µs`
//!    (`T₀ = 36 000 s`), point source id = setup index, intensity
//!    `65535 · (0.1 + 0.6 |cos α| e^{−r/40 m})` with 3 % Gaussian speckle.
//! 6. **Frame**: every point is moved by `T⁻¹`, where `T` is the scan→BIM
//!    rigid transform ([`TransformChoice`]): the scan is delivered in the
//!    scanner's own system, as registration (paper §3.1) expects.
//! 7. **Control pairs** ([`control_pairs`]) and the ground truth
//!    ([`Truth`]): the transform and its inverse, setups, deformations,
//!    noise and seed.
//!
//! # Determinism
//! Each random value comes from its own SplitMix64 stream keyed by the seed
//! and by what it is for (setup and ray index, pair index, transform), so the
//! output is the same, byte for byte, for the same options and seed, however
//! many threads run.

pub mod check;
mod deformation;
mod output;
mod pairs;
mod raycast;
pub(crate) mod rng;
pub mod shield;

pub use deformation::{
    expected_deviation, Deformation, DeformationKind, DEFAULT_BULGE_HALF_WIDTH_DEG, MAX_AMPLITUDE, SYNTAX as DEFORMATION_SYNTAX,
};
pub use output::{write_outputs, write_pairs_csv, write_scan, write_truth, OutputPaths, SimulationSummary};
pub use pairs::{control_pairs, default_features, Feature, SimulatedPair, PORTAL_INSET};
pub use shield::{Occluder, PlantedRing, RingTruth, SectorStep, ShieldOptions, ShieldTruth, WriggleOptions};

use crate::alignment::{Alignment, Plane};
use crate::math::{Matrix3, Point2, Point3, Real, Vector2, Vector3};
use crate::model::unit_stations;
use crate::profile::ProfileTable;
use crate::registration::Transform;
use crate::{Error, Result};
use raycast::{Bvh, Triangle};
use rayon::prelude::*;
use rng::Rng;
use shield::ShieldModel;
use std::path::Path;

/// Random stream of the range noise and intensity speckle (indexed by setup
/// and ray).
const STREAM_RANGE: u64 = 1;
/// Random stream of the picking noise (indexed by pair).
const STREAM_PICK: u64 = 2;
/// Random stream of the random transform.
const STREAM_TRANSFORM: u64 = 3;

/// GPS time of the first ray of the first setup, seconds.
const GPS_START: Real = 36_000.0;
/// GPS time between setups, seconds.
const GPS_PER_SETUP: Real = 600.0;
/// GPS time between rays, seconds (a 100 kHz scanner).
const GPS_PER_RAY: Real = 1e-5;

/// Serialises a point or vector as `[x, y, z]`.
fn xyz<S: serde::Serializer, T: std::ops::Index<usize, Output = Real>>(p: &T, s: S) -> std::result::Result<S::Ok, S::Error> {
    use serde::Serialize;
    [p[0], p[1], p[2]].serialize(s)
}

/// How the scanner and the lining model are set up.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanOptions {
    /// Station spacing of the setups, metres (default 20).
    pub setup_every: Real,
    /// Height of the scanner above the floor's centre (the road centreline, a
    /// circle's track bed; module doc), metres (default 1.5).
    pub setup_height: Real,
    /// Azimuth step, degrees (default 0.5).
    pub step_h_deg: Real,
    /// Elevation step, degrees (default 0.5).
    pub step_v_deg: Real,
    /// Lowest elevation, degrees (default −60: the tripod hides the nadir).
    pub min_elevation_deg: Real,
    /// Highest elevation, degrees, excluded (default 90, the zenith).
    pub max_elevation_deg: Real,
    /// Shortest range measured, metres (default 0.5).
    pub min_range: Real,
    /// Longest range measured, metres (default 30).
    pub max_range: Real,
    /// Standard deviation of the range noise along the beam, metres (default 2 mm).
    pub range_noise: Real,
    /// Unit length `S` of the BIM model, metres (default 5): rings are placed
    /// at every unit boundary.
    pub unit_length: Real,
    /// Largest station spacing of the lining rings, metres (default 1).
    pub ring_spacing: Real,
    /// Largest edge around the section (straight pieces are subdivided),
    /// metres (default 0.25).
    pub edge_length: Real,
    /// Chord tolerance of the arcs, metres (default 0.1 mm).
    pub chord_tolerance: Real,
}

impl Default for ScanOptions {
    fn default() -> Self {
        ScanOptions {
            setup_every: 20.0,
            setup_height: 1.5,
            step_h_deg: 0.5,
            step_v_deg: 0.5,
            min_elevation_deg: -60.0,
            max_elevation_deg: 90.0,
            min_range: 0.5,
            max_range: 30.0,
            range_noise: 0.002,
            unit_length: 5.0,
            ring_spacing: 1.0,
            edge_length: 0.25,
            chord_tolerance: 1e-4,
        }
    }
}

/// The most rays one setup may cast (a 0.06° grid), a bound on memory
/// checked before anything is allocated.
pub const MAX_RAYS_PER_SETUP: usize = 10_000_000;
/// The most rays one simulation may cast over all its setups
/// (`rays per setup × setups`), a bound on time checked before any is cast:
/// 10⁹ is the paper's 515 m tunnel scanned every 10 m on a 0.06° grid, and
/// some tens of minutes.
pub const MAX_RAYS: usize = 1_000_000_000;
/// The most points of the simulated lining (`rings × points per ring`, 24
/// bytes each, held with their ray-cast triangles): 2·10⁷ is some 160 km of
/// tunnel at the default ring spacing and edge length.
pub const MAX_LINING_POINTS: usize = 20_000_000;

impl ScanOptions {
    /// Checks every value, naming the first bad one.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-finite value, a non-positive
    /// spacing or step, a step over 10°, an elevation range outside
    /// `[−90°, 90°]` or empty, `min_range ≥ max_range`, or negative noise.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("setup_every", self.setup_every),
            ("setup_height", self.setup_height),
            ("step_h_deg", self.step_h_deg),
            ("step_v_deg", self.step_v_deg),
            ("max_range", self.max_range),
            ("unit_length", self.unit_length),
            ("ring_spacing", self.ring_spacing),
            ("edge_length", self.edge_length),
            ("chord_tolerance", self.chord_tolerance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(name, v, "must be a finite number > 0"));
            }
        }
        for (name, v) in [("step_h_deg", self.step_h_deg), ("step_v_deg", self.step_v_deg)] {
            if v > 10.0 {
                return Err(Error::invalid(name, v, "must be at most 10 degrees"));
            }
        }
        let rays = (360.0 / self.step_h_deg).round().max(1.0)
            * ((self.max_elevation_deg - self.min_elevation_deg) / self.step_v_deg).ceil().max(1.0);
        if rays > MAX_RAYS_PER_SETUP as Real {
            return Err(Error::invalid(
                "step_h_deg × step_v_deg",
                format!("{} × {}", self.step_h_deg, self.step_v_deg),
                format!("gives {rays:.3e} rays per setup, more than the limit of {MAX_RAYS_PER_SETUP}"),
            ));
        }
        for (name, v) in [("min_elevation_deg", self.min_elevation_deg), ("max_elevation_deg", self.max_elevation_deg)] {
            if !(v.is_finite() && (-90.0..=90.0).contains(&v)) {
                return Err(Error::invalid(name, v, "must be within −90 ..= 90 degrees"));
            }
        }
        if self.min_elevation_deg >= self.max_elevation_deg {
            return Err(Error::invalid(
                "elevation range",
                format!("{} .. {}", self.min_elevation_deg, self.max_elevation_deg),
                "the lowest elevation must be below the highest",
            ));
        }
        if !(self.min_range.is_finite() && self.min_range >= 0.0 && self.min_range < self.max_range) {
            return Err(Error::invalid("min_range", self.min_range, format!("must satisfy 0 ≤ min_range < max_range = {}", self.max_range)));
        }
        if !(self.range_noise.is_finite() && self.range_noise >= 0.0) {
            return Err(Error::invalid("noise", self.range_noise, "must be a finite number of metres ≥ 0"));
        }
        Ok(())
    }

    /// Number of azimuth columns per setup.
    pub fn columns(&self) -> usize {
        (360.0 / self.step_h_deg).round().max(1.0) as usize
    }

    /// Number of elevation rows per setup.
    pub fn rows(&self) -> usize {
        ((self.max_elevation_deg - self.min_elevation_deg) / self.step_v_deg - 1e-9).ceil().max(1.0) as usize
    }
}

/// The scan→BIM transform applied (inverted) to the simulated points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TransformChoice {
    /// The scan is delivered in the BIM frame.
    Identity,
    /// A scanner's own frame: origin within ±5 m of the first setup, a random
    /// heading, tilts of a fraction of a degree (drawn from the seed).
    Random,
    /// A given scan→BIM transform (rigid).
    Fixed(Transform),
}

impl std::str::FromStr for TransformChoice {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "identity" => Ok(TransformChoice::Identity),
            "random" => Ok(TransformChoice::Random),
            other => Err(Error::invalid("transform", other, "expected `identity` or `random`")),
        }
    }
}

/// Everything a simulation needs besides the design.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    /// Scanner and lining model.
    pub scan: ScanOptions,
    /// Deformations of the lining (they add).
    pub deformations: Vec<Deformation>,
    /// Standard deviation of the picking error of the control pairs, per
    /// axis, metres (default 1 mm).
    pub pick_noise: Real,
    /// The scan→BIM transform.
    pub transform: TransformChoice,
    /// Seed of every random stream.
    pub seed: u64,
    /// Control features; `None` uses [`default_features`].
    pub features: Option<Vec<Feature>>,
    /// A segment-ring lining ([`shield`]) in place of the swept design
    /// intrados: a circle profile's rings with their planted shapes, steps
    /// and occluders (the track bed stays as it is).
    pub shield: Option<ShieldOptions>,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            scan: ScanOptions::default(),
            deformations: Vec::new(),
            pick_noise: 0.001,
            transform: TransformChoice::Random,
            seed: 1,
            features: None,
            shield: None,
        }
    }
}

/// A scanner setup.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Setup {
    /// 0-based index (the points' point source id).
    pub index: usize,
    /// Station of the setup, metres.
    pub station: Real,
    /// Scanner position in the BIM frame.
    pub bim: [Real; 3],
    /// Scanner position in the scan frame.
    pub scan: [Real; 3],
}

/// One simulated return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPoint {
    /// Position in the scan frame, metres.
    pub position: Point3,
    /// GPS time, seconds.
    pub gps_time: Real,
    /// Intensity (0–65535).
    pub intensity: u16,
    /// Setup index.
    pub setup: u16,
}

/// One deformation as recorded in [`Truth`] (`spec` parses back with
/// [`Deformation::from_str`](std::str::FromStr)).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DeformationRecord {
    /// The command-line form, e.g. `crown:240:280:-0.015:10`.
    pub spec: String,
    /// `crown`, `wall` or `bulge`.
    pub kind: String,
    /// First station, metres.
    pub from: Real,
    /// Last station, metres.
    pub to: Real,
    /// Signed peak displacement (deviation), metres.
    pub amplitude: Real,
    /// Taper length, metres.
    pub taper: Real,
    /// Bulge centre, degrees from the crown (bulges only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_deg: Option<Real>,
    /// Bulge half-width, degrees (bulges only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width_deg: Option<Real>,
}

/// One control pair as recorded in [`Truth`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairRecord {
    /// Feature id.
    pub id: String,
    /// Station, metres.
    pub station: Real,
    /// Lateral coordinate, metres.
    pub u: Real,
    /// Vertical coordinate, metres.
    pub v: Real,
    /// The picking error added in the scan frame, metres.
    pub pick_error: [Real; 3],
}

/// The ground truth of a simulation (the `TRUTH.json` file).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Truth {
    /// The scan→BIM transform, 4×4 row-major (PDAL `filters.transformation` layout).
    pub scan_to_bim: [Real; 16],
    /// Its inverse, BIM→scan.
    pub bim_to_scan: [Real; 16],
    /// Seed of the random streams.
    pub seed: u64,
    /// Range noise σ along the beam, metres.
    pub range_noise: Real,
    /// Picking noise σ per axis, metres.
    pub pick_noise: Real,
    /// Deformations of the lining.
    pub deformations: Vec<DeformationRecord>,
    /// Scanner setups.
    pub setups: Vec<Setup>,
    /// Control pairs with their picking errors.
    pub pairs: Vec<PairRecord>,
    /// Azimuth and elevation steps, degrees.
    pub step_deg: [Real; 2],
    /// Elevation range, degrees.
    pub elevation_deg: [Real; 2],
    /// Range limits, metres.
    pub range: [Real; 2],
    /// Unit length of the BIM model, metres.
    pub unit_length: Real,
    /// Points written.
    pub points: u64,
    /// The ring lining's truth, for a shield tunnel ([`ShieldTruth`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shield: Option<ShieldTruth>,
}

impl Truth {
    /// Reads a `TRUTH.json` file.
    ///
    /// # Errors
    /// [`Error::Io`] or [`Error::Parse`] naming the file.
    pub fn read(path: &Path) -> Result<Truth> {
        let text = crate::io::read_text(path)?;
        serde_json::from_str(&text).map_err(|e| Error::parse(path, Some(e.line() as u64), e.to_string()))
    }

    /// The scan→BIM transform.
    ///
    /// # Errors
    /// A matrix that is not a rigid transform.
    pub fn transform(&self) -> Result<Transform> {
        Transform::from_pdal_matrix(&self.scan_to_bim)
    }

    /// The simulated deformation — the deviation the as-built lining has by
    /// construction — at station `station` for the design point `p = (u, v)`
    /// of `profile` (the profile at that station): the sum over the
    /// deformations of `amplitude · w_s · w_n` ([`expected_deviation`]).
    ///
    /// # Errors
    /// As [`Truth::deformations`].
    pub fn deformation_at(&self, profile: &crate::profile::Profile, station: Real, p: &Point2) -> Result<Real> {
        Ok(expected_deviation(&self.deformations()?, profile, station, p))
    }

    /// The deformations, parsed back from their specs.
    ///
    /// # Errors
    /// A spec that does not parse (a hand-edited file).
    pub fn deformations(&self) -> Result<Vec<Deformation>> {
        self.deformations.iter().map(|d| d.spec.parse()).collect()
    }
}

/// A ring of the as-built lining: world points (BIM frame) around the section.
#[derive(Debug, Clone)]
struct Ring {
    points: Vec<Point3>,
}

/// A prepared simulation: the deformed lining, the setups, the transform.
#[derive(Debug, Clone)]
pub struct Simulator {
    alignment: Alignment,
    options: SimulationOptions,
    rings: Vec<Ring>,
    bvh: Bvh,
    origin: Point3,
    setups: Vec<Setup>,
    transform: Transform,
    inverse: Transform,
    features: Vec<Feature>,
    shield: Option<ShieldModel>,
}

impl Simulator {
    /// Prepares a simulation of `alignment` × `profiles` (module doc).
    ///
    /// # Errors
    /// Invalid options (named), a deformation that does not validate, a
    /// fixed transform that is not rigid, or features that cannot be placed.
    pub fn new(alignment: &Alignment, profiles: &ProfileTable, options: &SimulationOptions) -> Result<Simulator> {
        let o = &options.scan;
        o.validate()?;
        for (i, d) in options.deformations.iter().enumerate() {
            d.validate(&format!("deformation {}", i + 1))?;
        }
        if !(options.pick_noise.is_finite() && options.pick_noise >= 0.0) {
            return Err(Error::invalid("pick_noise", options.pick_noise, "must be a finite number of metres ≥ 0"));
        }
        let (rings, beds) = build_rings(alignment, profiles, o, &options.deformations)?;
        let (s0, s1) = (alignment.start(), alignment.end());
        let mut stations: Vec<Real> = (0..).map(|k| s0 + o.setup_every * (k as Real + 0.5)).take_while(|&s| s <= s1).take(usize::from(u16::MAX) + 1).collect();
        if stations.is_empty() {
            stations.push(0.5 * (s0 + s1));
        }
        let floor = |s: Real| -> Result<Point3> {
            let level = profiles.at(s).floor_level();
            if level == 0.0 {
                alignment.position(s)
            } else {
                Ok(alignment.frame(s, Plane::Normal)?.to_world(0.0, level))
            }
        };
        let positions: Vec<Point3> = stations.iter().map(|&s| floor(s).map(|f| f + Vector3::z() * o.setup_height)).collect::<Result<_>>()?;
        let transform = match options.transform {
            TransformChoice::Identity => Transform::identity(),
            TransformChoice::Random => random_transform(options.seed, &positions[0]),
            TransformChoice::Fixed(t) => {
                if (t.scale - 1.0).abs() > 1e-12 || t.to_isometry().is_none() {
                    return Err(Error::invalid("transform", t.to_pdal_string(), "must be rigid (scale 1)"));
                }
                t
            }
        };
        let inverse = transform.inverse();
        let setups = stations
            .iter()
            .zip(&positions)
            .enumerate()
            .map(|(index, (&station, p))| {
                let q = inverse.apply(p);
                Setup { index, station, bim: [p.x, p.y, p.z], scan: [q.x, q.y, q.z] }
            })
            .collect::<Vec<_>>();
        if setups.len() > usize::from(u16::MAX) {
            return Err(Error::invalid("setup_every", o.setup_every, "gives more than 65535 setups"));
        }
        let rays = (o.columns() as u128).saturating_mul(o.rows() as u128).saturating_mul(setups.len() as u128);
        if rays > MAX_RAYS as u128 {
            return Err(Error::invalid(
                "setup_every × step_h_deg × step_v_deg",
                format!("{} × {} × {}", o.setup_every, o.step_h_deg, o.step_v_deg),
                format!("{} setups × {} rays per setup = {rays} rays, more than the limit of {MAX_RAYS}", setups.len(), o.columns() * o.rows()),
            ));
        }
        for setup in &setups {
            check_setup_inside(alignment, profiles, setup, o.setup_height)?;
        }
        let origin = positions[0];
        let shield = match &options.shield {
            Some(o) => Some(ShieldModel::new(alignment, &crate::rings::DesignCircle::of_profiles(profiles)?, o, &origin)?),
            None => None,
        };
        let bvh = lining_bvh(&rings, &beds, &origin, shield.is_none());
        let features = match &options.features {
            Some(f) => f.clone(),
            None => default_features(alignment, profiles)?,
        };
        Ok(Simulator {
            alignment: alignment.clone(),
            options: options.clone(),
            rings,
            bvh,
            origin,
            setups,
            transform,
            inverse,
            features,
            shield,
        })
    }

    /// The setups.
    pub fn setups(&self) -> &[Setup] {
        &self.setups
    }

    /// The scan→BIM transform `T` (the points are `T⁻¹` of the lining).
    pub fn transform(&self) -> &Transform {
        &self.transform
    }

    /// The options.
    pub fn options(&self) -> &SimulationOptions {
        &self.options
    }

    /// Rays cast per setup.
    pub fn rays_per_setup(&self) -> usize {
        self.options.scan.columns() * self.options.scan.rows()
    }

    /// Bounds of the as-built lining in the scan frame (every point lies
    /// inside, up to the range noise).
    pub fn scan_bounds(&self) -> (Point3, Point3) {
        let mut lo = Point3::new(Real::INFINITY, Real::INFINITY, Real::INFINITY);
        let mut hi = -lo;
        for p in self.rings.iter().flat_map(|r| &r.points) {
            let q = self.inverse.apply(p);
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        (lo, hi)
    }

    /// Scans from setup `index` (points in the scan frame, in ray order).
    ///
    /// # Panics
    /// If `index` is not a setup index.
    pub fn scan_setup(&self, index: usize) -> Vec<ScanPoint> {
        let o = &self.options.scan;
        let setup = &self.setups[index];
        let origin = Point3::from(setup.bim);
        let local = origin - self.origin;
        let bvh = &self.bvh;
        let (columns, rows) = (o.columns(), o.rows());
        let step_h = (360.0 / columns as Real).to_radians();
        let step_v = o.step_v_deg.to_radians();
        let e0 = o.min_elevation_deg.to_radians();
        let t0 = GPS_START + GPS_PER_SETUP * index as Real;
        let elevations: Vec<(Real, Real)> = (0..rows).map(|i| (e0 + step_v * i as Real).sin_cos()).collect();
        let start = self.shield.as_ref().map(|m| m.slice_at(setup.station));
        let mut out = Vec::new();
        for j in 0..columns {
            let (sa, ca) = (step_h * j as Real).sin_cos();
            for (i, &(se, ce)) in elevations.iter().enumerate() {
                let d = Vector3::new(ce * ca, ce * sa, se);
                let bed = bvh.first_hit(&local, &d, o.max_range);
                let ring = match (&self.shield, start) {
                    (Some(m), Some(k)) => m.first_hit(&local, &d, bed.map_or(o.max_range, |h| h.t), k),
                    _ => None,
                };
                let Some((t, normal)) = ring.map(|r| (r.t, r.normal)).or_else(|| bed.map(|h| (h.t, bvh.normal(&h)))) else { continue };
                if t < o.min_range {
                    continue;
                }
                let ray = (j * rows + i) as u64;
                let mut rng = Rng::stream(self.options.seed, STREAM_RANGE, ((index as u64) << 40) | ray);
                let range = t + o.range_noise * rng.normal();
                let cos_incidence = normal.dot(&d).abs();
                let level = 0.1 + 0.6 * cos_incidence * (-t / 40.0).exp();
                let intensity = (65535.0 * level * (1.0 + 0.03 * rng.normal())).round().clamp(0.0, 65535.0) as u16;
                let bim = origin + d * range;
                out.push(ScanPoint {
                    position: self.inverse.apply(&bim),
                    gps_time: t0 + GPS_PER_RAY * ray as Real,
                    intensity,
                    setup: index as u16,
                });
            }
        }
        out
    }

    /// Scans setups `range` in parallel, concatenated in setup order.
    pub fn scan_range(&self, range: std::ops::Range<usize>) -> Vec<ScanPoint> {
        let parts: Vec<Vec<ScanPoint>> = range.into_par_iter().map(|k| self.scan_setup(k)).collect();
        parts.concat()
    }

    /// Scans every setup (in parallel), in setup order.
    pub fn scan_all(&self) -> Vec<ScanPoint> {
        self.scan_range(0..self.setups.len())
    }

    /// The control pairs ([`control_pairs`] of the features with this
    /// simulation's transform, pick noise and seed).
    ///
    /// # Errors
    /// As [`control_pairs`].
    pub fn pairs(&self) -> Result<Vec<SimulatedPair>> {
        control_pairs(&self.alignment, &self.features, &self.transform, self.options.pick_noise, self.options.seed)
    }

    /// The ground truth, for `points` written points.
    ///
    /// # Errors
    /// As [`Simulator::pairs`].
    pub fn truth(&self, points: u64) -> Result<Truth> {
        let o = &self.options.scan;
        let deformations = self
            .options
            .deformations
            .iter()
            .map(|d| {
                let (centre_deg, half_width_deg) = match d.kind {
                    DeformationKind::Bulge { centre_deg, half_width_deg } => (Some(centre_deg), Some(half_width_deg)),
                    _ => (None, None),
                };
                let kind = match d.kind {
                    DeformationKind::CrownSettlement => "crown",
                    DeformationKind::WallConvergence => "wall",
                    DeformationKind::Bulge { .. } => "bulge",
                };
                DeformationRecord {
                    spec: d.spec(),
                    kind: kind.into(),
                    from: d.from,
                    to: d.to,
                    amplitude: d.amplitude,
                    taper: d.taper,
                    centre_deg,
                    half_width_deg,
                }
            })
            .collect();
        let pairs = self
            .pairs()?
            .into_iter()
            .map(|p| PairRecord {
                id: p.id,
                station: p.station,
                u: p.u,
                v: p.v,
                pick_error: [p.pick_error.x, p.pick_error.y, p.pick_error.z],
            })
            .collect();
        Ok(Truth {
            scan_to_bim: self.transform.to_pdal_matrix(),
            bim_to_scan: self.inverse.to_pdal_matrix(),
            seed: self.options.seed,
            range_noise: o.range_noise,
            pick_noise: self.options.pick_noise,
            deformations,
            setups: self.setups.clone(),
            pairs,
            step_deg: [360.0 / o.columns() as Real, o.step_v_deg],
            elevation_deg: [o.min_elevation_deg, o.max_elevation_deg],
            range: [o.min_range, o.max_range],
            unit_length: o.unit_length,
            points,
            shield: self.shield.as_ref().map(|m| m.truth().clone()),
        })
    }
}

/// The random scan→BIM transform of [`TransformChoice::Random`]: the scan
/// frame's origin is `first_setup + o` (`o` uniform in ±5 m per axis), its
/// axes rotated by `R = R_z(ψ) R_y(θ) R_x(φ)` with heading `ψ` uniform in
/// `[0, 2π)` and tilts `θ, φ` uniform in ±0.5°: `bim = R · scan + first_setup + o`.
pub fn random_transform(seed: u64, first_setup: &Point3) -> Transform {
    let mut r = Rng::stream(seed, STREAM_TRANSFORM, 0);
    let heading = r.uniform() * std::f64::consts::TAU;
    let mut tilt = || (r.uniform() - 0.5).to_radians();
    let (pitch, roll) = (tilt(), tilt());
    let rotation: Matrix3 = *nalgebra::Rotation3::from_euler_angles(roll, pitch, heading).matrix();
    let offset = Vector3::new(r.uniform() - 0.5, r.uniform() - 0.5, r.uniform() - 0.5) * 10.0;
    Transform { rotation, translation: first_setup.coords + offset, scale: 1.0 }
}

/// One hierarchy over the whole lining (unless `lining` is false: a ring
/// lining is cast in closed form, [`shield`]) and the track bed, coordinates
/// relative to `origin`: two triangles per quad between consecutive rings
/// (and bed lines, where both stations have a bed), tagged with the ring.
fn lining_bvh(rings: &[Ring], beds: &[Option<[Point3; 2]>], origin: &Point3, lining: bool) -> Bvh {
    let mut triangles = Vec::with_capacity(rings.len() * rings.first().map_or(0, |r| 2 * r.points.len() + 2));
    let rel = |p: &Point3| p - origin;
    for (k, w) in rings.windows(2).enumerate().filter(|_| lining) {
        let (a, b) = (&w[0].points, &w[1].points);
        let n = a.len();
        for j in 0..n {
            let j1 = (j + 1) % n;
            triangles.push(Triangle::new(rel(&a[j]), rel(&a[j1]), rel(&b[j1]), k as u32));
            triangles.push(Triangle::new(rel(&a[j]), rel(&b[j1]), rel(&b[j]), k as u32));
        }
    }
    for (k, w) in beds.windows(2).enumerate() {
        if let [Some([a0, a1]), Some([b0, b1])] = w {
            triangles.push(Triangle::new(rel(a0), rel(a1), rel(b1), k as u32));
            triangles.push(Triangle::new(rel(a0), rel(b1), rel(b0), k as u32));
        }
    }
    Bvh::new(triangles)
}

/// What [`build_rings`] gives: the rings and the track bed's ends at each.
type Rings = (Vec<Ring>, Vec<Option<[Point3; 2]>>);

/// The as-built lining rings and, at each, the track bed's ends (module doc,
/// step 2).
fn build_rings(alignment: &Alignment, profiles: &ProfileTable, o: &ScanOptions, deformations: &[Deformation]) -> Result<Rings> {
    let units = unit_stations(alignment.start(), alignment.end(), o.unit_length)?;
    let arc_segments = profiles.arc_segments(o.chord_tolerance);
    // The subdivision of each ring edge, fixed by the first section so every
    // ring has the same vertex count (profiles share their topology).
    let first = profiles.at(alignment.start()).rings(arc_segments).0;
    let pieces: Vec<Real> = (0..first.len()).map(|j| ((first[(j + 1) % first.len()] - first[j]).norm() / o.edge_length).ceil().max(1.0)).collect();
    let parts: Vec<Real> = units.windows(2).map(|w| ((w[1] - w[0]) / o.ring_spacing).ceil().max(1.0)).collect();
    let (per_ring, rings) = (pieces.iter().sum::<Real>(), parts.iter().sum::<Real>() + 1.0);
    if !(per_ring * rings <= MAX_LINING_POINTS as Real) {
        return Err(Error::invalid(
            "ring_spacing × edge_length",
            format!("{} × {}", o.ring_spacing, o.edge_length),
            format!("give {rings} rings × {per_ring} points = {} lining points over {} m, more than the limit of {MAX_LINING_POINTS}", rings * per_ring, alignment.end() - alignment.start()),
        ));
    }
    let pieces: Vec<usize> = pieces.iter().map(|&k| k as usize).collect();
    let mut stations = Vec::new();
    for (w, &parts) in units.windows(2).zip(&parts) {
        let parts = parts as usize;
        stations.extend((0..parts).map(|k| w[0] + (w[1] - w[0]) * k as Real / parts as Real));
    }
    stations.push(alignment.end());
    stations
        .par_iter()
        .map(|&s| {
            let profile = profiles.at(s);
            let base = profile.rings(arc_segments).0;
            if base.len() != first.len() {
                return Err(Error::Degenerate(format!(
                    "the profile at station {s} has a different vertex count from the first section; profiles along one tunnel must share their topology"
                )));
            }
            let intrados = profile.intrados();
            let frame = alignment.frame(s, Plane::Normal)?;
            let mut points = Vec::with_capacity(pieces.iter().sum());
            for (j, &k) in pieces.iter().enumerate() {
                let (a, b) = (base[j], base[(j + 1) % base.len()]);
                for m in 0..k {
                    let q: Point2 = a + (b - a) * (m as Real / k as Real);
                    let n: Vector2 = intrados.foot(&q).normal;
                    let delta: Real = deformations.iter().map(|d| d.deviation(s, &n)).sum();
                    let moved = q + n * delta;
                    points.push(frame.to_world(moved.x, moved.y));
                }
            }
            let bed = profile.track_bed().map(|(left, right)| [frame.to_world(left.x, left.y), frame.to_world(right.x, right.y)]);
            Ok((Ring { points }, bed))
        })
        .collect::<Result<Vec<_>>>()
        .map(|v| v.into_iter().unzip())
}

/// Refuses a setup outside the design intrados at its station (in the rock
/// or the air): its rays would meet no lining from inside, and its scan would
/// be empty.
fn check_setup_inside(alignment: &Alignment, profiles: &ProfileTable, setup: &Setup, height: Real) -> Result<()> {
    let frame = alignment.frame(setup.station, Plane::Normal)?;
    let (u, v, _) = frame.to_section(&Point3::from(setup.bim));
    let outside = profiles.at(setup.station).deviation(&Point2::new(u, v));
    if outside >= 0.0 {
        return Err(Error::invalid(
            format!("setup {} at station {:.3}", setup.index + 1, setup.station),
            format!("(u, v) = ({u:.3}, {v:.3}) m"),
            format!("the scanner, setup_height {height} m above the centreline, is {outside:.3} m outside the design intrados (in the rock): its scan would be empty; lower the setup height or check the profile against the alignment"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::profile::{ArchParams, Profile};

    fn straight(length: Real) -> Alignment {
        Alignment::new(vec![
            Pile { station: 0.0, point: Point3::new(1000.0, 2000.0, 300.0) },
            Pile { station: length, point: Point3::new(1000.0 + length, 2000.0, 300.0 + 0.01 * length) },
        ])
        .unwrap()
    }

    fn coarse() -> SimulationOptions {
        SimulationOptions {
            scan: ScanOptions { step_h_deg: 2.0, step_v_deg: 2.0, range_noise: 0.0, ..ScanOptions::default() },
            transform: TransformChoice::Identity,
            ..SimulationOptions::default()
        }
    }

    #[test]
    fn noiseless_returns_lie_on_the_design_intrados() {
        let a = straight(60.0);
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let sim = Simulator::new(&a, &table, &coarse()).unwrap();
        assert_eq!(sim.setups().len(), 3);
        let pts = sim.scan_all();
        assert!(pts.len() > 10_000, "{} points", pts.len());
        let prof = table.at(0.0);
        let mut worst: Real = 0.0;
        for p in &pts {
            let loc = a.locate(&p.position, Plane::Normal).unwrap();
            worst = worst.max(prof.deviation(&Point2::new(loc.lateral, loc.vertical)).abs());
        }
        // Chord tolerance 0.1 mm plus the ring chords of a straight tunnel (exact).
        assert!(worst < 2e-4, "worst deviation {worst}");
    }

    #[test]
    fn setups_are_centred_in_their_spacing_and_above_the_road() {
        let a = straight(100.0);
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let sim = Simulator::new(&a, &table, &coarse()).unwrap();
        let s: Vec<Real> = sim.setups().iter().map(|s| s.station).collect();
        assert_eq!(s, vec![10.0, 30.0, 50.0, 70.0, 90.0]);
        let c = a.position(30.0).unwrap();
        assert!((Point3::from(sim.setups()[1].bim) - (c + Vector3::new(0.0, 0.0, 1.5))).norm() < 1e-9);
    }

    #[test]
    fn random_transform_is_rigid_and_keeps_scan_coordinates_local() {
        let p = Point3::new(512_000.0, 3_400_000.0, 300.0);
        let t = random_transform(5, &p);
        assert!((t.rotation.transpose() * t.rotation - Matrix3::identity()).abs().max() < 1e-12);
        assert!((t.rotation.determinant() - 1.0).abs() < 1e-12);
        assert!(t.inverse().apply(&p).coords.norm() < 10.0);
        assert_ne!(random_transform(6, &p), t);
        assert_eq!(random_transform(5, &p), t);
    }

    #[test]
    fn truth_round_trips_and_gives_the_deformation_at_the_crown() {
        let a = straight(100.0);
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let mut o = coarse();
        o.deformations = vec!["crown:40:80:-0.015:10".parse().unwrap()];
        let sim = Simulator::new(&a, &table, &o).unwrap();
        let truth = sim.truth(7).unwrap();
        // JSON keeps every value to within an ulp (serde_json's default float parser).
        let back: Truth = serde_json::from_str(&serde_json::to_string(&truth).unwrap()).unwrap();
        assert_eq!((&back.deformations, &back.setups, back.seed, back.points), (&truth.deformations, &truth.setups, 1, 7));
        for (b, t) in back.pairs.iter().zip(&truth.pairs) {
            assert_eq!(b.id, t.id);
            assert!((0..3).all(|k| (b.pick_error[k] - t.pick_error[k]).abs() < 1e-15));
        }
        let prof = table.at(60.0);
        let crown = Point2::new(0.0, 5.56);
        assert!((truth.deformation_at(&prof, 60.0, &crown).unwrap() + 0.015).abs() < 1e-15);
        assert!((truth.deformation_at(&prof, 45.0, &crown).unwrap() + 0.0075).abs() < 1e-12);
        assert_eq!(truth.deformation_at(&prof, 20.0, &crown).unwrap(), 0.0);
    }

    #[test]
    fn bad_options_are_named() {
        let a = straight(60.0);
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let mut o = coarse();
        o.scan.step_h_deg = 0.0;
        assert!(Simulator::new(&a, &table, &o).unwrap_err().to_string().contains("step_h_deg"));
        let mut o = coarse();
        o.scan.range_noise = -1.0;
        assert!(Simulator::new(&a, &table, &o).unwrap_err().to_string().contains("noise"));
        let mut o = coarse();
        o.pick_noise = Real::NAN;
        assert!(Simulator::new(&a, &table, &o).unwrap_err().to_string().contains("pick_noise"));
    }
}
