//! The report's two alignment drawings as inline SVG: the plan (equal
//! scales, east to the right, north up, coordinates relative to a rounded
//! local origin so georeferenced values stay readable) and the long section
//! (station to the right, level up, vertically exaggerated to fill the
//! figure). [`crate::svg::Canvas`] draws section coordinates with `u` to the
//! left and equal scales, which suits neither, so these use their own axes.

use super::AlignmentView;
use crate::math::{Point2, Real};
use crate::svg::{escape, nice_step};
use std::fmt::Write as _;

const WIDTH: Real = 1000.0;
const MARGIN: Real = 60.0;

/// A linear map from a data box onto the page.
struct Axes {
    lo: Point2,
    sx: Real,
    sy: Real,
    height: Real,
}

impl Axes {
    fn x(&self, v: Real) -> Real {
        MARGIN + (v - self.lo.x) * self.sx
    }

    fn y(&self, v: Real) -> Real {
        MARGIN + self.height - (v - self.lo.y) * self.sy
    }

    fn path(&self, pts: &[Point2], stroke: &str, width: Real, extra: &str) -> String {
        let mut d = String::new();
        for (i, p) in pts.iter().enumerate() {
            let _ = write!(d, "{}{:.1},{:.1}", if i == 0 { 'M' } else { 'L' }, self.x(p.x), self.y(p.y));
        }
        format!("<path d=\"{d}\" fill=\"none\" stroke=\"{stroke}\" stroke-width=\"{width}\" {extra}/>\n")
    }

    /// Grid lines with tick labels, the axis names and a frame.
    fn grid(&self, hi: Point2, xlabel: &str, ylabel: &str) -> String {
        let mut g = String::new();
        let (x0, x1, y0, y1) = (self.x(self.lo.x), self.x(hi.x), self.y(self.lo.y), self.y(hi.y));
        let step_x = nice_step(hi.x - self.lo.x);
        let mut v = (self.lo.x / step_x).ceil() * step_x;
        while v <= hi.x + 1e-9 {
            let x = self.x(v);
            let _ = writeln!(g, "<line x1=\"{x:.1}\" y1=\"{y1:.1}\" x2=\"{x:.1}\" y2=\"{y0:.1}\" stroke=\"#e4e4e4\"/><text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>", y0 + 14.0, tick(v));
            v += step_x;
        }
        let step_y = nice_step(hi.y - self.lo.y);
        let mut v = (self.lo.y / step_y).ceil() * step_y;
        while v <= hi.y + 1e-9 {
            let y = self.y(v);
            let _ = writeln!(g, "<line x1=\"{x0:.1}\" y1=\"{y:.1}\" x2=\"{x1:.1}\" y2=\"{y:.1}\" stroke=\"#e4e4e4\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>", x0 - 4.0, y + 4.0, tick(v));
            v += step_y;
        }
        let _ = writeln!(
            g,
            "<rect x=\"{x0:.1}\" y=\"{y1:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#888\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 {:.1} {:.1})\">{}</text>",
            x1 - x0,
            y0 - y1,
            (x0 + x1) / 2.0,
            y0 + 34.0,
            escape(xlabel),
            x0 - 46.0,
            (y0 + y1) / 2.0,
            x0 - 46.0,
            (y0 + y1) / 2.0,
            escape(ylabel)
        );
        g
    }
}

fn tick(v: Real) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

/// The data box of several point sets, padded by `pad` of its span (at least 1 m).
fn bounds<'a>(sets: impl IntoIterator<Item = &'a [Point2]>, pad: Real) -> (Point2, Point2) {
    let mut lo = Point2::new(Real::INFINITY, Real::INFINITY);
    let mut hi = Point2::new(Real::NEG_INFINITY, Real::NEG_INFINITY);
    for p in sets.into_iter().flatten().filter(|p| p.x.is_finite() && p.y.is_finite()) {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if !lo.x.is_finite() {
        return (Point2::new(0.0, 0.0), Point2::new(1.0, 1.0));
    }
    let span = (hi - lo).map(|s| (s * pad).max(1.0));
    (lo - span, hi + span)
}

fn document(width: Real, height: Real, title: &str, body: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"sans-serif\"><rect width=\"100%\" height=\"100%\" fill=\"white\"/><text x=\"10\" y=\"22\" font-size=\"15\" font-weight=\"bold\">{}</text>\n{body}</svg>",
        escape(title)
    )
}

/// The plan view: centreline and marked section stations.
pub(super) fn plan(a: &AlignmentView) -> String {
    let first = a.plan[0];
    let origin = Point2::new((first.x / 1000.0).floor() * 1000.0, (first.y / 1000.0).floor() * 1000.0);
    let local: Vec<Point2> = a.plan.iter().map(|p| Point2::from(p - origin)).collect();
    let marks: Vec<(Real, Point2)> = a.marks.iter().map(|(s, p)| (*s, Point2::from(p - origin))).collect();
    let (lo, hi) = bounds([local.as_slice()], 0.08);
    let scale = (WIDTH - 2.0 * MARGIN) / (hi.x - lo.x);
    let height = ((hi.y - lo.y) * scale).clamp(150.0, 900.0);
    let scale = scale.min(height / (hi.y - lo.y));
    let axes = Axes { lo, sx: scale, sy: scale, height };
    let mut body = axes.grid(hi, &format!("east − {} (m)", origin.x), &format!("north − {} (m)", origin.y));
    body.push_str(&axes.path(&local, "#1f4e9c", 2.5, ""));
    for (s, p) in &marks {
        let _ = writeln!(
            body,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"#c0392b\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\">{s:.0}</text>",
            axes.x(p.x),
            axes.y(p.y),
            axes.x(p.x) + 5.0,
            axes.y(p.y) - 5.0
        );
    }
    if let (Some(a0), Some(a1)) = (local.first(), local.last()) {
        for (p, label) in [(a0, "start"), (a1, "end")] {
            let _ = writeln!(body, "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" font-weight=\"bold\">{label}</text>", axes.x(p.x) + 6.0, axes.y(p.y) + 16.0);
        }
    }
    document(WIDTH, height + 2.0 * MARGIN + 10.0, "Plan (centreline; dots: sections by station)", &body)
}

/// The long section: road, crown and terrain levels against station.
pub(super) fn long_section(a: &AlignmentView) -> String {
    let (lo, hi) = bounds([a.road.as_slice(), a.crown.as_slice(), a.terrain.as_slice()], 0.04);
    let height = 320.0;
    let axes = Axes { lo, sx: (WIDTH - 2.0 * MARGIN) / (hi.x - lo.x), sy: height / (hi.y - lo.y), height };
    let exaggeration = axes.sy / axes.sx;
    let mut body = axes.grid(hi, "station (m)", "level (m)");
    if !a.terrain.is_empty() {
        body.push_str(&axes.path(&a.terrain, "#6b8e23", 2.0, ""));
    }
    if !a.crown.is_empty() {
        body.push_str(&axes.path(&a.crown, "#555", 1.5, "stroke-dasharray=\"6 3\""));
    }
    body.push_str(&axes.path(&a.road, "#1f4e9c", 2.0, ""));
    for (s, _) in &a.marks {
        let x = axes.x(*s);
        let _ = writeln!(body, "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#c0392b\" stroke-width=\"1\"/>", axes.y(hi.y), axes.y(lo.y));
    }
    let _ = writeln!(
        body,
        "<text x=\"{:.1}\" y=\"44\" font-size=\"12\"><tspan fill=\"#1f4e9c\">— road</tspan>  <tspan fill=\"#555\">- - crown</tspan>  <tspan fill=\"#6b8e23\">— terrain</tspan>  <tspan fill=\"#c0392b\">| sections</tspan>  (vertical exaggeration ×{exaggeration:.1})</text>",
        MARGIN
    );
    document(WIDTH, height + 2.0 * MARGIN + 10.0, "Long section", &body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_keeps_equal_scales_and_local_labels() {
        let a = AlignmentView {
            plan: (0..=10).map(|k| Point2::new(512_000.0 + 50.0 * k as Real, 3_400_000.0 + 10.0 * k as Real)).collect(),
            marks: vec![(100.0, Point2::new(512_100.0, 3_400_020.0))],
            ..AlignmentView::default()
        };
        let svg = plan(&a);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        assert!(svg.contains("east − 512000 (m)") && svg.contains("north − 3400000 (m)"));
        assert!(svg.contains(">100</text>"));
    }

    #[test]
    fn long_section_reports_its_exaggeration() {
        let a = AlignmentView {
            road: vec![Point2::new(0.0, 300.0), Point2::new(500.0, 307.5)],
            terrain: vec![Point2::new(0.0, 306.0), Point2::new(250.0, 360.0), Point2::new(500.0, 314.0)],
            ..AlignmentView::default()
        };
        let svg = long_section(&a);
        assert!(svg.contains("vertical exaggeration ×"));
        assert!(svg.contains("#6b8e23"));
    }
}
