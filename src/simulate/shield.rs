//! A segment-ring lining as built, for the simulator (DESIGN.md "Shield
//! tunnels"): per-ring ovalisation and centre offset, radial steps over
//! angular sectors (a ring standing out or in against its neighbour, a
//! segment stepped against the next), and occluders in front of the lining;
//! the ray cast against it in closed form, and its truth.
//!
//! # The surface
//! Ring `i` of the [`RingLayout`] is, in the section coordinates `(u, v)` of
//! its stations, the ellipse of its [`PlantedRing`]: centre = design centre
//! `(0, centre_height)` + `(offset_u, offset_v)`, full axes `major ≥ minor`,
//! the major axis at `major_axis_deg` from `+u` towards `+v` (positive when
//! the `+u` end is higher, as the ring fit reports it). Over an angular
//! sector with a radial step `δ` (the sum of the [`SectorStep`]s holding the
//! angle, crown-based around the design centre) the surface is the ellipse of
//! semi-axes `a + δ`, `b + δ` (the same centre and angle): `δ` further from
//! the design centre, to within `δ · O(ovality + offset/R)`, micrometres.
//! The sector of a point is the crown-based angle of its `(u, v)` about the
//! design centre.
//!
//! Along the tunnel each ring is cut into [`ShieldOptions::slices_per_ring`]
//! slices (default 4: 0.3 m for a 1.2 m ring); a slice is the straight
//! elliptic cylinder of its ring's section along the tangent at the slice's
//! mid station, in that station's frame ([`Plane::Normal`]), and it holds the
//! space between the normal planes at its end stations. On a curve of radius
//! `Rc` a slice of length `L` stands off the swept ring by at most
//! `L²/(8 Rc)` (0.04 mm for 0.3 m on 300 m), so the ring as located along the
//! alignment is its planted ellipse to well under the range noise.
//!
//! # The ray cast
//! From inside, a ray leaves each elliptic cylinder once: `(e + t d)ᵀ Q
//! (e + t d) = 1` in the slice's `(u, v)` (`e` the ray origin minus the
//! centre, `d` the ray's `(u, v)` direction), solved for its positive root
//! in the stable form. Per slice the nearest exit whose angle lies in its
//! own piece (the step sector it was solved for, or an occluder's sector) is
//! the slice's hit; when that point lies in another slice's space, the ray is
//! solved again there (slices are nearly coaxial: one or two rounds). A ray
//! that keeps falling between two slices meets a ring face standing proud
//! of the next (a circumferential step) or a step face between segments: it
//! is dropped, as a joint gap swallows the beam. Occluders (cable trays, a
//! walkway) are circular arcs `depth` inside the design intrados over their
//! sector, along the whole drive.

use super::rng::Rng;
use crate::alignment::{Alignment, Plane};
use crate::math::{Point2, Real, Vector2, Vector3};
use crate::rings::{wrap_deg, DesignCircle, Ellipse, RingLayout};
use crate::{Error, Result};
use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

/// Random stream of the planted wriggle ([`ShieldOptions::wriggle`]).
const STREAM_WRIGGLE: u64 = 4;

/// The largest |step| a sector may plant, metres.
pub const MAX_STEP: Real = 0.1;

/// One ring's planted shape (module doc), metres and degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantedRing {
    /// The ring number (of the layout).
    pub ring: i64,
    /// Centre minus design centre along `u` (positive left).
    pub offset_u: Real,
    /// Centre minus design centre along `v` (positive up).
    pub offset_v: Real,
    /// Full major axis.
    pub major: Real,
    /// Full minor axis (≤ `major`).
    pub minor: Real,
    /// Major axis from `+u` towards `+v`, degrees.
    pub major_axis_deg: Real,
}

impl PlantedRing {
    /// The ring as the design circle of radius `radius` (no offset, round).
    pub fn round(ring: i64, radius: Real) -> PlantedRing {
        PlantedRing { ring, offset_u: 0.0, offset_v: 0.0, major: 2.0 * radius, minor: 2.0 * radius, major_axis_deg: 0.0 }
    }

    /// The ellipse in section coordinates about `design`.
    pub fn ellipse(&self, design: &DesignCircle) -> Ellipse {
        Ellipse {
            centre: design.centre + Vector2::new(self.offset_u, self.offset_v),
            semi_major: 0.5 * self.major,
            semi_minor: 0.5 * self.minor,
            angle: self.major_axis_deg.to_radians(),
        }
    }
}

impl std::str::FromStr for PlantedRing {
    type Err = Error;
    /// `RING:OFFSET_U:OFFSET_V:MAJOR:MINOR:MAJOR_AXIS_DEG` (metres, degrees).
    fn from_str(s: &str) -> Result<Self> {
        let f: Vec<&str> = s.split(':').collect();
        let bad = |why: &str| Error::invalid("planted ring", s, format!("{why}; expected RING:OFFSET_U:OFFSET_V:MAJOR:MINOR:MAJOR_AXIS_DEG, e.g. 40:0.01:-0.02:5.54:5.46:10"));
        if f.len() != 6 {
            return Err(bad("six fields"));
        }
        let ring = f[0].trim().parse::<i64>().map_err(|_| bad("the ring is not an integer"))?;
        let n = |x: &str| x.trim().parse::<Real>().map_err(|_| bad("not a number"));
        Ok(PlantedRing { ring, offset_u: n(f[1])?, offset_v: n(f[2])?, major: n(f[3])?, minor: n(f[4])?, major_axis_deg: n(f[5])? })
    }
}

/// A radial step over an angular sector of one ring (module doc): the
/// lining there stands `step` further out (negative: in).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SectorStep {
    /// The ring number.
    pub ring: i64,
    /// Start of the sector, crown-based degrees (positive to `+u`).
    pub from_deg: Real,
    /// End of the sector, degrees, reached from `from_deg` in increasing
    /// angle (it may wrap through 180°).
    pub to_deg: Real,
    /// The step, metres, positive outward.
    pub step: Real,
    /// The segment whose span this is, when planted as a segment step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment: Option<u32>,
}

/// The angular width of the sector from `from` to `to` in increasing angle,
/// degrees in `(0, 360]` (equal ends: the full circle).
fn sector_width(from: Real, to: Real) -> Real {
    let w = (to - from).rem_euclid(360.0);
    if w == 0.0 {
        360.0
    } else {
        w
    }
}

/// Whether `deg` lies in the sector `[from, from + width)`.
fn in_sector(deg: Real, from: Real, width: Real) -> bool {
    (deg - from).rem_euclid(360.0) < width
}

impl SectorStep {
    /// Whether the crown-based angle `deg` lies in the sector.
    pub fn contains(&self, deg: Real) -> bool {
        in_sector(deg, self.from_deg, sector_width(self.from_deg, self.to_deg))
    }

    /// The step of segment `segment` (numbered as
    /// [`RingLayout::segment_at`]) of ring `ring`: its span between its
    /// joints (key rotation included).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a ring not in the layout, a layout
    /// without joints, or a segment number not in `1..=joints`.
    pub fn segment(layout: &RingLayout, ring: i64, segment: u32, step: Real) -> Result<SectorStep> {
        let r = layout.rings().iter().find(|r| r.number == ring).ok_or_else(|| Error::invalid("segment step ring", ring, "is not a ring of the layout"))?;
        let joints = layout.ring_joints_deg(r);
        if joints.is_empty() {
            return Err(Error::invalid("segment step", format!("{ring}:{segment}"), "needs the segment joints (joints_deg)"));
        }
        let n = joints.len() as u32;
        if !(1..=n).contains(&segment) {
            return Err(Error::invalid("segment step segment", segment, format!("must be 1..={n}")));
        }
        let k = segment as usize - 1;
        Ok(SectorStep { ring, from_deg: joints[k], to_deg: joints[(k + 1) % joints.len()], step, segment: Some(segment) })
    }
}

impl SectorStep {
    /// A segment step from its spec `RING:SEGMENT:STEP` ([`SectorStep::segment`]).
    ///
    /// # Errors
    /// A spec that does not parse, or as [`SectorStep::segment`].
    pub fn segment_spec(layout: &RingLayout, spec: &str) -> Result<SectorStep> {
        let f: Vec<&str> = spec.split(':').collect();
        let bad = || Error::invalid("segment step", spec, "expected RING:SEGMENT:STEP, e.g. 40:2:0.005");
        let [ring, segment, step] = f.as_slice() else { return Err(bad()) };
        let ring = ring.trim().parse::<i64>().map_err(|_| bad())?;
        let segment = segment.trim().parse::<u32>().map_err(|_| bad())?;
        let step = step.trim().parse::<Real>().map_err(|_| bad())?;
        SectorStep::segment(layout, ring, segment, step)
    }
}

impl std::str::FromStr for SectorStep {
    type Err = Error;
    /// `RING:FROM:TO:STEP` (degrees, metres).
    fn from_str(s: &str) -> Result<Self> {
        let f: Vec<&str> = s.split(':').collect();
        let bad = |why: &str| Error::invalid("ring step", s, format!("{why}; expected RING:FROM_DEG:TO_DEG:STEP, e.g. 40:60:120:0.006"));
        if f.len() != 4 {
            return Err(bad("four fields"));
        }
        let ring = f[0].trim().parse::<i64>().map_err(|_| bad("the ring is not an integer"))?;
        let n = |x: &str| x.trim().parse::<Real>().map_err(|_| bad("not a number"));
        Ok(SectorStep { ring, from_deg: n(f[1])?, to_deg: n(f[2])?, step: n(f[3])?, segment: None })
    }
}

/// Something in front of the lining over an angular sector, along the whole
/// drive (a cable tray, a walkway): a circular arc `depth` inside the design
/// intrados about the design centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Occluder {
    /// Start of the sector, crown-based degrees.
    pub from_deg: Real,
    /// End of the sector, degrees (increasing angle from `from_deg`).
    pub to_deg: Real,
    /// Distance inside the design intrados, metres.
    pub depth: Real,
}

impl std::str::FromStr for Occluder {
    type Err = Error;
    /// `FROM:TO:DEPTH` (degrees, metres).
    fn from_str(s: &str) -> Result<Self> {
        let f: Vec<&str> = s.split(':').collect();
        let bad = |why: &str| Error::invalid("occluder", s, format!("{why}; expected FROM_DEG:TO_DEG:DEPTH, e.g. 100:130:0.3"));
        if f.len() != 3 {
            return Err(bad("three fields"));
        }
        let n = |x: &str| x.trim().parse::<Real>().map_err(|_| bad("not a number"));
        Ok(Occluder { from_deg: n(f[0])?, to_deg: n(f[1])?, depth: n(f[2])? })
    }
}

/// How large the planted wriggle of [`ShieldOptions::wriggle`] is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriggleOptions {
    /// Largest centre offset each way along `u` and `v`, metres (default 0.015).
    pub offset: Real,
    /// Largest ovality `(major − minor) / D` (default 0.004).
    pub ovality: Real,
    /// Seed.
    pub seed: u64,
}

impl Default for WriggleOptions {
    fn default() -> Self {
        WriggleOptions { offset: 0.015, ovality: 0.004, seed: 1 }
    }
}

/// The ring lining to simulate (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct ShieldOptions {
    /// The rings and their segment joints.
    pub layout: RingLayout,
    /// The planted shape of each ring, by number; a ring not listed is the
    /// design circle.
    pub rings: Vec<PlantedRing>,
    /// The radial steps.
    pub steps: Vec<SectorStep>,
    /// The occluders.
    pub occluders: Vec<Occluder>,
    /// Straight slices per ring (default 4).
    pub slices_per_ring: usize,
}

impl ShieldOptions {
    /// Rings with no deformation, steps or occluders.
    pub fn new(layout: RingLayout) -> ShieldOptions {
        ShieldOptions { layout, rings: Vec::new(), steps: Vec::new(), occluders: Vec::new(), slices_per_ring: 4 }
    }

    /// A smooth wriggle and ovalisation, as a TBM drive leaves its rings,
    /// from `w.seed`: at ring mid station `s`,
    /// `offset_u = A (0.6 sin(2π s/90 + φ₁) + 0.4 sin(2π s/37 + φ₂))`, the
    /// same with other phases for `offset_v`, ovality
    /// `w.ovality · (0.55 + 0.45 sin(2π s/60 + φ₅))`, major axis at
    /// `25° sin(2π s/75 + φ₆)` (squatting under the ground load), axes
    /// `D (1 ± ovality/2)` (`A = w.offset`, phases uniform from the seed).
    pub fn wriggle(layout: RingLayout, radius: Real, w: &WriggleOptions) -> ShieldOptions {
        let mut rng = Rng::stream(w.seed, STREAM_WRIGGLE, 0);
        let phase: Vec<Real> = (0..6).map(|_| rng.uniform() * std::f64::consts::TAU).collect();
        let wave = |s: Real, l: Real, k: usize| (std::f64::consts::TAU * s / l + phase[k]).sin();
        let d = 2.0 * radius;
        let rings = layout
            .rings()
            .iter()
            .map(|r| {
                let s = r.mid();
                let ov = w.ovality * (0.55 + 0.45 * wave(s, 60.0, 4));
                PlantedRing {
                    ring: r.number,
                    offset_u: w.offset * (0.6 * wave(s, 90.0, 0) + 0.4 * wave(s, 37.0, 1)),
                    offset_v: w.offset * (0.6 * wave(s, 80.0, 2) + 0.4 * wave(s, 41.0, 3)),
                    major: d * (1.0 + 0.5 * ov),
                    minor: d * (1.0 - 0.5 * ov),
                    major_axis_deg: 25.0 * wave(s, 75.0, 5),
                }
            })
            .collect();
        ShieldOptions { rings, ..ShieldOptions::new(layout) }
    }

    /// Plants `p`, replacing what was planted for its ring.
    pub fn plant(&mut self, p: PlantedRing) {
        self.rings.retain(|r| r.ring != p.ring);
        self.rings.push(p);
    }

    /// Checks the planted values against `design`, naming the first bad one.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a planted ring not in the layout or
    /// given twice, axes not finite and `0 < minor ≤ major`, an axis or
    /// offset more than a tenth of the design diameter off, a step not
    /// finite or larger than [`MAX_STEP`], a sector angle not finite, an
    /// occluder depth not in `(0, R)`, or no slices.
    pub fn validate(&self, design: &DesignCircle) -> Result<()> {
        let known = |ring: i64| self.layout.rings().iter().any(|r| r.number == ring);
        let d = design.diameter();
        let mut seen: Vec<i64> = Vec::with_capacity(self.rings.len());
        for p in &self.rings {
            let name = format!("planted ring {}", p.ring);
            if !known(p.ring) {
                return Err(Error::invalid(name, p.ring, "is not a ring of the layout"));
            }
            if seen.contains(&p.ring) {
                return Err(Error::invalid(name, p.ring, "is planted twice"));
            }
            seen.push(p.ring);
            let values = [p.offset_u, p.offset_v, p.major, p.minor, p.major_axis_deg];
            if !(values.iter().all(|v| v.is_finite()) && p.minor > 0.0 && p.minor <= p.major) {
                return Err(Error::invalid(name, format!("{values:?}"), "needs finite values and 0 < minor ≤ major"));
            }
            if (p.major - d).abs() > 0.1 * d || (p.minor - d).abs() > 0.1 * d || p.offset_u.hypot(p.offset_v) > 0.1 * d {
                return Err(Error::invalid(name, format!("{values:?}"), format!("axes and offset must be within a tenth of the design diameter {d} m")));
            }
        }
        for s in &self.steps {
            let name = format!("step of ring {}", s.ring);
            if !known(s.ring) {
                return Err(Error::invalid(name, s.ring, "is not a ring of the layout"));
            }
            if !(s.from_deg.is_finite() && s.to_deg.is_finite()) {
                return Err(Error::invalid(name, format!("{}..{}", s.from_deg, s.to_deg), "needs finite angles (degrees)"));
            }
            if !(s.step.is_finite() && s.step.abs() <= MAX_STEP) {
                return Err(Error::invalid(name, s.step, format!("must be finite and within ±{MAX_STEP} m")));
            }
        }
        for o in &self.occluders {
            if !(o.from_deg.is_finite() && o.to_deg.is_finite() && o.depth.is_finite() && o.depth > 0.0 && o.depth < design.radius) {
                return Err(Error::invalid("occluder", format!("{}:{}:{}", o.from_deg, o.to_deg, o.depth), format!("needs finite angles and 0 < depth < R = {}", design.radius)));
            }
        }
        if self.slices_per_ring == 0 {
            return Err(Error::invalid("slices per ring", 0, "must be at least 1"));
        }
        Ok(())
    }

    /// The planted shape of ring `number` (the design circle when not planted).
    fn planted(&self, number: i64, radius: Real) -> PlantedRing {
        self.rings.iter().find(|p| p.ring == number).copied().unwrap_or(PlantedRing::round(number, radius))
    }
}

/// One ring's truth (`TRUTH.json` `shield.rings`): its faces, the planted
/// shape and what the ring fit should report of it (DESIGN.md "Shield
/// tunnels"); metres, degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RingTruth {
    /// The ring number.
    pub ring: i64,
    /// Start-face station.
    pub start: Real,
    /// End-face station.
    pub end: Real,
    /// Mid station, where the ring is measured.
    pub station: Real,
    /// Key rotation of its segment joints, degrees.
    pub key_deg: Real,
    /// Centre minus design centre along `u`.
    pub offset_u: Real,
    /// Centre minus design centre along `v`.
    pub offset_v: Real,
    /// Full major axis.
    pub major: Real,
    /// Full minor axis.
    pub minor: Real,
    /// Major axis from `+u` towards `+v`, folded into `(−90, 90]`.
    pub major_axis_deg: Real,
    /// `(major − minor) / D`.
    pub ovality: Real,
    /// Chord through the centre along `u`.
    pub diameter_h: Real,
    /// Chord through the centre along `v`.
    pub diameter_v: Real,
}

/// The truth of a ring lining (`TRUTH.json` field `shield`): the design
/// circle, the joints, every ring's [`RingTruth`], the planted steps and
/// the occluders. [`ShieldTruth::radial`] gives the as-built surface's
/// distance from the design centre at any angle, from which the expected
/// joint steps follow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShieldTruth {
    /// Design intrados radius `R`, metres.
    pub radius: Real,
    /// Height of the design centre above the alignment, metres.
    pub centre_height: Real,
    /// Track bed height `v`, metres, if any.
    pub invert: Option<Real>,
    /// Segment joints before key rotation, crown-based degrees in `[0, 360)`.
    pub joints_deg: Vec<Real>,
    /// Straight slices per ring of the simulated surface.
    pub slices_per_ring: usize,
    /// Per ring of the layout (within the alignment), in station order.
    pub rings: Vec<RingTruth>,
    /// The planted radial steps.
    pub steps: Vec<SectorStep>,
    /// The occluders.
    pub occluders: Vec<Occluder>,
}

fn fold_deg(deg: Real) -> Real {
    let w = wrap_deg(deg);
    if w > 90.0 {
        w - 180.0
    } else if w <= -90.0 {
        w + 180.0
    } else {
        w
    }
}

/// The positive root of `a t² + 2 b t + c = 0` for `c < 0 < a` (the exit of
/// a ray from inside), in the stable form.
fn exit_root(a: Real, b: Real, c: Real) -> Option<Real> {
    if !(a > 0.0 && c < 0.0) {
        return None;
    }
    let s = (b * b - a * c).sqrt();
    let t = if b >= 0.0 { -c / (s + b) } else { (s - b) / a };
    t.is_finite().then_some(t)
}

impl ShieldTruth {
    /// The design circle.
    ///
    /// # Errors
    /// A hand-edited file with a bad radius or centre.
    pub fn design(&self) -> Result<DesignCircle> {
        DesignCircle::new(Point2::new(0.0, self.centre_height), self.radius, self.invert)
    }

    /// Ring `number`'s truth.
    pub fn ring(&self, number: i64) -> Option<&RingTruth> {
        self.rings.iter().find(|r| r.ring == number)
    }

    /// The summed planted step of ring `number` at the crown-based angle `deg`, metres.
    pub fn step_at(&self, number: i64, deg: Real) -> Real {
        self.steps.iter().filter(|s| s.ring == number && s.contains(deg)).map(|s| s.step).sum()
    }

    /// The distance from the design centre of ring `number`'s surface in the
    /// crown-based direction `deg` (module doc), metres; `None` for a ring
    /// not in the truth.
    pub fn radial(&self, number: i64, deg: Real) -> Option<Real> {
        let r = self.ring(number)?;
        let design = self.design().ok()?;
        let step = self.step_at(number, deg);
        let e = PlantedRing { ring: r.ring, offset_u: r.offset_u, offset_v: r.offset_v, major: r.major, minor: r.minor, major_axis_deg: r.major_axis_deg }.ellipse(&design);
        let q = Ellipse { semi_major: e.semi_major + step, semi_minor: e.semi_minor + step, ..e }.quadratic();
        let d = crate::profile::angle_direction(deg);
        let o = design.centre - e.centre;
        exit_root(d.dot(&(q * d)), d.dot(&(q * o)), o.dot(&(q * o)) - 1.0)
    }

    /// The expected step across the circumferential joint from ring `ring`
    /// to ring `next` at the crown-based angle `deg` (DESIGN.md: the later
    /// minus the earlier), metres.
    pub fn ring_joint_step(&self, ring: i64, next: i64, deg: Real) -> Option<Real> {
        Some(self.radial(next, deg)? - self.radial(ring, deg)?)
    }

    /// The expected step across the segment joint of ring `ring` at `deg`
    /// measured from windows centred `half_deg` either side (the side of the
    /// larger angle minus the other), metres.
    pub fn segment_joint_step(&self, ring: i64, deg: Real, half_deg: Real) -> Option<Real> {
        Some(self.radial(ring, deg + half_deg)? - self.radial(ring, deg - half_deg)?)
    }
}

/// One surface piece of a ring: an elliptic cylinder valid where the summed
/// step of the angle equals its own (`occluder: None`), or an occluder's arc
/// over its sector.
#[derive(Debug, Clone, Copy)]
struct Piece {
    centre: Point2,
    q: Matrix2<Real>,
    step: Real,
    occluder: Option<(Real, Real)>,
}

/// One ring's surface pieces and steps.
#[derive(Debug, Clone)]
struct RingSurface {
    pieces: Vec<Piece>,
    steps: Vec<(Real, Real, Real)>,
}

impl RingSurface {
    fn step_at(&self, deg: Real) -> Real {
        self.steps.iter().filter(|(from, width, _)| in_sector(deg, *from, *width)).map(|s| s.2).sum()
    }
}

/// A straight slice: its ring and its mid station's frame (origin relative
/// to the simulation's local origin).
#[derive(Debug, Clone, Copy)]
struct Slice {
    ring: usize,
    origin: Vector3,
    lateral: Vector3,
    up: Vector3,
}

/// A normal plane between slices: origin (local) and tangent.
#[derive(Debug, Clone, Copy)]
struct Face {
    origin: Vector3,
    tangent: Vector3,
    station: Real,
}

impl Face {
    fn side(&self, p: &Vector3) -> Real {
        (p - self.origin).dot(&self.tangent)
    }
}

/// A hit on the ring lining: the ray parameter and the unit surface normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SurfaceHit {
    pub(crate) t: Real,
    pub(crate) normal: Vector3,
}

/// The ring lining built for ray casting (module doc).
#[derive(Debug, Clone)]
pub(crate) struct ShieldModel {
    design: DesignCircle,
    rings: Vec<RingSurface>,
    slices: Vec<Slice>,
    /// `faces[k]` and `faces[k + 1]` bound slice `k`.
    faces: Vec<Face>,
    truth: ShieldTruth,
}

/// Most rounds of moving a ray's hit to the slice holding it.
const MAX_ROUNDS: usize = 8;

impl ShieldModel {
    /// Builds the lining of `o` on `alignment` about `design`, in
    /// coordinates relative to `local_origin`; rings (or their parts)
    /// beyond the alignment are left out.
    ///
    /// # Errors
    /// As [`ShieldOptions::validate`]; a layout with no ring on the
    /// alignment.
    pub(crate) fn new(alignment: &Alignment, design: &DesignCircle, o: &ShieldOptions, local_origin: &crate::math::Point3) -> Result<ShieldModel> {
        o.validate(design)?;
        let (s0, s1) = (alignment.start(), alignment.end());
        let mut rings = Vec::new();
        let mut truths = Vec::new();
        let mut slices = Vec::new();
        let mut faces: Vec<Face> = Vec::new();
        let face = |s: Real| -> Result<Face> {
            let f = alignment.frame(s, Plane::Normal)?;
            Ok(Face { origin: f.origin - *local_origin, tangent: f.tangent, station: s })
        };
        for ring in o.layout.rings() {
            let (a, b) = (ring.start.max(s0), ring.end.min(s1));
            if b <= a {
                continue;
            }
            let p = o.planted(ring.number, design.radius);
            let e = p.ellipse(design);
            let steps: Vec<(Real, Real, Real)> = o.steps.iter().filter(|s| s.ring == ring.number).map(|s| (s.from_deg, sector_width(s.from_deg, s.to_deg), s.step)).collect();
            // One piece per distinct summed step: the sums over the sectors' ends.
            let mut sums: Vec<Real> = vec![0.0];
            for &(from, width, _) in &steps {
                for deg in [from, from + width] {
                    for probe in [deg - 1e-6, deg + 1e-6] {
                        let v: Real = steps.iter().filter(|(f, w, _)| in_sector(probe, *f, *w)).map(|s| s.2).sum();
                        if !sums.contains(&v) {
                            sums.push(v);
                        }
                    }
                }
            }
            let mut pieces: Vec<Piece> = sums
                .iter()
                .map(|&step| Piece {
                    centre: e.centre,
                    q: Ellipse { semi_major: e.semi_major + step, semi_minor: e.semi_minor + step, ..e }.quadratic(),
                    step,
                    occluder: None,
                })
                .collect();
            pieces.extend(o.occluders.iter().map(|oc| Piece {
                centre: design.centre,
                q: Matrix2::identity() / (design.radius - oc.depth).powi(2),
                step: 0.0,
                occluder: Some((oc.from_deg, sector_width(oc.from_deg, oc.to_deg))),
            }));
            let index = rings.len();
            rings.push(RingSurface { pieces, steps });
            let diameter = |deg: Real| 2.0 * e.radius_along(deg.to_radians());
            truths.push(RingTruth {
                ring: ring.number,
                start: ring.start,
                end: ring.end,
                station: ring.mid(),
                key_deg: ring.key_deg,
                offset_u: p.offset_u,
                offset_v: p.offset_v,
                major: p.major,
                minor: p.minor,
                major_axis_deg: fold_deg(p.major_axis_deg),
                ovality: (p.major - p.minor) / design.diameter(),
                diameter_h: diameter(0.0),
                diameter_v: diameter(90.0),
            });
            let n = o.slices_per_ring;
            if faces.last().map_or(true, |f| f.station != a) {
                faces.push(face(a)?);
            }
            for k in 0..n {
                let (lo, hi) = (a + (b - a) * k as Real / n as Real, if k + 1 == n { b } else { a + (b - a) * (k + 1) as Real / n as Real });
                let f = alignment.frame(0.5 * (lo + hi), Plane::Normal)?;
                slices.push(Slice { ring: index, origin: f.origin - *local_origin, lateral: f.lateral, up: f.up });
                faces.push(face(hi)?);
            }
        }
        if slices.is_empty() {
            let (from, to) = o.layout.span();
            return Err(Error::invalid("ring layout", format!("{from} .. {to}"), format!("holds no ring on the alignment's stations {s0} .. {s1}")));
        }
        let truth = ShieldTruth {
            radius: design.radius,
            centre_height: design.centre.y,
            invert: design.invert,
            joints_deg: o.layout.joints_deg().to_vec(),
            slices_per_ring: o.slices_per_ring,
            rings: truths,
            steps: o.steps.clone(),
            occluders: o.occluders.clone(),
        };
        Ok(ShieldModel { design: *design, rings, slices, faces, truth })
    }

    /// The truth of the lining.
    pub(crate) fn truth(&self) -> &ShieldTruth {
        &self.truth
    }

    /// The slice holding station `s` (the first or last beyond the ends).
    pub(crate) fn slice_at(&self, s: Real) -> usize {
        self.faces.partition_point(|f| f.station <= s).saturating_sub(1).min(self.slices.len() - 1)
    }

    /// The slice whose space holds `p`, searched from slice `k`; `None`
    /// beyond the first or last face.
    fn locate(&self, p: &Vector3, mut k: usize) -> Option<usize> {
        let n = self.slices.len();
        // Jump by the distance along the tangent, then walk the faces.
        let ahead = self.faces[k].side(p);
        let s = self.faces[k].station + ahead;
        k = self.faces.partition_point(|f| f.station <= s).saturating_sub(1).min(n - 1);
        loop {
            if self.faces[k].side(p) < 0.0 {
                k = k.checked_sub(1)?;
            } else if self.faces[k + 1].side(p) >= 0.0 {
                k += 1;
                if k == n {
                    return None;
                }
            } else {
                return Some(k);
            }
        }
    }

    /// The nearest valid exit of the ray `o + t d` through slice `k`'s
    /// pieces, with the point's normal.
    fn slice_hit(&self, k: usize, o: &Vector3, d: &Vector3) -> Option<SurfaceHit> {
        let sl = &self.slices[k];
        let ring = &self.rings[sl.ring];
        let rel = o - sl.origin;
        let q0 = Point2::new(rel.dot(&sl.lateral), rel.dot(&sl.up));
        let dq = Vector2::new(d.dot(&sl.lateral), d.dot(&sl.up));
        let mut best: Option<(Real, &Piece, Point2)> = None;
        for piece in &ring.pieces {
            let e = q0 - piece.centre;
            let qd = piece.q * dq;
            let Some(t) = exit_root(dq.dot(&qd), e.dot(&qd), e.dot(&(piece.q * e)) - 1.0) else { continue };
            if best.is_some_and(|b| b.0 <= t) {
                continue;
            }
            let at = q0 + dq * t;
            let deg = self.design.angle_deg(&at);
            let valid = match piece.occluder {
                Some((from, width)) => in_sector(deg, from, width),
                None => ring.step_at(deg) == piece.step,
            };
            if valid {
                best = Some((t, piece, at));
            }
        }
        let (t, piece, at) = best?;
        let g = piece.q * (at - piece.centre);
        let normal = (sl.lateral * g.x + sl.up * g.y).normalize();
        Some(SurfaceHit { t, normal })
    }

    /// The first hit of the ray `o + t d` (`d` unit, `o` local and inside
    /// the lining near slice `start`) before `t_max` (module doc).
    pub(crate) fn first_hit(&self, o: &Vector3, d: &Vector3, t_max: Real, start: usize) -> Option<SurfaceHit> {
        let mut k = start;
        let mut previous = usize::MAX;
        for _ in 0..MAX_ROUNDS {
            let hit = self.slice_hit(k, o, d)?;
            if hit.t >= t_max {
                return None;
            }
            let p = o + d * hit.t;
            let holder = self.locate(&p, k)?;
            if holder == k {
                return Some(hit);
            }
            if holder == previous {
                // Falling between two slices: a face standing proud (module doc).
                return None;
            }
            previous = k;
            k = holder;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::math::Point3;

    fn straight() -> Alignment {
        Alignment::new(vec![Pile { station: 0.0, point: Point3::new(0.0, 0.0, 0.0) }, Pile { station: 12.0, point: Point3::new(12.0, 0.0, 0.0) }]).unwrap()
    }

    #[test]
    fn a_ray_meets_the_planted_ellipse_and_its_steps_exactly() {
        let a = straight();
        let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, None).unwrap();
        let layout = RingLayout::regular(1.2, 1, 0.0, 12.0, &[0.0, 90.0, 180.0, 270.0]).unwrap();
        let mut o = ShieldOptions::new(layout.clone());
        o.rings.push(PlantedRing { ring: 5, offset_u: 0.01, offset_v: -0.005, major: 5.52, minor: 5.48, major_axis_deg: 20.0 });
        o.steps.push(SectorStep::segment(&layout, 5, 2, 0.006).unwrap());
        let m = ShieldModel::new(&a, &design, &o, &Point3::origin()).unwrap();
        let truth = m.truth();
        assert_eq!(truth.rings.len(), 10);
        // Ring 5 spans 4.8 .. 6.0; cast from the axis at 5.4 in many directions.
        let start = m.slice_at(5.4);
        for k in 0..360 {
            let deg = k as Real + 0.5;
            // World: x along the tunnel, lateral u = +y (left), v = +z.
            let dir = crate::profile::angle_direction(deg);
            let d = Vector3::new(0.0, dir.x, dir.y);
            let hit = m.first_hit(&Vector3::new(5.4, 0.0, 0.0), &d, 30.0, start).unwrap();
            let expect = truth.radial(5, deg).unwrap();
            assert!((hit.t - expect).abs() < 1e-9, "{deg}: {} vs {expect}", hit.t);
            assert!(hit.normal.dot(&d) > 0.9);
        }
        // Segment 2 spans 90° .. 180°: +6 mm there, on top of the ellipse.
        let e = o.rings[0].ellipse(&design);
        let q = Ellipse { semi_major: e.semi_major + 0.006, semi_minor: e.semi_minor + 0.006, ..e };
        let at = |deg: Real| design.centre + angle(deg) * truth.radial(5, deg).unwrap();
        assert!(q.radial_residual(&at(135.0)).abs() < 1e-12 && (e.radial_residual(&at(135.0)) - 0.006).abs() < 1e-5);
        assert!(e.radial_residual(&at(45.0)).abs() < 1e-12);
        // Expected segment steps at 90° (+6 mm) and 180° (−6 mm).
        assert!((truth.segment_joint_step(5, 90.0, 1e-6).unwrap() - 0.006).abs() < 1e-5);
        assert!((truth.segment_joint_step(5, 180.0, 1e-6).unwrap() + 0.006).abs() < 1e-5);
        assert!((truth.ring(5).unwrap().ovality - 0.04 / 5.5).abs() < 1e-15);
    }

    fn angle(deg: Real) -> Vector2 {
        crate::profile::angle_direction(deg)
    }

    #[test]
    fn rays_along_the_tunnel_hit_the_ring_they_reach_and_occluders_hide() {
        let a = straight();
        let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, None).unwrap();
        let layout = RingLayout::regular(1.2, 1, 0.0, 12.0, &[]).unwrap();
        let mut o = ShieldOptions::new(layout);
        o.rings.push(PlantedRing { ring: 8, offset_u: 0.0, offset_v: 0.02, major: 5.5, minor: 5.5, major_axis_deg: 0.0 });
        o.occluders.push(Occluder { from_deg: -100.0, to_deg: -80.0, depth: 0.3 });
        let m = ShieldModel::new(&a, &design, &o, &Point3::origin()).unwrap();
        // From station 2 at the axis, up at 45° towards +x: the crown at x = 2 + 2.75 (ring 4 round).
        let d = Vector3::new(1.0, 0.0, 1.0).normalize();
        let h = m.first_hit(&Vector3::new(2.0, 0.0, 0.0), &d, 30.0, m.slice_at(2.0)).unwrap();
        assert!((h.t - 2.75 * 2f64.sqrt()).abs() < 1e-9);
        // To ring 8 (8.4 .. 9.6), raised 20 mm: the crown at v = 2.77.
        let d = Vector3::new(9.0 - 2.0, 0.0, 2.77).normalize();
        let h = m.first_hit(&Vector3::new(2.0, 0.0, 0.0), &d, 30.0, m.slice_at(2.0)).unwrap();
        assert!(((2.0 + h.t * d.x) - 9.0).abs() < 1e-9 && ((h.t * d.z) - 2.77).abs() < 1e-9);
        // Right springline (−90°, −u = −y): the occluder 0.3 m inside.
        let h = m.first_hit(&Vector3::new(2.0, 0.0, 0.0), &Vector3::new(0.0, -1.0, 0.0), 30.0, m.slice_at(2.0)).unwrap();
        assert!((h.t - 2.45).abs() < 1e-12);
        // Beyond the last ring: nothing.
        assert!(m.first_hit(&Vector3::new(11.0, 0.0, 0.0), &Vector3::x(), 30.0, m.slice_at(11.0)).is_none());
    }

    #[test]
    fn on_a_graded_curve_the_hits_lie_on_the_planted_ellipse_at_their_own_station() {
        // 60 m of a 300 m radius curve rising at 3 %, piles every 5 m.
        let piles = (0..=12)
            .map(|k| {
                let s = 5.0 * k as Real;
                let a = s / 300.0;
                Pile { station: s, point: Point3::new(300.0 * a.sin(), 300.0 * (1.0 - a.cos()), 0.03 * s) }
            })
            .collect();
        let a = Alignment::new(piles).unwrap();
        let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, None).unwrap();
        let layout = RingLayout::regular(1.2, 1, 0.0, 60.0, &[]).unwrap();
        let o = ShieldOptions::wriggle(layout, 2.75, &WriggleOptions { offset: 0.02, ovality: 0.008, seed: 3 });
        let origin = a.position(30.0).unwrap();
        let m = ShieldModel::new(&a, &design, &o, &origin).unwrap();
        let start = m.slice_at(30.0);
        let (mut worst, mut hits): (Real, usize) = (0.0, 0);
        for i in 0..40 {
            for j in 0..90 {
                let (az, el) = ((j as Real * 4.0).to_radians(), (-50.0 + 2.5 * i as Real).to_radians());
                let d = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                let Some(h) = m.first_hit(&Vector3::zeros(), &d, 20.0, start) else { continue };
                let p = origin + d * h.t;
                let loc = a.locate(&p, Plane::Normal).unwrap();
                let ring = o.layout.ring_at(loc.station).unwrap();
                let e = o.rings.iter().find(|r| r.ring == ring.number).unwrap().ellipse(&design);
                worst = worst.max(e.radial_residual(&Point2::new(loc.lateral, loc.vertical)).abs());
                hits += 1;
            }
        }
        assert!(hits > 3000, "{hits} hits");
        // The slices' sagitta L²/(8 Rc) = 0.3²/2400 m = 0.04 mm, and the ring faces.
        assert!(worst < 5e-5, "worst radial residual {worst} m");
    }

    #[test]
    fn specs_parse_and_bad_plantings_are_named() {
        let s: SectorStep = "40:60:120:0.006".parse().unwrap();
        assert_eq!((s.ring, s.from_deg, s.to_deg, s.step), (40, 60.0, 120.0, 0.006));
        assert!(s.contains(90.0) && !s.contains(130.0));
        let w: SectorStep = "1:150:-150:0.004".parse().unwrap();
        assert!(w.contains(180.0) && w.contains(-170.0) && !w.contains(0.0));
        assert!("1:2:3".parse::<SectorStep>().is_err());
        let oc: Occluder = "100:130:0.3".parse().unwrap();
        assert_eq!(oc.depth, 0.3);
        let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, None).unwrap();
        let layout = RingLayout::regular(1.2, 1, 0.0, 12.0, &[0.0, 180.0]).unwrap();
        let mut o = ShieldOptions::new(layout.clone());
        o.steps.push(SectorStep { ring: 99, ..s });
        assert!(o.validate(&design).unwrap_err().to_string().contains("ring 99"));
        let mut o = ShieldOptions::new(layout.clone());
        o.rings.push(PlantedRing { minor: 5.6, ..PlantedRing::round(3, 2.75) });
        assert!(o.validate(&design).unwrap_err().to_string().contains("planted ring 3"));
        assert!(SectorStep::segment(&layout, 3, 3, 0.005).is_err());
        assert_eq!(SectorStep::segment(&layout, 3, 2, 0.005).unwrap().from_deg, 180.0);
    }
}
