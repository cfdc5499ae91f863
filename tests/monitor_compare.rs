//! Epoch comparison on simulated epochs of the same tunnel (different seeds
//! and setups), epoch 2 = epoch 1 + a wall convergence of 8 mm over stations
//! 200–260 and a crown settlement of 12 mm over 380–420: the displacement per
//! station and sector, the springline chord change and the crown change
//! against the deformation model evaluated here in closed form.

mod monitor_common;

use monitor_common::*;
use tunnelscan::math::{Point2, Real};
use tunnelscan::monitor::{compare_epochs, CompareOptions, StationSamples};
use tunnelscan::simulate::{Deformation, DeformationKind};

/// Wall convergence 8 mm over 200–260 (15 m tapers) and crown settlement
/// 12 mm over 380–420 (10 m tapers): the planted deformation at station `s`
/// for the design point nearest `p`, from the closed-form normal.
fn planted(s: Real, p: &Point2) -> Real {
    let n = arch_normal(p);
    -0.008 * window(s, 200.0, 260.0, 15.0) * n.x * n.x - 0.012 * window(s, 380.0, 420.0, 10.0) * n.y.max(0.0).powi(2)
}

#[test]
fn planted_convergence_and_settlement_are_recovered_per_station_and_sector() {
    let al = alignment(160.0, 460.0);
    let deform = vec![
        Deformation::new(DeformationKind::WallConvergence, 200.0, 260.0, -0.008),
        Deformation::new(DeformationKind::CrownSettlement, 380.0, 420.0, -0.012),
    ];
    let stations: Vec<Real> = (0..=27).map(|k| 170.0 + 10.0 * k as Real).chain([225.0, 395.0]).collect::<Vec<_>>();
    let mut stations = stations;
    stations.sort_by(Real::total_cmp);
    let thickness = 1.0;
    let first = sections(&al, &stations, thickness, &epoch(&al, 10.0, 0.5, 0.002, Vec::new(), 1));
    let second = sections(&al, &stations, thickness, &epoch(&al, 12.0, 0.5, 0.002, deform, 2));
    let epochs = [StationSamples::from_sections(&first, 0.5).unwrap(), StationSamples::from_sections(&second, 0.5).unwrap()];
    let labels = vec!["2024".to_string(), "2025".to_string()];
    let cmp = compare_epochs(&table(), &epochs, &labels, &CompareOptions::default()).unwrap();
    let (mut checked, mut worst_in, mut worst_out) = (0, 0.0 as Real, 0.0 as Real);
    for (k, st) in cmp.stations.iter().enumerate() {
        let s = st.station;
        let deformed = (200.0..=260.0).contains(&s) || (380.0..=420.0).contains(&s);
        for sec in &st.sectors {
            let Some(got) = sec.displacement[0].value else {
                assert!(sec.points.iter().any(|&n| n < 20), "{s} {}: no value with {:?} points", sec.from_deg, sec.points);
                continue;
            };
            // The truth: the median over the later epoch's points in the sector
            // of the planted deformation at each (station + w, u, v).
            let truth: Vec<Real> = second[k]
                .points
                .iter()
                .zip(&second[k].deviations)
                .filter(|(_, d)| d.abs() <= 0.5)
                .map(|(p, _)| (Point2::new(p.u, p.v), s + p.w))
                .filter(|(q, _)| {
                    let a = angle_deg(q);
                    a >= sec.from_deg && a < sec.to_deg
                })
                .map(|(q, station)| planted(station, &q))
                .collect();
            let expected = median(truth);
            let err = got - expected;
            if deformed {
                assert!(err.abs() <= 0.001, "station {s} sector {}..{}: {got} vs planted {expected}", sec.from_deg, sec.to_deg);
                worst_in = worst_in.max(err.abs());
            } else {
                assert!(got.abs() <= 0.0015, "station {s} sector {}..{}: {got} where nothing moved", sec.from_deg, sec.to_deg);
                worst_out = worst_out.max(got.abs());
            }
            checked += 1;
        }
        // Both walls move by the window at the springline (n_u² = 1).
        let chord = st.springline_chord_change[0].value.unwrap();
        let planted_chord = -2.0 * 0.008 * window(s, 200.0, 260.0, 15.0);
        assert!((chord - planted_chord).abs() <= 0.001, "station {s}: chord change {chord} vs planted {planted_chord}");
        let crown = st.crown_change[0].value.unwrap();
        let planted_crown = -0.012 * window(s, 380.0, 420.0, 10.0);
        assert!((crown - planted_crown).abs() <= 0.001, "station {s}: crown change {crown} vs planted {planted_crown}");
    }
    eprintln!("{checked} sector values checked; worst error in the deformed ranges {worst_in:.5} m, worst elsewhere {worst_out:.5} m");
    assert!(checked > 20 * stations.len(), "{checked}");
    let peak = cmp.stations.iter().find(|s| s.station == 225.0).unwrap();
    assert!((peak.springline_chord_change[0].value.unwrap() + 0.016).abs() <= 0.001);
}
