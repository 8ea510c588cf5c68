//! Control simulation [Dressler2007, Sec. III-B, Fig. 6]: a TCP trajectory, reference
//! generation by a kinematic model, inverse-dynamics feedforward, a discrete PID per cart, and a
//! plant integrated by RK4 under a zero-order-held force.
//!
//! The building blocks, in the order of the loop:
//! - [`trajectory`]: [`Helix`] (the paper's experiment), [`PointToPoint`], [`StraightLine`],
//!   sampled at the control rate ([`trajectory::sample`]);
//! - [`reference`]: $q_{ref}, \dot q_{ref}, \ddot q_{ref}$ by the IK of a [`ReferenceModel`],
//!   checked sample by sample ([`reference::generate`]);
//! - [`feedforward`]: trait [`Feedforward`];
//! - [`controller`]: trait [`Controller`] and the per-cart [`Pid`];
//! - [`plant`]: trait [`Plant`], the test plant [`CartPlant`], RK4 ([`plant::integrate`]);
//! - [`run`](mod@run): the loop ([`run()`]) with divergence detection;
//! - [`log`]: the time series and its [`Summary`].

pub mod controller;
pub mod error;
pub mod feedforward;
pub mod log;
pub mod plant;
pub mod reference;
pub mod run;
pub mod trajectory;

pub use controller::{Controller, Pid, PidGains};
pub use error::{DivergenceReason, SampleFault, SimulationError};
pub use feedforward::{CartFeedforward, Feedforward, NoFeedforward};
pub use log::{LogSample, SimulationLog, Summary};
pub use plant::{CartPlant, CartState, Plant};
pub use reference::{CheckOptions, JointReference, ReferenceModel};
pub use run::{DivergenceLimits, RunOptions, SimulationResult, run};
pub use trajectory::{
    Helix, PointToPoint, StraightLine, Trajectory, TrajectorySample, TrajectorySpec,
};
