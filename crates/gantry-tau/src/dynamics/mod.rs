//! Dynamics of the Gantry-Tau: the paper's point-mass model and the exact general model.
//!
//! Three models of the same robot, all with point masses (carts at their reference points, each
//! link's mass at its midpoint, the plate at its centre of mass):
//! - [`paper`]: [Dressler2007, eqs. (11)–(14)] with the printing errors T1–T4 fixed (parallel
//!   tracks, constant plate orientation, one point mass per link cluster);
//! - [`nonparallel`]: the same point-mass model with each cart on its own track (track vector $c_i$)
//!   (constant plate orientation; exact for parallelogram clusters);
//! - [`general`]: the exact model of the general robot (six independent links, tilting plate,
//!   optional plate inertia tensor), $M(q)\ddot q + h(q,\dot q) = \tau + Q_g(q)$.
//!
//! [`friction`] adds an optional cart friction (viscous + smooth Coulomb), off by default.
//! The derivations are in `docs/dynamics.md`. Units: m, kg, s, N; world frame.
//!
//! ```
//! use gantry_tau::dynamics::{general, paper};
//! use gantry_tau::kinematics::{general as kin, Workspace};
//! use gantry_tau::math::Vec3;
//! use gantry_tau::robot::{ChainModel, samples};
//!
//! // On the ideal robot the corrected paper model is exact.
//! let robot = samples::ideal();
//! let model = ChainModel::parallel(&robot, None).unwrap();
//! let (q, qd, qdd) = (Vec3::new(1.0, 0.7, 0.85), Vec3::new(0.3, -0.2, 0.1), Vec3::new(2.0, 0.0, -1.0));
//! let tau_paper = paper::inverse_joint(&model, &q, &qd, &qdd).unwrap();
//! let state = kin::forward(&robot, &q, &mut Workspace::default()).unwrap();
//! let motion = state.motion(&robot, &qd).unwrap();
//! let tau = general::inverse(&robot, &motion, &qdd).unwrap();
//! assert!((tau_paper - tau).norm() < 1e-9 * tau.norm());
//! // Forward dynamics inverts it.
//! let back = general::forward(&robot, &motion, &tau).unwrap();
//! assert!((back - qdd).norm() < 1e-9);
//! ```

mod chain_terms;
mod error;
pub mod friction;
pub mod general;
pub mod nonparallel;
pub mod paper;

pub use chain_terms::ChainMatrices;
pub use error::DynamicsError;
pub use friction::Friction;
