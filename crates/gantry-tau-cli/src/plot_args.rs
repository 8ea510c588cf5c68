//! The size and resolution options of every command that writes figures.

use gantry_tau_report::PlotOptions;

/// `--plot-width`, `--plot-dpi`: the layout width of the figures and the PNGs' resolution.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct PlotArgs {
    /// Width of the figures in pixels at 96 dpi (100–16000; default: each figure's own,
    /// 900 for most); heights scale with it.
    #[arg(long, value_name = "PX", value_parser = clap::value_parser!(u32).range(100..=16_000))]
    pub plot_width: Option<u32>,
    /// Resolution of the PNG files, dpi (48–600; 192 doubles the pixels of the 96-dpi
    /// default, with fonts and lines scaled alike; the SVGs are the same at any dpi).
    #[arg(
        long,
        value_name = "DPI",
        default_value_t = PlotOptions::BASE_DPI,
        value_parser = clap::value_parser!(u32).range(48..=600)
    )]
    pub plot_dpi: u32,
}

impl PlotArgs {
    /// The report crate's options.
    ///
    /// # Errors
    /// Out-of-range values (clap has checked them already).
    pub fn options(&self) -> anyhow::Result<PlotOptions> {
        Ok(PlotOptions::new(self.plot_width, self.plot_dpi)?)
    }
}
