//! `tunnelscan simulate` (being written).

/// Simulate a terrestrial laser scan of the BIM model with known truth.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {}

pub fn run(_args: SimulateArgs) -> anyhow::Result<()> {
    anyhow::bail!("simulate is not implemented yet")
}
