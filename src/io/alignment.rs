//! One entry point for a centreline file, whatever its format: a piles CSV
//! (`io::piles`), a LandXML 1.2 file (`io::landxml`) or an IFC 4.3 file
//! (`io::ifc`), told apart **by content** (an IFC file starts with
//! `ISO-10303-21;`, a LandXML file is XML with a `<LandXML` root; anything else
//! is read as piles CSV), whatever the extension.
//!
//! A design file may hold several alignments: one is picked by name, and a
//! file with several and no name is an error listing them. A design alignment
//! without a vertical layout is level at the given elevation (default 0), and
//! [`AlignmentInfo::z_source`] says which.
//!
//! Consecutive elements that do not meet exactly (a position gap, a direction
//! kink, a curvature jump: `crate::alignment::design`, "Discontinuities") are read past
//! by default, each element evaluated from its own start, and listed in
//! [`Layout::discontinuities`] for the caller to warn about;
//! [`Continuity::Strict`] refuses them instead.

use crate::alignment::Alignment;
use crate::alignment::design::Layout;
use crate::{Error, Result};
use std::path::Path;

/// What a design-file reader returns: every alignment by name (each built or
/// failed on its own, so one bad alignment does not hide the others), and the
/// file's units and CRS.
#[derive(Debug)]
pub struct FileAlignments {
    /// The file's length unit as the file names it (`meter`, `foot`, `metre`…).
    pub unit: String,
    /// Metres per file length unit.
    pub metres_per_unit: f64,
    /// The coordinate reference system (EPSG code or name), when given.
    pub crs: Option<String>,
    /// `(name, layout)` per alignment, in file order.
    pub alignments: Vec<(String, Result<Layout>)>,
}

/// The format of a centreline file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Piles CSV `station,x,y,z`.
    Piles,
    /// LandXML 1.2.
    LandXml,
    /// IFC 4.3 (STEP Part 21).
    Ifc,
}

impl Format {
    /// `piles`, `landxml` or `ifc`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Piles => "piles",
            Format::LandXml => "landxml",
            Format::Ifc => "ifc",
        }
    }

    /// The format of a file whose text is `text` (module doc).
    pub fn detect(text: &str) -> Format {
        let t = text.trim_start_matches('\u{feff}').trim_start();
        if t.starts_with("ISO-10303-21") {
            Format::Ifc
        } else if t.starts_with('<') && t.contains("<LandXML") {
            Format::LandXml
        } else {
            Format::Piles
        }
    }
}

/// Where the heights of the centreline come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ZSource {
    /// The piles' z.
    Piles,
    /// The design file's vertical layout.
    Profile,
    /// No vertical layout: the elevation given by the user.
    Elevation(f64),
    /// No vertical layout and no elevation given: z = 0.
    Zero,
}

impl ZSource {
    /// `piles`, `profile`, `elevation` or `zero`.
    pub fn name(self) -> &'static str {
        match self {
            ZSource::Piles => "piles",
            ZSource::Profile => "profile",
            ZSource::Elevation(_) => "elevation",
            ZSource::Zero => "zero",
        }
    }
}

/// What was read, besides the geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignmentInfo {
    /// The alignment's name (the file stem for piles).
    pub name: String,
    /// The file's format.
    pub format: Format,
    /// The file's length unit (`metre` for piles); coordinates are converted to metres.
    pub unit: String,
    /// Metres per file length unit.
    pub metres_per_unit: f64,
    /// The CRS named by the file, if any.
    pub crs: Option<String>,
    /// Where z comes from.
    pub z_source: ZSource,
}

/// A centreline read from a file.
#[derive(Debug, Clone)]
pub struct ImportedAlignment {
    /// The centreline every command works on.
    pub alignment: Alignment,
    /// The design layout (`None` for piles).
    pub layout: Option<Layout>,
    /// Name, unit, CRS, z source.
    pub info: AlignmentInfo,
}

/// How a design file's discontinuities are treated (module doc).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Continuity {
    /// Read past them, each element from its own start (the default).
    #[default]
    Lenient,
    /// Refuse the first ([`Layout::require_continuous`]).
    Strict,
}

/// Reads the centreline in `path` (module doc) with [`Continuity::Lenient`].
/// `name` picks an alignment of a design file; `elevation` is the height of
/// one without a vertical layout (ignored when there is one, and for piles).
///
/// # Errors
/// The file cannot be read or parsed; `name` matches no alignment, or the
/// file holds several and no `name` was given (the message lists them); the
/// chosen alignment is invalid (the message names the element).
pub fn read_alignment(path: &Path, name: Option<&str>, elevation: Option<f64>) -> Result<ImportedAlignment> {
    read_alignment_with(path, name, elevation, Continuity::Lenient)
}

/// [`read_alignment`] with the given treatment of discontinuities.
///
/// # Errors
/// As [`read_alignment`]; with [`Continuity::Strict`], also the first
/// discontinuity (the message names the file and the element).
pub fn read_alignment_with(path: &Path, name: Option<&str>, elevation: Option<f64>, continuity: Continuity) -> Result<ImportedAlignment> {
    let text = super::read_text(path)?;
    let format = Format::detect(&text);
    if format == Format::Piles {
        let alignment = super::piles::parse_alignment(&text, path)?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if let Some(wanted) = name.filter(|n| *n != stem) {
            return Err(Error::parse(
                path,
                None,
                format!("no alignment named `{wanted}`: a piles CSV holds one alignment, named after the file (`{stem}`)"),
            ));
        }
        let info = AlignmentInfo { name: stem, format, unit: "metre".into(), metres_per_unit: 1.0, crs: None, z_source: ZSource::Piles };
        return Ok(ImportedAlignment { alignment, layout: None, info });
    }
    let file = match format {
        Format::Ifc => super::ifc::parse_ifc_alignments(&text, path)?,
        _ => super::landxml::parse_landxml(&text, path)?,
    };
    let names = || file.alignments.iter().map(|(n, _)| format!("`{n}`")).collect::<Vec<_>>().join(", ");
    let index = match name {
        Some(wanted) => file.alignments.iter().position(|(n, _)| n == wanted).ok_or_else(|| {
            Error::parse(path, None, format!("no alignment named `{wanted}`; the file has {}", names()))
        })?,
        None if file.alignments.len() > 1 => {
            return Err(Error::parse(
                path,
                None,
                format!("the file holds {} alignments ({}): pick one with --alignment-name", file.alignments.len(), names()),
            ))
        }
        None => 0,
    };
    let FileAlignments { unit, metres_per_unit, crs, mut alignments } = file;
    let (name, layout) = alignments.swap_remove(index);
    let layout = layout?;
    if continuity == Continuity::Strict {
        layout.require_continuous().map_err(|e| match e {
            Error::InvalidParameter { name, value, reason } => Error::parse(path, None, format!("invalid {name} = {value}: {reason}")),
            other => other,
        })?;
    }
    let z_source = match (layout.has_profile(), elevation) {
        (true, _) => ZSource::Profile,
        (false, Some(z)) => ZSource::Elevation(z),
        (false, None) => ZSource::Zero,
    };
    if let Some(z) = elevation.filter(|z| !z.is_finite()) {
        return Err(Error::invalid("elevation", z, "must be finite"));
    }
    let alignment = layout.to_alignment(elevation).map_err(|e| Error::parse(path, None, e.to_string()))?;
    let info = AlignmentInfo { name, format, unit, metres_per_unit, crs, z_source };
    Ok(ImportedAlignment { alignment, layout: Some(layout), info })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_formats_by_content() {
        assert_eq!(Format::detect("\u{feff}  ISO-10303-21;\nHEADER;"), Format::Ifc);
        assert_eq!(Format::detect("<?xml version=\"1.0\"?>\n<LandXML xmlns=\"x\">"), Format::LandXml);
        assert_eq!(Format::detect("station,x,y,z\n0,0,0,0\n"), Format::Piles);
    }

    #[test]
    fn a_name_that_a_piles_csv_cannot_hold_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("line.csv");
        std::fs::write(&p, "station,x,y,z\n0,0,0,0\n100,100,0,0\n").unwrap();
        let e = read_alignment(&p, Some("Nope"), None).unwrap_err().to_string();
        assert!(e.contains("line.csv") && e.contains("`Nope`") && e.contains("`line`"), "{e}");
        assert_eq!(read_alignment(&p, Some("line"), None).unwrap().info.name, "line");
        assert!(read_alignment(&p, None, None).is_ok());
    }
}
