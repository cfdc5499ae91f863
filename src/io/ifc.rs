//! IFC 4.3 alignments (schemas `IFC4X3_ADD2` and `IFC4X3`): each `IfcAlignment`
//! with its nested `IfcAlignmentHorizontal` (`IfcAlignmentSegment`s whose
//! `DesignParameters` are `IfcAlignmentHorizontalSegment` LINE, CIRCULARARC,
//! CLOTHOID), `IfcAlignmentVertical` (`IfcAlignmentVerticalSegment`
//! CONSTANTGRADIENT, PARABOLICARC, CIRCULARARC) and start station, into a
//! [`Layout`]. `IfcAlignmentCant` is read past (tunnelscan has no cant).
//!
//! - Only the semantic layout ("business logic") is read, not the geometric
//!   representation (`IfcCompositeCurve` / `IfcGradientCurve`), which is derived
//!   from it; the alignment's object placement is taken as the identity (as
//!   IFC 4.3 alignments are placed), so coordinates are the file's; an
//!   `IfcMapConversion` to the projected CRS is not applied (`crs` names it).
//! - Units from the project's `IfcUnitAssignment`: `LENGTHUNIT` as an
//!   `IfcSIUnit` with its prefix or an `IfcConversionBasedUnit` (e.g. foot =
//!   0.3048 m), `PLANEANGLEUNIT` likewise (default radian). Radii of 0 mean
//!   straight (IFC convention); signs are IFC's and tunnelscan's alike (+ left;
//!   vertical + sag).
//! - The layout ends with a zero-length segment (IFC 4.3 requires it): that
//!   last one is dropped; a zero-length segment elsewhere is an error.
//! - Start station: the `Station` of `Pset_Stationing` on the `IfcReferent`
//!   (predefined type STATION) nested in the alignment nearest its start,
//!   minus that referent's `DistanceAlong` when it is placed linearly; 0 when
//!   there is none.
//! - CRS: the name of the `IfcProjectedCRS` when there is one.

use super::alignment::FileAlignments;
use super::step::{parse_step, Instance, StepFile, Value};
use crate::alignment::design::{HorizontalKind, HorizontalSegment, Layout, VerticalKind, VerticalSegment};
use crate::{Error, Result};
use std::path::Path;

/// Reads every `IfcAlignment` of an IFC 4.3 file.
///
/// # Errors
/// As [`parse_ifc_alignments`].
pub fn read_ifc_alignments(path: &Path) -> Result<FileAlignments> {
    parse_ifc_alignments(&super::read_text(path)?, path)
}

/// Parses IFC 4.3 `text`; `path` labels errors. Each alignment is built on its
/// own: an unsupported or invalid segment fails that alignment only, with a
/// message naming the entity `#id` (and the alignment).
///
/// # Errors
/// Malformed STEP, a schema other than IFC 4.3, no alignment, inconsistent units.
pub fn parse_ifc_alignments(text: &str, path: &Path) -> Result<FileAlignments> {
    let file = open(text, path)?;
    let units = Units::of(&file)?;
    let crs = file.of_type("IFCPROJECTEDCRS").find_map(|c| c.arg(0).as_str().map(str::to_owned));
    let alignments: Vec<(String, Result<Layout>)> =
        file.of_type("IFCALIGNMENT").map(|a| (alignment_name(a), read_alignment(&file, a, &units))).collect();
    if alignments.is_empty() {
        return Err(Error::parse(path, None, "no IfcAlignment in the file"));
    }
    Ok(FileAlignments { unit: units.length_name, metres_per_unit: units.length, crs, alignments })
}

fn open(text: &str, path: &Path) -> Result<StepFile> {
    let file = parse_step(text, path)?;
    if !file.schemas.iter().any(|s| s.starts_with("IFC4X3")) {
        return Err(Error::parse(
            path,
            None,
            format!("schema {:?} is not IFC 4.3 (IFC4X3_ADD2 or IFC4X3): alignments need IFC 4.3", file.schemas),
        ));
    }
    Ok(file)
}

fn alignment_name(a: &Instance) -> String {
    a.arg(2)
        .as_str()
        .filter(|s| !s.is_empty())
        .or_else(|| a.arg(0).as_str())
        .map(str::to_owned)
        .unwrap_or_else(|| format!("#{}", a.id))
}

/// Scale factors of the file's units to metres and radians.
struct Units {
    length: f64,
    length_name: String,
    angle: f64,
    angle_name: String,
}

impl Units {
    fn of(file: &StepFile) -> Result<Units> {
        let mut units = Units { length: 1.0, length_name: "metre".into(), angle: 1.0, angle_name: "radian".into() };
        let assignment = match file.of_type("IFCPROJECT").next() {
            Some(p) if p.arg(8).as_ref_id().is_some() => Some(file.follow(p, 8, "UnitsInContext")?),
            _ => file.of_type("IFCUNITASSIGNMENT").next(),
        };
        let Some(assignment) = assignment else { return Ok(units) };
        let (mut seen_length, mut seen_angle) = (None, None);
        for u in assignment.arg(0).as_list() {
            let Some(unit) = u.as_ref_id().and_then(|id| file.get(id)) else { continue };
            let (kind, factor, name) = match unit_factor(file, unit)? {
                Some(k) => k,
                None => continue,
            };
            let (seen, target) = match kind.as_str() {
                "LENGTHUNIT" => (&mut seen_length, &mut units.length),
                "PLANEANGLEUNIT" => (&mut seen_angle, &mut units.angle),
                _ => continue,
            };
            if let Some(first) = seen.replace(unit.id) {
                return Err(file.error(
                    assignment,
                    format!("inconsistent units: two {kind}s (#{first} and #{}); the file must declare one", unit.id),
                ));
            }
            *target = factor;
            if kind == "LENGTHUNIT" {
                units.length_name = name;
            } else {
                units.angle_name = name;
            }
        }
        Ok(units)
    }
}

/// `(unit type, factor to metres/radians, name)` of a named unit; `None` for
/// a unit kind this reader does not interpret.
fn unit_factor(file: &StepFile, unit: &Instance) -> Result<Option<(String, f64, String)>> {
    match unit.entity.as_str() {
        "IFCSIUNIT" => {
            let kind = unit.arg(1).as_str().unwrap_or_default().to_owned();
            let name = unit.arg(3).as_str().unwrap_or_default();
            let prefix = unit.arg(2).as_str();
            let scale = match prefix {
                None => 1.0,
                Some(p) => si_prefix(p).ok_or_else(|| file.error(unit, format!("unknown SI prefix `{p}`")))?,
            };
            let base = match (kind.as_str(), name) {
                ("LENGTHUNIT", "METRE") | ("PLANEANGLEUNIT", "RADIAN") => 1.0,
                ("LENGTHUNIT", _) | ("PLANEANGLEUNIT", _) => {
                    return Err(file.error(unit, format!("a {kind} named `{name}` is not a length/angle unit")))
                }
                _ => return Ok(None),
            };
            let full = format!("{}{}", prefix.unwrap_or_default(), name).to_ascii_lowercase();
            Ok(Some((kind, base * scale, full)))
        }
        "IFCCONVERSIONBASEDUNIT" | "IFCCONVERSIONBASEDUNITWITHOFFSET" => {
            let kind = unit.arg(1).as_str().unwrap_or_default().to_owned();
            if kind != "LENGTHUNIT" && kind != "PLANEANGLEUNIT" {
                return Ok(None);
            }
            let name = unit.arg(2).as_str().unwrap_or_default().to_owned();
            let measure = file.follow(unit, 3, "ConversionFactor")?;
            let value = measure
                .arg(0)
                .as_f64()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| file.error(measure, "the conversion factor must be a positive number"))?;
            let base = file.follow(measure, 1, "UnitComponent")?;
            let (base_kind, base_factor, _) = unit_factor(file, base)?
                .ok_or_else(|| file.error(base, "the conversion's base unit is not a length or angle unit"))?;
            if base_kind != kind {
                return Err(file.error(unit, format!("inconsistent units: a {kind} converted from a {base_kind}")));
            }
            Ok(Some((kind, value * base_factor, name)))
        }
        _ => Ok(None),
    }
}

fn si_prefix(p: &str) -> Option<f64> {
    Some(match p {
        "EXA" => 1e18,
        "PETA" => 1e15,
        "TERA" => 1e12,
        "GIGA" => 1e9,
        "MEGA" => 1e6,
        "KILO" => 1e3,
        "HECTO" => 1e2,
        "DECA" => 1e1,
        "DECI" => 1e-1,
        "CENTI" => 1e-2,
        "MILLI" => 1e-3,
        "MICRO" => 1e-6,
        "NANO" => 1e-9,
        "PICO" => 1e-12,
        "FEMTO" => 1e-15,
        "ATTO" => 1e-18,
        _ => return None,
    })
}

/// The objects nested in `parent` (`IfcRelNests`), in their list order.
fn nested<'a>(file: &'a StepFile, parent: &Instance) -> Vec<&'a Instance> {
    file.of_type("IFCRELNESTS")
        .filter(|r| r.arg(4).as_ref_id() == Some(parent.id))
        .flat_map(|r| r.arg(5).as_list().iter().filter_map(|v| v.as_ref_id().and_then(|id| file.get(id))))
        .collect()
}

fn number(file: &StepFile, inst: &Instance, i: usize, what: &str) -> Result<f64> {
    inst.arg(i)
        .as_f64()
        .filter(|v| v.is_finite())
        .ok_or_else(|| file.error(inst, format!("{what} (argument {}) must be a finite number", i + 1)))
}

fn read_alignment(file: &StepFile, alignment: &Instance, units: &Units) -> Result<Layout> {
    let name = alignment_name(alignment);
    let children = nested(file, alignment);
    let in_alignment = |e: Error| match e {
        Error::Parse { path, line, message } => Error::Parse { path, line, message: format!("alignment `{name}`: {message}") },
        other => other,
    };
    let horizontal = children
        .iter()
        .find(|c| c.entity == "IFCALIGNMENTHORIZONTAL")
        .ok_or_else(|| file.error(alignment, format!("alignment `{name}` has no nested IfcAlignmentHorizontal")))?;
    let vertical = children.iter().find(|c| c.entity == "IFCALIGNMENTVERTICAL");
    let start_station = start_station(file, &children, units).map_err(in_alignment)?;
    let mut h = Vec::new();
    let segments = design_parameters(file, horizontal, "IFCALIGNMENTHORIZONTALSEGMENT").map_err(in_alignment)?;
    let count = segments.len();
    for (i, (seg, p)) in segments.into_iter().enumerate() {
        let length = number(file, p, 6, "SegmentLength").map_err(in_alignment)? * units.length;
        if length == 0.0 && i + 1 == count {
            continue;
        }
        let kind = match p.arg(8).as_str() {
            Some("LINE") => HorizontalKind::Line,
            Some("CIRCULARARC") => HorizontalKind::CircularArc,
            Some("CLOTHOID") => HorizontalKind::Clothoid,
            other => {
                return Err(in_alignment(file.error(
                    p,
                    format!(
                        "horizontal segment type {} is not supported (LINE, CIRCULARARC, CLOTHOID are)",
                        other.unwrap_or("(none)")
                    ),
                )))
            }
        };
        let point = file.follow(p, 2, "StartPoint").map_err(in_alignment)?;
        let xy: Vec<f64> = point.arg(0).as_list().iter().filter_map(Value::as_f64).collect();
        if xy.len() < 2 {
            return Err(in_alignment(file.error(point, "a start point needs two coordinates")));
        }
        let radius = |i: usize, what: &str| -> Result<f64> {
            let r = number(file, p, i, what)?;
            Ok(if r == 0.0 { f64::INFINITY } else { r * units.length })
        };
        h.push(HorizontalSegment {
            kind,
            start: [xy[0] * units.length, xy[1] * units.length],
            direction: number(file, p, 3, "StartDirection").map_err(in_alignment)? * units.angle,
            length,
            start_radius: radius(4, "StartRadiusOfCurvature").map_err(in_alignment)?,
            end_radius: radius(5, "EndRadiusOfCurvature").map_err(in_alignment)?,
            label: segment_label(seg, p),
        });
    }
    let mut v = Vec::new();
    if let Some(vertical) = vertical {
        let segments = design_parameters(file, vertical, "IFCALIGNMENTVERTICALSEGMENT").map_err(in_alignment)?;
        let count = segments.len();
        for (i, (seg, p)) in segments.into_iter().enumerate() {
            let length = number(file, p, 3, "HorizontalLength").map_err(in_alignment)? * units.length;
            if length == 0.0 && i + 1 == count {
                continue;
            }
            let g0 = number(file, p, 5, "StartGradient").map_err(in_alignment)?;
            let g1 = number(file, p, 6, "EndGradient").map_err(in_alignment)?;
            let (kind, radius) = match p.arg(8).as_str() {
                Some("CONSTANTGRADIENT") => (VerticalKind::ConstantGradient, f64::INFINITY),
                // The parabola is fixed by its grades and length; its
                // RadiusOfCurvature is informative.
                Some("PARABOLICARC") => (VerticalKind::ParabolicArc, length / (g1 - g0)),
                Some("CIRCULARARC") => {
                    (VerticalKind::CircularArc, number(file, p, 7, "RadiusOfCurvature").map_err(in_alignment)? * units.length)
                }
                other => {
                    return Err(in_alignment(file.error(
                        p,
                        format!(
                            "vertical segment type {} is not supported (CONSTANTGRADIENT, PARABOLICARC, CIRCULARARC are)",
                            other.unwrap_or("(none)")
                        ),
                    )))
                }
            };
            v.push(VerticalSegment {
                kind,
                start_station: start_station + number(file, p, 2, "StartDistAlong").map_err(in_alignment)? * units.length,
                length,
                start_height: number(file, p, 4, "StartHeight").map_err(in_alignment)? * units.length,
                start_gradient: g0,
                radius,
                label: segment_label(seg, p),
            });
        }
    }
    let declared = Layout::new(name.clone(), start_station, h.clone(), v.clone());
    // A file declaring degrees whose directions only join up as radians (seen
    // in the wild) is named as what it is.
    let broken = declared.as_ref().map_or(true, |l| !l.discontinuities().is_empty());
    if units.angle != 1.0 && broken {
        for seg in &mut h {
            seg.direction /= units.angle;
        }
        if Layout::new(name.clone(), start_station, h, v).is_ok_and(|l| l.discontinuities().is_empty()) {
            return Err(file.error(
                alignment,
                format!(
                    "inconsistent units: the file declares plane angles in {} but alignment `{name}`'s directions join up only as radians",
                    units.angle_name
                ),
            ));
        }
    }
    declared
}

/// `#id` of the design parameters, with the segment's name when it has one.
fn segment_label(seg: &Instance, params: &Instance) -> String {
    match seg.arg(2).as_str().filter(|s| !s.is_empty()) {
        Some(n) => format!("#{} `{n}`", params.id),
        None => format!("#{}", params.id),
    }
}

/// The `IfcAlignmentSegment`s nested in a layout, each with its design parameters.
fn design_parameters<'a>(file: &'a StepFile, layout: &Instance, expected: &str) -> Result<Vec<(&'a Instance, &'a Instance)>> {
    let mut out = Vec::new();
    for seg in nested(file, layout) {
        if seg.entity != "IFCALIGNMENTSEGMENT" {
            continue;
        }
        let p = file.follow(seg, 7, "DesignParameters")?;
        if p.entity != expected {
            return Err(file.error(p, format!("expected {expected} in a {}", layout.entity)));
        }
        out.push((seg, p));
    }
    if out.is_empty() {
        return Err(file.error(layout, "the layout has no nested IfcAlignmentSegment"));
    }
    Ok(out)
}

/// Start station (module doc).
fn start_station(file: &StepFile, children: &[&Instance], units: &Units) -> Result<f64> {
    let mut best: Option<(f64, f64)> = None;
    for r in children.iter().filter(|c| c.entity == "IFCREFERENT" && c.arg(7).as_str() == Some("STATION")) {
        let Some(station) = pset_station(file, r) else { continue };
        let along = distance_along(file, r).unwrap_or(0.0);
        if best.map_or(true, |(d, _)| along < d) {
            best = Some((along, station));
        }
    }
    Ok(best.map(|(along, station)| (station - along) * units.length).unwrap_or(0.0))
}

/// `Pset_Stationing.Station` of `referent`.
fn pset_station(file: &StepFile, referent: &Instance) -> Option<f64> {
    file.of_type("IFCRELDEFINESBYPROPERTIES")
        .filter(|r| r.arg(4).as_list().iter().any(|v| v.as_ref_id() == Some(referent.id)))
        .filter_map(|r| r.arg(5).as_ref_id().and_then(|id| file.get(id)))
        .filter(|p| p.entity == "IFCPROPERTYSET" && p.arg(2).as_str() == Some("Pset_Stationing"))
        .flat_map(|p| p.arg(4).as_list().iter().filter_map(|v| v.as_ref_id().and_then(|id| file.get(id))))
        .find(|prop| prop.entity == "IFCPROPERTYSINGLEVALUE" && prop.arg(0).as_str() == Some("Station"))
        .and_then(|prop| prop.arg(2).as_f64())
}

/// `DistanceAlong` of a referent placed by `IfcLinearPlacement`.
fn distance_along(file: &StepFile, referent: &Instance) -> Option<f64> {
    let placement = file.get(referent.arg(5).as_ref_id()?)?;
    if placement.entity != "IFCLINEARPLACEMENT" {
        return None;
    }
    let relative = file.get(placement.arg(1).as_ref_id()?)?;
    let location = file.get(relative.arg(0).as_ref_id()?)?;
    (location.entity == "IFCPOINTBYDISTANCEEXPRESSION").then(|| location.arg(0).as_f64()).flatten()
}
