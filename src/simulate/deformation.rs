//! Deformations of the lining: how the as-built intrados differs from the
//! design in a simulated scan, and the deviation each one must produce.
//!
//! # Model
//! A deformation moves the design intrados along its outward unit normal `n̂`
//! (in the section plane, [`Plane::Normal`](crate::alignment::Plane::Normal)):
//! the point at `(s, q)` of the design contour goes to `q + δ n̂` with
//!
//! `δ(s, q) = amplitude · w_s(s) · w_n(n̂)`,
//!
//! so `amplitude` is signed like a deviation (DESIGN.md): **negative moves the
//! lining inward** (crown settlement, wall convergence, an intrusion into the
//! clearance), positive outward (overbreak, a bulge away from the axis).
//! Several deformations add. Because the displacement is along the normal and
//! inside the section plane, the displaced point's deviation from the design
//! contour is exactly `δ` as long as `|δ|` is smaller than the contour's
//! radius of curvature and the distance to any other part of the contour (mm
//! to cm against a 4 m arch and metre-scale walls); the normal itself is the
//! design's, so the model is exact to first order in `δ / radius`. At a corner
//! of the contour (wall foot) the normal is the bisector, so the surface is
//! exact only away from corners. Amplitudes are limited to [`MAX_AMPLITUDE`].
//!
//! # Weights
//! - Along the tunnel, `w_s` is a tapered-cosine (Tukey) window: 0 outside
//!   `[from, to]`, rising as `½(1 − cos(π x / taper))` over the first `taper`
//!   metres (`x` the distance inside the nearer end), 1 on the plateau.
//! - Around the section, by the outward normal `n̂ = (n_u, n_v)` at the design
//!   point: [`DeformationKind::CrownSettlement`] has `w_n = max(n_v, 0)²` (1 at
//!   the crown, `cos²θ` on the arch with `θ` the angle from the crown, 0 at the
//!   springings, walls and floor); [`DeformationKind::WallConvergence`] has
//!   `w_n = n_u²` (1 on both walls, `sin²θ` on the arch, 0 at the crown and on
//!   the floor). On the arch the two weights sum to 1.
//!   [`DeformationKind::Bulge`] is local around the section: with `φ` the
//!   direction of `n̂` in the profile's angle convention
//!   ([`direction_angle_deg`]: degrees from straight up, positive left; 0 at
//!   the crown, +90° on the left wall, −90° on the right), which on the
//!   template's arch is the angle of the point around the profile centre
//!   `(0, h)`, `w_n = cos²(π/2 · Δ/w)`
//!   for `|Δ| < w`, 0 beyond, where `Δ = φ − centre` and `w` is the half-width.
//!   The road surface (`n̂ = (0, −1)`) never moves under `crown` and `wall`.

use crate::math::{Point2, Real, Vector2};
use crate::profile::{direction_angle_deg, Profile};
use crate::{Error, Result};
use std::f64::consts::PI;

/// The largest `|amplitude|` accepted, metres: the normal-displacement model is
/// meant for mm–cm deformations.
pub const MAX_AMPLITUDE: Real = 0.5;

/// The default half-width of a bulge, degrees.
pub const DEFAULT_BULGE_HALF_WIDTH_DEG: Real = 30.0;

/// What part of the lining moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeformationKind {
    /// The arch moves, most at the crown (`w_n = max(n_v, 0)²`). Written `crown`.
    CrownSettlement,
    /// The walls (and haunches) move (`w_n = n_u²`). Written `wall`.
    WallConvergence,
    /// A local bulge around the section (module doc). Written
    /// `bulge@CENTRE[/HALF_WIDTH]`, degrees, e.g. `bulge@60/20`.
    Bulge {
        /// Direction of the bulge's centre from straight up, degrees, positive
        /// towards `+u` (left).
        centre_deg: Real,
        /// Half-width of the bulge around the section, degrees (`0 < w ≤ 180`).
        half_width_deg: Real,
    },
}

impl DeformationKind {
    /// The angular weight `w_n ∈ [0, 1]` for the outward unit normal `n` (module doc).
    pub fn section_weight(&self, n: &Vector2) -> Real {
        match *self {
            DeformationKind::CrownSettlement => n.y.max(0.0).powi(2),
            DeformationKind::WallConvergence => n.x * n.x,
            DeformationKind::Bulge { centre_deg, half_width_deg } => {
                let phi = direction_angle_deg(n);
                let delta = (phi - centre_deg + 180.0).rem_euclid(360.0) - 180.0;
                if delta.abs() < half_width_deg {
                    (0.5 * PI * delta / half_width_deg).cos().powi(2)
                } else {
                    0.0
                }
            }
        }
    }

    /// The name used on the command line: `crown`, `wall` or `bulge@C/W`.
    pub fn name(&self) -> String {
        match self {
            DeformationKind::CrownSettlement => "crown".into(),
            DeformationKind::WallConvergence => "wall".into(),
            DeformationKind::Bulge { centre_deg, half_width_deg } => format!("bulge@{centre_deg}/{half_width_deg}"),
        }
    }
}

/// One deformation of the lining over a station range (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deformation {
    /// Which part moves.
    pub kind: DeformationKind,
    /// First station of the range, metres.
    pub from: Real,
    /// Last station of the range, metres (`> from`).
    pub to: Real,
    /// Peak displacement along the outward normal, metres: the deviation it
    /// produces at full weight (negative inward, e.g. −0.015 for a 15 mm
    /// crown settlement).
    pub amplitude: Real,
    /// Length of each cosine taper at the ends of the range, metres
    /// (`0 ≤ taper ≤ (to − from)/2`; 0 is a box, `(to − from)/2` a Hann window).
    pub taper: Real,
}

impl Deformation {
    /// A deformation with the default taper, a quarter of the range at each end
    /// (so the middle half is at full amplitude).
    pub fn new(kind: DeformationKind, from: Real, to: Real, amplitude: Real) -> Self {
        Deformation { kind, from, to, amplitude, taper: (to - from) / 4.0 }
    }

    /// Checks the values; `name` labels errors (e.g. `deformation 2`).
    ///
    /// # Errors
    /// A non-finite value, `from ≥ to`, `|amplitude| >` [`MAX_AMPLITUDE`], a
    /// taper outside `[0, (to − from)/2]`, or a bulge half-width outside `(0, 180]`.
    pub fn validate(&self, name: &str) -> Result<()> {
        for (field, v) in [("from", self.from), ("to", self.to), ("amplitude", self.amplitude), ("taper", self.taper)] {
            if !v.is_finite() {
                return Err(Error::invalid(format!("{name} {field}"), v, "must be a finite number of metres"));
            }
        }
        if self.from >= self.to {
            return Err(Error::invalid(
                format!("{name} range"),
                format!("{} .. {}", self.from, self.to),
                "FROM must be less than TO",
            ));
        }
        if self.amplitude.abs() > MAX_AMPLITUDE {
            return Err(Error::invalid(
                format!("{name} amplitude"),
                self.amplitude,
                format!("must be within ±{MAX_AMPLITUDE} m (amplitudes are metres: 5 mm is 0.005)"),
            ));
        }
        let half = (self.to - self.from) / 2.0;
        if self.taper < 0.0 || self.taper > half {
            return Err(Error::invalid(format!("{name} taper"), self.taper, format!("must be within 0 ..= {half} (half the range)")));
        }
        if let DeformationKind::Bulge { centre_deg, half_width_deg } = self.kind {
            if !centre_deg.is_finite() {
                return Err(Error::invalid(format!("{name} bulge centre"), centre_deg, "must be a finite angle in degrees"));
            }
            if !(half_width_deg > 0.0 && half_width_deg <= 180.0) {
                return Err(Error::invalid(format!("{name} bulge half-width"), half_width_deg, "must be within (0, 180] degrees"));
            }
        }
        Ok(())
    }

    /// The window `w_s(s) ∈ [0, 1]` along the tunnel (module doc).
    pub fn station_weight(&self, s: Real) -> Real {
        if !(s >= self.from && s <= self.to) {
            return 0.0;
        }
        let x = (s - self.from).min(self.to - s);
        if x >= self.taper {
            1.0
        } else {
            0.5 * (1.0 - (PI * x / self.taper).cos())
        }
    }

    /// This deformation's deviation `δ` at station `s` for a design point with
    /// outward unit normal `n`, metres (negative inward).
    pub fn deviation(&self, s: Real, n: &Vector2) -> Real {
        self.amplitude * self.station_weight(s) * self.kind.section_weight(n)
    }

    /// This deformation's deviation at station `s` for the point `p = (u, v)`
    /// of the section, taking the normal at `p`'s closest point on the design
    /// intrados of `profile` (the profile at `s`).
    pub fn deviation_at(&self, profile: &Profile, s: Real, p: &Point2) -> Real {
        let n = profile.intrados().foot(p).normal;
        self.deviation(s, &n)
    }

    /// The command-line form `KIND:FROM:TO:AMPLITUDE:TAPER` (parses back to `self`).
    pub fn spec(&self) -> String {
        format!("{}:{}:{}:{}:{}", self.kind.name(), self.from, self.to, self.amplitude, self.taper)
    }
}

/// The total deviation of several deformations at `(s, p)` (they add).
pub fn expected_deviation(deformations: &[Deformation], profile: &Profile, s: Real, p: &Point2) -> Real {
    if deformations.is_empty() {
        return 0.0;
    }
    let n = profile.intrados().foot(p).normal;
    deformations.iter().map(|d| d.deviation(s, &n)).sum()
}

/// The syntax of a deformation on the command line (for `--help`).
pub const SYNTAX: &str = "KIND:FROM:TO:AMPLITUDE[:TAPER]";

impl std::str::FromStr for Deformation {
    type Err = Error;

    /// Parses `KIND:FROM:TO:AMPLITUDE[:TAPER]` (metres; the amplitude signed
    /// like a deviation, negative inward), e.g. `crown:240:280:-0.015` (a
    /// 15 mm crown settlement between stations 240 and 280 with 10 m tapers),
    /// `wall:100:140:-0.005:5` or `bulge@60/20:300:310:0.02`. `KIND` is
    /// `crown`, `wall` or `bulge@CENTRE[/HALF_WIDTH]` (degrees from the crown,
    /// positive to the left; half-width default 30°).
    fn from_str(text: &str) -> Result<Self> {
        let bad = |reason: String| Error::invalid("deformation", text, reason);
        let parts: Vec<&str> = text.split(':').map(str::trim).collect();
        if !(4..=5).contains(&parts.len()) {
            return Err(bad(format!("expected {SYNTAX}, e.g. crown:240:280:-0.015")));
        }
        let number = |field: &str, what: &str| -> Result<Real> {
            field
                .parse::<Real>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("{what} `{field}` is not a finite number")))
        };
        let kind_text = parts[0].to_ascii_lowercase();
        let kind = match kind_text.as_str() {
            "crown" => DeformationKind::CrownSettlement,
            "wall" => DeformationKind::WallConvergence,
            k if k.starts_with("bulge@") => {
                let angles = &k["bulge@".len()..];
                let (c, w) = angles.split_once('/').unwrap_or((angles, ""));
                let centre_deg = number(c, "bulge CENTRE")?;
                let half_width_deg = if w.is_empty() { DEFAULT_BULGE_HALF_WIDTH_DEG } else { number(w, "bulge HALF_WIDTH")? };
                DeformationKind::Bulge { centre_deg, half_width_deg }
            }
            "bulge" => return Err(bad("a bulge needs its direction: bulge@CENTRE[/HALF_WIDTH], degrees from the crown".into())),
            other => return Err(bad(format!("unknown kind `{other}` (known: crown, wall, bulge@CENTRE[/HALF_WIDTH])"))),
        };
        let names = ["KIND", "FROM", "TO", "AMPLITUDE", "TAPER"];
        let mut v = [0.0; 4];
        for (k, field) in parts[1..].iter().enumerate() {
            v[k] = number(field, names[k + 1])?;
        }
        let mut d = Deformation::new(kind, v[0], v[1], v[2]);
        if parts.len() == 5 {
            d.taper = v[3];
        }
        d.validate("deformation")?;
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ArchParams;

    #[test]
    fn window_is_a_tapered_cosine() {
        let d = Deformation { kind: DeformationKind::CrownSettlement, from: 100.0, to: 140.0, amplitude: 0.01, taper: 10.0 };
        assert_eq!(d.station_weight(99.9), 0.0);
        assert_eq!(d.station_weight(140.1), 0.0);
        assert_eq!(d.station_weight(100.0), 0.0);
        assert!((d.station_weight(105.0) - 0.5).abs() < 1e-15);
        assert_eq!(d.station_weight(110.0), 1.0);
        assert_eq!(d.station_weight(120.0), 1.0);
        assert!((d.station_weight(135.0) - 0.5).abs() < 1e-15);
        let boxed = Deformation { taper: 0.0, ..d };
        assert_eq!(boxed.station_weight(100.0), 1.0);
        assert_eq!(d.station_weight(Real::NAN), 0.0);
    }

    #[test]
    fn crown_and_wall_weights_on_the_paper_profile() {
        let p = Profile::Arch(ArchParams::PAPER);
        let crown = Deformation::new(DeformationKind::CrownSettlement, 0.0, 100.0, -0.01);
        let wall = Deformation::new(DeformationKind::WallConvergence, 0.0, 100.0, -0.01);
        let at = |d: &Deformation, u, v| d.deviation_at(&p, 50.0, &Point2::new(u, v));
        assert!((at(&crown, 0.0, 5.56) + 0.01).abs() < 1e-15);
        assert!(at(&crown, 4.0, 1.0).abs() < 1e-15);
        assert!(at(&crown, 1.0, 0.0).abs() < 1e-15);
        assert!((at(&wall, 4.0, 1.0) + 0.01).abs() < 1e-15);
        assert!((at(&wall, -4.0, 0.5) + 0.01).abs() < 1e-15);
        assert!(at(&wall, 0.0, 5.56).abs() < 1e-15);
        assert!(at(&wall, 1.0, 0.0).abs() < 1e-15);
        // On the arch at 60° from the crown: cos² = 1/4, sin² = 3/4, summing to 1.
        let th: Real = PI / 3.0;
        let q = Point2::new(4.0 * th.sin(), 1.56 + 4.0 * th.cos());
        assert!((at(&crown, q.x, q.y) + 0.0025).abs() < 1e-12);
        assert!((at(&wall, q.x, q.y) + 0.0075).abs() < 1e-12);
        let both = expected_deviation(&[crown, wall], &p, 50.0, &q);
        assert!((both + 0.01).abs() < 1e-12);
    }

    #[test]
    fn bulge_weight_peaks_at_its_centre_and_vanishes_beyond_its_half_width() {
        let k = DeformationKind::Bulge { centre_deg: 90.0, half_width_deg: 30.0 };
        assert!((k.section_weight(&Vector2::new(1.0, 0.0)) - 1.0).abs() < 1e-15);
        let at = |deg: Real| k.section_weight(&Vector2::new(deg.to_radians().sin(), deg.to_radians().cos()));
        assert!((at(75.0) - 0.5).abs() < 1e-12);
        assert!((at(105.0) - 0.5).abs() < 1e-12);
        assert_eq!(at(121.0), 0.0);
        assert_eq!(at(0.0), 0.0);
        assert_eq!(at(-90.0), 0.0);
        let wrap = DeformationKind::Bulge { centre_deg: 180.0, half_width_deg: 30.0 };
        assert!((wrap.section_weight(&Vector2::new(0.0, -1.0)) - 1.0).abs() < 1e-15);
        assert!(wrap.section_weight(&Vector2::new(-0.1, -1.0).normalize()) > 0.9);
    }

    #[test]
    fn parse_accepts_the_documented_forms() {
        let d: Deformation = "crown:200:260:-0.01".parse().unwrap();
        assert_eq!(d, Deformation { kind: DeformationKind::CrownSettlement, from: 200.0, to: 260.0, amplitude: -0.01, taper: 15.0 });
        assert_eq!(d.spec().parse::<Deformation>().unwrap(), d);
        let b: Deformation = "bulge@60/20:300:310:0.02".parse().unwrap();
        assert_eq!(b.kind, DeformationKind::Bulge { centre_deg: 60.0, half_width_deg: 20.0 });
        assert_eq!(b.spec().parse::<Deformation>().unwrap(), b);
        let b30: Deformation = "bulge@-45:300:310:0.02".parse().unwrap();
        assert_eq!(b30.kind, DeformationKind::Bulge { centre_deg: -45.0, half_width_deg: 30.0 });
        let w: Deformation = "WALL:100:140:-0.005:5".parse().unwrap();
        assert_eq!(w.kind, DeformationKind::WallConvergence);
        assert_eq!((w.amplitude, w.taper), (-0.005, 5.0));
    }

    #[test]
    fn parse_errors_name_the_problem() {
        let e = |s: &str| s.parse::<Deformation>().unwrap_err().to_string();
        assert!(e("bend:1:2:0.01").contains("unknown kind `bend`"));
        assert!(e("bulge:1:2:0.01").contains("bulge@CENTRE"));
        assert!(e("bulge@x:1:2:0.01").contains("CENTRE `x`"));
        assert!(e("bulge@10/0:1:2:0.01").contains("half-width"));
        assert!(e("crown:1:2").contains("KIND:FROM:TO:AMPLITUDE"));
        assert!(e("crown:260:200:0.01").contains("FROM must be less than TO"));
        assert!(e("crown:200:200:0.01").contains("FROM must be less than TO"));
        assert!(e("crown:a:2:0.01").contains("FROM `a`"));
        assert!(e("crown:0:10:NaN").contains("AMPLITUDE `NaN`"));
        assert!(e("crown:0:10:10").contains("amplitude"));
        assert!(e("crown:0:10:0.01:6").contains("taper"));
    }
}
