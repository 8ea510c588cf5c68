//! `gantry-tau fk`.

/// Options of `gantry-tau fk`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau fk`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau fk` is not available yet")
}
