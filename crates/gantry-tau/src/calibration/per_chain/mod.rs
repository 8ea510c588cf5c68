//! Per-chain calibration by closure residuals [Dressler2007, Sec. III-A, eq. (15)].
//!
//! For chain $i$ and pose $k$ the closure residual is
//! $r_{ik} = L_i^2 - |x_k - a_i - c_i q_{ik}|^2$ and the cost is the sum of squares
//! $V = \sum_{ik} w_k r_{ik}^2$ (eq. (15) with T5 fixed; weights normalised to mean 1 over the
//! poses used). The problems are solved by Levenberg–Marquardt on their normal equations
//! (`calibration::closure_fit`, `calibration::normal_lm`, both private) with analytic derivatives.
//!
//! - **Non-parallel model**: per chain $L_i, a_i$ and the track vector $c_i$ — free (direction
//!   and scale, 7 parameters per chain; [`ScaleMode::Free`]) or by two angles at the nominal
//!   scale (6; [`ScaleMode::Fixed`]). The chains are independent problems.
//! - **Parallel model**: per chain $L_i, a_i$ with one common $c$: fitted jointly with all
//!   chains ([`ParallelDirection::Fit`], the model's least-squares fit; 15 parameters, 14 at a
//!   fixed scale), or fixed at the mean of the non-parallel $c_i$ (the paper's choice,
//!   [`ParallelDirection::NonparallelMean`]) or at a given vector.
//!
//! The pipeline: the nominal model is carried into the measurement frame by a rigid registration
//! ([`super::registration`]), so a tracker rotated by degrees and offset by metres converges as
//! fast as the identity; blunders are found and left out ([`super::robust`], with the
//! non-parallel model); the result is checked by the identifiability guard ([`super::guard`]).

mod chains;
mod error;
mod finish;
mod frame;
mod joint;
mod nonparallel;
mod options;
mod parallel;
mod start;
mod validate;

pub use error::CalibrationError;
pub use frame::to_robot_frame;
pub use nonparallel::calibrate_nonparallel;
pub use options::{CalibrationOptions, MAX_LM_ITERATIONS, ParallelDirection, ScaleMode};
pub use parallel::{calibrate_both, calibrate_parallel};
pub(crate) use validate::{sqrt_weights, validate_lm};

use crate::calibration::report::CalibrationReport;
use crate::robot::ChainModel;
use serde::Serialize;

/// A calibrated per-chain model with its report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelCalibration {
    /// The calibrated model (measurement frame; strokes and assembly from the nominal; cart and
    /// plate masses from the nominal, link-cluster masses scaled with the calibrated lengths).
    pub model: ChainModel,
    /// The report.
    pub report: CalibrationReport,
}
