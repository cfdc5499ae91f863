//! The wriggle survey: rings measured by a few total-station points each
//! (5–12 on the intrados, DESIGN.md "Shield tunnels"), as every TBM drive
//! delivers them.
//!
//! A ring's points are located on the alignment; their mean station is the
//! ring's station, and the points are expressed in the section plane there
//! (`(u, v)` of [`Frame::to_section`], their small distances from the plane
//! dropped). The fit is [`fit_ring`]'s: with its default of 20 points for an
//! ellipse, a survey's rings are circles (`fit = "circle"`, the reason
//! saying so): five ellipse parameters from 8 points of mm noise are not
//! determined at the mm level, while a circle's centre and radius are
//! (lower [`FitOptions::min_ellipse_points`], at least 6, to fit
//! ellipses). The fitted centre lies in that plane, so its station is the
//! ring's.
//!
//! [`Frame::to_section`]: crate::alignment::Frame::to_section

use super::fit::{fit_ring, FitOptions, RingFit};
use super::DesignCircle;
use crate::alignment::{Alignment, Plane};
use crate::math::{Point2, Point3, Real};

/// One surveyed ring.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyRing {
    /// The ring number of the file.
    pub ring: i64,
    /// The ring's station (its points' mean), metres; `None` when none of
    /// its points is on the alignment.
    pub station: Option<Real>,
    /// Points given.
    pub given: usize,
    /// Points located on the alignment.
    pub located: usize,
    /// The fit.
    pub fit: RingFit,
}

/// Surveys ring `ring` from its points `points` (world coordinates) on
/// `alignment` against `design` (module doc).
pub fn survey_ring(alignment: &Alignment, plane: Plane, ring: i64, points: &[Point3], design: &DesignCircle, opts: &FitOptions) -> SurveyRing {
    let stations: Vec<Real> = points.iter().filter_map(|p| alignment.locate(p, plane).ok()).map(|l| l.station).collect();
    let empty = |why: String| SurveyRing { ring, station: None, given: points.len(), located: stations.len(), fit: RingFit::empty(points.len(), 0.0, why) };
    if stations.is_empty() {
        return empty(format!("none of its {} points is on the alignment", points.len()));
    }
    let s = stations.iter().sum::<Real>() / stations.len() as Real;
    let frame = match alignment.frame(s, plane) {
        Ok(f) => f,
        Err(e) => return empty(e.to_string()),
    };
    let uv: Vec<Point2> = points
        .iter()
        .map(|p| {
            let (u, v, _) = frame.to_section(p);
            Point2::new(u, v)
        })
        .collect();
    SurveyRing { ring, station: Some(s), given: points.len(), located: stations.len(), fit: fit_ring(&uv, design, opts) }
}
