//! The `--json` summary of `reproduce`: the headline numbers of the report (keys with their
//! units, `docs/json.md`).

use serde_json::{Value, json};

use super::calibration::TableOne;
use super::control::Control;

/// The robots, the poses, each model's validation statistics (mm), the noise floor and each
/// control run's summary (or why it stopped).
pub fn summary(cal: &TableOne, ctl: &Control) -> Value {
    let [measured, calibration, validation] = cal.poses();
    let r = &cal.result;
    let runs: Vec<Value> = ctl
        .runs
        .iter()
        .map(|run| match &run.outcome {
            Ok(s) => json!({
                "description": run.description,
                "matched_start": run.matched_start,
                "summary": crate::json::simulation_summary(s),
            }),
            Err(e) => json!({
                "description": run.description,
                "matched_start": run.matched_start,
                "stopped": e,
            }),
        })
        .collect();
    json!({
        "robot": cal.nominal.params().name,
        "plant": ctl.plant.params().name,
        "calibration": {
            "poses": measured,
            "calibration_poses": calibration,
            "validation_poses": validation,
            "parallel": crate::json::stats_mm(&r.parallel_validation.stats),
            "nonparallel": crate::json::stats_mm(&r.nonparallel_validation.stats),
            "general": crate::json::stats_mm(&cal.general_validation.stats),
            "noise_floor": crate::json::stats_mm(&r.floor.stats),
            "direction_error_deg": r.direction_error_deg,
        },
        "control": {
            "control_rate_hz": ctl.control_rate,
            "max_tilt_deg": ctl.max_tilt_deg,
            "runs": runs,
        },
    })
}
