//! The serialised forms of library values in `reproduce`'s JSON (`docs/json.md`): validation
//! statistics in mm, simulation summaries with unit suffixes.
//!
//! The same forms as the CLI's `calibrate`, `validate` and `simulate` JSON; when `api::calibrate`
//! and `api::simulate` have theirs, these become those.

use serde::Serialize;
use serde::ser::Serializer;

use crate::calibration::ErrorStats;
use crate::simulation::Summary;

/// Validation statistics in mm: `mean_mm`, `median_mm`, `p95_mm`, `max_mm`, `rms_mm`, and the
/// counts `count`, `failed`.
#[derive(Serialize)]
struct StatsMm {
    mean_mm: f64,
    median_mm: f64,
    p95_mm: f64,
    max_mm: f64,
    rms_mm: f64,
    count: usize,
    failed: usize,
}

/// `#[serde(serialize_with)]` of [`ErrorStats`] (m) as its mm form.
///
/// # Errors
/// The serializer's.
pub fn stats_mm<S: Serializer>(st: &ErrorStats, s: S) -> Result<S::Ok, S::Error> {
    StatsMm {
        mean_mm: st.mean * 1e3,
        median_mm: st.median * 1e3,
        p95_mm: st.p95 * 1e3,
        max_mm: st.max * 1e3,
        rms_mm: st.rms * 1e3,
        count: st.count,
        failed: st.failed,
    }
    .serialize(s)
}

/// A simulation summary: forces in N, errors in mm, times in s.
#[derive(Serialize)]
struct SummaryForm {
    settling_time_s: f64,
    samples: usize,
    pid_force_max_n: [f64; 3],
    pid_force_rms_n: [f64; 3],
    pid_force_max_overall_n: f64,
    pid_force_rms_overall_n: f64,
    ff_force_max_n: [f64; 3],
    tcp_error_rms_mm: f64,
    tcp_error_max_mm: f64,
    cart_error_max_mm: [f64; 3],
    cart_error_max_total_mm: f64,
}

/// `#[serde(serialize_with)]` of a [`Summary`] (SI) as its JSON form (errors in mm).
///
/// # Errors
/// The serializer's.
pub fn summary<S: Serializer>(m: &Summary, s: S) -> Result<S::Ok, S::Error> {
    SummaryForm {
        settling_time_s: m.settling_time,
        samples: m.samples,
        pid_force_max_n: m.pid_force_max,
        pid_force_rms_n: m.pid_force_rms,
        pid_force_max_overall_n: m.pid_force_max_overall,
        pid_force_rms_overall_n: m.pid_force_rms_overall,
        ff_force_max_n: m.ff_force_max,
        tcp_error_rms_mm: m.tcp_error_rms * 1e3,
        tcp_error_max_mm: m.tcp_error_max * 1e3,
        cart_error_max_mm: m.cart_error_max.map(|v| v * 1e3),
        cart_error_max_total_mm: m.cart_error_max_total * 1e3,
    }
    .serialize(s)
}

/// The time series of a simulation log as CSV text (columns
/// [`crate::simulation::log::COLUMNS`], SI units, Rust's shortest round-trip numbers): the
/// samples `0, every, 2·every, …`.
#[must_use]
pub fn log_csv(log: &crate::simulation::SimulationLog, every: std::num::NonZeroUsize) -> String {
    use std::fmt::Write as _;
    let mut out = crate::simulation::log::COLUMNS.join(",");
    out.push('\n');
    for s in log.samples.iter().step_by(every.get()) {
        for (i, v) in s.values().iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            let _ = write!(out, "{v}");
        }
        out.push('\n');
    }
    out
}
