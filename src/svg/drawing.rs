//! Drawings of the design alone: a profile with its dimensions, and a
//! shield tunnel's ring sheet (the fitted ellipse against the design circle).

use super::canvas::{Canvas, nice_step};
use super::scale::DeviationScale;
use super::sheet::mm;
use crate::math::{Point2, Real, Vector2};
use crate::profile::{Profile, Seg};
use std::fmt::Write;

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
