//! The single integration-test binary: one module per library module.

mod calibration;
mod calibration_trust;
mod dynamics;
mod kinematics;
mod robot;
mod sampled;
mod simulation;
