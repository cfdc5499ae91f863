//! Drawings as standalone SVG: a metric [`Canvas`] in section coordinates
//! (`u` right… as seen looking towards increasing station, `v` up, equal
//! scales, grid and axes in metres), the design-profile drawing, and the
//! section sheet ([`section_sheet`]): the deviations coloured on a
//! [`DeviationScale`] tied to the tolerance and drawn as exaggerated
//! [`whiskers`] along the design normal, the coverage of the contour, and an
//! overview to scale with the terrain and the cover; and a shield tunnel's
//! ring sheet ([`ring_sheet`]): a ring's fitted ellipse against the design
//! circle, the radial difference exaggerated.
//!
//! Looking along increasing station, positive `u` (left of the direction of
//! travel) is drawn on the **left** of the page, as a surveyor facing forward
//! sees it.

use crate::math::{Point2, Real, Vector2};
use crate::profile::{Profile, Seg};
use crate::project::DEFAULT_TOLERANCE;
use crate::section::coverage::{coverage, ContourArc, Coverage};
use crate::profile::median;
use crate::section::StatsOptions;
use crate::terrain::extrados_crown;
use crate::{Error, Result};
use std::fmt::Write;

/// Escapes text for SVG content and attributes.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An SVG drawing in section coordinates.
#[derive(Debug, Clone)]
pub struct Canvas {
    lo: Point2,
    hi: Point2,
    scale: Real,
    margin: Real,
    width: Real,
    height: Real,
    body: String,
}

impl Canvas {
    /// A canvas showing the box `lo..hi` (metres) `width_px` pixels wide (plus
    /// margins), with equal scales on both axes.
    pub fn new(lo: Point2, hi: Point2, width_px: Real) -> Self {
        let span_u = (hi.x - lo.x).max(1e-6);
        let span_v = (hi.y - lo.y).max(1e-6);
        let scale = width_px / span_u;
        let margin = 60.0;
        Canvas { lo, hi, scale, margin, width: width_px + 2.0 * margin, height: span_v * scale + 2.0 * margin, body: String::new() }
    }

    /// Page x of lateral `u` (positive `u` to the left).
    pub fn x(&self, u: Real) -> Real {
        self.margin + (self.hi.x - u) * self.scale
    }

    /// Page y of vertical `v`.
    pub fn y(&self, v: Real) -> Real {
        self.margin + (self.hi.y - v) * self.scale
    }

    /// Pixels per metre.
    pub fn scale(&self) -> Real {
        self.scale
    }

    /// A polyline (closed: a polygon) with the given stroke.
    pub fn polyline(&mut self, pts: &[Point2], closed: bool, stroke: &str, width: Real, extra: &str) {
        if pts.is_empty() {
            return;
        }
        let mut d = String::with_capacity(pts.len() * 16);
        for (i, p) in pts.iter().enumerate() {
            let _ = write!(d, "{}{:.2},{:.2}", if i == 0 { "M" } else { "L" }, self.x(p.x), self.y(p.y));
        }
        if closed {
            d.push('Z');
        }
        let _ = writeln!(self.body, r#"<path d="{d}" fill="none" stroke="{stroke}" stroke-width="{width}" {extra}/>"#);
    }

    /// A dot of radius `r_px`.
    pub fn dot(&mut self, p: Point2, r_px: Real, fill: &str) {
        let _ = writeln!(self.body, r#"<circle cx="{:.2}" cy="{:.2}" r="{r_px}" fill="{fill}"/>"#, self.x(p.x), self.y(p.y));
    }

    /// Many small square dots in one path (cheap for thousands of scan points),
    /// all of one colour.
    pub fn dots(&mut self, pts: &[Point2], size_px: Real, fill: &str) {
        if pts.is_empty() {
            return;
        }
        let mut d = String::with_capacity(pts.len() * 24);
        // The square's sides, formatted once.
        let square = format!("h{size_px}v{size_px}h-{size_px}z");
        for p in pts {
            let _ = write!(d, "M{:.1},{:.1}{square}", self.x(p.x) - size_px / 2.0, self.y(p.y) - size_px / 2.0);
        }
        let _ = writeln!(self.body, r#"<path d="{d}" fill="{fill}" stroke="none"/>"#);
    }

    /// A text label at `p`, offset by `(dx, dy)` pixels.
    pub fn text(&mut self, p: Point2, dx: Real, dy: Real, size: Real, anchor: &str, s: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{:.2}" y="{:.2}" font-size="{size}" text-anchor="{anchor}" font-family="sans-serif">{}</text>"#,
            self.x(p.x) + dx,
            self.y(p.y) + dy,
            escape(s)
        );
    }

    /// A dimension line from `a` to `b` with arrowheads and a label at its middle.
    pub fn dimension(&mut self, a: Point2, b: Point2, label: &str) {
        let _ = writeln!(
            self.body,
            r##"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#555" stroke-width="1" marker-start="url(#arrow)" marker-end="url(#arrow)"/>"##,
            self.x(a.x),
            self.y(a.y),
            self.x(b.x),
            self.y(b.y)
        );
        let m = Point2::new((a.x + b.x) / 2.0, (a.y + b.y) / 2.0);
        self.text(m, 4.0, -4.0, 12.0, "start", label);
    }

    /// Raw SVG appended to the body.
    pub fn raw(&mut self, s: &str) {
        self.body.push_str(s);
    }

    /// Grid lines and axis labels every `step` metres.
    pub fn grid(&mut self, step: Real) {
        let mut g = String::new();
        let (x0, x1) = (self.x(self.hi.x), self.x(self.lo.x));
        let (y0, y1) = (self.y(self.hi.y), self.y(self.lo.y));
        let mut u = (self.lo.x / step).ceil() * step;
        while u <= self.hi.x + 1e-9 {
            let x = self.x(u);
            let _ = writeln!(g, r##"<line x1="{x:.2}" y1="{y0:.2}" x2="{x:.2}" y2="{y1:.2}" stroke="#e4e4e4"/><text x="{x:.2}" y="{:.2}" font-size="11" text-anchor="middle" font-family="sans-serif">{}</text>"##, y1 + 14.0, fmt_tick(u));
            u += step;
        }
        let mut v = (self.lo.y / step).ceil() * step;
        while v <= self.hi.y + 1e-9 {
            let y = self.y(v);
            let _ = writeln!(g, r##"<line x1="{x0:.2}" y1="{y:.2}" x2="{x1:.2}" y2="{y:.2}" stroke="#e4e4e4"/><text x="{:.2}" y="{:.2}" font-size="11" text-anchor="end" font-family="sans-serif">{}</text>"##, x0 - 4.0, y + 4.0, fmt_tick(v));
            v += step;
        }
        let _ = writeln!(
            g,
            r#"<text x="{:.2}" y="{:.2}" font-size="12" text-anchor="middle" font-family="sans-serif">← u (m, left)   right →</text><text x="{:.2}" y="{:.2}" font-size="12" font-family="sans-serif" transform="rotate(-90 {:.2} {:.2})" text-anchor="middle">v (m)</text>"#,
            (x0 + x1) / 2.0,
            y1 + 32.0,
            x0 - 40.0,
            (y0 + y1) / 2.0,
            x0 - 40.0,
            (y0 + y1) / 2.0
        );
        self.body.insert_str(0, &g);
    }

    /// The finished document with a title line (and optional subtitle lines).
    pub fn finish(&self, title: &str, subtitle: &[String]) -> String {
        document(self.width, self.height, title, subtitle, "", &self.body)
    }
}

/// A standalone SVG document `width × height` pixels (plus the subtitle
/// lines) with the arrow marker of [`Canvas::dimension`], a white page, a
/// title and subtitle lines, and `body` below them; `attrs` go on the root.
fn document(width: Real, height: Real, title: &str, subtitle: &[String], attrs: &str, body: &str) -> String {
    let extra = 18.0 * subtitle.len() as Real;
    let mut s = String::with_capacity(body.len() + 2048);
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}"{attrs}><defs><marker id="arrow" viewBox="0 0 10 10" refX="5" refY="5" markerWidth="6" markerHeight="6" orient="auto-start-reverse"><path d="M0,0L10,5L0,10z" fill="#555"/></marker></defs><rect width="100%" height="100%" fill="white"/>"##,
        w = width,
        h = height + extra
    );
    let _ = writeln!(s, r#"<text x="10" y="22" font-size="16" font-weight="bold" font-family="sans-serif">{}</text>"#, escape(title));
    for (i, line) in subtitle.iter().enumerate() {
        let _ = writeln!(s, r#"<text x="10" y="{}" font-size="12" font-family="sans-serif">{}</text>"#, 40.0 + 16.0 * i as Real, escape(line));
    }
    let _ = writeln!(s, r#"<g transform="translate(0 {extra})">"#);
    s.push_str(body);
    s.push_str("</g></svg>\n");
    s
}

fn fmt_tick(v: Real) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

/// A grid step giving roughly 8–15 lines over `span` metres (1, 2 or 5 × 10ⁿ).
pub fn nice_step(span: Real) -> Real {
    let raw = span / 10.0;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag)
}

/// Draws a design profile: extrados and intrados, the lining filled, the road
/// or track bed, the adaptive points numbered, and (for the template and the
/// circle) its dimensions.
pub fn profile_drawing(p: &Profile) -> String {
    let intr = p.intrados().points(1e-3);
    let extr = p.extrados().points(1e-3);
    let (lo, hi) = extr.iter().fold((Point2::new(Real::MAX, Real::MAX), Point2::new(Real::MIN, Real::MIN)), |(lo, hi), q| {
        (Point2::new(lo.x.min(q.x), lo.y.min(q.y)), Point2::new(hi.x.max(q.x), hi.y.max(q.y)))
    });
    let pad = 0.12 * (hi.x - lo.x).max(hi.y - lo.y);
    let (lo, hi) = (Point2::new(lo.x - pad, lo.y - pad), Point2::new(hi.x + pad, hi.y + pad));
    let mut c = Canvas::new(lo, hi, 720.0);
    c.grid(nice_step(hi.x - lo.x));
    // Lining as an even-odd filled path: extrados then intrados.
    let mut d = String::new();
    for ring in [&extr, &intr] {
        for (i, q) in ring.iter().enumerate() {
            let _ = write!(d, "{}{:.2},{:.2}", if i == 0 { "M" } else { "L" }, c.x(q.x), c.y(q.y));
        }
        d.push('Z');
    }
    c.raw(&format!(r##"<path d="{d}" fill="#c9d6e8" fill-rule="evenodd" stroke="none"/>"##));
    c.polyline(&extr, true, "#1f3b70", 2.0, "");
    c.polyline(&intr, true, "#b02020", 2.0, "");
    let title;
    let mut sub = vec![format!(
        "intrados area {:.3} m², extrados area {:.3} m², lining area {:.3} m²",
        p.intrados().area(),
        p.extrados().area(),
        p.lining_area()
    )];
    match p {
        Profile::Arch(a) => {
            let (h, r, l, d, ai) = (a.wall_height, a.arch_radius, a.road_width, a.lining_thickness, a.inner_radius());
            title = format!("Straight-wall arch: h = {h} m, r = {r} m, l = {l} m, d = {d} m");
            sub.push("red: intrados (inner surface), blue: extrados; dots: adaptive points (upper = arch, lower = walls, invert, road)".into());
            c.polyline(&[Point2::new(l / 2.0, 0.0), Point2::new(-l / 2.0, 0.0)], false, "#333", 4.0, "");
            c.dimension(Point2::new(l / 2.0, -d - 0.35 * pad), Point2::new(-l / 2.0, -d - 0.35 * pad), &format!("l = {l}"));
            c.dimension(Point2::new(-r - 0.4 * pad, 0.0), Point2::new(-r - 0.4 * pad, h), &format!("h = {h}"));
            let th = std::f64::consts::FRAC_PI_4;
            c.dimension(Point2::new(0.0, h), Point2::new(r * th.cos(), h + r * th.sin()), &format!("r = {r}"));
            c.dimension(Point2::new(0.0, h + ai), Point2::new(0.0, h + r), &format!("d = {d}"));
            if let Some(Seg::Arc { center, .. }) = a.intrados().segments.get(1) {
                c.dot(*center, 3.0, "#555");
            }
        }
        Profile::Polyline(pl) => {
            title = format!("Drawn profile: {} vertices, lining thickness {} m", pl.intrados_vertices().len(), pl.thickness());
        }
        Profile::Circle(cp) => {
            let (r, d, h, o) = (cp.radius, cp.lining_thickness, cp.centre_height, cp.outer_radius());
            let bed = cp.invert.map_or(String::new(), |i| format!(", track bed v = {i} m"));
            title = format!("Circle: R = {r} m, d = {d} m, centre v = {h} m{bed}");
            sub.push("red: intrados (inner surface), blue: extrados, black: track bed; dots: adaptive points (upper = crown and springlines, lower = invert, bed)".into());
            if let Some((left, right)) = cp.track_bed() {
                c.polyline(&[left, right], false, "#333", 4.0, r#"class="track-bed""#);
            }
            let th = std::f64::consts::FRAC_PI_4;
            c.dimension(cp.centre(), Point2::new(r * th.cos(), h + r * th.sin()), &format!("R = {r}"));
            c.dimension(Point2::new(0.0, h + r), Point2::new(0.0, h + o), &format!("d = {d}"));
        }
    }
    let points = p.adaptive_points();
    if points.len() <= 40 {
        for (i, ap) in points.iter().enumerate() {
            let q = Point2::new(ap.u, ap.v);
            c.dot(q, 4.0, if ap.part == "upper" { "#e08000" } else { "#008060" });
            c.text(q, 6.0, -6.0, 11.0, "start", &format!("{}", i + 1));
        }
        let legend: Vec<String> = points.iter().enumerate().map(|(i, ap)| format!("{} {} ({:.3}, {:.3})", i + 1, ap.name, ap.u, ap.v)).collect();
        for chunk in legend.chunks(3) {
            sub.push(chunk.join("   "));
        }
    }
    c.finish(&title, &sub)
}

/// The ring sheet of one fitted ring (DESIGN.md "Shield tunnels"): the
/// design circle (grey, dashed), the fitted ellipse (blue) drawn at the
/// design radius plus its radial difference from the design circle about
/// the design centre exaggerated by a round factor (stated; the largest
/// difference drawn at most a fifteenth of the diameter,
/// [`DeviationScale::exaggeration`]), the fitted centre's offset exaggerated
/// the same, its major axis, the track bed and the ring's segment joints
/// (`joints_deg`, crown-based, key rotation included) as radial ticks. `None`
/// when the ring has no fit.
pub fn ring_sheet(design: &crate::rings::DesignCircle, ring: &crate::rings::RingReport, joints_deg: &[Real]) -> Option<String> {
    use crate::rings::Ellipse;
    let (ou, ov, major, minor) = (ring.offset_u?, ring.offset_v?, ring.major?, ring.minor?);
    let ellipse = Ellipse {
        centre: design.centre + Vector2::new(ou, ov),
        semi_major: 0.5 * major,
        semi_minor: 0.5 * minor,
        angle: ring.major_axis_deg.unwrap_or(0.0).to_radians(),
    };
    let r = design.radius;
    let (sa, ca) = ellipse.angle.sin_cos();
    let on_ellipse: Vec<Point2> = (0..720)
        .map(|k| {
            let (st, ct) = (k as Real * std::f64::consts::TAU / 720.0).sin_cos();
            let (x, y) = (ellipse.semi_major * ct, ellipse.semi_minor * st);
            ellipse.centre + Vector2::new(ca * x - sa * y, sa * x + ca * y)
        })
        .collect();
    let largest = on_ellipse.iter().map(|p| (design.radial(p) - r).abs()).fold(ou.hypot(ov), Real::max).max(1e-4);
    let k = DeviationScale::new(0.5 * largest).ok()?.exaggeration(2.0 * r * 10.0 / 15.0);
    let exaggerated = |p: &Point2| {
        let d = p - design.centre;
        design.centre + d * ((r + k * (d.norm() - r)) / d.norm())
    };
    let drawn: Vec<Point2> = on_ellipse.iter().map(exaggerated).collect();
    let pad = 0.3 * r;
    let (lo, hi) = (design.centre - Vector2::new(r + pad, r + pad), design.centre + Vector2::new(r + pad, r + pad));
    let mut c = Canvas::new(lo, hi, 560.0);
    c.grid(nice_step(hi.x - lo.x));
    let circle: Vec<Point2> = (0..360).map(|a| design.centre + crate::profile::angle_direction(a as Real) * r).collect();
    c.polyline(&circle, true, "#888", 1.5, r#"stroke-dasharray="6 4" class="design-circle""#);
    c.polyline(&drawn, true, "#1f4e9c", 2.5, r#"class="fitted-ring""#);
    if let Some(i) = design.invert {
        let h = (r * r - (i - design.centre.y).powi(2)).max(0.0).sqrt();
        c.polyline(&[Point2::new(design.centre.x - h, i), Point2::new(design.centre.x + h, i)], false, "#333", 3.0, r#"class="track-bed""#);
    }
    for &j in joints_deg {
        let d = crate::profile::angle_direction(j);
        c.polyline(&[design.centre + d * (0.88 * r), design.centre + d * (1.1 * r)], false, "#b02020", 1.5, r#"class="segment-joint""#);
        c.text(design.centre + d * (1.14 * r), 0.0, 4.0, 11.0, "middle", &format!("{j:.1}°"));
    }
    let centre = design.centre + Vector2::new(ou, ov) * k;
    c.polyline(&[design.centre, centre], false, "#1f4e9c", 1.5, "");
    c.dot(design.centre, 3.0, "#888");
    c.dot(centre, 3.5, "#1f4e9c");
    if ring.major_axis_deg.is_some() {
        let axis = Vector2::new(ca, sa) * (0.5 * r);
        c.polyline(&[centre - axis, centre + axis], false, "#1f4e9c", 1.0, r#"stroke-dasharray="3 3""#);
    }
    let station = ring.station.map_or("–".to_string(), |s| format!("{s:.3}"));
    let title = format!("Ring {} at station {station} m", ring.ring);
    let per_mille = |v: Option<Real>| v.map_or("–".to_string(), |x| format!("{:.2} ‰", 1000.0 * x));
    let sub = vec![
        format!("centre offset u {} mm, v {} mm; ovality {}; major axis {}", mm(ou), mm(ov), per_mille(ring.ovality), ring.major_axis_deg.map_or("– (circle)".into(), |a| format!("{a:.1}°"))),
        format!(
            "diameters h {} m, v {} m; grey dashed: design circle R = {r} m; red: segment joints",
            ring.diameter_h.map_or("–".into(), |d| format!("{d:.4}")),
            ring.diameter_v.map_or("–".into(), |d| format!("{d:.4}"))
        ),
        format!("blue: the fitted {}, radial difference and centre offset exaggerated ×{k}", ring.fit.unwrap_or("fit")),
    ];
    Some(c.finish(&title, &sub).replacen("<svg ", &format!("<svg class=\"ring-sheet\" data-ring=\"{}\" data-exaggeration=\"{k}\" ", ring.ring), 1))
}

/// The colour of a deviation on a diverging scale: blue (inward, `−range`)
/// through green (0) to red (outward, `+range`), all visible on white;
/// saturating beyond `±range`.
pub fn deviation_colour(d: Real, range: Real) -> String {
    let t = (d / range).clamp(-1.0, 1.0);
    let mix = |a: [Real; 3], b: [Real; 3], f: Real| [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * f);
    let (blue, green, red) = ([33.0, 64.0, 230.0], [26.0, 152.0, 80.0], [215.0, 25.0, 28.0]);
    let c = if t >= 0.0 { mix(green, red, t) } else { mix(green, blue, -t) };
    format!("#{:02x}{:02x}{:02x}", c[0].round() as u8, c[1].round() as u8, c[2].round() as u8)
}

/// The scale deviations are drawn on, tied to the deviation tolerance:
/// colours run from `−2 × tolerance` (blue, inward) through 0 (green) to
/// `+2 × tolerance` (red, outward) and saturate beyond, so a deviation of
/// the tolerance is half-way to full colour; whiskers are exaggerated by a
/// round factor that draws a full-scale deviation at most a tenth of the
/// lining's size long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviationScale {
    tolerance: Real,
}

impl Default for DeviationScale {
    /// The scale of the default tolerance ([`crate::project::DEFAULT_TOLERANCE`], 10 mm).
    fn default() -> Self {
        DeviationScale { tolerance: DEFAULT_TOLERANCE }
    }
}

impl DeviationScale {
    /// The scale of `tolerance` metres.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `tolerance` is finite and > 0.
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::svg::DeviationScale;
    /// let s = DeviationScale::new(0.01).unwrap();
    /// assert_eq!(s.range(), 0.02);
    /// assert_eq!(s.colour(0.05), s.colour(0.02)); // saturates
    /// assert_eq!(s.exaggeration(8.4), 20.0); // 0.02 m × 20 ≤ 0.84 m < 0.02 m × 50
    /// ```
    pub fn new(tolerance: Real) -> Result<DeviationScale> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(Error::invalid("deviation tolerance", tolerance, "must be > 0 metres"));
        }
        Ok(DeviationScale { tolerance })
    }

    /// The tolerance, metres.
    pub fn tolerance(&self) -> Real {
        self.tolerance
    }

    /// Where the colours saturate, `2 × tolerance`, metres.
    pub fn range(&self) -> Real {
        2.0 * self.tolerance
    }

    /// The colour of deviation `d` metres ([`deviation_colour`] over `±range`).
    pub fn colour(&self, d: Real) -> String {
        deviation_colour(d, self.range())
    }

    /// The whisker exaggeration for a drawing of a lining `size` metres
    /// across: the largest factor `m × 10ⁿ`, `m ∈ {1, 2, 5}`, with
    /// `factor × range ≤ size / 10`, and 1 when even that is too long.
    pub fn exaggeration(&self, size: Real) -> Real {
        let raw = 0.1 * size / self.range();
        if !(raw.is_finite() && raw >= 1.0) {
            return 1.0;
        }
        let mag = 10f64.powf(raw.log10().floor());
        [5.0, 2.0, 1.0].iter().map(|m| m * mag).find(|k| *k <= raw * (1.0 + 1e-12)).unwrap_or(mag)
    }
}

/// One whisker of a section drawing: the median deviation of the scan points
/// in one bin of the design intrados, drawn from the contour along its
/// outward normal (survey section plots' "deviation whiskers").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Whisker {
    /// Index of the bin along the contour.
    pub bin: usize,
    /// Arc-length position of the bin's middle along the design intrados
    /// ([`ContourArc`]), metres.
    pub arc: Real,
    /// The design intrados point at the bin's middle.
    pub foot: Point2,
    /// The outward unit normal there.
    pub normal: Vector2,
    /// Median deviation of the bin's points, metres (positive outside).
    pub median: Real,
    /// Points in the bin.
    pub count: usize,
}

impl Whisker {
    /// The tip with deviations exaggerated `k` times: `foot + k · median · normal`.
    pub fn tip(&self, k: Real) -> Point2 {
        self.foot + self.normal * (k * self.median)
    }
}

/// The whiskers of scan `points` (with their deviations) over `n` equal
/// bins of the design intrados of `profile`, by arc length from the
/// contour's start ([`ContourArc`]): each point goes to the bin of its
/// arc-length position; points with a non-finite deviation or
/// `|deviation| > band` are left out. Bins without points give no whisker;
/// the rest come in bin order. `n = 0` gives none.
pub fn whiskers(profile: &Profile, points: &[(Point2, Real)], band: Real, n: usize) -> Vec<Whisker> {
    let arc = ContourArc::new(&profile.intrados());
    if n == 0 || arc.length() <= 0.0 {
        return Vec::new();
    }
    let width = arc.length() / n as Real;
    let mut bins: Vec<Vec<Real>> = vec![Vec::new(); n];
    for (p, d) in points.iter().filter(|(_, d)| d.is_finite() && d.abs() <= band) {
        bins[((arc.position(p) / width) as usize).min(n - 1)].push(*d);
    }
    bins.iter_mut()
        .enumerate()
        .filter_map(|(k, ds)| {
            let count = ds.len();
            let median = median(ds)?;
            let s = (k as Real + 0.5) * width;
            let (foot, normal) = arc.at(s);
            Some(Whisker { bin: k, arc: s, foot, normal, median, count })
        })
        .collect()
}

/// The parts of `line` with `lo ≤ u ≤ hi`, cut at the limits (each segment
/// clipped parametrically; pieces that continue each other are joined).
fn clip_u(line: &[Point2], lo: Real, hi: Real) -> Vec<Vec<Point2>> {
    let mut out: Vec<Vec<Point2>> = Vec::new();
    let mut open = false;
    for w in line.windows(2) {
        let (p, q) = (w[0], w[1]);
        let (t0, t1) = if p.x == q.x {
            if p.x >= lo && p.x <= hi { (0.0, 1.0) } else { (1.0, 0.0) }
        } else {
            let (ta, tb) = ((lo - p.x) / (q.x - p.x), (hi - p.x) / (q.x - p.x));
            (ta.min(tb).max(0.0), ta.max(tb).min(1.0))
        };
        if t0 > t1 {
            open = false;
            continue;
        }
        let (a, b) = (p + (q - p) * t0, p + (q - p) * t1);
        match out.last_mut() {
            Some(last) if open && t0 == 0.0 => last.push(b),
            _ => out.push(vec![a, b]),
        }
        open = t1 == 1.0;
    }
    out
}

/// The highest `v` at which the polylines `lines` cross the vertical `u`.
fn height_at(lines: &[Vec<Point2>], u: Real) -> Option<Real> {
    let mut best: Option<Real> = None;
    for w in lines.iter().flat_map(|l| l.windows(2)) {
        let (p, q) = (w[0], w[1]);
        if (p.x - u) * (q.x - u) > 0.0 || p.x == q.x {
            continue;
        }
        let v = p.y + (q.y - p.y) * (u - p.x) / (q.x - p.x);
        best = Some(best.map_or(v, |b: Real| b.max(v)));
    }
    best
}

/// The bounding box of `pts` (an inverted box when empty).
fn bounds<'a>(pts: impl IntoIterator<Item = &'a Point2>) -> (Point2, Point2) {
    pts.into_iter().fold((Point2::new(Real::MAX, Real::MAX), Point2::new(Real::MIN, Real::MIN)), |(lo, hi), q| {
        (Point2::new(lo.x.min(q.x), lo.y.min(q.y)), Point2::new(hi.x.max(q.x), hi.y.max(q.y)))
    })
}

/// Millimetres, without trailing zeros (10, 2.5).
fn mm(v: Real) -> String {
    format!("{}", (v * 1e4).round() / 10.0)
}

/// What [`section_drawing`] draws.
#[derive(Debug, Clone, Copy)]
pub struct SectionLayers<'a> {
    /// The design profile at the station.
    pub profile: &'a Profile,
    /// Scan points `(u, v)` with their deviations.
    pub points: &'a [(Point2, Real)],
    /// Deviations beyond `±band` are drawn grey (not counted).
    pub band: Real,
    /// The BIM model's cut.
    pub bim: &'a [Vec<Point2>],
    /// The terrain line.
    pub terrain: &'a [Vec<Point2>],
    /// Title (station and statistics).
    pub title: &'a str,
    /// Lines under the title.
    pub subtitle: &'a [String],
}

/// What a section sheet states besides its layers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SectionNotes {
    /// The colour and whisker scale.
    pub scale: DeviationScale,
    /// The cover above the extrados crown ([`crate::terrain::Terrain::cover`],
    /// vertical), metres. Without it the overview dimensions the distance
    /// from the extrados crown up to the drawn terrain line along `v`.
    pub cover: Option<Real>,
}

/// Bins of the whiskers around the design intrados (about 2° of a circle each).
const WHISKER_BINS: usize = 180;
/// Width of the section detail, pixels (plus margins).
const DETAIL_PX: Real = 620.0;
/// Width of the overview, pixels (plus margins).
const OVERVIEW_PX: Real = 300.0;
/// Tallest overview, pixels: a deeper cover widens it instead.
const OVERVIEW_MAX_PX: Real = 640.0;

/// [`section_sheet`] with [`SectionNotes::default`]: colours on the scale of
/// the default 10 mm tolerance, and the overview's cover measured up to the
/// drawn terrain line along `v`. Callers that know the project's tolerance
/// and the vertical cover give them to [`section_sheet`].
pub fn section_drawing(l: &SectionLayers<'_>) -> String {
    section_sheet(l, &SectionNotes::default())
}

/// A section sheet, one SVG document of two panels.
///
/// - **Detail** (left): the lining zone; scan points coloured on the
///   [`DeviationScale`] (grey beyond `±band`: not counted), with its colour
///   bar in millimetres; the [`whiskers`] (median per `L/180` of contour)
///   exaggerated by [`DeviationScale::exaggeration`] with a scale bar and
///   the measured contour through their tips; stretches of the design
///   contour without data ([`crate::section::coverage`]) in orange; the
///   design intrados (red dashed) and extrados (blue dashed) and the BIM cut
///   (black).
/// - **Overview** (right), to scale: every slab point (grey), the lining, the
///   terrain line (brown) and the cover from the extrados crown
///   ([`crate::terrain::extrados_crown`]) to the terrain, dimensioned in
///   metres.
///
/// The root carries `data-tolerance-mm`, `data-exaggeration` and
/// `data-coverage`; each whisker is a `line.whisker` with `data-arc` (m),
/// `data-deviation-mm` and `data-count`; the cover is `line.cover-dimension`
/// with `data-cover-m`.
pub fn section_sheet(l: &SectionLayers<'_>, notes: &SectionNotes) -> String {
    let scale = notes.scale;
    let intrados = l.profile.intrados();
    let intr = intrados.points(1e-3);
    let extr = l.profile.extrados().points(1e-3);
    let (elo, ehi) = bounds(&extr);
    let size = (ehi.x - elo.x).max(ehi.y - elo.y).max(1.0);
    let k = scale.exaggeration(size);
    let arc = ContourArc::new(&intrados);
    let bin = arc.length() / WHISKER_BINS as Real;
    let ws = whiskers(l.profile, l.points, l.band, WHISKER_BINS);
    let counted = l.points.iter().filter(|(_, d)| d.is_finite() && d.abs() <= l.band);
    let cell = StatsOptions::default().coverage_cell;
    let cov = coverage(&arc, counted.map(|(p, _)| arc.position(p)), cell);

    let (detail, dw, dh) = detail_panel(l, &scale, k, &ws, &cov, &arc, (elo, ehi), (&intr, &extr));
    let (overview, ow, oh, cover) = overview_panel(l, notes.cover, (elo, ehi), (&intr, &extr));

    let mut sub = l.subtitle.to_vec();
    sub.push(format!(
        "colour: deviation on ±{} mm (2 × the {} mm tolerance), saturating beyond; grey: beyond the ±{} m band, not counted",
        mm(scale.range()),
        mm(scale.tolerance()),
        l.band
    ));
    sub.push(format!(
        "whiskers: median deviation per {:.0} cm of contour, along the design normal, exaggerated ×{k}; thin line through their tips: measured contour ×{k}",
        100.0 * bin
    ));
    sub.push(format!(
        "coverage: {:.1} % of the design contour length has scan data (cells of {} m, largest gap {:.2} m; orange: no data)",
        100.0 * cov.fraction,
        cell,
        cov.largest_gap
    ));
    sub.push(format!(
        "black: BIM cut{}; dashed red/blue: design intrados/extrados. Right: overview to scale, terrain brown{}",
        if l.profile.track_bed().is_some() { ", track bed (its zone not counted)" } else { "" },
        cover.map_or(String::new(), |(c, vertical)| format!(", cover {c:.2} m{}", if vertical { "" } else { " along v" }))
    ));
    let body = format!(
        "<g class=\"detail\">\n{detail}</g>\n<g class=\"overview\" transform=\"translate({dw:.0} 0)\">\n{overview}</g>\n"
    );
    let attrs = format!(
        " class=\"section-sheet\" data-tolerance-mm=\"{}\" data-exaggeration=\"{k}\" data-coverage=\"{:.4}\"",
        mm(scale.tolerance()),
        cov.fraction
    );
    document(dw + ow, dh.max(oh), l.title, &sub, &attrs, &body)
}

/// The detail panel of [`section_sheet`]: its body, width and height.
#[allow(clippy::too_many_arguments)]
fn detail_panel(
    l: &SectionLayers<'_>,
    scale: &DeviationScale,
    k: Real,
    ws: &[Whisker],
    cov: &Coverage,
    arc: &ContourArc,
    (elo, ehi): (Point2, Point2),
    (intr, extr): (&[Point2], &[Point2]),
) -> (String, Real, Real) {
    let size = (ehi.x - elo.x).max(ehi.y - elo.y).max(1.0);
    let pad = 0.12 * size + k * scale.range();
    // Room for the colour bar on the page's right (low u).
    let bar = 0.22 * size;
    let (lo, hi) = (Point2::new(elo.x - pad - bar, elo.y - pad), Point2::new(ehi.x + pad, ehi.y + pad));
    let mut c = Canvas::new(lo, hi, DETAIL_PX);
    c.grid(nice_step((hi.x - lo.x).max(hi.y - lo.y)));
    const CLASSES: usize = 20;
    let mut groups: Vec<Vec<Point2>> = vec![Vec::new(); CLASSES + 1];
    let range = scale.range();
    for (p, d) in l.points.iter().filter(|(p, _)| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y) {
        let g = if d.is_finite() && d.abs() <= l.band {
            (((d / range).clamp(-1.0, 1.0) + 1.0) / 2.0 * CLASSES as Real).min(CLASSES as Real - 1.0) as usize
        } else {
            CLASSES
        };
        groups[g].push(*p);
    }
    let class_mid = |g: usize| ((g as Real + 0.5) / CLASSES as Real * 2.0 - 1.0) * range;
    c.dots(&groups[CLASSES], 2.0, "#b0b0b0");
    for (g, pts) in groups.iter().take(CLASSES).enumerate() {
        c.dots(pts, 2.5, &scale.colour(class_mid(g)));
    }
    c.polyline(extr, true, "#1f3b70", 1.5, r#"stroke-dasharray="6 4""#);
    c.polyline(intr, true, "#b02020", 1.5, r#"stroke-dasharray="6 4""#);
    if let Some((left, right)) = l.profile.track_bed() {
        c.polyline(&[left, right], false, "#333", 2.0, r#"class="track-bed""#);
    }
    for b in l.bim {
        c.polyline(b, true, "#000", 1.0, "");
    }
    // Stretches of the design contour without data.
    let n = cov.cells.len();
    let mut k0 = 0;
    while k0 < n {
        if cov.cells[k0] {
            k0 += 1;
            continue;
        }
        let mut k1 = k0;
        while k1 < n && !cov.cells[k1] {
            k1 += 1;
        }
        let (s0, s1) = (k0 as Real * cov.cell_length, k1 as Real * cov.cell_length);
        let steps = ((s1 - s0) / 0.05).ceil().max(1.0) as usize;
        let pts: Vec<Point2> = (0..=steps).map(|j| arc.at(s0 + (s1 - s0) * j as Real / steps as Real).0).collect();
        c.polyline(&pts, false, "#ff8c00", 5.0, r#"class="no-data" stroke-opacity="0.8""#);
        k0 = k1;
    }
    // Whiskers, then the measured contour through their tips (runs of
    // neighbouring bins, joined across the contour's start).
    for w in ws {
        let (a, b) = (w.foot, w.tip(k));
        let _ = writeln!(
            c.body,
            r#"<line class="whisker" data-arc="{:.3}" data-deviation-mm="{:.2}" data-count="{}" x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{}" stroke-width="2"/>"#,
            w.arc,
            1000.0 * w.median,
            w.count,
            c.x(a.x),
            c.y(a.y),
            c.x(b.x),
            c.y(b.y),
            scale.colour(w.median)
        );
    }
    let mut runs: Vec<Vec<Point2>> = Vec::new();
    let mut last: Option<usize> = None;
    for w in ws {
        match (runs.last_mut(), last) {
            (Some(run), Some(prev)) if w.bin == prev + 1 => run.push(w.tip(k)),
            _ => runs.push(vec![w.tip(k)]),
        }
        last = Some(w.bin);
    }
    let bins = WHISKER_BINS;
    if runs.len() > 1 && ws.first().is_some_and(|w| w.bin == 0) && ws.last().is_some_and(|w| w.bin + 1 == bins) {
        let first = runs.remove(0);
        if let Some(run) = runs.last_mut() {
            run.extend(first);
        }
    } else if runs.len() == 1 && ws.len() == bins {
        if let Some(p) = runs[0].first().copied() {
            runs[0].push(p);
        }
    }
    for r in &runs {
        c.polyline(r, false, "#333", 1.0, "");
    }
    // Colour bar in millimetres, a column of boxes at the page's right edge.
    let (u0, u1) = (lo.x + 0.35 * bar, lo.x + 0.55 * bar);
    let (v0, v1) = (lo.y + 0.3 * (hi.y - lo.y), lo.y + 0.85 * (hi.y - lo.y));
    let at = |d: Real| v0 + (v1 - v0) * ((d / range).clamp(-1.0, 1.0) + 1.0) / 2.0;
    for g in 0..CLASSES {
        let (a, b) = (v0 + (v1 - v0) * g as Real / CLASSES as Real, v0 + (v1 - v0) * (g + 1) as Real / CLASSES as Real);
        let _ = writeln!(
            c.body,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}" stroke="none"/>"#,
            c.x(u1),
            c.y(b),
            c.x(u0) - c.x(u1),
            c.y(a) - c.y(b),
            scale.colour(class_mid(g))
        );
    }
    let tol = scale.tolerance();
    for (d, label) in [
        (range, format!("≥ +{}", mm(range))),
        (tol, format!("+{} tol.", mm(tol))),
        (0.0, "0".into()),
        (-tol, format!("−{} tol.", mm(tol))),
        (-range, format!("≤ −{}", mm(range))),
    ] {
        let y = c.y(at(d));
        let _ = writeln!(c.body, r##"<line x1="{:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#222" stroke-width="1"/>"##, c.x(u1) - 3.0, c.x(u0) + 3.0);
        c.text(Point2::new(u0, at(d)), 5.0, 4.0, 11.0, "start", &label);
    }
    c.text(Point2::new(0.5 * (u0 + u1), v1), 0.0, -10.0, 11.0, "middle", "deviation (mm)");
    c.text(Point2::new(0.5 * (u0 + u1), v1), 0.0, -24.0, 11.0, "middle", "out ↑");
    c.text(Point2::new(0.5 * (u0 + u1), v0), 0.0, 16.0, 11.0, "middle", "in ↓");
    // Whisker scale bar: the tolerance, exaggerated.
    let (wu, wv) = (lo.x + 0.85 * bar, lo.y + 0.12 * (hi.y - lo.y));
    c.polyline(&[Point2::new(wu, wv), Point2::new(wu - tol * k, wv)], false, "#222", 2.0, r#"class="whisker-scale""#);
    c.text(Point2::new(wu - 0.5 * tol * k, wv), 0.0, -6.0, 11.0, "middle", &format!("whisker {} mm (×{k})", mm(tol)));
    (c.body, c.width, c.height)
}

/// The overview panel of [`section_sheet`]: its body, width, height and the
/// cover it dimensions (metres; `true` when it is the given vertical cover).
fn overview_panel(
    l: &SectionLayers<'_>,
    given_cover: Option<Real>,
    (elo, ehi): (Point2, Point2),
    (intr, extr): (&[Point2], &[Point2]),
) -> (String, Real, Real, Option<(Real, bool)>) {
    let half = 0.5 * (ehi.x - elo.x);
    let mid = 0.5 * (ehi.x + elo.x);
    let crown = extrados_crown(l.profile);
    let span_of = |w: Real| -> (Vec<Vec<Point2>>, Real) {
        let t: Vec<Vec<Point2>> = l.terrain.iter().flat_map(|t| clip_u(t, mid - w, mid + w)).collect();
        let top = bounds(t.iter().flatten()).1.y.max(ehi.y);
        (t, top)
    };
    let mut w = 3.0 * half;
    let (mut terrain, mut top) = span_of(w);
    let cover = given_cover.map(|c| (c, true)).or_else(|| height_at(&terrain, crown.x).map(|t| (t - crown.y, false)));
    if let Some((c, _)) = cover {
        top = top.max(crown.y + c);
    }
    let bottom = elo.y - 0.3 * half;
    let pad = 0.06 * (top - bottom).max(2.0 * w);
    // A deep cover widens the panel rather than making it taller.
    let needed = (top - bottom + 2.0 * pad) * OVERVIEW_PX / OVERVIEW_MAX_PX;
    if needed > 2.0 * w {
        w = 0.5 * needed;
        (terrain, top) = span_of(w);
        if let Some((c, _)) = cover {
            top = top.max(crown.y + c);
        }
    }
    let (lo, hi) = (Point2::new(mid - w, bottom - pad), Point2::new(mid + w, top + pad));
    let mut c = Canvas::new(lo, hi, OVERVIEW_PX);
    c.grid(nice_step((hi.x - lo.x).max(hi.y - lo.y)));
    let inside: Vec<Point2> = l.points.iter().map(|(p, _)| *p).filter(|p| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y).collect();
    c.dots(&inside, 1.2, "#888");
    let mut d = String::new();
    for ring in [extr, intr] {
        for (i, q) in ring.iter().enumerate() {
            let _ = write!(d, "{}{:.2},{:.2}", if i == 0 { "M" } else { "L" }, c.x(q.x), c.y(q.y));
        }
        d.push('Z');
    }
    c.raw(&format!(r##"<path d="{d}" fill="#9fb4d4" fill-rule="evenodd" stroke="#1f3b70" stroke-width="1"/>"##));
    if let Some((left, right)) = l.profile.track_bed() {
        c.polyline(&[left, right], false, "#333", 1.5, r#"class="track-bed""#);
    }
    for t in &terrain {
        c.polyline(t, false, "#8b5a2b", 2.0, r#"class="terrain""#);
    }
    match cover {
        Some((depth, vertical)) => {
            let (a, b) = (crown, Point2::new(crown.x, crown.y + depth));
            let _ = writeln!(
                c.body,
                r##"<line class="cover-dimension" data-cover-m="{depth:.3}" x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#555" stroke-width="1" marker-start="url(#arrow)" marker-end="url(#arrow)"/>"##,
                c.x(a.x),
                c.y(a.y),
                c.x(b.x),
                c.y(b.y)
            );
            let label = format!("cover {depth:.2} m{}", if vertical { "" } else { " (along v)" });
            c.text(Point2::new(crown.x, crown.y + 0.5 * depth), -6.0, 4.0, 12.0, "end", &label);
        }
        None => c.text(Point2::new(crown.x, ehi.y), 0.0, -10.0, 11.0, "middle", "no terrain line in this section"),
    }
    c.text(Point2::new(mid + w, hi.y), 0.0, -12.0, 13.0, "start", "Overview to scale");
    (c.body, c.width, c.height, cover)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ArchParams;
    use std::f64::consts::PI;

    #[test]
    fn clipping_cuts_a_polyline_at_both_limits() {
        let line = [Point2::new(-10.0, 0.0), Point2::new(0.0, 10.0), Point2::new(10.0, 0.0), Point2::new(20.0, 5.0)];
        let parts = clip_u(&line, -5.0, 5.0);
        assert_eq!(parts, vec![vec![Point2::new(-5.0, 5.0), Point2::new(0.0, 10.0), Point2::new(5.0, 5.0)]]);
        assert!(clip_u(&line, 30.0, 40.0).is_empty());
        assert_eq!(height_at(&parts, 2.5), Some(7.5));
        assert_eq!(height_at(&parts, 6.0), None);
    }

    #[test]
    fn zero_deviation_is_not_white() {
        assert_ne!(deviation_colour(0.0, 0.5), "#ffffff");
        assert_eq!(deviation_colour(1.0, 0.5), deviation_colour(0.5, 0.5));
    }

    #[test]
    fn colour_scale_is_tied_to_the_tolerance_and_saturates() {
        let s = DeviationScale::new(0.01).unwrap();
        assert_eq!(s.range(), 0.02);
        // The ends of the scale are the pure end colours; beyond them it saturates.
        assert_eq!(s.colour(0.02), "#d7191c");
        assert_eq!(s.colour(-0.02), "#2140e6");
        assert_eq!(s.colour(0.0), "#1a9850");
        assert_eq!(s.colour(0.5), s.colour(0.02));
        assert_eq!(s.colour(-0.5), s.colour(-0.02));
        // One tolerance is half-way: green + (red − green) / 2, rounded.
        let half: [Real; 3] = [26.0 + (215.0 - 26.0) / 2.0, 152.0 + (25.0 - 152.0) / 2.0, 80.0 + (28.0 - 80.0) / 2.0];
        let expected = format!("#{:02x}{:02x}{:02x}", half[0].round() as u8, half[1].round() as u8, half[2].round() as u8);
        assert_eq!(s.colour(0.01), expected);
        // The demo's 15 mm settlement is three quarters of the way to blue,
        // not the near-green it was on the old fixed ±0.5 m scale.
        assert_ne!(s.colour(-0.015), s.colour(0.0));
        assert_ne!(s.colour(-0.015), s.colour(-0.02));
        assert!(DeviationScale::new(0.0).is_err() && DeviationScale::new(Real::NAN).is_err());
        assert_eq!(DeviationScale::default().tolerance(), DEFAULT_TOLERANCE);
    }

    #[test]
    fn exaggeration_is_the_largest_round_factor_within_a_tenth_of_the_size() {
        let ex = |tol: Real, size: Real| DeviationScale::new(tol).unwrap().exaggeration(size);
        assert_eq!(ex(0.01, 8.4), 20.0); // 0.84 / 0.02 = 42
        assert_eq!(ex(0.005, 8.4), 50.0); // 84
        assert_eq!(ex(0.001, 8.4), 200.0); // 420
        assert_eq!(ex(0.01, 10.0), 50.0); // exactly 50
        assert_eq!(ex(0.2, 8.4), 2.0); // 2.1
        assert_eq!(ex(1.0, 8.4), 1.0); // 0.42: never shrunk
    }

    /// Points displaced by a known amount along the arch's normal give
    /// whiskers at the closed-form position: on the arch, radius `a + k δ`
    /// about `(0, h)` at the bin's angle; on a wall, `u = ±(a + k δ)`.
    #[test]
    fn whiskers_lie_along_the_design_normal_at_the_median() {
        let params = ArchParams::PAPER;
        let p = Profile::Arch(params);
        let (h, a) = (params.wall_height, params.inner_radius());
        let delta = -0.015;
        let arc = ContourArc::new(&p.intrados());
        let mut pts = Vec::new();
        for j in 0..2000 {
            let s = arc.length() * (j as Real + 0.5) / 2000.0;
            let (q, n) = arc.at(s);
            // Three points per position: the median is δ whatever the outliers.
            pts.push((q + n * delta, delta));
            // (Small inward ones: near a corner an inward point is nearer
            // the other side of the corner.)
            pts.push((q + n * (delta + 0.3), delta + 0.3));
            pts.push((q + n * (delta - 0.005), delta - 0.005));
            // Beyond the band: never counted.
            pts.push((q + n * 0.9, 0.9));
        }
        let bin = arc.length() / WHISKER_BINS as Real;
        let ws = whiskers(&p, &pts, 0.5, WHISKER_BINS);
        assert_eq!(ws.len(), 180);
        let k = 20.0;
        for w in &ws {
            assert!((w.median - delta).abs() < 1e-12, "bin {} median {}", w.bin, w.median);
            assert!((w.arc - (w.bin as Real + 0.5) * bin).abs() < 1e-12);
            let tip = w.tip(k);
            let s = w.arc;
            if s > h && s < h + PI * a {
                let th = (s - h) / a;
                assert!((w.foot - Point2::new(a * th.cos(), h + a * th.sin())).norm() < 1e-12);
                assert!(((tip - Point2::new(0.0, h)).norm() - (a + k * delta)).abs() < 1e-12);
            } else if s < h {
                assert!((tip - Point2::new(a + k * delta, s)).norm() < 1e-12);
            }
        }
        assert!(whiskers(&p, &pts, 0.5, 0).is_empty());
        assert!(whiskers(&p, &[], 0.5, WHISKER_BINS).is_empty());
    }

    #[test]
    fn sheet_states_scale_whiskers_coverage_and_cover() {
        let params = ArchParams::PAPER;
        let p = Profile::Arch(params);
        let arc = ContourArc::new(&p.intrados());
        // Data over the upper half of the contour only (from the left
        // springing over the crown to the right springing).
        let (h, a) = (params.wall_height, params.inner_radius());
        let pts: Vec<(Point2, Real)> = (0..3000)
            .map(|j| {
                let s = h + PI * a * j as Real / 3000.0;
                let (q, n) = arc.at(s);
                (q + n * -0.015, -0.015)
            })
            .collect();
        let terrain = vec![vec![Point2::new(-60.0, 40.0), Point2::new(60.0, 40.0)]];
        let layers =
            SectionLayers { profile: &p, points: &pts, band: 0.5, bim: &[], terrain: &terrain, title: "Section at station 260.000", subtitle: &[] };
        let svg = section_sheet(&layers, &SectionNotes { scale: DeviationScale::new(0.01).unwrap(), cover: Some(34.1) });
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("data-tolerance-mm=\"10\"") && svg.contains("data-exaggeration=\"20\""));
        let expected = PI * a / arc.length();
        let attr = svg.split("data-coverage=\"").nth(1).unwrap().split('"').next().unwrap().parse::<Real>().unwrap();
        assert!((attr - expected).abs() < 0.01, "coverage {attr} vs {expected}");
        assert!(svg.contains("data-deviation-mm=\"-15.00\""));
        assert!(svg.contains("class=\"cover-dimension\" data-cover-m=\"34.100\"") && svg.contains("cover 34.10 m"));
        assert!(svg.contains("±20 mm (2 × the 10 mm tolerance)") && svg.contains("exaggerated ×20"));
        assert!(svg.contains("class=\"no-data\""));
        // Without a given cover the overview measures up to the drawn terrain.
        let svg = section_sheet(&layers, &SectionNotes::default());
        let top = params.wall_height + params.arch_radius;
        assert!(svg.contains(&format!("data-cover-m=\"{:.3}\"", 40.0 - top)) && svg.contains("(along v)"));
    }
}
