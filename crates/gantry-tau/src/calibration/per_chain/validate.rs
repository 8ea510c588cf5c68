//! Checks of the solver options and of the measurements.

use super::error::CalibrationError;
use super::options::MAX_LM_ITERATIONS;
use crate::calibration::data::Measurement;
use crate::calibration::lm::LmOptions;
use crate::calibration::robust::normalised_sqrt_weights;

/// Checks solver options: `max_iterations` in [1, [`MAX_LM_ITERATIONS`]], the tolerances in
/// [0, 1], `initial_lambda` in [1e-300, `max_lambda`], `max_lambda` at most 1e300 (`prefix`
/// names the struct in the error, e.g. `lm`).
///
/// # Errors
/// [`CalibrationError::InvalidOption`] naming the option.
pub(crate) fn validate_lm(lm: &LmOptions, prefix: &str) -> Result<(), CalibrationError> {
    if !(1..=MAX_LM_ITERATIONS).contains(&lm.max_iterations) {
        return Err(CalibrationError::InvalidOption {
            option: format!("{prefix}.max_iterations"),
            reason: format!(
                "must be in [1, {MAX_LM_ITERATIONS}] (got {})",
                lm.max_iterations
            ),
        });
    }
    let name = |field: &str| format!("{prefix}.{field}");
    CalibrationError::check_range(&name("cost_tolerance"), lm.cost_tolerance, 0.0..=1.0)?;
    CalibrationError::check_range(&name("step_tolerance"), lm.step_tolerance, 0.0..=1.0)?;
    CalibrationError::check_range(
        &name("gradient_tolerance"),
        lm.gradient_tolerance,
        0.0..=1.0,
    )?;
    CalibrationError::check_range(&name("max_lambda"), lm.max_lambda, 1e-300..=1e300)?;
    CalibrationError::check_range(
        &name("initial_lambda"),
        lm.initial_lambda,
        1e-300..=lm.max_lambda,
    )
}

/// Checks the measurements and returns the square roots of the weights normalised to mean 1.
pub(crate) fn sqrt_weights(
    data: &[Measurement],
    needed: usize,
) -> Result<Vec<f64>, CalibrationError> {
    if data.len() < needed {
        return Err(CalibrationError::TooFewMeasurements {
            needed,
            got: data.len(),
        });
    }
    for (index, m) in data.iter().enumerate() {
        let finite = m.q.iter().chain(m.tcp.iter()).all(|v| v.is_finite());
        let orientation = m.orientation.is_none_or(|r| {
            r.iter()
                .all(|v| v.is_finite() && v.abs() <= crate::calibration::data::MAX_COORDINATE)
        });
        if !(finite && orientation && m.weight.is_finite() && m.weight > 0.0) {
            return Err(CalibrationError::InvalidMeasurement { index });
        }
    }
    Ok(normalised_sqrt_weights(data))
}
