//! The design layout of an alignment, as civil design software delivers it in
//! LandXML 1.2 and IFC 4.3 (`IfcAlignment`): a horizontal layout of lines,
//! circular arcs and clothoids in plan, a vertical layout of constant grades,
//! parabolic and circular vertical curves, and a start station. This module owns
//! their exact evaluation, their validation, and the conversion to the
//! [`Alignment`] the rest of tunnelscan works on. It reads no files (the readers
//! are `io::landxml` and `io::ifc`).
//!
//! # Conventions
//! - Plan coordinates are world metres, `x` east and `y` north; directions are
//!   radians counter-clockwise from `+x`. A radius is **signed: positive turns
//!   left** (counter-clockwise), and `±∞` is straight (curvature `k = 1/R`).
//! - The **station** is the design chainage: the alignment's start station plus
//!   the horizontal length along the plan layout, metres. Vertical segments are
//!   keyed by the station where they start and their *horizontal* length; the
//!   gradient is `dz/d(station)` (rise over horizontal run). A vertical radius is
//!   signed **positive for a sag** (gradient increasing, centre above) and
//!   negative for a crest.
//!
//! # Exact evaluation
//! - Line and circular arc in closed form (the arc by its chord,
//!   `2R sin(s/2R)` at direction `θ₀ + s/2R`, which stays accurate for huge radii).
//! - Clothoid: the curvature is linear in arc length, `k(t) = k₀ + (k₁−k₀) t/L`,
//!   so the direction is quadratic, `θ(t) = θ₀ + k₀t + c t²`, `c = (k₁−k₀)/2L`, and
//!   the position is the generalised Fresnel integral
//!   `P(s) = P₀ + ∫₀ˢ e^{iθ(t)} dt` (Bertolazzi & Frego, *G¹ fitting with clothoids*,
//!   Math. Methods Appl. Sci. 38 (2015), eq. 5; with `k₀ = 0` it is the classic
//!   Fresnel form, Abramowitz & Stegun 7.3.1–2). `[0, s]` is cut into `m` pieces of
//!   length `h` on which the phase change `|a| + 2|b| ≤ 1` (`a = k(t_j) h`,
//!   `b = c h²`), and on each `∫₀¹ e^{i(au + bu²)} du = Σ cₙ/(n+1)` with the
//!   Taylor coefficients of `f(u) = e^{i(au+bu²)}` from its differential equation
//!   `f' = i(a + 2bu) f`: `c₀ = 1`, `(n+1) cₙ₊₁ = i(a cₙ + 2b cₙ₋₁)`. The series of
//!   this entire function converges absolutely; it is summed until the terms fall
//!   below 1e-18, i.e. to rounding (~1e-16 relative per piece). No sampled points
//!   of the file are used.
//! - Vertical: constant grade; parabola `z = z₀ + g₀x + x²/2R`; circle of radius
//!   `|R|` tangent to the start grade, evaluated without cancellation as
//!   `z = z₀ + x (q + q₀)/(cos α₀ + √(1−q²))`, `q = q₀ + x/R`, `q₀ = sin α₀`,
//!   `α₀ = atan g₀`, gradient `q/√(1−q²)`.
//!
//! # Validation ([`Layout::new`])
//! Every length must be finite and positive, every coordinate, direction and
//! height finite, radii non-zero (`±∞` allowed where straight) and consistent with
//! the kind (a line has no radius, an arc one). Consecutive
//! vertical segments must meet in station and height within 1 mm; a grade break
//! between them is allowed (a PVI without a curve). Errors name the segment by
//! 1-based index and by the file's name or id of the element.
//!
//! # Discontinuities
//! Each horizontal segment is evaluated from its **own** given start point and
//! direction (as IfcOpenShell does), and its station is the file's chainage
//! (the start station plus the lengths before it), whether or not it meets the
//! previous segment. A boundary is a [`Discontinuity`] when the previous
//! segment's evaluated end is more than [`POSITION_TOLERANCE`] (1 mm) from the
//! given start point (a gap), its end direction more than
//! [`DIRECTION_TOLERANCE`] (1e-4 rad, i.e. 0.1 mm lateral per metre) from the
//! given start direction (a kink), or, where either side is a clothoid, its end
//! curvature differs from the other's start curvature by more than
//! `1e-7 m⁻¹ + 1e-4·max|k|` (a radius rounded to 0.01 % in the file passes; a
//! spiral ending at R = 300 m before an arc of 350 m does not). Design software
//! writes such files (a Civil 3D `<Spiral>` turned 3.4e-4 rad from the line
//! before it; an IFC segment starting 0.53 m from the previous end):
//! [`Layout::new`] accepts them and lists the discontinuities
//! ([`Layout::discontinuities`]); [`Layout::require_continuous`] is the strict
//! reading that refuses the first. Beyond a sanity limit a boundary is no
//! small discontinuity and [`Layout::new`] refuses it: a gap longer than the
//! segment that starts there, or a kink above [`MAX_KINK`] (0.5 rad, 29°: no
//! road or rail alignment turns that much at a point; such a file has a wrong
//! angle unit or a reversed element).
//!
//! # As an [`Alignment`] ([`Layout::to_alignment`])
//! A dense cubic Hermite fit with exact positions and exact tangents
//! `dC/ds = (cos θ, sin θ, g)` (the curve parameter is the station, so the speed
//! is `√(1+g²)`). Knots are at every horizontal and vertical segment boundary, and
//! each interval between them is cut into equal pieces of length at most `h`,
//! where, for a cubic Hermite interpolant of a C⁴ curve on a piece of length `h`
//! (Birkhoff & Priver, *Hermite interpolation errors for derivatives*, J. Math.
//! Phys. 46 (1967); the Peano kernel is of one sign, so the bounds hold for the
//! vector norm): `|C − H| ≤ h⁴ M/384` and `|C' − H'| ≤ √3 h³ M/216`, with
//! `M = max |C⁗|`. On a horizontal segment `d³/ds³ e^{iθ} = (−3kk' + i(k''−k³)) e^{iθ}`
//! and `k'' = 0`, so `|C⁗_xy| ≤ |k|³ + 3|k||k'|` (`|k|` at the segment's sharper
//! end); vertically a parabola has `z⁗ = 0` and a circle
//! `z⁗ = 3(1+4q²)/(R³(1−q²)^{7/2})`. `h` is chosen so the position bound is
//! 5e-6 m and the tangent bound 1e-7 (rad): together **below 0.01 mm and
//! 1e-6 rad**. At a grade break the knot takes the following segment's tangent
//! and the piece before it is shortened to `h ≤ 27ε/(4Δ)` (`Δ` the tangent jump,
//! `ε` = 5e-6 m), since a Hermite piece whose end tangent is off by `Δ` moves at
//! most `4hΔ/27`. At a position gap (a [`Discontinuity`] of more than 1 mm)
//! the piece before the knot is a bridge of [`GAP_BRIDGE`] (1 mm of station)
//! from the previous segment's end to the next one's start: outside the
//! bridges the fit is within the budgets above of each segment's own
//! evaluation; inside one it is between the two ends.
//!
//! Where the vertical layout covers only part of the horizontal one, the
//! alignment spans the stations where both exist. A layout without a vertical
//! layout gives a level alignment at the given elevation.

use crate::alignment::{Alignment, Pile};
use crate::math::{Point3, Real, Vector3};
use crate::{Error, Result};

/// Largest gap between a segment's end and the next one's start that is no
/// [`Discontinuity`] (for vertical segments, the largest allowed), metres.
pub const POSITION_TOLERANCE: Real = 1e-3;
/// Largest direction change where two horizontal segments meet that is no
/// [`Discontinuity`], radians.
pub const DIRECTION_TOLERANCE: Real = 1e-4;
/// Absolute part of the curvature agreement required at a clothoid's ends, 1/m.
pub const CURVATURE_TOLERANCE: Real = 1e-7;
/// Relative part of the curvature agreement required at a clothoid's ends.
pub const CURVATURE_RELATIVE_TOLERANCE: Real = 1e-4;
/// Largest direction kink read past (module doc, "Discontinuities"), radians.
pub const MAX_KINK: Real = 0.5;
/// Station length of the bridge the fit spans a position gap with, metres
/// (module doc, "As an Alignment").
pub const GAP_BRIDGE: Real = 1e-3;

/// Longest horizontal segment accepted, metres (beyond any real element; the
/// coordinate bound of text inputs is 1e8 m).
pub const MAX_SEGMENT_LENGTH: Real = 1e7;
/// Most turning of one spiral, radians (about 16 full turns).
pub const MAX_SPIRAL_TURNING: Real = 100.0;
/// Most points of [`Layout::to_alignment`]'s fit (about 60 MB): thousands of
/// kilometres of the tightest clothoids.
pub const MAX_FIT_PILES: usize = 1_000_000;
/// Position error budget of the Hermite fit (half the 0.01 mm goal), metres.
const FIT_POSITION: Real = 5e-6;
/// Tangent error budget of the Hermite fit, radians.
const FIT_TANGENT: Real = 1e-7;

/// The kind of a horizontal segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HorizontalKind {
    /// Straight line (both radii infinite).
    Line,
    /// Circular arc (equal, finite radii).
    CircularArc,
    /// Clothoid: curvature linear in arc length between its end radii.
    Clothoid,
}

impl HorizontalKind {
    /// The name used in JSON and messages: `line`, `circular_arc`, `clothoid`.
    pub fn name(self) -> &'static str {
        match self {
            HorizontalKind::Line => "line",
            HorizontalKind::CircularArc => "circular_arc",
            HorizontalKind::Clothoid => "clothoid",
        }
    }
}

/// The kind of a vertical segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VerticalKind {
    /// Constant gradient.
    ConstantGradient,
    /// Parabolic vertical curve: gradient linear in station.
    ParabolicArc,
    /// Circular vertical curve in the (station, height) plane.
    CircularArc,
}

impl VerticalKind {
    /// The name used in JSON and messages: `constant_gradient`, `parabolic_arc`,
    /// `circular_arc`.
    pub fn name(self) -> &'static str {
        match self {
            VerticalKind::ConstantGradient => "constant_gradient",
            VerticalKind::ParabolicArc => "parabolic_arc",
            VerticalKind::CircularArc => "circular_arc",
        }
    }
}

/// One segment of the plan layout.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizontalSegment {
    /// Line, arc or clothoid.
    pub kind: HorizontalKind,
    /// Start point `(x east, y north)`, world metres.
    pub start: [Real; 2],
    /// Start direction, radians counter-clockwise from `+x`.
    pub direction: Real,
    /// Length along the segment, metres (> 0).
    pub length: Real,
    /// Signed radius at the start (+ left), metres; `±∞` where straight.
    pub start_radius: Real,
    /// Signed radius at the end (+ left), metres; `±∞` where straight.
    pub end_radius: Real,
    /// The file's name or id of the element (may be empty), for messages.
    pub label: String,
}

/// One segment of the vertical layout.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalSegment {
    /// Constant gradient, parabola or circle.
    pub kind: VerticalKind,
    /// Station where the segment starts, metres.
    pub start_station: Real,
    /// Horizontal length, metres (> 0).
    pub length: Real,
    /// Height at the start, metres.
    pub start_height: Real,
    /// Gradient `dz/ds` at the start (0.02 = 2 %).
    pub start_gradient: Real,
    /// Signed vertical radius (+ sag, − crest), metres: for a parabola the
    /// radius at its vertex, `length / (end − start gradient)`; `±∞` for a
    /// constant gradient.
    pub radius: Real,
    /// The file's name or id of the element (may be empty), for messages.
    pub label: String,
}

/// The plan at a station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanPoint {
    /// Easting, world metres.
    pub x: Real,
    /// Northing, world metres.
    pub y: Real,
    /// Direction of increasing station, radians counter-clockwise from `+x`.
    pub direction: Real,
    /// Signed curvature (+ left), 1/m.
    pub curvature: Real,
}

/// The vertical layout at a station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalPoint {
    /// Height, metres.
    pub height: Real,
    /// Gradient `dz/ds`.
    pub gradient: Real,
}

/// Where a horizontal segment does not start exactly where the one before it
/// ends (module doc, "Discontinuities"): a position gap, a direction kink or,
/// where a clothoid is involved, a curvature jump beyond the tolerances.
#[derive(Debug, Clone, PartialEq)]
pub struct Discontinuity {
    /// Station where the segment starts (the file's chainage), metres.
    pub station: Real,
    /// 1-based index of the segment starting there.
    pub segment: usize,
    /// The file's name or id of that segment (may be empty).
    pub label: String,
    /// The file's name or id of the segment before it (may be empty).
    pub previous_label: String,
    /// Distance from the previous segment's evaluated end to the given start
    /// point, metres.
    pub gap: Real,
    /// Given start direction minus the previous segment's end direction,
    /// wrapped to `(−π, π]`, radians (+ turns left).
    pub kink: Real,
    /// Start curvature minus the previous segment's end curvature, 1/m.
    pub curvature_jump: Real,
    /// Whether the curvature jump breaks the clothoid rule (a clothoid meets
    /// the other segment; a line meeting an arc jumps by design).
    pub curvature_break: bool,
    /// The previous segment's evaluated end.
    pub end: PlanPoint,
}

impl Discontinuity {
    /// The boundary before horizontal segment `i` (≥ 1) at `station`.
    fn between(horizontal: &[HorizontalSegment], i: usize, station: Real) -> Discontinuity {
        let (prev, seg) = (&horizontal[i - 1], &horizontal[i]);
        let end = prev.eval(prev.length);
        let k0 = seg.curvatures().0;
        let clothoid = seg.kind == HorizontalKind::Clothoid || prev.kind == HorizontalKind::Clothoid;
        Discontinuity {
            station,
            segment: i + 1,
            label: seg.label.clone(),
            previous_label: prev.label.clone(),
            gap: (end.x - seg.start[0]).hypot(end.y - seg.start[1]),
            kink: angle_difference(seg.direction, end.direction),
            curvature_jump: k0 - end.curvature,
            curvature_break: clothoid && !curvatures_agree(end.curvature, k0),
            end,
        }
    }

    /// True when the boundary breaks a tolerance of the module doc.
    fn exceeds_tolerance(&self) -> bool {
        self.gap > POSITION_TOLERANCE || self.kink.abs() > DIRECTION_TOLERANCE || self.curvature_break
    }
}

impl std::fmt::Display for Discontinuity {
    /// `horizontal segment 3 (label) at station 1140: gap 0.5300 m, kink
    /// 3.400e-4 rad from the end of segment 2 (label)`, naming only what
    /// breaks a tolerance.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        if self.gap > POSITION_TOLERANCE {
            parts.push(format!("gap {:.4} m", self.gap));
        }
        if self.kink.abs() > DIRECTION_TOLERANCE {
            parts.push(format!("kink {:.3e} rad", self.kink));
        }
        if self.curvature_break {
            parts.push(format!("curvature jump {:.3e} 1/m", self.curvature_jump));
        }
        write!(
            f,
            "horizontal segment {}{} at station {}: {} from the end of segment {}{}",
            self.segment,
            labelled(&self.label),
            self.station,
            parts.join(", "),
            self.segment - 1,
            labelled(&self.previous_label)
        )
    }
}

/// A validated design layout (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    name: String,
    start_station: Real,
    horizontal: Vec<HorizontalSegment>,
    vertical: Vec<VerticalSegment>,
    /// Station where each horizontal segment starts, then the end station.
    stations: Vec<Real>,
    /// The boundaries that break a tolerance, in station order.
    discontinuities: Vec<Discontinuity>,
}

/// Which segment to evaluate at a boundary station.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// The segment ending there (left limit).
    Before,
    /// The segment starting there.
    After,
}

impl HorizontalSegment {
    /// Checks the length ([`MAX_SEGMENT_LENGTH`]) and, for a spiral, the
    /// turning ([`MAX_SPIRAL_TURNING`]: a clothoid is integrated in steps of
    /// at most a radian) before the segment is evaluated; `Err` holds the
    /// field, its value and the rule.
    pub fn check_extent(&self) -> std::result::Result<(), (&'static str, Real, String)> {
        if !(self.length.is_finite() && self.length > 0.0 && self.length <= MAX_SEGMENT_LENGTH) {
            return Err(("length", self.length, format!("must be positive and at most {MAX_SEGMENT_LENGTH} m")));
        }
        let (k0, k1) = self.curvatures();
        let turning = 0.5 * (k0.abs() + k1.abs()) * self.length;
        if self.kind == HorizontalKind::Clothoid && !(turning <= MAX_SPIRAL_TURNING) {
            return Err(("turning", turning, format!("a spiral turning more than {MAX_SPIRAL_TURNING} radians is not a road or rail curve")));
        }
        Ok(())
    }

    fn curvatures(&self) -> (Real, Real) {
        (1.0 / self.start_radius, 1.0 / self.end_radius)
    }

    /// Position, direction and curvature at arc length `s` from the start
    /// (module doc; no range check).
    pub fn eval(&self, s: Real) -> PlanPoint {
        let (k0, k1) = self.curvatures();
        let [x0, y0] = self.start;
        let th0 = self.direction;
        match self.kind {
            HorizontalKind::Line => {
                PlanPoint { x: x0 + s * th0.cos(), y: y0 + s * th0.sin(), direction: th0, curvature: 0.0 }
            }
            HorizontalKind::CircularArc => {
                let half = 0.5 * s * k0;
                let chord = if half == 0.0 { s } else { s * half.sin() / half };
                let mid = th0 + half;
                PlanPoint { x: x0 + chord * mid.cos(), y: y0 + chord * mid.sin(), direction: th0 + s * k0, curvature: k0 }
            }
            HorizontalKind::Clothoid => {
                let c = (k1 - k0) / (2.0 * self.length);
                let k_at = |t: Real| k0 + 2.0 * c * t;
                let theta = |t: Real| th0 + (k0 + c * t) * t;
                let reach = k0.abs().max(k_at(s).abs()) * s.abs() + 2.0 * c.abs() * s * s;
                let m = reach.ceil().max(1.0) as usize;
                let h = s / m as Real;
                let (mut x, mut y) = (x0, y0);
                for j in 0..m {
                    let t = h * j as Real;
                    let (re, im) = phase_integral(k_at(t) * h, c * h * h);
                    let (sn, cs) = theta(t).sin_cos();
                    x += h * (cs * re - sn * im);
                    y += h * (sn * re + cs * im);
                }
                PlanPoint { x, y, direction: theta(s), curvature: k_at(s) }
            }
        }
    }

    /// Bound on `|d⁴C/ds⁴|` over the segment (module doc).
    fn fourth_derivative_bound(&self) -> Real {
        let (k0, k1) = self.curvatures();
        let k = k0.abs().max(k1.abs());
        let dk = (k1 - k0).abs() / self.length;
        k * k * k + 3.0 * k * dk
    }
}

/// `∫₀¹ e^{i(au + bu²)} du` by the Taylor series of the integrand (module doc);
/// callers keep `|a| + 2|b| ≤ 1`.
fn phase_integral(a: Real, b: Real) -> (Real, Real) {
    // c_{n+1} = i (a c_n + 2b c_{n-1}) / (n+1), as (re, im) pairs.
    let (mut prev, mut cur) = ((0.0, 0.0), (1.0, 0.0));
    let (mut re, mut im) = (1.0, 0.0);
    for n in 0..80 {
        let (sr, si) = (a * cur.0 + 2.0 * b * prev.0, a * cur.1 + 2.0 * b * prev.1);
        let next = (-si / (n + 1) as Real, sr / (n + 1) as Real);
        re += next.0 / (n + 2) as Real;
        im += next.1 / (n + 2) as Real;
        prev = cur;
        cur = next;
        if n > 2 && cur.0.abs() + cur.1.abs() + prev.0.abs() + prev.1.abs() < 1e-18 {
            break;
        }
    }
    (re, im)
}

impl VerticalSegment {
    /// Height and gradient at horizontal distance `x` from the start (no range check).
    pub fn eval(&self, x: Real) -> VerticalPoint {
        let (z0, g0, r) = (self.start_height, self.start_gradient, self.radius);
        match self.kind {
            VerticalKind::ConstantGradient => VerticalPoint { height: z0 + g0 * x, gradient: g0 },
            VerticalKind::ParabolicArc => VerticalPoint { height: z0 + g0 * x + x * x / (2.0 * r), gradient: g0 + x / r },
            VerticalKind::CircularArc => {
                let sec = (1.0 + g0 * g0).sqrt();
                let (q0, cos0) = (g0 / sec, 1.0 / sec);
                let q = q0 + x / r;
                let root = (1.0 - q * q).sqrt();
                VerticalPoint { height: z0 + x * (q + q0) / (cos0 + root), gradient: q / root }
            }
        }
    }

    /// Gradient at the end.
    pub fn end_gradient(&self) -> Real {
        self.eval(self.length).gradient
    }

    /// Station where the segment ends.
    pub fn end_station(&self) -> Real {
        self.start_station + self.length
    }

    /// Bound on `|z⁗|` over `[x0, x1]` (module doc).
    fn fourth_derivative_bound(&self, x0: Real, x1: Real) -> Real {
        match self.kind {
            VerticalKind::CircularArc => {
                let r = self.radius;
                let q0 = self.start_gradient / (1.0 + self.start_gradient.powi(2)).sqrt();
                let q = (q0 + x0 / r).abs().max((q0 + x1 / r).abs());
                3.0 * (1.0 + 4.0 * q * q) / (r.abs().powi(3) * (1.0 - q * q).powf(3.5))
            }
            _ => 0.0,
        }
    }
}

/// `" (label)"` or nothing.
fn labelled(label: &str) -> String {
    if label.is_empty() {
        String::new()
    } else {
        format!(" ({label})")
    }
}

/// The angle `a − b` wrapped to `(−π, π]`.
fn angle_difference(a: Real, b: Real) -> Real {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

fn curvatures_agree(a: Real, b: Real) -> bool {
    (a - b).abs() <= CURVATURE_TOLERANCE + CURVATURE_RELATIVE_TOLERANCE * a.abs().max(b.abs())
}

/// A radius as a message shows it: `∞` for straight.
fn show_radius(r: Real) -> String {
    if r.is_infinite() {
        "∞".into()
    } else {
        format!("{r}")
    }
}

impl Layout {
    /// Validates and builds a layout (module doc, "Validation"). `name` labels
    /// messages; `vertical` may be empty (no vertical layout).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the segment (1-based index and label)
    /// and the rule it breaks.
    pub fn new(
        name: impl Into<String>,
        start_station: Real,
        horizontal: Vec<HorizontalSegment>,
        vertical: Vec<VerticalSegment>,
    ) -> Result<Layout> {
        let name = name.into();
        let what = |kind: &str, i: usize, label: &str, field: &str| {
            format!("alignment `{name}` {kind} segment {}{} {field}", i + 1, labelled(label))
        };
        if !start_station.is_finite() {
            return Err(Error::invalid(format!("alignment `{name}` start station"), start_station, "must be finite"));
        }
        if horizontal.is_empty() {
            return Err(Error::invalid(format!("alignment `{name}` horizontal layout"), "empty", "at least one segment is needed"));
        }
        for (i, seg) in horizontal.iter().enumerate() {
            let field = |f: &str| what("horizontal", i, &seg.label, f);
            if let Err((f, v, rule)) = seg.check_extent() {
                return Err(Error::invalid(field(f), v, rule));
            }
            if !(seg.start.iter().all(|c| c.is_finite()) && seg.direction.is_finite()) {
                return Err(Error::invalid(
                    field("start"),
                    format!("({}, {}) direction {}", seg.start[0], seg.start[1], seg.direction),
                    "must be finite",
                ));
            }
            for (f, r) in [("start radius", seg.start_radius), ("end radius", seg.end_radius)] {
                if r.is_nan() || r == 0.0 {
                    return Err(Error::invalid(field(f), r, "must be non-zero (±inf for straight)"));
                }
            }
            let (k0, k1) = seg.curvatures();
            match seg.kind {
                HorizontalKind::Line if k0 != 0.0 || k1 != 0.0 => {
                    return Err(Error::invalid(
                        field("radius"),
                        format!("{} .. {}", show_radius(seg.start_radius), show_radius(seg.end_radius)),
                        "a line has no radius",
                    ))
                }
                HorizontalKind::CircularArc if k0 == 0.0 || k0 != k1 => {
                    return Err(Error::invalid(
                        field("radius"),
                        format!("{} .. {}", show_radius(seg.start_radius), show_radius(seg.end_radius)),
                        "a circular arc has one finite radius",
                    ))
                }
                _ => {}
            }
            if i > 0 {
                let d = Discontinuity::between(&horizontal, i, 0.0);
                if d.gap > seg.length {
                    return Err(Error::invalid(
                        field("start"),
                        format!("({}, {})", seg.start[0], seg.start[1]),
                        format!(
                            "is {:.4} m from the end of segment {}{} at ({:.4}, {:.4}): more than the segment's own length {} m, so not a gap to read past",
                            d.gap,
                            i,
                            labelled(&horizontal[i - 1].label),
                            d.end.x,
                            d.end.y,
                            seg.length
                        ),
                    ));
                }
                if d.kink.abs() > MAX_KINK {
                    return Err(Error::invalid(
                        field("start direction"),
                        seg.direction,
                        format!(
                            "differs from the end direction {} of segment {}{} by {:.3e} rad > {MAX_KINK} rad, so not a kink to read past (a wrong angle unit or a reversed element?)",
                            d.end.direction,
                            i,
                            labelled(&horizontal[i - 1].label),
                            d.kink
                        ),
                    ));
                }
            }
        }
        for (i, seg) in vertical.iter().enumerate() {
            let field = |f: &str| what("vertical", i, &seg.label, f);
            if !(seg.length.is_finite() && seg.length > 0.0) {
                return Err(Error::invalid(field("length"), seg.length, "must be finite and positive"));
            }
            if ![seg.start_station, seg.start_height, seg.start_gradient].iter().all(|v| v.is_finite()) {
                return Err(Error::invalid(
                    field("start"),
                    format!("station {} height {} gradient {}", seg.start_station, seg.start_height, seg.start_gradient),
                    "must be finite",
                ));
            }
            let r = seg.radius;
            match seg.kind {
                VerticalKind::ConstantGradient if r.is_finite() => {
                    return Err(Error::invalid(field("radius"), r, "a constant gradient has no radius"))
                }
                VerticalKind::ParabolicArc | VerticalKind::CircularArc if !r.is_finite() || r == 0.0 => {
                    return Err(Error::invalid(field("radius"), r, "a vertical curve needs a finite, non-zero radius"))
                }
                VerticalKind::CircularArc => {
                    let q0 = seg.start_gradient / (1.0 + seg.start_gradient.powi(2)).sqrt();
                    if (q0 + seg.length / r).abs() >= 1.0 {
                        return Err(Error::invalid(field("length"), seg.length, format!("a circle of radius {r} turns vertical within it")));
                    }
                }
                _ => {}
            }
            if i > 0 {
                let prev = &vertical[i - 1];
                let gap = seg.start_station - prev.end_station();
                if gap.abs() > POSITION_TOLERANCE {
                    return Err(Error::invalid(
                        field("start station"),
                        seg.start_station,
                        format!("does not meet the end {} of segment {}{}", prev.end_station(), i, labelled(&prev.label)),
                    ));
                }
                let end = prev.eval(prev.length).height;
                if (end - seg.start_height).abs() > POSITION_TOLERANCE {
                    return Err(Error::invalid(
                        field("start height"),
                        seg.start_height,
                        format!("does not meet the end height {end:.4} of segment {}{}", i, labelled(&prev.label)),
                    ));
                }
            }
        }
        let mut stations = Vec::with_capacity(horizontal.len() + 1);
        let mut s = start_station;
        for seg in &horizontal {
            stations.push(s);
            s += seg.length;
        }
        stations.push(s);
        let discontinuities =
            (1..horizontal.len()).map(|i| Discontinuity::between(&horizontal, i, stations[i])).filter(Discontinuity::exceeds_tolerance).collect();
        let layout = Layout { name, start_station, horizontal, vertical, stations, discontinuities };
        if layout.has_profile() && layout.range().is_none() {
            return Err(Error::invalid(
                format!("alignment `{}` vertical layout", layout.name),
                format!("stations {} .. {}", layout.vertical[0].start_station, layout.vertical[layout.vertical.len() - 1].end_station()),
                format!("does not overlap the horizontal layout's {} .. {}", layout.start_station, layout.end_station()),
            ));
        }
        Ok(layout)
    }

    /// The alignment's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Station at the start of the horizontal layout.
    pub fn start_station(&self) -> Real {
        self.start_station
    }

    /// Station at the end of the horizontal layout.
    pub fn end_station(&self) -> Real {
        self.stations[self.stations.len() - 1]
    }

    /// Horizontal length, metres.
    pub fn length(&self) -> Real {
        self.end_station() - self.start_station
    }

    /// The plan segments.
    pub fn horizontal(&self) -> &[HorizontalSegment] {
        &self.horizontal
    }

    /// The vertical segments (empty without a vertical layout).
    pub fn vertical(&self) -> &[VerticalSegment] {
        &self.vertical
    }

    /// Station where each horizontal segment starts.
    pub fn horizontal_stations(&self) -> &[Real] {
        &self.stations[..self.horizontal.len()]
    }

    /// True when the layout has a vertical layout.
    pub fn has_profile(&self) -> bool {
        !self.vertical.is_empty()
    }

    /// The horizontal boundaries that break a tolerance (module doc,
    /// "Discontinuities"), in station order; empty for a continuous layout.
    pub fn discontinuities(&self) -> &[Discontinuity] {
        &self.discontinuities
    }

    /// The strict reading: an error for the first discontinuity, if any
    /// (module doc, "Validation").
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the segment (1-based index and
    /// label), the previous one and the gap, kink or radius at fault.
    pub fn require_continuous(&self) -> Result<()> {
        let Some(d) = self.discontinuities.first() else { return Ok(()) };
        let i = d.segment - 1;
        let (prev, seg) = (&self.horizontal[i - 1], &self.horizontal[i]);
        let what = |k: usize, field: &str| {
            format!("alignment `{}` horizontal segment {}{} {field}", self.name, k + 1, labelled(&self.horizontal[k].label))
        };
        if d.gap > POSITION_TOLERANCE {
            return Err(Error::invalid(
                what(i, "start"),
                format!("({}, {})", seg.start[0], seg.start[1]),
                format!(
                    "does not meet the end of segment {}{} at ({:.4}, {:.4}): gap {:.4} m > {POSITION_TOLERANCE} m",
                    i,
                    labelled(&prev.label),
                    d.end.x,
                    d.end.y,
                    d.gap
                ),
            ));
        }
        if d.kink.abs() > DIRECTION_TOLERANCE {
            return Err(Error::invalid(
                what(i, "start direction"),
                seg.direction,
                format!(
                    "differs from the end direction {} of segment {}{} by {:.3e} rad > {DIRECTION_TOLERANCE} rad",
                    d.end.direction,
                    i,
                    labelled(&prev.label),
                    d.kink
                ),
            ));
        }
        let (spiral, other, r_spiral, r_other) =
            if seg.kind == HorizontalKind::Clothoid { (i, i - 1, seg.start_radius, prev.end_radius) } else { (i - 1, i, prev.end_radius, seg.start_radius) };
        Err(Error::invalid(
            what(spiral, "radius"),
            show_radius(r_spiral),
            format!(
                "the clothoid's radius where it meets segment {}{} must equal that segment's radius {}",
                other + 1,
                labelled(&self.horizontal[other].label),
                show_radius(r_other)
            ),
        ))
    }

    /// The stations where the 3D alignment exists: the horizontal range, cut to
    /// the vertical layout's when there is one; `None` if they do not overlap.
    pub fn range(&self) -> Option<(Real, Real)> {
        let (mut a, mut b) = (self.start_station, self.end_station());
        if let (Some(first), Some(last)) = (self.vertical.first(), self.vertical.last()) {
            a = a.max(first.start_station);
            b = b.min(last.end_station());
        }
        (b > a).then_some((a, b))
    }

    fn horizontal_index(&self, s: Real, side: Side) -> usize {
        let starts = self.horizontal_stations();
        let i = match side {
            Side::After => starts.partition_point(|&t| t <= s),
            Side::Before => starts.partition_point(|&t| t < s),
        };
        i.saturating_sub(1).min(self.horizontal.len() - 1)
    }

    fn vertical_index(&self, s: Real, side: Side) -> usize {
        let i = match side {
            Side::After => self.vertical.partition_point(|v| v.start_station <= s),
            Side::Before => self.vertical.partition_point(|v| v.start_station < s),
        };
        i.saturating_sub(1).min(self.vertical.len() - 1)
    }

    fn check(&self, s: Real, (a, b): (Real, Real)) -> Result<()> {
        if s.is_finite() && s >= a && s <= b {
            Ok(())
        } else {
            Err(Error::StationOutOfRange { station: s, min: a, max: b })
        }
    }

    fn plan_on(&self, s: Real, side: Side) -> PlanPoint {
        let i = self.horizontal_index(s, side);
        self.horizontal[i].eval(s - self.stations[i])
    }

    fn profile_on(&self, s: Real, side: Side) -> Option<VerticalPoint> {
        if self.vertical.is_empty() {
            return None;
        }
        let v = &self.vertical[self.vertical_index(s, side)];
        Some(v.eval(s - v.start_station))
    }

    /// The plan at station `s` (at a boundary, the segment starting there).
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] outside the horizontal layout.
    pub fn plan(&self, s: Real) -> Result<PlanPoint> {
        self.check(s, (self.start_station, self.end_station()))?;
        Ok(self.plan_on(s, Side::After))
    }

    /// Height and gradient at station `s`; `None` without a vertical layout.
    ///
    /// # Errors
    /// [`Error::StationOutOfRange`] outside the vertical layout.
    pub fn profile(&self, s: Real) -> Result<Option<VerticalPoint>> {
        if let (Some(first), Some(last)) = (self.vertical.first(), self.vertical.last()) {
            self.check(s, (first.start_station, last.end_station()))?;
        }
        Ok(self.profile_on(s, Side::After))
    }

    /// World point and `dC/ds = (cos θ, sin θ, g)` at `s`; `z` from the
    /// vertical layout, or `elevation` without one.
    fn point_on(&self, s: Real, side: Side, elevation: Real) -> (Point3, Vector3) {
        let plan = self.plan_on(s, side);
        let z = self.profile_on(s, side).unwrap_or(VerticalPoint { height: elevation, gradient: 0.0 });
        let (sn, cs) = plan.direction.sin_cos();
        (Point3::new(plan.x, plan.y, z.height), Vector3::new(cs, sn, z.gradient))
    }

    /// Largest Hermite piece on `[a, b]` (inside one horizontal and one
    /// vertical segment) meeting the error budgets (module doc).
    fn piece_length(&self, a: Real, b: Real) -> Real {
        let mid = 0.5 * (a + b);
        let mut m = self.horizontal[self.horizontal_index(mid, Side::After)].fourth_derivative_bound();
        if !self.vertical.is_empty() {
            let v = &self.vertical[self.vertical_index(mid, Side::After)];
            m += v.fourth_derivative_bound(a - v.start_station, b - v.start_station);
        }
        if m == 0.0 {
            return Real::INFINITY;
        }
        let by_position = (384.0 * FIT_POSITION / m).powf(0.25);
        let by_tangent = (216.0 / 3f64.sqrt() * FIT_TANGENT / m).cbrt();
        by_position.min(by_tangent)
    }

    /// The layout as a centreline: the dense Hermite fit of the module doc
    /// (at most [`MAX_FIT_PILES`] points),
    /// station = the design chainage over [`Layout::range`]. `elevation` is the
    /// height of a layout without a vertical layout (default 0); it is not
    /// used when there is one.
    ///
    /// # Errors
    /// As [`Alignment::with_tangents`] (not expected for a validated layout).
    pub fn to_alignment(&self, elevation: Option<Real>) -> Result<Alignment> {
        let (start, end) = self
            .range()
            .ok_or_else(|| Error::Degenerate(format!("alignment `{}` has no stations with both layouts", self.name)))?;
        let z = elevation.unwrap_or(0.0);
        let mut bounds: Vec<Real> = self.stations.clone();
        bounds.extend(self.vertical.iter().flat_map(|v| [v.start_station, v.end_station()]));
        bounds.retain(|&s| s > start && s < end);
        bounds.push(start);
        bounds.push(end);
        bounds.sort_by(Real::total_cmp);
        bounds.dedup_by(|b, a| *b - *a < 1e-6);
        if let Some(last) = bounds.last_mut() {
            *last = end;
        }
        // Bound the fit before building it (an element of absurd length).
        let mut count = 1.0;
        for w in bounds.windows(2) {
            count += ((w[1] - w[0]) / self.piece_length(w[0], w[1])).ceil().max(1.0) + 1.0;
            if !(count <= MAX_FIT_PILES as Real) {
                return Err(Error::invalid(
                    format!("alignment `{}`", self.name),
                    format!("stations {start} to {end}"),
                    format!("its fit would need more than {MAX_FIT_PILES} points (an element of absurd length?)"),
                ));
            }
        }
        let mut piles = Vec::new();
        let mut tangents = Vec::new();
        let mut push = |s: Real, side: Side| {
            let (p, t) = self.point_on(s, side, z);
            piles.push(Pile { station: s, point: p });
            tangents.push(t);
        };
        for w in bounds.windows(2) {
            let (a, b) = (w[0], w[1]);
            // Tangent jump at `b` (a grade break or a direction kink): shorten
            // the piece before it; a position gap: bridge it in GAP_BRIDGE
            // (module doc).
            let (gap, jump) = if b < end {
                let (before, after) = (self.point_on(b, Side::Before, z), self.point_on(b, Side::After, z));
                ((before.0 - after.0).norm(), (before.1 - after.1).norm())
            } else {
                (0.0, 0.0)
            };
            let h = self.piece_length(a, b);
            let allowed = if gap > POSITION_TOLERANCE { GAP_BRIDGE } else { 27.0 * FIT_POSITION / (4.0 * jump) };
            let short = if allowed < h.min(b - a) { allowed.min(0.5 * (b - a)) } else { 0.0 };
            let body_end = b - short;
            let n = ((body_end - a) / h).ceil().max(1.0) as usize;
            for k in 0..n {
                push(a + (body_end - a) * k as Real / n as Real, Side::After);
            }
            if short > 0.0 {
                push(body_end, Side::After);
            }
        }
        push(end, Side::Before);
        Alignment::with_tangents(piles, tangents)
    }
}

/// The most vertices of a [`polyline`]: 10⁷ (some 300 MB of WKT text) is a
/// millimetre's tolerance on thousands of kilometres of curves.
pub const MAX_POLYLINE_VERTICES: usize = 10_000_000;

/// The default largest distance of [`polyline`] from the centreline, metres
/// (`alignment --wkt-tolerance`): a millimetre, below a survey's own error.
pub const DEFAULT_POLYLINE_TOLERANCE: Real = 0.001;

/// Vertices `(station, point)` of a polyline through `alignment` that stays
/// within `tolerance` metres of it (e.g. for a WKT export): at every pile (knot)
/// and, between two, `n ≥ √(h Δθ / 8 tol)` equal steps, since a chord of length
/// `h/n` over an arc turning `Δθ/n` is at most `(h/n)(Δθ/n)/8` from it (`Δθ`
/// the piece's turning, bounded through its midpoint tangent).
///
/// # Errors
/// A tolerance that is not positive and finite, or so fine that the polyline
/// would have more than [`MAX_POLYLINE_VERTICES`] vertices.
pub fn polyline(alignment: &Alignment, tolerance: Real) -> Result<Vec<(Real, Point3)>> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(Error::invalid("polyline tolerance", tolerance, "must be positive"));
    }
    let piles = alignment.piles();
    let angle = |a: Vector3, b: Vector3| a.angle(&b);
    let mut steps = Vec::with_capacity(piles.len());
    for w in piles.windows(2) {
        let (s0, s1) = (w[0].station, w[1].station);
        let h = s1 - s0;
        let (t0, tm, t1) = (alignment.derivative(s0)?, alignment.derivative(0.5 * (s0 + s1))?, alignment.derivative(s1)?);
        let turn = angle(t0, tm) + angle(tm, t1);
        steps.push((s0, h, (h * turn / (8.0 * tolerance)).sqrt().ceil().max(1.0)));
    }
    let total: Real = steps.iter().map(|s| s.2).sum::<Real>() + 1.0;
    if !(total <= MAX_POLYLINE_VERTICES as Real) {
        return Err(Error::invalid("polyline tolerance", tolerance, format!("gives {total:.3e} vertices, more than the limit of {MAX_POLYLINE_VERTICES}")));
    }
    let mut out = Vec::with_capacity(total as usize);
    for (s0, h, n) in steps {
        let n = n as usize;
        for k in 0..n {
            let s = s0 + h * k as Real / n as Real;
            out.push((s, alignment.position(s)?));
        }
    }
    let end = alignment.end();
    out.push((end, alignment.position(end)?));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn seg(kind: HorizontalKind, start: [Real; 2], direction: Real, length: Real, r0: Real, r1: Real) -> HorizontalSegment {
        HorizontalSegment { kind, start, direction, length, start_radius: r0, end_radius: r1, label: String::new() }
    }

    /// `∫₀ˢ e^{iθ(t)} dt` by composite 16-point Gauss–Legendre on 200 panels:
    /// an independent evaluation of the clothoid integral.
    fn quadrature(theta: impl Fn(Real) -> Real, s: Real) -> (Real, Real) {
        // Nodes from the Golub–Welsch-free Newton iteration on P_16.
        let n = 16;
        let mut nodes = Vec::new();
        for i in 1..=n {
            let mut x = (PI * (i as Real - 0.25) / (n as Real + 0.5)).cos();
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as Real * x * p1 - (k - 1) as Real * p0) / k as Real;
                    p0 = p1;
                    p1 = p2;
                }
                let dp = n as Real * (x * p1 - p0) / (x * x - 1.0);
                x -= p1 / dp;
                if (p1 / dp).abs() < 1e-16 {
                    let w = 2.0 / ((1.0 - x * x) * dp * dp);
                    nodes.push((x, w));
                    break;
                }
            }
        }
        let panels = 200;
        let (mut re, mut im) = (0.0, 0.0);
        for p in 0..panels {
            let (a, b) = (s * p as Real / panels as Real, s * (p + 1) as Real / panels as Real);
            for &(x, w) in &nodes {
                let t = 0.5 * (a + b) + 0.5 * (b - a) * x;
                re += 0.5 * (b - a) * w * theta(t).cos();
                im += 0.5 * (b - a) * w * theta(t).sin();
            }
        }
        (re, im)
    }

    #[test]
    fn clothoid_matches_quadrature_of_its_direction() {
        for &(r0, r1, len, th0) in
            &[(Real::INFINITY, 300.0, 120.0, 0.3), (-250.0, Real::INFINITY, 90.0, -1.0), (200.0, 800.0, 150.0, 2.0), (-150.0, 400.0, 300.0, 0.0)]
        {
            let s = seg(HorizontalKind::Clothoid, [0.0, 0.0], th0, len, r0, r1);
            let geo = seg(HorizontalKind::Clothoid, [2_500_000.0, 6_700_000.0], th0, len, r0, r1);
            let (k0, k1) = (1.0 / r0, 1.0 / r1);
            let theta = |t: Real| th0 + k0 * t + (k1 - k0) * t * t / (2.0 * len);
            for i in 0..=40 {
                let t = len * i as Real / 40.0;
                let p = s.eval(t);
                let (re, im) = quadrature(theta, t);
                // 1e-12 relative to the length, then at georeferenced
                // coordinates to within their f64 resolution (~1e-9 m).
                assert!((p.x - re).abs() < 1e-12 * len && (p.y - im).abs() < 1e-12 * len, "{r0} {r1} at {t}");
                let g = geo.eval(t);
                assert!((g.x - 2_500_000.0 - re).abs() < 3e-9 && (g.y - 6_700_000.0 - im).abs() < 3e-9, "{r0} {r1} at {t}");
                assert!((p.direction - theta(t)).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn arc_is_on_its_circle() {
        let s = seg(HorizontalKind::CircularArc, [10.0, 20.0], PI / 2.0, 400.0, -300.0, -300.0);
        for i in 0..=20 {
            let p = s.eval(20.0 * i as Real);
            // Right turn heading north: centre at (10 + 300, 20).
            assert!(((p.x - 310.0).hypot(p.y - 20.0) - 300.0).abs() < 1e-10);
        }
    }

    #[test]
    fn vertical_curves_match_closed_forms() {
        let v = VerticalSegment {
            kind: VerticalKind::CircularArc,
            start_station: 100.0,
            length: 80.0,
            start_height: 50.0,
            start_gradient: -0.03,
            radius: 2000.0,
            label: String::new(),
        };
        let a0 = (-0.03f64).atan();
        let (xc, zc) = (-2000.0 * a0.sin(), 50.0 + 2000.0 * a0.cos());
        for i in 0..=8 {
            let x = 10.0 * i as Real;
            let p = v.eval(x);
            assert!(((x - xc).hypot(p.height - zc) - 2000.0).abs() < 1e-9);
            assert!((p.gradient - (x - xc) / (zc - p.height)).abs() < 1e-12);
        }
        let par = VerticalSegment { kind: VerticalKind::ParabolicArc, radius: -1500.0, ..v };
        assert!((par.end_gradient() - (-0.03 - 80.0 / 1500.0)).abs() < 1e-15);
    }

    fn reference() -> Vec<HorizontalSegment> {
        let l1 = seg(HorizontalKind::Line, [1000.0, 2000.0], 0.2, 50.0, Real::INFINITY, Real::INFINITY);
        let e1 = l1.eval(50.0);
        let c1 = seg(HorizontalKind::Clothoid, [e1.x, e1.y], e1.direction, 60.0, Real::INFINITY, 250.0);
        let e2 = c1.eval(60.0);
        let a = seg(HorizontalKind::CircularArc, [e2.x, e2.y], e2.direction, 100.0, 250.0, 250.0);
        let e3 = a.eval(100.0);
        let c2 = seg(HorizontalKind::Clothoid, [e3.x, e3.y], e3.direction, 60.0, 250.0, Real::INFINITY);
        vec![l1, c1, a, c2]
    }

    #[test]
    fn hermite_fit_is_within_a_hundredth_of_a_millimetre() {
        let v = vec![
            VerticalSegment {
                kind: VerticalKind::ConstantGradient,
                start_station: 0.0,
                length: 100.0,
                start_height: 10.0,
                start_gradient: 0.02,
                radius: Real::INFINITY,
                label: String::new(),
            },
            VerticalSegment {
                kind: VerticalKind::ConstantGradient,
                start_station: 100.0,
                length: 170.0,
                start_height: 12.0,
                start_gradient: -0.01,
                radius: Real::INFINITY,
                label: String::new(),
            },
        ];
        let layout = Layout::new("ref", 0.0, reference(), v).unwrap();
        let al = layout.to_alignment(None).unwrap();
        let (mut worst, mut worst_t) = (0.0f64, 0.0f64);
        for i in 0..=27_000 {
            let s = i as Real * 0.01;
            let p = layout.plan(s).unwrap();
            let z = layout.profile(s).unwrap().unwrap();
            let q = al.position(s).unwrap();
            worst = worst.max((q - Point3::new(p.x, p.y, z.height)).norm());
            if (s - 100.0).abs() > 0.01 {
                let t = al.tangent(s).unwrap();
                let exact = Vector3::new(p.direction.cos(), p.direction.sin(), z.gradient).normalize();
                worst_t = worst_t.max(t.cross(&exact).norm());
            }
        }
        assert!(worst < 1e-5, "position {worst}");
        assert!(worst_t < 1e-6, "tangent {worst_t}");
    }

    #[test]
    fn validation_names_the_segment() {
        let mut h = reference();
        h[3].start_radius = 300.0;
        h[3].label = "SP2".into();
        let strict = |h: Vec<HorizontalSegment>| Layout::new("A", 0.0, h, vec![]).unwrap().require_continuous().unwrap_err().to_string();
        let e = strict(h);
        assert!(e.contains("horizontal segment 4 (SP2) radius") && e.contains("250"), "{e}");
        let mut h = reference();
        h[2].start[0] += 0.01;
        let e = strict(h);
        assert!(e.contains("segment 3 start") && e.contains("gap"), "{e}");
        let mut h = reference();
        h[1].length = 0.0;
        let e = Layout::new("A", 0.0, h, vec![]).unwrap_err().to_string();
        assert!(e.contains("segment 2 length"), "{e}");
        let mut h = reference();
        h[2].direction += 1e-3;
        let e = strict(h);
        assert!(e.contains("segment 3 start direction"), "{e}");
        assert!(Layout::new("A", 0.0, reference(), vec![]).unwrap().require_continuous().is_ok());
    }

    #[test]
    fn discontinuities_are_listed_and_beyond_the_sanity_limits_refused() {
        let mut h = reference();
        h[1].direction += 3.4e-4;
        h[2].start[1] += 0.53;
        h[3].start_radius = 260.0;
        let layout = Layout::new("A", 0.0, h.clone(), vec![]).unwrap();
        let d = layout.discontinuities();
        assert_eq!(d.len(), 3, "{d:?}");
        assert_eq!((d[0].segment, d[0].station), (2, 50.0));
        assert!((d[0].kink - 3.4e-4).abs() < 1e-12 && d[0].gap < 1e-9 && !d[0].curvature_break);
        assert_eq!((d[1].segment, d[1].station), (3, 110.0));
        // The kinked spiral ends 60·3.4e-4 m (to first order) off the arc's
        // start on top of the planted 0.53 m.
        assert!((d[1].gap - 0.53).abs() < 0.03 && d[1].kink.abs() > 3e-4, "{}", d[1]);
        // The arc moved with its start: the line after it is 0.53 m off too.
        assert!((d[2].gap - 0.53).abs() < 1e-9 && d[2].kink.abs() < 1e-12);
        assert!(d[2].curvature_break && (d[2].curvature_jump - (1.0 / 260.0 - 1.0 / 250.0)).abs() < 1e-12);
        assert!(d[2].to_string().contains("horizontal segment 4 at station 210: ") && d[2].to_string().contains("curvature jump"), "{}", d[2]);
        let mut far = h.clone();
        far[2].start[1] += 101.0;
        let e = Layout::new("A", 0.0, far, vec![]).unwrap_err().to_string();
        assert!(e.contains("segment 3 start") && e.contains("own length 100"), "{e}");
        let mut turned = h;
        turned[1].direction += 0.6;
        let e = Layout::new("A", 0.0, turned, vec![]).unwrap_err().to_string();
        assert!(e.contains("segment 2 start direction") && e.contains("> 0.5 rad"), "{e}");
    }

    #[test]
    fn fit_follows_each_segment_from_its_own_start_outside_the_bridges() {
        let mut h = reference();
        h[1].direction += 3.4e-4;
        h[2].start[0] -= 0.3;
        h[2].start[1] += 0.53;
        let layout = Layout::new("A", 0.0, h.clone(), vec![]).unwrap();
        let al = layout.to_alignment(Some(5.0)).unwrap();
        let mut worst = 0.0f64;
        for i in 0..=27_000 {
            let s = i as Real * 0.01;
            // The bridges before the gaps at stations 110 and 210.
            if [110.0, 210.0].iter().any(|&b| s > b - GAP_BRIDGE && s < b) {
                continue;
            }
            let k = [0.0, 50.0, 110.0, 210.0].iter().rposition(|&b| s >= b).unwrap();
            let p = h[k].eval(s - [0.0, 50.0, 110.0, 210.0][k]);
            worst = worst.max((al.position(s).unwrap() - Point3::new(p.x, p.y, 5.0)).norm());
        }
        assert!(worst < 1e-5, "{worst}");
    }
}
