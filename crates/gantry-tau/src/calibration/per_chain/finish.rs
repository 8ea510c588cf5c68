//! The calibrated model and its report with the guard's verdict.

use super::ModelCalibration;
use super::chains::Fitted;
use super::error::CalibrationError;
use super::options::CalibrationOptions;
use super::start::Start;
use crate::calibration::data::Measurement;
use crate::calibration::guard::{ChainCheck, check, pose_hint};
use crate::calibration::report::{CalibrationReport, frame_report};
use crate::calibration::robust::{OutlierReport, selected};
use crate::math::Vec3;
use crate::robot::{Chain, ChainModel, TrackLayout};

/// A model of `layout` with the fitted chains; link-cluster masses follow the calibrated lengths
/// at the nominal mass per metre, as in [Dressler2007, Sec. III-B] ("the same density and
/// diameter ... different link lengths").
pub(super) fn model_of(
    layout: TrackLayout,
    chains: [Chain; 3],
    nominal: &ChainModel,
) -> Result<ChainModel, CalibrationError> {
    let mut masses = *nominal.masses();
    for i in 0..3 {
        masses.cluster[i] *= chains[i].length / nominal.chains()[i].length;
    }
    Ok(ChainModel::new(
        layout,
        chains,
        masses,
        nominal.gravity(),
        nominal.assembly(),
    )?)
}

pub(super) fn check_finite(fitted: &Fitted) -> Result<(), CalibrationError> {
    if fitted.reports.iter().all(|r| r.cost.is_finite()) {
        Ok(())
    } else {
        Err(CalibrationError::NonFinite)
    }
}

fn hint(data: &[Measurement], use_it: &[bool], nominal: &ChainModel) -> String {
    let used = selected(data, use_it);
    let x: Vec<Vec3> = used.iter().map(|m| m.tcp).collect();
    let q: Vec<Vec3> = used.iter().map(|m| m.q).collect();
    let strokes = nominal.chains().map(|c| c.stroke[1] - c.stroke[0]);
    pose_hint(&x, &q, strokes)
}

/// The report, with the guard's verdict; an error when the guard fails and is enforced.
#[allow(clippy::too_many_arguments)]
pub(super) fn finish(
    layout: TrackLayout,
    parameterisation: String,
    data: &[Measurement],
    use_it: &[bool],
    nominal: &ChainModel,
    start: &Start,
    fitted: Fitted,
    model: ChainModel,
    outliers: OutlierReport,
    noise_ratio: f64,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let checks: Vec<ChainCheck<'_>> = (0..3)
        .map(|i| ChainCheck {
            chain: i + 1,
            fitted: &fitted.chains[i],
            nominal: &start.chains[i],
            identifiability: &fitted.reports[i].identifiability,
            noise_ratio,
        })
        .collect();
    let guard = check(layout, &checks, &options.guard, &|| {
        hint(data, use_it, nominal)
    });
    if options.enforce_guard
        && let Some(first) = guard.first()
    {
        return Err(CalibrationError::NotIdentifiable(Box::new(first.clone())));
    }
    let frame = frame_report(&model, nominal);
    Ok(ModelCalibration {
        report: CalibrationReport {
            layout,
            parameterisation,
            measurements: use_it.iter().filter(|u| **u).count(),
            registration: start.registration,
            chains: fitted.reports,
            joint: fitted.joint,
            frame,
            outliers,
            guard,
        },
        model,
    })
}
