//! The serialisations of the calibration study's values whose keys differ from their library
//! types' (`docs/json.md`): validation statistics in mm, the closure identifiabilities'
//! `residual_sigma_m2`, the explicit refit's `residual_sigma_m`, chains and the general fit.

use serde::ser::Error as _;
use serde::{Serialize, Serializer};

use crate::calibration::general_identify::Combination;
use crate::calibration::identify::Identifiability;
use crate::calibration::lm::Termination;
use crate::calibration::{
    CalibrationReport, ErrorStats, GeneralCalibration, GeneralFitMode, ModelCalibration,
    OutlierReport, Validation,
};
use crate::robot::ChainModel;

/// Validation statistics in mm: `mean_mm`, `median_mm`, `p95_mm`, `max_mm`, `rms_mm`, `count`,
/// `failed`.
pub(super) fn stats_of<S: Serializer>(v: &Validation, s: S) -> Result<S::Ok, S::Error> {
    stats_mm(&v.stats, s)
}

/// `#[serde(serialize_with)]` of [`ErrorStats`] (m) in mm: `mean_mm`, `median_mm`, `p95_mm`,
/// `max_mm`, `rms_mm`, `count`, `failed`.
pub(crate) fn stats_mm<S: Serializer>(st: &ErrorStats, s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Mm {
        mean_mm: f64,
        median_mm: f64,
        p95_mm: f64,
        max_mm: f64,
        rms_mm: f64,
        count: usize,
        failed: usize,
    }
    Mm {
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

/// Renames key `from` of the object `v` to `to` (nothing when `v` has no such key).
fn rename(v: &mut serde_json::Value, from: &str, to: &str) {
    if let Some(map) = v.as_object_mut()
        && let Some(x) = map.remove(from)
    {
        map.insert(to.to_owned(), x);
    }
}

/// A per-chain calibration's report, each identifiability's `residual_sigma` in m² (closure
/// residuals): `residual_sigma_m2`.
pub(super) fn closure_report<S: Serializer>(
    fit: &ModelCalibration,
    s: S,
) -> Result<S::Ok, S::Error> {
    let report: &CalibrationReport = &fit.report;
    let mut v = serde_json::to_value(report).map_err(S::Error::custom)?;
    if let Some(chains) = v
        .get_mut("chains")
        .and_then(serde_json::Value::as_array_mut)
    {
        for c in chains {
            if let Some(id) = c.get_mut("identifiability") {
                rename(id, "residual_sigma", "residual_sigma_m2");
            }
        }
    }
    if let Some(joint) = v.get_mut("joint") {
        rename(joint, "residual_sigma", "residual_sigma_m2");
    }
    v.serialize(s)
}

/// An identifiability of TCP residuals: `residual_sigma_m`.
pub(super) fn tcp_identifiability<S: Serializer>(
    id: &Identifiability,
    s: S,
) -> Result<S::Ok, S::Error> {
    let mut v = serde_json::to_value(id).map_err(S::Error::custom)?;
    rename(&mut v, "residual_sigma", "residual_sigma_m");
    v.serialize(s)
}

/// The chains of a per-chain model: `length_m`, `offset_m`, `direction` (m of travel per m of
/// q), `stroke_m`.
pub(super) fn chains_of<S: Serializer>(model: &ChainModel, s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Chain {
        length_m: f64,
        offset_m: [f64; 3],
        direction: [f64; 3],
        stroke_m: [f64; 2],
    }
    s.collect_seq(model.chains().iter().map(|c| Chain {
        length_m: c.length,
        offset_m: [c.offset.x, c.offset.y, c.offset.z],
        direction: [c.c.x, c.c.y, c.c.z],
        stroke_m: c.stroke,
    }))
}

/// A general-model calibration: the fit, the identifiable combinations (`sigma` in the
/// combination's `unit`), θ with its σ's (`null` for a parameter not identifiable by itself),
/// the guard's failures.
pub(super) fn general_parameters<S: Serializer>(
    g: &GeneralCalibration,
    s: S,
) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct General<'a> {
        model: &'static str,
        fit: &'static str,
        prior_factor: Option<f64>,
        measurements: usize,
        orientation_measurements: usize,
        initial_rms_tcp_mm: f64,
        rms_tcp_mm: f64,
        iterations: usize,
        termination: &'a Termination,
        max_tcp_sigma_mm: f64,
        rank: usize,
        parameter_count: usize,
        condition_number: Option<f64>,
        singular_values: &'a [f64],
        residual_sigma_m: f64,
        combinations: &'a [Combination],
        position_only_rank: Option<usize>,
        gained_with_orientation: &'a [Combination],
        orientation_mount: Option<crate::calibration::MountReport>,
        names: Vec<String>,
        values: &'a [f64],
        start_values: &'a [f64],
        std_dev: Vec<Option<f64>>,
        guard: &'a [crate::calibration::GeneralGuardFailure],
        outliers: &'a OutlierReport,
    }
    let r = &g.report;
    let id = &r.identifiability;
    let finite = |v: f64| v.is_finite().then_some(v);
    let (fit, prior_factor) = match r.mode {
        GeneralFitMode::Prior { factor } => ("prior", Some(factor)),
        GeneralFitMode::Subspace => ("subspace", None),
    };
    General {
        model: "general",
        fit,
        prior_factor,
        measurements: r.measurements,
        orientation_measurements: r.orientation_measurements,
        initial_rms_tcp_mm: (r.initial_cost / r.measurements.max(1) as f64).sqrt() * 1e3,
        rms_tcp_mm: r.rms_tcp * 1e3,
        iterations: r.iterations,
        termination: &r.termination,
        max_tcp_sigma_mm: r.max_tcp_sigma_m * 1e3,
        rank: id.rank,
        parameter_count: id.num_params,
        condition_number: finite(id.condition_number),
        singular_values: &id.singular_values,
        residual_sigma_m: id.residual_sigma_m,
        combinations: &id.combinations,
        position_only_rank: r.position_only.as_ref().map(|p| p.rank),
        gained_with_orientation: &r.gained_with_orientation,
        orientation_mount: r.orientation_mount,
        names: crate::calibration::general_params::names(),
        values: g.params.values(),
        start_values: g.start_params.values(),
        std_dev: r.std_dev.iter().map(|v| finite(*v)).collect(),
        guard: &r.guard,
        outliers: &r.outliers,
    }
    .serialize(s)
}
