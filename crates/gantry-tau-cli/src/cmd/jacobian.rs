//! `gantry-tau jacobian`.

/// Options of `gantry-tau jacobian`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau jacobian`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau jacobian` is not available yet")
}
