//! [Dressler2007, Fig. 5]: the TCP error per validation pose, one series per model, and the
//! distribution of each model's errors.
//!
//! Each model has one look wherever it is drawn (`calibrate --plots`, `reproduce`): the
//! non-parallel model blue dots, the parallel model orange rings, the general model green
//! squares, each joined by a thin line in pose order. The paper draws the parallel model dashed
//! and the non-parallel solid; over ~400 jagged points a dashed line is a blur, so markers
//! carry the distinction here and the legend names the paper's line.

use std::path::{Path, PathBuf};

use gantry_tau::ModelKind;
use gantry_tau::calibration::Validation;

use crate::{
    Figure, Histogram, LineStyle, Marker, Panel, PlotOptions, ReportError, Series,
    write_figure_with, write_histogram_with,
};

/// The name of `kind` in figures: "parallel model", "non-parallel model", "general model".
#[must_use]
pub fn model_label(kind: ModelKind) -> &'static str {
    match kind {
        ModelKind::Parallel => "parallel model",
        ModelKind::Nonparallel => "non-parallel model",
        ModelKind::General => "general model",
    }
}

/// The colour (RGB) and marker of `kind` in every figure.
#[must_use]
pub fn model_style(kind: ModelKind) -> ((u8, u8, u8), Marker) {
    match kind {
        ModelKind::Parallel => ((230, 120, 20), Marker::Ring),
        ModelKind::Nonparallel => ((31, 100, 180), Marker::Dot),
        ModelKind::General => ((44, 150, 44), Marker::Square),
    }
}

/// The legend text of `kind` in Fig. 5: its label and the paper's line style.
fn legend(kind: ModelKind) -> String {
    match kind {
        ModelKind::Parallel => format!("{} (paper: dashed)", model_label(kind)),
        ModelKind::Nonparallel => format!("{} (paper: solid)", model_label(kind)),
        ModelKind::General => model_label(kind).to_owned(),
    }
}

/// `models` in the drawing order parallel, general, non-parallel (the smallest errors on top).
fn ordered<'a>(models: &[(ModelKind, &'a Validation)]) -> Vec<(ModelKind, &'a Validation)> {
    let rank = |k: ModelKind| match k {
        ModelKind::Parallel => 0,
        ModelKind::General => 1,
        ModelKind::Nonparallel => 2,
    };
    let mut v = models.to_vec();
    v.sort_by_key(|(k, _)| rank(*k));
    v
}

/// Fig. 5: $|\mathrm{FK}(q_k) - x_k|$ in mm against the 1-based validation pose $k$, one
/// series per `(model, validation)` in the model's style ([`model_style`]); poses whose FK
/// failed are left out.
#[must_use]
pub fn validation_errors(models: &[(ModelKind, &Validation)]) -> Figure {
    let series = ordered(models)
        .into_iter()
        .map(|(kind, v)| {
            let pts = v
                .errors
                .iter()
                .enumerate()
                .filter_map(|(k, e)| e.map(|e| ((k + 1) as f64, e * 1e3)))
                .collect();
            let (color, marker) = model_style(kind);
            Series::new(legend(kind), pts, LineStyle::Solid)
                .with_color(color)
                .with_marker(marker)
                .with_width(1)
        })
        .collect();
    let mut fig = Figure::single(Panel {
        title: "Fig. 5: TCP error per validation pose".into(),
        x_label: "validation pose".into(),
        y_label: "|FK(q) - x_measured| [mm]".into(),
        series,
        equal_aspect: false,
    });
    fig.height = 420;
    fig
}

/// The validation errors in mm as one histogram per `(model, validation)`, each binned over
/// its own range (own bin width), on a shared x axis, in the model's colour.
#[must_use]
pub fn validation_histogram(models: &[(ModelKind, &Validation)]) -> Histogram {
    let models = ordered(models);
    Histogram {
        title: "Validation error distribution per model".into(),
        x_label: "TCP error [mm]".into(),
        groups: models
            .iter()
            .map(|(kind, v)| {
                (
                    model_label(*kind).to_owned(),
                    v.errors.iter().flatten().map(|e| e * 1e3).collect(),
                )
            })
            .collect(),
        bins: 0,
        colors: models.iter().map(|(k, _)| model_style(*k).0).collect(),
    }
}

/// Writes [`validation_errors`] and [`validation_histogram`] into `dir` as
/// `validation_errors.{svg,png}` and `validation_histogram.{svg,png}` with `options`; returns
/// the four paths.
///
/// # Errors
/// [`ReportError`] when a file cannot be written or the plot fails.
pub fn write_validation_plots(
    dir: &Path,
    models: &[(ModelKind, &Validation)],
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut paths = Vec::new();
    paths.extend(write_figure_with(
        &validation_errors(models),
        &dir.join("validation_errors"),
        options,
    )?);
    paths.extend(write_histogram_with(
        &validation_histogram(models),
        &dir.join("validation_histogram"),
        options,
    )?);
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use gantry_tau::calibration::validation::stats;

    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    fn validation(errors: Vec<Option<f64>>) -> Validation {
        Validation {
            stats: stats(&errors),
            errors,
        }
    }

    #[test]
    fn one_series_per_model_at_one_based_poses_in_the_models_style() {
        let v = validation(vec![Some(1e-3), None, Some(2e-4)]);
        // Either order of the input gives the same figure.
        for models in [
            [(ModelKind::Nonparallel, &v), (ModelKind::Parallel, &v)],
            [(ModelKind::Parallel, &v), (ModelKind::Nonparallel, &v)],
        ] {
            let fig = validation_errors(&models);
            let series = &fig.panels[0].series;
            assert_eq!(series.len(), 2);
            assert_eq!(series[0].points, vec![(1.0, 1e-3 * 1e3), (3.0, 2e-4 * 1e3)]);
            assert!(series[0].name.starts_with("parallel model"));
            assert!(series[1].name.starts_with("non-parallel model"));
            assert_eq!(series[0].marker, Some(Marker::Ring));
            assert_eq!(series[1].color, Some(model_style(ModelKind::Nonparallel).0));
            let h = validation_histogram(&models);
            assert_eq!(
                h.groups[1],
                (
                    "non-parallel model".to_owned(),
                    vec![1e-3 * 1e3, 2e-4 * 1e3]
                )
            );
        }
    }

    #[test]
    fn writes_both_figures() {
        let dir = temp_dir("fig5");
        let a = validation(
            (0..389)
                .map(|k| Some(1e-3 * (1.0 + (k as f64).sin())))
                .collect(),
        );
        let b = validation(
            (0..389)
                .map(|k| Some(2e-4 * (1.2 + (k as f64).cos())))
                .collect(),
        );
        let models = [(ModelKind::Parallel, &a), (ModelKind::Nonparallel, &b)];
        let paths = write_validation_plots(&dir, &models, &PlotOptions::default()).expect("fig. 5");
        check_outputs(
            &[paths[0].clone(), paths[1].clone()],
            &["non-parallel model", "validation pose"],
        );
        check_outputs(
            &[paths[2].clone(), paths[3].clone()],
            &["bin width", "parallel model"],
        );
        cleanup(&dir);
    }
}
