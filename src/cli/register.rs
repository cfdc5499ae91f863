//! `tunnelscan register` (being written).

/// Compute the rigid scan→BIM transform from control-point pairs (SVD).
#[derive(Debug, clap::Args)]
pub struct RegisterArgs {}

pub fn run(_args: RegisterArgs) -> anyhow::Result<()> {
    anyhow::bail!("register is not implemented yet")
}
