//! Shared by the axis tests: the true alignments (as piles, stations the
//! horizontal length), simulated scans of them with the simulator, the
//! occlusions and clutter planted on those scans, and the axis error
//! against the truth.

#![allow(dead_code)]

use tunnelscan::alignment::{Alignment, Pile, Plane};
use tunnelscan::math::{Point3, Real, Vector3};
use tunnelscan::profile::{Profile, ProfileTable};
use tunnelscan::simulate::{ScanOptions, SimulationOptions, Simulator, TransformChoice};

/// Piles every metre along a horizontal path given by its point and
/// direction at horizontal length `s`, with height `z(s)`.
pub fn piles(len: Real, point: impl Fn(Real) -> (Real, Real), z: impl Fn(Real) -> Real) -> Alignment {
    let n = len.round() as usize;
    let piles = (0..=n)
        .map(|k| {
            let s = k as Real * len / n as Real;
            let (x, y) = point(s);
            Pile { station: s, point: Point3::new(x, y, z(s)) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

/// The curved, graded design: plan radius 300 m (turning left), 3 % grade,
/// `len` metres from a georeferenced origin.
pub fn curved_graded(len: Real) -> Alignment {
    let r = 300.0;
    piles(len, |s| (500_000.0 + r * (s / r).sin(), 6_700_000.0 + r * (1.0 - (s / r).cos())), |s| 80.0 + 0.03 * s)
}

/// A drift with a 90° bend: 30 m straight, a 25 m radius quarter circle
/// (turning right), 30 m straight; level.
pub fn bend() -> Alignment {
    let r = 25.0;
    let arc = r * std::f64::consts::FRAC_PI_2;
    piles(
        60.0 + arc,
        move |s| {
            if s <= 30.0 {
                (s, 0.0)
            } else if s <= 30.0 + arc {
                let t = (s - 30.0) / r;
                (30.0 + r * t.sin(), -r * (1.0 - t.cos()))
            } else {
                (30.0 + r, -r - (s - 30.0 - arc))
            }
        },
        |_| 0.0,
    )
}

/// The design offset by `(du(s), dv(s))` in its section frames, as piles
/// every metre at the design's stations.
pub fn offset(design: &Alignment, du: impl Fn(Real) -> Real, dv: impl Fn(Real) -> Real) -> Alignment {
    let piles = design
        .piles()
        .iter()
        .map(|p| {
            let f = design.frame(p.station, Plane::Normal).unwrap();
            Pile { station: p.station, point: f.to_world(du(p.station), dv(p.station)) }
        })
        .collect();
    Alignment::new(piles).unwrap()
}

/// A simulated scan of `profile` along `alignment`: setups every 10 m,
/// 1.5° steps, 2 mm range noise, in the design frame.
pub fn scan(alignment: &Alignment, profile: &Profile, seed: u64) -> Vec<Point3> {
    scan_rings(alignment, profile, seed, ScanOptions::default().ring_spacing)
}

/// [`scan`] with the simulated lining's rings `ring_spacing` apart: between
/// rings the lining is straight, off a curve of radius `R` by up to
/// `ring_spacing² / 8R` (5 mm for 1 m on 25 m).
pub fn scan_rings(alignment: &Alignment, profile: &Profile, seed: u64, ring_spacing: Real) -> Vec<Point3> {
    let o = SimulationOptions {
        scan: ScanOptions { setup_every: 10.0, step_h_deg: 1.5, step_v_deg: 1.5, range_noise: 0.002, ring_spacing, ..ScanOptions::default() },
        transform: TransformChoice::Identity,
        seed,
        ..SimulationOptions::default()
    };
    let sim = Simulator::new(alignment, &ProfileTable::constant(profile.clone()), &o).unwrap();
    sim.scan_all().into_iter().map(|p| p.position).collect()
}

/// Occlusions and clutter on a scan of `alignment`: every other 10 m, the
/// lining hidden over the 40° sector of the lower left wall (polar angles
/// −30° .. 10° about the profile centre: a parked vehicle's shadow) and the
/// vehicle's side 1 m in front of it; pipe runs 0.25 m in front of the
/// right wall at the centre's height over 2 m of every 5 m.
pub fn occlude(points: Vec<Point3>, alignment: &Alignment, profile: &Profile) -> Vec<Point3> {
    let c = profile.centre();
    let radial = profile.radial();
    let shadow = |s: Real| (s / 10.0).floor() as i64 % 2 == 1;
    let mut out = Vec::with_capacity(points.len());
    let mut hint = None;
    for p in points {
        let Ok(l) = alignment.locate_from(&p, Plane::Normal, hint, &Default::default()) else { continue };
        hint = Some(l.station);
        let a = (l.vertical - c.y).atan2(l.lateral - c.x).to_degrees();
        if !(shadow(l.station) && (-30.0..10.0).contains(&a)) {
            out.push(p);
        }
    }
    let right = radial.design_point(-90.0).unwrap();
    let mut s = alignment.start();
    let mut k = 0;
    while s < alignment.end() {
        let f = alignment.frame(s, Plane::Normal).unwrap();
        for j in 0..10 {
            if shadow(s) {
                let a = -30.0 + 4.0 * j as Real;
                let r = radial.radius(90.0 - a).unwrap() - 1.0;
                let t = a.to_radians();
                out.push(f.to_world(c.x + r * t.cos(), c.y + r * t.sin()));
            }
            if s % 5.0 < 2.0 {
                out.push(f.to_world(right.x + 0.25, c.y - 0.05 + 0.01 * (k % 10) as Real));
            }
            k += 1;
        }
        s += 0.05;
    }
    out
}

/// The derived axis against the true one at station `s_true`: the derived
/// axis point at station `s_true + shift`, in the true frame at `s_true`:
/// `(along, u, v)`.
pub fn error(truth: &Alignment, derived: &Alignment, s_true: Real, shift: Real) -> [Real; 3] {
    let f = truth.frame(s_true, Plane::Normal).unwrap();
    let p = derived.position(s_true + shift).unwrap();
    let (u, v, along) = f.to_section(&p);
    [along, u, v]
}

/// The median station shift of `derived` against `truth`: where the derived
/// axis locates the true axis's points every metre, minus their stations.
pub fn station_shift(truth: &Alignment, derived: &Alignment) -> Real {
    let mut d: Vec<Real> = (0..)
        .map(|k| truth.start() + k as Real)
        .take_while(|s| *s <= truth.end())
        .filter_map(|s| derived.locate(&truth.position(s).unwrap(), Plane::Normal).ok().map(|l| l.station - s))
        .collect();
    tunnelscan::profile::median(&mut d).unwrap()
}

/// The worst `|u|`, `|v|` and `|along|` errors at every 10 m station of
/// `truth` that `derived` covers (with `shift`), and how many stations.
pub fn worst(truth: &Alignment, derived: &Alignment, shift: Real) -> ([Real; 3], usize) {
    let mut w = [0.0f64; 3];
    let mut n = 0;
    let mut s = (truth.start() / 10.0).ceil() * 10.0;
    while s <= truth.end() {
        if s + shift >= derived.start() && s + shift <= derived.end() {
            let e = error(truth, derived, s, shift);
            for i in 0..3 {
                w[i] = w[i].max(e[i].abs());
            }
            n += 1;
        }
        s += 10.0;
    }
    ([w[1], w[2], w[0]], n)
}

/// A unit vector's heading, degrees from +x counter-clockwise.
pub fn heading(t: &Vector3) -> Real {
    t.y.atan2(t.x).to_degrees()
}
