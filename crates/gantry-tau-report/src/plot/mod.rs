//! Plots rendered to SVG and PNG with plotters.
//!
//! Every plot type implements the crate-internal `Drawing` trait, whose
//! `draw` method is generic over the plotters [`DrawingBackend`]; `render`
//! runs it once on the SVG backend and once on the bitmap (PNG) backend.

mod font;
mod histogram;
mod line;
mod scatter;

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::ReportError;
use crate::atomic::{write_atomic_via_path, write_bytes_atomic};

pub use font::{FONT_FAMILY, ensure_font};
pub use histogram::{Histogram, write_histogram};
pub use line::{Figure, LineStyle, Panel, Series, write_figure};
pub use scatter::{ColorScatter, write_color_scatter};

/// Smallest accepted image width or height in pixels.
pub const MIN_SIZE: u32 = 100;
/// Largest accepted image width or height in pixels.
pub const MAX_SIZE: u32 = 16_000;

/// Font size of figure titles (pixels).
pub(crate) const TITLE_SIZE: u32 = 24;
/// Font size of panel captions (pixels).
pub(crate) const CAPTION_SIZE: u32 = 18;
/// Font size of axis descriptions (pixels).
pub(crate) const AXIS_DESC_SIZE: u32 = 15;
/// Font size of tick labels and legends (pixels).
pub(crate) const LABEL_SIZE: u32 = 13;

/// Default colour cycle (matplotlib "tab10").
const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// The `i`-th colour of the default palette (cycling).
pub(crate) fn palette(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// A plot that can be drawn on any plotters backend.
pub(crate) trait Drawing {
    /// Image size in pixels (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws the plot onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ReportError>;
}

/// `<stem>.<ext>` (appending, so dots inside the stem are kept).
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = OsString::from(stem.as_os_str());
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Renders `d` to `<stem>.svg` and `<stem>.png` (each written atomically), creating parent
/// directories.
pub(crate) fn render<D: Drawing>(d: &D, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    let (w, h) = d.size();
    if !(MIN_SIZE..=MAX_SIZE).contains(&w) || !(MIN_SIZE..=MAX_SIZE).contains(&h) {
        return Err(ReportError::Plot(format!(
            "image size {w}x{h} outside the supported range {MIN_SIZE}..={MAX_SIZE} pixels"
        )));
    }
    if stem.as_os_str().is_empty() {
        return Err(ReportError::Plot("empty output path stem".into()));
    }
    ensure_font()?;
    let svg = with_suffix(stem, "svg");
    let png = with_suffix(stem, "png");
    // Both images are drawn before either is renamed into place, so a drawing error leaves the
    // previous pair untouched.
    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, (w, h)).into_drawing_area();
        d.draw(&root)?;
        root.present().map_err(ReportError::plot)?;
    }
    write_atomic_via_path(&png, |tmp| {
        let root = BitMapBackend::new(tmp, (w, h)).into_drawing_area();
        d.draw(&root)?;
        root.present().map_err(ReportError::plot)
    })?;
    write_bytes_atomic(&svg, svg_text)?;
    Ok([svg, png])
}

/// An axis range `(lo, hi)` with `lo < hi` covering the [`usable`] `values`.
///
/// Adds a 5 % margin on both sides. Empty input gives `(0, 1)`; a constant
/// (or numerically constant) input is padded by 5 % of its magnitude, or by
/// 1 around zero. The range is clamped to `±1e300`.
pub(crate) fn axis_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.into_iter().filter(|v| usable(*v)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    padded_range(lo, hi, 0.05)
}

/// `(lo, hi)` widened by `margin` of the span (see [`axis_range`]).
pub(crate) fn padded_range(lo: f64, hi: f64, margin: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let scale = lo.abs().max(hi.abs());
    // Half-spans avoid overflow for values near f64::MAX.
    let half = hi / 2.0 - lo / 2.0;
    let (lo, hi) = if half <= scale * 1e-12 {
        let pad = if scale > 0.0 { scale * 0.05 } else { 1.0 };
        (lo - pad, hi + pad)
    } else {
        let m = 2.0 * half * margin;
        (lo - m, hi + m)
    };
    // plotters' tick computation loops forever if `hi - lo` overflows.
    let (lo, hi) = (lo.max(-AXIS_LIMIT), hi.min(AXIS_LIMIT));
    if lo < hi { (lo, hi) } else { (0.0, 1.0) }
}

/// Whether a data value can be plotted: finite with magnitude at most [`AXIS_LIMIT`].
pub(crate) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= AXIS_LIMIT
}

/// Axis ranges are clamped to `[-AXIS_LIMIT, AXIS_LIMIT]` (data beyond is clipped).
pub(crate) const AXIS_LIMIT: f64 = 1e300;

/// Runs of [`usable`] points: other points split the line.
pub(crate) fn finite_segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if usable(x) && usable(y) {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Tick label text: plotters' default f64 format, without the sign of `-0`.
pub(crate) fn tick_label(v: &f64) -> String {
    let s = <RangedCoordf64 as ValueFormatter<f64>>::format(v);
    match s.strip_prefix('-') {
        Some(rest) if rest.parse::<f64>().is_ok_and(|x| x == 0.0) => rest.to_string(),
        _ => s,
    }
}

/// Tick label for counts: integers without a decimal point.
pub(crate) fn count_label(v: &f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        tick_label(v)
    }
}

/// A chart on f64 × f64 axes, as every plot here draws.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the grid, ticks and axis descriptions in the common style; `y_format` formats the y ticks.
pub(crate) fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_label: &str,
    y_label: &str,
    y_format: &dyn Fn(&f64) -> String,
) -> Result<(), ReportError> {
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&tick_label)
        .y_label_formatter(y_format)
        .label_style(text(LABEL_SIZE))
        .axis_desc_style(text(AXIS_DESC_SIZE))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(ReportError::plot)
}

/// Draws the legend of the labelled series in the upper right corner.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .label_font(text(LABEL_SIZE))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(ReportError::plot)
}

/// A text style in the registered font family.
pub(crate) fn text(size: u32) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().color(&BLACK)
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Helpers shared by the plot tests.

    use std::path::{Path, PathBuf};
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fresh, unique directory under the system temp dir.
    pub fn temp_dir(tag: &str) -> PathBuf {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "gantry-tau-report-{}-{}-{tag}",
            std::process::id(),
            n
        ));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    /// Asserts both output files are valid-looking and the SVG names `names`.
    pub fn check_outputs(paths: &[PathBuf; 2], names: &[&str]) {
        let [svg, png] = paths;
        assert_eq!(svg.extension().and_then(|e| e.to_str()), Some("svg"));
        assert_eq!(png.extension().and_then(|e| e.to_str()), Some("png"));
        let svg_text = std::fs::read_to_string(svg).expect("read svg");
        assert!(svg_text.contains("<svg"), "no <svg in {}", svg.display());
        for name in names {
            assert!(svg_text.contains(name), "SVG lacks {name:?}");
        }
        let png_bytes = std::fs::read(png).expect("read png");
        assert!(png_bytes.len() > 8);
        assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");
    }

    /// Removes a test directory (best effort), unless the environment
    /// variable `GANTRY_TAU_REPORT_KEEP` is set (to inspect the plots).
    pub fn cleanup(dir: &Path) {
        if std::env::var_os("GANTRY_TAU_REPORT_KEEP").is_some() {
            eprintln!("kept {}", dir.display());
            return;
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(axis_range([]), (0.0, 1.0));
        assert_eq!(axis_range([f64::NAN, f64::INFINITY]), (0.0, 1.0));
        let (lo, hi) = axis_range([0.0, 10.0]);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        let (lo, hi) = axis_range([3.0, 3.0]);
        assert!(lo < 3.0 && hi > 3.0);
        let (lo, hi) = axis_range([0.0]);
        assert_eq!((lo, hi), (-1.0, 1.0));
        assert_eq!(axis_range([-f64::MAX, f64::MAX]), (0.0, 1.0));
        let (lo, hi) = axis_range([-1e300, 1e300]);
        assert!(lo.is_finite() && hi.is_finite() && lo < hi);
    }

    #[test]
    fn segments_split_at_nan() {
        let s = finite_segments(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn suffix_keeps_dots() {
        assert_eq!(tick_label(&-1e-17), "0.0");
        assert_eq!(tick_label(&-0.5), "-0.5");
        assert_eq!(count_label(&35.0), "35");
        assert_eq!(
            with_suffix(Path::new("a/fig.v2"), "svg"),
            PathBuf::from("a/fig.v2.svg")
        );
    }
}
