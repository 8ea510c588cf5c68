//! Errors of the control simulation.

use thiserror::Error;

use crate::dynamics::DynamicsError;
use crate::error::KinematicsError;

/// Why a sample of a trajectory cannot be tracked by the chosen kinematic model.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SampleFault {
    /// The trajectory itself produced a NaN or infinite value.
    #[error("the trajectory sample is not finite")]
    NonFinite,
    /// The kinematic model has no (finite, in-stroke) solution: unreachable, out of stroke,
    /// singular or not converged.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// A cart comes closer than the required margin to the end of its stroke.
    #[error("cart {cart} at q = {q:.6} m is within {margin} m of its stroke [{min}, {max}] m")]
    StrokeMargin {
        /// 1-based cart (chain) number.
        cart: usize,
        /// Cart position, m.
        q: f64,
        /// Required margin, m.
        margin: f64,
        /// Lower stroke limit, m.
        min: f64,
        /// Upper stroke limit, m.
        max: f64,
    },
    /// The link matrix is too badly conditioned (near a parallel singularity).
    #[error("link matrix condition number {condition:.3e} exceeds the limit {limit:.3e}")]
    IllConditioned {
        /// 2-norm condition number of the (normalised) link matrix.
        condition: f64,
        /// The limit.
        limit: f64,
    },
    /// A link is too close to perpendicular to its track (near a serial singularity).
    #[error(
        "chain {chain} link is {angle_deg:.3} deg from its track, within {margin_deg} deg of 90 deg"
    )]
    NearSerialSingularity {
        /// 1-based chain number.
        chain: usize,
        /// Angle between link and track, degrees (90° = singular).
        angle_deg: f64,
        /// Required distance from 90°, degrees.
        margin_deg: f64,
    },
}

/// Why a running simulation was stopped.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DivergenceReason {
    /// A cart position or velocity became NaN or infinite.
    #[error("the state is not finite")]
    NonFinite,
    /// The force command of cart `cart` (feedforward plus feedback, before the saturation) is
    /// NaN or infinite: a controller (or feedforward) without an answer. The run stops before
    /// the command is applied, so the log ends with the last finite sample.
    #[error(
        "the force command of cart {cart} is not finite (feedforward {feedforward} N, feedback {feedback} N)"
    )]
    NonFiniteCommand {
        /// 1-based cart number.
        cart: usize,
        /// The feedforward force of that cart, N.
        feedforward: f64,
        /// The controller's force of that cart, N.
        feedback: f64,
    },
    /// Cart `cart` left its stroke by more than the allowed margin.
    #[error("cart {cart} at q = {q:.6} m left its stroke [{min}, {max}] m by more than {margin} m")]
    OutOfStroke {
        /// 1-based cart number.
        cart: usize,
        /// Cart position, m.
        q: f64,
        /// Lower stroke limit, m.
        min: f64,
        /// Upper stroke limit, m.
        max: f64,
        /// Allowed margin beyond the stroke, m.
        margin: f64,
    },
    /// The tracking error of cart `cart` exceeded the limit.
    #[error("cart {cart} tracking error {error:.6} m exceeds the limit {limit} m")]
    TrackingError {
        /// 1-based cart number.
        cart: usize,
        /// $|q_{ref} - q|$, m.
        error: f64,
        /// The limit, m.
        limit: f64,
    },
    /// The plant could not be evaluated (e.g. its forward kinematics failed).
    #[error("the plant failed: {reason}")]
    Plant {
        /// The plant's error.
        reason: Box<SimulationError>,
    },
}

/// An error of the control simulation.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// A configuration value is invalid.
    #[error("invalid simulation setting `{field}`: {reason}")]
    InvalidConfig {
        /// The setting, e.g. `control_rate`.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The trajectory check failed at its first bad sample.
    #[error("trajectory sample {index} (t = {time:.4} s) cannot be tracked: {reason}")]
    Trajectory {
        /// 0-based index of the first bad sample.
        index: usize,
        /// Its time, s.
        time: f64,
        /// What is wrong.
        reason: SampleFault,
    },
    /// The feedforward could not be evaluated on the reference.
    #[error("feedforward at sample {index} (t = {time:.4} s): {reason}")]
    Feedforward {
        /// 0-based sample index.
        index: usize,
        /// Time, s.
        time: f64,
        /// The model's error.
        reason: Box<SimulationError>,
    },
    /// The simulation diverged (or the plant failed) at `time`.
    #[error("simulation diverged at t = {time:.4} s: {reason}")]
    Diverged {
        /// Simulation time, s.
        time: f64,
        /// What happened.
        reason: DivergenceReason,
    },
    /// A kinematic computation of a plant or model failed.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// A dynamic computation of a plant or model failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
}

impl SimulationError {
    /// Shorthand for [`SimulationError::InvalidConfig`].
    pub(crate) fn config(field: &'static str, reason: impl Into<String>) -> Self {
        Self::InvalidConfig {
            field,
            reason: reason.into(),
        }
    }
}
