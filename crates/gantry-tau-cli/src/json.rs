//! The JSON forms of `--json` (the schema is `docs/json.md`): the error object, and the objects
//! built from library results. Rule: every dimensional key names its unit as a suffix (`_m`,
//! `_mm`, `_deg`, `_n`, …); dimensionless keys have none.

use gantry_tau::calibration::general_identify::Combination;
use gantry_tau::calibration::identify::Identifiability;
use gantry_tau::calibration::{CalibrationReport, ErrorStats, GeneralCalibration, GeneralFitMode};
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

/// Errors in m (`None`: failed) as mm (`null`: failed).
pub fn errors_mm(errors: &[Option<f64>]) -> Value {
    errors.iter().map(|e| e.map(|e| e * 1e3)).collect()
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

/// An identifiability analysis whose residuals are in `residual_unit` (`m2` for the closure
/// residuals, `m` for TCP residuals): `residual_sigma` becomes `residual_sigma_<unit>`.
pub fn identifiability(id: &Identifiability, residual_unit: &str) -> anyhow::Result<Value> {
    let mut v = serde_json::to_value(id)?;
    rename(
        &mut v,
        "residual_sigma",
        &format!("residual_sigma_{residual_unit}"),
    );
    Ok(v)
}

/// A calibration report (the library's serde form, whose keys carry their units), with each
/// identifiability's `residual_sigma` in m² (closure residuals).
pub fn calibration_report(report: &CalibrationReport) -> anyhow::Result<Value> {
    let mut v = serde_json::to_value(report)?;
    if let Some(chains) = v.get_mut("chains").and_then(Value::as_array_mut) {
        for c in chains {
            if let Some(id) = c.get_mut("identifiability") {
                rename(id, "residual_sigma", "residual_sigma_m2");
            }
        }
    }
    if let Some(joint) = v.get_mut("joint") {
        rename(joint, "residual_sigma", "residual_sigma_m2");
    }
    Ok(v)
}

/// A general-model calibration: the fit, the identifiable combinations (`sigma` in the
/// combination's `unit`), θ with its σ's (`null` for a parameter not identifiable by itself),
/// the guard's failures.
pub fn general_calibration(g: &GeneralCalibration) -> anyhow::Result<Value> {
    let r = &g.report;
    let id = &r.identifiability;
    let finite = |v: f64| v.is_finite().then_some(v);
    let (fit, factor) = match r.mode {
        GeneralFitMode::Prior { factor } => ("prior", Some(factor)),
        GeneralFitMode::Subspace => ("subspace", None),
    };
    let combination = |c: &Combination| {
        json!({
            "group": c.group,
            "status": c.status,
            "words": c.words,
            "params": c.params,
            "coefficients": c.coefficients,
            "sigma": c.sigma,
            "sigma_prior": c.sigma_prior,
            "unit": c.unit,
        })
    };
    Ok(json!({
        "model": "general",
        "fit": fit,
        "prior_factor": factor,
        "measurements": r.measurements,
        "orientation_measurements": r.orientation_measurements,
        "initial_rms_tcp_mm": (r.initial_cost / r.measurements.max(1) as f64).sqrt() * 1e3,
        "rms_tcp_mm": r.rms_tcp * 1e3,
        "iterations": r.iterations,
        "termination": r.termination,
        "max_tcp_sigma_mm": r.max_tcp_sigma_m * 1e3,
        "rank": id.rank,
        "parameter_count": id.num_params,
        "condition_number": finite(id.condition_number),
        "singular_values": id.singular_values,
        "residual_sigma_m": id.residual_sigma_m,
        "combinations": id.combinations.iter().map(combination).collect::<Vec<_>>(),
        "position_only_rank": r.position_only.as_ref().map(|p| p.rank),
        "gained_with_orientation":
            r.gained_with_orientation.iter().map(combination).collect::<Vec<_>>(),
        "names": gantry_tau::calibration::general_params::names(),
        "values": g.params.values(),
        "start_values": g.start_params.values(),
        "std_dev": r.std_dev.iter().map(|v| finite(*v)).collect::<Vec<_>>(),
        "guard": serde_json::to_value(&r.guard)?,
        "outliers": serde_json::to_value(&r.outliers)?,
    }))
}

/// Renames key `from` of the object `v` to `to` (nothing when `v` has no such key).
fn rename(v: &mut Value, from: &str, to: &str) {
    if let Some(map) = v.as_object_mut()
        && let Some(x) = map.remove(from)
    {
        map.insert(to.to_owned(), x);
    }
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
