//! Plots rendered to SVG and PNG with plotters.
//!
//! Every plot type implements the crate-internal `Drawing` trait, whose
//! `draw` method is generic over the plotters [`DrawingBackend`]; `render`
//! runs it once on the SVG backend and once on the bitmap (PNG) backend.

mod font;
mod histogram;
mod legend;
mod line;
mod options;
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
pub use histogram::{Histogram, write_histogram, write_histogram_with};
pub use legend::Marker;
pub use line::{Figure, LineStyle, Panel, Series, write_figure, write_figure_with};
pub use options::PlotOptions;
pub use scatter::{ColorScatter, write_color_scatter, write_color_scatter_with};

pub(crate) use legend::{Glyph, draw_legend_row, legend_height};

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

/// The pixel scale of one rendering: every font size, margin, line width and marker radius is
/// multiplied by it (1 for the SVG, `dpi / 96` for the PNG).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Px(pub f64);

impl Px {
    /// `n` nominal pixels at this scale (at least 1).
    pub fn n(self, n: u32) -> u32 {
        (f64::from(n) * self.0).round().max(1.0) as u32
    }

    /// `n` nominal pixels at this scale, signed.
    pub fn i(self, n: i32) -> i32 {
        (f64::from(n) * self.0).round() as i32
    }
}

/// A plot that can be drawn on any plotters backend.
pub(crate) trait Drawing {
    /// Nominal image size in pixels (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws the plot onto `root`, sizes scaled by `px`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        px: Px,
    ) -> Result<(), ReportError>;
}

/// `<stem>.<ext>` (appending, so dots inside the stem are kept).
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = OsString::from(stem.as_os_str());
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Renders `d` to `<stem>.svg` and `<stem>.png` (each written atomically), creating parent
/// directories; `options` sets the width and the PNG's resolution.
pub(crate) fn render<D: Drawing>(
    d: &D,
    stem: &Path,
    options: &PlotOptions,
) -> Result<[PathBuf; 2], ReportError> {
    let (w, h) = options.size(d.size());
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
        d.draw(&root, Px(1.0))?;
        root.present().map_err(ReportError::plot)?;
    }
    let scale = options.png_scale();
    let png_size = (Px(scale).n(w), Px(scale).n(h));
    if png_size.0 > MAX_SIZE || png_size.1 > MAX_SIZE {
        return Err(ReportError::Plot(format!(
            "PNG size {}x{} (at {} dpi) above {MAX_SIZE} pixels",
            png_size.0, png_size.1, options.dpi
        )));
    }
    write_atomic_via_path(&png, |tmp| {
        let root = BitMapBackend::new(tmp, png_size).into_drawing_area();
        d.draw(&root, Px(scale))?;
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

/// The number of decimals the ticks of an axis over `lo..hi` need: those of the step of about
/// `labels` ticks that plotters picks (a 1, 2 or 5 times a power of ten), so that every tick
/// of one axis has the same number of decimals and integer steps print as integers ("50").
/// `None` when the span is outside `1e-9..1e9` (plotters' own format is used then).
pub(crate) fn tick_decimals(lo: f64, hi: f64, labels: usize) -> Option<usize> {
    let span = hi - lo;
    if !(span.is_finite() && (1e-9..=1e9).contains(&span)) {
        return None;
    }
    let raw = span / labels.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    Some((-step.log10().floor()).max(0.0) as usize)
}

/// A tick label with `decimals` decimals (more where `v` needs them), without the sign of `-0`.
pub(crate) fn fixed_label(v: f64, decimals: Option<usize>) -> String {
    let Some(d) = decimals else {
        return tick_label(&v);
    };
    let tol = 10f64.powi(-(i32::try_from(d).unwrap_or(12)) - 6) * v.abs().max(1.0);
    let d = (d..d + 4)
        .find(|&k| {
            let s = format!("{v:.k$}");
            s.parse::<f64>().is_ok_and(|x| (x - v).abs() <= tol)
        })
        .unwrap_or(d);
    let s = format!("{v:.d$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.parse::<f64>().is_ok_and(|x| x == 0.0) => rest.to_string(),
        _ => s,
    }
}

/// Ticks plotters draws per axis by default (its `x_labels`/`y_labels`).
pub(crate) const TICKS: usize = 10;

/// A chart on f64 × f64 axes, as every plot here draws.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the grid, ticks and axis descriptions in the common style; ticks of both axes carry
/// the decimals their step needs ([`tick_decimals`]); with `y_counts` only integer y ticks are
/// labelled.
pub(crate) fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_label: &str,
    y_label: &str,
    y_counts: bool,
    px: Px,
) -> Result<(), ReportError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let xd = tick_decimals(xr.start, xr.end, TICKS);
    let yd = tick_decimals(yr.start, yr.end, TICKS);
    let x_format = move |v: &f64| fixed_label(*v, xd);
    // Counts label only their integer ticks.
    let y_format = move |v: &f64| {
        if !y_counts {
            fixed_label(*v, yd)
        } else if v.fract() == 0.0 {
            count_label(v)
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(TICKS)
        .y_labels(TICKS)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style(text(px.n(LABEL_SIZE)))
        .axis_desc_style(text(px.n(AXIS_DESC_SIZE)))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .set_all_tick_mark_size(px.i(5))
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
        assert_eq!(fixed_label(50.0, tick_decimals(0.0, 400.0, TICKS)), "50");
        assert_eq!(fixed_label(0.5, tick_decimals(0.0, 2.0, TICKS)), "0.5");
        assert_eq!(fixed_label(1.0, tick_decimals(0.0, 2.0, TICKS)), "1.0");
        assert_eq!(fixed_label(-1e-17, tick_decimals(-1.0, 1.0, TICKS)), "0.0");
        assert_eq!(fixed_label(0.25, tick_decimals(0.0, 2.0, TICKS)), "0.25");
        assert_eq!(
            with_suffix(Path::new("a/fig.v2"), "svg"),
            PathBuf::from("a/fig.v2.svg")
        );
    }
}
