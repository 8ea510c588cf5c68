//! Point markers and the legend row drawn above a chart, outside the data.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{LABEL_SIZE, Px, text};
use crate::ReportError;

/// The shape drawn at each point of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Marker {
    /// A filled disc.
    Dot,
    /// An open circle.
    Ring,
    /// A filled square.
    Square,
    /// A diagonal cross.
    Cross,
}

impl Marker {
    /// Draws the marker of nominal radius `r` pixels at pixel `(x, y)` of `area`.
    pub(crate) fn draw_at<DB: DrawingBackend>(
        self,
        area: &DrawingArea<DB, Shift>,
        (x, y): (i32, i32),
        r: i32,
        color: RGBColor,
        px: Px,
    ) -> Result<(), ReportError> {
        let r = px.i(r).max(1);
        let thin = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: px.n(1),
        };
        match self {
            Self::Dot => area.draw(&Circle::new((x, y), r, color.filled())),
            Self::Ring => area.draw(&Circle::new((x, y), r, thin)),
            Self::Square => area.draw(&Rectangle::new(
                [(x - r, y - r), (x + r, y + r)],
                color.filled(),
            )),
            Self::Cross => area
                .draw(&PathElement::new(
                    vec![(x - r, y - r), (x + r, y + r)],
                    thin,
                ))
                .and_then(|()| {
                    area.draw(&PathElement::new(
                        vec![(x - r, y + r), (x + r, y - r)],
                        thin,
                    ))
                }),
        }
        .map_err(ReportError::plot)
    }
}

/// What a legend entry shows before its text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Glyph {
    /// A line sample (dashed or not, nominal width in pixels), with an optional marker.
    Line {
        /// Colour.
        color: RGBColor,
        /// Dashed line.
        dashed: bool,
        /// Nominal line width, pixels (0: no line).
        width: u32,
        /// Marker drawn at the middle of the sample.
        marker: Option<Marker>,
    },
    /// A filled swatch (histogram bars).
    Swatch(RGBAColor),
}

/// Height of the legend row, nominal pixels.
const ROW: u32 = 22;

/// Height of the legend row for `entries` entries at `px` (0 without entries).
pub(crate) fn legend_height(entries: usize, px: Px) -> u32 {
    if entries == 0 { 0 } else { px.n(ROW) }
}

/// Draws `entries` in one row, right-aligned in `area` (a strip above the chart), so that no
/// legend covers data.
pub(crate) fn draw_legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Glyph)],
    px: Px,
) -> Result<(), ReportError> {
    let style = text(px.n(LABEL_SIZE));
    let sample = px.i(26);
    let gap = px.i(6);
    let spacing = px.i(18);
    let widths: Vec<i32> = entries
        .iter()
        .map(|(name, _)| {
            let (w, _) = area.estimate_text_size(name, &style).unwrap_or((0, 0));
            i32::try_from(w).unwrap_or(0)
        })
        .collect();
    let total: i32 =
        widths.iter().map(|w| sample + gap + w).sum::<i32>() + spacing * (widths.len() as i32 - 1);
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (i32::try_from(w).unwrap_or(0), i32::try_from(h).unwrap_or(0));
    let mut x = (w - total - px.i(12)).max(px.i(4));
    let y = h / 2;
    for ((name, glyph), tw) in entries.iter().zip(&widths) {
        match *glyph {
            Glyph::Line {
                color,
                dashed,
                width,
                marker,
            } => {
                if width > 0 {
                    let line = ShapeStyle {
                        color: color.to_rgba(),
                        filled: false,
                        stroke_width: px.n(width),
                    };
                    let pts = vec![(x, y), (x + sample, y)];
                    if dashed {
                        area.draw(&DashedPathElement::new(pts, px.n(6), px.n(4), line))
                    } else {
                        area.draw(&PathElement::new(pts, line))
                    }
                    .map_err(ReportError::plot)?;
                }
                if let Some(m) = marker {
                    m.draw_at(area, (x + sample / 2, y), 3, color, px)?;
                }
            }
            Glyph::Swatch(color) => {
                area.draw(&Rectangle::new(
                    [(x, y - px.i(6)), (x + sample, y + px.i(6))],
                    color.filled(),
                ))
                .map_err(ReportError::plot)?;
            }
        }
        area.draw(&Text::new(
            name.clone(),
            (x + sample + gap, y),
            style.pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            )),
        ))
        .map_err(ReportError::plot)?;
        x += sample + gap + tw + spacing;
    }
    Ok(())
}
