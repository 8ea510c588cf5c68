//! Geometric calibration of the general model: TCP-residual Levenberg–Marquardt over the 69
//! parameters of [`super::general_params`] with the analytic Jacobian of
//! [`super::general_jacobian`].
//!
//! The residual of pose $k$ is $\sqrt{w_k}\,(y_k(\theta) - x_k)$ (m; $w_k$ the pose weights
//! normalised to mean 1), and, for a pose with a measured orientation $R_k$ (the `rx,ry,rz`
//! columns) when [`GeneralOptions::orientation`] is set,
//! $\sqrt{w_k}\,(\sigma_p/\sigma_o)\log(R_m(\theta) R_k^T)$ with the position and orientation
//! σ's of [`GeneralOptions`]. Most of the 69 parameters are not identifiable from TCP positions
//! (rank 30 on a well-spread campaign: [`super::general_identify`]), so the fit is posed in one
//! of two ways ([`GeneralFitMode`]):
//! - **all parameters with the priors as regularisation** (default): the residuals
//!   $\sigma_p(\theta_j - \theta_{0,j})/(f\sigma_j)$ are appended ($f$ the prior's widening, 1 by
//!   default: the maximum a-posteriori estimate; on a campaign of a twisted robot it is 10–15 %
//!   closer to the truth than the subspace fit and converges in 3 iterations instead of ~30);
//! - **in the identifiable subspace**: $\theta = \theta_0 + D V_r z$ with
//!   $D = \operatorname{diag}(\sigma)$ the prior σ's and $V_r$ the right singular vectors of
//!   the σ-scaled Jacobian at the start with singular values above
//!   [`GeneralOptions::rank_tolerance`] of the largest; the invisible combinations keep their
//!   start values;
//!
//! The pipeline is that of the per-chain calibration: the non-parallel model is calibrated first
//! ([`super::per_chain::calibrate_nonparallel`], with its registration, blunder rule
//! ([`super::robust`]) and guard), its poses without the blunders are used, it is mapped to the
//! robot frame as [`super::per_chain::to_robot_frame`] maps it and becomes the start $\theta_0$
//! (exact parallelograms, tracker frame from the registration). The result is checked by the
//! guard's limits ([`GuardLimits`](crate::calibration::guard::GuardLimits)): conditioning of the
//! identifiable subspace, the σ of the predicted TCP, the change of each parameter from the start.

mod fit;
mod frame;
mod normal;
mod options;
mod problem;
mod result;
mod subspace;

pub use fit::{calibrate_general, calibrate_general_from};
pub use frame::general_to_robot_frame;
pub use options::{
    GeneralFitMode, GeneralOptions, MOUNT_LIMIT_RAD, OrientationMount, PRIOR_FACTOR_RANGE,
    RANK_TOLERANCE_RANGE, SIGMA_RANGE,
};
pub use result::{
    GeneralCalibration, GeneralCalibrationError, GeneralGuardFailure, GeneralReport, MountReport,
};
