//! The generated input of one execution ([`Input`]) and its classes.

use gantry_tau::ModelKind;
use gantry_tau::math::Vec3;
use std::fmt::Debug;

/// One fuzz input, with everything needed to replay it.
// Some fields (the corpus entry) are only read through `Debug`, in the reports.
#[allow(dead_code)]
#[derive(Clone, Debug)]
pub enum Input {
    /// A robot file.
    Robot {
        /// The corpus entry it was mutated from.
        seed: String,
        /// The mutated TOML text.
        text: String,
    },
    /// A measurement file.
    Csv {
        /// The corpus entry it was mutated from.
        seed: String,
        /// The mutated CSV text.
        text: String,
        /// Also calibrate on the parsed set.
        calibrate: bool,
    },
    /// A kinematics or conditioning query.
    Kinematics(KinInput),
    /// A dynamics query.
    Dynamics(DynInput),
    /// A calibration on a small data set.
    Calibration(CalInput),
    /// A short simulation.
    Simulation(SimInput),
    /// A general-model calibration.
    GeneralCalibration(crate::more::GenCalInput),
    /// A calibration-pose design query.
    PoseDesign(crate::more::PoseDesignInput),
    /// A dynamic-identification query.
    Identification(crate::more::IdentInput),
    /// An MJCF/URDF export.
    Export(crate::more::ExportInput),
    /// A time-optimal plan along a path.
    Plan(crate::more::PlanInput),
    /// Ballbar and probe files, parsed and calibrated.
    Instruments(crate::more::InstrumentInput),
}

/// A kinematics or conditioning query.
#[derive(Clone, Debug)]
pub struct KinInput {
    pub(super) robot: usize,
    pub(super) op: u8,
    pub(super) layout: usize,
    pub(super) kind: ModelKind,
    pub(super) a: Vec3,
    pub(super) b: Vec3,
    pub(super) rotation: Vec3,
    pub(super) tolerance: f64,
    pub(super) warm: Option<Vec3>,
}

/// A dynamics query.
#[derive(Clone, Debug)]
pub struct DynInput {
    pub(super) robot: usize,
    pub(super) kind: ModelKind,
    pub(super) forward: bool,
    pub(super) q: Vec3,
    pub(super) qd: Vec3,
    pub(super) x: Vec3,
}

/// A calibration on a small synthetic data set, possibly corrupted.
#[derive(Clone, Debug)]
pub struct CalInput {
    pub(super) robot: usize,
    pub(super) op: u8,
    pub(super) poses: usize,
    pub(super) data_seed: u64,
    pub(super) noise: f64,
    /// `(row, field, value)`: field 0–2 q, 3–5 TCP, 6 weight.
    pub(super) cells: Vec<(usize, u8, f64)>,
    /// 0 none, 1 every row the same, 2 only q1 varies.
    pub(super) degenerate: u8,
    pub(super) fixed_scale: bool,
    pub(super) register: bool,
    pub(super) max_iterations: usize,
    pub(super) direction: Vec3,
}

/// A short simulation.
#[derive(Clone, Debug)]
pub struct SimInput {
    pub(super) plant: usize,
    pub(super) feedforward: u8,
    pub(super) duration: f64,
    pub(super) control_rate: f64,
    pub(super) substeps: usize,
    pub(super) gains: [f64; 3],
    pub(super) viscous: f64,
    pub(super) coulomb: f64,
    pub(super) settling_time: f64,
    pub(super) offset: Vec3,
    pub(super) force_limit: f64,
    pub(super) step: Vec3,
}
