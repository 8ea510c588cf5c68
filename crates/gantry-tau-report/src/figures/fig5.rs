//! [Dressler2007, Fig. 5]: the TCP error per validation pose, one line per model, and the
//! distribution of the errors.

use std::path::{Path, PathBuf};

use gantry_tau::calibration::Validation;

use crate::{
    Figure, Histogram, LineStyle, Panel, ReportError, Series, write_figure, write_histogram,
};

/// Fig. 5: $|\mathrm{FK}(q_k) - x_k|$ in mm against the 1-based validation pose $k$, one series
/// per `(name, validation)` (dashed, solid, dashed, …); poses whose FK failed are left out.
#[must_use]
pub fn validation_errors(models: &[(String, &Validation)]) -> Figure {
    let styles = [LineStyle::Dashed, LineStyle::Solid];
    let series = models
        .iter()
        .enumerate()
        .map(|(i, (name, v))| {
            let pts = v
                .errors
                .iter()
                .enumerate()
                .filter_map(|(k, e)| e.map(|e| ((k + 1) as f64, e * 1e3)))
                .collect();
            Series::new(name.clone(), pts, styles[i % 2])
        })
        .collect();
    Figure::single(Panel {
        title: "TCP error per validation pose (Fig. 5)".into(),
        x_label: "validation pose".into(),
        y_label: "|FK(q) - x_measured| [mm]".into(),
        series,
    })
}

/// Overlaid histograms of the validation errors in mm, one group per `(name, validation)`.
#[must_use]
pub fn validation_histogram(models: &[(String, &Validation)]) -> Histogram {
    Histogram {
        title: "Validation error distribution".into(),
        x_label: "TCP error [mm]".into(),
        groups: models
            .iter()
            .map(|(name, v)| {
                (
                    name.clone(),
                    v.errors.iter().flatten().map(|e| e * 1e3).collect(),
                )
            })
            .collect(),
        bins: 0,
    }
}

/// Writes [`validation_errors`] and [`validation_histogram`] into `dir` as
/// `validation_errors.{svg,png}` and `validation_histogram.{svg,png}`; returns the four paths.
///
/// # Errors
/// [`ReportError`] when a file cannot be written or the plot fails.
pub fn write_validation_plots(
    dir: &Path,
    models: &[(String, &Validation)],
) -> Result<Vec<PathBuf>, ReportError> {
    let mut paths = Vec::new();
    paths.extend(write_figure(
        &validation_errors(models),
        &dir.join("validation_errors"),
    )?);
    paths.extend(write_histogram(
        &validation_histogram(models),
        &dir.join("validation_histogram"),
    )?);
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use gantry_tau::calibration::validation::stats;

    use super::*;

    #[test]
    fn one_series_per_model_at_one_based_poses_without_failed_ones() {
        let errors = vec![Some(1e-3), None, Some(2e-4)];
        let v = Validation {
            stats: stats(&errors),
            errors,
        };
        let models = [("a".to_owned(), &v), ("b".to_owned(), &v)];
        let fig = validation_errors(&models);
        let series = &fig.panels[0].series;
        assert_eq!(series.len(), 2);
        assert_eq!(series[0].points, vec![(1.0, 1e-3 * 1e3), (3.0, 2e-4 * 1e3)]);
        assert_eq!(
            (series[0].style, series[1].style),
            (LineStyle::Dashed, LineStyle::Solid)
        );
        let h = validation_histogram(&models);
        assert_eq!(h.groups[1], ("b".to_owned(), vec![1e-3 * 1e3, 2e-4 * 1e3]));
    }
}
