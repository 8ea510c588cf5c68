//! `gantry-tau robot`.

/// Options of `gantry-tau robot`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau robot`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau robot` is not available yet")
}
