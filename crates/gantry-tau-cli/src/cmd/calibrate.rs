//! `gantry-tau calibrate`.

/// Options of `gantry-tau calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau calibrate`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau calibrate` is not available yet")
}
