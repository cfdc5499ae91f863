//! Per-point ring and segment labels (DESIGN.md "Data formats": the `Ring`
//! and `Segment` dimensions of a shield tunnel's points): which ring of the
//! layout holds a located point, and which segment of that ring.
//!
//! - **Ring**: every located point whose station lies in a ring of the
//!   layout, `[start, end)` ([`super::RingLayout::ring_at`]), whatever its
//!   distance from the lining (the track bed and the fittings of a ring are
//!   that ring's).
//! - **Segment**: only a point of the lining, the points the ring stage
//!   collects ([`super::collect`], "Selection": within the band of the design
//!   intrados, not on the track bed), in a layout with segment joints: the
//!   segment holding its crown-based angle around the design centre
//!   ([`super::RingLayout::segment_at`], the joints rotated by the ring's key).
//!
//! As `uint32` dimensions (LAS extra bytes, PDAL, the C ABI, numpy) a
//! missing label is [`NO_LABEL`], so ring numbers must lie in
//! `0 ..= NO_LABEL − 1` ([`check_dimension_numbers`]).

use super::collect::RingCollector;
use super::RingLayout;
use crate::math::{Point2, Point3, Real};
use crate::section::{Deviator, PointResult};
use crate::{Error, Result};

/// The value of a `Ring` or `Segment` dimension for a point without one
/// (`u32::MAX`).
pub const NO_LABEL: u32 = u32::MAX;

/// Checks that every ring number of `layout` can be a `Ring` dimension value.
///
/// # Errors
/// [`Error::InvalidParameter`] naming the first ring number outside
/// `0 ..= NO_LABEL − 1`.
pub fn check_dimension_numbers(layout: &RingLayout) -> Result<()> {
    match layout.rings().iter().find(|r| !(0..i64::from(NO_LABEL)).contains(&r.number)) {
        Some(r) => Err(Error::invalid("ring number", r.number, format!("cannot be a uint32 Ring dimension value (0 ..= {})", NO_LABEL - 1))),
        None => Ok(()),
    }
}

/// A point's labels; `None` where it has none (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Label {
    /// The number of the ring holding it.
    pub ring: Option<i64>,
    /// The segment (numbered from 1) of that ring holding it.
    pub segment: Option<u32>,
}

impl Label {
    /// The `(Ring, Segment)` dimension values, [`NO_LABEL`] where there is
    /// none; a ring number outside the `u32` range (refused by
    /// [`check_dimension_numbers`]) is [`NO_LABEL`] too.
    pub fn dimensions(&self) -> (u32, u32) {
        let ring = self.ring.and_then(|n| u32::try_from(n).ok()).unwrap_or(NO_LABEL);
        (ring, self.segment.unwrap_or(NO_LABEL))
    }
}

impl RingCollector {
    /// The labels of a point at `station`, `uv` (module doc); none for a
    /// point that is not located (non-finite).
    ///
    /// # Examples
    /// ```
    /// use tunnelscan::math::Point2;
    /// use tunnelscan::rings::collect::Selection;
    /// use tunnelscan::rings::{DesignCircle, RingCollector, RingLayout};
    /// let layout = RingLayout::regular(1.2, 10, 0.0, 5.0, &[0.0, 120.0, 240.0]).unwrap();
    /// let design = DesignCircle::new(Point2::new(0.0, 0.0), 2.75, Some(-2.0)).unwrap();
    /// let c = RingCollector::new(layout, design, Selection::default()).unwrap();
    /// // Ring 11 (1.2 ≤ s < 2.4), 30° left of the crown: segment 1.
    /// let l = c.label(1.5, Point2::new(2.75 * 0.5, 2.75 * 0.75f64.sqrt()));
    /// assert_eq!((l.ring, l.segment), (Some(11), Some(1)));
    /// // On the track bed: the ring's, no segment.
    /// assert_eq!(c.label(1.5, Point2::new(0.0, -2.0)).segment, None);
    /// ```
    pub fn label(&self, station: Real, uv: Point2) -> Label {
        if !(station.is_finite() && uv.x.is_finite() && uv.y.is_finite()) {
            return Label::default();
        }
        let Some(ring) = self.layout.ring_at(station) else { return Label::default() };
        let segment = if self.on_lining(&uv) { self.layout.segment_at(ring, self.design.angle_deg(&uv)) } else { None };
        Label { ring: Some(ring.number), segment }
    }

    /// The labels of a deviation result (none for a flagged one).
    pub fn label_result(&self, r: &PointResult) -> Label {
        self.label(r.station, Point2::new(r.lateral, r.vertical))
    }

    /// The labels of `points`, located by `deviator` in the scan pass's
    /// blocks ([`crate::section::BLOCK_POINTS`], each warm-started from its own
    /// first point, in parallel), in their order.
    pub fn label_points(&self, deviator: &Deviator<'_>, points: &[Point3]) -> Vec<Label> {
        use rayon::prelude::*;
        points
            .par_chunks(crate::section::BLOCK_POINTS)
            .flat_map_iter(|block| {
                let mut results = Vec::new();
                deviator.batch(block, &mut results);
                results.into_iter().map(|r| self.label_result(&r))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::collect::Selection;
    use super::super::{DesignCircle, RingLayout};
    use super::*;
    use crate::alignment::{Alignment, Pile, Plane};
    use crate::profile::{CircleParams, Profile, ProfileTable};

    /// Along +x: station = x, u = y, v = z.
    fn straight() -> Alignment {
        Alignment::new([0.0, 50.0, 100.0].iter().map(|&s| Pile { station: s, point: Point3::new(s, 0.0, 0.0) }).collect()).unwrap()
    }

    #[test]
    fn points_are_labelled_by_station_and_angle() {
        let layout = RingLayout::regular(1.5, 0, 10.0, 20.0, &[45.0, 135.0, 225.0, 315.0]).unwrap();
        let design = DesignCircle::new(Point2::new(0.0, 0.5), 3.0, Some(-2.0)).unwrap();
        let c = RingCollector::new(layout, design, Selection::default()).unwrap();
        let circle = CircleParams { radius: 3.0, lining_thickness: 0.3, centre_height: 0.5, invert: Some(-2.0) };
        let a = straight();
        let table = ProfileTable::constant(Profile::Circle(circle));
        let d = Deviator::new(&a, &table, Plane::Normal).with_max_distance(design.reach()).unwrap();
        let at = |s: Real, deg: Real, r: Real| {
            let t = deg.to_radians();
            Point3::new(s, r * t.sin(), 0.5 + r * t.cos())
        };
        let points = [
            at(10.1, 0.0, 3.0),    // ring 0, crown: segment 4 (315° → 45°)
            at(11.6, 90.0, 3.05),  // ring 1, left springline: segment 1 (45° → 135°)
            at(14.9, -90.0, 2.95), // ring 3, right springline: segment 3 (225° → 315°)
            at(12.0, 0.0, 2.5),    // outside the band: ring only
            at(9.0, 0.0, 3.0),     // before the layout
            Point3::new(12.0, (9.0f64 - 2.48 * 2.48).sqrt(), -1.98), // on the lining, but on the bed
            Point3::new(f64::NAN, 0.0, 0.0),
        ];
        let labels = c.label_points(&d, &points);
        let want = [(Some(0), Some(4)), (Some(1), Some(1)), (Some(3), Some(3)), (Some(1), None), (None, None), (Some(1), None), (None, None)];
        let got: Vec<_> = labels.iter().map(|l| (l.ring, l.segment)).collect();
        assert_eq!(got, want);
        assert_eq!(labels[0].dimensions(), (0, 4));
        assert_eq!(labels[3].dimensions(), (1, NO_LABEL));
        assert_eq!(labels[4].dimensions(), (NO_LABEL, NO_LABEL));
    }

    #[test]
    fn ring_numbers_must_fit_the_dimension() {
        let e = check_dimension_numbers(&RingLayout::regular(1.0, -2, 0.0, 5.0, &[]).unwrap()).unwrap_err().to_string();
        assert!(e.contains("ring number") && e.contains("-2"), "{e}");
        assert!(check_dimension_numbers(&RingLayout::regular(1.0, 0, 0.0, 5.0, &[]).unwrap()).is_ok());
        assert!(check_dimension_numbers(&RingLayout::regular(1.0, i64::from(NO_LABEL), 0.0, 0.5, &[]).unwrap()).is_err());
    }
}
