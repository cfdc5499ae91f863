//! `tunnelscan simulate`: a synthetic laser scan of the BIM model with known truth.

use anyhow::Context;
use serde_json::json;
use std::path::PathBuf;
use tunnelscan::io;
use tunnelscan::profile::{ArchParams, Profile, ProfileTable};
use tunnelscan::rings::DesignCircle;
use tunnelscan::simulate::{
    write_outputs, Deformation, Occluder, OutputPaths, PlantedRing, ScanOptions, SectorStep, ShieldOptions, SimulationOptions, Simulator, TransformChoice,
    WriggleOptions,
};

/// Simulate a terrestrial laser scan of the BIM model with known truth.
///
/// Places scanner setups every N m of station on the centreline, 1.5 m above
/// the road; casts rays on a regular angular grid (full circle in azimuth,
/// elevation from −60° to the zenith) at the as-built intrados — the design
/// lining, moved by the given deformations — keeps the first hit within
/// range, adds Gaussian range noise along the beam, and moves every point by
/// the inverse of a known scan→BIM transform, as a scan in the scanner's own
/// system. Writes the scan (LAS 1.2 point format 1: GPS time, intensity,
/// point source id = setup index; LAZ if the name ends in .laz), nine control
/// pairs at both portals, the vault crown and the road centreline (CSV
/// id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z,weight, with picking noise) and
/// the ground truth (JSON: the transform as 16 row-major numbers and its
/// inverse, setups, deformations, noise, seed). The same seed gives the same
/// bytes.
///
/// A shield tunnel: with a circle profile and a ring layout (--ring-width
/// and --first-station, or --rings), the lining is built of segment rings,
/// each an ellipse in its section plane hit by the rays in closed form: a
/// smooth planted wriggle of the ring centres (--ring-offset each way) and
/// ovalisation (up to --ring-ovality, (major − minor)/D), rings planted
/// exactly with --plant-ring, radial steps over angular sectors of a ring
/// (--ring-step: the ring stands out against its neighbours there) or over
/// a segment (--segment-step), and occluders in front of the lining
/// (--occlude: a cable tray or walkway, its points off the lining). The
/// truth file then holds `shield`: per ring its faces, offsets, axes,
/// major-axis angle, ovality and diameters, the steps and occluders.
/// Prints {"points","setups","rays_per_setup","pairs","scan_to_bim",
/// "seconds"}.
#[derive(Debug, clap::Args)]
#[command(after_help = "Deformations (--deform, repeatable; they add):
  KIND:FROM:TO:AMPLITUDE[:TAPER]   metres; AMPLITUDE is signed like a deviation:
                                   negative moves the lining inward, positive outward
  KIND = crown                     the arch, most at the crown (settlement)
       | wall                      the walls and haunches (convergence)
       | bulge@CENTRE[/HALF_WIDTH] local, around the direction CENTRE (degrees from
                                   the crown, positive to the left), half-width
                                   HALF_WIDTH degrees (default 30)
  FROM..TO is the station range; the amplitude ramps up over TAPER metres at each
  end with a cosine (default: a quarter of the range).

Examples:
  tunnelscan simulate --piles piles.csv --out scan.laz --pairs pairs.csv --truth truth.json
  tunnelscan simulate --piles piles.csv --out scan.las --pairs pairs.csv --truth truth.json \\
      --deform crown:240:280:-0.015 --deform wall:100:140:-0.005:5 --seed 7

Two epochs for `tunnelscan compare` (in the BIM frame; other seed and setups, epoch 2
with 8 mm of wall convergence over 200-260 and 12 mm of crown settlement over 380-420):
  tunnelscan simulate --piles piles.csv --out e1.las --pairs p1.csv --truth t1.json --transform identity --seed 1
  tunnelscan simulate --piles piles.csv --out e2.las --pairs p2.csv --truth t2.json --transform identity --seed 2 \\
      --setup-every 15 --deform wall:200:260:-0.008 --deform crown:380:420:-0.012")]
pub struct SimulateArgs {
    #[command(flatten)]
    centreline: super::CentrelineArgs,
    /// Profile TOML (default: the paper's straight-wall arch h=1.56 r=4.2 l=7.0 d=0.2).
    #[arg(long, value_name = "PROFILE.toml")]
    profile: Option<PathBuf>,
    /// Unit length S of the BIM model, metres (the lining is built with a ring at every unit boundary).
    #[arg(long, value_name = "S", default_value_t = ScanOptions::default().unit_length, allow_negative_numbers = true)]
    unit_length: f64,
    /// Output scan: `.las` or `.laz`, in the scan frame.
    #[arg(long, value_name = "SCAN.las")]
    out: PathBuf,
    /// Output control pairs CSV (scan = source, BIM = target).
    #[arg(long, value_name = "PAIRS.csv")]
    pairs: PathBuf,
    /// Output ground-truth JSON.
    #[arg(long, value_name = "TRUTH.json")]
    truth: PathBuf,
    /// Station spacing of the scanner setups, metres (the first half a spacing from the start).
    #[arg(long, value_name = "M", default_value_t = ScanOptions::default().setup_every, allow_negative_numbers = true)]
    setup_every: f64,
    /// Scanner height above the floor's centre (the road centreline; a circle profile's track bed or lowest point), metres.
    #[arg(long, value_name = "M", default_value_t = ScanOptions::default().setup_height, allow_negative_numbers = true)]
    setup_height: f64,
    /// Angular step of the ray grid in azimuth and elevation, degrees (at most
    /// 10 million rays per setup, about 0.06°; at most 65535 setups).
    #[arg(long, value_name = "DEG", default_value_t = ScanOptions::default().step_h_deg, allow_negative_numbers = true)]
    step_deg: f64,
    /// Azimuth step, degrees (overrides --step-deg).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    step_h_deg: Option<f64>,
    /// Elevation step, degrees (overrides --step-deg).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    step_v_deg: Option<f64>,
    /// Longest range measured, metres.
    #[arg(long, value_name = "M", default_value_t = ScanOptions::default().max_range, allow_negative_numbers = true)]
    max_range: f64,
    /// Range noise σ along the beam (Gaussian), metres.
    #[arg(long, value_name = "M", default_value_t = ScanOptions::default().range_noise, allow_negative_numbers = true)]
    noise: f64,
    /// Picking noise σ of the control pairs per axis (Gaussian), metres.
    #[arg(long, value_name = "M", default_value_t = SimulationOptions::default().pick_noise, allow_negative_numbers = true)]
    pick_noise: f64,
    /// A deformation of the lining, KIND:FROM:TO:AMPLITUDE[:TAPER] (see below;
    /// amplitude in metres, within ±0.5); repeatable.
    #[arg(long = "deform", value_name = "SPEC", allow_hyphen_values = true)]
    deform: Vec<String>,
    /// The scan→BIM transform: `identity` (scan in the BIM frame) or `random`
    /// (a scanner frame near the first setup with a random heading, from the seed).
    #[arg(long, default_value = "random", value_parser = ["identity", "random"])]
    transform: String,
    /// Seed of every random stream (noise, picking, transform, ring wriggle).
    #[arg(long, default_value_t = SimulationOptions::default().seed)]
    seed: u64,
    #[command(flatten)]
    layout: super::ring_layout::RingLayoutArgs,
    /// Shield tunnel: the planted wriggle of the ring centres, largest offset each way along u and v, metres.
    #[arg(long, value_name = "M", default_value_t = WriggleOptions::default().offset)]
    ring_offset: f64,
    /// Shield tunnel: the largest planted ovality (major − minor)/D.
    #[arg(long, value_name = "X", default_value_t = WriggleOptions::default().ovality)]
    ring_ovality: f64,
    /// Shield tunnel: plant one ring exactly, RING:OFFSET_U:OFFSET_V:MAJOR:MINOR:MAJOR_AXIS_DEG (metres, degrees); repeatable.
    #[arg(long = "plant-ring", value_name = "SPEC", allow_hyphen_values = true)]
    plant_ring: Vec<String>,
    /// Shield tunnel: ring RING stands STEP metres out (negative: in) from FROM to TO degrees (crown-based, increasing angle), RING:FROM:TO:STEP; repeatable.
    #[arg(long = "ring-step", value_name = "SPEC", allow_hyphen_values = true)]
    ring_step: Vec<String>,
    /// Shield tunnel: segment SEGMENT of ring RING stands STEP metres out, RING:SEGMENT:STEP; repeatable.
    #[arg(long = "segment-step", value_name = "SPEC", allow_hyphen_values = true)]
    segment_step: Vec<String>,
    /// Shield tunnel: an occluder DEPTH metres inside the intrados from FROM to TO degrees, FROM:TO:DEPTH; repeatable.
    #[arg(long = "occlude", value_name = "SPEC", allow_hyphen_values = true)]
    occlude: Vec<String>,
}

impl SimulateArgs {
    /// The ring lining the flags plant, when a ring layout is given.
    fn shield(&self, alignment: &tunnelscan::alignment::Alignment, profiles: &ProfileTable) -> anyhow::Result<Option<ShieldOptions>> {
        let any_ring_flag = !(self.plant_ring.is_empty() && self.ring_step.is_empty() && self.segment_step.is_empty() && self.occlude.is_empty());
        if self.layout.ring_width.is_none() && self.layout.rings.is_none() {
            anyhow::ensure!(!any_ring_flag, "--plant-ring, --ring-step, --segment-step and --occlude need a ring layout (--ring-width and --first-station, or --rings)");
            return Ok(None);
        }
        let design = DesignCircle::of_profiles(profiles).context("a ring lining needs a circle profile (--profile with kind = \"circle\")")?;
        let layout = self.layout.layout(alignment)?;
        let mut o = ShieldOptions::wriggle(layout, design.radius, &WriggleOptions { offset: self.ring_offset, ovality: self.ring_ovality, seed: self.seed });
        for s in &self.plant_ring {
            o.plant(s.parse::<PlantedRing>().with_context(|| format!("--plant-ring {s}"))?);
        }
        for s in &self.ring_step {
            o.steps.push(s.parse::<SectorStep>().with_context(|| format!("--ring-step {s}"))?);
        }
        for s in &self.segment_step {
            o.steps.push(SectorStep::segment_spec(&o.layout, s).with_context(|| format!("--segment-step {s}"))?);
        }
        for s in &self.occlude {
            o.occluders.push(s.parse::<Occluder>().with_context(|| format!("--occlude {s}"))?);
        }
        Ok(Some(o))
    }
}

pub fn run(a: SimulateArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let deformations = a
        .deform
        .iter()
        .map(|s| s.parse::<Deformation>().with_context(|| format!("--deform {s}")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    super::check_outputs(&[("--alignment", Some(&a.centreline.alignment)), ("--profile", a.profile.as_ref()), ("--rings", a.layout.rings.as_ref())], &[("--out", &a.out), ("--pairs", &a.pairs), ("--truth", &a.truth)])?;
    let alignment = a.centreline.alignment()?;
    let profiles = match &a.profile {
        Some(p) => io::profile::read_profile(p)?,
        None => ProfileTable::constant(Profile::Arch(ArchParams::PAPER)),
    };
    let shield = a.shield(&alignment, &profiles)?;
    let options = SimulationOptions {
        scan: ScanOptions {
            setup_every: a.setup_every,
            setup_height: a.setup_height,
            step_h_deg: a.step_h_deg.unwrap_or(a.step_deg),
            step_v_deg: a.step_v_deg.unwrap_or(a.step_deg),
            max_range: a.max_range,
            range_noise: a.noise,
            unit_length: a.unit_length,
            ..ScanOptions::default()
        },
        deformations,
        pick_noise: a.pick_noise,
        transform: a.transform.parse::<TransformChoice>()?,
        seed: a.seed,
        features: None,
        shield,
    };
    let sim = Simulator::new(&alignment, &profiles, &options)?;
    let paths = OutputPaths { scan: a.out, pairs: a.pairs, truth: a.truth };
    let summary = write_outputs(&sim, &paths)?;
    let mut v = serde_json::to_value(&summary)?;
    v["seconds"] = json!(started.elapsed().as_secs_f64());
    super::print_json(&v)
}
