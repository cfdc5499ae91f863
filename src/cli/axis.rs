//! `tunnelscan axis`: the as-built axis (and profile) of a tunnel from its
//! scan alone, and with a design the built axis against it.

use anyhow::Context;
use std::path::PathBuf;
use tunnelscan::axis::{self, AxisOptions, Design};
use tunnelscan::io;

/// Derive the tunnel's axis from the scan: for old tunnels and mines with no
/// design, and for the built axis against the design.
///
/// Seed: with --alignment, the design; without, the principal axis of a
/// thinned sample at one end of the scan, then the drift followed slice by
/// slice (every --track-step m), so a curved drift of any length is tracked.
/// Slices every --every m of station, --slice-thickness thick, normal to the
/// current axis: each point located on it (station, u, v), within --reach of
/// it. Per slice the axis point: with a circle profile the centre of the
/// robust ellipse/circle fit of the points within --band of the design circle
/// above its track bed; with another profile the robust 2D offset of the
/// template to the points above its floor (+ --bed-margin; Tukey-weighted,
/// clutter left out); with no profile the area centroid of the section
/// contour (per --bin-deg bin the lining's radius, clutter in front of it
/// left out, gaps interpolated; it needs --min-contour-coverage degrees
/// covered, fits --min-coverage).
/// Iterated until no slice moves more than --tolerance (--contour-tolerance
/// for a contour centroid); a slice whose fit
/// fails, whose RMS exceeds --max-rms or that is off its neighbours' trend
/// is dropped and named.
///
/// Stations: with a design its chainage; without, the horizontal length
/// along the axis from --start-station at the first slice, increasing in the
/// order the scan's points were recorded (--reverse: against it).
///
/// Writes --out as a piles CSV (station,x,y,z: what every command takes as
/// --alignment), --landxml as a LandXML 1.2 alignment (Lines + PVIs),
/// --profile-out as a polyline profile TOML (and STEM_vertices.txt beside
/// it): the median section contour over --profile-window m around
/// --profile-station (default: the axis's middle). Prints JSON {"axis",
/// "slices", "dropped", "against_design"}: per slice station, point, last
/// move (moved_u, moved_v), rms, points, used, coverage_deg, method; with a
/// design, per slice the built axis's design station, u (left), v (up) off
/// the design axis and station_shift (built horizontal length minus design
/// chainage since the first slice), metres.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  tunnelscan axis --scan drift.laz --out axis.csv --landxml axis.xml --profile-out built.toml\n  tunnelscan axis --scan tunnel.laz --alignment design.xml --profile circle.toml --out built_axis.csv")]
pub struct AxisArgs {
    /// The scan (LAS, LAZ, COPC, E57, PLY, PCD, XYZ), in the design's frame when a design is given.
    #[arg(long, value_name = "S.las")]
    scan: PathBuf,
    #[command(flatten)]
    read: super::ReadArgs,
    /// Design centreline (piles CSV, LandXML 1.2, IFC 4.3): the seed and the stations.
    #[arg(long = "alignment", visible_alias = "piles", value_name = "FILE")]
    alignment: Option<PathBuf>,
    /// The design alignment to use when the file holds several.
    #[arg(long, value_name = "NAME", requires = "alignment")]
    alignment_name: Option<String>,
    /// Height of a design alignment without a vertical profile, metres.
    #[arg(long, value_name = "Z", allow_hyphen_values = true, requires = "alignment")]
    elevation: Option<f64>,
    /// Refuse a design file whose elements do not meet exactly.
    #[arg(long, requires = "alignment")]
    strict: bool,
    /// Design profile TOML: circle = circle/ellipse centres, other = the template's offset; none = contour centroids.
    #[arg(long, value_name = "P.toml")]
    profile: Option<PathBuf>,
    /// The axis as a piles CSV (station,x,y,z).
    #[arg(long, value_name = "axis.csv")]
    out: PathBuf,
    /// The axis also as a LandXML 1.2 alignment.
    #[arg(long, value_name = "axis.xml")]
    landxml: Option<PathBuf>,
    /// The as-built profile as a polyline profile TOML (and STEM_vertices.txt).
    #[arg(long, value_name = "built.toml")]
    profile_out: Option<PathBuf>,
    /// Slice spacing and axis point spacing, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().every)]
    every: f64,
    /// Slice thickness, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().slice_thickness)]
    slice_thickness: f64,
    /// Station of the first slice without a design.
    #[arg(long, value_name = "S", default_value_t = AxisOptions::default().start_station, allow_hyphen_values = true, conflicts_with = "alignment")]
    start_station: f64,
    /// Stations against the scan's recording order (without a design).
    #[arg(long, conflicts_with = "alignment")]
    reverse: bool,
    /// Farthest a point may be from the axis and be used, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().reach)]
    reach: f64,
    /// Largest distance from the design intrados of a point fitted, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().band)]
    band: f64,
    /// Leave out of the fits the points below the design floor or track bed plus this, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().bed_margin, allow_hyphen_values = true)]
    bed_margin: f64,
    /// Angular bin of the section contour, degrees.
    #[arg(long, value_name = "DEG", default_value_t = AxisOptions::default().bin_deg)]
    bin_deg: f64,
    /// Least angular coverage of a slice's fitted points, degrees.
    #[arg(long, value_name = "DEG", default_value_t = AxisOptions::default().min_coverage_deg)]
    min_coverage: f64,
    /// Least angular coverage of a section contour (no profile, and the seed), degrees.
    #[arg(long, value_name = "DEG", default_value_t = AxisOptions::default().min_contour_coverage_deg)]
    min_contour_coverage: f64,
    /// Drop slices whose RMS residual exceeds this, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().max_rms)]
    max_rms: f64,
    /// Stop when no slice moves more than this, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().tolerance)]
    tolerance: f64,
    /// The same for a slice whose point is its contour's centroid (no profile), metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().contour_tolerance)]
    contour_tolerance: f64,
    /// Most iterations.
    #[arg(long, value_name = "N", default_value_t = AxisOptions::default().max_iterations)]
    max_iterations: usize,
    /// Step of the seed's walk along the drift, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().track_step)]
    track_step: f64,
    /// Most scan points used (an even stride through the file).
    #[arg(long, value_name = "N", default_value_t = AxisOptions::default().max_points)]
    max_points: usize,
    /// Station window of the as-built profile, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().profile_window)]
    profile_window: f64,
    /// Middle of the as-built profile's window (default: the axis's middle).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    profile_station: Option<f64>,
    /// Lining thickness of the as-built profile without a design profile, metres.
    #[arg(long, value_name = "M", default_value_t = AxisOptions::default().profile_thickness)]
    profile_thickness: f64,
}

impl AxisArgs {
    fn options(&self) -> anyhow::Result<AxisOptions> {
        let o = AxisOptions {
            every: self.every,
            slice_thickness: self.slice_thickness,
            start_station: self.start_station,
            reverse: self.reverse,
            reach: self.reach,
            band: self.band,
            bed_margin: self.bed_margin,
            bin_deg: self.bin_deg,
            min_coverage_deg: self.min_coverage,
            min_contour_coverage_deg: self.min_contour_coverage,
            max_rms: self.max_rms,
            tolerance: self.tolerance,
            contour_tolerance: self.contour_tolerance,
            max_iterations: self.max_iterations,
            track_step: self.track_step,
            max_points: self.max_points,
            profile_window: self.profile_window,
            profile_station: self.profile_station,
            profile_thickness: self.profile_thickness,
            ..AxisOptions::default()
        };
        o.validate()?;
        Ok(o)
    }
}

pub fn run(a: AxisArgs) -> anyhow::Result<()> {
    let opts = a.options()?;
    let vertices = a.profile_out.as_ref().map(|p| io::axis::vertex_path(p));
    let inputs = [("--scan", Some(&a.scan)), ("--alignment", a.alignment.as_ref()), ("--profile", a.profile.as_ref())];
    let mut outputs = vec![("--out", a.out.as_path())];
    outputs.extend(a.landxml.as_deref().map(|p| ("--landxml", p)));
    outputs.extend(a.profile_out.as_deref().map(|p| ("--profile-out", p)));
    outputs.extend(vertices.as_deref().map(|p| ("--profile-out (vertices)", p)));
    super::check_outputs(&inputs, &outputs)?;
    let design = a.alignment.as_ref().map(|p| super::load_alignment(p, a.alignment_name.as_deref(), a.elevation, a.strict)).transpose()?;
    let profiles = a.profile.as_ref().map(|p| io::profile::read_profile(p)).transpose()?;
    let design = Design { alignment: design.as_ref().map(|d| &d.alignment), profiles: profiles.as_ref() };
    let points = io::axis::read_points(&a.scan, &a.read.options(), &opts).with_context(|| format!("reading {}", a.scan.display()))?;
    let built = axis::derive(&points, design, &opts).with_context(|| format!("the axis of {}", a.scan.display()))?;
    if !built.converged {
        eprintln!(
            "tunnelscan: warning: the axis still moved {:.4} m in the last of {} iterations (--tolerance {}, --contour-tolerance {})",
            built.moved, built.iterations, opts.tolerance, opts.contour_tolerance
        );
    }
    let profile = a
        .profile_out
        .as_ref()
        .map(|_| axis::built_profile(&points, &built, design, &opts))
        .transpose()
        .with_context(|| format!("the as-built profile of {}", a.scan.display()))?;
    let mut files = vec![(a.out.as_path(), io::axis::piles_csv(&built.alignment))];
    if let Some(p) = &a.landxml {
        let v: Vec<_> = built.slices.iter().map(|s| (s.station, s.point)).collect();
        files.push((p.as_path(), io::landxml::polyline_landxml("as-built axis", &v)?));
    }
    if let (Some(p), Some(v), Some(profile)) = (&a.profile_out, &vertices, &profile) {
        let name = v.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let (toml, text) = io::axis::profile_files(profile, &name);
        files.push((p.as_path(), toml));
        files.push((v.as_path(), text));
    }
    io::axis::write_together(&files)?;
    super::print_json(&serde_json::to_value(axis::workflow::Record::new(&built, profile.as_ref())?)?)
}
