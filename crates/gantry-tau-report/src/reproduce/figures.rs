//! The figures of the `reproduce` report, drawn from the result's values.

use std::path::Path;

use gantry_tau::ModelKind;
use gantry_tau::api::reproduce::{
    CalibrationSection, ControlSection, GeneralSection, IdentificationSection, Partial,
    Reproduction, calibration, control, general, identification,
};

use crate::{
    PlotOptions, ReportError, control_figures, mid_stroke_state, write_figure_with,
    write_robot_drawing, write_validation_plots,
};

/// Writes every figure of the report (SVG and PNG) into the report directory `out`: Fig. 5
/// with its histogram and the robot drawing (`calibration/`), Figs. 7, 8 and the TCP error of
/// the paper's run (`control/`), the general model's Fig. 5 (`general/`), Fig. 8 before and
/// after the identification (`identification/`).
///
/// # Errors
/// [`ReportError`] when a figure cannot be drawn or written.
pub fn write_figures(out: &Path, r: &Reproduction, plot: &PlotOptions) -> Result<(), ReportError> {
    calibration_figures(&out.join(calibration::DIR), &r.calibration, plot)?;
    control_run_figures(&out.join(control::DIR), &r.control, plot)?;
    general_figures(&out.join(general::DIR), &r.general_calibration, plot)?;
    identification_figures(
        &out.join(identification::DIR),
        &r.dynamic_identification,
        plot,
    )
}

/// Writes the figures of what ran when every control run stopped (see [`write_figures`]):
/// those of the calibration and, when the paper's run started, Figs. 7, 8 and the TCP error.
///
/// # Errors
/// [`ReportError`] when a figure cannot be drawn or written.
pub fn write_partial_figures(
    out: &Path,
    p: &Partial,
    plot: &PlotOptions,
) -> Result<(), ReportError> {
    calibration_figures(&out.join(calibration::DIR), &p.calibration, plot)?;
    control_run_figures(&out.join(control::DIR), &p.control, plot)
}

/// Fig. 5 of the three models, its histogram and the nominal robot at mid-stroke.
fn calibration_figures(
    dir: &Path,
    cal: &CalibrationSection,
    plot: &PlotOptions,
) -> Result<(), ReportError> {
    let r = &cal.result;
    write_validation_plots(
        dir,
        &[
            (ModelKind::Parallel, &r.parallel_validation),
            (ModelKind::Nonparallel, &r.nonparallel_validation),
            (ModelKind::General, &cal.general_validation),
        ],
        plot,
    )?;
    let state = mid_stroke_state(&cal.nominal)
        .map_err(|e| ReportError::Plot(format!("the nominal robot at mid-stroke: {e}")))?;
    write_robot_drawing(
        &cal.nominal,
        &state,
        Some(&cal.experiment.tracker),
        &dir.join(calibration::ROBOT_DRAWING),
        plot,
    )?;
    Ok(())
}

/// Figs. 7, 8 and the TCP error of the run with the paper's feedforward (none when it did not
/// start).
fn control_run_figures(
    dir: &Path,
    ctl: &ControlSection,
    plot: &PlotOptions,
) -> Result<(), ReportError> {
    if let Some(log) = &ctl.paper_log {
        for (fig, stem) in control_figures(log, "paper's feedforward") {
            write_figure_with(&fig, &dir.join(stem), plot)?;
        }
    }
    Ok(())
}

/// Fig. 5 of the non-parallel and the general model on the robot of section 3.
fn general_figures(dir: &Path, g: &GeneralSection, plot: &PlotOptions) -> Result<(), ReportError> {
    write_validation_plots(
        dir,
        &[
            (ModelKind::Nonparallel, &g.nonparallel_validation),
            (ModelKind::General, &g.general_validation),
        ],
        plot,
    )?;
    Ok(())
}

/// Fig. 8 of the helix with the nominal and with the identified feedforward.
fn identification_figures(
    dir: &Path,
    id: &IdentificationSection,
    plot: &PlotOptions,
) -> Result<(), ReportError> {
    for (log, stem, label) in [
        (&id.before_log, "fig8_nominal", "nominal"),
        (&id.after_log, "fig8_identified", "identified"),
    ] {
        let [_, (fig8, _), _] = control_figures(log, label);
        write_figure_with(&fig8, &dir.join(stem), plot)?;
    }
    Ok(())
}
