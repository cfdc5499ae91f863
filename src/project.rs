//! The project file `tunnel.toml`: every input of a monitoring run and its
//! settings in one place, for `tunnelscan run`.
//!
//! ```toml
//! piles = "piles.csv"          # centreline, `station,x,y,z`; or
//!                              # alignment = "design.xml" (LandXML / IFC 4.3)
//! alignment_name = "Main"      # which alignment of a design file (optional)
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
//! ```
//!
//! Paths are relative to the directory holding the TOML file. Unknown keys are
//! rejected, and every error names the file and the key.

use crate::alignment::Plane;
use crate::math::Real;
use crate::{Error, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectFile {
    #[serde(alias = "alignment")]
    piles: PathBuf,
    alignment_name: Option<String>,
    profile: Option<PathBuf>,
    unit_length: Option<Real>,
    scan: PathBuf,
    pairs: PathBuf,
    terrain: Option<PathBuf>,
    truth: Option<PathBuf>,
    #[serde(default)]
    sections: SectionsFile,
    #[serde(default)]
    registration: RegistrationFile,
    #[serde(default)]
    thresholds: ThresholdsFile,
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
    /// Spacing of regular sections, metres (`None`: only [`Sections::at`]).
    pub every: Option<Real>,
    /// First regular station (`None`: the alignment's start).
    pub from: Option<Real>,
    /// Last regular station (`None`: the alignment's end).
    pub to: Option<Real>,
    /// Extra stations.
    pub at: Vec<Real>,
    /// Slab thickness, metres.
    pub thickness: Real,
    /// Cutting plane.
    pub plane: Plane,
}

impl Sections {
    /// The stations to cut on an alignment from `start` to `end`: the regular
    /// ones `from, from + every, … ≤ to` and the extra ones, sorted, within
    /// `[start, end]`, duplicates (within 1 mm) removed.
    pub fn stations(&self, start: Real, end: Real) -> Vec<Real> {
        let mut out: Vec<Real> = self.at.clone();
        if let Some(every) = self.every {
            let (a, b) = (self.from.unwrap_or(start).max(start), self.to.unwrap_or(end).min(end));
            let n = ((b - a) / every + 1e-9).floor().max(-1.0) as i64;
            out.extend((0..=n).map(|k| a + every * k as Real));
        }
        out.retain(|s| *s >= start && *s <= end);
        out.sort_by(Real::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
        out
    }
}

/// Registration settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegistrationSettings {
    /// Reject gross pairs by consensus.
    pub robust: bool,
    /// Refine by point-to-plane ICP against the BIM intrados.
    pub icp: bool,
}

/// A loaded project: absolute paths and validated settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Project {
    /// The TOML file itself.
    pub path: PathBuf,
    /// Centreline file (`piles` or `alignment`): piles CSV, LandXML or IFC 4.3.
    pub piles: PathBuf,
    /// The alignment to use in a design file holding several (`alignment_name`).
    pub alignment_name: Option<String>,
    /// Profile TOML (`None`: the paper's straight-wall arch).
    pub profile: Option<PathBuf>,
    /// BIM unit length, metres.
    pub unit_length: Real,
    /// The scan (LAS/LAZ).
    pub scan: PathBuf,
    /// Control pairs CSV.
    pub pairs: PathBuf,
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
}

/// Default section slab thickness, metres.
pub const DEFAULT_THICKNESS: Real = 0.1;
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
    /// exist (named by its key).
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
    /// assert_eq!(p.piles, dir.path().join("piles.csv"));
    /// ```
    pub fn load(path: &Path) -> Result<Project> {
        let text = crate::io::read_text(path)?;
        let file: ProjectFile = toml::from_str(&text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() as u64 + 1);
            Error::parse(path, line, e.message().to_string())
        })?;
        let bad = |key: &str, msg: String| Error::parse(path, None, format!("`{key}`: {msg}"));
        let dir = path.parent().unwrap_or(Path::new(""));
        let input = |key: &str, rel: &Path| -> Result<PathBuf> {
            let p = dir.join(rel);
            if p.is_file() {
                Ok(p)
            } else {
                Err(bad(key, format!("file {} does not exist", p.display())))
            }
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
        let sections = Sections {
            every: s.every.map(|v| positive("sections.every", v)).transpose()?,
            from: s.from,
            to: s.to,
            at: s.at.clone(),
            thickness: positive("sections.thickness", s.thickness.unwrap_or(DEFAULT_THICKNESS))?,
            plane,
        };
        Ok(Project {
            path: path.to_path_buf(),
            piles: input("piles", &file.piles)?,
            alignment_name: file.alignment_name.clone(),
            profile: file.profile.as_deref().map(|p| input("profile", p)).transpose()?,
            unit_length: positive("unit_length", file.unit_length.unwrap_or(5.0))?,
            scan: input("scan", &file.scan)?,
            pairs: input("pairs", &file.pairs)?,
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
        })
    }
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
        let st = p.sections.stations(0.0, 60.0);
        assert_eq!(st, vec![10.0, 30.0, 50.0]);
        let st = p.sections.stations(0.0, 300.0);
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
    fn missing_required_key_is_reported() {
        let dir = tempfile::tempdir().unwrap();
        let toml = dir.path().join("tunnel.toml");
        std::fs::write(&toml, "scan = \"scan.laz\"\n").unwrap();
        assert!(Project::load(&toml).unwrap_err().to_string().contains("piles"));
    }
}
