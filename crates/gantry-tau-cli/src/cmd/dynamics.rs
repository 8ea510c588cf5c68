//! `gantry-tau dynamics`.

/// Options of `gantry-tau dynamics`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau dynamics`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau dynamics` is not available yet")
}
