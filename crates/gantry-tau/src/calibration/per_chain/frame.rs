//! A calibration expressed in the robot frame ([`to_robot_frame`]).

use super::error::CalibrationError;
use crate::calibration::data::Measurement;
use crate::calibration::frame::TrackerFrame;
use crate::calibration::registration::register;
use crate::calibration::robust::OutlierReport;
use crate::robot::ChainModel;

/// A calibrated model (measurement frame; `outliers` from its calibration) expressed in the robot
/// frame, and the tracker frame that relates them: the nominal model registered rigidly to the
/// poses the calibration used (`data` without the rejected outliers) gives $x_T = R x_R + t$, and
/// the model is mapped by its inverse ([`TrackerFrame::chain_model_to_robot`]). Robot-frame
/// coordinates then mean what they mean for the nominal robot (up to its errors), so a robot-frame
/// trajectory runs on the calibrated model without conversion.
///
/// # Errors
/// [`CalibrationError::Registration`] when the registration fails; [`CalibrationError::Model`].
pub fn to_robot_frame(
    model: &ChainModel,
    outliers: &OutlierReport,
    data: &[Measurement],
    nominal: &ChainModel,
) -> Result<(ChainModel, TrackerFrame), CalibrationError> {
    let used = outliers.kept(data, &outliers.outliers);
    let registration = register(&used, nominal).ok_or(CalibrationError::Registration)?;
    let frame = TrackerFrame::from_registration(&registration);
    Ok((frame.chain_model_to_robot(model)?, frame))
}
