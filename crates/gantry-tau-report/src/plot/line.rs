//! Line/point figures with one or more vertically stacked panels.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    CAPTION_SIZE, Chart, Drawing, Glyph, Marker, PlotOptions, Px, TITLE_SIZE, axis_range,
    draw_legend_row, draw_mesh, finite_segments, legend_height, palette, render, text, usable,
};
use crate::ReportError;

/// Default figure width in pixels.
pub const DEFAULT_WIDTH: u32 = 900;
/// Default height of one panel in pixels.
pub const PANEL_HEIGHT: u32 = 300;
/// Extra height reserved for the figure title in pixels.
pub const TITLE_HEIGHT: u32 = 60;

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LineStyle {
    /// A continuous line.
    #[default]
    Solid,
    /// A dashed line.
    Dashed,
    /// Unconnected point markers.
    Points,
}

/// One named data series of a [`Panel`].
///
/// Non-finite points (and magnitudes above `1e300`) are skipped; for lines
/// they split the line into pieces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend entry (an empty name gives no legend entry).
    pub name: String,
    /// The `(x, y)` data.
    pub points: Vec<(f64, f64)>,
    /// Line or marker style.
    pub style: LineStyle,
    /// RGB colour; `None` picks the next colour of the default palette.
    pub color: Option<(u8, u8, u8)>,
    /// Marker drawn at every point (for [`LineStyle::Points`] `None` means [`Marker::Dot`]).
    #[serde(default)]
    pub marker: Option<Marker>,
    /// Line width, pixels.
    #[serde(default = "default_width")]
    pub width: u32,
}

/// The default line width, pixels.
fn default_width() -> u32 {
    2
}

impl Series {
    /// A series with the default colour, no marker and 2-pixel lines.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: LineStyle) -> Self {
        Self {
            name: name.into(),
            points,
            style,
            color: None,
            marker: None,
            width: default_width(),
        }
    }

    /// The series in colour `rgb`.
    #[must_use]
    pub fn with_color(mut self, rgb: (u8, u8, u8)) -> Self {
        self.color = Some(rgb);
        self
    }

    /// The series with `marker` at every point.
    #[must_use]
    pub fn with_marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// The series with lines `width` pixels wide.
    #[must_use]
    pub fn with_width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }
}

/// One set of axes with a caption, axis labels, a legend and its series.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Panel {
    /// Caption above the axes.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The data series, drawn in this order (the last on top).
    pub series: Vec<Series>,
    /// One metre (one unit) is as long on both axes (drawings of the robot).
    #[serde(default)]
    pub equal_aspect: bool,
}

/// A figure of one or more panels stacked vertically (Fig. 7 of the paper has 3 panels: carts 1..3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Figure title (drawn above the panels unless empty).
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Panels per row (1: stacked vertically).
    #[serde(default = "one")]
    pub columns: usize,
}

/// One column.
fn one() -> usize {
    1
}

impl Figure {
    /// A figure with several panels and the default size
    /// (`900 x (300 * panels + 60)`).
    pub fn new(title: impl Into<String>, panels: Vec<Panel>) -> Self {
        let (width, height) = Self::default_size(panels.len());
        Self {
            title: title.into(),
            panels,
            width,
            height,
            columns: 1,
        }
    }

    /// A figure with one panel, no separate figure title and the default size (900 x 360).
    pub fn single(panel: Panel) -> Self {
        Self::new(String::new(), vec![panel])
    }

    /// The default size `(900, 300 * panels + 60)` for `panels` panels.
    pub fn default_size(panels: usize) -> (u32, u32) {
        let n = u32::try_from(panels.max(1)).unwrap_or(u32::MAX);
        (
            DEFAULT_WIDTH,
            PANEL_HEIGHT.saturating_mul(n).saturating_add(TITLE_HEIGHT),
        )
    }
}

/// Writes `<stem>.svg` and `<stem>.png` (creating parent directories) at the default size;
/// returns the two paths.
pub fn write_figure(fig: &Figure, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    render(fig, stem, &PlotOptions::default())
}

/// [`write_figure`] with the size and resolution of `options`.
pub fn write_figure_with(
    fig: &Figure,
    stem: &Path,
    options: &PlotOptions,
) -> Result<[PathBuf; 2], ReportError> {
    render(fig, stem, options)
}

impl Drawing for Figure {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        px: Px,
    ) -> Result<(), ReportError> {
        root.fill(&WHITE).map_err(ReportError::plot)?;
        let body = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, text(px.n(TITLE_SIZE)))
                .map_err(ReportError::plot)?
        };
        if self.panels.is_empty() {
            return Ok(());
        }
        let columns = self.columns.clamp(1, self.panels.len());
        let rows = self.panels.len().div_ceil(columns);
        let areas = body.split_evenly((rows, columns));
        for (panel, area) in self.panels.iter().zip(&areas) {
            draw_panel(area, panel, px)?;
        }
        Ok(())
    }
}

/// The colour of series `i` of a panel.
fn series_color(s: &Series, i: usize) -> RGBColor {
    s.color
        .map_or_else(|| palette(i), |(r, g, b)| RGBColor(r, g, b))
}

/// `(lo, hi)` widened about its centre to `span`, if narrower.
fn widen(range: (f64, f64), span: f64) -> (f64, f64) {
    let (lo, hi) = range;
    if hi - lo >= span {
        return range;
    }
    let mid = lo / 2.0 + hi / 2.0;
    (mid - span / 2.0, mid + span / 2.0)
}

/// Draws one panel (caption, legend row, axes, series) filling `area`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    px: Px,
) -> Result<(), ReportError> {
    let finite = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| usable(*x) && usable(*y))
    };
    let (mut xr, mut yr) = (
        axis_range(finite().map(|p| p.0)),
        axis_range(finite().map(|p| p.1)),
    );

    let area = if panel.title.is_empty() {
        area.clone()
    } else {
        area.titled(&panel.title, text(px.n(CAPTION_SIZE)))
            .map_err(ReportError::plot)?
    };
    let entries: Vec<(String, Glyph)> = panel
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.name.is_empty())
        .map(|(i, s)| (s.name.clone(), glyph(s, series_color(s, i))))
        .collect();
    let (legend, plot) = area.split_vertically(legend_height(entries.len(), px));
    draw_legend_row(&legend, &entries, px)?;

    let (x_area, y_area, margin) = (px.n(45), px.n(80), px.n(10));
    if panel.equal_aspect {
        let (w, h) = plot.dim_in_pixel();
        let w = f64::from(w.saturating_sub(y_area + 2 * margin).max(1));
        let h = f64::from(h.saturating_sub(x_area + 2 * margin).max(1));
        let per_px = ((xr.1 - xr.0) / w).max((yr.1 - yr.0) / h);
        xr = widen(xr, per_px * w);
        yr = widen(yr, per_px * h);
    }
    let mut chart = ChartBuilder::on(&plot)
        .margin(margin)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(ReportError::plot)?;
    draw_mesh(&mut chart, &panel.x_label, &panel.y_label, false, px)?;

    for (i, s) in panel.series.iter().enumerate() {
        draw_series(&mut chart, s, series_color(s, i), px)?;
    }
    Ok(())
}

/// The legend glyph of `s` in `color`.
fn glyph(s: &Series, color: RGBColor) -> Glyph {
    match s.style {
        LineStyle::Points => Glyph::Line {
            color,
            dashed: false,
            width: 0,
            marker: Some(s.marker.unwrap_or(Marker::Dot)),
        },
        LineStyle::Solid | LineStyle::Dashed => Glyph::Line {
            color,
            dashed: s.style == LineStyle::Dashed,
            width: s.width,
            marker: s.marker,
        },
    }
}

/// Draws the lines and markers of one series.
fn draw_series<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series,
    color: RGBColor,
    px: Px,
) -> Result<(), ReportError> {
    let line = ShapeStyle {
        color: color.to_rgba(),
        filled: false,
        stroke_width: px.n(s.width),
    };
    let segments = finite_segments(&s.points);
    let long = || segments.iter().filter(|seg| seg.len() > 1);
    match s.style {
        LineStyle::Solid => {
            chart
                .draw_series(long().map(|seg| PathElement::new(seg.clone(), line)))
                .map_err(ReportError::plot)?;
        }
        LineStyle::Dashed => {
            chart
                .draw_series(
                    long().map(|seg| DashedPathElement::new(seg.clone(), px.n(9), px.n(6), line)),
                )
                .map_err(ReportError::plot)?;
        }
        LineStyle::Points => {}
    }
    // Markers where asked for, and at isolated points of a line (which would be invisible).
    let marker = match s.style {
        LineStyle::Points => Some(s.marker.unwrap_or(Marker::Dot)),
        _ => s.marker,
    };
    let points: Vec<(f64, f64)> = match marker {
        Some(_) => segments.iter().flatten().copied().collect(),
        None => segments
            .iter()
            .filter(|seg| seg.len() == 1)
            .map(|seg| seg[0])
            .collect(),
    };
    draw_markers(chart, &points, marker.unwrap_or(Marker::Dot), color, px)
}

/// Draws `marker` (radius 3 nominal pixels) at each of `points`.
pub(crate) fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[(f64, f64)],
    marker: Marker,
    color: RGBColor,
    px: Px,
) -> Result<(), ReportError> {
    let r = px.i(3).max(1);
    let thin = ShapeStyle {
        color: color.to_rgba(),
        filled: false,
        stroke_width: px.n(1),
    };
    let at = || points.iter().map(|&p| EmptyElement::at(p));
    match marker {
        Marker::Dot => chart
            .draw_series(at().map(|e| e + Circle::new((0, 0), r, color.filled())))
            .map(|_| ()),
        Marker::Ring => chart
            .draw_series(at().map(|e| e + Circle::new((0, 0), r, thin)))
            .map(|_| ()),
        Marker::Square => chart
            .draw_series(at().map(|e| e + Rectangle::new([(-r, -r), (r, r)], color.filled())))
            .map(|_| ()),
        Marker::Cross => chart
            .draw_series(at().map(|e| {
                e + PathElement::new(vec![(-r, -r), (r, r)], thin)
                    + PathElement::new(vec![(-r, r), (r, -r)], thin)
            }))
            .map(|_| ()),
    }
    .map_err(ReportError::plot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    fn sine(n: usize, phase: f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.05;
                (t, (t + phase).sin())
            })
            .collect()
    }

    #[test]
    fn three_panel_figure() {
        let dir = temp_dir("fig7");
        let panels = (1..=3)
            .map(|k| Panel {
                title: format!("Cart {k}"),
                x_label: "time [s]".into(),
                y_label: "position error [mm]".into(),
                series: vec![
                    Series::new("measured", sine(200, k as f64), LineStyle::Solid),
                    Series::new("model", sine(200, k as f64 + 0.3), LineStyle::Dashed),
                    Series::new("samples", sine(20, k as f64 + 1.0), LineStyle::Points),
                ],
                equal_aspect: k == 2,
            })
            .collect();
        let fig = Figure::new("Fig. 7: cart trajectories", panels);
        assert_eq!((fig.width, fig.height), (900, 960));
        let paths = write_figure(&fig, &dir.join("sub/fig7")).expect("write figure");
        check_outputs(
            &paths,
            &["Cart 2", "measured", "model", "samples", "time [s]"],
        );
        cleanup(&dir);
    }

    #[test]
    fn degenerate_inputs() {
        let dir = temp_dir("degenerate");
        let cases: Vec<(&str, Vec<(f64, f64)>)> = vec![
            ("empty", vec![]),
            ("one", vec![(1.0, 2.0)]),
            ("constant", vec![(0.0, 5.0), (1.0, 5.0), (2.0, 5.0)]),
            ("vertical", vec![(3.0, 0.0), (3.0, 1.0)]),
            (
                "nan",
                vec![
                    (0.0, 1.0),
                    (1.0, f64::NAN),
                    (f64::INFINITY, 2.0),
                    (3.0, 4.0),
                    (4.0, f64::NEG_INFINITY),
                    (5.0, 3.0),
                ],
            ),
            ("allnan", vec![(f64::NAN, f64::NAN)]),
            ("huge", vec![(-f64::MAX, f64::MAX), (f64::MAX, -f64::MAX)]),
        ];
        for (name, points) in cases {
            for style in [LineStyle::Solid, LineStyle::Dashed, LineStyle::Points] {
                let fig = Figure::single(Panel {
                    title: name.into(),
                    x_label: "x".into(),
                    y_label: "y".into(),
                    series: vec![
                        Series::new(name, points.clone(), style).with_marker(Marker::Ring),
                    ],
                    equal_aspect: true,
                });
                let stem = dir.join(format!("{name}-{style:?}"));
                let paths = write_figure(&fig, &stem).expect(name);
                check_outputs(&paths, &[name]);
            }
        }
        // No series, no panels, no names.
        let empty = Figure::single(Panel::default());
        check_outputs(
            &write_figure(&empty, &dir.join("nopanel")).expect("empty"),
            &[],
        );
        let none = Figure::new("nothing", vec![]);
        check_outputs(
            &write_figure(&none, &dir.join("none")).expect("none"),
            &["nothing"],
        );
        cleanup(&dir);
    }

    #[test]
    fn bad_size_is_an_error() {
        let dir = temp_dir("badsize");
        let mut fig = Figure::single(Panel::default());
        fig.width = 0;
        assert!(matches!(
            write_figure(&fig, &dir.join("x")),
            Err(ReportError::Plot(_))
        ));
        cleanup(&dir);
    }
}
