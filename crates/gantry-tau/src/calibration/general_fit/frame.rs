//! A general calibration expressed in the robot frame ([`general_to_robot_frame`]).

use crate::calibration::data::Measurement;
use crate::calibration::frame::TrackerFrame;
use crate::calibration::per_chain::CalibrationError;
use crate::calibration::registration::register;
use crate::robot::{ChainModel, Robot};

use super::result::GeneralCalibration;

/// A general calibration expressed in the robot frame, as
/// [`to_robot_frame`](crate::calibration::per_chain::to_robot_frame) expresses a per-chain one: the
/// nominal model registered rigidly to the poses the calibration used gives the tracker frame $x_T
/// = R x_R + t$, and the measurement-frame robot is mapped by its inverse
/// ([`TrackerFrame::transform_robot`]).
///
/// # Errors
/// [`CalibrationError::Registration`] when the registration fails; [`CalibrationError::Model`].
pub fn general_to_robot_frame(
    calibration: &GeneralCalibration,
    data: &[Measurement],
    nominal: &Robot,
) -> Result<(Robot, TrackerFrame), CalibrationError> {
    let outliers = &calibration.report.outliers;
    let used = outliers.kept(data, &outliers.outliers);
    let registration =
        register(&used, &ChainModel::nonparallel(nominal)).ok_or(CalibrationError::Registration)?;
    let frame = TrackerFrame::from_registration(&registration);
    Ok((frame.inverse().transform_robot(&calibration.robot)?, frame))
}
