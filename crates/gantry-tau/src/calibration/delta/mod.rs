//! Linear deltas and their firmware: the firmware's delta model ([`FirmwareDelta`], Klipper's
//! and RepRapFirmware's), the projection of a calibrated general model onto it
//! ([`fit_firmware`], with what the firmware cannot hold), configuration text
//! ([`klipper_config`], [`rrf_config`]), and the bed-probe study that compares calibrations
//! ([`study`]).
//!
//! A delta is calibrated like any robot of the family: a probe session
//! ([`super::instruments::ProbeSession`]) of heights on the bed (one plate, placement 0) and on
//! gauge blocks (placements at known offsets along the bed's normal) goes to
//! [`super::instruments::calibrate_instruments`], which fits the general model (tower lean, every
//! rod, every joint) and says what the data determine.

mod config;
mod error;
mod firmware;
mod project;
pub mod study;

pub use config::{klipper_config, rrf_config};
pub use error::DeltaError;
pub use firmware::{DEFAULT_ANGLES_DEG, DeltaConvention, FirmwareDelta};
pub use project::{FirmwareFit, MAX_TOWER_TILT_DEG, Unheld, build_volume_grid, fit_firmware};
