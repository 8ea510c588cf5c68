//! Control simulation [Dressler2007, Sec. III-B, Fig. 6]: a TCP trajectory, reference
//! generation by a kinematic model, inverse-dynamics feedforward, a discrete PID per cart, and a
//! plant integrated by RK4 under a zero-order-held force.
//!
//! The building blocks, in the order of the loop:
//! - [`trajectory`]: [`Helix`] (the paper's experiment), [`PointToPoint`], [`StraightLine`],
//!   and [`sampled`] data ([`Sampled`] TCP samples, [`JointTrajectory`] cart samples), sampled at
//!   the control rate ([`trajectory::sample`]);
//! - [`reference`](mod@reference): $q_{ref}, \dot q_{ref}, \ddot q_{ref}$ by the IK of a [`ReferenceModel`],
//!   checked sample by sample ([`reference::generate`]);
//! - [`feedforward`]: trait [`Feedforward`]; the paper's, the non-parallel and the general
//!   model ([`PaperFeedforward`], [`NonparallelFeedforward`], [`GeneralFeedforward`]);
//! - [`controller`]: trait [`Controller`] and the per-cart [`Pid`];
//! - [`plant`]: trait [`Plant`], the general-model plant [`GeneralPlant`], the per-chain
//!   plant [`ChainPlant`], the test plant [`CartPlant`], RK4 ([`plant::integrate`]);
//! - [`run`](mod@run): the loop ([`run()`]) with divergence detection;
//! - [`log`]: the time series and its [`Summary`];
//! - [`experiment`]: everything in one call, [`simulate`] with a [`SimulationConfig`] whose
//!   defaults are the paper's experiment.
//!
//! ```no_run
//! use gantry_tau::simulation::{simulate, SimulationConfig};
//! let result = simulate(&SimulationConfig::default()).unwrap();
//! println!("PID force after 5 s: max {:.1} N", result.summary.pid_force_max_overall);
//! ```

pub mod controller;
pub mod error;
pub mod experiment;
pub mod feedforward;
pub mod log;
pub mod plant;
pub mod reference;
pub mod run;
pub mod sampled;
pub mod trajectory;

pub use controller::{Controller, Pid, PidGains};
pub use error::{DivergenceReason, SampleFault, SimulationError};
pub use experiment::{FeedforwardModel, SimulationConfig, Work, simulate, simulate_with};
pub use feedforward::{
    CartFeedforward, Feedforward, GeneralFeedforward, NoFeedforward, NonparallelFeedforward,
    PaperFeedforward, WithFriction,
};
pub use log::{LogSample, SimulationLog, Summary};
pub use plant::{CartPlant, CartState, ChainPlant, GeneralPlant, Plant};
pub use reference::{CheckOptions, JointReference, ReferenceModel};
pub use run::{DivergenceLimits, Measurement, RunOptions, SimulationResult, Termination, run};
pub use sampled::{JointTrajectory, KnotDerivatives, Sampled, SampledData};
pub use trajectory::{
    Helix, PointToPoint, StraightLine, Trajectory, TrajectorySample, TrajectorySpec,
};
