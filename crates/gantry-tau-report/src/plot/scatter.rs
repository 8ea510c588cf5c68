//! Scatter plots of points coloured by a value, with a colour bar.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    AXIS_DESC_SIZE, CAPTION_SIZE, Drawing, Glyph, LABEL_SIZE, Marker, PlotOptions, Px, axis_range,
    draw_legend_row, draw_mesh, fixed_label, legend_height, padded_range, render, text,
    tick_decimals, usable,
};
use crate::ReportError;

/// Colour of points without a finite value (e.g. unreachable poses).
const MISSING: RGBColor = RGBColor(175, 175, 175);
/// Width of the colour-bar strip (including its labels) in pixels.
const BAR_AREA_WIDTH: u32 = 130;

/// Scatter of points coloured by a value (workspace slice: x,y -> condition number;
/// `None`/NaN/inf (or magnitude above `1e300`) = unreachable, drawn grey), with a colour bar spanning min..max.
///
/// The colour scale is linear (viridis); pass e.g. `log10` values and say so in
/// `value_label` for quantities spanning decades. Points with non-finite
/// coordinates are skipped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColorScatter {
    /// Caption above the axes.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Label of the colour bar.
    pub value_label: String,
    /// `(x, y, value)` triples.
    pub points: Vec<(f64, f64, Option<f64>)>,
    /// The values at the ends of the colour scale (`None`: the points' min and max); several
    /// views of one quantity share it so that a colour means one value in all of them.
    #[serde(default)]
    pub value_range: Option<(f64, f64)>,
}

/// Writes `<stem>.svg` and `<stem>.png` (creating parent directories); returns the two paths.
pub fn write_color_scatter(s: &ColorScatter, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    render(s, stem, &PlotOptions::default())
}

/// [`write_color_scatter`] with the size and resolution of `options`.
pub fn write_color_scatter_with(
    s: &ColorScatter,
    stem: &Path,
    options: &PlotOptions,
) -> Result<[PathBuf; 2], ReportError> {
    render(s, stem, options)
}

/// Viridis colour map, `t` in `[0, 1]` (clamped), piecewise linear.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 45, 123),
        (59, 82, 139),
        (44, 114, 142),
        (33, 145, 140),
        (40, 174, 128),
        (94, 201, 98),
        (173, 220, 48),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = t * (STOPS.len() - 1) as f64;
    let k = (pos.floor() as usize).min(STOPS.len() - 2);
    let f = pos - k as f64;
    let lerp = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// The finite value of a point, if any.
fn value(v: Option<f64>) -> Option<f64> {
    v.filter(|v| usable(*v))
}

impl ColorScatter {
    /// `(min, max)` of the colour scale: [`Self::value_range`] if it is a finite, increasing
    /// pair, else of the finite values (padded if equal); `None` if there are none.
    fn color_range(&self) -> Option<(f64, f64)> {
        if let Some((lo, hi)) = self.value_range
            && usable(lo)
            && usable(hi)
            && lo < hi
        {
            return Some((lo, hi));
        }
        let (lo, hi) = self
            .points
            .iter()
            .filter_map(|p| value(p.2))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if lo > hi {
            None
        } else if lo < hi {
            Some((lo, hi))
        } else {
            Some(padded_range(lo, hi, 0.0))
        }
    }
}

impl Drawing for ColorScatter {
    fn size(&self) -> (u32, u32) {
        (900, 700)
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
            root.titled(&self.title, text(px.n(CAPTION_SIZE + 2)))
                .map_err(ReportError::plot)?
        };
        let range = self.color_range();
        let finite = || {
            self.points
                .iter()
                .filter(|(x, y, _)| usable(*x) && usable(*y))
        };
        let missing: Vec<(f64, f64)> = finite()
            .filter(|p| value(p.2).is_none())
            .map(|p| (p.0, p.1))
            .collect();
        let n_valued = finite().filter(|p| value(p.2).is_some()).count();
        let mut entries = Vec::new();
        if range.is_some() {
            entries.push((
                format!("{} (n = {n_valued})", self.value_label),
                Glyph::Line {
                    color: viridis(0.5),
                    dashed: false,
                    width: 0,
                    marker: Some(Marker::Dot),
                },
            ));
        }
        if !missing.is_empty() {
            entries.push((
                format!("unreachable (n = {})", missing.len()),
                Glyph::Line {
                    color: MISSING,
                    dashed: false,
                    width: 0,
                    marker: Some(Marker::Dot),
                },
            ));
        }
        let (legend, body) = body.split_vertically(legend_height(entries.len(), px));
        draw_legend_row(&legend, &entries, px)?;
        let (w, _) = body.dim_in_pixel();
        let (main, bar) = body.split_horizontally(w.saturating_sub(px.n(BAR_AREA_WIDTH)));

        let (x0, x1) = axis_range(finite().map(|p| p.0));
        let (y0, y1) = axis_range(finite().map(|p| p.1));
        let mut chart = ChartBuilder::on(&main)
            .margin(px.n(15))
            .x_label_area_size(px.n(45))
            .y_label_area_size(px.n(80))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(ReportError::plot)?;
        draw_mesh(&mut chart, &self.x_label, &self.y_label, false, px)?;
        let r = px.i(3).max(1);
        chart
            .draw_series(
                missing
                    .into_iter()
                    .map(|p| Circle::new(p, r, MISSING.filled())),
            )
            .map_err(ReportError::plot)?;
        if let Some((lo, hi)) = range {
            let half = hi / 2.0 - lo / 2.0;
            chart
                .draw_series(finite().filter_map(|&(x, y, v)| {
                    value(v).map(|v| {
                        let t = (v / 2.0 - lo / 2.0) / half;
                        Circle::new((x, y), r, viridis(t).filled())
                    })
                }))
                .map_err(ReportError::plot)?;
            draw_color_bar(&bar, lo, hi, &self.value_label, px)?;
        }
        Ok(())
    }
}

/// Draws a vertical viridis colour bar for `lo..hi` filling `area`, its two ends labelled with
/// their values.
fn draw_color_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    px: Px,
) -> Result<(), ReportError> {
    const STEPS: usize = 128;
    let mut chart = ChartBuilder::on(area)
        .margin_top(px.n(15 + 16))
        .margin_bottom(px.n(15 + 45 + 16))
        .margin_left(px.n(5))
        .margin_right(px.n(10))
        .set_label_area_size(LabelAreaPosition::Right, px.n(95))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(ReportError::plot)?;
    let decimals = tick_decimals(lo, hi, 8);
    let format = move |v: &f64| fixed_label(*v, decimals);
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_labels(8)
        .y_label_formatter(&format)
        .label_style(text(px.n(LABEL_SIZE)))
        .axis_desc_style(text(px.n(AXIS_DESC_SIZE)))
        .draw()
        .map_err(ReportError::plot)?;
    let half = hi / 2.0 - lo / 2.0;
    chart
        .draw_series((0..STEPS).map(|i| {
            let a = i as f64 / STEPS as f64;
            let b = (i + 1) as f64 / STEPS as f64;
            let y = |t: f64| lo + 2.0 * half * t;
            Rectangle::new([(0.0, y(a)), (1.0, y(b))], viridis((a + b) / 2.0).filled())
        }))
        .map_err(ReportError::plot)?;
    // The ends: the values the darkest and the brightest colour stand for.
    let end = |v: f64| fixed_label(v, decimals.map(|d| d + 1));
    let (top, bottom) = (
        chart.backend_coord(&(0.0, hi)),
        chart.backend_coord(&(0.0, lo)),
    );
    let (ox, oy) = area.get_base_pixel();
    let style = text(px.n(LABEL_SIZE));
    area.draw(&Text::new(
        format!("max {}", end(hi)),
        (top.0 - ox, top.1 - oy - px.i(16)),
        style.clone(),
    ))
    .map_err(ReportError::plot)?;
    area.draw(&Text::new(
        format!("min {}", end(lo)),
        (bottom.0 - ox, bottom.1 - oy + px.i(4)),
        style,
    ))
    .map_err(ReportError::plot)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    fn scatter(points: Vec<(f64, f64, Option<f64>)>) -> ColorScatter {
        ColorScatter {
            title: "Workspace slice z = 0.3 m".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            value_label: "condition number".into(),
            points,
            value_range: None,
        }
    }

    #[test]
    fn workspace_slice() {
        let dir = temp_dir("scatter");
        let mut points = Vec::new();
        for i in 0..40 {
            for j in 0..30 {
                let (x, y) = (i as f64 * 0.025, j as f64 * 0.025 - 0.35);
                let r2 = (x - 0.5).powi(2) + y * y;
                let v = if r2 < 0.12 {
                    Some(1.0 + 10.0 * r2)
                } else if r2 < 0.13 {
                    Some(f64::NAN)
                } else {
                    None
                };
                points.push((x, y, v));
            }
        }
        let s = scatter(points);
        let paths = write_color_scatter(&s, &dir.join("slice")).expect("scatter");
        check_outputs(&paths, &["condition number", "unreachable", "x [m]"]);
        cleanup(&dir);
    }

    #[test]
    fn degenerate_scatters() {
        let dir = temp_dir("scatter-degenerate");
        type Points = Vec<(f64, f64, Option<f64>)>;
        let cases: Vec<(&str, Points)> = vec![
            ("empty", vec![]),
            ("one", vec![(1.0, 1.0, Some(3.0))]),
            (
                "constant",
                vec![(0.0, 0.0, Some(2.0)), (1.0, 1.0, Some(2.0))],
            ),
            (
                "allnone",
                vec![(0.0, 0.0, None), (1.0, 2.0, Some(f64::NAN))],
            ),
            (
                "nan",
                vec![
                    (f64::NAN, 0.0, Some(1.0)),
                    (0.0, f64::INFINITY, Some(1.0)),
                    (1.0, 1.0, Some(f64::INFINITY)),
                    (2.0, 2.0, Some(4.0)),
                ],
            ),
        ];
        for (name, points) in cases {
            let paths = write_color_scatter(&scatter(points), &dir.join(name)).expect(name);
            check_outputs(&paths, &[]);
        }
        cleanup(&dir);
    }

    #[test]
    fn colormap_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(viridis(7.0), RGBColor(253, 231, 37));
    }
}
