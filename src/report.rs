//! The monitoring report: one self-contained HTML file (inline CSS and SVG,
//! no script, no network) from a plain [`ReportInput`].
//!
//! It holds, in order: the inputs; the registration (scan→BIM matrix,
//! per-pair residuals, RMS, σ₀, rejected pairs, warnings); the alignment in
//! plan and long section (road, crown and terrain lines against station,
//! vertically exaggerated) with the section stations marked and, for an
//! axis derived from the scan against a design, the as-built axis's lateral
//! and vertical offsets from the design axis along the station (a chart in
//! millimetres, [`AlignmentView::built_axis`]); a summary table
//! of every section; each section's drawing (SVG rendered by the caller,
//! embedded as is) with its statistics; for a simulated scan, the
//! recovered deformation against the truth; and, when monitored
//! ([`Monitoring`]), the epoch tables (per station the sector displacements,
//! the springline chord change and the crown change of each later epoch),
//! the gauge table (minimum clearance and intrusions per station) and the
//! unrolled maps, drawn as SVG cells with a colour bar in millimetres; for a
//! shield tunnel ([`RingsView`]) the rings: their ovality and centre offsets
//! along the tunnel as charts, the ring table, the joints with a step beyond
//! tolerance, the sheets of the rings farthest out of shape, and the ring
//! faces and segment joints drawn on the unrolled maps. Rows out of tolerance are
//! highlighted (class `out`, red background): a section whose largest
//! outward or inward deviation exceeds the tolerance, a truth row whose
//! recovered value misses the truth by more than the tolerance, a pair that
//! registration did not keep, a ring whose centre offset (its distance from
//! the design centre), ovality or one of its joint steps (its ring joint to
//! the next ring, its segment joints) exceeds the ring tolerances.
//!
//! Sign convention (DESIGN.md): deviations are positive outside the design
//! intrados (overbreak, outward displacement), negative inside.

mod chart;

use crate::alignment::Alignment;
use crate::axis::DesignOffset;
use crate::io::write_atomic;
use crate::monitor::{Cell, ColourScale, EpochComparison, GaugeCheck};
use crate::math::{Point2, Real};
use crate::registration::Registration;
use crate::svg::escape;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// One control pair's residual after registration, metres: `T(scan) − BIM`
/// (as [`crate::registration::PairResidual`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualRow {
    /// Pair id.
    pub id: String,
    /// Residual components.
    pub dx: Real,
    /// Residual components.
    pub dy: Real,
    /// Residual components.
    pub dz: Real,
    /// Residual norm.
    pub norm: Real,
    /// Whether the pair was kept by the fit.
    pub inlier: bool,
}

/// The registration part of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct RegistrationSummary {
    /// Per-pair residuals.
    pub residuals: Vec<ResidualRow>,
    /// RMS of the inlier residual norms, metres.
    pub rms: Real,
    /// A-posteriori standard deviation of unit weight σ₀, metres.
    pub sigma0: Real,
    /// Rejected pairs, each with its reason.
    pub rejected: Vec<String>,
    /// The scan→BIM matrix, 16 numbers row-major (PDAL layout).
    pub matrix: [Real; 16],
    /// Warnings (conditioning, reflection fix…).
    pub warnings: Vec<String>,
}

impl RegistrationSummary {
    /// The report's view of a registration result.
    pub fn from_registration(r: &Registration) -> Self {
        RegistrationSummary {
            residuals: r
                .residuals
                .iter()
                .map(|p| ResidualRow {
                    id: p.id.clone(),
                    dx: p.residual.x,
                    dy: p.residual.y,
                    dz: p.residual.z,
                    norm: p.norm,
                    inlier: p.inlier,
                })
                .collect(),
            rms: r.rms,
            sigma0: r.sigma0,
            rejected: r.rejected.iter().map(|x| format!("{}: {}", x.id, x.reason)).collect(),
            matrix: r.transform.to_pdal_matrix(),
            warnings: r.warnings.clone(),
        }
    }
}

/// The alignment drawings' data, world metres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AlignmentView {
    /// The centreline in plan, `(x, y)`.
    pub plan: Vec<Point2>,
    /// The road centreline level against station, `(station, z)`.
    pub road: Vec<Point2>,
    /// The intrados crown level against station, `(station, z)` (may be empty).
    pub crown: Vec<Point2>,
    /// The terrain above the centreline against station, `(station, z)` (may be empty).
    pub terrain: Vec<Point2>,
    /// Marked stations with their plan position, `(station, (x, y))`: the sections.
    pub marks: Vec<(Real, Point2)>,
    /// The as-built axis against the design (an axis derived from the scan
    /// with a design alignment, [`crate::axis::DesignOffset`]), per slice;
    /// `None`: no chart.
    pub built_axis: Option<Vec<DesignOffset>>,
}

impl AlignmentView {
    /// Samples `alignment` every `step` metres of station (and at its end):
    /// the plan, the road level and the crown level `crown_height` above the
    /// road (the intrados crown `h + a` of the profile, e.g. 5.56 m for the
    /// paper's arch), with `marks` (section stations) placed in plan. The
    /// terrain line is left empty for the caller to fill.
    ///
    /// # Errors
    /// A non-positive `step`; a mark outside the alignment.
    pub fn sample(alignment: &Alignment, step: Real, crown_height: Real, marks: &[Real]) -> Result<AlignmentView> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::invalid("step", step, "must be > 0 metres"));
        }
        let (s0, s1) = (alignment.start(), alignment.end());
        let n = ((s1 - s0) / step).ceil().max(1.0) as usize;
        let mut view = AlignmentView::default();
        for k in 0..=n {
            let s = (s0 + step * k as Real).min(s1);
            let p = alignment.position(s)?;
            view.plan.push(Point2::new(p.x, p.y));
            view.road.push(Point2::new(s, p.z));
            view.crown.push(Point2::new(s, p.z + crown_height));
        }
        view.marks = marks
            .iter()
            .map(|&s| alignment.position(s).map(|p| (s, Point2::new(p.x, p.y))))
            .collect::<Result<_>>()?;
        Ok(view)
    }
}

/// A section's statistics, metres and square metres.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionStats {
    /// Station.
    pub station: Real,
    /// Points counted (within the band around the design intrados).
    pub points: usize,
    /// Mean deviation.
    pub mean: Real,
    /// RMS deviation.
    pub rms: Real,
    /// Largest outward deviation (≥ 0 when any point is outside).
    pub max_outward: Real,
    /// Largest inward deviation (≤ 0 when any point is inside).
    pub max_inward: Real,
    /// Overbreak area (scan outside the design), m².
    pub overbreak_area: Real,
    /// Underbreak area (scan inside the design), m².
    pub underbreak_area: Real,
    /// Terrain cover above the crown, metres, when a terrain is given.
    pub cover: Option<Real>,
    /// Share of the design contour's length with scan data (0 to 1).
    pub coverage: Real,
    /// Longest stretch of the contour without scan data, metres.
    pub largest_gap: Real,
}

impl SectionStats {
    /// Whether the largest deviation either way exceeds `tolerance`.
    pub fn out_of_tolerance(&self, tolerance: Real) -> bool {
        self.max_outward.abs() > tolerance || self.max_inward.abs() > tolerance
    }
}

/// One section of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionEntry {
    /// Station.
    pub station: Real,
    /// The section drawing, a complete `<svg>` document (an XML prolog, if
    /// any, is dropped).
    pub svg: String,
    /// Its statistics.
    pub stats: SectionStats,
}

/// A recovered deformation against the truth at one station, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthRow {
    /// Station.
    pub station: Real,
    /// The simulated deformation (deviation) there.
    pub true_deformation: Real,
    /// What the section analysis recovered.
    pub recovered: Real,
}

/// The gauge check of one epoch.
#[derive(Debug, Clone, PartialEq)]
pub struct GaugeTable {
    /// The epoch checked.
    pub epoch: String,
    /// Per station.
    pub checks: Vec<GaugeCheck>,
}

/// An unrolled map (from [`crate::monitor::UnrolledMap::cells`] or
/// `displacement`).
#[derive(Debug, Clone, PartialEq)]
pub struct MapView {
    /// What the map shows.
    pub title: String,
    /// Station of the first column's start, metres.
    pub from: Real,
    /// Cell size along the tunnel, metres.
    pub cell_station: Real,
    /// Cell size around the intrados, metres.
    pub cell_arc: Real,
    /// Station columns.
    pub columns: usize,
    /// Arc rows.
    pub rows: usize,
    /// The cells, column by column, rows from the left wall foot.
    pub cells: Vec<Cell>,
    /// The colour scale.
    pub scale: ColourScale,
}

/// Monitoring over time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Monitoring {
    /// The epoch comparison.
    pub comparison: Option<EpochComparison>,
    /// The gauge check.
    pub gauge: Option<GaugeTable>,
    /// Unrolled maps.
    pub maps: Vec<MapView>,
}

/// A shield tunnel's rings (DESIGN.md "Shield tunnels"): the fits and joint
/// steps of [`crate::rings`], the design circle and layout they were
/// measured against, and the tolerances (metres; ovality dimensionless).
#[derive(Debug, Clone, PartialEq)]
pub struct RingsView {
    /// The ring table, in layout order.
    pub rings: Vec<crate::rings::RingReport>,
    /// The ring and segment joints' steps.
    pub joints: Vec<crate::rings::JointStep>,
    /// The design circle.
    pub design: crate::rings::DesignCircle,
    /// The ring layout (faces and segment joints).
    pub layout: crate::rings::RingLayout,
    /// The tolerances, and with them the rule for what is beyond
    /// ([`crate::rings::Tolerances::ring_beyond`], `joint_beyond`).
    pub tolerances: crate::rings::Tolerances,
}

/// How many ring sheets the report draws: the rings farthest beyond their
/// tolerances, the largest ovality first.
const RING_SHEETS: usize = 3;

impl RingsView {
    /// The largest |step| of ring `number`'s joints: its ring joint to the
    /// next ring and its segment joints.
    fn largest_step(&self, number: i64) -> Option<Real> {
        self.joints.iter().filter(|j| j.ring == number).filter_map(|j| j.max_step).map(Real::abs).reduce(Real::max)
    }

    /// How far ring `r` is out of shape relative to its tolerances (the
    /// largest of |offset_u|, |offset_v| over the offset tolerance and the
    /// ovality over its tolerance).
    fn severity(&self, r: &crate::rings::RingReport) -> Real {
        let t = &self.tolerances;
        let offset = |v: Option<Real>| v.map_or(0.0, |v| v.abs() / t.offset);
        offset(r.offset_u).max(offset(r.offset_v)).max(r.ovality.map_or(0.0, |o| o / t.ovality))
    }
}

/// Everything the report shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportInput {
    /// Title, e.g. the project name.
    pub title: String,
    /// Inputs and settings as `(name, value)` rows (files, unit length, …).
    pub inputs: Vec<(String, String)>,
    /// The registration, if one was run.
    pub registration: Option<RegistrationSummary>,
    /// Plan and long section.
    pub alignment: AlignmentView,
    /// Sections in station order.
    pub sections: Vec<SectionEntry>,
    /// Deviation tolerance, metres.
    pub tolerance: Real,
    /// Recovered vs true deformation, for a simulated scan.
    pub truth: Option<Vec<TruthRow>>,
    /// Epochs, gauge and maps.
    pub monitoring: Monitoring,
    /// A shield tunnel's rings.
    pub rings: Option<RingsView>,
}

const STYLE: &str = "body{font-family:sans-serif;margin:24px;color:#222;max-width:1200px}\
h1{font-size:24px}h2{font-size:19px;border-bottom:1px solid #ccc;padding-bottom:4px;margin-top:32px}\
h3{font-size:16px}table{border-collapse:collapse;margin:8px 0;font-size:13px}\
th,td{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}\
td.l,th.l{text-align:left}tr.out td{background:#f8d0d0;font-weight:bold}\
pre{background:#f4f4f4;padding:8px;font-size:13px}.warn{color:#a33}\
figure{margin:8px 0}figure svg{max-width:100%;height:auto;border:1px solid #ddd}\
.note{font-size:12px;color:#555}";

/// How to read a section sheet ([`crate::svg::section_sheet`]).
const SHEET_NOTE: &str = "<p class=\"note\">Each section sheet shows, on the left, the lining zone: scan points coloured by deviation on a scale of twice the tolerance either way (saturating beyond, colour bar in millimetres), and whiskers drawn from the design intrados along its normal with the median deviation of the points in each stretch of contour, exaggerated by the factor stated on the sheet (the thin line through their tips is the measured contour, exaggerated the same way). Orange marks stretches of the contour without scan data. <em>Coverage</em> is the share of the design contour's length that has scan data (0.1 m cells); it is separate from the density the area integration needs. On the right, an overview to scale shows the lining, the terrain line and the cover above the extrados crown in metres.</p>\n";

fn mm(v: Real) -> String {
    if v.is_finite() { format!("{:.1}", v * 1000.0) } else { "–".into() }
}

fn m3(v: Real) -> String {
    if v.is_finite() { format!("{v:.3}") } else { "–".into() }
}

fn row_class(out: bool) -> &'static str {
    if out { " class=\"out\"" } else { "" }
}

/// The section drawing with any XML prolog or doctype removed, so it can sit
/// inside HTML.
fn inline_svg(svg: &str) -> &str {
    let s = svg.trim_start();
    match s.find("<svg") {
        Some(i) if s.starts_with("<?xml") || s.starts_with("<!DOCTYPE") => &s[i..],
        _ => s,
    }
}

/// Renders the report (module doc) as one HTML document.
///
/// # Examples
/// ```
/// use tunnelscan::report::{render, ReportInput};
/// let html = render(&ReportInput { title: "Demo".into(), tolerance: 0.01, ..ReportInput::default() });
/// assert!(html.starts_with("<!DOCTYPE html>") && html.contains("<h1>Demo</h1>"));
/// ```
pub fn render(input: &ReportInput) -> String {
    let mut h = String::with_capacity(64 * 1024 + input.sections.iter().map(|s| s.svg.len()).sum::<usize>());
    let title = escape(&input.title);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style></head><body>\n<h1>{title}</h1>\n"
    );
    let _ = writeln!(
        h,
        "<p class=\"note\">Deviations are signed distances from the design intrados in the section plane, in millimetres: positive outside (overbreak, outward displacement), negative inside (underbreak, convergence). Tolerance ±{} mm; rows beyond it are highlighted.</p>",
        mm(input.tolerance)
    );
    if !input.sections.is_empty() {
        h.push_str(SHEET_NOTE);
    }
    inputs(&mut h, input);
    registration(&mut h, input);
    alignment(&mut h, input);
    sections(&mut h, input);
    truth(&mut h, input);
    rings(&mut h, input);
    epochs(&mut h, input);
    gauge(&mut h, input);
    maps(&mut h, input);
    h.push_str("</body></html>\n");
    h
}

fn inputs(h: &mut String, input: &ReportInput) {
    if input.inputs.is_empty() {
        return;
    }
    h.push_str("<h2 id=\"inputs\">Inputs</h2>\n<table>\n");
    for (k, v) in &input.inputs {
        let _ = writeln!(h, "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>", escape(k), escape(v));
    }
    h.push_str("</table>\n");
}

fn registration(h: &mut String, input: &ReportInput) {
    let Some(r) = &input.registration else { return };
    h.push_str("<h2 id=\"registration\">Registration (scan → BIM)</h2>\n");
    let _ = writeln!(h, "<p>RMS {} mm, σ₀ {} mm, {} pairs, {} rejected.</p>", mm(r.rms), mm(r.sigma0), r.residuals.len(), r.rejected.len());
    h.push_str("<p>Transform, 4×4 row-major (PDAL <code>filters.transformation</code> layout):</p>\n<pre>");
    for row in r.matrix.chunks(4) {
        let _ = writeln!(h, "{}", row.iter().map(|v| format!("{v:>18.9}")).collect::<Vec<_>>().join(" "));
    }
    h.push_str("</pre>\n<table>\n<tr><th class=\"l\">pair</th><th>dx (mm)</th><th>dy (mm)</th><th>dz (mm)</th><th>|d| (mm)</th><th class=\"l\">used</th></tr>\n");
    for p in &r.residuals {
        let _ = writeln!(
            h,
            "<tr{}><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            row_class(!p.inlier),
            escape(&p.id),
            mm(p.dx),
            mm(p.dy),
            mm(p.dz),
            mm(p.norm),
            if p.inlier { "yes" } else { "rejected" }
        );
    }
    h.push_str("</table>\n");
    for (label, list) in [("Rejected", &r.rejected), ("Warning", &r.warnings)] {
        for w in list {
            let _ = writeln!(h, "<p class=\"warn\">{label}: {}</p>", escape(w));
        }
    }
}

fn alignment(h: &mut String, input: &ReportInput) {
    let a = &input.alignment;
    if a.plan.is_empty() && a.road.is_empty() && a.built_axis.is_none() {
        return;
    }
    h.push_str("<h2 id=\"alignment\">Alignment</h2>\n");
    if !a.plan.is_empty() {
        let _ = writeln!(h, "<figure>{}</figure>", chart::plan(a));
    }
    if !a.road.is_empty() {
        let _ = writeln!(h, "<figure>{}</figure>", chart::long_section(a));
    }
    if let Some(offsets) = &a.built_axis {
        built_axis(h, offsets);
    }
}

/// The as-built axis against the design: a note with the largest offsets
/// and the station shift at the last slice, and the chart of `u` and `v`
/// along the design station, millimetres.
fn built_axis(h: &mut String, offsets: &[DesignOffset]) {
    let largest = |f: fn(&DesignOffset) -> Real| offsets.iter().map(f).fold(0.0, |m: Real, x| if x.abs() > m.abs() { x } else { m });
    let _ = writeln!(
        h,
        "<h3 id=\"built-axis\">As-built axis against the design</h3>\n<p class=\"note\">The axis derived from the scan (one point per slice, {} slices) located on the design alignment: u = lateral offset from the design axis (positive left), v = offset in the design's section plane (positive up), at the design station; station shift = the built axis's horizontal length from its first slice minus the design chainage covered. Largest u {} mm, largest v {} mm; station shift at the last slice {} mm.</p>",
        offsets.len(),
        mm(largest(|o| o.u)),
        mm(largest(|o| o.v)),
        offsets.last().map_or("–".into(), |o| mm(o.station_shift))
    );
    if offsets.is_empty() {
        return;
    }
    let series = |f: fn(&DesignOffset) -> Real| -> Vec<Point2> { offsets.iter().map(|o| Point2::new(o.station, 1000.0 * f(o))).collect() };
    let lines = [
        chart::Series { label: "u (left +)", colour: "#1f4e9c", points: series(|o| o.u) },
        chart::Series { label: "v (up +)", colour: "#e08000", points: series(|o| o.v) },
    ];
    let _ = writeln!(h, "<figure class=\"axis-chart\">{}</figure>", chart::along("As-built axis against the design", "offset from the design axis (mm)", &lines, &[]));
}

fn sections(h: &mut String, input: &ReportInput) {
    if input.sections.is_empty() {
        return;
    }
    let tol = input.tolerance;
    let out = input.sections.iter().filter(|s| s.stats.out_of_tolerance(tol)).count();
    let _ = writeln!(h, "<h2 id=\"sections\">Sections</h2>\n<p>{} sections, {out} beyond ±{} mm.</p>", input.sections.len(), mm(tol));
    h.push_str("<table>\n<tr><th>station (m)</th><th>points</th><th>mean (mm)</th><th>RMS (mm)</th><th>max out (mm)</th><th>max in (mm)</th><th>overbreak (m²)</th><th>underbreak (m²)</th><th>cover (m)</th><th>coverage</th><th>largest gap (m)</th></tr>\n");
    for (i, s) in input.sections.iter().enumerate() {
        let st = &s.stats;
        let _ = writeln!(
            h,
            "<tr{}><td><a href=\"#section-{i}\">{:.3}</a></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.0} %</td><td>{:.2}</td></tr>",
            row_class(st.out_of_tolerance(tol)),
            s.station,
            st.points,
            mm(st.mean),
            mm(st.rms),
            mm(st.max_outward),
            mm(st.max_inward),
            m3(st.overbreak_area),
            m3(st.underbreak_area),
            st.cover.map_or("–".into(), |c| format!("{c:.2}")),
            100.0 * st.coverage,
            st.largest_gap
        );
    }
    h.push_str("</table>\n");
    for (i, s) in input.sections.iter().enumerate() {
        let st = &s.stats;
        let flag = if st.out_of_tolerance(tol) { " <span class=\"warn\">(beyond tolerance)</span>" } else { "" };
        let _ = writeln!(
            h,
            "<h3 id=\"section-{i}\">Station {:.3} m{flag}</h3>\n<figure class=\"section\">{}</figure>\n<p>{} points; mean {} mm, RMS {} mm, max outward {} mm, max inward {} mm.</p>",
            s.station,
            inline_svg(&s.svg),
            st.points,
            mm(st.mean),
            mm(st.rms),
            mm(st.max_outward),
            mm(st.max_inward)
        );
    }
}

fn truth(h: &mut String, input: &ReportInput) {
    let Some(rows) = &input.truth else { return };
    let tol = input.tolerance;
    h.push_str("<h2 id=\"truth\">Recovered vs simulated deformation</h2>\n<table>\n<tr><th>station (m)</th><th>true (mm)</th><th>recovered (mm)</th><th>error (mm)</th></tr>\n");
    for r in rows {
        let err = r.recovered - r.true_deformation;
        let _ = writeln!(
            h,
            "<tr{}><td>{:.3}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            row_class(err.is_nan() || err.abs() > tol),
            r.station,
            mm(r.true_deformation),
            mm(r.recovered),
            mm(err)
        );
    }
    h.push_str("</table>\n");
}

/// `v` in millimetres, or `–` with the reason as a tooltip.
fn change_cell(c: &crate::monitor::Change) -> String {
    match (c.value, &c.reason) {
        (Some(v), _) => format!("<td>{}</td>", mm(v)),
        (None, r) => format!("<td title=\"{}\">–</td>", escape(r.as_deref().unwrap_or("no value"))),
    }
}

fn epochs(h: &mut String, input: &ReportInput) {
    let Some(cmp) = &input.monitoring.comparison else { return };
    let tol = input.tolerance;
    h.push_str("<h2 id=\"epochs\">Epochs: what moved since the first scan</h2>\n");
    let _ = writeln!(
        h,
        "<p class=\"note\">Epochs {}; displacements of each later epoch relative to {}, millimetres along the design normal, positive outward: per angular sector of {}° (angles at the profile centre from the crown, positive to the left: +90° left springline, −90° right), the median of the later epoch's deviations minus the first's (– where an epoch has fewer than {} points; hover for the reason); the springline chord change (negative = closing) and the crown height change (negative = settlement). Rows with a change beyond ±{} mm are highlighted.</p>",
        escape(&cmp.labels.join(", ")),
        escape(&cmp.labels[0]),
        cmp.sector_deg,
        cmp.min_points,
        mm(tol)
    );
    // Only the sectors that hold a value somewhere (the floor has none).
    let Some(first) = cmp.stations.first() else { return };
    for (e, label) in cmp.labels.iter().enumerate().skip(1) {
        let shown: Vec<usize> = (0..first.sectors.len()).filter(|&k| cmp.stations.iter().any(|s| s.sectors.get(k).is_some_and(|x| x.displacement[e - 1].value.is_some()))).collect();
        let _ = writeln!(h, "<h3>{} relative to {}</h3>\n<table class=\"epoch-table\" data-epoch=\"{}\">", escape(label), escape(&cmp.labels[0]), escape(label));
        h.push_str("<tr><th>station (m)</th><th>chord change (mm)</th><th>crown change (mm)</th>");
        for &k in &shown {
            let sec = &first.sectors[k];
            let _ = write!(h, "<th>{:.0}°…{:.0}°</th>", sec.from_deg, sec.to_deg);
        }
        h.push_str("</tr>\n");
        for st in &cmp.stations {
            let moved = [&st.springline_chord_change[e - 1], &st.crown_change[e - 1]]
                .into_iter()
                .chain(st.sectors.iter().map(|s| &s.displacement[e - 1]))
                .any(|c| c.value.is_some_and(|v| v.abs() > tol));
            let _ = write!(
                h,
                "<tr{} data-station=\"{}\"><td>{:.3}</td>{}{}",
                row_class(moved),
                st.station,
                st.station,
                change_cell(&st.springline_chord_change[e - 1]),
                change_cell(&st.crown_change[e - 1])
            );
            for &k in &shown {
                h.push_str(&st.sectors.get(k).map_or("<td>–</td>".into(), |s| change_cell(&s.displacement[e - 1])));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
}

fn gauge(h: &mut String, input: &ReportInput) {
    let Some(g) = &input.monitoring.gauge else { return };
    let intruding = g.checks.iter().filter(|c| !c.intrusions.is_empty()).count();
    let _ = writeln!(
        h,
        "<h2 id=\"gauge\">Clearance gauge ({})</h2>\n<p class=\"note\">Per station the minimum clearance between the gauge and the measured lining (median of 1° bins), metres, negative = intrusion, and the points inside the gauge; {intruding} station(s) with intrusions (highlighted).</p>\n<table class=\"gauge-table\">\n<tr><th>station (m)</th><th>points</th><th>min clearance (mm)</th><th>at (°)</th><th>intruding points</th><th>deepest (mm)</th></tr>",
        escape(&g.epoch)
    );
    for c in &g.checks {
        let deepest = c.intrusions.iter().map(|i| i.clearance).fold(Real::NAN, Real::min);
        let _ = writeln!(
            h,
            "<tr{}><td>{:.3}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            row_class(!c.intrusions.is_empty()),
            c.station,
            c.points,
            c.min_clearance.map_or("–".into(), mm),
            c.at_deg.map_or("–".into(), |a| format!("{a:.0}")),
            c.intrusions.len(),
            mm(deepest)
        );
    }
    h.push_str("</table>\n");
}

fn maps(h: &mut String, input: &ReportInput) {
    if input.monitoring.maps.is_empty() {
        return;
    }
    let overlay = input.rings.as_ref().and_then(joint_overlay);
    h.push_str("<h2 id=\"maps\">Unrolled maps</h2>\n<p class=\"note\">The intrados unwrapped along the alignment: station to the right, arc length along the design contour downwards from the left wall foot over the crown to the right wall foot. Colour = mean value of the cell, blue inward, red outward, saturating at the ends of the bar; blank cells have no scan data.</p>\n");
    if overlay.is_some() {
        h.push_str("<p class=\"note\">Thin vertical lines: the ring faces; black strokes: the segment joints of each ring (key rotation included); magenta rings: joint steps beyond tolerance.</p>\n");
    }
    for m in &input.monitoring.maps {
        let _ = writeln!(h, "<h3>{}</h3>\n<figure>{}</figure>", escape(&m.title), chart::unrolled(m, overlay.as_ref()));
    }
}

/// `v` (dimensionless) in per mille, or `–`.
fn per_mille(v: Option<Real>) -> String {
    v.map_or("–".into(), |x| format!("{:.2}", 1000.0 * x))
}

fn opt_mm(v: Option<Real>) -> String {
    v.map_or("–".into(), mm)
}

fn rings(h: &mut String, input: &ReportInput) {
    let Some(view) = &input.rings else { return };
    let t = &view.tolerances;
    let (tol_o, tol_v, tol_s) = (t.offset, t.ovality, t.step);
    let out: Vec<bool> = view.rings.iter().map(|r| t.ring_beyond(r) || view.joints.iter().any(|j| j.ring == r.ring && t.joint_beyond(j))).collect();
    let fitted = view.rings.iter().filter(|r| r.fit.is_some()).count();
    let _ = writeln!(
        h,
        "<h2 id=\"rings\">Rings</h2>\n<p class=\"note\">Each segment ring fitted in the section plane of its mid station (design circle R = {} m, D = {} m): offset_u, offset_v = fitted centre minus design centre (u positive left, v up), diameters = chords through the fitted centre along u and v, major axis angle from the horizontal (positive when the +u end is higher), ovality = (major − minor)/D in ‰. Joint steps = the later side's median radial distance from the design axis minus the earlier's (ring i+1 minus ring i; at a segment joint the segment at the larger angle minus the other), positive outward. Tolerances: centre offset ±{} mm along u and along v, ovality {} ‰, joint step ±{} mm; {} rings, {fitted} fitted, {} beyond tolerance (highlighted).</p>",
        view.design.radius,
        view.design.diameter(),
        mm(tol_o),
        per_mille(Some(tol_v)),
        mm(tol_s),
        view.rings.len(),
        out.iter().filter(|o| **o).count()
    );
    let series = |f: &dyn Fn(&crate::rings::RingReport) -> Option<Real>| -> Vec<Point2> {
        view.rings.iter().filter_map(|r| Some(Point2::new(r.station?, f(r)?))).collect()
    };
    let ovality = [chart::Series { label: "ovality", colour: "#1f4e9c", points: series(&|r| r.ovality.map(|o| 1000.0 * o)) }];
    let _ = writeln!(h, "<figure class=\"ring-chart\">{}</figure>", chart::along("Ovality along the tunnel", "ovality (‰)", &ovality, &[1000.0 * tol_v]));
    let offsets = [
        chart::Series { label: "offset_u (left +)", colour: "#1f4e9c", points: series(&|r| r.offset_u.map(|o| 1000.0 * o)) },
        chart::Series { label: "offset_v (up +)", colour: "#e08000", points: series(&|r| r.offset_v.map(|o| 1000.0 * o)) },
    ];
    let _ = writeln!(h, "<figure class=\"ring-chart\">{}</figure>", chart::along("Ring centre offset along the tunnel", "offset (mm)", &offsets, &[1000.0 * tol_o, -1000.0 * tol_o]));
    h.push_str("<table class=\"ring-table\">\n<tr><th>ring</th><th>station (m)</th><th>points</th><th class=\"l\">fit</th><th>offset_u (mm)</th><th>offset_v (mm)</th><th>diameter_h (m)</th><th>diameter_v (m)</th><th>major (m)</th><th>minor (m)</th><th>major axis (°)</th><th>ovality (‰)</th><th>RMS (mm)</th><th>coverage (°)</th><th>largest step (mm)</th></tr>\n");
    let m4 = |v: Option<Real>| v.map_or("–".into(), |x| format!("{x:.4}"));
    for (r, &o) in view.rings.iter().zip(&out) {
        let fit = match (&r.fit, &r.reason) {
            (Some(f), None) => escape(f),
            (f, Some(why)) => format!("<span title=\"{}\">{}</span>", escape(why), escape(f.unwrap_or("–"))),
            (None, None) => "–".into(),
        };
        let _ = writeln!(
            h,
            "<tr{} data-ring=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{fit}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.0}</td><td>{}</td></tr>",
            row_class(o),
            r.ring,
            r.ring,
            r.station.map_or("–".into(), |s| format!("{s:.3}")),
            r.points,
            opt_mm(r.offset_u),
            opt_mm(r.offset_v),
            m4(r.diameter_h),
            m4(r.diameter_v),
            m4(r.major),
            m4(r.minor),
            r.major_axis_deg.map_or("–".into(), |a| format!("{a:.1}")),
            per_mille(r.ovality),
            opt_mm(r.rms),
            r.coverage_deg,
            opt_mm(view.largest_step(r.ring))
        );
    }
    h.push_str("</table>\n");
    let beyond: Vec<&crate::rings::JointStep> = view.joints.iter().filter(|j| t.joint_beyond(j)).collect();
    let _ = writeln!(h, "<h3>Joint steps beyond ±{} mm</h3>", mm(tol_s));
    if beyond.is_empty() {
        h.push_str("<p>None.</p>\n");
    } else {
        h.push_str("<table class=\"joint-table\">\n<tr><th class=\"l\">joint</th><th>rings</th><th>station (m)</th><th>at (°)</th><th>step (mm)</th></tr>\n");
        for j in beyond {
            let rings = j.next_ring.map_or(format!("{}", j.ring), |n| format!("{} → {n}", j.ring));
            let _ = writeln!(
                h,
                "<tr class=\"out\"><td class=\"l\">{}</td><td>{rings}</td><td>{:.3}</td><td>{}</td><td>{}</td></tr>",
                j.kind.name(),
                j.station,
                j.max_step_deg.map_or("–".into(), |a| format!("{a:.1}")),
                opt_mm(j.max_step)
            );
        }
        h.push_str("</table>\n");
    }
    let mut worst: Vec<&crate::rings::RingReport> = view.rings.iter().filter(|r| r.fit.is_some()).collect();
    worst.sort_by(|a, b| view.severity(b).total_cmp(&view.severity(a)));
    if !worst.is_empty() {
        h.push_str("<h3>Ring sheets (the rings farthest out of shape)</h3>\n");
    }
    for r in worst.into_iter().take(RING_SHEETS) {
        let joints = view.layout.rings().iter().find(|l| l.number == r.ring).map_or_else(Vec::new, |l| view.layout.ring_joints_deg(l));
        if let Some(svg) = crate::svg::ring_sheet(&view.design, r, &joints) {
            let _ = writeln!(h, "<figure class=\"ring\">{svg}</figure>");
        }
    }
}

/// The ring faces, segment joints and out-of-tolerance steps of `view` on
/// the unrolled map's axes (arc from the left end of the developed
/// intrados, [`crate::profile::Developed`] of the design circle).
fn joint_overlay(view: &RingsView) -> Option<chart::JointOverlay> {
    use crate::profile::{CircleParams, Developed, Profile};
    let d = view.design;
    // The lining's thickness does not enter the intrados' development.
    let circle = Profile::Circle(CircleParams { radius: d.radius, lining_thickness: 0.1 * d.radius, centre_height: d.centre.y, invert: d.invert });
    let developed = Developed::new(&circle).ok()?;
    let arc = |deg: Real| developed.position(&(d.centre + crate::profile::angle_direction(deg) * d.radius));
    let rings = view.layout.rings();
    let mut o = chart::JointOverlay { faces: rings.iter().map(|r| r.start).chain(rings.last().map(|r| r.end)).collect(), ..chart::JointOverlay::default() };
    for r in rings {
        o.joints.extend(view.layout.ring_joints_deg(r).into_iter().filter_map(|j| arc(j).map(|a| (r.start, r.end, a))));
    }
    for j in view.joints.iter().filter(|j| view.tolerances.joint_beyond(j)) {
        if let Some(a) = j.max_step_deg.and_then(arc) {
            o.steps.push((j.station, a));
        }
    }
    Some(o)
}

/// Renders and writes the report to `path` atomically.
///
/// # Errors
/// [`Error::Io`] naming the file; `path` is then untouched.
pub fn write(path: &Path, input: &ReportInput) -> Result<()> {
    let html = render(input);
    write_atomic(path, |w| w.write_all(html.as_bytes()).map_err(|e| Error::io(path, e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(station: Real, max_in: Real) -> SectionStats {
        SectionStats {
            station,
            points: 100,
            mean: -0.001,
            rms: 0.002,
            max_outward: 0.004,
            max_inward: max_in,
            overbreak_area: 0.01,
            underbreak_area: 0.02,
            cover: Some(30.0),
            coverage: 1.0,
            largest_gap: 0.0,
        }
    }

    #[test]
    fn sampled_view_follows_the_alignment() {
        use crate::alignment::Pile;
        use crate::math::Point3;
        let a = Alignment::new(vec![
            Pile { station: 0.0, point: Point3::new(512_000.0, 3_400_000.0, 300.0) },
            Pile { station: 95.0, point: Point3::new(512_095.0, 3_400_000.0, 301.425) },
        ])
        .unwrap();
        let v = AlignmentView::sample(&a, 10.0, 5.56, &[50.0]).unwrap();
        assert_eq!(v.plan.len(), 11);
        assert_eq!(v.road.last().unwrap().x, 95.0);
        assert!((v.crown[0].y - 305.56).abs() < 1e-9);
        assert!((v.marks[0].1.x - 512_050.0).abs() < 1e-9);
        assert!(AlignmentView::sample(&a, 10.0, 5.56, &[200.0]).is_err());
    }

    #[test]
    fn summary_of_a_registration_keeps_residuals_and_matrix() {
        use crate::math::Point3;
        use crate::registration::{register, ControlPair};
        let pts = [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (0.0, 5.0, 0.0), (0.0, 0.0, 3.0), (4.0, 4.0, 1.0)];
        let pairs: Vec<ControlPair> = pts
            .iter()
            .enumerate()
            .map(|(i, &(x, y, z))| ControlPair::new(format!("p{i}"), Point3::new(x, y, z), Point3::new(x + 100.0, y, z)))
            .collect();
        let r = register(&pairs, &Default::default()).unwrap();
        let s = RegistrationSummary::from_registration(&r);
        assert_eq!(s.residuals.len(), 5);
        assert!((s.matrix[3] - 100.0).abs() < 1e-9);
        assert!(s.residuals.iter().all(|p| p.inlier && p.norm < 1e-9));
    }

    #[test]
    fn out_of_tolerance_rows_are_highlighted_and_text_is_escaped() {
        let input = ReportInput {
            title: "A <b> & C".into(),
            inputs: vec![("scan".into(), "x<y>.las".into())],
            sections: vec![
                SectionEntry { station: 100.0, svg: "<?xml version=\"1.0\"?><svg id=\"s1\"></svg>".into(), stats: stats(100.0, -0.005) },
                SectionEntry { station: 260.0, svg: "<svg id=\"s2\"></svg>".into(), stats: stats(260.0, -0.016) },
            ],
            tolerance: 0.01,
            truth: Some(vec![TruthRow { station: 260.0, true_deformation: -0.015, recovered: -0.0148 }]),
            ..ReportInput::default()
        };
        let html = render(&input);
        assert!(html.contains("<h1>A &lt;b&gt; &amp; C</h1>"));
        assert!(html.contains("x&lt;y&gt;.las"));
        assert!(!html.contains("<?xml"));
        assert!(html.contains("<svg id=\"s1\">") && html.contains("<svg id=\"s2\">"));
        assert_eq!(html.matches("<tr class=\"out\">").count(), 1);
        assert!(html.contains("<tr class=\"out\"><td><a href=\"#section-1\">260.000</a>"));
        assert!(html.contains("<td>-16.0</td>"));
        assert!(!html.contains("<script"));
    }

    #[test]
    fn the_built_axis_against_the_design_is_charted_in_millimetres() {
        // Planted offsets: u = 12.3 mm at station 20 (the largest), v = −4 mm
        // throughout, the station shift growing to 2.5 mm.
        let offsets: Vec<DesignOffset> = (0..=10)
            .map(|k| {
                let s = 10.0 * k as Real;
                DesignOffset { station: s, u: 0.0123 * (1.0 - (s - 20.0).abs() / 80.0), v: -0.004, station_shift: 0.00025 * k as Real }
            })
            .collect();
        let input = ReportInput { alignment: AlignmentView { built_axis: Some(offsets), ..AlignmentView::default() }, tolerance: 0.01, ..ReportInput::default() };
        let html = render(&input);
        assert!(html.contains("<h2 id=\"alignment\">") && html.contains("<h3 id=\"built-axis\">"));
        assert!(html.contains("Largest u 12.3 mm, largest v -4.0 mm; station shift at the last slice 2.5 mm"), "{html}");
        let chart = html.split("<figure class=\"axis-chart\">").nth(1).unwrap().split("</figure>").next().unwrap();
        assert_eq!(chart.matches("<circle").count(), 22);
        assert!(chart.contains("— u (left +)") && chart.contains("— v (up +)") && chart.contains("offset from the design axis (mm)"));
        assert!(!chart.contains("class=\"limit\""));
        // Without it, no chart and no alignment section of its own.
        let plain = render(&ReportInput { tolerance: 0.01, ..ReportInput::default() });
        assert!(!plain.contains("built-axis") && !plain.contains("axis-chart") && !plain.contains("id=\"alignment\""));
    }
}
