//! A metric canvas in section coordinates (`u` drawn leftward positive, `v`
//! up, equal scales, grid and axes in metres) and the SVG document around it.

use crate::math::{Point2, Real};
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
    pub(super) width: Real,
    pub(super) height: Real,
    pub(super) body: String,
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
pub(super) fn document(width: Real, height: Real, title: &str, subtitle: &[String], attrs: &str, body: &str) -> String {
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
