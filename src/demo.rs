//! The demo case: the paper's tunnel (§4) rebuilt from first principles with a
//! simulated scan and known truth, written into a directory ready for
//! `tunnelscan run tunnel.toml`.
//!
//! - **Centreline**: 515 m, georeferenced (start at x = 512 000, y = 3 400 000,
//!   z = 300, heading 30° from east), a 180 m straight then a circular curve of
//!   radius 800 m to the right, a constant 1.5 % up-grade; piles every 20 m
//!   and at the end (`piles.csv`).
//! - **Profile**: the paper's straight-wall arch, `h = 1.56`, `r = 4.2`,
//!   `l = 7.0`, `d = 0.2` (`profile.toml`), unit length 5 m.
//! - **Terrain**: a hill over the tunnel (`terrain.obj`, a 10 m grid TIN): the
//!   ground along the axis is `z_road(s) + 6.8 + 55 sin(π s / L)` (1 m above
//!   the crown at the portals, 10–56 m of cover over most of the tunnel),
//!   falling off laterally as `exp(−(lateral / 150 m)²)` towards a valley at
//!   road level, and outside the portals sloping to road level within 20 m,
//!   so the portals sit at the hill's feet.
//! - **Scan**: [`crate::simulate`] with setups every 10 m (the first at
//!   5 m) at a 1° step, a crown settlement of −15 mm over stations 240–280
//!   (10 m tapers), 2 mm range noise, nine control pairs with 1 mm picking
//!   noise, a random scanner frame (`scan.las`, `pairs.csv`, `truth.json`).
//! - **Second epoch** (a year later, say): the same tunnel scanned again
//!   from other setups (every 11 m, the first at 5.5 m), another seed and
//!   another random scanner frame with its own nine control pairs
//!   (`scan_2.las`, `pairs_2.csv`, `truth_2.json`), the lining moved since
//!   the first epoch by a wall convergence of 8 mm per wall over stations
//!   200–260 (15 m tapers; the springline chord closes by 16 mm) and a
//!   crown settlement of 12 mm over 380–420 (10 m tapers), on top of the
//!   first epoch's settlement.
//! - **Project**: `tunnel.toml` ([`crate::project`]): sections every 20 m from
//!   10 m and at 250, 260 and 270 m, slabs 0.25 m thick; the second epoch;
//!   1.5 m slabs for the epoch comparison (at 11 m setups a 1 m slab holds
//!   fewer than 20 points in the springline strip at some stations); a 6.4 m × 4.9 m road gauge with
//!   1.2 m chamfers; an unrolled map in 2.5 m × 0.5 m cells.
//!
//! # Scan density
//! The sections are monitored to the millimetre, so each must be seen all
//! round from close by. With setups every 10 m offset by half a spacing from
//! the sections, every section lies 5 m from the two nearest setups — none
//! sits in a tripod's blind spot on the floor (elevations below −60°), and
//! none is 10 m away as with setups every 20 m, where station 260 got 61
//! points and a 7 m gap at a 0.8° step. At 5 m the 1° ray grid meets the
//! lining about 0.2 m apart along the tunnel and 0.1 m around it, so a
//! 0.25 m slab holds points in about 99 % of the 0.1 m cells of the contour
//! (measured: `tunnelscan section --thickness 0.25` on this scan), with about
//! 2.7 M points in all. A monitoring scan on site is far denser (millimetre
//! spacing at 10 m); the demo's grid is the coarsest that covers every
//! section, to keep `tunnelscan demo` to seconds.
//!
//! # The shield demo ([`generate_shield`], `tunnelscan demo --shield`)
//! A metro tunnel driven by a TBM and lined with segment rings:
//! - **Centreline**: 300 m from the same georeferenced start and heading, a
//!   60 m straight then a curve of radius 300 m to the right, a constant 3 %
//!   up-grade; piles every 10 m and at the end.
//! - **Profile**: a circle of intrados radius `R = 2.75 m`, segments 0.3 m
//!   thick, centre on the alignment, a flat track bed at `v = −2.0 m`.
//! - **Rings**: 1.2 m wide from station 0 (ring 1), five longitudinal joints
//!   at 0°, 67.5°, 135°, −135°, −67.5° ([`SHIELD_JOINTS_DEG`]).
//! - **Planted truth** ([`shield_lining`]): a smooth wriggle of the ring
//!   centres (±20 mm) and an ovalisation up to 4 ‰
//!   ([`ShieldOptions::wriggle`]); a squatting zone, rings 58–64, ovality up
//!   to 7 ‰ (beyond the 5 ‰ tolerance); a settled zone, rings 196–206,
//!   sinking up to 65 mm below their wriggle (beyond the 50 mm offset
//!   tolerance, 15 mm steps at its joints); ring 120 standing 8 mm proud of
//!   its neighbours over 30°–80°; segment 2 of ring 150 stepped out by 6 mm;
//!   a cable tray over 95°–120° (0.55 m inside the lining) and a walkway
//!   over −125°–−100° (0.7 m inside) hiding the lining behind them, both
//!   beyond the deviation band (0.5 m), so that their points are left out of
//!   the lining's deviations as a monitoring band leaves installations out.
//! - **Scan**: setups every 10 m at the demo's step (1°: about 1.6 M
//!   points), 2 mm range noise, nine control pairs with 1 mm picking noise,
//!   a random scanner frame; the truth file holds the rings' truth
//!   (`shield`, [`crate::simulate::ShieldTruth`]).
//! - **Project**: registration from the control pairs alone (ICP against
//!   the design would fit the wriggling, ovalised rings onto the design
//!   circle and take their offsets into the transform: measured 4.6 mm RMS,
//!   11 mm at most off the truth over the lining, against 0.6 mm and 0.8 mm
//!   from the pairs); sections every 25 m from 12.5 m, slabs 0.25 m thick; an
//!   unrolled map in cells of one ring width × 0.25 m; and the `[rings]`
//!   table (the layout and the ring tolerances: offset 50 mm, ovality 5 ‰,
//!   step 5 mm: [`crate::rings::Tolerances`]'s defaults) in `tunnel.toml`.

use crate::alignment::{Alignment, Pile, Plane};
use crate::io::write_atomic;
use crate::math::{Point3, Real};
use crate::mesh::TriMesh;
use crate::profile::{ArchParams, CircleParams, Profile, ProfileTable};
use crate::rings::RingLayout;
use crate::simulate::{
    write_outputs, Deformation, DeformationKind, Occluder, OutputPaths, ScanOptions, SectorStep, ShieldOptions, SimulationOptions, SimulationSummary,
    Simulator, TransformChoice, WriggleOptions,
};
use crate::{Error, Result};
use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Length of the demo tunnel, metres.
pub const LENGTH: Real = 515.0;
/// Length of the initial straight, metres.
pub const STRAIGHT: Real = 180.0;
/// Radius of the curve, metres.
pub const RADIUS: Real = 800.0;
/// Longitudinal grade (rise over horizontal run).
pub const GRADE: Real = 0.015;
/// Start of the centreline (world metres).
pub const START: [Real; 3] = [512_000.0, 3_400_000.0, 300.0];
/// Initial heading, degrees counter-clockwise from east (+x).
pub const HEADING_DEG: Real = 30.0;

/// Options of [`generate`].
#[derive(Debug, Clone, PartialEq)]
pub struct DemoOptions {
    /// Angular step of the scan, degrees (default 1: about 2.7 M points).
    pub step_deg: Real,
    /// Setup spacing, metres (default 10, module doc).
    pub setup_every: Real,
    /// Slab thickness of the project's sections, metres (default 0.25).
    pub thickness: Real,
    /// Range noise σ, metres (default 2 mm).
    pub noise: Real,
    /// Picking noise σ, metres (default 1 mm).
    pub pick_noise: Real,
    /// The deformations (default: crown settlement −15 mm over 240–280 m).
    pub deformations: Vec<Deformation>,
    /// Seed (default 1; the second epoch's is `seed + 1`).
    pub seed: u64,
    /// Setup spacing of the second epoch, metres (default 11).
    pub setup_every_2: Real,
    /// What moved between the epochs (default: the module doc's wall
    /// convergence and crown settlement); the second epoch has
    /// `deformations` and these.
    pub movement: Vec<Deformation>,
    /// Write `scan.laz` instead of `scan.las`.
    pub laz: bool,
}

impl Default for DemoOptions {
    fn default() -> Self {
        DemoOptions {
            step_deg: 1.0,
            setup_every: 10.0,
            thickness: 0.25,
            noise: 0.002,
            pick_noise: 0.001,
            deformations: vec![Deformation {
                kind: DeformationKind::CrownSettlement,
                from: 240.0,
                to: 280.0,
                amplitude: -0.015,
                taper: 10.0,
            }],
            seed: 1,
            setup_every_2: 11.0,
            movement: vec![
                Deformation { kind: DeformationKind::WallConvergence, from: 200.0, to: 260.0, amplitude: -0.008, taper: 15.0 },
                Deformation { kind: DeformationKind::CrownSettlement, from: 380.0, to: 420.0, amplitude: -0.012, taper: 10.0 },
            ],
            laz: false,
        }
    }
}

/// What [`generate`] wrote (absolute or as given under `dir`).
#[derive(Debug, Clone, PartialEq)]
pub struct DemoFiles {
    /// `tunnel.toml`.
    pub project: PathBuf,
    /// `piles.csv`.
    pub piles: PathBuf,
    /// `profile.toml`.
    pub profile: PathBuf,
    /// `terrain.obj`.
    pub terrain: PathBuf,
    /// `scan.las` or `scan.laz`.
    pub scan: PathBuf,
    /// `pairs.csv`.
    pub pairs: PathBuf,
    /// `truth.json`.
    pub truth: PathBuf,
    /// The simulation's summary.
    pub summary: SimulationSummary,
    /// The second epoch's scan, pairs and truth.
    pub epoch_2: OutputPaths,
    /// The second epoch's simulation summary.
    pub summary_2: SimulationSummary,
}

/// Length of the shield demo's tunnel, metres.
pub const SHIELD_LENGTH: Real = 300.0;
/// Length of its initial straight, metres.
pub const SHIELD_STRAIGHT: Real = 60.0;
/// Radius of its curve, metres.
pub const SHIELD_RADIUS: Real = 300.0;
/// Its grade.
pub const SHIELD_GRADE: Real = 0.03;
/// Its circle profile (module doc).
pub const SHIELD_CIRCLE: CircleParams = CircleParams { radius: 2.75, lining_thickness: 0.3, centre_height: 0.0, invert: Some(-2.0) };
/// Its ring width, metres.
pub const SHIELD_RING_WIDTH: Real = 1.2;
/// Its longitudinal joints, crown-based degrees.
pub const SHIELD_JOINTS_DEG: [Real; 5] = [0.0, 67.5, 135.0, -135.0, -67.5];

/// The demo centreline's piles (module doc): every 20 m and at 515 m.
pub fn piles() -> Vec<Pile> {
    curve_piles(LENGTH, STRAIGHT, RADIUS, GRADE, 20.0)
}

/// The shield demo's piles (module doc): every 10 m and at 300 m.
pub fn shield_piles() -> Vec<Pile> {
    curve_piles(SHIELD_LENGTH, SHIELD_STRAIGHT, SHIELD_RADIUS, SHIELD_GRADE, 10.0)
}

/// Piles every `spacing` metres and at `length` of a centreline from
/// [`START`] at [`HEADING_DEG`]: a `straight`, then a curve of `radius` to
/// the right, rising at `grade`.
fn curve_piles(length: Real, straight: Real, radius: Real, grade: Real, spacing: Real) -> Vec<Pile> {
    let h0 = HEADING_DEG.to_radians();
    let mut stations: Vec<Real> = (0..).map(|k| spacing * k as Real).take_while(|&s| s < length).collect();
    stations.push(length);
    stations
        .into_iter()
        .map(|s| {
            let (x, y) = if s <= straight {
                (s * h0.cos(), s * h0.sin())
            } else {
                // Right-hand curve: heading θ = θ₀ − (s − s_TC)/R, and
                // d/ds (−R (sin θ − sin θ₀), R (cos θ − cos θ₀)) = (cos θ, sin θ).
                let th = h0 - (s - straight) / radius;
                (straight * h0.cos() - radius * (th.sin() - h0.sin()), straight * h0.sin() + radius * (th.cos() - h0.cos()))
            };
            Pile { station: s, point: Point3::new(START[0] + x, START[1] + y, START[2] + grade * s) }
        })
        .collect()
}

/// Ground height at a point of the plan (module doc).
fn ground(alignment: &Alignment, x: Real, y: Real) -> Result<Real> {
    let (s0, s1) = (alignment.start(), alignment.end());
    let length = s1 - s0;
    let p = Point3::new(x, y, alignment.position(s0)?.z);
    // Station, lateral offset and distance beyond a portal.
    let (s, lateral, beyond) = match alignment.locate(&p, Plane::Vertical) {
        Ok(l) => (l.station, l.lateral, 0.0),
        Err(Error::OutsideAlignment { .. }) => {
            let portal = |s: Real, sign: Real| -> Result<(Real, Real, Real)> {
                let f = alignment.frame(s, Plane::Vertical)?;
                let d = p - f.origin;
                Ok((s, d.dot(&f.lateral), (sign * d.dot(&f.normal)).max(0.0)))
            };
            let (a, b) = (portal(s0, -1.0)?, portal(s1, 1.0)?);
            let da = (p - alignment.position(s0)?).xy().norm();
            let db = (p - alignment.position(s1)?).xy().norm();
            if da <= db { a } else { b }
        }
        Err(e) => return Err(e),
    };
    let road = alignment.position(s.clamp(s0, s1))?.z;
    let along = 6.8 * (1.0 - beyond / 20.0).max(0.0) + 55.0 * (PI * (s - s0) / length).sin().max(0.0);
    Ok(road + along * (-(lateral / 150.0).powi(2)).exp())
}

/// The terrain TIN over `alignment` (module doc): a regular grid of
/// `spacing` metres covering the plan with a 150 m margin, two triangles per
/// cell, counter-clockwise seen from above.
///
/// # Errors
/// Alignment evaluation errors (none for a valid alignment).
pub fn terrain(alignment: &Alignment, spacing: Real) -> Result<TriMesh> {
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(Error::invalid("spacing", spacing, "must be > 0 metres"));
    }
    let (mut lo, mut hi) = (Point3::new(Real::INFINITY, Real::INFINITY, 0.0), Point3::new(Real::NEG_INFINITY, Real::NEG_INFINITY, 0.0));
    for p in alignment.piles() {
        lo = lo.inf(&p.point);
        hi = hi.sup(&p.point);
    }
    let margin = 150.0;
    let (x0, y0) = (((lo.x - margin) / spacing).floor() * spacing, ((lo.y - margin) / spacing).floor() * spacing);
    let nx = ((hi.x + margin - x0) / spacing).ceil() as usize + 1;
    let ny = ((hi.y + margin - y0) / spacing).ceil() as usize + 1;
    let mut mesh = TriMesh::default();
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (x0 + spacing * i as Real, y0 + spacing * j as Real);
            mesh.vertices.push(Point3::new(x, y, ground(alignment, x, y)?));
        }
    }
    let at = |i: usize, j: usize| (j * nx + i) as u32;
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            mesh.triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            mesh.triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Ok(mesh)
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, |w| w.write_all(text.as_bytes()).map_err(|e| Error::io(path, e)))
}

/// Writes the demo case into `dir` (created if missing; files there are
/// replaced): `piles.csv`, `profile.toml`, `terrain.obj`, `scan.las|laz`,
/// `pairs.csv`, `truth.json`, the second epoch's `scan_2.las|laz`,
/// `pairs_2.csv` and `truth_2.json`, and `tunnel.toml`.
///
/// # Errors
/// Invalid options (named), or an I/O error naming the file.
pub fn generate(dir: &Path, opts: &DemoOptions) -> Result<DemoFiles> {
    if !(opts.thickness.is_finite() && opts.thickness > 0.0) {
        return Err(Error::invalid("thickness", opts.thickness, "must be > 0 metres"));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let piles = piles();
    let alignment = Alignment::new(piles.clone())?;
    let params = ArchParams::PAPER;
    let profiles = ProfileTable::constant(Profile::Arch(params));
    let options = SimulationOptions {
        scan: ScanOptions {
            step_h_deg: opts.step_deg,
            step_v_deg: opts.step_deg,
            setup_every: opts.setup_every,
            range_noise: opts.noise,
            ..ScanOptions::default()
        },
        deformations: opts.deformations.clone(),
        pick_noise: opts.pick_noise,
        transform: TransformChoice::Random,
        seed: opts.seed,
        features: None,
        shield: None,
    };
    let sim = Simulator::new(&alignment, &profiles, &options)?;
    let scan_name = if opts.laz { "scan.laz" } else { "scan.las" };
    let scan_2_name = if opts.laz { "scan_2.laz" } else { "scan_2.las" };
    let mut options_2 = options.clone();
    options_2.scan.setup_every = opts.setup_every_2;
    options_2.deformations.extend(opts.movement.iter().cloned());
    options_2.seed = opts.seed.wrapping_add(1);
    let epoch_2 = OutputPaths { scan: dir.join(scan_2_name), pairs: dir.join("pairs_2.csv"), truth: dir.join("truth_2.json") };
    let summary_2 = write_outputs(&Simulator::new(&alignment, &profiles, &options_2)?, &epoch_2)?;
    let files = DemoFiles {
        project: dir.join("tunnel.toml"),
        piles: dir.join("piles.csv"),
        profile: dir.join("profile.toml"),
        terrain: dir.join("terrain.obj"),
        scan: dir.join(scan_name),
        pairs: dir.join("pairs.csv"),
        truth: dir.join("truth.json"),
        summary: write_outputs(&sim, &OutputPaths { scan: dir.join(scan_name), pairs: dir.join("pairs.csv"), truth: dir.join("truth.json") })?,
        epoch_2,
        summary_2,
    };
    let mut csv = String::from("station,x,y,z\n");
    for p in &piles {
        csv.push_str(&format!("{},{:.4},{:.4},{:.4}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    write_text(&files.piles, &csv)?;
    write_text(
        &files.profile,
        &format!(
            "# The paper's straight-wall arch (Fig. 8, §4.3), metres.\nkind = \"straight-wall-arch\"\nwall_height = {}\narch_radius = {}\nroad_width = {}\nlining_thickness = {}\n",
            params.wall_height, params.arch_radius, params.road_width, params.lining_thickness
        ),
    )?;
    crate::io::mesh::write_mesh(&files.terrain, &terrain(&alignment, 10.0)?)?;
    let thickness = opts.thickness;
    let deformed = opts.deformations.iter().map(Deformation::spec).collect::<Vec<_>>().join(", ");
    let moved = opts.movement.iter().map(Deformation::spec).collect::<Vec<_>>().join(", ");
    write_text(
        &files.project,
        &format!(
            "# tunnelscan demo: the paper's 515 m tunnel with a simulated scan.\n# Known deformation(s): {deformed}\npiles = \"piles.csv\"\nprofile = \"profile.toml\"\nunit_length = 5.0\nscan = \"{scan_name}\"\npairs = \"pairs.csv\"\nterrain = \"terrain.obj\"\ntruth = \"truth.json\"\nlabel = \"epoch 1\"\n\n[sections]\nevery = 20.0\nfrom = 10.0\nat = [250.0, 260.0, 270.0]\nthickness = {thickness:?}\nplane = \"normal\"\n\n[registration]\nrobust = true\nicp = true\n\n[thresholds]\ndeviation_tolerance = 0.01\n\n# Epoch 2 adds: {moved}\n[[epochs]]\nlabel = \"epoch 2\"\nscan = \"{scan_2_name}\"\npairs = \"pairs_2.csv\"\n\n[monitoring]\nthickness = 1.5\nsector_deg = 10.0\n\n[gauge]\nwidth = 6.4\nheight = 4.9\nchamfer = 1.2\n\n[unroll]\ncell_station = 2.5\ncell_arc = 0.5\n"
        ),
    )?;
    Ok(files)
}

/// Options of [`generate_shield`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShieldDemoOptions {
    /// Angular step of the scan, degrees (default 1: about 1.6 M points).
    pub step_deg: Real,
    /// Setup spacing, metres (default 10).
    pub setup_every: Real,
    /// Range noise σ, metres (default 2 mm).
    pub noise: Real,
    /// Picking noise σ, metres (default 1 mm).
    pub pick_noise: Real,
    /// Seed (default 1) of the scan and of the planted wriggle.
    pub seed: u64,
    /// Write `scan.laz` instead of `scan.las`.
    pub laz: bool,
}

impl Default for ShieldDemoOptions {
    fn default() -> Self {
        ShieldDemoOptions { step_deg: 1.0, setup_every: 10.0, noise: 0.002, pick_noise: 0.001, seed: 1, laz: false }
    }
}

/// What [`generate_shield`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ShieldDemoFiles {
    /// `tunnel.toml`.
    pub project: PathBuf,
    /// `piles.csv`.
    pub piles: PathBuf,
    /// `profile.toml`.
    pub profile: PathBuf,
    /// `scan.las` or `scan.laz`, `pairs.csv`, `truth.json`.
    pub scan: OutputPaths,
    /// The simulation's summary.
    pub summary: SimulationSummary,
}

/// The shield demo's lining (module doc): the layout over `alignment`, the
/// wriggle from `seed` and the planted zones, steps and occluders.
///
/// # Errors
/// As [`RingLayout::regular`] and [`SectorStep::segment`].
pub fn shield_lining(alignment: &Alignment, seed: u64) -> Result<ShieldOptions> {
    let layout = RingLayout::regular(SHIELD_RING_WIDTH, 1, 0.0, alignment.end(), &SHIELD_JOINTS_DEG)?;
    let d = 2.0 * SHIELD_CIRCLE.radius;
    let mut o = ShieldOptions::wriggle(layout, SHIELD_CIRCLE.radius, &WriggleOptions { offset: 0.02, ovality: 0.004, seed });
    let planted = |o: &ShieldOptions, ring: i64| o.rings.iter().find(|r| r.ring == ring).copied();
    for (ring, ovality) in (58..=64).zip([0.0045, 0.0055, 0.0065, 0.007, 0.0065, 0.0055, 0.0045]) {
        if let Some(r) = planted(&o, ring) {
            o.plant(crate::simulate::PlantedRing { major: d * (1.0 + 0.5 * ovality), minor: d * (1.0 - 0.5 * ovality), major_axis_deg: 5.0, ..r });
        }
    }
    for (ring, sink) in (196..=206).zip([0.015, 0.03, 0.045, 0.055, 0.062, 0.065, 0.062, 0.055, 0.045, 0.03, 0.015]) {
        if let Some(r) = planted(&o, ring) {
            o.plant(crate::simulate::PlantedRing { offset_v: r.offset_v - sink, ..r });
        }
    }
    o.steps.push(SectorStep { ring: 120, from_deg: 30.0, to_deg: 80.0, step: 0.008, segment: None });
    o.steps.push(SectorStep::segment(&o.layout, 150, 2, 0.006)?);
    o.occluders.push(Occluder { from_deg: 95.0, to_deg: 120.0, depth: 0.55 });
    o.occluders.push(Occluder { from_deg: -125.0, to_deg: -100.0, depth: 0.7 });
    Ok(o)
}

/// The `[rings]` table of the shield demo's project.
fn rings_table() -> String {
    let joints = SHIELD_JOINTS_DEG.iter().map(|j| format!("{j:?}")).collect::<Vec<_>>().join(", ");
    let crate::rings::Tolerances { offset, ovality, step } = crate::rings::Tolerances::default();
    format!(
        "[rings]\nwidth = {SHIELD_RING_WIDTH:?}\nfirst_station = 0.0\nfirst_ring = 1\njoints_deg = [{joints}]\noffset_tolerance = {offset:?}\novality_tolerance = {ovality:?}\nstep_tolerance = {step:?}\n"
    )
}

/// Writes the shield demo (module doc) into `dir` (created if missing;
/// files there are replaced): `piles.csv`, `profile.toml`, `scan.las|laz`,
/// `pairs.csv`, `truth.json` and `tunnel.toml`.
///
/// # Errors
/// Invalid options (named), or an I/O error naming the file.
pub fn generate_shield(dir: &Path, opts: &ShieldDemoOptions) -> Result<ShieldDemoFiles> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let piles = shield_piles();
    let alignment = Alignment::new(piles.clone())?;
    let profiles = ProfileTable::constant(Profile::Circle(SHIELD_CIRCLE));
    let options = SimulationOptions {
        scan: ScanOptions { step_h_deg: opts.step_deg, step_v_deg: opts.step_deg, setup_every: opts.setup_every, range_noise: opts.noise, ..ScanOptions::default() },
        deformations: Vec::new(),
        pick_noise: opts.pick_noise,
        transform: TransformChoice::Random,
        seed: opts.seed,
        features: None,
        shield: Some(shield_lining(&alignment, opts.seed)?),
    };
    let scan_name = if opts.laz { "scan.laz" } else { "scan.las" };
    let scan = OutputPaths { scan: dir.join(scan_name), pairs: dir.join("pairs.csv"), truth: dir.join("truth.json") };
    let summary = write_outputs(&Simulator::new(&alignment, &profiles, &options)?, &scan)?;
    let files = ShieldDemoFiles { project: dir.join("tunnel.toml"), piles: dir.join("piles.csv"), profile: dir.join("profile.toml"), scan, summary };
    let mut csv = String::from("station,x,y,z\n");
    for p in &piles {
        csv.push_str(&format!("{},{:.4},{:.4},{:.4}\n", p.station, p.point.x, p.point.y, p.point.z));
    }
    write_text(&files.piles, &csv)?;
    let c = SHIELD_CIRCLE;
    write_text(
        &files.profile,
        &format!(
            "# The shield demo's segment lining, metres.\nkind = \"circle\"\nradius = {}\nlining_thickness = {}\ncentre_height = {:?}\ninvert = {:?}\n",
            c.radius,
            c.lining_thickness,
            c.centre_height,
            c.invert.unwrap_or(c.centre_height - c.radius)
        ),
    )?;
    let head = format!(
        "# tunnelscan demo --shield: a 300 m metro tunnel of 1.2 m segment rings with a simulated scan.\n# Planted ring truth: truth.json, field `shield`.\npiles = \"piles.csv\"\nprofile = \"profile.toml\"\nunit_length = {SHIELD_RING_WIDTH:?}\nscan = \"{scan_name}\"\npairs = \"pairs.csv\"\ntruth = \"truth.json\"\nlabel = \"ring survey\"\n\n[sections]\nevery = 25.0\nfrom = 12.5\nthickness = 0.25\nplane = \"normal\"\n\n# No ICP: it would fit the wriggling, ovalised rings onto the design circle and\n# take their offsets into the transform (measured: 11 mm off the truth).\n[registration]\nrobust = true\nicp = false\n\n[thresholds]\ndeviation_tolerance = 0.05\n\n[unroll]\ncell_station = {SHIELD_RING_WIDTH:?}\ncell_arc = 0.25\n\n"
    );
    write_text(&files.project, &format!("{head}{}", rings_table()))?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn piles_follow_the_straight_and_the_curve_at_unit_speed() {
        let p = piles();
        assert_eq!(p.first().unwrap().station, 0.0);
        assert_eq!(p.last().unwrap().station, LENGTH);
        assert_eq!(p.len(), 27);
        // Horizontal chords between piles never exceed their station difference
        // (arc ≥ chord) and are within the arc's sagitta of it.
        for w in p.windows(2) {
            let ds = w[1].station - w[0].station;
            let chord = (w[1].point - w[0].point).xy().norm();
            let exact = 2.0 * RADIUS * (ds / (2.0 * RADIUS)).sin();
            assert!(chord <= ds + 1e-9 && chord >= exact - 1e-9, "{ds} {chord}");
            assert!(((w[1].point.z - w[0].point.z) - GRADE * ds).abs() < 1e-9);
        }
        // Points on the curve are R from its centre.
        let h0 = HEADING_DEG.to_radians();
        let tc = Point3::new(START[0] + STRAIGHT * h0.cos(), START[1] + STRAIGHT * h0.sin(), 0.0);
        let centre = tc.xy() + nalgebra::Vector2::new(h0.sin(), -h0.cos()) * RADIUS;
        for q in p.iter().filter(|q| q.station >= STRAIGHT) {
            assert!(((q.point.xy() - centre).norm() - RADIUS).abs() < 1e-6);
        }
    }

    #[test]
    fn terrain_covers_the_tunnel_with_10_to_60_m_and_meets_the_portals() {
        let a = Alignment::new(piles()).unwrap();
        let crown = 1.56 + 4.0;
        for s in [60.0, 100.0, 257.5, 400.0, 450.0] {
            let c = a.position(s).unwrap();
            let cover = ground(&a, c.x, c.y).unwrap() - (c.z + crown);
            assert!((10.0..=60.0).contains(&cover), "cover {cover} at {s}");
        }
        for s in [0.0, LENGTH] {
            let c = a.position(s).unwrap();
            let g = ground(&a, c.x, c.y).unwrap() - c.z;
            assert!((g - 6.8).abs() < 0.1, "portal ground {g} above the road at {s}");
        }
        let mesh = terrain(&a, 10.0).unwrap();
        assert!(mesh.triangles.len() > 1000);
        assert!(mesh.vertices.iter().all(|v| v.z.is_finite()));
    }
}
