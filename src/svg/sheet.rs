//! The section sheet: the detail panel (points coloured by deviation,
//! whiskers, the contour's coverage, the BIM cut) and the overview to scale
//! with the terrain and the cover.

use super::canvas::{Canvas, document, nice_step};
use super::scale::DeviationScale;
use super::whisker::{Whisker, whiskers};
use crate::math::{Point2, Real};
use crate::profile::Profile;
use crate::section::StatsOptions;
use crate::section::coverage::{coverage, ContourArc, Coverage};
use crate::terrain::extrados_crown;
use std::fmt::Write;

/// The parts of `line` with `lo ≤ u ≤ hi`, cut at the limits (each segment
/// clipped parametrically; pieces that continue each other are joined).
pub(super) fn clip_u(line: &[Point2], lo: Real, hi: Real) -> Vec<Vec<Point2>> {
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
pub(super) fn height_at(lines: &[Vec<Point2>], u: Real) -> Option<Real> {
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
pub(super) fn mm(v: Real) -> String {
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
pub(super) const WHISKER_BINS: usize = 180;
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
