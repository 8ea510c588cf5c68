//! The single integration-test binary: one module per library module.

mod batch;
mod calibration;
mod calibration_trust;
mod data;
mod delta;
mod design;
mod dynamics;
mod export;
mod general_calibration;
mod identification;
mod instruments;
mod kinematics;
mod layouts;
mod plan;
mod properties;
mod robot;
mod sampled;
mod simulation;
mod track_maps;
