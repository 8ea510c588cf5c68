//! One selector of the three models of the same robot, for callers that pick a model at run
//! time (the command line, the simulation's reference generation, scripts).
//!
//! - [`ModelKind::Parallel`]: the paper's parallel-track model (eqs. (1)–(2)) along the mean
//!   track vector, with the paper's dynamic model (eqs. (11)–(14), T1–T4 fixed);
//! - [`ModelKind::Nonparallel`]: the non-parallel-track model (eq. (3)) with the same point-mass
//!   dynamics on each cart's own track vector;
//! - [`ModelKind::General`]: the general model (Sec. II-D), Newton kinematics and exact
//!   dynamics.

use std::fmt;
use std::str::FromStr;

use crate::dynamics::{self, DynamicsError};
use crate::error::{KinematicsError, ModelError};
use crate::kinematics::general;
use crate::kinematics::{TcpPose, Workspace, chain, chain_diff, general_diff};
use crate::math::{Mat3, Rot3, Vec3};
use crate::robot::{ChainModel, Robot, TrackLayout};

/// Which of the three models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Parallel tracks along the mean track vector: eqs. (1)–(2), dynamics eqs. (11)–(14).
    Parallel,
    /// Non-parallel tracks, eq. (3).
    Nonparallel,
    /// The general model: six independent links, tilting plate.
    General,
}

impl ModelKind {
    /// The three kinds.
    pub const ALL: [Self; 3] = [Self::Parallel, Self::Nonparallel, Self::General];

    /// The name used on the command line and in files: `parallel`, `nonparallel`, `general`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Parallel => "parallel",
            Self::Nonparallel => "nonparallel",
            Self::General => "general",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `parallel` (alias `paper`), `nonparallel` (alias `non-parallel`), `general`.
impl FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "parallel" | "paper" => Ok(Self::Parallel),
            "nonparallel" | "non-parallel" => Ok(Self::Nonparallel),
            "general" => Ok(Self::General),
            _ => Err(format!(
                "unknown model `{s}` (expected parallel, nonparallel or general)"
            )),
        }
    }
}

/// A robot in the form one model needs.
// One per run or command; boxing would only make construction noisier.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// A per-chain model: parallel ([`TrackLayout::Parallel`]) or non-parallel tracks.
    Chain(ChainModel),
    /// The general model.
    General(Robot),
}

impl Model {
    /// The model `kind` of `robot`.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] for the parallel model of a robot whose track vectors cancel
    /// (see [`ChainModel::parallel`]).
    pub fn new(robot: &Robot, kind: ModelKind) -> Result<Self, ModelError> {
        Ok(match kind {
            ModelKind::Parallel => Self::Chain(ChainModel::parallel(robot, None)?),
            ModelKind::Nonparallel => Self::Chain(ChainModel::nonparallel(robot)),
            ModelKind::General => Self::General(robot.clone()),
        })
    }

    /// Which model this is.
    #[must_use]
    pub fn kind(&self) -> ModelKind {
        match self {
            Self::Chain(m) if m.layout() == TrackLayout::Parallel => ModelKind::Parallel,
            Self::Chain(_) => ModelKind::Nonparallel,
            Self::General(_) => ModelKind::General,
        }
    }

    /// The stroke `[min, max]` of each cart, m.
    #[must_use]
    pub fn strokes(&self) -> [[f64; 2]; 3] {
        match self {
            Self::Chain(m) => std::array::from_fn(|i| m.chains()[i].stroke),
            Self::General(r) => r.strokes(),
        }
    }

    /// Inverse kinematics of the configured branch: cart positions $q$ (m) for a TCP position.
    ///
    /// # Errors
    /// Unreachable poses, out-of-stroke carts, non-finite input, solver failure.
    pub fn inverse(&self, tcp: &Vec3) -> Result<Vec3, KinematicsError> {
        match self {
            Self::Chain(m) => chain::inverse(m, tcp),
            Self::General(r) => Ok(*general::inverse(r, tcp, &mut Workspace::default())?.q()),
        }
    }

    /// Forward kinematics of the configured solution: TCP pose for cart positions $q$ (m).
    ///
    /// # Errors
    /// No assembly, out-of-stroke carts, non-finite input, solver failure.
    pub fn forward(&self, q: &Vec3) -> Result<TcpPose, KinematicsError> {
        match self {
            Self::Chain(m) => Ok(TcpPose {
                tcp: chain::forward(m, q)?,
                rotation: Rot3::identity(),
            }),
            Self::General(r) => {
                let s = general::forward(r, q, &mut Workspace::default())?;
                Ok(TcpPose {
                    tcp: s.tcp(r),
                    rotation: s.pose().rotation,
                })
            }
        }
    }

    /// $J = \partial x_{TCP} / \partial q$ at cart positions `q` (eq. (14) for the per-chain
    /// models).
    ///
    /// # Errors
    /// Serial or parallel singularity, plus the errors of [`Model::forward`].
    pub fn jacobian(&self, q: &Vec3) -> Result<Mat3, KinematicsError> {
        match self {
            Self::Chain(m) => chain_diff::jacobian(m, &chain::forward(m, q)?, q),
            Self::General(r) => {
                general_diff::tcp_jacobian(r, &general::forward(r, q, &mut Workspace::default())?)
            }
        }
    }

    /// Inverse dynamics: actuator forces $\tau$ (N) for cart motion `q`, `qd`, `qdd`.
    ///
    /// # Errors
    /// The kinematic failures at `q` and non-finite inputs, as [`DynamicsError`].
    pub fn inverse_dynamics(&self, q: &Vec3, qd: &Vec3, qdd: &Vec3) -> Result<Vec3, DynamicsError> {
        match self {
            Self::Chain(m) if m.layout() == TrackLayout::Parallel => {
                dynamics::paper::inverse_joint(m, q, qd, qdd)
            }
            Self::Chain(m) => dynamics::nonparallel::inverse_joint(m, q, qd, qdd),
            Self::General(r) => {
                let s = general::forward(r, q, &mut Workspace::default())?;
                dynamics::general::inverse(r, &s.motion(r, qd)?, qdd)
            }
        }
    }

    /// Forward dynamics: cart accelerations $\ddot q$ (m/s²) for actuator forces `tau` (N).
    ///
    /// # Errors
    /// As [`Model::inverse_dynamics`], plus a singular mass matrix.
    pub fn forward_dynamics(&self, q: &Vec3, qd: &Vec3, tau: &Vec3) -> Result<Vec3, DynamicsError> {
        match self {
            Self::Chain(m) if m.layout() == TrackLayout::Parallel => {
                dynamics::paper::forward(m, q, qd, tau)
            }
            Self::Chain(m) => dynamics::nonparallel::forward(m, q, qd, tau),
            Self::General(r) => {
                let s = general::forward(r, q, &mut Workspace::default())?;
                dynamics::general::forward(r, &s.motion(r, qd)?, tau)
            }
        }
    }
}
