//! Drawings as standalone SVG: a metric [`Canvas`] in section coordinates
//! (`u` right… as seen looking towards increasing station, `v` up, equal
//! scales, grid and axes in metres) and the design-profile drawing.
//!
//! Looking along increasing station, positive `u` (left of the direction of
//! travel) is drawn on the **left** of the page, as a surveyor facing forward
//! sees it.

use crate::math::{Point2, Real};
use crate::profile::{Profile, Seg};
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
        for p in pts {
            let _ = write!(d, "M{:.1},{:.1}h{size_px}v{size_px}h-{size_px}z", self.x(p.x) - size_px / 2.0, self.y(p.y) - size_px / 2.0);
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
        let extra = 18.0 * subtitle.len() as Real;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}"><defs><marker id="arrow" viewBox="0 0 10 10" refX="5" refY="5" markerWidth="6" markerHeight="6" orient="auto-start-reverse"><path d="M0,0L10,5L0,10z" fill="#555"/></marker></defs><rect width="100%" height="100%" fill="white"/>"##,
            w = self.width,
            h = self.height + extra
        );
        let _ = writeln!(s, r#"<text x="10" y="22" font-size="16" font-weight="bold" font-family="sans-serif">{}</text>"#, escape(title));
        for (i, line) in subtitle.iter().enumerate() {
            let _ = writeln!(s, r#"<text x="10" y="{}" font-size="12" font-family="sans-serif">{}</text>"#, 40.0 + 16.0 * i as Real, escape(line));
        }
        let _ = writeln!(s, r#"<g transform="translate(0 {extra})">"#);
        s.push_str(&self.body);
        s.push_str("</g></svg>\n");
        s
    }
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

/// Draws a design profile: extrados and intrados, the lining filled, the road,
/// the adaptive points numbered, and (for the template) its dimensions.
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

/// The colour of a deviation on a diverging scale: blue (inward, `−range`)
/// through green (0) to red (outward, `+range`), all visible on white.
pub fn deviation_colour(d: Real, range: Real) -> String {
    let t = (d / range).clamp(-1.0, 1.0);
    let mix = |a: [Real; 3], b: [Real; 3], f: Real| [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * f);
    let (blue, green, red) = ([33.0, 64.0, 230.0], [26.0, 152.0, 80.0], [215.0, 25.0, 28.0]);
    let c = if t >= 0.0 { mix(green, red, t) } else { mix(green, blue, -t) };
    format!("#{:02x}{:02x}{:02x}", c[0].round() as u8, c[1].round() as u8, c[2].round() as u8)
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

/// A section drawing: scan points coloured by deviation with a colour bar, the
/// design intrados (red dashed) and extrados (blue dashed), the BIM cut (black),
/// the terrain line (brown), axes in metres.
pub fn section_drawing(l: &SectionLayers<'_>) -> String {
    let intr = l.profile.intrados().points(1e-3);
    let extr = l.profile.extrados().points(1e-3);
    let bounds = |pts: &mut dyn Iterator<Item = &Point2>| {
        pts.fold((Point2::new(Real::MAX, Real::MAX), Point2::new(Real::MIN, Real::MIN)), |(lo, hi), q| {
            (Point2::new(lo.x.min(q.x), lo.y.min(q.y)), Point2::new(hi.x.max(q.x), hi.y.max(q.y)))
        })
    };
    // The box holds the lining and the scan; the terrain is drawn across it
    // (clipped laterally) and the box grows upwards to show it.
    let (lo, hi) = bounds(&mut extr.iter().chain(l.points.iter().map(|(p, _)| p)));
    let margin = 0.25 * (hi.x - lo.x);
    let terrain: Vec<Vec<Point2>> = l.terrain.iter().flat_map(|t| clip_u(t, lo.x - margin, hi.x + margin)).collect();
    let (tlo, thi) = bounds(&mut terrain.iter().flatten());
    let (lo, hi) = (Point2::new(lo.x, lo.y.min(tlo.y)), Point2::new(hi.x, hi.y.max(thi.y)));
    let span = (hi.x - lo.x).max(hi.y - lo.y).max(1.0);
    let pad = 0.06 * span;
    // Room for the colour bar on the page's right (low u).
    let bar = 0.12 * (hi.x - lo.x).max(1.0);
    let (lo, hi) = (Point2::new(lo.x - pad - bar, lo.y - pad), Point2::new(hi.x + pad, hi.y + pad));
    let width_px = (900.0 * (hi.x - lo.x) / (hi.x - lo.x).max(hi.y - lo.y)).max(700.0);
    let mut c = Canvas::new(lo, hi, width_px);
    c.grid(nice_step((hi.x - lo.x).max(hi.y - lo.y)));
    const BINS: usize = 20;
    let mut groups: Vec<Vec<Point2>> = vec![Vec::new(); BINS + 1];
    for (p, d) in l.points {
        let k = if d.abs() > l.band || !d.is_finite() {
            BINS
        } else {
            (((d / l.band + 1.0) / 2.0 * BINS as Real) as usize).min(BINS - 1)
        };
        groups[k].push(*p);
    }
    c.dots(&groups[BINS], 2.0, "#b0b0b0");
    for (k, g) in groups.iter().take(BINS).enumerate() {
        let mid = ((k as Real + 0.5) / BINS as Real * 2.0 - 1.0) * l.band;
        c.dots(g, 2.5, &deviation_colour(mid, l.band));
    }
    for t in &terrain {
        c.polyline(t, false, "#8b5a2b", 2.0, "");
    }
    c.polyline(&extr, true, "#1f3b70", 1.5, r#"stroke-dasharray="6 4""#);
    c.polyline(&intr, true, "#b02020", 1.5, r#"stroke-dasharray="6 4""#);
    for b in l.bim {
        c.polyline(b, true, "#000", 1.0, "");
    }
    // Colour bar: a column of boxes at the right edge.
    let (u0, u1) = (lo.x + 0.3 * bar, lo.x + 0.5 * bar);
    let (v0, v1) = (lo.y + 0.2 * (hi.y - lo.y), lo.y + 0.8 * (hi.y - lo.y));
    for k in 0..BINS {
        let (a, b) = (v0 + (v1 - v0) * k as Real / BINS as Real, v0 + (v1 - v0) * (k + 1) as Real / BINS as Real);
        let mid = ((k as Real + 0.5) / BINS as Real * 2.0 - 1.0) * l.band;
        let (x, y) = (c.x(u0), c.y(b));
        let (w, h) = (c.x(u1) - c.x(u0), c.y(a) - c.y(b));
        c.raw(&format!(
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}" stroke="none"/>"#,
            x.min(x + w),
            y,
            w.abs(),
            h.abs(),
            deviation_colour(mid, l.band)
        ));
    }
    c.text(Point2::new(u1, v1), 0.0, -8.0, 11.0, "middle", &format!("+{:.2} m out", l.band));
    c.text(Point2::new(u1, v0), 0.0, 16.0, 11.0, "middle", &format!("−{:.2} m in", l.band));
    c.text(Point2::new(u1, 0.5 * (v0 + v1)), -4.0, 4.0, 11.0, "end", "0");
    let mut sub = l.subtitle.to_vec();
    sub.push("dots: scan points coloured by deviation (grey: outside the band, not counted)".into());
    sub.push("black: BIM cut; dashed red/blue: design intrados/extrados; brown: terrain".into());
    c.finish(l.title, &sub)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_cuts_a_polyline_at_both_limits() {
        let line = [Point2::new(-10.0, 0.0), Point2::new(0.0, 10.0), Point2::new(10.0, 0.0), Point2::new(20.0, 5.0)];
        let parts = clip_u(&line, -5.0, 5.0);
        assert_eq!(parts, vec![vec![Point2::new(-5.0, 5.0), Point2::new(0.0, 10.0), Point2::new(5.0, 5.0)]]);
        assert!(clip_u(&line, 30.0, 40.0).is_empty());
    }

    #[test]
    fn zero_deviation_is_not_white() {
        assert_ne!(deviation_colour(0.0, 0.5), "#ffffff");
        assert_eq!(deviation_colour(1.0, 0.5), deviation_colour(0.5, 0.5));
    }
}
