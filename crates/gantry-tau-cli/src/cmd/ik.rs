//! `gantry-tau ik`.

/// Options of `gantry-tau ik`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau ik`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau ik` is not available yet")
}
