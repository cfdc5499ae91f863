//! `tunnelscan section | deviation` (being written).

/// Cut cross-sections at stations: scan, BIM and terrain in one frame.
#[derive(Debug, clap::Args)]
pub struct SectionArgs {}

/// Per-point scan-vs-BIM deviation of a whole scan.
#[derive(Debug, clap::Args)]
pub struct DeviationArgs {}

pub fn section(_args: SectionArgs) -> anyhow::Result<()> {
    anyhow::bail!("section is not implemented yet")
}

pub fn deviation(_args: DeviationArgs) -> anyhow::Result<()> {
    anyhow::bail!("deviation is not implemented yet")
}
