//! Registration of the embedded DejaVu Sans font with plotters.

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

use crate::ReportError;

/// The font family name all plot text uses (registered from embedded DejaVu Sans).
pub const FONT_FAMILY: &str = "sans-serif";

static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers DejaVu Sans as [`FONT_FAMILY`] (normal style) exactly once.
///
/// Called by every plotting function; calling it again is cheap. Other styles
/// (bold, italic) fall back to the normal face.
pub fn ensure_font() -> Result<(), ReportError> {
    REGISTERED
        .get_or_init(|| {
            register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(ReportError::Plot)
}
