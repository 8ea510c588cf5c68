//! The single integration-test binary: one module per library module.

mod calibration;
mod calibration_trust;
mod data;
mod dynamics;
mod identification;
mod kinematics;
mod properties;
mod robot;
mod sampled;
mod simulation;
