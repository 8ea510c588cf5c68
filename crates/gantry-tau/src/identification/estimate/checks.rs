//! Checks of the inputs: force-noise weights, value ranges, the sample spacing, finiteness.

use super::input::{MAX_FORCE, MAX_RATE};
use super::options::{EstimationOptions, MIN_FORCE_NOISE};
use crate::identification::error::IdentificationError;
use crate::math::Vec3;

/// `1/σ_i` per cart, or ones.
pub(super) fn weights(options: &EstimationOptions) -> Result<[f64; 3], IdentificationError> {
    match options.force_noise {
        None => Ok([1.0; 3]),
        Some(s) => {
            if let Some(i) = s
                .iter()
                .position(|v| !(v.is_finite() && (MIN_FORCE_NOISE..=MAX_FORCE).contains(v)))
            {
                return Err(IdentificationError::invalid(
                    format!("force_noise[{i}]"),
                    format!(
                        "must be in [{MIN_FORCE_NOISE:e}, {MAX_FORCE:e}] N (got {})",
                        s[i]
                    ),
                ));
            }
            Ok(s.map(|v| 1.0 / v))
        }
    }
}

/// The first entry of `values` (index, component) that is not finite or beyond `limit`.
fn out_of_range(values: &[Vec3], limit: f64) -> Option<(usize, usize)> {
    values.iter().enumerate().find_map(|(k, v)| {
        v.iter()
            .position(|x| !(x.is_finite() && x.abs() <= limit))
            .map(|i| (k, i))
    })
}

/// Checks every value of `values` (named `name`, unit `unit`): finite and within `limit`.
pub(super) fn check_values(
    name: &str,
    values: &[Vec3],
    limit: f64,
    unit: &str,
) -> Result<(), IdentificationError> {
    match out_of_range(values, limit) {
        None => Ok(()),
        Some((k, i)) => Err(IdentificationError::invalid(
            format!("{name}[{k}][{i}]"),
            format!(
                "must be finite and within ±{limit:e} {unit} (got {})",
                values[k][i]
            ),
        )),
    }
}

/// The uniform spacing of `time`, s.
pub(super) fn spacing(time: &[f64]) -> Result<f64, IdentificationError> {
    let n = time.len();
    if let Some(k) = time.iter().position(|t| !t.is_finite()) {
        return Err(IdentificationError::invalid(
            format!("t[{k}]"),
            "must be finite",
        ));
    }
    let h = (time[n - 1] - time[0]) / (n - 1) as f64;
    if !(h > 0.0) {
        return Err(IdentificationError::invalid("t", "times must increase"));
    }
    if !(h.is_finite() && h >= 1.0 / MAX_RATE) {
        return Err(IdentificationError::invalid(
            "t",
            format!(
                "the time step {h} s is below 1/{MAX_RATE:e} Hz or not finite (are the times in s?)"
            ),
        ));
    }
    for k in 1..n {
        let d = time[k] - time[k - 1];
        if (d - h).abs() > 1e-3 * h {
            return Err(IdentificationError::invalid(
                format!("t[{k}]"),
                format!(
                    "samples must be uniformly spaced (step {d} s, mean {h} s); log every control sample"
                ),
            ));
        }
    }
    Ok(h)
}

/// [`IdentificationError::NotFinite`] naming the first non-finite entry of `values`.
pub(super) fn finite(what: &str, values: &[f64]) -> Result<(), IdentificationError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(IdentificationError::NotFinite {
            what: format!("{what}[{i}]"),
        }),
    }
}
