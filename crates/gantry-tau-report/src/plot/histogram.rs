//! Overlaid histograms of several groups of values.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    CAPTION_SIZE, Drawing, axis_range, count_label, draw_legend, draw_mesh, padded_range, palette,
    render, text, usable,
};
use crate::ReportError;

/// Largest number of bins used (larger requests are clamped).
pub const MAX_BINS: usize = 10_000;

/// Overlaid histograms with shared bins, e.g. parallel vs nonparallel errors.
///
/// Non-finite values (and magnitudes above `1e300`) are ignored. `bins == 0` picks a bin count with
/// Sturges' rule from the largest group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Caption above the axes.
    pub title: String,
    /// Label of the x (value) axis; the y axis is the count.
    pub x_label: String,
    /// Named groups of values, drawn semi-transparent on top of each other.
    pub groups: Vec<(String, Vec<f64>)>,
    /// Number of bins shared by all groups (`0` = automatic).
    pub bins: usize,
}

/// Writes `<stem>.svg` and `<stem>.png` (creating parent directories); returns the two paths.
pub fn write_histogram(h: &Histogram, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    render(h, stem)
}

/// Shared bin edges and per-group counts.
struct Binned {
    edges: Vec<f64>,
    counts: Vec<Vec<usize>>,
    totals: Vec<usize>,
}

impl Histogram {
    fn binned(&self) -> Binned {
        let finite = || {
            self.groups
                .iter()
                .flat_map(|(_, v)| v.iter().copied())
                .filter(|v| usable(*v))
        };
        let totals: Vec<usize> = self
            .groups
            .iter()
            .map(|(_, v)| v.iter().filter(|x| usable(**x)).count())
            .collect();
        let bins = if self.bins == 0 {
            let n = totals.iter().copied().max().unwrap_or(0).max(1);
            (n.ilog2() as usize) + 2
        } else {
            self.bins.min(MAX_BINS)
        };
        let (lo, hi) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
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
        let counts = self
            .groups
            .iter()
            .map(|(_, values)| {
                let mut c = vec![0usize; bins];
                for v in values.iter().copied().filter(|v| usable(*v)) {
                    let t = (v / 2.0 - lo / 2.0) / half;
                    let k = ((t * bins as f64).floor().max(0.0) as usize).min(bins - 1);
                    c[k] += 1;
                }
                c
            })
            .collect();
        Binned {
            edges,
            counts,
            totals,
        }
    }
}

impl Drawing for Histogram {
    fn size(&self) -> (u32, u32) {
        (900, 500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), ReportError> {
        root.fill(&WHITE).map_err(ReportError::plot)?;
        let b = self.binned();
        let (x0, x1) = axis_range(b.edges.iter().copied());
        let max_count = b.counts.iter().flatten().copied().max().unwrap_or(0).max(1);
        let y1 = max_count as f64 * 1.1;

        let mut builder = ChartBuilder::on(root);
        builder
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70);
        if !self.title.is_empty() {
            builder.caption(&self.title, text(CAPTION_SIZE + 2));
        }
        let mut chart = builder
            .build_cartesian_2d(x0..x1, 0.0..y1)
            .map_err(ReportError::plot)?;
        draw_mesh(&mut chart, &self.x_label, "count", &count_label)?;

        for (i, ((name, _), counts)) in self.groups.iter().zip(&b.counts).enumerate() {
            let color = palette(i);
            let fill = color.mix(0.35).filled();
            let edge = ShapeStyle {
                color: color.to_rgba(),
                filled: false,
                stroke_width: 1,
            };
            let bars = counts
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .map(|(k, &c)| [(b.edges[k], 0.0), (b.edges[k + 1], c as f64)]);
            chart
                .draw_series(bars.clone().map(|r| Rectangle::new(r, edge)))
                .map_err(ReportError::plot)?;
            let anno = chart
                .draw_series(bars.map(|r| Rectangle::new(r, fill)))
                .map_err(ReportError::plot)?;
            if !name.is_empty() {
                let n = b.totals.get(i).copied().unwrap_or(0);
                anno.label(format!("{name} (n = {n})"))
                    .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], fill));
            }
        }
        if self.groups.iter().any(|(n, _)| !n.is_empty()) {
            draw_legend(&mut chart)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    fn hist(groups: Vec<(String, Vec<f64>)>, bins: usize) -> Histogram {
        Histogram {
            title: "Position errors".into(),
            x_label: "error [mm]".into(),
            groups,
            bins,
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
        assert_eq!(binned.counts[0].iter().sum::<usize>(), 500);
        assert_eq!(binned.counts[1].iter().sum::<usize>(), 300);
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
            let b = h.binned();
            for (counts, total) in b.counts.iter().zip(&b.totals) {
                assert_eq!(counts.iter().sum::<usize>(), *total);
            }
        }
        cleanup(&dir);
    }
}
