//! The project file `tunnel.toml`: every input of a monitoring run and its
//! settings in one place, for `tunnelscan run`.
//!
//! ```toml
//! piles = "piles.csv"          # centreline, `station,x,y,z`; or
//!                              # alignment = "design.xml" (LandXML / IFC 4.3)
//! alignment_name = "Main"      # which alignment of a design file (optional)
//! strict_alignment = false     # refuse a design file whose elements do not
//!                              # meet exactly (default: warn, read past)
//! profile = "profile.toml"     # design profile (optional: the paper's arch)
//! unit_length = 5.0            # BIM unit length S, metres (default 5)
//! scan = "scan.laz"            # the scan, LAS/LAZ, in the scanner's frame
//! pairs = "pairs.csv"          # control pairs, scan → BIM
//! terrain = "terrain.obj"      # mountain TIN (optional)
//! truth = "truth.json"         # ground truth of a simulated scan (optional)
//!
//! [sections]
//! every = 20.0                 # a section every 20 m of station …
//! from = 10.0                  # … from here (default: the first pile) …
//! to = 510.0                   # … to here (default: the last pile)
//! at = [255.0]                 # and at these stations
//! thickness = 0.1              # slab thickness, metres (default 0.1)
//! plane = "normal"             # "normal" (the paper's) or "vertical"
//!
//! [registration]
//! robust = true                # consensus rejection of gross pairs (default true)
//! icp = false                  # point-to-plane ICP refinement (default false)
//!
//! [thresholds]
//! deviation_tolerance = 0.01   # |deviation| above this is flagged, metres
//!
//! # Monitoring (optional): `scan` is the first epoch, the reference.
//! label = "2025-03"            # the first epoch's label (default "epoch 1")
//!
//! [[epochs]]                   # a later scan of the same tunnel; repeat
//! label = "2026-03"            # its label (default "epoch N")
//! scan = "scan_2026.las"       # LAS/LAZ
//! pairs = "pairs_2026.csv"     # its control pairs (omit: already in the BIM frame)
//!
//! [monitoring]
//! thickness = 1.0              # slab of the epoch comparison and gauge, metres (default 1)
//! sector_deg = 10.0            # angular sector width, degrees (default 10)
//! min_points = 20              # fewest points per sector and epoch (default 20)
//!
//! [gauge]                      # clearance gauge: a polygon file …
//! file = "gauge.csv"           # `u,v`, metres; or the rectangle:
//! # width = 6.4, height = 4.9, chamfer = 1.2, base = 0.0
//!
//! [unroll]                     # the unrolled map (optional)
//! cell_station = 1.0           # cell along the tunnel, metres (default 1)
//! cell_arc = 0.25              # cell around the intrados, metres (default 0.25)
//! scale_mm = 20.0              # colour limit (default: the largest |value|)
//! pixels = 4                   # PNG pixels per cell side (default 4)
//!
//! [rings]                      # shield tunnel (optional; the profile must be a circle)
//! width = 1.2                  # regular layout: ring width, metres (with first_station)
//! first_station = 0.0          # start-face station of the first ring
//! first_ring = 1               # its number (default 1)
//! # log = "build_log.csv"      # or the ring build log `ring,station[,key_deg]`
//! joints_deg = [0.0, 67.5, 135.0, -135.0, -67.5]   # segment joints, crown-based
//! offset_tolerance = 0.05      # |offset_u|, |offset_v| beyond: ring out of tolerance (m)
//! ovality_tolerance = 0.005    # ovality beyond: ring out of tolerance (dimensionless)
//! step_tolerance = 0.005       # |max_step| beyond: joint out of tolerance (m)
//! # and, as `tunnelscan rings`' flags (same defaults): band, bed_margin,
//! # face_margin, joint_margin, joint_window, joint_gap, sector_deg,
//! # joint_min_points, inlier_distance, ellipse_min_points,
//! # ellipse_min_coverage_deg, seed
//!
//! [axis]                       # the centreline from the scan itself (optional)
//! from_scan = true             # derive the axis from the scan: an old tunnel
//!                              # or a mine without design data
//! built_profile = true         # and the as-built profile, measured against
//!                              # (default: true without `profile`)
//! every = 1.0                  # slice spacing, metres (default 1)
//! # without a design alignment: start_station = 0.0, reverse = false; and,
//! # as `tunnelscan axis`' flags (same defaults): slice_thickness, reach,
//! # band, bed_margin, bin_deg, min_coverage, min_contour_coverage, max_rms,
//! # tolerance, contour_tolerance, max_iterations, track_step, max_points,
//! # profile_window, profile_station, profile_thickness
//! ```
//!
//! With `[axis] from_scan = true` the centreline is the axis derived from
//! the scan ([`crate::axis`]), and `piles` and `pairs` become optional:
//! `piles` is then the design alignment the axis is derived against (its
//! seed, its stations, and the built axis against it in the report), and
//! without `pairs` the scan is registered by the identity — it is already in
//! the frame of the design or, with no design, of the axis derived from it.
//! With `pairs` the scan is registered by them before its axis is derived.
//! Without `[axis] from_scan` a project without `piles` or `pairs` is refused.
//!
//! Paths are relative to the directory holding the TOML file. Unknown keys are
//! rejected, and every error names the file and the key.

use crate::alignment::Plane;
use crate::axis::workflow::FromScan;
use crate::axis::AxisOptions;
use crate::math::Real;
use crate::rings::RingSettings;
use crate::section::StationList;
use crate::{Error, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectFile {
    #[serde(alias = "alignment")]
    piles: Option<PathBuf>,
    alignment_name: Option<String>,
    #[serde(default)]
    strict_alignment: bool,
    profile: Option<PathBuf>,
    unit_length: Option<Real>,
    scan: PathBuf,
    pairs: Option<PathBuf>,
    terrain: Option<PathBuf>,
    truth: Option<PathBuf>,
    #[serde(default)]
    sections: SectionsFile,
    #[serde(default)]
    registration: RegistrationFile,
    #[serde(default)]
    thresholds: ThresholdsFile,
    label: Option<String>,
    #[serde(default)]
    epochs: Vec<EpochFile>,
    #[serde(default)]
    monitoring: MonitoringFile,
    gauge: Option<GaugeFile>,
    unroll: Option<UnrollFile>,
    rings: Option<RingsFile>,
    axis: Option<AxisFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    #[serde(default)]
    from_scan: bool,
    built_profile: Option<bool>,
    every: Option<Real>,
    slice_thickness: Option<Real>,
    start_station: Option<Real>,
    reverse: Option<bool>,
    reach: Option<Real>,
    band: Option<Real>,
    bed_margin: Option<Real>,
    bin_deg: Option<Real>,
    min_coverage: Option<Real>,
    min_contour_coverage: Option<Real>,
    max_rms: Option<Real>,
    tolerance: Option<Real>,
    contour_tolerance: Option<Real>,
    max_iterations: Option<usize>,
    track_step: Option<Real>,
    max_points: Option<usize>,
    profile_window: Option<Real>,
    profile_station: Option<Real>,
    profile_thickness: Option<Real>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RingsFile {
    width: Option<Real>,
    first_station: Option<Real>,
    first_ring: Option<i64>,
    log: Option<PathBuf>,
    #[serde(default)]
    joints_deg: Vec<Real>,
    offset_tolerance: Option<Real>,
    ovality_tolerance: Option<Real>,
    step_tolerance: Option<Real>,
    band: Option<Real>,
    bed_margin: Option<Real>,
    face_margin: Option<Real>,
    joint_margin: Option<Real>,
    joint_window: Option<Real>,
    joint_gap: Option<Real>,
    sector_deg: Option<Real>,
    joint_min_points: Option<usize>,
    inlier_distance: Option<Real>,
    ellipse_min_points: Option<usize>,
    ellipse_min_coverage_deg: Option<Real>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EpochFile {
    label: Option<String>,
    scan: PathBuf,
    pairs: Option<PathBuf>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MonitoringFile {
    thickness: Option<Real>,
    sector_deg: Option<Real>,
    min_points: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GaugeFile {
    file: Option<PathBuf>,
    width: Option<Real>,
    height: Option<Real>,
    chamfer: Option<Real>,
    base: Option<Real>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct UnrollFile {
    cell_station: Option<Real>,
    cell_arc: Option<Real>,
    scale_mm: Option<Real>,
    pixels: Option<usize>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SectionsFile {
    every: Option<Real>,
    from: Option<Real>,
    to: Option<Real>,
    #[serde(default)]
    at: Vec<Real>,
    thickness: Option<Real>,
    plane: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RegistrationFile {
    robust: Option<bool>,
    icp: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThresholdsFile {
    deviation_tolerance: Option<Real>,
}

/// Which sections to cut.
#[derive(Debug, Clone, PartialEq)]
pub struct Sections {
    /// The stations (`every`, `from`, `to`, `at`), resolved against the
    /// alignment by [`StationList::resolve`] (one rule for every front end).
    pub stations: StationList,
    /// Slab thickness, metres.
    pub thickness: Real,
    /// Cutting plane.
    pub plane: Plane,
}

/// Registration settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegistrationSettings {
    /// Reject gross pairs by consensus.
    pub robust: bool,
    /// Refine by point-to-plane ICP against the BIM intrados.
    pub icp: bool,
}

/// A later epoch of the same tunnel.
#[derive(Debug, Clone, PartialEq)]
pub struct Epoch {
    /// Its label.
    pub label: String,
    /// Its scan (LAS/LAZ).
    pub scan: PathBuf,
    /// Its control pairs; `None`: the scan is already in the BIM frame.
    pub pairs: Option<PathBuf>,
}

/// Epoch comparison settings (`[monitoring]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monitoring {
    /// Slab thickness of the comparison and gauge sections, metres.
    pub thickness: Real,
    /// Sector width, degrees.
    pub sector_deg: Real,
    /// Fewest points per sector and epoch.
    pub min_points: usize,
}

/// The clearance gauge (`[gauge]`).
#[derive(Debug, Clone, PartialEq)]
pub enum GaugeSpec {
    /// A polygon CSV `u,v`.
    File(PathBuf),
    /// The parametric rectangle ([`crate::monitor::Gauge::rectangle`]).
    Rectangle {
        /// Width, metres.
        width: Real,
        /// Height above the base, metres.
        height: Real,
        /// Leg of the top corners' 45° chamfers, metres.
        chamfer: Real,
        /// Height of the base, metres.
        base: Real,
    },
}

/// The unrolled map (`[unroll]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unroll {
    /// Cell size along the tunnel, metres.
    pub cell_station: Real,
    /// Cell size around the intrados, metres.
    pub cell_arc: Real,
    /// Colour limit, millimetres (`None`: the largest |value|).
    pub scale_mm: Option<Real>,
    /// PNG pixels per cell side.
    pub pixels: usize,
}

/// Where a shield tunnel's rings come from (`[rings]`).
#[derive(Debug, Clone, PartialEq)]
pub enum RingsLayout {
    /// A regular layout (`width`, `first_station`, `first_ring`).
    Regular {
        /// Ring width, metres.
        width: Real,
        /// Station of the first ring's start face, metres.
        first_station: Real,
        /// Number of the first ring.
        first_ring: i64,
    },
    /// The ring build log `ring,station[,key_deg]` (`log`).
    Log(PathBuf),
}

/// The shield tunnel's rings (`[rings]`): the layout, the segment joints and
/// the measurement's settings, each checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Rings {
    /// The ring layout.
    pub layout: RingsLayout,
    /// Segment joints, crown-based degrees (before each ring's key).
    pub joints_deg: Vec<Real>,
    /// Selection, fit, joint options and tolerances (defaults where the
    /// file is silent).
    pub settings: RingSettings,
}

/// A loaded project: absolute paths and validated settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Project {
    /// The TOML file itself.
    pub path: PathBuf,
    /// Centreline file (`piles` or `alignment`): piles CSV, LandXML or IFC
    /// 4.3. `None` only with `[axis] from_scan`: the centreline is then the
    /// scan's own axis, with no design to measure it against.
    pub piles: Option<PathBuf>,
    /// The alignment to use in a design file holding several (`alignment_name`).
    pub alignment_name: Option<String>,
    /// Refuse a design file's discontinuities (`strict_alignment`, default
    /// false: `crate::alignment::design`, "Discontinuities").
    pub strict_alignment: bool,
    /// Profile TOML (`None`: the paper's straight-wall arch).
    pub profile: Option<PathBuf>,
    /// BIM unit length, metres.
    pub unit_length: Real,
    /// The scan (LAS/LAZ).
    pub scan: PathBuf,
    /// Control pairs CSV. `None` only with `[axis] from_scan`: the scan is
    /// then already in the frame of the design (with `piles`) or of the axis
    /// derived from it (without), and registered by the identity.
    pub pairs: Option<PathBuf>,
    /// Terrain TIN (OBJ/PLY).
    pub terrain: Option<PathBuf>,
    /// Ground truth JSON of a simulated scan.
    pub truth: Option<PathBuf>,
    /// Sections to cut.
    pub sections: Sections,
    /// Registration settings.
    pub registration: RegistrationSettings,
    /// Deviation tolerance, metres.
    pub deviation_tolerance: Real,
    /// The first epoch's (the scan's) label.
    pub label: String,
    /// Later epochs, in order.
    pub epochs: Vec<Epoch>,
    /// Epoch comparison settings.
    pub monitoring: Monitoring,
    /// The clearance gauge, checked against the latest epoch.
    pub gauge: Option<GaugeSpec>,
    /// The unrolled map.
    pub unroll: Option<Unroll>,
    /// The shield tunnel's rings (the profile must be a circle).
    pub rings: Option<Rings>,
    /// The centreline (and the as-built profile) derived from the scan
    /// (`[axis] from_scan = true`), with the axis's parameters.
    pub axis: Option<FromScan>,
}

/// Default deviation tolerance, metres.
pub const DEFAULT_TOLERANCE: Real = 0.01;

impl Project {
    /// Reads and validates a project file (module doc). Input files must
    /// exist.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read; [`Error::Parse`] naming the
    /// file (and line) for TOML syntax, an unknown or missing key, a value out
    /// of range (named `sections.every` etc.), or an input file that does not
    /// exist or is a directory (named by its key, [`crate::io::check_input`]).
    ///
    /// # Examples
    /// ```
    /// let dir = tempfile::tempdir().unwrap();
    /// for f in ["piles.csv", "scan.las", "pairs.csv"] {
    ///     std::fs::write(dir.path().join(f), "").unwrap();
    /// }
    /// let toml = dir.path().join("tunnel.toml");
    /// std::fs::write(&toml, "piles = \"piles.csv\"\nscan = \"scan.las\"\npairs = \"pairs.csv\"\n").unwrap();
    /// let p = tunnelscan::project::Project::load(&toml).unwrap();
    /// assert_eq!(p.unit_length, 5.0);
    /// assert_eq!(p.piles, Some(dir.path().join("piles.csv")));
    /// ```
    pub fn load(path: &Path) -> Result<Project> {
        let text = crate::io::read_text(path)?;
        let file: ProjectFile = toml::from_str(&text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() as u64 + 1);
            Error::parse(path, line, e.message().to_string())
        })?;
        // Without the axis from the scan, the centreline and the pairs are
        // required (the message serde gives a missing key).
        if !file.axis.as_ref().is_some_and(|a| a.from_scan) {
            for (key, there) in [("piles", file.piles.is_some()), ("pairs", file.pairs.is_some())] {
                if !there {
                    return Err(Error::parse(path, Some(1), format!("missing field `{key}`")));
                }
            }
        }
        let bad = |key: &str, msg: String| Error::parse(path, None, format!("`{key}`: {msg}"));
        let dir = path.parent().unwrap_or(Path::new(""));
        let input = |key: &str, rel: &Path| -> Result<PathBuf> {
            let p = dir.join(rel);
            crate::io::check_input(&p).map_err(|e| bad(key, e.to_string()))?;
            Ok(p)
        };
        let positive = |key: &str, v: Real| -> Result<Real> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(key, format!("{v} must be a finite number > 0")))
            }
        };
        let s = &file.sections;
        for (key, v) in [("sections.from", s.from), ("sections.to", s.to)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(bad(key, format!("{v} must be a finite station")));
            }
        }
        if let (Some(a), Some(b)) = (s.from, s.to) {
            if a > b {
                return Err(bad("sections.from", format!("{a} is after sections.to = {b}")));
            }
        }
        if let Some(v) = s.at.iter().find(|v| !v.is_finite()) {
            return Err(bad("sections.at", format!("{v} must be a finite station")));
        }
        let plane = match s.plane.as_deref() {
            None => Plane::Normal,
            Some(p) => p.parse::<Plane>().map_err(|e| bad("sections.plane", e.to_string()))?,
        };
        let stations = StationList {
            every: s.every.map(|v| positive("sections.every", v)).transpose()?,
            from: s.from,
            to: s.to,
            at: s.at.clone(),
        };
        let sections = Sections {
            stations,
            thickness: positive("sections.thickness", s.thickness.unwrap_or(crate::section::SliceOptions::default().thickness))?,
            plane,
        };
        let epochs = file
            .epochs
            .iter()
            .enumerate()
            .map(|(i, e)| {
                Ok(Epoch {
                    label: e.label.clone().unwrap_or_else(|| format!("epoch {}", i + 2)),
                    scan: input(&format!("epochs[{i}].scan"), &e.scan)?,
                    pairs: e.pairs.as_deref().map(|p| input(&format!("epochs[{i}].pairs"), p)).transpose()?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let label = file.label.clone().unwrap_or_else(|| "epoch 1".into());
        let mut labels: Vec<&str> = std::iter::once(label.as_str()).chain(epochs.iter().map(|e| e.label.as_str())).collect();
        labels.sort_unstable();
        if let Some(w) = labels.windows(2).find(|w| w[0] == w[1]) {
            return Err(bad("epochs.label", format!("`{}` labels two epochs; give each its own", w[0])));
        }
        let m = &file.monitoring;
        let sector_deg = positive("monitoring.sector_deg", m.sector_deg.unwrap_or(crate::monitor::CompareOptions::default().sector_deg))?;
        if sector_deg > 360.0 {
            return Err(bad("monitoring.sector_deg", format!("{sector_deg} must be at most 360 degrees")));
        }
        let monitoring = Monitoring {
            thickness: positive("monitoring.thickness", m.thickness.unwrap_or(crate::monitor::MONITORING_THICKNESS))?,
            sector_deg,
            min_points: m.min_points.unwrap_or(crate::monitor::CompareOptions::default().min_points).max(1),
        };
        let gauge = match &file.gauge {
            None => None,
            Some(GaugeFile { file: Some(f), width: None, height: None, chamfer: None, base: None }) => Some(GaugeSpec::File(input("gauge.file", f)?)),
            Some(GaugeFile { file: None, width: Some(w), height: Some(h), chamfer, base }) => Some(GaugeSpec::Rectangle {
                width: positive("gauge.width", *w)?,
                height: positive("gauge.height", *h)?,
                chamfer: chamfer.unwrap_or(0.0),
                base: base.unwrap_or(0.0),
            }),
            Some(_) => return Err(bad("gauge", "give either `file` or `width` and `height` (with optional `chamfer`, `base`)".into())),
        };
        let unroll = match &file.unroll {
            None => None,
            Some(u) => Some(Unroll {
                cell_station: positive("unroll.cell_station", u.cell_station.unwrap_or(crate::monitor::DEFAULT_CELL.0))?,
                cell_arc: positive("unroll.cell_arc", u.cell_arc.unwrap_or(crate::monitor::DEFAULT_CELL.1))?,
                scale_mm: u.scale_mm.map(|v| positive("unroll.scale_mm", v)).transpose()?,
                pixels: match u.pixels.unwrap_or(crate::monitor::DEFAULT_PIXELS) {
                    0 => return Err(bad("unroll.pixels", "0 must be at least 1".into())),
                    n => n,
                },
            }),
        };
        let rings = file.rings.as_ref().map(|r| rings_of(r, &bad, &input)).transpose()?;
        let context = AxisContext { alignment: file.piles.is_some(), profile: file.profile.is_some(), rings: rings.is_some(), icp: file.registration.icp.unwrap_or(false) };
        let axis = file.axis.as_ref().map(|a| axis_of(a, context, &bad)).transpose()?.flatten();
        Ok(Project {
            path: path.to_path_buf(),
            piles: file.piles.as_deref().map(|p| input("piles", p)).transpose()?,
            alignment_name: file.alignment_name.clone(),
            strict_alignment: file.strict_alignment,
            profile: file.profile.as_deref().map(|p| input("profile", p)).transpose()?,
            unit_length: positive("unit_length", file.unit_length.unwrap_or(crate::model::SweepOptions::default().unit_length))?,
            scan: input("scan", &file.scan)?,
            pairs: file.pairs.as_deref().map(|p| input("pairs", p)).transpose()?,
            terrain: file.terrain.as_deref().map(|p| input("terrain", p)).transpose()?,
            truth: file.truth.as_deref().map(|p| input("truth", p)).transpose()?,
            sections,
            registration: RegistrationSettings {
                robust: file.registration.robust.unwrap_or(true),
                icp: file.registration.icp.unwrap_or(false),
            },
            deviation_tolerance: positive(
                "thresholds.deviation_tolerance",
                file.thresholds.deviation_tolerance.unwrap_or(DEFAULT_TOLERANCE),
            )?,
            label,
            epochs,
            monitoring,
            gauge,
            unroll,
            rings,
            axis,
        })
    }
}

/// `[rings]` checked: every error names its key (`rings.width`, ...) through
/// `bad`; the log is an input checked by `input`.
fn rings_of(r: &RingsFile, bad: &dyn Fn(&str, String) -> Error, input: &dyn Fn(&str, &Path) -> Result<PathBuf>) -> Result<Rings> {
    let layout = match (r.width, r.first_station, &r.log) {
        (Some(_), _, Some(_)) => return Err(bad("rings.log", "give either `log` (the ring build log) or `width` with `first_station` (a regular layout), not both".into())),
        (None, Some(_), Some(_)) => return Err(bad("rings.first_station", "belongs to a regular layout (with `width`), not to a `log`".into())),
        (_, _, Some(log)) if r.first_ring.is_some() => return Err(bad("rings.first_ring", format!("belongs to a regular layout; the log {} numbers its rings", log.display()))),
        (None, None, Some(log)) => RingsLayout::Log(input("rings.log", log)?),
        (Some(width), Some(first_station), None) => {
            if !(width.is_finite() && width > 0.0) {
                return Err(bad("rings.width", format!("{width} must be a finite ring width > 0 (metres)")));
            }
            if !first_station.is_finite() {
                return Err(bad("rings.first_station", format!("{first_station} must be a finite station")));
            }
            RingsLayout::Regular { width, first_station, first_ring: r.first_ring.unwrap_or(crate::rings::DEFAULT_FIRST_RING) }
        }
        (Some(_), None, None) => return Err(bad("rings.first_station", "missing: a regular layout needs the start-face station of its first ring".into())),
        (None, _, None) => return Err(bad("rings", "no ring layout: give `width` and `first_station` (a regular layout) or `log` (the ring build log)".into())),
    };
    if let Some(j) = r.joints_deg.iter().find(|j| !j.is_finite()) {
        return Err(bad("rings.joints_deg", format!("{j} must be a finite angle (degrees)")));
    }
    // Each setting is checked alone, by the owning module's rule, so that
    // the error names its key.
    let mut settings = RingSettings::default();
    let mut set = |key: &str, apply: &dyn Fn(&mut RingSettings)| -> Result<()> {
        let mut one = RingSettings::default();
        apply(&mut one);
        one.validate().map_err(|e| bad(key, e.to_string()))?;
        apply(&mut settings);
        Ok(())
    };
    macro_rules! setting {
        ($field:ident, |$s:ident, $v:ident| $apply:expr) => {
            if let Some($v) = r.$field {
                set(concat!("rings.", stringify!($field)), &|$s: &mut RingSettings| $apply)?;
            }
        };
    }
    setting!(offset_tolerance, |s, v| s.tolerances.offset = v);
    setting!(ovality_tolerance, |s, v| s.tolerances.ovality = v);
    setting!(step_tolerance, |s, v| s.tolerances.step = v);
    setting!(band, |s, v| s.selection.band = v);
    setting!(bed_margin, |s, v| s.selection.bed_margin = v);
    setting!(face_margin, |s, v| s.selection.face_margin = v);
    setting!(joint_margin, |s, v| s.selection.joint_margin = v);
    setting!(joint_window, |s, v| s.joints.window = v);
    setting!(joint_gap, |s, v| s.joints.gap = v);
    setting!(sector_deg, |s, v| s.joints.sector_deg = v);
    setting!(joint_min_points, |s, v| s.joints.min_points = v);
    setting!(inlier_distance, |s, v| s.fit.inlier_distance = v);
    setting!(ellipse_min_points, |s, v| s.fit.min_ellipse_points = v);
    setting!(ellipse_min_coverage_deg, |s, v| s.fit.min_ellipse_coverage_deg = v);
    setting!(seed, |s, v| s.fit.seed = v);
    settings.validate().map_err(|e| bad("rings", e.to_string()))?;
    Ok(Rings { layout, joints_deg: r.joints_deg.clone(), settings })
}

/// What `[axis]` is checked against: whether the project gives a design
/// alignment and a design profile, measures rings, refines by ICP.
#[derive(Debug, Clone, Copy)]
struct AxisContext {
    alignment: bool,
    profile: bool,
    rings: bool,
    icp: bool,
}

/// `[axis]` checked: every error names its key (`axis.every`, ...) through
/// `bad`. `None`: the table is there but does not derive the axis.
fn axis_of(a: &AxisFile, design: AxisContext, bad: &dyn Fn(&str, String) -> Error) -> Result<Option<FromScan>> {
    // Each option is checked alone, by the axis's own rule, so that the
    // error names its key.
    let mut options = AxisOptions::default();
    let mut given: Vec<&str> = Vec::new();
    let mut set = |key: &'static str, apply: &dyn Fn(&mut AxisOptions)| -> Result<()> {
        let mut one = AxisOptions::default();
        apply(&mut one);
        one.validate().map_err(|e| bad(key, e.to_string()))?;
        apply(&mut options);
        given.push(key);
        Ok(())
    };
    macro_rules! option {
        ($field:ident, |$o:ident, $v:ident| $apply:expr) => {
            if let Some($v) = a.$field {
                set(concat!("axis.", stringify!($field)), &|$o: &mut AxisOptions| $apply)?;
            }
        };
    }
    option!(every, |o, v| o.every = v);
    option!(slice_thickness, |o, v| o.slice_thickness = v);
    option!(start_station, |o, v| o.start_station = v);
    option!(reverse, |o, v| o.reverse = v);
    option!(reach, |o, v| o.reach = v);
    option!(band, |o, v| o.band = v);
    option!(bed_margin, |o, v| o.bed_margin = v);
    option!(bin_deg, |o, v| o.bin_deg = v);
    option!(min_coverage, |o, v| o.min_coverage_deg = v);
    option!(min_contour_coverage, |o, v| o.min_contour_coverage_deg = v);
    option!(max_rms, |o, v| o.max_rms = v);
    option!(tolerance, |o, v| o.tolerance = v);
    option!(contour_tolerance, |o, v| o.contour_tolerance = v);
    option!(max_iterations, |o, v| o.max_iterations = v);
    option!(track_step, |o, v| o.track_step = v);
    option!(max_points, |o, v| o.max_points = v);
    option!(profile_window, |o, v| o.profile_window = v);
    option!(profile_station, |o, v| o.profile_station = Some(v));
    option!(profile_thickness, |o, v| o.profile_thickness = v);
    if a.built_profile.is_some() {
        given.push("axis.built_profile");
    }
    if !a.from_scan {
        return match given.first() {
            Some(key) => Err(bad(key, "applies only to an axis derived from the scan: set `axis.from_scan = true`".into())),
            None => Ok(None),
        };
    }
    if design.alignment {
        for (key, there) in [("axis.start_station", a.start_station.is_some()), ("axis.reverse", a.reverse.is_some())] {
            if there {
                return Err(bad(key, "with a design alignment (`piles`) the axis's stations are its chainage; give it only without one".into()));
            }
        }
    }
    let profile = a.built_profile.unwrap_or(!design.profile);
    if profile && design.rings {
        return Err(bad(
            "axis.built_profile",
            "`[rings]` fits the rings to the design circle (`profile`), and the as-built profile is a polyline: give the circle as `profile` and set `built_profile = false`".into(),
        ));
    }
    if design.icp {
        return Err(bad("registration.icp", "with `[axis] from_scan` the model is swept along the scan's own axis: ICP against it has nothing to refine".into()));
    }
    options.validate().map_err(|e| bad("axis", e.to_string()))?;
    Ok(Some(FromScan { options, profile }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(extra: &str) -> (tempfile::TempDir, Result<Project>) {
        let dir = tempfile::tempdir().unwrap();
        for f in ["piles.csv", "scan.laz", "pairs.csv", "terrain.obj"] {
            std::fs::write(dir.path().join(f), "").unwrap();
        }
        let toml = dir.path().join("tunnel.toml");
        std::fs::write(&toml, format!("piles = \"piles.csv\"\nscan = \"scan.laz\"\npairs = \"pairs.csv\"\n{extra}")).unwrap();
        let p = Project::load(&toml);
        (dir, p)
    }

    #[test]
    fn alignment_is_the_centreline_key_for_design_files() {
        let dir = tempfile::tempdir().unwrap();
        for f in ["design.xml", "scan.laz", "pairs.csv"] {
            std::fs::write(dir.path().join(f), "").unwrap();
        }
        let toml = dir.path().join("tunnel.toml");
        std::fs::write(&toml, "alignment = \"design.xml\"\nalignment_name = \"Main\"\nscan = \"scan.laz\"\npairs = \"pairs.csv\"\n").unwrap();
        let p = Project::load(&toml).unwrap();
        assert_eq!(p.piles, Some(dir.path().join("design.xml")));
        assert_eq!(p.alignment_name.as_deref(), Some("Main"));
        assert!(!p.strict_alignment);
        std::fs::write(&toml, "alignment = \"design.xml\"\nstrict_alignment = true\nscan = \"scan.laz\"\npairs = \"pairs.csv\"\n").unwrap();
        assert!(Project::load(&toml).unwrap().strict_alignment);
    }

    #[test]
    fn full_project_resolves_paths_and_settings() {
        let (dir, p) = setup(
            "terrain = \"terrain.obj\"\nunit_length = 2.5\n[sections]\nevery = 20\nfrom = 10\nat = [255.5]\nthickness = 0.2\nplane = \"vertical\"\n[registration]\nicp = true\n[thresholds]\ndeviation_tolerance = 0.02\n",
        );
        let p = p.unwrap();
        assert_eq!(p.terrain, Some(dir.path().join("terrain.obj")));
        assert_eq!(p.unit_length, 2.5);
        assert_eq!(p.sections.plane, Plane::Vertical);
        assert_eq!(p.registration, RegistrationSettings { robust: true, icp: true });
        assert_eq!(p.deviation_tolerance, 0.02);
        // A listed station beyond the alignment is an error naming it (one
        // rule with the CLI and the C ABI), not silently dropped.
        let e = p.sections.stations.resolve(0.0, 60.0).unwrap_err().to_string();
        assert!(e.contains("255.5"), "{e}");
        let st = p.sections.stations.resolve(0.0, 300.0).unwrap();
        assert!(st.contains(&255.5) && st.contains(&250.0) && st[0] == 10.0);
    }

    #[test]
    fn errors_name_the_key() {
        let e = |extra: &str| setup(extra).1.unwrap_err().to_string();
        assert!(e("colour = 3\n").contains("unknown field `colour`"));
        assert!(e("[sections]\nspacing = 3\n").contains("unknown field `spacing`"));
        assert!(e("truth = \"missing.json\"\n").contains("`truth`"));
        assert!(e("unit_length = -1\n").contains("`unit_length`"));
        assert!(e("[sections]\nevery = 0\n").contains("`sections.every`"));
        assert!(e("[sections]\nplane = \"oblique\"\n").contains("`sections.plane`"));
        assert!(e("[sections]\nfrom = 20\nto = 10\n").contains("`sections.from`"));
        assert!(e("[thresholds]\ndeviation_tolerance = 0\n").contains("deviation_tolerance"));
        assert!(e("unit_length = \"five\"\n").contains("tunnel.toml"));
    }

    #[test]
    fn epochs_gauge_and_map_are_read_and_checked() {
        let (dir, p) = setup(
            "label = \"2025\"\n[[epochs]]\nlabel = \"2026\"\nscan = \"terrain.obj\"\npairs = \"pairs.csv\"\n[[epochs]]\nscan = \"scan.laz\"\n[gauge]\nwidth = 6.4\nheight = 4.9\nchamfer = 1.2\n[unroll]\ncell_arc = 0.5\n",
        );
        let p = p.unwrap();
        assert_eq!(p.label, "2025");
        assert_eq!(p.epochs.len(), 2);
        assert_eq!(p.epochs[0].pairs, Some(dir.path().join("pairs.csv")));
        assert_eq!((p.epochs[1].label.as_str(), &p.epochs[1].pairs), ("epoch 3", &None));
        assert_eq!(p.gauge, Some(GaugeSpec::Rectangle { width: 6.4, height: 4.9, chamfer: 1.2, base: 0.0 }));
        assert_eq!(p.unroll, Some(Unroll { cell_station: 1.0, cell_arc: 0.5, scale_mm: None, pixels: 4 }));
        assert_eq!(p.monitoring, Monitoring { thickness: 1.0, sector_deg: 10.0, min_points: 20 });
        let e = |extra: &str| setup(extra).1.unwrap_err().to_string();
        assert!(e("[[epochs]]\nscan = \"gone.las\"\n").contains("`epochs[0].scan`"));
        assert!(e("[[epochs]]\nlabel = \"epoch 1\"\nscan = \"scan.laz\"\n").contains("epochs.label"));
        assert!(e("[gauge]\nfile = \"g.csv\"\n").contains("`gauge.file`"));
        assert!(e("[gauge]\nwidth = 3\n").contains("`gauge`"));
        assert!(e("[unroll]\ncell_arc = 0\n").contains("`unroll.cell_arc`"));
        assert!(e("[monitoring]\nsector_deg = 400\n").contains("monitoring.sector_deg"));
    }

    #[test]
    fn rings_are_read_with_defaults_and_checked_by_key() {
        let (_d, p) = setup("[rings]\nwidth = 1.2\nfirst_station = 10\njoints_deg = [0.0, 67.5]\novality_tolerance = 0.004\nband = 0.2\nseed = 7\n");
        let r = p.unwrap().rings.unwrap();
        assert_eq!(r.layout, RingsLayout::Regular { width: 1.2, first_station: 10.0, first_ring: 1 });
        assert_eq!(r.joints_deg, vec![0.0, 67.5]);
        let d = RingSettings::default();
        assert_eq!(r.settings.tolerances.ovality, 0.004);
        assert_eq!(r.settings.tolerances.offset, d.tolerances.offset);
        assert_eq!((r.settings.selection.band, r.settings.fit.seed), (0.2, 7));
        assert_eq!(r.settings.joints, d.joints);
        let (dir, p) = setup("[rings]\nlog = \"terrain.obj\"\n");
        assert_eq!(p.unwrap().rings.unwrap().layout, RingsLayout::Log(dir.path().join("terrain.obj")));
        assert!(setup("").1.unwrap().rings.is_none());
        let e = |extra: &str| setup(extra).1.unwrap_err().to_string();
        assert!(e("[rings]\n").contains("`rings`: no ring layout"));
        assert!(e("[rings]\nwidth = 1.2\nfirst_station = 0\nlog = \"terrain.obj\"\n").contains("`rings.log`"));
        assert!(e("[rings]\nlog = \"terrain.obj\"\nfirst_ring = 3\n").contains("`rings.first_ring`"));
        assert!(e("[rings]\nwidth = -1\nfirst_station = 0\n").contains("`rings.width`"));
        assert!(e("[rings]\nwidth = 1\nfirst_station = 0\nstep_tolerance = -0.001\n").contains("`rings.step_tolerance`"));
        assert!(e("[rings]\nwidth = 1\nfirst_station = 0\nsector_deg = 0\n").contains("`rings.sector_deg`"));
        assert!(e("[rings]\nwidth = 1\nfirst_station = 0\njoint_window = 0\n").contains("`rings.joint_window`"));
        assert!(e("[rings]\nwidth = 1\nfirst_station = 0\ninlier_distance = 0\n").contains("`rings.inlier_distance`"));
        assert!(e("[rings]\nwidth = 1\nfirst_station = 0\ncolour = 1\n").contains("unknown field `colour`"));
    }

    #[test]
    fn the_axis_from_the_scan_is_read_with_defaults_and_checked_by_key() {
        let (_d, p) = setup("[axis]\nfrom_scan = true\nevery = 2\nmax_points = 500000\nprofile_station = -5\nmin_coverage = 200\n");
        let a = p.unwrap().axis.unwrap();
        let want = AxisOptions { every: 2.0, max_points: 500_000, profile_station: Some(-5.0), min_coverage_deg: 200.0, ..AxisOptions::default() };
        assert_eq!(a.options, want);
        // Without a design profile the as-built one is derived and measured against.
        assert!(a.profile);
        let (_d, p) = setup("profile = \"terrain.obj\"\n[axis]\nfrom_scan = true\n");
        assert_eq!(p.unwrap().axis, Some(FromScan { options: AxisOptions::default(), profile: false }));
        let (_d, p) = setup("profile = \"terrain.obj\"\n[axis]\nfrom_scan = true\nbuilt_profile = true\n");
        assert!(p.unwrap().axis.unwrap().profile);
        assert!(setup("").1.unwrap().axis.is_none());
        assert!(setup("[axis]\nfrom_scan = false\n").1.unwrap().axis.is_none());
        let e = |extra: &str| setup(extra).1.unwrap_err().to_string();
        let msg = e("[axis]\nevery = 2\n");
        assert!(msg.contains("tunnel.toml") && msg.contains("`axis.every`") && msg.contains("from_scan = true"), "{msg}");
        assert!(e("[axis]\nbuilt_profile = true\n").contains("`axis.built_profile`"));
        assert!(e("[axis]\nfrom_scan = true\nevery = 0\n").contains("`axis.every`"));
        assert!(e("[axis]\nfrom_scan = true\nbin_deg = 90\n").contains("`axis.bin_deg`"));
        assert!(e("[axis]\nfrom_scan = true\nmin_coverage = 400\n").contains("`axis.min_coverage`"));
        assert!(e("[axis]\nfrom_scan = true\nmax_iterations = 0\n").contains("`axis.max_iterations`"));
        assert!(e("[axis]\nfrom_scan = true\nprofile_window = -1\n").contains("`axis.profile_window`"));
        assert!(e("[axis]\nfrom_scan = true\ncolour = 1\n").contains("unknown field `colour`"));
        assert!(e("[axis]\nfrom_scan = \"yes\"\n").contains("tunnel.toml"));
        // With a design alignment the stations are its chainage.
        assert!(e("[axis]\nfrom_scan = true\nstart_station = 100\n").contains("`axis.start_station`"));
        assert!(e("[axis]\nfrom_scan = true\nreverse = true\n").contains("`axis.reverse`"));
        // Rings fit the design circle, not a polyline; ICP has no independent model.
        assert!(e("[axis]\nfrom_scan = true\n[rings]\nwidth = 1.2\nfirst_station = 0\n").contains("`axis.built_profile`"));
        assert!(setup("profile = \"terrain.obj\"\n[axis]\nfrom_scan = true\n[rings]\nwidth = 1.2\nfirst_station = 0\n").1.is_ok());
        assert!(e("[registration]\nicp = true\n[axis]\nfrom_scan = true\n").contains("`registration.icp`"));
    }

    #[test]
    fn only_the_axis_from_the_scan_makes_piles_and_pairs_optional() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("scan.laz"), "").unwrap();
        std::fs::write(dir.path().join("piles.csv"), "").unwrap();
        let toml = dir.path().join("tunnel.toml");
        let load = |text: &str| {
            std::fs::write(&toml, text).unwrap();
            Project::load(&toml)
        };
        let p = load("scan = \"scan.laz\"\n[axis]\nfrom_scan = true\nstart_station = 100\nreverse = true\n").unwrap();
        assert_eq!((p.piles, p.pairs), (None, None));
        let a = p.axis.unwrap();
        assert_eq!((a.options.start_station, a.options.reverse, a.profile), (100.0, true, true));
        // A design alignment without pairs: the scan is in its frame.
        let p = load("piles = \"piles.csv\"\nscan = \"scan.laz\"\n[axis]\nfrom_scan = true\n").unwrap();
        assert_eq!((p.piles, p.pairs), (Some(dir.path().join("piles.csv")), None));
        // Without `[axis] from_scan` both stay required, with the message of old.
        for text in ["scan = \"scan.laz\"\npairs = \"piles.csv\"\n", "scan = \"scan.laz\"\n[axis]\nfrom_scan = false\n", "scan = \"scan.laz\"\n"] {
            let e = load(text).unwrap_err().to_string();
            assert!(e.contains("tunnel.toml") && e.contains("missing field `piles`"), "{e}");
        }
        let e = load("piles = \"piles.csv\"\nscan = \"scan.laz\"\n").unwrap_err().to_string();
        assert!(e.contains("missing field `pairs`"), "{e}");
        // The scan is required all the same.
        assert!(load("[axis]\nfrom_scan = true\n").unwrap_err().to_string().contains("missing field `scan`"));
        assert!(load("scan = \"scan.laz\"\npairs = \"gone.csv\"\n[axis]\nfrom_scan = true\n").unwrap_err().to_string().contains("`pairs`"));
    }

    #[test]
    fn missing_required_key_is_reported() {
        let dir = tempfile::tempdir().unwrap();
        let toml = dir.path().join("tunnel.toml");
        std::fs::write(&toml, "scan = \"scan.laz\"\n").unwrap();
        assert!(Project::load(&toml).unwrap_err().to_string().contains("piles"));
    }
}
