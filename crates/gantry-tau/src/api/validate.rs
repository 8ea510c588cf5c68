//! `gantry-tau validate`: a robot model against measurements — the TCP error of each
//! validation pose (m; NaN where the forward kinematics failed) and their statistics.
//!
//! The measurements are streamed: the front-end opens the file and hands the library its rows
//! ([`crate::calibration::data::MeasurementReader`]); one number per validation pose is kept.

use serde::{Deserialize, Serialize};

use super::failure::{Failure, OrFail};
use super::kinematics::model_kind;
use crate::calibration::validation::quantile;
use crate::calibration::{DataError, ErrorStats, Measurement, Split};
use crate::kinematics::{Workspace, chain, general};
use crate::robot::Robot;
use crate::{Model, ModelKind};

/// Parses a split rule: `all` (→ `None`), `alternate`, `first:F` (0 < F < 1), `every:N`
/// (N ≥ 2).
///
/// # Errors
/// An unknown rule or a value out of range ([`Failure::Invalid`]).
pub fn parse_split(s: &str) -> Result<Option<Split>, Failure> {
    let invalid = |m: &str| Err(Failure::Invalid(m.to_owned()));
    Ok(match s {
        "all" => None,
        "alternate" => Some(Split::Alternate),
        _ => {
            if let Some(f) = s.strip_prefix("first:") {
                let f: f64 = f.parse().or_fail_with(|| "first:F needs a number")?;
                if !(f > 0.0 && f < 1.0) {
                    return invalid("first:F needs 0 < F < 1");
                }
                Some(Split::FirstFraction(f))
            } else if let Some(n) = s.strip_prefix("every:") {
                let n: usize = n.parse().or_fail_with(|| "every:N needs an integer")?;
                if n < 2 {
                    return invalid("every:N needs N >= 2");
                }
                Some(Split::EveryNth(n))
            } else {
                return invalid(&format!(
                    "unknown split `{s}` (all, alternate, first:F, every:N)"
                ));
            }
        }
    })
}

/// Whether row `k` (0-based) of `n` rows is a validation pose under `rule` (`None`: every
/// row): the rule of [`crate::calibration::split`], one row at a time, for streaming. Only
/// [`Split::FirstFraction`] depends on `n`.
#[must_use]
pub fn is_validation(rule: Option<Split>, k: usize, n: usize) -> bool {
    match rule {
        None => true,
        Some(Split::Alternate) => k % 2 == 1,
        Some(Split::FirstFraction(f)) => {
            let f = if f.is_finite() {
                f.clamp(0.0, 1.0)
            } else {
                0.5
            };
            k >= (f * n as f64).round() as usize
        }
        Some(Split::EveryNth(m)) => m >= 2 && k % m == m - 1,
    }
}

/// Options of `validate`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidateOptions {
    /// Which model of the robot to evaluate (default `general`).
    #[serde(deserialize_with = "model_kind")]
    pub model: ModelKind,
    /// Which poses: `all`, `alternate` (the odd rows), `first:F` (the rows after the first
    /// fraction F), `every:N`.
    pub split: String,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        Self {
            model: ModelKind::General,
            split: "all".into(),
        }
    }
}

/// `validate`: the robot, the measurement file's name (for messages) and the options.
#[derive(Debug, Clone)]
pub struct ValidateRequest {
    /// The robot (measurement frame).
    pub robot: Robot,
    /// The measurement file, as the user gave it.
    pub data: String,
    /// Options.
    pub options: ValidateOptions,
}

/// The result of `validate`.
#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    /// The TCP error of each validation pose, m (NaN: the FK failed), serialised in mm (`null`).
    #[serde(rename = "errors_mm", serialize_with = "nan_mm_seq")]
    pub errors: Vec<f64>,
    /// The model.
    pub model: ModelKind,
    /// The robot's name.
    pub robot: String,
    /// Their statistics (m; serialised in mm).
    #[serde(serialize_with = "stats_mm")]
    pub stats: ErrorStats,
}

/// The rows of `first:F` are counted first (the split depends on the count): whether the
/// options need the row count.
///
/// # Errors
/// An invalid split rule.
pub fn needs_row_count(options: &ValidateOptions) -> Result<bool, Failure> {
    Ok(matches!(
        parse_split(&options.split)?,
        Some(Split::FirstFraction(_))
    ))
}

/// Measurements parsed before they are evaluated (about 90 kB).
const BATCH: usize = 1024;

/// `validate` over `rows` (the data rows of the file, as
/// [`crate::calibration::data::MeasurementReader`] yields them); `total` is their count when [`needs_row_count`] says so
/// (else ignored). Chain models use [`chain::forward`], the general model
/// [`general::forward`] warm-started from the previous validation pose.
///
/// # Errors
/// A malformed row (`<data>: …`), an empty file, a split that leaves no pose, non-finite
/// errors (invalid); no pose validated ([`Failure::NoAnswer`]).
pub fn validate(
    request: &ValidateRequest,
    rows: impl Iterator<Item = Result<Measurement, DataError>>,
    total: usize,
) -> Result<Validation, Failure> {
    let o = &request.options;
    let rule = parse_split(&o.split)?;
    let model = Model::new(&request.robot, o.model).or_fail()?;
    let mut workspace = Workspace::default();
    let mut errors: Vec<f64> = Vec::new();
    let mut count = 0;
    // Rows are parsed a batch at a time and then evaluated, which keeps the parser's and the
    // solver's code hot (row by row interleaved was 15 % slower with the general model).
    let mut batch = Vec::with_capacity(BATCH);
    let mut reader = rows.enumerate().peekable();
    while reader.peek().is_some() {
        batch.clear();
        for (k, m) in reader.by_ref().take(BATCH) {
            let m = m.or_fail_with(|| request.data.clone())?;
            count += 1;
            if is_validation(rule, k, total) {
                batch.push(m);
            }
        }
        for m in &batch {
            let error = match &model {
                Model::Chain(c) => chain::forward(c, &m.q).ok().map(|x| (x - m.tcp).norm()),
                Model::General(r) => general::forward(r, &m.q, &mut workspace)
                    .ok()
                    .map(|s| (s.tcp(r) - m.tcp).norm()),
            };
            if error.is_some_and(|e| !e.is_finite()) {
                return Err(Failure::Invalid(
                    "the validation errors are not finite (measurements far from the robot?)"
                        .into(),
                ));
            }
            errors.push(error.unwrap_or(f64::NAN));
        }
    }
    if count == 0 {
        return Err(DataError::Empty).or_fail_with(|| request.data.clone());
    }
    if errors.is_empty() {
        return Err(Failure::Invalid(format!(
            "--split {} leaves no poses to validate",
            o.split
        )));
    }
    let mut sorted: Vec<f64> = errors.iter().copied().filter(|e| !e.is_nan()).collect();
    let stats = error_stats(&mut sorted, errors.len());
    if stats.count == 0 {
        return Err(Failure::NoAnswer(format!(
            "no pose validated: the forward kinematics failed on all {} poses of {}",
            stats.failed, request.data
        )));
    }
    Ok(Validation {
        errors,
        model: o.model,
        robot: request.robot.params().name.clone(),
        stats,
    })
}

/// [`crate::calibration::validation::stats`] of the `successes` (sorted here, in place)
/// among `total` poses: the same sums in the same (sorted) order, without a copy.
fn error_stats(successes: &mut [f64], total: usize) -> ErrorStats {
    successes.sort_unstable_by(f64::total_cmp);
    let v = &*successes;
    let n = v.len();
    let nf = n.max(1) as f64;
    ErrorStats {
        count: n,
        failed: total - n,
        mean: v.iter().sum::<f64>() / nf,
        median: quantile(v, 0.5),
        p95: quantile(v, 0.95),
        max: v.last().copied().unwrap_or(0.0),
        rms: (v.iter().map(|e| e * e).sum::<f64>() / nf).sqrt(),
    }
}

/// Errors in m (NaN: failed) serialised in mm (`null`: failed), without a copy.
fn nan_mm_seq<S: serde::Serializer>(errors: &[f64], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(errors.iter().map(|e| (!e.is_nan()).then(|| e * 1e3)))
}

/// Validation statistics in mm: `count`, `failed`, `max_mm`, `mean_mm`, `median_mm`, `p95_mm`,
/// `rms_mm` (in this order).
///
/// # Errors
/// The serializer's.
pub fn stats_mm<S: serde::Serializer>(st: &ErrorStats, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(7))?;
    m.serialize_entry("count", &st.count)?;
    m.serialize_entry("failed", &st.failed)?;
    m.serialize_entry("max_mm", &(st.max * 1e3))?;
    m.serialize_entry("mean_mm", &(st.mean * 1e3))?;
    m.serialize_entry("median_mm", &(st.median * 1e3))?;
    m.serialize_entry("p95_mm", &(st.p95 * 1e3))?;
    m.serialize_entry("rms_mm", &(st.rms * 1e3))?;
    m.end()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::split;
    use crate::math::Vec3;

    #[test]
    fn the_statistics_are_the_library_statistics_bit_for_bit() {
        let errors: Vec<Option<f64>> = (0..997)
            .map(|k| (k % 13 != 0).then(|| ((k * 7919) % 1009) as f64 * 1.3e-5 + 1e-7))
            .collect();
        let mut successes: Vec<f64> = errors.iter().flatten().copied().collect();
        let ours = error_stats(&mut successes, errors.len());
        assert_eq!(ours, crate::calibration::validation::stats(&errors));
    }

    #[test]
    fn the_streamed_split_is_the_library_split() {
        let rules = [
            Split::Alternate,
            Split::FirstFraction(0.3),
            Split::FirstFraction(0.5),
            Split::FirstFraction(0.77),
            Split::EveryNth(2),
            Split::EveryNth(3),
            Split::EveryNth(7),
        ];
        for n in 0..40 {
            let data: Vec<Measurement> = (0..n)
                .map(|k| Measurement::new(Vec3::repeat(k as f64), Vec3::zeros()))
                .collect();
            for rule in rules {
                let expected: Vec<usize> = split(&data, rule)
                    .1
                    .iter()
                    .map(|m| m.q.x as usize)
                    .collect();
                let streamed: Vec<usize> = (0..n)
                    .filter(|&k| is_validation(Some(rule), k, n))
                    .collect();
                assert_eq!(streamed, expected, "{rule:?}, n = {n}");
            }
        }
    }
}
