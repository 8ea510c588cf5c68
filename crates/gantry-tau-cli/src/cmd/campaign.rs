//! `gantry-tau campaign`.

/// Options of `gantry-tau campaign`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `gantry-tau campaign`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`gantry-tau campaign` is not available yet")
}
