//! Dynamic identification of the general model: the linear-in-parameters regressor, base
//! parameters, estimation from a log of positions and forces, and excitation design
//! (`docs/dynamics.md`, section 7).

pub mod base;
mod bounded;
mod error;
pub mod estimate;
pub mod excitation;
pub mod filter;
pub mod guard;
pub mod parameters;
pub mod regressor;

pub use base::{BaseOptions, BaseParameters, MIN_RANK_TOLERANCE, ZERO_COLUMN, base_parameters};
pub use error::IdentificationError;
pub use estimate::{
    Consistency, EstimationOptions, FilterOptions, Identification, MAX_FORCE, MAX_RATE, MAX_STATE,
    MIN_FORCE_NOISE, MotionLog, ROW_RATE_PER_POSITION_CUTOFF, SigmaSource, StateSamples, estimate,
    estimate_from_states,
};
pub use excitation::{
    DesignOptions, DesignWork, ExcitationDesign, FourierExcitation, MAX_DESIGN_SAMPLES,
    MAX_DURATION, MAX_SAMPLES_PER_PERIOD, condition_number, design, trajectory_condition_number,
};
pub use guard::{CartMotion, Unidentifiable};
pub use parameters::{FULL, LinkMasses, Parameter, ParameterSet, PhysicalParameters};
pub use regressor::{Regressor, RegressorRows, full_rows};
