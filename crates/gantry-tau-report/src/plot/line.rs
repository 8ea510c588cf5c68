//! Line/point figures with one or more vertically stacked panels.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    CAPTION_SIZE, Drawing, TITLE_SIZE, axis_range, draw_legend, draw_mesh, finite_segments,
    palette, render, text, tick_label, usable,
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
}

impl Series {
    /// A series with the default colour.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: LineStyle) -> Self {
        Self {
            name: name.into(),
            points,
            style,
            color: None,
        }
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
    /// The data series.
    pub series: Vec<Series>,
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

/// Writes `<stem>.svg` and `<stem>.png` (creating parent directories); returns the two paths.
pub fn write_figure(fig: &Figure, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    render(fig, stem)
}

impl Drawing for Figure {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ReportError> {
        root.fill(&WHITE).map_err(ReportError::plot)?;
        let body = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, text(TITLE_SIZE))
                .map_err(ReportError::plot)?
        };
        if self.panels.is_empty() {
            return Ok(());
        }
        let areas = body.split_evenly((self.panels.len(), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            draw_panel(area, panel)?;
        }
        Ok(())
    }
}

/// Draws one panel (axes, series, legend) filling `area`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), ReportError> {
    let finite = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| usable(*x) && usable(*y))
    };
    let (x0, x1) = axis_range(finite().map(|p| p.0));
    let (y0, y1) = axis_range(finite().map(|p| p.1));

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(80);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, text(CAPTION_SIZE));
    }
    let mut chart = builder
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(ReportError::plot)?;
    draw_mesh(&mut chart, &panel.x_label, &panel.y_label, &tick_label)?;

    for (i, s) in panel.series.iter().enumerate() {
        let color = s
            .color
            .map_or_else(|| palette(i), |(r, g, b)| RGBColor(r, g, b));
        let line = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let segments = finite_segments(&s.points);
        let anno = match s.style {
            LineStyle::Solid => chart
                .draw_series(
                    segments
                        .iter()
                        .filter(|seg| seg.len() > 1)
                        .map(|seg| PathElement::new(seg.clone(), line)),
                )
                .map_err(ReportError::plot)?,
            LineStyle::Dashed => chart
                .draw_series(
                    segments
                        .iter()
                        .filter(|seg| seg.len() > 1)
                        .map(|seg| DashedPathElement::new(seg.clone(), 9, 6, line)),
                )
                .map_err(ReportError::plot)?,
            LineStyle::Points => chart
                .draw_series(
                    segments
                        .iter()
                        .flatten()
                        .map(|&p| Circle::new(p, 3, line.filled())),
                )
                .map_err(ReportError::plot)?,
        };
        if !s.name.is_empty() {
            anno.label(s.name.as_str());
            match s.style {
                LineStyle::Solid => {
                    anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], line));
                }
                LineStyle::Dashed => {
                    anno.legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, line)
                    });
                }
                LineStyle::Points => {
                    anno.legend(move |(x, y)| Circle::new((x + 12, y), 3, line.filled()));
                }
            }
        }
        // Isolated points of a line would be invisible: mark them.
        if s.style != LineStyle::Points {
            chart
                .draw_series(
                    segments
                        .iter()
                        .filter(|seg| seg.len() == 1)
                        .map(|seg| Circle::new(seg[0], 3, line.filled())),
                )
                .map_err(ReportError::plot)?;
        }
    }

    if panel.series.iter().any(|s| !s.name.is_empty()) {
        draw_legend(&mut chart)?;
    }
    Ok(())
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
                    series: vec![Series::new(name, points.clone(), style)],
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
