//! The size and resolution of the written images.

use serde::{Deserialize, Serialize};

use super::{MAX_SIZE, MIN_SIZE};
use crate::ReportError;

/// Size and resolution of written images.
///
/// The SVG and the PNG share one layout (`width` × the figure's height scaled to it); the PNG
/// is drawn `dpi / 96` times larger, with every font, line and margin scaled alike, so a
/// 192-dpi PNG is the 96-dpi one at twice the pixel density.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlotOptions {
    /// Layout width in (96-dpi) pixels; `None` keeps each figure's own width (900 for most).
    pub width: Option<u32>,
    /// Resolution of the PNG, dots per inch (96: one pixel per layout pixel).
    pub dpi: u32,
}

impl Default for PlotOptions {
    /// The figures' own widths at 96 dpi.
    fn default() -> Self {
        Self {
            width: None,
            dpi: Self::BASE_DPI,
        }
    }
}

impl PlotOptions {
    /// The resolution of one layout pixel, dpi.
    pub const BASE_DPI: u32 = 96;
    /// Lowest accepted `dpi`.
    pub const MIN_DPI: u32 = 48;
    /// Highest accepted `dpi`.
    pub const MAX_DPI: u32 = 600;

    /// Checked options: `width` within `100..=16000` pixels, `dpi` within `48..=600`.
    ///
    /// # Errors
    /// [`ReportError::Plot`] naming the value out of range.
    pub fn new(width: Option<u32>, dpi: u32) -> Result<Self, ReportError> {
        if let Some(w) = width
            && !(MIN_SIZE..=MAX_SIZE).contains(&w)
        {
            return Err(ReportError::Plot(format!(
                "plot width {w} px outside {MIN_SIZE}..={MAX_SIZE}"
            )));
        }
        if !(Self::MIN_DPI..=Self::MAX_DPI).contains(&dpi) {
            return Err(ReportError::Plot(format!(
                "plot resolution {dpi} dpi outside {}..={}",
                Self::MIN_DPI,
                Self::MAX_DPI
            )));
        }
        Ok(Self { width, dpi })
    }

    /// The layout size for a figure of nominal size `(w, h)`: `(width, h · width / w)`.
    #[must_use]
    pub fn size(&self, (w, h): (u32, u32)) -> (u32, u32) {
        match self.width {
            Some(width) if w > 0 => {
                let h = (f64::from(h) * f64::from(width) / f64::from(w)).round();
                (width, h.clamp(0.0, f64::from(u32::MAX)) as u32)
            }
            _ => (w, h),
        }
    }

    /// PNG pixels per layout pixel, `dpi / 96`.
    #[must_use]
    pub fn png_scale(&self) -> f64 {
        f64::from(self.dpi.clamp(Self::MIN_DPI, Self::MAX_DPI)) / f64::from(Self::BASE_DPI)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checked_and_scaled() {
        assert!(PlotOptions::new(Some(50), 96).is_err());
        assert!(PlotOptions::new(None, 20).is_err());
        assert!(PlotOptions::new(None, 2000).is_err());
        let o = PlotOptions::new(Some(1800), 192).expect("valid");
        assert_eq!(o.size((900, 400)), (1800, 800));
        assert_eq!(o.png_scale(), 2.0);
        assert_eq!(PlotOptions::default().size((900, 400)), (900, 400));
        // A PNG beyond 16000 pixels is refused, not allocated.
        let huge = PlotOptions::new(Some(16_000), 600).expect("valid");
        let fig = crate::Figure::single(crate::Panel::default());
        let dir = crate::plot::test_util::temp_dir("huge");
        assert!(crate::write_figure_with(&fig, &dir.join("x"), &huge).is_err());
        crate::plot::test_util::cleanup(&dir);
    }
}
