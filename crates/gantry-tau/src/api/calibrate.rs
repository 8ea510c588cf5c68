//! The calibration study: `gantry-tau calibrate`.
//!
//! The measurements are split into calibration and validation poses; the chosen models are
//! calibrated on the first half (blunders found and, by default, left out), validated on the
//! second (its blunders judged by the non-parallel model's rule), optionally refined by the
//! explicit TCP-residual fit, converted to the robot frame and named as robot files; the noise
//! floor is estimated by Monte Carlo on request.

mod error;
mod json;
mod models;
mod options;
mod result;

use crate::calibration::floor::{FloorOptions, monte_carlo};
use crate::calibration::track_maps::{Adequacy, calibrate_general_with_maps, general_adequacy};
use crate::calibration::{
    CalibrationError, CalibrationOptions, ExplicitCalibration, GeneralCalibration, Measurement,
    MeasurementSet, ModelCalibration, OutlierPolicy, Split, calibrate_both, calibrate_explicit,
    calibrate_general, calibrate_nonparallel, calibrate_parallel, split_indices,
};
use crate::robot::{ChainModel, Robot};

use options::Plan;

pub use error::{CalibrateError, PriorsError};
pub(crate) use json::stats_mm;
pub use models::{ExplicitRefit, GeneralResult, ModelResult, TrackMapsResult};
pub use options::{
    CalibrateOptions, Frame, GeneralFit, MAX_FLOOR_TRIALS, Outliers, Which, parse_priors,
    parse_split,
};
pub use result::{Calibration, NoiseFloorResult, OutlierRow, OutlierSummary, TrackerFrameFile};

/// A calibration study: the options, the nominal robot and the measurements.
#[derive(Clone, Debug)]
pub struct CalibrateRequest {
    /// The options.
    pub options: CalibrateOptions,
    /// The nominal robot: the initial guess, strokes, masses and the template of the robot
    /// files.
    pub nominal: Robot,
    /// The measurements (m, tracker frame), in file order.
    pub measurements: MeasurementSet,
    /// What the measurements are called (the CLI: the `--data` path as given), for the result
    /// and the robot files' descriptions.
    pub data: String,
    /// The robot file to name (the CLI's `--out` as given): with several models
    /// `<stem>-<model>.toml` beside it, with `frame = robot` also `<stem>-tracker.toml`.
    /// `None`: no robot files (and no tracker frame).
    pub out: Option<String>,
}

/// The calibration and validation halves: row indices into the measurements and the poses.
struct Halves {
    cal_rows: Vec<usize>,
    val_rows: Vec<usize>,
    cal: Vec<Measurement>,
    val: Vec<Measurement>,
}

fn halves(data: &MeasurementSet, split: Option<Split>) -> Result<Halves, CalibrateError> {
    let (cal_rows, val_rows) = match split {
        None => {
            let all: Vec<usize> = (0..data.len()).collect();
            (all.clone(), all)
        }
        Some(rule) => split_indices(data.len(), rule),
    };
    let pick = |rows: &[usize]| {
        rows.iter()
            .map(|&k| data.measurements[k])
            .collect::<Vec<_>>()
    };
    let (cal, val) = (pick(&cal_rows), pick(&val_rows));
    if val.is_empty() {
        return Err(CalibrateError::Invalid(
            "the split leaves no validation poses".into(),
        ));
    }
    Ok(Halves {
        cal_rows,
        val_rows,
        cal,
        val,
    })
}

/// The per-chain fits the model choice asks for, by key, in the order the result lists them.
fn per_chain_fits(
    which: Which,
    cal: &[Measurement],
    nominal: &ChainModel,
    plan: &Plan,
) -> Result<Vec<(&'static str, ModelCalibration)>, CalibrationError> {
    let options = &plan.per_chain;
    Ok(match which {
        Which::General => Vec::new(),
        Which::Both | Which::All => {
            let (np, p) = calibrate_both(cal, nominal, plan.direction, options)?;
            vec![("nonparallel", np), ("parallel", p)]
        }
        Which::Nonparallel => vec![("nonparallel", calibrate_nonparallel(cal, nominal, options)?)],
        Which::Parallel => vec![(
            "parallel",
            calibrate_parallel(cal, nominal, plan.direction, options)?,
        )],
    })
}

/// The model that judges the validation poses' blunders: the non-parallel fit, else the general
/// fit's start (a non-parallel fit), else (the parallel model alone, outliers checked) a
/// non-parallel fit without the guard; `None` with `outliers = keep` and no non-parallel fit.
fn detector(
    fits: &[(&'static str, ModelCalibration)],
    general_start: Option<&ModelCalibration>,
    cal: &[Measurement],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Result<Option<ModelCalibration>, CalibrationError> {
    if let Some((_, np)) = fits.iter().find(|(k, _)| *k == "nonparallel") {
        return Ok(Some(np.clone()));
    }
    if let Some(start) = general_start {
        return Ok(Some(start.clone()));
    }
    if options.outliers.policy == OutlierPolicy::Keep {
        return Ok(None);
    }
    calibrate_nonparallel(
        cal,
        nominal,
        &CalibrationOptions {
            enforce_guard: false,
            ..*options
        },
    )
    .map(Some)
}

/// The explicit TCP-residual refit of `fit` on the calibration poses `cal` it kept (its
/// blunders, a pose without forward kinematics among them, left out). A refit that cannot start
/// or does not converge is an error.
fn explicit_refit(
    cal: &[Measurement],
    fit: &ModelCalibration,
    key: &str,
    options: &CalibrationOptions,
) -> Result<ExplicitCalibration, CalibrateError> {
    let outliers = &fit.report.outliers;
    let kept = outliers.kept(cal, &outliers.outliers);
    let what = format!("the explicit TCP-residual refit of the {key} model");
    let ex = calibrate_explicit(&kept, &fit.model, &options.lm).map_err(|source| {
        CalibrateError::Explicit {
            what: what.clone(),
            source,
        }
    })?;
    if !ex.termination.converged() {
        return Err(CalibrateError::NotConverged(format!(
            "{what} on {} poses: {}; nothing written",
            kept.len(),
            ex.termination
        )));
    }
    Ok(ex)
}

/// The general fit of the plan: with track maps when asked for (the result then holds the
/// joint fit's parameters and the robot with its maps), else the straight fit; with the
/// adequacy test of the straight fit either way.
fn general_fit(
    cal: &[Measurement],
    nominal: &Robot,
    plan: &Plan,
) -> Result<(GeneralCalibration, Adequacy, Option<TrackMapsResult>), CalibrateError> {
    if plan.with_maps {
        let m = calibrate_general_with_maps(cal, nominal, &plan.general, &plan.maps)?;
        let mut g = m.straight;
        if let Some(f) = &m.maps {
            g.params = f.params.clone();
            g.robot = m.robot;
        }
        let maps = TrackMapsResult {
            knots: plan.maps.knots,
            decision: m.decision,
            fitted: m.maps,
        };
        return Ok((g, m.adequacy, Some(maps)));
    }
    let g = calibrate_general(cal, nominal, &plan.general)?;
    let test = general_adequacy(
        &g,
        cal,
        plan.general.position_sigma_m,
        plan.maps.significance,
    );
    Ok((g, test, None))
}

/// Runs the calibration study of `request`.
///
/// # Errors
/// [`CalibrateError`]: an invalid option, a calibration that cannot run or is refused by the
/// identifiability guard (without `force`), an explicit refit that does not converge, every
/// validation pose a blunder.
pub fn calibrate(request: &CalibrateRequest) -> Result<Calibration, CalibrateError> {
    let options = &request.options;
    let plan = options.plan()?;
    let nominal_robot = &request.nominal;
    let nominal = ChainModel::nonparallel(nominal_robot);
    let h = halves(&request.measurements, plan.split)?;
    let fits = per_chain_fits(options.model, &h.cal, &nominal, &plan)?;
    let general = match options.model {
        Which::General | Which::All => Some(general_fit(&h.cal, nominal_robot, &plan)?),
        _ => None,
    };
    let detector = detector(
        &fits,
        general.as_ref().map(|g| &g.0.start),
        &h.cal,
        &nominal,
        &plan.per_chain,
    )?;
    // Blunders among the validation poses: the calibration's rule, σ̂ and limit.
    let val_outliers = detector
        .as_ref()
        .map_or_else(Vec::new, |d| d.report.outliers.judge(&d.model, &h.val));
    let val_used = detector.as_ref().map_or_else(
        || h.val.clone(),
        |d| d.report.outliers.kept(&h.val, &val_outliers),
    );
    if val_used.is_empty() {
        return Err(CalibrateError::Invalid(
            "every validation pose is an outlier".into(),
        ));
    }
    let several = fits.len() + usize::from(general.is_some()) > 1;
    let names = result::Names::new(request, several);
    let mut models = Vec::new();
    for (key, fit) in fits {
        let explicit = if options.explicit {
            Some(explicit_refit(&h.cal, &fit, key, &plan.per_chain)?)
        } else {
            None
        };
        models.push(ModelResult::new(
            key, fit, explicit, &h.cal, &val_used, &nominal, &names,
        )?);
    }
    let general = general
        .map(|(g, adequacy, maps)| GeneralResult::new(g, adequacy, maps, &h.cal, &val_used, &names))
        .transpose()?;
    let noise_floor = match (
        options.floor_sigma,
        models.iter().find(|m| m.key == "nonparallel"),
    ) {
        (Some(sigma), Some(np)) => {
            let q = |s: &[Measurement]| s.iter().map(|m| m.q).collect::<Vec<_>>();
            Some(monte_carlo(
                &np.fit.model,
                &nominal,
                &q(&h.cal),
                &q(&val_used),
                &FloorOptions {
                    sigma,
                    trials: options.floor_trials,
                    seed: 1,
                },
                &plan.per_chain,
            )?)
        }
        _ => None,
    };
    Ok(Calibration::new(
        request,
        &h,
        models,
        general,
        val_outliers,
        val_used.len(),
        noise_floor,
        &names,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::LengthUnit;

    #[test]
    fn options_deserialise_by_the_cli_names_and_refuse_unknown_ones() {
        let o: CalibrateOptions = serde_json::from_str(
            r#"{"model": "all", "outliers": "keep", "frame": "tracker", "general_fit": "subspace",
                "units": "mm", "priors": {"length_m": 0.002}}"#,
        )
        .unwrap();
        assert_eq!(o.model, Which::All);
        assert_eq!(o.outliers, Outliers::Keep);
        assert_eq!(o.frame, Frame::Tracker);
        assert_eq!(o.general_fit, GeneralFit::Subspace);
        assert_eq!(o.units, LengthUnit::Mm);
        assert_eq!(o.split, "alternate");
        assert!(serde_json::from_str::<CalibrateOptions>(r#"{"models": "all"}"#).is_err());
    }

    #[test]
    fn splits_parse_as_the_cli_says() {
        assert_eq!(parse_split("all"), Ok(None));
        assert_eq!(parse_split("every:3"), Ok(Some(Split::EveryNth(3))));
        assert!(parse_split("first:1.5").is_err());
        assert!(parse_split("every:1").is_err());
        assert!(parse_split("nope").unwrap_err().contains("unknown split"));
    }
}
