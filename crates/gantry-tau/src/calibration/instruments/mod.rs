//! Calibration of the general model beyond the laser tracker: a telescopic ballbar (ISO 230-4),
//! a touch probe on flat plates, and any mix of them with tracker poses, in one fit.
//!
//! Each instrument has its measurement model ([`session`]), its σ and its nuisance parameters
//! (pivots, the bar's length, the plates' normals and offsets), estimated together with the
//! robot's 69 parameters of [`super::general_params`]: every equation's residual is whitened by
//! its σ, the priors of the general fit are appended, and Levenberg–Marquardt minimises the sum
//! ([`calibrate_instruments`]).
//!
//! What each instrument determines is computed, not assumed ([`gauges`]): the information
//! about the robot with the nuisance eliminated, and the named gauges checked against it.
//! - A ballbar or a probe never sees the robot's placement in the world: it is held at the
//!   nominal, and such a calibration is judged by its relative accuracy
//!   ([`accuracy::relative_error`]).
//! - A ballbar without a known length, or plates at unknown offsets, do not see the scale: the
//!   fit refuses ([`InstrumentError::NotDetermined`]) unless the scale is fixed (a known
//!   length, known offsets, tracker poses) or [`InstrumentOptions::force`] holds it at the
//!   nominal.
//!
//! The per-chain models fit tracker points chain by chain, through each chain's own closure:
//! a distance or a plane contact involves the whole robot's forward kinematics, so only the
//! general model takes these instruments.

pub mod accuracy;
pub mod design;
mod error;
pub mod files;
mod fit;
pub mod gauges;
mod nuisance;
mod problem;
pub mod session;
pub mod synthetic;
mod validate;

pub use error::InstrumentError;
pub use files::{InstrumentFileError, ballbar_csv, parse_ballbar, parse_probe, probe_csv};
pub use fit::{
    FittedPlate, InstrumentCalibration, InstrumentIdentifiability, InstrumentOptions,
    InstrumentReport, InstrumentResiduals, Nuisance, calibrate_instruments,
};
pub use session::{
    BallbarSample, BallbarSession, InstrumentData, Plate, ProbeContact, ProbeSession,
};
pub use validate::{BALLBAR_LENGTH_RANGE, INSTRUMENT_SIGMA_RANGE, MAX_DEVIATION_M, MAX_OFFSET_M};

#[cfg(test)]
mod tests;
