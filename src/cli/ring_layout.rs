//! The ring layout's flags, shared by every command that knows segment rings
//! (`rings`, `model`): a regular layout or a ring build log, and the segment
//! joints.

use anyhow::Context;
use std::path::PathBuf;
use tunnelscan::alignment::Alignment;
use tunnelscan::io;
use tunnelscan::rings::{LayoutSpec, RingLayout};

/// Ring layout: a regular one (--ring-width, --first-station, --first-ring)
/// or a ring build log (--rings), and the segment joints (--joints-deg).
#[derive(Debug, clap::Args)]
pub struct RingLayoutArgs {
    /// Ring width, metres: the regular layout's (with --first-station), or
    /// the last ring's of a --rings log.
    #[arg(long, value_name = "W")]
    pub ring_width: Option<f64>,
    /// Station of the first ring's start face, metres (regular layout).
    #[arg(long, value_name = "S", allow_hyphen_values = true, requires = "ring_width", conflicts_with = "rings")]
    pub first_station: Option<f64>,
    /// Number of the first ring (regular layout).
    #[arg(long, value_name = "N", default_value_t = tunnelscan::rings::DEFAULT_FIRST_RING, allow_hyphen_values = true)]
    pub first_ring: i64,
    /// Ring build log CSV `ring,station[,key_deg]`.
    #[arg(long, value_name = "R.csv")]
    pub rings: Option<PathBuf>,
    /// Segment joints, crown-based degrees, comma-separated (positive to +u).
    #[arg(long, value_name = "D1,D2,..", allow_hyphen_values = true, value_delimiter = ',')]
    pub joints_deg: Vec<f64>,
}

impl RingLayoutArgs {
    /// Whether any ring layout flag is given (a command for which rings are
    /// optional measures them then).
    pub fn given(&self) -> bool {
        self.ring_width.is_some() || self.first_station.is_some() || self.rings.is_some() || !self.joints_deg.is_empty()
    }

    /// The layout the flags describe; a regular layout runs to the end of
    /// `alignment`.
    pub fn layout(&self, alignment: &Alignment) -> anyhow::Result<RingLayout> {
        if let Some(path) = &self.rings {
            let spec = LayoutSpec::Log { rings: io::rings::read_ring_log(path)?, last_width: self.ring_width };
            return spec.layout(alignment.end(), &self.joints_deg).with_context(|| format!("the ring log {}", path.display()));
        }
        match (self.ring_width, self.first_station) {
            (Some(width), Some(first_station)) => {
                Ok(LayoutSpec::Regular { width, first_ring: self.first_ring, first_station }.layout(alignment.end(), &self.joints_deg)?)
            }
            _ => anyhow::bail!("give the ring layout: --ring-width W --first-station S [--first-ring N], or --rings R.csv"),
        }
    }
}
