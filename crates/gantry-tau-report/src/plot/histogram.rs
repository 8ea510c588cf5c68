//! Overlaid histograms of several groups of values.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    CAPTION_SIZE, Drawing, Glyph, PlotOptions, Px, axis_range, draw_legend_row, draw_mesh,
    legend_height, padded_range, palette, render, text, usable,
};
use crate::ReportError;

/// Largest number of bins used (larger requests are clamped).
pub const MAX_BINS: usize = 10_000;

/// Histograms of several groups of values, one panel per group (stacked, on one shared x
/// axis), each group binned over its own range with its own bin width, e.g. the parallel and
/// the non-parallel model's errors, whose spreads differ threefold.
///
/// Non-finite values (and magnitudes above `1e300`) are ignored. `bins == 0` picks each
/// group's bin count with Sturges' rule, $\lceil\log_2 n\rceil + 1$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Caption above the panels.
    pub title: String,
    /// Label of the x (value) axis; the y axis is the count.
    pub x_label: String,
    /// Named groups of values, one panel each.
    pub groups: Vec<(String, Vec<f64>)>,
    /// Number of bins of each group (`0` = automatic).
    pub bins: usize,
    /// RGB colour of each group (missing ones: the default palette).
    #[serde(default)]
    pub colors: Vec<(u8, u8, u8)>,
}

/// Writes `<stem>.svg` and `<stem>.png` (creating parent directories); returns the two paths.
pub fn write_histogram(h: &Histogram, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    render(h, stem, &PlotOptions::default())
}

/// [`write_histogram`] with the size and resolution of `options`.
pub fn write_histogram_with(
    h: &Histogram,
    stem: &Path,
    options: &PlotOptions,
) -> Result<[PathBuf; 2], ReportError> {
    render(h, stem, options)
}

/// One group's bin edges and counts.
struct Binned {
    edges: Vec<f64>,
    counts: Vec<usize>,
    total: usize,
}

/// Bins the usable `values` into `bins` bins over their own range (`0`: Sturges).
fn bin(values: &[f64], bins: usize) -> Binned {
    let usable_values = || values.iter().copied().filter(|v| usable(*v));
    let total = usable_values().count();
    let bins = if bins == 0 {
        (total.max(1).ilog2() as usize) + 2
    } else {
        bins.min(MAX_BINS)
    };
    let (lo, hi) = usable_values().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        padded_range(lo, hi, 0.0)
    };
    let half = hi / 2.0 - lo / 2.0;
    let edges = (0..=bins)
        .map(|i| lo + 2.0 * half * (i as f64 / bins as f64))
        .collect();
    let mut counts = vec![0usize; bins];
    for v in usable_values() {
        let t = (v / 2.0 - lo / 2.0) / half;
        let k = ((t * bins as f64).floor().max(0.0) as usize).min(bins - 1);
        counts[k] += 1;
    }
    Binned {
        edges,
        counts,
        total,
    }
}

impl Histogram {
    fn binned(&self) -> Vec<Binned> {
        self.groups.iter().map(|(_, v)| bin(v, self.bins)).collect()
    }
}

/// Height of one group's panel, pixels.
const PANEL_HEIGHT: u32 = 230;

impl Drawing for Histogram {
    fn size(&self) -> (u32, u32) {
        let n = u32::try_from(self.groups.len().max(1)).unwrap_or(1);
        (900, 50 + PANEL_HEIGHT * n.min(60))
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
        let binned = self.binned();
        let (x0, x1) = axis_range(binned.iter().flat_map(|b| b.edges.iter().copied()));
        let areas = body.split_evenly((self.groups.len().max(1), 1));
        for (i, (((name, _), b), area)) in self.groups.iter().zip(&binned).zip(&areas).enumerate() {
            let color = self
                .colors
                .get(i)
                .map_or_else(|| palette(i), |&(r, g, b)| RGBColor(r, g, b));
            let fill = color.mix(0.45).filled();
            let entries = if name.is_empty() {
                vec![]
            } else {
                let width = b.edges.get(1).map_or(0.0, |e1| e1 - b.edges[0]);
                vec![(
                    format!(
                        "{name} (n = {}, bin width {})",
                        b.total,
                        three_significant(width)
                    ),
                    Glyph::Swatch(color.mix(0.45)),
                )]
            };
            let (legend, plot) = area.split_vertically(legend_height(entries.len(), px));
            draw_legend_row(&legend, &entries, px)?;
            let max_count = b.counts.iter().copied().max().unwrap_or(0).max(1);
            let mut chart = ChartBuilder::on(&plot)
                .margin(px.n(10))
                .x_label_area_size(px.n(45))
                .y_label_area_size(px.n(70))
                .build_cartesian_2d(x0..x1, 0.0..max_count as f64 * 1.1)
                .map_err(ReportError::plot)?;
            draw_mesh(&mut chart, &self.x_label, "count", true, px)?;
            let edge = ShapeStyle {
                color: color.to_rgba(),
                filled: false,
                stroke_width: px.n(1),
            };
            let bars = b
                .counts
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .map(|(k, &c)| [(b.edges[k], 0.0), (b.edges[k + 1], c as f64)]);
            chart
                .draw_series(bars.clone().map(|r| Rectangle::new(r, fill)))
                .map_err(ReportError::plot)?;
            chart
                .draw_series(bars.map(|r| Rectangle::new(r, edge)))
                .map_err(ReportError::plot)?;
        }
        Ok(())
    }
}

/// `v` with three significant digits (a bin width of 0.136 is not "0.1").
fn three_significant(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return format!("{v}");
    }
    let decimals = (2 - v.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    #[test]
    fn bin_widths_keep_three_significant_digits() {
        assert_eq!(three_significant(0.136_2), "0.136");
        assert_eq!(three_significant(0.012_34), "0.0123");
        assert_eq!(three_significant(2.5), "2.50");
        assert_eq!(three_significant(125.0), "125");
    }

    fn hist(groups: Vec<(String, Vec<f64>)>, bins: usize) -> Histogram {
        Histogram {
            title: "Position errors".into(),
            x_label: "error [mm]".into(),
            groups,
            bins,
            colors: vec![],
        }
    }

    #[test]
    fn overlaid_groups() {
        let dir = temp_dir("hist");
        let a: Vec<f64> = (0..500)
            .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let b: Vec<f64> = (0..300)
            .map(|i| ((i * 13) % 97) as f64 / 30.0 - 0.5)
            .collect();
        let h = hist(vec![("parallel".into(), a), ("nonparallel".into(), b)], 30);
        let paths = write_histogram(&h, &dir.join("hist")).expect("histogram");
        check_outputs(&paths, &["parallel", "nonparallel", "error [mm]"]);
        let binned = h.binned();
        assert_eq!(binned[0].counts.iter().sum::<usize>(), 500);
        assert_eq!(binned[1].counts.iter().sum::<usize>(), 300);
        // Each group spans its own range with its own bin width.
        assert_eq!(binned[0].edges[0], -1.0);
        assert_eq!(binned[1].edges[0], -0.5);
        assert_ne!(
            binned[0].edges[1] - binned[0].edges[0],
            binned[1].edges[1] - binned[1].edges[0]
        );
        cleanup(&dir);
    }

    #[test]
    fn degenerate_histograms() {
        let dir = temp_dir("hist-degenerate");
        type Groups = Vec<(String, Vec<f64>)>;
        let cases: Vec<(&str, Groups, usize)> = vec![
            ("nogroups", vec![], 10),
            ("empty", vec![("empty".into(), vec![])], 10),
            ("one", vec![("one".into(), vec![1.5])], 10),
            ("constant", vec![("constant".into(), vec![2.0; 50])], 0),
            (
                "nan",
                vec![("nan".into(), vec![f64::NAN, 1.0, f64::INFINITY, 2.0, 3.0])],
                0,
            ),
            ("zerobins", vec![("zerobins".into(), vec![1.0, 2.0])], 0),
            ("huge", vec![("huge".into(), vec![-f64::MAX, f64::MAX])], 5),
        ];
        for (name, groups, bins) in cases {
            let h = hist(groups, bins);
            let paths = write_histogram(&h, &dir.join(name)).expect(name);
            check_outputs(&paths, &[]);
            for b in h.binned() {
                assert_eq!(b.counts.iter().sum::<usize>(), b.total);
            }
        }
        cleanup(&dir);
    }
}
