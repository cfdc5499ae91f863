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

mod canvas;
mod drawing;
mod scale;
mod sheet;
mod whisker;

pub use canvas::{escape, nice_step, Canvas};
pub use drawing::{profile_drawing, ring_sheet};
pub use scale::{deviation_colour, DeviationScale};
pub use sheet::{section_drawing, section_sheet, SectionLayers, SectionNotes};
pub use whisker::{whiskers, Whisker};

#[cfg(test)]
mod tests {
    use super::sheet::{clip_u, height_at, WHISKER_BINS};
    use super::*;
    use crate::math::{Point2, Real};
    use crate::profile::Profile;
    use crate::project::DEFAULT_TOLERANCE;
    use crate::section::coverage::ContourArc;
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
