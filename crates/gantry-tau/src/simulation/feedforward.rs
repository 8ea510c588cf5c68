//! Feedforward: the inverse dynamic model evaluated on the reference
//! [Dressler2007, Sec. III-B, Fig. 6].

use super::error::SimulationError;
use super::reference::JointReference;
use super::trajectory::TrajectorySample;
use crate::dynamics;
use crate::dynamics::paper::GravityTerm;
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;
use crate::robot::{Chain, ChainModel, Robot, TrackLayout};

/// A feedforward force law evaluated on the reference (never on the measured state).
///
/// `&mut self` lets a model keep warm starts (e.g. the last plate pose of a forward
/// kinematics) between calls; the result must depend on the arguments only.
pub trait Feedforward {
    /// The cart forces (N, along the tracks) that the model predicts for moving along the
    /// reference: cart reference `reference` and TCP reference `tcp` of the same sample.
    ///
    /// # Errors
    /// Whatever the model reports (unreachable, singular, …) as a [`SimulationError`].
    fn force(
        &mut self,
        reference: &JointReference,
        tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError>;
}

/// No feedforward: zero force (PID only).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoFeedforward;

impl Feedforward for NoFeedforward {
    fn force(
        &mut self,
        _reference: &JointReference,
        _tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError> {
        Ok(Vec3::zeros())
    }
}

/// A feedforward of independent carts: $\tau_i = m_i\ddot q_{ref,i} + f_i$ (mass `mass`, kg, and a
/// constant force `bias`, N); the exact inverse dynamics of [`super::plant::CartPlant`] without
/// springs and dampers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartFeedforward {
    /// Cart masses, kg.
    pub mass: Vec3,
    /// Constant force to add, N.
    pub bias: Vec3,
}

impl Feedforward for CartFeedforward {
    fn force(
        &mut self,
        reference: &JointReference,
        _tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError> {
        Ok(self.mass.component_mul(&reference.qdd) + self.bias)
    }
}

/// The paper's inverse dynamic model [Dressler2007, eqs. (11)–(14), T1–T4 fixed] evaluated on
/// the TCP reference: $\tau = J^T(M_1\ddot q + M_2\ddot x + G)$.
///
/// The model assumes parallel tracks. A non-parallel chain model is projected onto parallel
/// tracks along the mean of its track vectors, $\bar c = \tfrac13\sum_i c_i$ (offsets, lengths and
/// masses kept) — exact when the track vectors agree, as for the nominal `ideal` robot.
///
/// [`PaperFeedforward::with_gravity`] with [`GravityTerm::Printed`] evaluates the gravity vector
/// $G$ as printed in eq. (11) (wrong, errata T1/T2) — to show what an implementation of the
/// printed equations would leave to the PID.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperFeedforward {
    model: ChainModel,
    gravity: GravityTerm,
}

impl PaperFeedforward {
    /// The paper's feedforward (corrected $G$) for `model` (projected to parallel tracks if
    /// needed).
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`] if the projected model fails validation.
    pub fn new(model: &ChainModel) -> Result<Self, SimulationError> {
        Self::with_gravity(model, GravityTerm::Corrected)
    }

    /// As [`PaperFeedforward::new`] with the chosen gravity vector $G$ of eq. (11).
    ///
    /// # Errors
    /// As [`PaperFeedforward::new`].
    pub fn with_gravity(model: &ChainModel, gravity: GravityTerm) -> Result<Self, SimulationError> {
        Ok(Self {
            model: parallel_projection(model)?,
            gravity,
        })
    }

    /// The parallel chain model used.
    #[must_use]
    pub fn model(&self) -> &ChainModel {
        &self.model
    }
}

/// `model` with every track vector replaced by the mean track vector (a
/// [`TrackLayout::Parallel`] model); `model` itself if it is already parallel.
///
/// # Errors
/// [`SimulationError::InvalidConfig`] if the result fails validation (e.g. opposite track vectors
/// that cancel).
pub fn parallel_projection(model: &ChainModel) -> Result<ChainModel, SimulationError> {
    if model.layout() == TrackLayout::Parallel {
        return Ok(model.clone());
    }
    let mean = model.chains().iter().map(|c| c.c).sum::<Vec3>() / 3.0;
    let chains = model.chains().map(|c| Chain { c: mean, ..c });
    ChainModel::new(
        TrackLayout::Parallel,
        chains,
        *model.masses(),
        model.gravity(),
        model.assembly(),
    )
    .map_err(|e| SimulationError::config("feedforward", e.to_string()))
}

impl Feedforward for PaperFeedforward {
    fn force(
        &mut self,
        _reference: &JointReference,
        tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError> {
        Ok(dynamics::paper::inverse_tcp_with(
            &self.model,
            &tcp.x,
            &tcp.xd,
            &tcp.xdd,
            self.gravity,
        )?)
    }
}

/// The non-parallel point-mass model (each cart on its own track (track vector $c_i$), constant plate
/// orientation) evaluated on the TCP reference.
#[derive(Clone, Debug, PartialEq)]
pub struct NonparallelFeedforward(pub ChainModel);

impl Feedforward for NonparallelFeedforward {
    fn force(
        &mut self,
        _reference: &JointReference,
        tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError> {
        Ok(dynamics::nonparallel::inverse_tcp(
            &self.0, &tcp.x, &tcp.xd, &tcp.xdd,
        )?)
    }
}

/// The general model's exact inverse dynamics $\tau = M\ddot q + h - Q_g$ evaluated on the cart
/// reference, with the plate pose from its forward kinematics at $q_{ref}$ (warm-started from
/// the previous call, or from the reference's pose).
#[derive(Clone, Debug)]
pub struct GeneralFeedforward {
    robot: Robot,
    workspace: Workspace,
}

impl GeneralFeedforward {
    /// The general-model feedforward of `robot`.
    #[must_use]
    pub fn new(robot: Robot) -> Self {
        Self {
            robot,
            workspace: Workspace::default(),
        }
    }

    /// The robot the controller believes in.
    #[must_use]
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
}

impl Feedforward for GeneralFeedforward {
    fn force(
        &mut self,
        reference: &JointReference,
        _tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError> {
        if self.workspace.start().is_none()
            && let Some(pose) = &reference.pose
        {
            self.workspace.start_at(&reference.q, pose);
        }
        let state = general::forward(&self.robot, &reference.q, &mut self.workspace)?;
        let motion = state.motion(&self.robot, &reference.qd)?;
        Ok(dynamics::general::inverse(
            &self.robot,
            &motion,
            &reference.qdd,
        )?)
    }
}

/// A feedforward plus the friction and force offsets of a robot file's `[friction]` on the
/// reference velocity: $\tau_{ff} + b\dot q_{ref} + F_c\tanh(\dot q_{ref}/v_s) + f_0$, e.g.
/// with identified friction ([`crate::identification`]).
pub struct WithFriction {
    /// The feedforward without friction.
    pub inner: Box<dyn Feedforward>,
    /// The friction it adds.
    pub friction: crate::robot::FrictionParams,
}

impl Feedforward for WithFriction {
    fn force(
        &mut self,
        reference: &JointReference,
        tcp: &TrajectorySample,
    ) -> Result<Vec3, SimulationError> {
        let f = dynamics::Friction::from(&self.friction).force(&reference.qd);
        Ok(self.inner.force(reference, tcp)? + f + Vec3::from(self.friction.offset))
    }
}
