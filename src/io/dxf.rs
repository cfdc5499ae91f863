//! A section drawing as a DXF file (AutoCAD R2000, `AC1015`, ASCII), for CAD:
//! the same layers as the SVG drawing ([`SectionLayers`]), each on its own
//! named layer, in section coordinates — metres, `x = u` (lateral, positive
//! left looking towards increasing station), `y = v` (up), `z = 0`.
//!
//! | layer | entities |
//! | --- | --- |
//! | [`LAYER_SCAN`] | one `POINT` per scan point, in the section CSV's order |
//! | [`LAYER_INTRADOS`], [`LAYER_EXTRADOS`] | one closed `LWPOLYLINE` each: the design contour exactly, its arcs as bulges (`tan(sweep/4)`), not chords; an arc of more than a half turn (a circle) is split into equal pieces of at most a half turn |
//! | [`LAYER_TRACK_BED`] | a circle profile's track bed: one open two-vertex `LWPOLYLINE` at `v = invert` between its ends on the intrados (empty for other profiles) |
//! | [`LAYER_BIM`] | one closed `LWPOLYLINE` per polyline of the BIM model's cut |
//! | [`LAYER_TERRAIN`] | one open `LWPOLYLINE` per polyline of the terrain cut (not clipped) |
//! | [`LAYER_TEXT`] | one `TEXT`: the drawing's title (station and plane) above the lining |
//!
//! Written with the `dxf` crate (ixmilia/dxf-rs), which emits the full R2000
//! structure CAD programs expect (header with `$INSUNITS` = metres, the nine
//! symbol tables, model and paper space blocks, the objects dictionary);
//! coordinates carry 12 decimals (picometres).

use crate::math::Point2;
use crate::profile::{Contour, Seg};
use std::f64::consts::PI;
use crate::svg::SectionLayers;
use crate::{Error, Result};
use dxf::entities::{Entity, EntityType, LwPolyline, ModelPoint, Text};
use dxf::enums::{AcadVersion, DrawingUnits, Units};
use dxf::tables::Layer;
use dxf::{Color, Drawing, LwPolylineVertex, Point};
use std::path::Path;

/// Layer of the scan points.
pub const LAYER_SCAN: &str = "SCAN";
/// Layer of the design intrados.
pub const LAYER_INTRADOS: &str = "DESIGN_INTRADOS";
/// Layer of the design extrados.
pub const LAYER_EXTRADOS: &str = "DESIGN_EXTRADOS";
/// Layer of a circle profile's track bed.
pub const LAYER_TRACK_BED: &str = "DESIGN_TRACK_BED";
/// Layer of the BIM model's cut.
pub const LAYER_BIM: &str = "BIM_CUT";
/// Layer of the terrain line.
pub const LAYER_TERRAIN: &str = "TERRAIN";
/// Layer of the title text.
pub const LAYER_TEXT: &str = "TEXT";

/// The layers with their AutoCAD colour index: scan green, intrados red,
/// extrados blue, track bed grey, BIM cut white/black, terrain brown, text
/// white/black.
const LAYERS: [(&str, u8); 7] = [
    (LAYER_SCAN, 3),
    (LAYER_INTRADOS, 1),
    (LAYER_EXTRADOS, 5),
    (LAYER_TRACK_BED, 8),
    (LAYER_BIM, 7),
    (LAYER_TERRAIN, 32),
    (LAYER_TEXT, 7),
];

/// Writes the section drawing `l` as DXF to `path`, atomically (module doc).
///
/// # Errors
/// A non-finite coordinate (named with its layer) or an I/O failure; nothing
/// is left behind.
pub fn write_section_dxf(path: &Path, l: &SectionLayers<'_>) -> Result<()> {
    let drawing = section_drawing(l)?;
    super::write_atomic(path, |w| drawing.save(w).map_err(|e| dxf_error(path, e)))
}

fn dxf_error(path: &Path, e: dxf::DxfError) -> Error {
    match e {
        dxf::DxfError::IoError(io) => Error::io(path, io),
        other => Error::parse(path, None, format!("DXF: {other}")),
    }
}

/// The DXF drawing of `l` (module doc).
///
/// # Errors
/// A non-finite coordinate, named with its layer.
pub fn section_drawing(l: &SectionLayers<'_>) -> Result<Drawing> {
    let mut d = Drawing::new();
    d.header.version = AcadVersion::R2000;
    d.header.default_drawing_units = Units::Meters;
    d.header.drawing_units = DrawingUnits::Metric;
    for (name, colour) in LAYERS {
        d.add_layer(Layer { name: name.into(), color: Color::from_index(colour), ..Default::default() });
    }
    let finite = |layer: &str, p: &Point2| {
        if p.x.is_finite() && p.y.is_finite() {
            Ok(())
        } else {
            Err(Error::invalid(format!("DXF layer {layer} point"), format!("({}, {})", p.x, p.y), "must be finite"))
        }
    };
    let add = |d: &mut Drawing, layer: &str, specific: EntityType| {
        let mut e = Entity::new(specific);
        e.common.layer = layer.into();
        d.add_entity(e);
    };
    for (p, _) in l.points {
        finite(LAYER_SCAN, p)?;
        add(&mut d, LAYER_SCAN, EntityType::ModelPoint(ModelPoint::new(Point::new(p.x, p.y, 0.0))));
    }
    for (layer, contour) in [(LAYER_INTRADOS, l.profile.intrados()), (LAYER_EXTRADOS, l.profile.extrados())] {
        let poly = contour_polyline(&contour);
        for v in &poly.vertices {
            finite(layer, &Point2::new(v.x, v.y))?;
        }
        add(&mut d, layer, EntityType::LwPolyline(poly));
    }
    if let Some((left, right)) = l.profile.track_bed() {
        add(&mut d, LAYER_TRACK_BED, EntityType::LwPolyline(polyline(&[left, right], false)));
    }
    for (layer, lines, closed) in [(LAYER_BIM, l.bim, true), (LAYER_TERRAIN, l.terrain, false)] {
        for line in lines {
            for p in line {
                finite(layer, p)?;
            }
            add(&mut d, layer, EntityType::LwPolyline(polyline(line, closed)));
        }
    }
    let extrados = l.profile.extrados().points(1e-3);
    let (top, left, span) = extrados.iter().fold((f64::MIN, f64::MIN, (f64::MAX, f64::MIN)), |(t, lft, (lo, hi)), q| {
        (t.max(q.y), lft.max(q.x), (lo.min(q.x), hi.max(q.x)))
    });
    let height = (0.03 * (span.1 - span.0)).max(0.05);
    let text = Text { location: Point::new(left, top + 2.0 * height, 0.0), text_height: height, value: l.title.to_string(), ..Default::default() };
    add(&mut d, LAYER_TEXT, EntityType::Text(text));
    Ok(d)
}

/// A closed contour as one closed LWPOLYLINE: a vertex at the start of each
/// piece, an arc's bulge `tan(sweep / 4)` on its start vertex (positive
/// counter-clockwise, the DXF convention). An arc sweeping more than a half
/// turn becomes `⌈|sweep| / π⌉` equal arcs (a bulge grows without bound as
/// the sweep nears a full turn; a circle is two half circles of bulge 1).
fn contour_polyline(c: &Contour) -> LwPolyline {
    let mut poly = LwPolyline::default();
    poly.set_is_closed(true);
    for s in &c.segments {
        let (pieces, bulge) = match *s {
            Seg::Line { .. } => (1, 0.0),
            Seg::Arc { sweep, .. } => {
                let n = (sweep.abs() / PI).ceil().max(1.0) as usize;
                (n, (sweep / n as f64 / 4.0).tan())
            }
        };
        for k in 0..pieces {
            let p = s.point_at(k as f64 / pieces as f64);
            poly.vertices.push(LwPolylineVertex { x: p.x, y: p.y, bulge, ..Default::default() });
        }
    }
    poly
}

fn polyline(points: &[Point2], closed: bool) -> LwPolyline {
    let mut poly = LwPolyline::default();
    poly.set_is_closed(closed);
    poly.vertices.extend(points.iter().map(|p| LwPolylineVertex { x: p.x, y: p.y, ..Default::default() }));
    poly
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::{ArchParams, CircleParams, Profile};

    #[test]
    fn template_contour_is_four_vertices_with_one_half_circle_bulge() {
        let p = ArchParams::PAPER;
        let poly = contour_polyline(&p.intrados());
        assert!(poly.is_closed());
        let a = p.inner_radius();
        let want = [(a, 0.0, 0.0), (a, p.wall_height, 1.0), (-a, p.wall_height, 0.0), (-a, 0.0, 0.0)];
        assert_eq!(poly.vertices.len(), 4);
        for (v, w) in poly.vertices.iter().zip(want) {
            assert!((v.x - w.0).abs() < 1e-12 && (v.y - w.1).abs() < 1e-12 && (v.bulge - w.2).abs() < 1e-12, "{v:?} vs {w:?}");
        }
    }

    #[test]
    fn a_circle_is_two_half_circle_bulges_and_its_track_bed_a_line() {
        let c = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.5, invert: Some(-1.5) };
        let poly = contour_polyline(&c.intrados());
        assert!(poly.is_closed());
        let want = [(0.0, 0.5 - 2.75, 1.0), (0.0, 0.5 + 2.75, 1.0)];
        assert_eq!(poly.vertices.len(), 2);
        for (v, w) in poly.vertices.iter().zip(want) {
            assert!((v.x - w.0).abs() < 1e-12 && (v.y - w.1).abs() < 1e-12 && (v.bulge - w.2).abs() < 1e-12, "{v:?} vs {w:?}");
        }
        let profile = Profile::Circle(c);
        let l = SectionLayers { profile: &profile, points: &[], band: 0.5, bim: &[], terrain: &[], title: "t", subtitle: &[] };
        let d = section_drawing(&l).unwrap();
        let beds: Vec<&LwPolyline> = d
            .entities()
            .filter(|e| e.common.layer == LAYER_TRACK_BED)
            .filter_map(|e| if let EntityType::LwPolyline(p) = &e.specific { Some(p) } else { None })
            .collect();
        assert_eq!(beds.len(), 1);
        let w = (2.75f64 * 2.75 - 2.0 * 2.0).sqrt();
        let xs: Vec<(f64, f64)> = beds[0].vertices.iter().map(|v| (v.x, v.y)).collect();
        assert!(!beds[0].is_closed() && xs.len() == 2);
        assert!((xs[0].0 - w).abs() < 1e-12 && (xs[1].0 + w).abs() < 1e-12 && xs.iter().all(|p| p.1 == -1.5), "{xs:?}");
    }

    #[test]
    fn non_finite_points_are_refused_with_their_layer() {
        let profile = Profile::Arch(ArchParams::PAPER);
        let pts = [(Point2::new(f64::NAN, 0.0), 0.0)];
        let l = SectionLayers { profile: &profile, points: &pts, band: 0.5, bim: &[], terrain: &[], title: "t", subtitle: &[] };
        let e = section_drawing(&l).unwrap_err().to_string();
        assert!(e.contains("SCAN"), "{e}");
    }
}
