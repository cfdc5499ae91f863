//! The report's drawings as inline SVG: the unrolled map (below, with a
//! shield tunnel's ring faces and segment joints drawn over it), a value
//! along the tunnel ([`along`]: the rings' ovality and centre offsets, the
//! as-built axis's offsets from the design) and
//! the two alignment drawings: the plan (equal
//! scales, east to the right, north up, coordinates relative to a rounded
//! local origin so georeferenced values stay readable) and the long section
//! (station to the right, level up, vertically exaggerated to fill the
//! figure). [`crate::svg::Canvas`] draws section coordinates with `u` to the
//! left and equal scales, which suits neither, so these use their own axes.

use super::{AlignmentView, MapView};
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

/// One line of [`along`]: its legend, colour and `(station, value)` points.
pub(super) struct Series<'a> {
    pub(super) label: &'a str,
    pub(super) colour: &'a str,
    pub(super) points: Vec<Point2>,
}

/// Values against station: each series a line with a dot per value,
/// dashed red lines at each of `limits` (the tolerances), the legend above.
pub(super) fn along(title: &str, ylabel: &str, series: &[Series], limits: &[Real]) -> String {
    let limit_lines: Vec<Point2> = match series.iter().flat_map(|s| &s.points).map(|p| p.x).fold(None, |acc: Option<(Real, Real)>, x| Some(acc.map_or((x, x), |(a, b)| (a.min(x), b.max(x))))) {
        Some((a, b)) => limits.iter().flat_map(|&l| [Point2::new(a, l), Point2::new(b, l)]).collect(),
        None => Vec::new(),
    };
    let (lo, hi) = bounds(series.iter().map(|s| s.points.as_slice()).chain([limit_lines.as_slice()]), 0.05);
    let height = 260.0;
    let axes = Axes { lo, sx: (WIDTH - 2.0 * MARGIN) / (hi.x - lo.x), sy: height / (hi.y - lo.y), height };
    let mut body = axes.grid(hi, "station (m)", ylabel);
    for pair in limit_lines.chunks(2) {
        body.push_str(&axes.path(pair, "#c0392b", 1.2, "stroke-dasharray=\"6 4\" class=\"limit\""));
    }
    let mut legend = String::new();
    for s in series {
        body.push_str(&axes.path(&s.points, s.colour, 1.5, ""));
        for p in &s.points {
            let _ = write!(body, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"1.8\" fill=\"{}\"/>", axes.x(p.x), axes.y(p.y), s.colour);
        }
        body.push('\n');
        let _ = write!(legend, "<tspan fill=\"{}\">— {}</tspan>  ", s.colour, escape(s.label));
    }
    if !limits.is_empty() {
        legend.push_str("<tspan fill=\"#c0392b\">- - tolerance</tspan>");
    }
    let _ = writeln!(body, "<text x=\"{MARGIN:.1}\" y=\"44\" font-size=\"12\">{legend}</text>");
    document(WIDTH, height + 2.0 * MARGIN + 10.0, title, &body)
}

/// A shield tunnel's joints drawn over an unrolled map: the ring faces
/// (stations), the segment joints (from station, to station, arc) and the
/// joint steps beyond tolerance (station, arc).
#[derive(Debug, Clone, Default)]
pub(super) struct JointOverlay {
    pub(super) faces: Vec<Real>,
    pub(super) joints: Vec<(Real, Real, Real)>,
    pub(super) steps: Vec<(Real, Real)>,
}

/// `#rrggbb` of an RGBA colour.
fn hex(c: [u8; 4]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// The unrolled map: one rectangle per run of equally coloured cells along
/// each arc row (blank cells are not drawn), station ticks below, the wall
/// feet and the crown named on the left, and the colour bar in millimetres;
/// with `joints`, the ring faces as thin vertical lines, the segment joints
/// as horizontal strokes across their ring, and the steps beyond tolerance
/// as rings.
pub(super) fn unrolled(m: &MapView, joints: Option<&JointOverlay>) -> String {
    let map_w = WIDTH - 2.0 * MARGIN;
    let cw = map_w / m.columns.max(1) as Real;
    let rh = (400.0 / m.rows.max(1) as Real).clamp(2.0, 8.0);
    let map_h = rh * m.rows as Real;
    let top = MARGIN;
    let mut body = String::new();
    let colour = |i: usize, j: usize| m.cells.get(i * m.rows + j).and_then(|c| c.value).map(|v| hex(m.scale.colour(v)));
    let mut drawn = 0usize;
    for j in 0..m.rows {
        let mut i = 0;
        while i < m.columns {
            let c = colour(i, j);
            let mut k = i + 1;
            while k < m.columns && colour(k, j) == c {
                k += 1;
            }
            if let Some(fill) = c {
                drawn += k - i;
                let _ = write!(
                    body,
                    "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{rh:.2}\" fill=\"{fill}\"/>",
                    MARGIN + cw * i as Real,
                    top + rh * j as Real,
                    cw * (k - i) as Real
                );
            }
            i = k;
        }
        body.push('\n');
    }
    let _ = writeln!(body, "<rect x=\"{MARGIN}\" y=\"{top}\" width=\"{map_w:.1}\" height=\"{map_h:.1}\" fill=\"none\" stroke=\"#888\"/>");
    let (s0, s1) = (m.from, m.from + m.cell_station * m.columns as Real);
    if let Some(o) = joints {
        let x = |s: Real| MARGIN + (s - s0) / (s1 - s0) * map_w;
        let y = |arc: Real| top + arc / (m.cell_arc * m.rows as Real) * map_h;
        let inside = |s: Real| (s0..=s1).contains(&s);
        let mut faces = String::new();
        for &s in o.faces.iter().filter(|s| inside(**s)) {
            let _ = write!(faces, "M{:.2},{top:.1}V{:.1}", x(s), top + map_h);
        }
        let mut segs = String::new();
        for &(a, b, arc) in o.joints.iter().filter(|j| inside(j.0) || inside(j.1)) {
            let _ = write!(segs, "M{:.2},{:.2}H{:.2}", x(a.max(s0)), y(arc), x(b.min(s1)));
        }
        let _ = writeln!(
            body,
            "<g class=\"ring-joints\" data-faces=\"{}\" data-segment-joints=\"{}\"><path d=\"{faces}\" stroke=\"#333\" stroke-width=\"0.4\" stroke-opacity=\"0.6\" fill=\"none\"/><path d=\"{segs}\" stroke=\"#111\" stroke-width=\"1\" fill=\"none\"/>",
            o.faces.len(),
            o.joints.len()
        );
        for &(s, arc) in o.steps.iter().filter(|p| inside(p.0)) {
            let _ = write!(body, "<circle class=\"joint-step\" cx=\"{:.2}\" cy=\"{:.2}\" r=\"5\" fill=\"none\" stroke=\"#d4008f\" stroke-width=\"2\"/>", x(s), y(arc));
        }
        body.push_str("</g>\n");
    }
    let step = nice_step(s1 - s0);
    let mut s = (s0 / step).ceil() * step;
    while s <= s1 + 1e-9 {
        let x = MARGIN + (s - s0) / (s1 - s0) * map_w;
        let _ = writeln!(body, "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#888\"/><text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>", top + map_h, top + map_h + 5.0, top + map_h + 17.0, tick(s));
        s += step;
    }
    let _ = writeln!(body, "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">station (m)</text>", MARGIN + map_w / 2.0, top + map_h + 32.0);
    for (y, label) in [(top + 4.0, "left foot"), (top + map_h / 2.0, "crown"), (top + map_h, "right foot")] {
        let _ = writeln!(body, "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"end\">{label}</text>", MARGIN - 4.0, y);
    }
    // The colour bar: 40 steps from −limit to +limit, labelled in mm.
    let (bar_x, bar_y, bar_w) = (MARGIN, top + map_h + 44.0, 300.0);
    let limit_mm = m.scale.limit * 1000.0;
    let mut bar = String::new();
    for k in 0..40 {
        let v = m.scale.limit * (2.0 * (k as Real + 0.5) / 40.0 - 1.0);
        let _ = write!(bar, "<rect x=\"{:.2}\" y=\"{bar_y:.1}\" width=\"{:.2}\" height=\"10\" fill=\"{}\"/>", bar_x + bar_w * k as Real / 40.0, bar_w / 40.0 + 0.1, hex(m.scale.colour(v)));
    }
    let _ = writeln!(
        body,
        "<g class=\"scale-bar\" data-limit-mm=\"{limit_mm}\">{bar}<text x=\"{bar_x:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">−{} mm</text><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">0</text><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">+{} mm</text><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">blue inward, red outward; blank: no data; cells {} m × {} m</text></g>",
        bar_y + 24.0,
        tick(limit_mm),
        bar_x + bar_w / 2.0,
        bar_y + 24.0,
        bar_x + bar_w,
        bar_y + 24.0,
        tick(limit_mm),
        bar_x + bar_w + 20.0,
        bar_y + 9.0,
        tick(m.cell_station),
        tick(m.cell_arc)
    );
    let svg = document(WIDTH, bar_y + 40.0, &m.title, &body);
    svg.replacen("<svg ", &format!("<svg class=\"unrolled-map\" data-cells=\"{drawn}\" data-columns=\"{}\" data-rows=\"{}\" ", m.columns, m.rows), 1)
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
    fn unrolled_map_draws_runs_and_leaves_blanks() {
        use crate::monitor::{Cell, ColourScale};
        // 3 columns × 2 rows: column 1 blank, the rest one value but the last cell.
        let value = |i: usize, j: usize| match (i, j) {
            (1, _) => None,
            (2, 1) => Some(0.01),
            _ => Some(-0.01),
        };
        let cells = (0..3).flat_map(|i| (0..2).map(move |j| Cell { station: i as Real, arc: j as Real, value: value(i, j), count: 1 })).collect();
        let m = MapView { title: "t".into(), from: 0.0, cell_station: 1.0, cell_arc: 1.0, columns: 3, rows: 2, cells, scale: ColourScale { limit: 0.01 } };
        let svg = unrolled(&m, None);
        assert!(svg.starts_with("<svg class=\"unrolled-map\" data-cells=\"4\""));
        // Row 0: two runs (blank between); row 1: two runs of different colour.
        let map_rects = svg.split("<g class").next().unwrap().matches("<rect x=").count() - 1;
        assert_eq!(map_rects, 4);
        assert!(svg.contains(&hex(ColourScale { limit: 0.01 }.colour(-0.01))) && svg.contains("+10 mm") && svg.contains("−10 mm"));
    }

    #[test]
    fn along_draws_each_series_and_the_tolerance_lines() {
        let s = Series { label: "ovality", colour: "#1f4e9c", points: vec![Point2::new(0.0, 1.0), Point2::new(10.0, 6.0)] };
        let svg = along("Ovality", "‰", &[s], &[5.0]);
        assert_eq!(svg.matches("class=\"limit\"").count(), 1);
        assert_eq!(svg.matches("<circle").count(), 2);
        assert!(svg.contains("— ovality") && svg.ends_with("</svg>"));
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
