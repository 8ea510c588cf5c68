//! `gantry-tau workspace`.

/// Options of `gantry-tau workspace`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau workspace`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau workspace` is not available yet")
}
