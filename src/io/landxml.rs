//! LandXML 1.2 alignments (also the Inframodel dialect; elements are matched
//! by local name, whatever the namespace): each `Alignments/Alignment` with its
//! `CoordGeom` (`Line`, `Curve`, `Spiral`) and `staStart`, and the first
//! `Profile/ProfAlign` (`PVI`, `ParaCurve`, `CircCurve`), into a [`Layout`].
//!
//! - Points are written **northing before easting** (`<Start>N E</Start>`):
//!   tunnelscan's `x` is the easting, `y` the northing.
//! - Lengths are in `Units/*/@linearUnit` (`meter`, `millimeter`,
//!   `centimeter`, `kilometer`, `foot` = 0.3048 m, `USSurveyFoot` =
//!   1200/3937 m, `inch`, `mile`) and converted to metres; the angular units
//!   (`radians`, `grads`, `decimal degrees`, `decimal dd.mm.ss`) are read,
//!   checked and reported. Directions are taken from the points, not from the
//!   redundant `dir`/`dirStart` attributes (whose zero and sense differ
//!   between writers): a line from `Start` to `End`; an arc's start direction
//!   perpendicular to `Start − Center`, its radius `radius` (or
//!   `|Start − Center|`), its length `length` (or radius × central angle); a
//!   spiral's start direction the one that takes the clothoid of `length`,
//!   `radiusStart`, `radiusEnd` (`INF` = straight) from `Start` to `End`.
//!   `rot="cw"` turns right (negative radius), `ccw` left.
//! - Only clothoids are supported among spirals (`spiType`, default
//!   clothoid); chains, irregular lines and other spirals are errors naming the
//!   element and its line.
//! - Profile: tangent grades join the `PVI`s (`station elevation`); a
//!   `ParaCurve` of (horizontal) `length` L centred on its PVI is the parabola
//!   from `sta − L/2` to `sta + L/2`; a `CircCurve` of `radius` R is the circle
//!   tangent to both grades, from `sta − T cos α₀` to `sta + T cos α₁` with
//!   `T = R tan(|α₁ − α₀|/2)`, `αᵢ = atan gᵢ`.
//! - CRS: `CoordinateSystem/@epsgCode` as `EPSG:n`, else its `name` (or
//!   `horizontalCoordinateSystemName`).
//! - Stations run continuously from `staStart`; station equations
//!   (`StaEquation`) are not applied, profile surfaces (`ProfSurf`) are
//!   skipped, and of several `ProfAlign`s the first is the design profile.

use super::alignment::FileAlignments;
use crate::alignment::design::{HorizontalKind, HorizontalSegment, Layout, VerticalKind, VerticalSegment};
use crate::{Error, Result};
use roxmltree::{Document, Node};
use std::path::Path;

/// Reads every alignment of a LandXML file. Each alignment is built on its
/// own: an unsupported or invalid element fails that alignment only, with a
/// message naming the file, line and element.
///
/// # Errors
/// Malformed XML, no `Alignment`, unknown or inconsistent units.
pub fn read_landxml_alignments(path: &Path) -> Result<FileAlignments> {
    let text = super::read_text(path)?;
    parse_landxml(&text, path)
}

/// Parses LandXML `text`; `path` labels errors.
///
/// # Errors
/// As [`read_landxml_alignments`].
pub fn parse_landxml(text: &str, path: &Path) -> Result<FileAlignments> {
    let doc = Document::parse(text).map_err(|e| {
        let pos = e.pos();
        Error::parse(path, Some(pos.row as u64), format!("malformed XML: {e}"))
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "LandXML" {
        return Err(Error::parse(path, Some(1), format!("the root element is <{}>, not <LandXML>", root.tag_name().name())));
    }
    let ctx = Ctx { doc: &doc, path };
    let (unit, scale) = ctx.units(root)?;
    let crs = child(root, "CoordinateSystem").and_then(|c| {
        c.attribute("epsgCode")
            .filter(|s| !s.trim().is_empty())
            .map(|e| format!("EPSG:{}", e.trim()))
            .or_else(|| c.attribute("name").or_else(|| c.attribute("horizontalCoordinateSystemName")).map(str::to_owned))
    });
    let alignments: Vec<Node> = root
        .children()
        .filter(|n| n.has_tag_name_local("Alignments"))
        .flat_map(|a| a.children().filter(|n| n.has_tag_name_local("Alignment")))
        .collect();
    if alignments.is_empty() {
        return Err(Error::parse(path, None, "no Alignments/Alignment element in the file"));
    }
    let alignments = alignments
        .into_iter()
        .enumerate()
        .map(|(i, a)| {
            let name = a.attribute("name").map(str::to_owned).unwrap_or_else(|| format!("alignment {}", i + 1));
            let layout = ctx.alignment(a, &name, scale);
            (name, layout)
        })
        .collect();
    Ok(FileAlignments { unit, metres_per_unit: scale, crs, alignments })
}

trait LocalName {
    fn has_tag_name_local(&self, name: &str) -> bool;
}

impl LocalName for Node<'_, '_> {
    fn has_tag_name_local(&self, name: &str) -> bool {
        self.is_element() && self.tag_name().name() == name
    }
}

fn child<'a, 'i>(node: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name_local(name))
}

struct Ctx<'a, 'i> {
    doc: &'a Document<'i>,
    path: &'a Path,
}

impl Ctx<'_, '_> {
    fn line(&self, node: Node) -> u64 {
        self.doc.text_pos_at(node.range().start).row as u64
    }

    fn err(&self, node: Node, message: impl std::fmt::Display) -> Error {
        let name = node.attribute("name").map(|n| format!(" `{n}`")).unwrap_or_default();
        Error::parse(self.path, Some(self.line(node)), format!("<{}>{name}: {message}", node.tag_name().name()))
    }

    /// The element's label for layout messages: `<Spiral> `SP1` (line 42)`.
    fn label(&self, node: Node) -> String {
        let name = node.attribute("name").map(|n| format!(" `{n}`")).unwrap_or_default();
        format!("<{}>{name}, line {}", node.tag_name().name(), self.line(node))
    }

    /// `(name, metres per unit)` of the linear unit; checks the angular ones.
    fn units(&self, root: Node) -> Result<(String, f64)> {
        let Some(units) = child(root, "Units") else { return Ok(("meter".into(), 1.0)) };
        let systems: Vec<Node> = units.children().filter(|n| n.is_element()).collect();
        if systems.len() > 1 {
            return Err(self.err(units, "inconsistent units: more than one unit system is declared"));
        }
        let Some(system) = systems.first().copied() else { return Ok(("meter".into(), 1.0)) };
        for attr in ["angularUnit", "directionUnit"] {
            if let Some(a) = system.attribute(attr) {
                if !matches!(a, "radians" | "grads" | "decimal degrees" | "decimal dd.mm.ss") {
                    return Err(self.err(system, format!("unknown {attr} `{a}`")));
                }
            }
        }
        let name = system.attribute("linearUnit").unwrap_or(if system.tag_name().name() == "Imperial" { "foot" } else { "meter" });
        let scale = match name {
            "meter" => 1.0,
            "millimeter" => 1e-3,
            "centimeter" => 1e-2,
            "kilometer" => 1e3,
            "foot" => 0.3048,
            "USSurveyFoot" => 1200.0 / 3937.0,
            "inch" => 0.0254,
            "mile" => 1609.344,
            other => return Err(self.err(system, format!("unknown linearUnit `{other}`"))),
        };
        let metric = matches!(name, "meter" | "millimeter" | "centimeter" | "kilometer");
        let imperial_system = system.tag_name().name() == "Imperial";
        if metric == imperial_system {
            return Err(self.err(
                system,
                format!("inconsistent units: linearUnit `{name}` in a <{}> unit system", system.tag_name().name()),
            ));
        }
        Ok((name.to_owned(), scale))
    }

    fn number(&self, node: Node, attr: &str) -> Result<Option<f64>> {
        match node.attribute(attr) {
            None => Ok(None),
            Some(t) => t
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| self.err(node, format!("{attr}=\"{t}\" is not a finite number"))),
        }
    }

    /// A radius attribute: `INF` (any case) or a positive number.
    fn radius(&self, node: Node, attr: &str, scale: f64) -> Result<f64> {
        let t = node.attribute(attr).ok_or_else(|| self.err(node, format!("missing {attr}")))?.trim();
        if t.eq_ignore_ascii_case("INF") || t.eq_ignore_ascii_case("infinity") {
            return Ok(f64::INFINITY);
        }
        let r = t.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| self.err(node, format!("{attr}=\"{t}\" is not a number or INF")))?;
        if r == 0.0 {
            return Ok(f64::INFINITY);
        }
        if r < 0.0 {
            return Err(self.err(node, format!("{attr}={r} must be positive (the sense is given by rot)")));
        }
        Ok(r * scale)
    }

    /// The `(x, y)` = (easting, northing) of child element `name`.
    fn point(&self, node: Node, name: &str, scale: f64) -> Result<Option<[f64; 2]>> {
        let Some(p) = child(node, name) else { return Ok(None) };
        let text = p.text().unwrap_or("");
        let v: Vec<f64> = text.split_whitespace().map(|t| t.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|_| {
            self.err(p, format!("`{}` is not `northing easting [elevation]`", text.trim()))
        })?;
        if v.len() < 2 || !v.iter().all(|c| c.is_finite()) {
            return Err(self.err(p, format!("`{}` is not `northing easting [elevation]`", text.trim())));
        }
        Ok(Some([v[1] * scale, v[0] * scale]))
    }

    fn required_point(&self, node: Node, name: &str, scale: f64) -> Result<[f64; 2]> {
        self.point(node, name, scale)?.ok_or_else(|| self.err(node, format!("missing <{name}>")))
    }

    fn rot_sign(&self, node: Node) -> Result<f64> {
        match node.attribute("rot") {
            Some("cw") => Ok(-1.0),
            Some("ccw") => Ok(1.0),
            Some(other) => Err(self.err(node, format!("rot=\"{other}\" must be cw or ccw"))),
            None => Err(self.err(node, "missing rot (cw or ccw)")),
        }
    }

    fn alignment(&self, a: Node, name: &str, scale: f64) -> Result<Layout> {
        let start_station = self.number(a, "staStart")?.unwrap_or(0.0) * scale;
        let geom = child(a, "CoordGeom").ok_or_else(|| self.err(a, "no <CoordGeom>"))?;
        let mut h = Vec::new();
        for e in geom.children().filter(|n| n.is_element()) {
            h.push(self.horizontal(e, scale)?);
        }
        let mut v = Vec::new();
        if let Some(profile) = child(a, "Profile") {
            if let Some(pa) = child(profile, "ProfAlign") {
                v = self.profile(pa, scale)?;
            }
        }
        Layout::new(name, start_station, h, v).map_err(|e| match e {
            Error::InvalidParameter { name, value, reason } => {
                Error::parse(self.path, Some(self.line(a)), format!("invalid {name} = {value}: {reason}"))
            }
            other => other,
        })
    }

    fn horizontal(&self, e: Node, scale: f64) -> Result<HorizontalSegment> {
        let label = self.label(e);
        match e.tag_name().name() {
            "Line" => {
                let s = self.required_point(e, "Start", scale)?;
                let t = self.required_point(e, "End", scale)?;
                let (dx, dy) = (t[0] - s[0], t[1] - s[1]);
                Ok(HorizontalSegment {
                    kind: HorizontalKind::Line,
                    start: s,
                    direction: dy.atan2(dx),
                    length: dx.hypot(dy),
                    start_radius: f64::INFINITY,
                    end_radius: f64::INFINITY,
                    label,
                })
            }
            "Curve" => {
                if let Some(kind) = e.attribute("crvType").filter(|k| *k != "arc") {
                    return Err(self.err(e, format!("crvType=\"{kind}\" is not supported (arc is)")));
                }
                let sign = self.rot_sign(e)?;
                let s = self.required_point(e, "Start", scale)?;
                let c = self.required_point(e, "Center", scale)?;
                let to_start = (s[1] - c[1]).atan2(s[0] - c[0]);
                let radius = match self.number(e, "radius")? {
                    Some(r) if r > 0.0 => r * scale,
                    Some(r) => return Err(self.err(e, format!("radius={r} must be positive"))),
                    None => (s[0] - c[0]).hypot(s[1] - c[1]),
                };
                let length = match self.number(e, "length")? {
                    Some(l) => l * scale,
                    None => {
                        let t = self.required_point(e, "End", scale)?;
                        let to_end = (t[1] - c[1]).atan2(t[0] - c[0]);
                        radius * (sign * (to_end - to_start)).rem_euclid(std::f64::consts::TAU)
                    }
                };
                Ok(HorizontalSegment {
                    kind: HorizontalKind::CircularArc,
                    start: s,
                    direction: to_start + sign * std::f64::consts::FRAC_PI_2,
                    length,
                    start_radius: sign * radius,
                    end_radius: sign * radius,
                    label,
                })
            }
            "Spiral" => {
                let kind = e.attribute("spiType").unwrap_or("clothoid");
                if kind != "clothoid" {
                    return Err(self.err(e, format!("spiType=\"{kind}\" is not supported (clothoid is)")));
                }
                let sign = self.rot_sign(e)?;
                let length = self.number(e, "length")?.ok_or_else(|| self.err(e, "missing length"))? * scale;
                let r0 = sign * self.radius(e, "radiusStart", scale)?;
                let r1 = sign * self.radius(e, "radiusEnd", scale)?;
                let s = self.required_point(e, "Start", scale)?;
                let t = self.required_point(e, "End", scale)?;
                let mut seg = HorizontalSegment {
                    kind: HorizontalKind::Clothoid,
                    start: [0.0, 0.0],
                    direction: 0.0,
                    length,
                    start_radius: r0,
                    end_radius: r1,
                    label,
                };
                if let Err((field, value, rule)) = seg.check_extent() {
                    return Err(self.err(e, format!("{field} {value}: {rule}")));
                }
                // The chord of the clothoid started at the origin heading +x,
                // rotated onto the file's chord, gives the start direction.
                let local = seg.eval(length);
                seg.direction = (t[1] - s[1]).atan2(t[0] - s[0]) - local.y.atan2(local.x);
                seg.start = s;
                Ok(seg)
            }
            other => Err(self.err(e, format!("<{other}> is not supported in CoordGeom (Line, Curve, Spiral are)"))),
        }
    }

    fn profile(&self, pa: Node, scale: f64) -> Result<Vec<VerticalSegment>> {
        struct Pvi<'a, 'i> {
            node: Node<'a, 'i>,
            sta: f64,
            z: f64,
        }
        let mut pvis = Vec::new();
        for n in pa.children().filter(|n| n.is_element()) {
            match n.tag_name().name() {
                "PVI" | "ParaCurve" | "CircCurve" => {}
                other => return Err(self.err(n, format!("<{other}> is not supported in ProfAlign (PVI, ParaCurve, CircCurve are)"))),
            }
            let text = n.text().unwrap_or("");
            let v: Vec<f64> = text.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            if v.len() != 2 || !v.iter().all(|c: &f64| c.is_finite()) {
                return Err(self.err(n, format!("`{}` is not `station elevation`", text.trim())));
            }
            pvis.push(Pvi { node: n, sta: v[0] * scale, z: v[1] * scale });
        }
        if pvis.len() < 2 {
            return Err(self.err(pa, "a profile needs at least two PVIs"));
        }
        for w in pvis.windows(2) {
            if w[1].sta <= w[0].sta {
                return Err(self.err(w[1].node, format!("station {} is not after the previous PVI's {}", w[1].sta, w[0].sta)));
            }
        }
        let grade = |i: usize| (pvis[i + 1].z - pvis[i].z) / (pvis[i + 1].sta - pvis[i].sta);
        let mut out = Vec::new();
        let (mut sta, mut z, mut g) = (pvis[0].sta, pvis[0].z, grade(0));
        let push_grade = |out: &mut Vec<VerticalSegment>, to: f64, sta: f64, z: f64, g: f64, label: String| {
            if to - sta > 1e-9 {
                out.push(VerticalSegment {
                    kind: VerticalKind::ConstantGradient,
                    start_station: sta,
                    length: to - sta,
                    start_height: z,
                    start_gradient: g,
                    radius: f64::INFINITY,
                    label,
                });
            }
        };
        for i in 1..pvis.len() {
            let p = &pvis[i];
            let curve = p.node.tag_name().name();
            if curve != "PVI" && i + 1 == pvis.len() {
                return Err(self.err(p.node, "a vertical curve cannot be at the last PVI"));
            }
            let g1 = if i + 1 < pvis.len() { grade(i) } else { g };
            let (begin, end, kind, radius) = match curve {
                "ParaCurve" => {
                    let l = self.number(p.node, "length")?.ok_or_else(|| self.err(p.node, "missing length"))? * scale;
                    (p.sta - l / 2.0, p.sta + l / 2.0, VerticalKind::ParabolicArc, l / (g1 - g))
                }
                "CircCurve" => {
                    let r = self.number(p.node, "radius")?.ok_or_else(|| self.err(p.node, "missing radius"))? * scale;
                    let (a0, a1) = (g.atan(), g1.atan());
                    let t = r.abs() * ((a1 - a0).abs() / 2.0).tan();
                    (p.sta - t * a0.cos(), p.sta + t * a1.cos(), VerticalKind::CircularArc, r.abs() * (g1 - g).signum())
                }
                _ => (p.sta, p.sta, VerticalKind::ConstantGradient, f64::INFINITY),
            };
            if begin < sta - 1e-3 || end > pvis.get(i + 1).map_or(f64::INFINITY, |n| n.sta) + 1e-3 {
                return Err(self.err(p.node, format!("the vertical curve ({begin:.3} .. {end:.3}) overlaps the previous curve or passes the next PVI")));
            }
            let label = self.label(p.node);
            push_grade(&mut out, begin, sta, z, g, label.clone());
            let zb = p.z - g * (p.sta - begin);
            if end > begin && g1 != g {
                out.push(VerticalSegment { kind, start_station: begin, length: end - begin, start_height: zb, start_gradient: g, radius, label });
            }
            sta = end;
            z = p.z + g1 * (end - p.sta);
            g = g1;
        }
        let last = &pvis[pvis.len() - 1];
        push_grade(&mut out, last.sta, sta, z, g, self.label(last.node));
        Ok(out)
    }
}

/// A 3D polyline as a LandXML 1.2 alignment named `name`, readable by
/// [`parse_landxml`] and by civil and IFC tools: the plan as `Line`s between
/// the vertices' `(x, y)` (northing first, metres), chainage from the first
/// vertex's station along them (`staStart`), and the heights as a profile
/// of `PVI`s at every vertex (tangent grades, no vertical curves). Vertices
/// closer than 1 mm in plan to the previous one are skipped. A polyline's
/// chainage is its chord length, within `L³/24R²` per chord of an arc's
/// (5·10⁻⁷ m for 1 m chords on a 300 m curve), and each vertex is a
/// direction kink, which [`parse_landxml`]'s reader reads past with a
/// warning (the piles CSV carries the curve itself).
///
/// # Errors
/// [`Error::InvalidParameter`] for a non-finite vertex or fewer than two
/// vertices apart in plan.
pub fn polyline_landxml(name: &str, vertices: &[(f64, crate::math::Point3)]) -> Result<String> {
    use std::fmt::Write as _;
    let mut kept: Vec<&(f64, crate::math::Point3)> = Vec::with_capacity(vertices.len());
    for v in vertices {
        if !(v.0.is_finite() && v.1.iter().all(|c| c.is_finite())) {
            return Err(Error::invalid("polyline vertex", format!("{} ({}, {}, {})", v.0, v.1.x, v.1.y, v.1.z), "must be finite"));
        }
        if kept.last().map_or(true, |k| (v.1.xy() - k.1.xy()).norm() > 1e-3) {
            kept.push(v);
        }
    }
    if kept.len() < 2 {
        return Err(Error::invalid("polyline", kept.len(), "needs two vertices at least 1 mm apart in plan"));
    }
    let esc = |t: &str| t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;");
    // Coordinates as written (µm), so the chainage of every PVI is the one
    // a reader gets from the written lines' ends.
    let written = |v: f64| format!("{v:.6}");
    let plan: Vec<(String, String, f64, f64)> = kept
        .iter()
        .map(|k| {
            let (e, n) = (written(k.1.x), written(k.1.y));
            let (x, y) = (e.parse().unwrap_or(k.1.x), n.parse().unwrap_or(k.1.y));
            (e, n, x, y)
        })
        .collect();
    // The chainage a reader sums from the written start and line ends, to
    // the bit, so each PVI is exactly at its vertex (a grade break a hair
    // off a direction kink would be a knot of its own).
    let start_text = written(kept[0].0);
    let start: f64 = start_text.parse().unwrap_or(kept[0].0);
    let mut lines = String::new();
    let mut pvis = String::new();
    let mut sta = start;
    let _ = writeln!(pvis, "          <PVI>{sta} {:.6}</PVI>", kept[0].1.z);
    for (w, k) in plan.windows(2).zip(&kept[1..]) {
        let (a, b) = (&w[0], &w[1]);
        let len = (b.2 - a.2).hypot(b.3 - a.3);
        let _ = writeln!(lines, "        <Line length=\"{len:.6}\"><Start>{} {}</Start><End>{} {}</End></Line>", a.1, a.0, b.1, b.0);
        sta += len;
        let _ = writeln!(pvis, "          <PVI>{sta} {:.6}</PVI>", k.1.z);
    }
    let name = esc(name);
    Ok(format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<LandXML xmlns="http://www.landxml.org/schema/LandXML-1.2" version="1.2">
  <Units><Metric linearUnit="meter" areaUnit="squareMeter" volumeUnit="cubicMeter" angularUnit="radians" directionUnit="radians"/></Units>
  <Application name="tunnelscan" version="{}"/>
  <Alignments name="{name}">
    <Alignment name="{name}" length="{:.6}" staStart="{start_text}">
      <CoordGeom>
{lines}      </CoordGeom>
      <Profile name="{name}">
        <ProfAlign name="{name}">
{pvis}        </ProfAlign>
      </Profile>
    </Alignment>
  </Alignments>
</LandXML>
"#,
        env!("CARGO_PKG_VERSION"),
        sta - start
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = r#"<?xml version="1.0"?><LandXML xmlns="http://www.landxml.org/schema/LandXML-1.2" version="1.2">"#;

    #[test]
    fn a_written_polyline_reads_back() {
        use crate::math::Point3;
        let v: Vec<(f64, Point3)> = (0..5).map(|k| (10.0 + k as f64, Point3::new(500_000.0 + k as f64, 6_000_000.0 + 0.1 * (k * k) as f64, 50.0 + 0.03 * k as f64))).collect();
        let text = polyline_landxml("as-built <1>", &v).unwrap();
        let a = parse_landxml(&text, Path::new("a.xml")).unwrap();
        assert_eq!(a.alignments[0].0, "as-built <1>");
        let l = a.alignments[0].1.as_ref().unwrap();
        assert_eq!(l.start_station(), 10.0);
        let al = l.to_alignment(None).unwrap();
        for (k, (_, p)) in v.iter().enumerate() {
            let s = 10.0 + v[..=k].windows(2).map(|w| (w[1].1.xy() - w[0].1.xy()).norm()).sum::<f64>();
            let q = al.position(s.min(al.end())).unwrap();
            assert!((q - p).norm() < 2e-6, "{k}: {q} vs {p}");
        }
        assert!(polyline_landxml("x", &v[..1]).is_err());
    }

    #[test]
    fn reads_lines_arcs_and_profile_with_northing_first() {
        let text = format!(
            r#"{HEAD}<Units><Metric linearUnit="meter" angularUnit="grads" directionUnit="grads"/></Units>
            <CoordinateSystem epsgCode="3067"/>
            <Alignments><Alignment name="A" staStart="100">
              <CoordGeom>
                <Line><Start>0 0</Start><End>0 100</End></Line>
                <Curve rot="ccw" radius="50"><Start>0 100</Start><Center>50 100</Center><End>50 150</End></Curve>
              </CoordGeom>
              <Profile><ProfAlign name="FG"><PVI>100 10</PVI><ParaCurve length="40">150 11</ParaCurve><PVI>200 10.5</PVI></ProfAlign></Profile>
            </Alignment></Alignments></LandXML>"#
        );
        let a = parse_landxml(&text, Path::new("a.xml")).unwrap();
        assert_eq!(a.crs.as_deref(), Some("EPSG:3067"));
        let l = a.alignments[0].1.as_ref().unwrap();
        assert_eq!(l.start_station(), 100.0);
        // Easting first in tunnelscan: the line runs east.
        assert!((l.horizontal()[0].direction).abs() < 1e-15 && (l.horizontal()[0].length - 100.0).abs() < 1e-12);
        let arc = &l.horizontal()[1];
        assert!((arc.length - 50.0 * std::f64::consts::FRAC_PI_2).abs() < 1e-9 && arc.start_radius == 50.0);
        let v = l.vertical();
        assert_eq!(v.len(), 3);
        assert_eq!(v[1].kind, VerticalKind::ParabolicArc);
        assert!((v[1].start_station - 130.0).abs() < 1e-12 && (v[1].length - 40.0).abs() < 1e-12);
        let top = l.profile(150.0).unwrap().unwrap();
        // Parabola midpoint: PVI height minus (g1 − g0) L / 8.
        assert!((top.height - 10.85).abs() < 1e-12, "{}", top.height);
    }

    #[test]
    fn circular_vertical_curve_is_tangent_to_both_grades() {
        let text = format!(
            r#"{HEAD}<Alignments><Alignment name="A"><CoordGeom><Line><Start>0 0</Start><End>0 300</End></Line></CoordGeom>
            <Profile><ProfAlign><PVI>0 10</PVI><CircCurve radius="2000">150 13</CircCurve><PVI>300 11.5</PVI></ProfAlign></Profile>
            </Alignment></Alignments></LandXML>"#
        );
        let a = parse_landxml(&text, Path::new("a.xml")).unwrap();
        let l = a.alignments[0].1.as_ref().unwrap();
        let c = &l.vertical()[1];
        assert_eq!(c.kind, VerticalKind::CircularArc);
        assert_eq!(c.radius, -2000.0);
        let (g0, g1) = (0.02, -0.01);
        let end = c.start_station + c.length;
        let p = l.profile(end).unwrap().unwrap();
        assert!((p.gradient - g1).abs() < 1e-12, "{}", p.gradient);
        assert!((p.height - (13.0 + g1 * (end - 150.0))).abs() < 1e-9, "{}", p.height);
        let b = l.profile(c.start_station).unwrap().unwrap();
        assert!((b.gradient - g0).abs() < 1e-12 && (b.height - (10.0 + g0 * c.start_station)).abs() < 1e-12);
    }

    #[test]
    fn bad_elements_are_named_with_their_line() {
        let text = format!(
            "{HEAD}<Alignments><Alignment name=\"A\"><CoordGeom>\n<Spiral spiType=\"bloss\" length=\"10\" rot=\"cw\" radiusStart=\"INF\" radiusEnd=\"100\"/></CoordGeom></Alignment></Alignments></LandXML>"
        );
        let a = parse_landxml(&text, Path::new("a.xml")).unwrap();
        let e = a.alignments[0].1.as_ref().unwrap_err().to_string();
        assert!(e.contains("a.xml, line 2") && e.contains("bloss"), "{e}");
        let e = parse_landxml(&format!("{HEAD}<Alignments>"), Path::new("a.xml")).unwrap_err().to_string();
        assert!(e.contains("malformed XML"), "{e}");
        let text = format!("{HEAD}<Units><Imperial linearUnit=\"meter\"/></Units><Alignments/></LandXML>");
        let e = parse_landxml(&text, Path::new("a.xml")).unwrap_err().to_string();
        assert!(e.contains("inconsistent units"), "{e}");
    }
}
