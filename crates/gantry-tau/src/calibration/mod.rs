//! Kinematic calibration from laser-tracker measurements [Dressler2007, Sec. III-A].
//!
//! The pipeline: [`data`] (measurements and their CSV format) → [`campaign`] (synthetic
//! campaigns from a "true" robot) → [`per_chain`] (closure-residual least squares per chain,
//! eq. (15) with T5 fixed, for the parallel and the non-parallel model, solved by [`lm`]) or
//! [`explicit`] (the TCP residual of the forward kinematics over all chains) → [`report`]
//! (Table I layout, costs, identifiability) → [`validation`] (FK against measured TCPs, Fig. 5).
//! [`experiment`] runs the whole pipeline on a synthetic robot (the paper's experiment);
//! [`paper`] holds the paper's Table I.
//! The calibrated [`crate::robot::ChainModel`] becomes a robot file through
//! [`crate::robot::ChainModel::to_robot`]. See `docs/calibration.md`.

pub mod campaign;
mod closure_fit;
pub mod data;
pub mod delta;
pub mod design;
pub mod experiment;
pub mod explicit;
pub mod floor;
pub mod frame;
pub mod general_fit;
pub mod general_identify;
pub mod general_jacobian;
pub mod general_params;
pub mod guard;
pub mod identify;
pub mod import;
pub mod instruments;
pub mod lm;
mod normal_lm;
pub mod paper;
pub mod per_chain;
pub mod registration;
pub mod report;
pub mod robust;
mod symmetric;
pub mod track_maps;
pub mod validation;

pub use campaign::{
    Campaign, CampaignError, CampaignOptions, MAX_POSES, MAX_SIGMA, Noise, TrackBends,
    TrueRobotErrors, bend_tracks, generate, perturb, perturb_joints,
};
pub use data::{
    DataError, MAX_COORDINATE, MAX_WEIGHT, MIN_WEIGHT, Measurement, MeasurementSet, parse_csv,
    to_csv,
};
pub use experiment::{
    CalibrationExperiment, CalibrationExperimentResult, run_calibration_experiment,
};
pub use explicit::{ExplicitCalibration, calibrate_explicit};
pub use frame::TrackerFrame;
pub use general_fit::{
    GeneralCalibration, GeneralCalibrationError, GeneralFitMode, GeneralGuardFailure,
    GeneralOptions, GeneralReport, MOUNT_LIMIT_RAD, MountReport, OrientationMount,
    calibrate_general, calibrate_general_from, general_to_robot_frame,
};
pub use general_identify::GeneralIdentifiability;
pub use general_jacobian::{
    GeneralModel, JacobianError, PosePrediction, identification_jacobian,
    identification_jacobian_with_orientation,
};
pub use general_params::{GeneralParams, ParamGroup, PriorSigmas};
pub use guard::{GuardCheck, GuardFailure, GuardLimits};
pub use import::{ImportError, LengthUnit};
pub use lm::{LeastSquaresProblem, LmOptions, LmReport, Termination};
pub use paper::{TABLE_I, TableI, TableIChain};
pub use per_chain::{
    CalibrationError, CalibrationOptions, ModelCalibration, ParallelDirection, ScaleMode,
    calibrate_both, calibrate_nonparallel, calibrate_parallel, to_robot_frame,
};
pub use report::{CalibrationReport, ChainReport, FrameReport};
pub use robust::{Outlier, OutlierOptions, OutlierPolicy, OutlierReport};
pub use track_maps::{
    Adequacy, MapSelection, MappedCalibration, TrackMapFit, TrackMapOptions,
    calibrate_general_with_maps,
};
pub use validation::{
    ErrorStats, Split, Validation, split, split_indices, validate, validate_robot,
};
