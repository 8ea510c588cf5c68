//! `gantry-tau simulate`.

/// Options of `gantry-tau simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau simulate`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau simulate` is not available yet")
}
