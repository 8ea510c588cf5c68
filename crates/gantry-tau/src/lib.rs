//! # gantry-tau
//!
//! Kinematics, dynamics, calibration and control simulation of the Gantry-Tau parallel kinematic
//! robot (three carts on linear tracks, six links with spherical joints in a 3-2-1 layout, a
//! translating plate), after Dressler, Robertsson, Johansson, *Accuracy of Kinematic and Dynamic
//! Models of a Gantry-Tau Parallel Kinematic Robot*, ICRA 2007 — cited as `[Dressler2007]`.
//!
//! Units are SI (m, kg, s, N) and radians throughout; the world frame is the frame of the tracks
//! and of the measurements. Chains (= tracks = carts = link clusters) and links are numbered
//! from 1 in robot files, in file output and in every message (`chain 2`, `cart 3`), and from 0
//! in code (`q[1]` is $q_2$, `robot.links()[5]` is link 6); a field path in a message
//! (`tracks[1].direction`) is the zero-based index into the file's array. Symbols and their Rust
//! names: `docs/notation.md`.
//!
//! The layers:
//! - [`api`]: one call per command (a typed request in, a `Serialize` result out), what the
//!   CLI, the Python bindings and `reproduce` translate;
//! - [`robot`]: robot description (TOML) → validated [`robot::Robot`] (general model) and
//!   [`robot::ChainModel`] (the paper's per-chain models); embedded samples;
//! - [`kinematics`]: closed-form IK/FK of the per-chain models, Newton IK/FK of the general model,
//!   the closure system (link vectors, $A$, $B$, $G = A^{-1}B$), Jacobians, singularity measures;
//! - [`dynamics`]: the paper's model (eqs. (11)–(14) corrected), the non-parallel model and the
//!   exact general model $M\ddot q + h = \tau + Q_g$, friction;
//! - [`model`]: [`Model`] and [`ModelKind`], one selector for the three models;
//! - [`reachability`]: the workspace sweep (reachable, well-conditioned poses of a model);
//! - [`calibration`]: measurements, synthetic campaigns, per-chain Levenberg–Marquardt
//!   calibration (eq. (15)), validation, the paper's experiment and its Table I;
//! - [`simulation`]: trajectories, references, feedforward, PID, plants, the RK4 loop and logs;
//! - [`export`]: the robot as a MuJoCo model (MJCF text);
//! - [`identification`]: the regressor $\tau = Y\pi$ of the general model, base parameters,
//!   estimation of masses and friction from a log of positions and forces, excitation design;
//! - [`error`]: the typed errors [`ModelError`] and [`KinematicsError`];
//! - [`math`]: the scalar and fixed-size nalgebra types and small numerical helpers.
//!
//! A result that depends on $q$ is a value the caller passes on — a
//! [`kinematics::GeneralState`] (configuration, plate pose, link vectors, factorised closure) and
//! its [`kinematics::Motion`] (with velocities) — while the [`kinematics::Workspace`] the caller
//! owns only holds what chooses where Newton starts (options, warm start, pivot orders), never a
//! result.
//!
//! ```
//! use gantry_tau::kinematics::chain;
//! use gantry_tau::model::{Model, ModelKind};
//! use gantry_tau::robot::{samples, ChainModel};
//! use gantry_tau::math::Vec3;
//!
//! let robot = samples::lth_prototype();
//! let model = ChainModel::nonparallel(&robot);
//! let tcp = Vec3::new(0.75, 2.3, -0.7);
//! let q = chain::inverse(&model, &tcp).unwrap();
//! let back = chain::forward(&model, &q).unwrap();
//! assert!((back - tcp).norm() < 1e-12);
//! // The general model of the same robot agrees (its clusters are parallelograms).
//! let general = Model::new(&robot, ModelKind::General).unwrap();
//! assert!((general.inverse(&tcp).unwrap() - q).norm() < 1e-9);
//! ```
//!
//! The main entry points each have a runnable example: robot files
//! ([`robot::Robot::from_toml_str`], [`robot::samples`]), the per-chain kinematics
//! ([`kinematics::chain::inverse`]), the general model with its workspace
//! ([`kinematics::general::inverse`]), its dynamics ([`dynamics::general::terms`]) and the
//! simulation ([`simulation::simulate`]). Calibration, from a synthetic campaign of a perturbed
//! robot ([`calibration::perturb`], [`calibration::generate`]) to the calibrated model's
//! validation error:
//!
//! ```
//! use gantry_tau::calibration::{
//!     CalibrationOptions, CampaignOptions, Split, TrackerFrame, TrueRobotErrors,
//!     calibrate_nonparallel, generate, perturb, split, validate,
//! };
//! use gantry_tau::robot::{ChainModel, samples};
//!
//! let nominal = samples::lth_prototype();
//! // The "true" robot: the nominal one with random track, link and joint errors (seeded).
//! let truth = perturb(&nominal, &TrueRobotErrors::default(), 7)?;
//! // 120 poses on 3 layers, commanded by the nominal model, measured with 25 µm of noise.
//! let options = CampaignOptions { poses: 120, layers: 3, ..CampaignOptions::default() };
//! let model = ChainModel::nonparallel(&nominal);
//! let campaign = generate(&truth, &model, &TrackerFrame::default(), &options)?;
//! let (calibration, validation) = split(&campaign.measurements.measurements, Split::Alternate);
//! let calibrated = calibrate_nonparallel(&calibration, &model, &CalibrationOptions::default())?;
//! // Absolute TCP error on the poses the fit did not see, before and after calibration.
//! let before = validate(&model, &validation).stats;
//! let after = validate(&calibrated.model, &validation).stats;
//! println!("mean error {:.3} mm -> {:.3} mm", before.mean * 1e3, after.mean * 1e3);
//! // The calibrated model is at the noise floor (a mean of 1.6 σ for isotropic noise σ).
//! assert!(before.mean > 0.3e-3 && after.mean < 2.5 * options.noise.sigma);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod api;
mod branch;
pub mod calibration;
pub mod columns;
pub mod dynamics;
pub mod error;
pub mod export;
pub mod identification;
pub mod kinematics;
pub mod math;
pub mod model;
pub mod motion;
pub mod reachability;
pub mod robot;
pub mod simulation;

pub use error::{KinematicsError, ModelError};
pub use model::{Model, ModelKind};

/// The README's example, compiled and run as a doctest.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
