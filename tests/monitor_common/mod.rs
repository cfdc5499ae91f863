//! Shared by the monitoring tests: the demo's curved, graded centreline cut
//! to a short stretch, simulated epochs delivered in the BIM frame, and the
//! closed forms of the paper's intrados normal and the deformations' Tukey
//! window (written here, not taken from the simulator).

#![allow(dead_code)]

use std::f64::consts::PI;
use tunnelscan::alignment::{Alignment, Pile};
use tunnelscan::math::{Point2, Point3, Real};
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::section::{cut_scan, Section, SliceOptions};
use tunnelscan::simulate::{Deformation, ScanOptions, SimulationOptions, Simulator, TransformChoice};

/// Wall height and intrados radius of the paper's template.
pub const H: Real = 1.56;
pub const A: Real = 4.0;

/// The demo's centreline between two of its pile stations (straight to 180,
/// then R = 800 m, graded).
pub fn alignment(from: Real, to: Real) -> Alignment {
    let piles: Vec<Pile> = tunnelscan::demo::piles().into_iter().filter(|p| p.station >= from && p.station <= to).collect();
    Alignment::new(piles).unwrap()
}

pub fn table() -> ProfileTable {
    ProfileTable::constant(Profile::Arch(ArchParams::PAPER))
}

/// One epoch: setups every `setup_every` m at `step_deg`, range noise
/// `noise`, the given deformations and seed, in the BIM frame.
pub fn epoch(al: &Alignment, setup_every: Real, step_deg: Real, noise: Real, deformations: Vec<Deformation>, seed: u64) -> Vec<Point3> {
    let opts = SimulationOptions {
        scan: ScanOptions { setup_every, step_h_deg: step_deg, step_v_deg: step_deg, range_noise: noise, max_range: 15.0, ..ScanOptions::default() },
        deformations,
        transform: TransformChoice::Identity,
        seed,
        ..SimulationOptions::default()
    };
    let sim = Simulator::new(al, &table(), &opts).unwrap();
    sim.scan_all().into_iter().map(|p| p.position).collect()
}

/// The sections of `points` at `stations`, slabs `thickness` thick.
pub fn sections(al: &Alignment, stations: &[Real], thickness: Real, points: &[Point3]) -> Vec<Section> {
    cut_scan(al, &table(), stations, &SliceOptions { thickness, ..SliceOptions::default() }, points).unwrap()
}

/// Outward unit normal of the paper's intrados nearest `(u, v)`, closed form.
pub fn arch_normal(p: &Point2) -> Point2 {
    let (u, v) = (p.x, p.y);
    if v >= H {
        let r = u.hypot(v - H);
        Point2::new(u / r, (v - H) / r)
    } else if A - u.abs() < v {
        Point2::new(u.signum(), 0.0)
    } else {
        Point2::new(0.0, -1.0)
    }
}

/// The Tukey window of a range `[from, to]` with cosine tapers of `taper`.
pub fn window(s: Real, from: Real, to: Real, taper: Real) -> Real {
    if s < from || s > to {
        return 0.0;
    }
    let x = (s - from).min(to - s);
    if x >= taper { 1.0 } else { 0.5 * (1.0 - (PI * x / taper).cos()) }
}

/// The angle of `p` around the template (at `(0, h)`, from the crown,
/// positive left), degrees.
pub fn angle_deg(p: &Point2) -> Real {
    p.x.atan2(p.y - H).to_degrees()
}

pub fn median(mut v: Vec<Real>) -> Real {
    v.sort_by(Real::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}
