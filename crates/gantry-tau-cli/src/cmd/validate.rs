//! `gantry-tau validate`.

/// Options of `gantry-tau validate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau validate`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau validate` is not available yet")
}
