//! Dynamic identification of the general model: the linear-in-parameters regressor, base
//! parameters, estimation from a log of positions and forces, and excitation design
//! (`docs/dynamics.md`, section 7).

pub mod base;
mod bounded;
mod error;
pub mod estimate;
pub mod excitation;
pub mod filter;
pub mod parameters;
pub mod regressor;

pub use base::{BaseOptions, BaseParameters, base_parameters};
pub use error::IdentificationError;
pub use estimate::{
    Consistency, EstimationOptions, FilterOptions, Identification, MotionLog,
    ROW_RATE_PER_POSITION_CUTOFF, StateSamples, estimate, estimate_from_states,
};
pub use excitation::{
    DesignOptions, ExcitationDesign, FourierExcitation, condition_number, design,
    trajectory_condition_number,
};
pub use parameters::{FULL, LinkMasses, Parameter, ParameterSet, PhysicalParameters};
pub use regressor::{Regressor, RegressorRows, full_rows};
