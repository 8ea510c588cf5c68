//! The JSON forms of `--json` (the schema is `docs/json.md`): the error object, and the objects
//! built from library results. Rule: every dimensional key names its unit as a suffix (`_m`,
//! `_mm`, `_deg`, `_n`, …); dimensionless keys have none.

use gantry_tau::calibration::ErrorStats;
use gantry_tau::robot::Chain;
use gantry_tau::simulation::Summary;
use serde_json::{Value, json};

use crate::common::{NoAnswer, Usage};

/// Whether the command line asks for JSON: a `--json` before any `--`. Read from the raw
/// arguments, so that a usage error (which clap reports before anything is parsed) is also
/// printed as a JSON error object.
pub fn requested() -> bool {
    std::env::args_os()
        .skip(1)
        .take_while(|a| a != "--")
        .any(|a| a == "--json")
}

/// The kind of an error, as the `error.kind` key says it: `usage` (the command line), `io`
/// (a file could not be read or written), `no_answer` (the computation ran but has no answer,
/// exit 1) or `data` (an input is invalid).
pub fn error_kind(e: &anyhow::Error, exit_code: u8) -> &'static str {
    use gantry_tau::api::failure::Failure;
    let usage = |c: &(dyn std::error::Error + 'static)| {
        c.downcast_ref::<Usage>().is_some()
            || c.downcast_ref::<Failure>()
                .is_some_and(|f| matches!(f, Failure::Usage(_)))
    };
    if e.chain().any(usage) {
        "usage"
    } else if exit_code == 1 || e.chain().any(|c| c.downcast_ref::<NoAnswer>().is_some()) {
        "no_answer"
    } else if e
        .chain()
        .any(|c| c.downcast_ref::<std::io::Error>().is_some())
    {
        "io"
    } else {
        "data"
    }
}

/// `{"error": {"kind": .., "message": .., "exit_code": ..}}`.
pub fn error_object(kind: &str, message: &str, exit_code: u8) -> Value {
    json!({"error": {"kind": kind, "message": message, "exit_code": exit_code}})
}

/// Prints `value` as one pretty-printed JSON object on standard output, the keys of every
/// object in alphabetical order (as a `serde_json::Value` orders them).
pub fn print(value: &impl serde::Serialize) -> anyhow::Result<()> {
    println!(
        "{}",
        serde_json::to_string_pretty(&serde_json::to_value(value)?)?
    );
    Ok(())
}

/// Validation statistics in mm: `mean_mm`, `median_mm`, `p95_mm`, `max_mm`, `rms_mm`, and the
/// counts `count`, `failed`.
pub fn stats_mm(s: &ErrorStats) -> Value {
    json!({
        "mean_mm": s.mean * 1e3,
        "median_mm": s.median * 1e3,
        "p95_mm": s.p95 * 1e3,
        "max_mm": s.max * 1e3,
        "rms_mm": s.rms * 1e3,
        "count": s.count,
        "failed": s.failed,
    })
}

/// One chain of a per-chain model: `length_m`, `offset_m`, `direction` (m of travel per m of
/// q: dimensionless), `stroke_m`.
pub fn chain(c: &Chain) -> Value {
    json!({
        "length_m": c.length,
        "offset_m": [c.offset.x, c.offset.y, c.offset.z],
        "direction": [c.c.x, c.c.y, c.c.z],
        "stroke_m": c.stroke,
    })
}

/// The chains of a per-chain model.
pub fn chains(chains: &[Chain]) -> Value {
    chains.iter().map(chain).collect()
}

/// A simulation summary: forces in N, errors in mm (as the text prints them), times in s.
pub fn simulation_summary(s: &Summary) -> Value {
    let mm = |a: [f64; 3]| a.map(|v| v * 1e3);
    json!({
        "settling_time_s": s.settling_time,
        "samples": s.samples,
        "pid_force_max_n": s.pid_force_max,
        "pid_force_rms_n": s.pid_force_rms,
        "pid_force_max_overall_n": s.pid_force_max_overall,
        "pid_force_rms_overall_n": s.pid_force_rms_overall,
        "ff_force_max_n": s.ff_force_max,
        "tcp_error_rms_mm": s.tcp_error_rms * 1e3,
        "tcp_error_max_mm": s.tcp_error_max * 1e3,
        "cart_error_max_mm": mm(s.cart_error_max),
        "cart_error_max_total_mm": s.cart_error_max_total * 1e3,
    })
}
