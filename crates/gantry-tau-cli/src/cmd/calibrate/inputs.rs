//! The inputs of `gantry-tau calibrate`: the measurements and the priors file read and parsed
//! by the library, and the study's refusals as the CLI's errors.

use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::api::calibrate::{CalibrateError, PriorsError, parse_priors};
use gantry_tau::calibration::import::{
    MeasurementsError, check_units, export_columns, in_metres, join_export,
};
use gantry_tau::calibration::{LengthUnit, MeasurementSet, PriorSigmas};

use super::Args;
use crate::common::{MAX_CSV_BYTES, MAX_LINE_BYTES, NoAnswer, Usage, read_text};
use crate::measurements::read_data;

/// The study's refusal with the CLI's exit code and error kind (usage 2, no answer 1, data 2).
pub(super) fn study_error(e: CalibrateError) -> anyhow::Error {
    match e {
        CalibrateError::Usage(m) => Usage(m).into(),
        CalibrateError::Invalid(m) => anyhow::anyhow!(m),
        CalibrateError::Calibration(e) => e.into(),
        CalibrateError::General(e) => e.into(),
        CalibrateError::Explicit { what, source } => anyhow::Error::new(source).context(what),
        CalibrateError::NotConverged(m) => NoAnswer(m).into(),
        CalibrateError::Model(e) => e.into(),
        CalibrateError::Reload(e) => {
            anyhow::Error::new(e).context("the calibrated robot file does not reload")
        }
        e => e.into(),
    }
}

/// The general model's prior σ's from the TOML file `path`.
pub(super) fn priors(path: &Path) -> Result<PriorSigmas> {
    let text = read_text(path, MAX_CSV_BYTES, MAX_LINE_BYTES)?;
    parse_priors(&text).map_err(|e| match e {
        PriorsError::Toml(e) => {
            anyhow::Error::new(e).context(format!("reading {}", path.display()))
        }
        PriorsError::Invalid(e) => anyhow::Error::new(e).context(path.display().to_string()),
        e => e.into(),
    })
}

/// Reads the measurements: a plain measurement file, or a tracker export joined with a joint
/// log; converted to m and checked for the wrong unit.
pub(super) fn load(args: &Args, unit: LengthUnit) -> Result<MeasurementSet> {
    let data = args.data.display().to_string();
    let set = match &args.joints {
        None => return in_metres(read_data(&args.data)?, unit).with_context(|| data),
        Some(joints) => {
            let read = |p: &Path| read_text(p, MAX_CSV_BYTES, MAX_LINE_BYTES);
            let (points, log) = (read(&args.data)?, read(joints)?);
            let columns = export_columns(&points);
            let ignored = if columns.ignored.is_empty() {
                "none".to_owned()
            } else {
                columns.ignored.join(", ")
            };
            eprintln!(
                "note: {data}: columns read: {}; ignored: {ignored}",
                columns.read.join(", ")
            );
            let joints = joints.display().to_string();
            join_export(&points, &log, args.columns.as_deref(), unit).map_err(|e| match e {
                MeasurementsError::Points(e) => anyhow::Error::new(e).context(data.clone()),
                MeasurementsError::Columns(e) => {
                    anyhow::Error::new(Usage(format!("--columns: {e}"))).context(joints)
                }
                MeasurementsError::ColumnsIncomplete => anyhow::Error::new(Usage(
                    "--columns: name all three cart columns (q1=…,q2=…,q3=…)".into(),
                ))
                .context(joints),
                MeasurementsError::Joints(e) => anyhow::Error::new(e).context(joints),
                MeasurementsError::Join(e) => {
                    anyhow::Error::new(e).context("joining the tracker points with the joint log")
                }
                e => anyhow::Error::new(e).context(data.clone()),
            })?
        }
    };
    check_units(&set, unit).with_context(|| data)?;
    Ok(set)
}
