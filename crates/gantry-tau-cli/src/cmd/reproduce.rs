//! `gantry-tau reproduce`.

/// Options of `gantry-tau reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau reproduce`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau reproduce` is not available yet")
}
