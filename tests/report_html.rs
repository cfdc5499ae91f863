//! The HTML report renders in a real browser: headless Chromium takes a
//! screenshot that is not blank, and the file holds the section drawings and
//! the tables, with no script and no network reference. Skips (with a note)
//! when Chromium or python3 is absent.

mod support;

use std::path::Path;
use std::process::Command;
use tunnelscan::math::{Point2, Real};
use tunnelscan::profile::{ArchParams, Profile};
use tunnelscan::monitor::{Cell, ColourScale, GaugeCheck, Intrusion};
use tunnelscan::report::{
    AlignmentView, GaugeTable, MapView, Monitoring, RegistrationSummary, ReportInput, ResidualRow, RingsView, SectionEntry, SectionStats, TruthRow,
};
use tunnelscan::rings::{fit_ring, DesignCircle, FitOptions, JointKind, JointStep, RingLayout, RingReport};
use tunnelscan::section::coverage::ContourArc;
use tunnelscan::svg::{section_sheet, DeviationScale, SectionLayers, SectionNotes};

/// A section sheet of the paper's arch scanned all round, every point moved
/// along the design normal by `settlement · max(n_v, 0)²` (the simulator's
/// crown settlement), under a flat terrain `cover` above the extrados crown.
fn sheet(station: Real, settlement: Real, cover: Real) -> String {
    let params = ArchParams::PAPER;
    let profile = Profile::Arch(params);
    let arc = ContourArc::new(&profile.intrados());
    let points: Vec<(Point2, Real)> = (0..4000)
        .map(|j| {
            let (q, n) = arc.at(arc.length() * (j as Real + 0.5) / 4000.0);
            let d = settlement * n.y.max(0.0).powi(2);
            (q + n * d, d)
        })
        .collect();
    let top = params.wall_height + params.arch_radius + cover;
    let terrain = vec![vec![Point2::new(-50.0, top), Point2::new(50.0, top)]];
    let title = format!("Section at station {station:.3} (normal plane)");
    let layers = SectionLayers { profile: &profile, points: &points, band: 0.5, bim: &[], terrain: &terrain, title: &title, subtitle: &[] };
    section_sheet(&layers, &SectionNotes { scale: DeviationScale::new(0.01).unwrap(), cover: Some(cover) })
}


fn sample_input() -> ReportInput {
    let plan: Vec<Point2> = (0..=50)
        .map(|k| {
            let s = 10.0 * k as Real;
            Point2::new(512_000.0 + s * 0.866, 3_400_000.0 + s * 0.5 - (s / 200.0).powi(2) * 10.0)
        })
        .collect();
    let road: Vec<Point2> = (0..=50).map(|k| Point2::new(10.0 * k as Real, 300.0 + 0.15 * k as Real)).collect();
    let crown: Vec<Point2> = road.iter().map(|p| Point2::new(p.x, p.y + 5.56)).collect();
    let terrain: Vec<Point2> =
        road.iter().map(|p| Point2::new(p.x, p.y + 6.8 + 55.0 * (std::f64::consts::PI * p.x / 500.0).sin())).collect();
    let stations = [100.0, 260.0, 400.0];
    let sections = stations
        .iter()
        .enumerate()
        .map(|(i, &s)| SectionEntry {
            station: s,
            svg: sheet(s, if s == 260.0 { -0.015 } else { 0.0 }, 20.0 + s / 10.0).replacen("<svg ", &format!("<svg id=\"drawing-{i}\" "), 1),
            stats: SectionStats {
                station: s,
                points: 4000 + i,
                mean: if s == 260.0 { -0.012 } else { 0.0001 },
                rms: 0.002,
                max_outward: 0.006,
                max_inward: if s == 260.0 { -0.019 } else { -0.006 },
                overbreak_area: 0.001,
                underbreak_area: 0.03,
                cover: Some(20.0 + s / 10.0),
                coverage: 1.0,
                largest_gap: 0.0,
            },
        })
        .collect();
    ReportInput {
        title: "Demo tunnel — scan vs BIM".into(),
        inputs: vec![("piles".into(), "piles.csv".into()), ("unit length".into(), "5 m".into())],
        registration: Some(RegistrationSummary {
            residuals: (0..9)
                .map(|k| ResidualRow {
                    id: format!("pair-{k}"),
                    dx: 0.001,
                    dy: -0.0005,
                    dz: 0.0002,
                    norm: 0.0011,
                    inlier: k != 4,
                })
                .collect(),
            rms: 0.0012,
            sigma0: 0.0009,
            rejected: vec!["pair-4: residual 0.31 m > 0.05 m".into()],
            matrix: [1.0, 0.0, 0.0, 512_000.0, 0.0, 1.0, 0.0, 3_400_000.0, 0.0, 0.0, 1.0, 300.0, 0.0, 0.0, 0.0, 1.0],
            warnings: vec!["weak roll".into()],
        }),
        alignment: AlignmentView {
            marks: stations.iter().map(|&s| (s, plan[(s / 10.0) as usize])).collect(),
            plan,
            road,
            crown,
            terrain,
            built_axis: None,
        },
        sections,
        tolerance: 0.01,
        truth: Some(vec![
            TruthRow { station: 100.0, true_deformation: 0.0, recovered: 0.0002 },
            TruthRow { station: 260.0, true_deformation: -0.015, recovered: -0.0147 },
        ]),
        monitoring: Monitoring {
            comparison: None,
            gauge: Some(GaugeTable {
                epoch: "2026".into(),
                checks: vec![
                    GaugeCheck { station: 100.0, points: 900, min_clearance: Some(0.106), at_deg: Some(31.0), intrusions: vec![] },
                    GaugeCheck {
                        station: 260.0,
                        points: 900,
                        min_clearance: Some(-0.004),
                        at_deg: Some(-30.0),
                        intrusions: vec![Intrusion { u: -2.0, v: 4.9, clearance: -0.004 }],
                    },
                ],
            }),
            maps: vec![MapView {
                title: "Unrolled map: deviation".into(),
                from: 0.0,
                cell_station: 10.0,
                cell_arc: 1.0,
                columns: 50,
                rows: 16,
                cells: (0..50)
                    .flat_map(|i| (0..16).map(move |j| Cell { station: 10.0 * i as Real + 5.0, arc: j as Real + 0.5, value: (j != 3).then_some(if i == 26 { -0.015 } else { 0.0 }), count: 10 }))
                    .collect(),
                scale: ColourScale { limit: 0.015 },
            }],
        },
        rings: None,
    }
}

/// Twelve 1.2 m rings of R = 2.75 m from station 0, each fitted from points
/// on its planted ellipse: ring 4 ovalised 7 ‰ (beyond 5 ‰), ring 9 sunk by
/// 60 mm (beyond 50 mm), the rest within tolerance; an 8 mm step at the joint
/// 6 → 7 (beyond 5 mm) and a 2 mm one at a segment joint of ring 2.
fn rings_view() -> RingsView {
    let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, Some(-2.0)).unwrap();
    let layout = RingLayout::regular(1.2, 1, 0.0, 14.0, &[0.0, 67.5, 135.0, -135.0, -67.5]).unwrap();
    let rings = layout
        .rings()
        .iter()
        .map(|r| {
            let (ovality, sink) = match r.number {
                4 => (0.007, 0.0),
                9 => (0.002, 0.06),
                n => (0.001 * (n % 3) as Real, 0.0),
            };
            let (a, b) = (2.75 * (1.0 + 0.5 * ovality), 2.75 * (1.0 - 0.5 * ovality));
            let pts: Vec<Point2> = (0..600)
                .map(|k| (k as Real * 0.45 - 135.0).to_radians())
                .map(|t| Point2::new(0.003 + a * t.sin(), -sink + b * t.cos()))
                .collect();
            RingReport::new(r.number, Some(r.mid()), &fit_ring(&pts, &design, &FitOptions::default()))
        })
        .collect();
    let joint = |kind: JointKind, ring: i64, step: Real| JointStep {
        kind,
        ring,
        next_ring: (kind == JointKind::Ring).then_some(ring + 1),
        station: 1.2 * ring as Real,
        angle_deg: (kind == JointKind::Segment).then_some(67.5),
        max_step: Some(step),
        max_step_deg: Some(45.0),
        sectors: vec![],
    };
    RingsView {
        rings,
        joints: vec![joint(JointKind::Ring, 6, 0.008), joint(JointKind::Segment, 2, 0.002), joint(JointKind::Ring, 1, 0.001)],
        design,
        layout,
        tolerances: tunnelscan::rings::Tolerances { offset: 0.05, ovality: 0.005, step: 0.005 },
    }
}

#[test]
fn ring_section_tables_charts_sheets_and_joints_on_the_map() {
    let mut input = sample_input();
    input.rings = Some(rings_view());
    let html = tunnelscan::report::render(&input);
    assert!(html.contains("<h2 id=\"rings\">Rings</h2>"));
    // One row per ring; rings 4 (ovality), 6 (its joint's 8 mm step) and 9 (offset) highlighted.
    for n in 1..=12 {
        assert!(html.contains(&format!("data-ring=\"{n}\"><td>{n}</td>")), "row of ring {n}");
    }
    let out: Vec<&str> = html.split("<tr class=\"out\" data-ring=\"").skip(1).map(|r| r.split('"').next().unwrap()).collect();
    assert_eq!(out, ["4", "6", "9"]);
    assert!(html.contains("<td>7.00</td>"), "ring 4's ovality in ‰");
    assert!(html.contains("<td>-60.0</td>"), "ring 9's offset_v in mm");
    // The beyond-tolerance joint table holds the 8 mm ring joint only.
    let joints = html.split("class=\"joint-table\"").nth(1).unwrap().split("</table>").next().unwrap();
    assert_eq!(joints.matches("<tr class=\"out\">").count(), 1);
    assert!(joints.contains("6 → 7") && joints.contains("<td>8.0</td>"));
    // Two charts, three ring sheets (ring 4 first: 7 ‰ of 5 ‰ beats 60 mm of 50 mm), the factor stated.
    assert_eq!(html.matches("<figure class=\"ring-chart\">").count(), 2);
    let sheets: Vec<&str> = html.split("<svg class=\"ring-sheet\" data-ring=\"").skip(1).collect();
    assert_eq!(sheets.len(), 3);
    assert!(sheets[0].starts_with("4\"") && sheets[1].starts_with("9\""), "{}", &sheets[0][..20]);
    // Ring 4's largest radial difference: a − R + 3 mm = 2.75 · 3.5 ‰ + 3 mm = 12.6 mm;
    // the round factor drawing it at most D/15 = 0.367 m long is 20 (×50 would be 0.63 m).
    assert!(sheets[0].contains("data-exaggeration=\"20\"") && sheets[0].contains("exaggerated ×20"));
    assert!(sheets[0].contains("exaggerated ×") && sheets[0].contains("class=\"fitted-ring\"") && sheets[0].matches("class=\"segment-joint\"").count() == 5);
    // The map carries the 13 ring faces, 12 × 5 segment joints (all above the bed) and the step.
    assert!(html.contains("class=\"ring-joints\" data-faces=\"13\" data-segment-joints=\"60\""), "{}", html.split("ring-joints").nth(1).map_or("", |s| &s[..80]));
    assert_eq!(html.matches("class=\"joint-step\"").count(), 1);
    // Every SVG of the ring section and the map is well-formed XML.
    let section = &html[html.find("<h2 id=\"rings\">").unwrap()..];
    let mut count = 0;
    for part in section.split("<svg").skip(1) {
        let svg = format!("<svg{}", &part[..part.find("</svg>").unwrap() + 6]);
        roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{e}: {}", &svg[..200]));
        count += 1;
    }
    assert!(count >= 6, "{count} drawings");
    // Without rings, no ring section and no joints on the map.
    let plain = tunnelscan::report::render(&sample_input());
    assert!(!plain.contains("id=\"rings\"") && !plain.contains("ring-joints"));
}

#[test]
fn report_holds_every_section_drawing_and_table() {
    let html = tunnelscan::report::render(&sample_input());
    for i in 0..3 {
        assert!(html.contains(&format!("<svg id=\"drawing-{i}\"")), "section drawing {i} missing");
    }
    assert!(html.contains("id=\"registration\"") && html.contains("pair-8"));
    assert!(html.contains("Recovered vs simulated deformation"));
    assert!(html.contains("Plan (centreline") && html.contains("Long section"));
    // Each sheet: the tolerance scale, full coverage, the cover dimensioned;
    // the settled section's crown whisker at −15 mm, the others at 0.
    assert_eq!(html.matches("class=\"section-sheet\" data-tolerance-mm=\"10\" data-exaggeration=\"20\" data-coverage=\"1.0000\"").count(), 3);
    for s in [100.0, 260.0, 400.0] {
        assert!(html.contains(&format!("data-cover-m=\"{:.3}\"", 20.0 + s / 10.0)), "cover at {s}");
    }
    let crown_bin = |svg: &str| {
        // The bin (of 180 equal ones) holding the crown, h + πa/2 along a
        // contour 2h + πa + 2a long; every bin has a whisker here.
        let (h, a) = (ArchParams::PAPER.wall_height, ArchParams::PAPER.inner_radius());
        let pi = std::f64::consts::PI;
        let bin = ((h + pi * a / 2.0) / ((2.0 * h + pi * a + 2.0 * a) / 180.0)) as usize;
        let w = svg.split("<line class=\"whisker\"").nth(bin + 1).unwrap();
        w.split("data-deviation-mm=\"").nth(1).unwrap().split('"').next().unwrap().parse::<Real>().unwrap()
    };
    let sheets: Vec<&str> = html.split("<svg id=\"drawing-").skip(1).collect();
    assert!((crown_bin(sheets[1]) + 15.0).abs() < 0.1, "{}", crown_bin(sheets[1]));
    assert!(crown_bin(sheets[0]).abs() < 1e-9 && crown_bin(sheets[2]).abs() < 1e-9);
    assert!(html.contains("<em>Coverage</em> is the share of the design contour"));
    // Section 260 (max inward −19 mm) and the rejected pair are highlighted.
    // The 260 m section and the truth row beyond tolerance, and the intruding gauge station.
    assert_eq!(html.matches("<tr class=\"out\">").count(), 3);
    assert!(html.contains("class=\"gauge-table\"") && html.contains("<td>-4.0</td>"));
    // The map: 50 × 16 cells, row 3 blank; runs of one colour per row.
    assert!(html.contains("class=\"unrolled-map\" data-cells=\"750\""));
    assert!(html.contains("−15 mm</text>") && html.contains("+15 mm</text>"));
    // No script, and the only URLs are SVG namespace names (never fetched).
    assert!(!html.contains("<script"));
    assert_eq!(html.matches("http").count(), html.matches("http://www.w3.org/2000/svg").count());
}

/// Decodes an 8-bit RGB/RGBA PNG with python3's zlib and returns the
/// fraction of pixels that are not white, or `None` if python3 is missing.
fn ink_fraction(png: &Path) -> Option<Real> {
    let script = r#"
import sys, zlib, struct
data = open(sys.argv[1], 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n'
pos, idat, w, h, ct = 8, b'', 0, 0, 0
while pos < len(data):
    n, kind = struct.unpack('>I4s', data[pos:pos+8]); body = data[pos+8:pos+8+n]; pos += 12 + n
    if kind == b'IHDR':
        w, h, depth, ct = struct.unpack('>IIBB', body[:10]); assert depth == 8 and ct in (2, 6)
    elif kind == b'IDAT':
        idat += body
bpp = 3 if ct == 2 else 4
raw = zlib.decompress(idat); stride = w * bpp
prev = bytearray(stride); ink = 0; i = 0
for y in range(h):
    f = raw[i]; line = bytearray(raw[i+1:i+1+stride]); i += 1 + stride
    for x in range(stride):
        a = line[x-bpp] if x >= bpp else 0; b = prev[x]; c = prev[x-bpp] if x >= bpp else 0
        if f == 1: line[x] = (line[x] + a) & 255
        elif f == 2: line[x] = (line[x] + b) & 255
        elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c; pa, pb, pc = abs(p-a), abs(p-b), abs(p-c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    ink += sum(1 for x in range(0, stride, bpp) if min(line[x], line[x+1], line[x+2]) < 200)
    prev = line
print(ink / (w * h))
"#;
    let out = Command::new("python3").args(["-c", script, png.to_str()?]).output().ok()?;
    if !out.status.success() {
        panic!("PNG check failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

#[test]
fn report_renders_in_headless_chromium_and_is_not_blank() {
    let Some(chromium) = support::chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let html = d.path().join("report.html");
    tunnelscan::report::write(&html, &sample_input()).unwrap();
    let png = d.path().join("out.png");
    let profile = d.path().join("chromium-profile");
    let status = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            &format!("--user-data-dir={}", profile.display()),
            &format!("--screenshot={}", png.display()),
            "--window-size=1280,2000",
            &format!("file://{}", html.display()),
        ])
        .output()
        .expect("run chromium");
    assert!(png.exists(), "no screenshot: {}", String::from_utf8_lossy(&status.stderr));
    if !support::python("zlib") {
        return;
    }
    let ink = ink_fraction(&png).expect("the screenshot is a PNG python3 can decode");
    assert!(ink > 0.02, "screenshot looks blank: {:.4} of pixels inked", ink);
}
