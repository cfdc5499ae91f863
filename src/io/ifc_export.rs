//! The swept BIM lining out as an IFC 4.3 file (`IFC4X3_ADD2`, STEP Part 21):
//! one element per lining unit with closed triangulated geometry and its
//! station range and profile parameters, the centreline as an `IfcAlignment`,
//! inside a project, site and facility.
//!
//! # Why a writer of our own
//! No crate fits (checked with `cargo info`, December 2026): `ifc_rs`
//! 0.1.0-alpha.9 is an alpha of building entities (walls, doors, storeys)
//! without `IfcAlignment`, `IfcFacility` or `IfcTriangulatedFaceSet`;
//! `openbim-ifc` 0.39 and its `ifc-*` crates are AGPL-3.0 (this crate is
//! MIT/Apache-2.0) and need Rust 1.99 (ours: 1.80); `iso-10303` 0.5 generates
//! STEP *reader* code. A Part 21 writer for the few entities below is small:
//! the private `part21` module holds it, with its encoding rules and tests.
//!
//! # What is written
//! Every instance is numbered in dependency order, so the same model gives
//! the same `#n` and (hashed from the model) the same GlobalIds every time.
//! - Units (metre, square and cubic metre, radian), one 3D `Model`
//!   `IfcGeometricRepresentationContext` with `Body` and `Axis`
//!   sub-contexts, and the `IfcProject`. No `IfcOwnerHistory`: it is optional
//!   in IFC 4.3 and would only carry made-up person and organisation data.
//! - **Spatial structure** `IfcProject → IfcSite → IfcFacility` (ObjectType
//!   `TUNNEL`). IFC4X3_ADD2 has no `IfcTunnel` (tunnels are IFC 4.4 work);
//!   `IfcFacility` is the instantiable supertype of `IfcBridge`, `IfcRoad`,
//!   `IfcRailway`…, meant for facilities none of them describes, and the
//!   tunnel *is* the facility (not a part of one, which `IfcFacilityPart`
//!   would say).
//! - **Georeferencing**: the elements' geometry is stored relative to the
//!   alignment's local origin (its first point), and that origin is the
//!   location of the site's placement (LoGeoRef 30), so coordinates of
//!   x ≈ 500 000 m keep every digit and IfcOpenShell's world coordinates are
//!   the input's own. No `IfcMapConversion` is invented for piles, which carry
//!   no CRS.
//! - **Centreline**: an `IfcAlignment` aggregated by the project and
//!   referenced in the facility, placed at the project origin as IFC 4.3
//!   alignments are (readers such as `io::ifc` take its coordinates as world
//!   coordinates, which they are), represented (`Axis`, `Curve3D`) by an
//!   `IfcIndexedPolyCurve` through the centreline within
//!   [`IfcOptions::axis_tolerance`] (default 0.1 mm; vertices from
//!   [`design::polyline`], which bounds the chord error through each piece's
//!   turning). Its start and end stations are in a `Tunnelscan_Alignment`
//!   property set.
//!   When the centreline came from a design file ([`Layout`]), the alignment
//!   also carries its **layout**: an `IfcAlignmentHorizontal` and (when there
//!   is a vertical layout) an `IfcAlignmentVertical` nested in it, each nesting
//!   one `IfcAlignmentSegment` per design segment with its
//!   `IfcAlignmentHorizontalSegment` (LINE, CIRCULARARC, CLOTHOID; start point,
//!   direction, signed radii + left with 0 for straight, length) or
//!   `IfcAlignmentVerticalSegment` (CONSTANTGRADIENT, PARABOLICARC,
//!   CIRCULARARC; distance along from the start station, horizontal length,
//!   height, grades, signed radius + sag), each layout closed by the
//!   zero-length segment IFC 4.3 requires, and an `IfcReferent` (STATION)
//!   with `Pset_Stationing.Station` = the start station. The geometric
//!   `IfcGradientCurve` of the layout is not written; the polyline axis
//!   stands for it.
//! - **Lining units** as `IfcBuiltElement`, ObjectType `TunnelLiningUnit`,
//!   Tag the unit index. IFC4X3_ADD2 has no lining class: `IfcCovering`'s
//!   types are finishes (cladding, ceiling…), `IfcCourse` is a pavement,
//!   ballast or armour layer, `IfcPlate` a thin planar part and `IfcWall` a
//!   vertical one, while a cast lining unit is a structural ring of walls,
//!   arch and invert; `IfcBuiltElement` is the instantiable generic built
//!   element IFC 4.3 provides for exactly that case, typed by ObjectType.
//!   Each unit's placement (relative to the facility) is its front section's
//!   frame: origin `C(start)`, local z the tangent, local x the lateral axis
//!   `u` (left), so local y is the section's `v` (up) and the front ring's
//!   vertices are the profile's `(u, v, 0)`. Its body is one closed
//!   `IfcTriangulatedFaceSet` (the unit's own mesh, outward-facing).
//!   Property set `Tunnelscan_LiningUnit`: `UnitIndex`, `StationStart`,
//!   `StationEnd`, `ProfileKind`, the profile parameters at the front
//!   section (`WallHeight`, `ArchRadius`, `RoadWidth`, `LiningThickness` for
//!   the template; `VertexCount`, `LiningThickness` for a drawn profile) and
//!   `LiningArea`. The units are contained in the facility and positioned by
//!   the alignment (`IfcRelPositions`).
//! - **Segment rings** (a shield tunnel's [`SegmentModel`], instead of the
//!   units): each ring an `IfcElementAssembly` (ObjectType `SegmentRing`,
//!   PredefinedType USERDEFINED, AssemblyPlace SITE, Name `Ring 12`, Tag the
//!   ring number) aggregating (`IfcRelAggregates`) one `IfcBuiltElement` per
//!   segment (ObjectType `TunnelLiningSegment`, Name `Ring 12 segment 3`,
//!   Tag `12.3`). Why these: IFC4X3_ADD2 has no tunnel classes (`IfcTunnel`,
//!   `IfcTunnelPart` and a segment class are IFC 4.4 work); `IfcTunnelPart`'s
//!   stand-in `IfcFacilityPart` is a *spatial* zone, not a physical element
//!   that has a volume; `IfcCourse` is a pavement, ballast or armour layer and
//!   `IfcPlate` a thin planar part, which a thick curved precast segment is
//!   not; `IfcElementAssembly` is IFC 4.3's element "assembled from a set of
//!   elements", which a ring built of its segments in the shield's tail is,
//!   and its parts stay real elements with their own geometry and
//!   properties, so a reader can select a ring or one segment of it. The
//!   rings are contained in the facility and positioned by the alignment; a
//!   ring's placement is its start face's frame (as a unit's), each segment
//!   placed in its ring's placement, its body one closed
//!   `IfcTriangulatedFaceSet` in those coordinates. Property sets
//!   `Tunnelscan_SegmentRing` (`RingNumber`, `StationStart`, `StationEnd`,
//!   `KeyRotation`, `SegmentCount`, `Radius`, `LiningThickness`,
//!   `CentreHeight`) and `Tunnelscan_RingSegment` (`RingNumber`,
//!   `SegmentNumber`, `StationStart`, `StationEnd`, `JointAngleStart`,
//!   `JointAngleEnd`: the crown-based angles of its joints, radians as the
//!   file's plane-angle unit, from the crown towards the section's `+u`).

mod part21;

use crate::alignment::{Alignment, Plane};
use crate::alignment::design::{self, HorizontalKind, Layout, VerticalKind};
use crate::math::{Point3, Real, Vector3};
use crate::model::segments::{SegmentModel, SegmentSolid};
use crate::model::{Model, Unit};
use crate::profile::{Profile, ProfileTable};
use crate::{Error, Result};
use part21::{global_id, stable_id, Header, Ref, Value, Writer};
use std::io::Write;
use std::path::Path;

/// Options of [`write_ifc`].
#[derive(Debug, Clone, PartialEq)]
pub struct IfcOptions {
    /// Project name (also the facility's long name).
    pub project_name: String,
    /// Largest distance of the alignment polyline from the Hermite curve,
    /// metres (default 0.1 mm).
    pub axis_tolerance: Real,
}

impl Default for IfcOptions {
    fn default() -> Self {
        IfcOptions { project_name: "Tunnel".into(), axis_tolerance: 1e-4 }
    }
}

/// True if `path` names an IFC file (extension `.ifc`, any case).
pub fn is_ifc_path(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ifc"))
}

/// The lining an export holds (module doc).
#[derive(Debug, Clone, Copy)]
pub enum Lining<'a> {
    /// The swept units and the profiles they were swept with.
    Units(&'a Model, &'a ProfileTable),
    /// A shield tunnel's segment rings.
    Segments(&'a SegmentModel),
}

impl Lining<'_> {
    fn mesh(&self) -> &crate::mesh::TriMesh {
        match self {
            Lining::Units(m, _) => &m.mesh,
            Lining::Segments(m) => &m.mesh,
        }
    }

    fn count(&self) -> usize {
        match self {
            Lining::Units(m, _) => m.units.len(),
            Lining::Segments(m) => m.segments.len(),
        }
    }
}

/// Writes `lining` (swept along `alignment`) as IFC 4.3 to `path`,
/// atomically (module doc for the content). `layout` is the design layout
/// `alignment` was built from, if any.
///
/// # Errors
/// An empty model, an invalid tolerance, a station outside the alignment,
/// a non-finite coordinate, or an I/O failure; nothing is left behind.
pub fn write_ifc(path: &Path, lining: Lining<'_>, alignment: &Alignment, layout: Option<&Layout>, opts: &IfcOptions) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let text = ifc_text(&name, lining, alignment, layout, opts)?;
    super::write_atomic(path, |w| w.write_all(text.as_bytes()).map_err(|e| Error::io(path, e)))
}

/// The IFC exchange structure of the model (file name `file_name` in the
/// header).
///
/// # Errors
/// As [`write_ifc`], without the I/O.
pub fn ifc_text(file_name: &str, lining: Lining<'_>, alignment: &Alignment, layout: Option<&Layout>, opts: &IfcOptions) -> Result<String> {
    if lining.count() == 0 {
        let what = match lining {
            Lining::Units(..) => ("0 units", "an IFC export needs at least one lining unit"),
            Lining::Segments(_) => ("0 segments", "an IFC export needs at least one ring segment"),
        };
        return Err(Error::invalid("model", what.0, what.1));
    }
    if !(opts.axis_tolerance.is_finite() && opts.axis_tolerance > 0.0) {
        return Err(Error::invalid("axis_tolerance", opts.axis_tolerance, "must be > 0 metres"));
    }
    let origin = alignment.origin();
    let seed = model_seed(lining.count(), lining.mesh(), &origin);
    let mut ifc = Ifc { w: Writer::new(), seed };
    let w = &mut ifc;

    // Units, contexts, project.
    let zero = w.add("IFCCARTESIANPOINT", vec![Value::reals(&[0.0, 0.0, 0.0])])?;
    let identity = w.add("IFCAXIS2PLACEMENT3D", vec![zero.into(), Value::Unset, Value::Unset])?;
    let context = w.add(
        "IFCGEOMETRICREPRESENTATIONCONTEXT",
        vec![Value::Unset, Value::str("Model"), Value::Int(3), Value::Real(1e-5), identity.into(), Value::Unset],
    )?;
    let sub = |w: &mut Ifc, id: &str| {
        w.add(
            "IFCGEOMETRICREPRESENTATIONSUBCONTEXT",
            vec![Value::str(id), Value::str("Model"), Value::Derived, Value::Derived, Value::Derived, Value::Derived, context.into(), Value::Unset, Value::Enum("MODEL_VIEW"), Value::Unset],
        )
    };
    let body_ctx = sub(w, "Body")?;
    let axis_ctx = sub(w, "Axis")?;
    let mut units = Vec::new();
    for (ty, unit) in [("LENGTHUNIT", "METRE"), ("AREAUNIT", "SQUARE_METRE"), ("VOLUMEUNIT", "CUBIC_METRE"), ("PLANEANGLEUNIT", "RADIAN")] {
        units.push(w.add("IFCSIUNIT", vec![Value::Derived, Value::Enum(ty), Value::Unset, Value::Enum(unit)])?);
    }
    let unit_assignment = w.add("IFCUNITASSIGNMENT", vec![Value::refs(&units)])?;
    let project = w.rooted(
        "IFCPROJECT",
        "project",
        &opts.project_name,
        None,
        vec![Value::Unset, Value::Unset, Value::Unset, Value::refs(&[context]), unit_assignment.into()],
    )?;

    // Site at the local origin, the facility relative to it, the alignment at
    // the project origin.
    let site_point = w.add("IFCCARTESIANPOINT", vec![Value::reals(&[origin.x, origin.y, origin.z])])?;
    let site_axes = w.add("IFCAXIS2PLACEMENT3D", vec![site_point.into(), Value::Unset, Value::Unset])?;
    let site_placement = w.add("IFCLOCALPLACEMENT", vec![Value::Unset, site_axes.into()])?;
    let site = w.rooted(
        "IFCSITE",
        "site",
        "Site",
        Some("local origin of the model: the centreline's first point"),
        vec![Value::Unset, site_placement.into(), Value::Unset, Value::Unset, Value::Enum("ELEMENT"), Value::Unset, Value::Unset, Value::Unset, Value::Unset, Value::Unset],
    )?;
    let facility_placement = w.add("IFCLOCALPLACEMENT", vec![site_placement.into(), identity.into()])?;
    let facility = w.rooted(
        "IFCFACILITY",
        "facility",
        "Tunnel",
        None,
        vec![Value::str("TUNNEL"), facility_placement.into(), Value::Unset, Value::str(&opts.project_name), Value::Enum("ELEMENT")],
    )?;
    let alignment_ref = write_alignment(w, alignment, identity, axis_ctx, opts.axis_tolerance)?;
    if let Some(layout) = layout {
        write_layout(w, layout, alignment_ref)?;
    }

    // Lining units, or the segment rings.
    let mut elements = Vec::with_capacity(lining.count());
    match lining {
        Lining::Units(model, profiles) => {
            for unit in &model.units {
                elements.push(write_unit(w, model, unit, alignment, profiles, &origin, facility_placement, body_ctx)?);
            }
        }
        Lining::Segments(model) => {
            for ring in model.segments.chunk_by(|a, b| a.ring == b.ring) {
                elements.push(write_ring(w, model, ring, alignment, &origin, (facility_placement, identity), body_ctx)?);
            }
        }
    }

    // Relationships.
    w.rel("IFCRELAGGREGATES", "aggregates/project", vec![project.into(), Value::refs(&[site, alignment_ref])])?;
    w.rel("IFCRELAGGREGATES", "aggregates/site", vec![site.into(), Value::refs(&[facility])])?;
    w.rel("IFCRELREFERENCEDINSPATIALSTRUCTURE", "references/facility", vec![Value::refs(&[alignment_ref]), facility.into()])?;
    w.rel("IFCRELCONTAINEDINSPATIALSTRUCTURE", "contains/facility", vec![Value::refs(&elements), facility.into()])?;
    w.rel("IFCRELPOSITIONS", "positions/alignment", vec![alignment_ref.into(), Value::refs(&elements)])?;

    let Ifc { w: writer, .. } = ifc;
    let stamp = time_stamp();
    Ok(writer.finish(&Header {
        description: "ViewDefinition [ReferenceView]",
        name: file_name,
        time_stamp: &stamp,
        author: "",
        organization: "",
        preprocessor: concat!("tunnelscan ", env!("CARGO_PKG_VERSION")),
        originating_system: concat!("tunnelscan ", env!("CARGO_PKG_VERSION")),
        schema: "IFC4X3_ADD2",
    }))
}

/// The DATA section and the seed of its GlobalIds.
struct Ifc {
    w: Writer,
    seed: u64,
}

impl Ifc {
    fn add(&mut self, name: &str, attrs: Vec<Value>) -> Result<Ref> {
        self.w.add(name, &attrs)
    }

    /// The GlobalId of the rooted instance called `key` in this model.
    fn guid(&self, key: &str) -> Value {
        Value::Str(global_id(stable_id(self.seed, key)))
    }

    /// An `IfcRoot` subtype: GlobalId, no owner history, Name, Description,
    /// then `rest`.
    fn rooted(&mut self, entity: &str, key: &str, name: &str, description: Option<&str>, rest: Vec<Value>) -> Result<Ref> {
        let mut attrs = vec![self.guid(key), Value::Unset, Value::str(name), description.map_or(Value::Unset, Value::str)];
        attrs.extend(rest);
        self.add(entity, attrs)
    }

    /// An unnamed relationship: GlobalId, no owner history, no name or
    /// description, then `rest`.
    fn rel(&mut self, entity: &str, key: &str, rest: Vec<Value>) -> Result<Ref> {
        let mut attrs = vec![self.guid(key), Value::Unset, Value::Unset, Value::Unset];
        attrs.extend(rest);
        self.add(entity, attrs)
    }

    /// An `IfcAlignmentSegment` named `label` (may be empty) with its design
    /// parameters.
    fn segment(&mut self, key: &str, label: &str, params: Ref) -> Result<Ref> {
        let name = if label.is_empty() { Value::Unset } else { Value::str(label) };
        let attrs = vec![self.guid(key), Value::Unset, name, Value::Unset, Value::Unset, Value::Unset, Value::Unset, params.into()];
        self.add("IFCALIGNMENTSEGMENT", attrs)
    }

    /// A property set on `objects` with `(name, typed value)` properties.
    fn pset(&mut self, key: &str, name: &str, objects: &[Ref], props: Vec<(&str, Value)>) -> Result<()> {
        let mut refs = Vec::with_capacity(props.len());
        for (n, v) in props {
            refs.push(self.add("IFCPROPERTYSINGLEVALUE", vec![Value::str(n), Value::Unset, v, Value::Unset])?);
        }
        let set = self.rooted("IFCPROPERTYSET", &format!("{key}/pset"), name, None, vec![Value::refs(&refs)])?;
        self.rel("IFCRELDEFINESBYPROPERTIES", &format!("{key}/defines"), vec![Value::refs(objects), set.into()])?;
        Ok(())
    }
}

/// GlobalId seed: a hash of the model's size (`count` elements), local
/// origin and first and last vertices, so different models get different ids
/// and one model the same.
fn model_seed(count: usize, mesh: &crate::mesh::TriMesh, origin: &Point3) -> u64 {
    let mut h = part21::splitmix(count as u64 ^ ((mesh.vertices.len() as u64) << 32));
    let first = mesh.vertices.first().copied().unwrap_or(*origin);
    let last = mesh.vertices.last().copied().unwrap_or(*origin);
    for c in origin.iter().chain(first.iter()).chain(last.iter()) {
        h = part21::splitmix(h ^ c.to_bits());
    }
    h
}

fn length(v: Real) -> Value {
    Value::typed("IFCLENGTHMEASURE", Value::Real(v))
}

fn positive_length(v: Real) -> Value {
    Value::typed("IFCPOSITIVELENGTHMEASURE", Value::Real(v))
}

/// The centreline as an `IfcAlignment` at the project origin with its
/// polyline axis (module doc). `identity` is the shared axis placement at the
/// origin.
fn write_alignment(w: &mut Ifc, alignment: &Alignment, identity: Ref, axis_ctx: Ref, tolerance: Real) -> Result<Ref> {
    let points = design::polyline(alignment, tolerance)?;
    let coords = Value::List(points.iter().map(|(_, p)| Value::reals(&[p.x, p.y, p.z])).collect());
    let list = w.add("IFCCARTESIANPOINTLIST3D", vec![coords, Value::Unset])?;
    let curve = w.add("IFCINDEXEDPOLYCURVE", vec![list.into(), Value::Unset, Value::Bool(false)])?;
    let rep = w.add("IFCSHAPEREPRESENTATION", vec![axis_ctx.into(), Value::str("Axis"), Value::str("Curve3D"), Value::refs(&[curve])])?;
    let shape = w.add("IFCPRODUCTDEFINITIONSHAPE", vec![Value::Unset, Value::Unset, Value::refs(&[rep])])?;
    let placement = w.add("IFCLOCALPLACEMENT", vec![Value::Unset, identity.into()])?;
    let a = w.rooted(
        "IFCALIGNMENT",
        "alignment",
        "Centreline",
        Some("tunnel road centreline, its axis as a polyline"),
        vec![Value::Unset, placement.into(), shape.into(), Value::Enum("NOTDEFINED")],
    )?;
    w.pset(
        "alignment",
        "Tunnelscan_Alignment",
        &[a],
        vec![
            ("StationStart", length(alignment.start())),
            ("StationEnd", length(alignment.end())),
            ("AxisTolerance", positive_length(tolerance)),
        ],
    )?;
    Ok(a)
}

/// An IFC radius of curvature: signed, 0 for straight.
fn ifc_radius(r: Real) -> Value {
    Value::Real(if r.is_finite() { r } else { 0.0 })
}

/// The design layout nested in the alignment (module doc): horizontal and
/// vertical layouts with their segments, and the start station's referent.
fn write_layout(w: &mut Ifc, layout: &Layout, alignment: Ref) -> Result<()> {
    let mut segments = Vec::with_capacity(layout.horizontal().len() + 1);
    let horizontal_params = |w: &mut Ifc, start: [Real; 2], dir: Real, r0: Real, r1: Real, len: Real, kind: &'static str| -> Result<Ref> {
        let p = w.add("IFCCARTESIANPOINT", vec![Value::reals(&start)])?;
        w.add(
            "IFCALIGNMENTHORIZONTALSEGMENT",
            vec![Value::Unset, Value::Unset, p.into(), Value::Real(dir), ifc_radius(r0), ifc_radius(r1), Value::Real(len), Value::Unset, Value::Enum(kind)],
        )
    };
    for (i, h) in layout.horizontal().iter().enumerate() {
        let kind = match h.kind {
            HorizontalKind::Line => "LINE",
            HorizontalKind::CircularArc => "CIRCULARARC",
            HorizontalKind::Clothoid => "CLOTHOID",
        };
        let params = horizontal_params(w, h.start, h.direction, h.start_radius, h.end_radius, h.length, kind)?;
        segments.push(w.segment(&format!("horizontal/{i}"), &h.label, params)?);
    }
    let end = layout.plan(layout.end_station())?;
    let params = horizontal_params(w, [end.x, end.y], end.direction, Real::INFINITY, Real::INFINITY, 0.0, "LINE")?;
    segments.push(w.segment("horizontal/end", "", params)?);
    let horizontal = w.rooted("IFCALIGNMENTHORIZONTAL", "horizontal", "Horizontal", None, vec![Value::Unset, Value::Unset, Value::Unset])?;
    w.rel("IFCRELNESTS", "nests/horizontal", vec![horizontal.into(), Value::refs(&segments)])?;
    let mut layouts = vec![horizontal];

    if let Some(last) = layout.vertical().last() {
        let s0 = layout.start_station();
        let mut segments = Vec::with_capacity(layout.vertical().len() + 1);
        let vertical_params = |w: &mut Ifc, along: Real, len: Real, z: Real, g0: Real, g1: Real, r: Option<Real>, kind: &'static str| {
            w.add(
                "IFCALIGNMENTVERTICALSEGMENT",
                vec![
                    Value::Unset,
                    Value::Unset,
                    Value::Real(along),
                    Value::Real(len),
                    Value::Real(z),
                    Value::Real(g0),
                    Value::Real(g1),
                    r.map_or(Value::Unset, Value::Real),
                    Value::Enum(kind),
                ],
            )
        };
        for (i, v) in layout.vertical().iter().enumerate() {
            let (kind, radius) = match v.kind {
                VerticalKind::ConstantGradient => ("CONSTANTGRADIENT", None),
                VerticalKind::ParabolicArc => ("PARABOLICARC", Some(v.radius)),
                VerticalKind::CircularArc => ("CIRCULARARC", Some(v.radius)),
            };
            let params =
                vertical_params(w, v.start_station - s0, v.length, v.start_height, v.start_gradient, v.end_gradient(), radius, kind)?;
            segments.push(w.segment(&format!("vertical/{i}"), &v.label, params)?);
        }
        let end = last.eval(last.length);
        let params = vertical_params(w, last.end_station() - s0, 0.0, end.height, end.gradient, end.gradient, None, "CONSTANTGRADIENT")?;
        segments.push(w.segment("vertical/end", "", params)?);
        let vertical = w.rooted("IFCALIGNMENTVERTICAL", "vertical", "Vertical", None, vec![Value::Unset, Value::Unset, Value::Unset])?;
        w.rel("IFCRELNESTS", "nests/vertical", vec![vertical.into(), Value::refs(&segments)])?;
        layouts.push(vertical);
    }
    w.rel("IFCRELNESTS", "nests/layouts", vec![alignment.into(), Value::refs(&layouts)])?;
    let referent = w.rooted(
        "IFCREFERENT",
        "referent/start",
        "Start station",
        None,
        vec![Value::Unset, Value::Unset, Value::Unset, Value::Enum("STATION")],
    )?;
    w.pset("referent/start", "Pset_Stationing", &[referent], vec![("Station", length(layout.start_station()))])?;
    w.rel("IFCRELNESTS", "nests/referents", vec![alignment.into(), Value::refs(&[referent])])?;
    Ok(())
}

/// The local placement of the section frame at `station` relative to
/// `relative_to`, and the frame.
fn frame_placement(w: &mut Ifc, alignment: &Alignment, station: Real, origin: &Point3, relative_to: Ref) -> Result<(Ref, crate::alignment::Frame)> {
    let frame = alignment.frame(station, Plane::Normal)?;
    let (x, z) = (frame.lateral, frame.tangent);
    let o = frame.origin;
    let loc = w.add("IFCCARTESIANPOINT", vec![Value::reals(&[o.x - origin.x, o.y - origin.y, o.z - origin.z])])?;
    let axis = w.add("IFCDIRECTION", vec![Value::reals(&[z.x, z.y, z.z])])?;
    let ref_dir = w.add("IFCDIRECTION", vec![Value::reals(&[x.x, x.y, x.z])])?;
    let axes = w.add("IFCAXIS2PLACEMENT3D", vec![loc.into(), axis.into(), ref_dir.into()])?;
    Ok((w.add("IFCLOCALPLACEMENT", vec![relative_to.into(), axes.into()])?, frame))
}

/// The body of `mesh` (world coordinates) as one closed
/// `IfcTriangulatedFaceSet` in `frame`'s coordinates `(u, v, t)`.
fn body(w: &mut Ifc, mesh: &crate::mesh::TriMesh, frame: &crate::alignment::Frame, body_ctx: Ref) -> Result<Ref> {
    let (x, y, z, o) = (frame.lateral, frame.up, frame.tangent, frame.origin);
    let local = |p: &Point3| -> [Real; 3] {
        let d: Vector3 = p - o;
        [d.dot(&x), d.dot(&y), d.dot(&z)]
    };
    let coords = Value::List(mesh.vertices.iter().map(|p| Value::reals(&local(p))).collect());
    let list = w.add("IFCCARTESIANPOINTLIST3D", vec![coords, Value::Unset])?;
    let index = Value::List(
        mesh.triangles.iter().map(|t| Value::List(t.iter().map(|&k| Value::Int(i64::from(k) + 1)).collect())).collect(),
    );
    let faces = w.add("IFCTRIANGULATEDFACESET", vec![list.into(), Value::Unset, Value::Bool(true), index, Value::Unset])?;
    let rep = w.add("IFCSHAPEREPRESENTATION", vec![body_ctx.into(), Value::str("Body"), Value::str("Tessellation"), Value::refs(&[faces])])?;
    w.add("IFCPRODUCTDEFINITIONSHAPE", vec![Value::Unset, Value::Unset, Value::refs(&[rep])])
}

/// One segment ring (module doc): the assembly in its start face's frame,
/// its segments' elements aggregated by it, their property sets.
/// `placements` are the facility's placement and the shared axis placement
/// at the origin.
fn write_ring(
    w: &mut Ifc,
    model: &SegmentModel,
    segments: &[SegmentSolid],
    alignment: &Alignment,
    origin: &Point3,
    (facility_placement, identity): (Ref, Ref),
    body_ctx: Ref,
) -> Result<Ref> {
    let Some(first) = segments.first() else {
        return Err(Error::invalid("model", "a ring without segments", "every ring needs at least one segment"));
    };
    let (placement, frame) = frame_placement(w, alignment, first.start, origin, facility_placement)?;
    let key = format!("ring/{}", first.ring);
    let ring = w.rooted(
        "IFCELEMENTASSEMBLY",
        &key,
        &format!("Ring {}", first.ring),
        Some(&format!("stations {} .. {}", first.start, first.end)),
        vec![Value::str("SegmentRing"), placement.into(), Value::Unset, Value::str(first.ring.to_string()), Value::Enum("SITE"), Value::Enum("USERDEFINED")],
    )?;
    let mut parts = Vec::with_capacity(segments.len());
    for s in segments {
        let shape = body(w, &model.segment_mesh(s), &frame, body_ctx)?;
        let local = w.add("IFCLOCALPLACEMENT", vec![placement.into(), identity.into()])?;
        let part_key = format!("{key}/segment/{}", s.segment);
        let part = w.rooted(
            "IFCBUILTELEMENT",
            &part_key,
            &format!("Ring {} segment {}", s.ring, s.segment),
            Some(&format!("stations {} .. {}, joints at {} .. {} degrees", s.start, s.end, s.from_deg, s.to_deg)),
            vec![Value::str("TunnelLiningSegment"), local.into(), shape.into(), Value::str(format!("{}.{}", s.ring, s.segment))],
        )?;
        let angle = |deg: Real| Value::typed("IFCPLANEANGLEMEASURE", Value::Real(deg.to_radians()));
        w.pset(
            &part_key,
            "Tunnelscan_RingSegment",
            &[part],
            vec![
                ("RingNumber", Value::typed("IFCINTEGER", Value::Int(s.ring))),
                ("SegmentNumber", Value::typed("IFCINTEGER", Value::Int(i64::from(s.segment)))),
                ("StationStart", length(s.start)),
                ("StationEnd", length(s.end)),
                ("JointAngleStart", angle(s.from_deg)),
                ("JointAngleEnd", angle(s.to_deg)),
            ],
        )?;
        parts.push(part);
    }
    w.rel("IFCRELAGGREGATES", &format!("aggregates/{key}"), vec![ring.into(), Value::refs(&parts)])?;
    let c = &first.circle;
    w.pset(
        &key,
        "Tunnelscan_SegmentRing",
        &[ring],
        vec![
            ("RingNumber", Value::typed("IFCINTEGER", Value::Int(first.ring))),
            ("StationStart", length(first.start)),
            ("StationEnd", length(first.end)),
            ("KeyRotation", Value::typed("IFCPLANEANGLEMEASURE", Value::Real(first.key_deg.to_radians()))),
            ("SegmentCount", Value::typed("IFCINTEGER", Value::Int(segments.len() as i64))),
            ("Radius", positive_length(c.radius)),
            ("LiningThickness", positive_length(c.lining_thickness)),
            ("CentreHeight", length(c.centre_height)),
        ],
    )?;
    Ok(ring)
}

/// One lining unit: placement in its front frame, closed face set, property set.
#[allow(clippy::too_many_arguments)]
fn write_unit(
    w: &mut Ifc,
    model: &Model,
    unit: &Unit,
    alignment: &Alignment,
    profiles: &ProfileTable,
    origin: &Point3,
    facility_placement: Ref,
    body_ctx: Ref,
) -> Result<Ref> {
    let (placement, frame) = frame_placement(w, alignment, unit.start, origin, facility_placement)?;
    let shape = body(w, &model.unit_mesh(unit), &frame, body_ctx)?;
    let key = format!("unit/{}", unit.index);
    let element = w.rooted(
        "IFCBUILTELEMENT",
        &key,
        &format!("Lining unit {}", unit.index),
        Some(&format!("stations {} .. {}", unit.start, unit.end)),
        vec![Value::str("TunnelLiningUnit"), placement.into(), shape.into(), Value::str(unit.index.to_string())],
    )?;
    let profile = profiles.at(unit.start);
    let mut props = vec![
        ("UnitIndex", Value::typed("IFCINTEGER", Value::Int(unit.index as i64))),
        ("StationStart", length(unit.start)),
        ("StationEnd", length(unit.end)),
    ];
    match &profile {
        Profile::Arch(p) => props.extend([
            ("ProfileKind", Value::typed("IFCLABEL", Value::str("StraightWallArch"))),
            ("WallHeight", length(p.wall_height)),
            ("ArchRadius", positive_length(p.arch_radius)),
            ("RoadWidth", positive_length(p.road_width)),
            ("LiningThickness", positive_length(p.lining_thickness)),
        ]),
        Profile::Polyline(p) => props.extend([
            ("ProfileKind", Value::typed("IFCLABEL", Value::str("Polyline"))),
            ("VertexCount", Value::typed("IFCINTEGER", Value::Int(p.intrados_vertices().len() as i64))),
            ("LiningThickness", positive_length(p.thickness())),
        ]),
        Profile::Circle(p) => {
            props.extend([
                ("ProfileKind", Value::typed("IFCLABEL", Value::str("Circle"))),
                ("Radius", positive_length(p.radius)),
                ("LiningThickness", positive_length(p.lining_thickness)),
                ("CentreHeight", length(p.centre_height)),
            ]);
            if let Some(i) = p.invert {
                props.push(("TrackBedHeight", length(i)));
            }
        }
    }
    props.push(("LiningArea", Value::typed("IFCAREAMEASURE", Value::Real(profile.lining_area()))));
    w.pset(&key, "Tunnelscan_LiningUnit", &[element], props)?;
    Ok(element)
}

/// The current UTC time as ISO 8601 `YYYY-MM-DDThh:mm:ss` (days to civil date
/// by H. Hinnant's `civil_from_days`).
fn time_stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alignment::Pile;
    use crate::model::{sweep, SweepOptions};
    use crate::profile::ArchParams;

    fn curved() -> Alignment {
        let piles = (0..=6)
            .map(|k| {
                let s = 20.0 * k as Real;
                let th = s / 150.0;
                Pile { station: s, point: Point3::new(500_000.0 + 150.0 * th.sin(), 4_000_000.0 + 150.0 * (1.0 - th.cos()), 300.0 + 0.02 * s) }
            })
            .collect();
        Alignment::new(piles).unwrap()
    }

    #[test]
    fn export_names_every_unit_and_refuses_empty_models() {
        let a = curved();
        let table = ProfileTable::constant(Profile::Arch(ArchParams::PAPER));
        let m = sweep(&a, &table, &SweepOptions::default()).unwrap();
        let text = ifc_text("t.ifc", Lining::Units(&m, &table), &a, None, &IfcOptions::default()).unwrap();
        assert_eq!(text.matches("=IFCBUILTELEMENT(").count(), m.units.len());
        assert_eq!(text.matches("=IFCALIGNMENT(").count(), 1);
        assert!(text.contains("FILE_SCHEMA(('IFC4X3_ADD2'));"));
        let again = ifc_text("t.ifc", Lining::Units(&m, &table), &a, None, &IfcOptions::default()).unwrap();
        let data = |t: &str| t.split_once("DATA;").unwrap().1.to_string();
        assert_eq!(data(&text), data(&again), "ids and GlobalIds are stable");
        let empty = Model { units: Vec::new(), ..m };
        assert!(ifc_text("t.ifc", Lining::Units(&empty, &table), &a, None, &IfcOptions::default()).unwrap_err().to_string().contains("model"));
    }

    #[test]
    fn time_stamp_is_iso_8601() {
        let t = time_stamp();
        assert_eq!(t.len(), 19);
        assert!(t.starts_with("20") && &t[10..11] == "T", "{t}");
    }
}
