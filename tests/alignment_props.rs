//! Property tests of the centreline: `locate` inverts `frame` on random curved,
//! graded alignments, and the curve interpolates its piles.

use proptest::prelude::*;
use tunnelscan::alignment::{Alignment, LocateOptions, Pile, Plane};
use tunnelscan::math::Point3;

/// (Hints up to 400 m off, beyond either end too, stand for a stale warm start.)
/// Piles of a road-like alignment: 20 m spacing, heading changing by at most
/// `max_turn` rad per pile (radius ≥ 20 / max_turn), grade within ±6 %, placed
/// at georeferenced coordinates.
fn road(turns: &[f64], grades: &[f64]) -> Alignment {
    let (mut x, mut y, mut z, mut heading) = (512_000.0, 3_400_000.0, 300.0, 0.3);
    let mut piles = vec![Pile { station: 1000.0, point: Point3::new(x, y, z) }];
    for (i, (t, g)) in turns.iter().zip(grades).enumerate() {
        heading += t;
        x += 20.0 * heading.cos();
        y += 20.0 * heading.sin();
        z += 20.0 * g;
        piles.push(Pile { station: 1000.0 + 20.0 * (i + 1) as f64, point: Point3::new(x, y, z) });
    }
    Alignment::new(piles).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn locate_inverts_frame(
        turns in prop::collection::vec(-0.05f64..0.05, 6..14),
        grades in prop::collection::vec(-0.06f64..0.06, 14),
        at in 0.02f64..0.98,
        u in -7.0f64..7.0,
        v in -1.0f64..9.0,
        vertical in any::<bool>(),
        hint in prop::option::of(-400.0f64..400.0),
    ) {
        let a = road(&turns, &grades[..turns.len()]);
        let plane = if vertical { Plane::Vertical } else { Plane::Normal };
        let s = a.start() + (a.end() - a.start()) * at;
        let f = a.frame(s, plane).unwrap();
        let p = f.to_world(u, v);
        let loc = a.locate_from(&p, plane, hint.map(|h| s + h), &LocateOptions::default()).unwrap();
        prop_assert!((loc.station - s).abs() < 1e-6, "station {} vs {}", loc.station, s);
        prop_assert!((loc.lateral - u).abs() < 1e-6, "u {} vs {}", loc.lateral, u);
        prop_assert!((loc.vertical - v).abs() < 1e-6, "v {} vs {}", loc.vertical, v);
        prop_assert!((loc.distance - u.hypot(v)).abs() < 1e-6);
    }

    #[test]
    fn curve_interpolates_piles_and_frames_are_orthonormal(
        turns in prop::collection::vec(-0.05f64..0.05, 2..10),
        grades in prop::collection::vec(-0.06f64..0.06, 10),
    ) {
        let a = road(&turns, &grades[..turns.len()]);
        for pile in a.piles() {
            prop_assert!((a.position(pile.station).unwrap() - pile.point).norm() < 1e-9);
            let f = a.frame(pile.station, Plane::Normal).unwrap();
            prop_assert!((f.tangent.norm() - 1.0).abs() < 1e-12);
            prop_assert!(f.tangent.dot(&f.lateral).abs() < 1e-12 && f.tangent.dot(&f.up).abs() < 1e-12);
            prop_assert!(f.lateral.z.abs() < 1e-12);
        }
    }
}
