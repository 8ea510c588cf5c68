//! Feedforward: the inverse dynamic model evaluated on the reference
//! [Dressler2007, Sec. III-B, Fig. 6].

use super::error::SimulationError;
use super::reference::JointReference;
use super::trajectory::TrajectorySample;
use crate::math::Vec3;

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
