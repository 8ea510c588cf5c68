//! Kinematics of the three models of the same robot.
//!
//! - [`chain`]: closed-form inverse and forward kinematics of the per-chain models (parallel
//!   tracks, eqs. (1)–(2); non-parallel tracks, eq. (3)), all branches;
//! - [`chain_diff`]: their Jacobians $J^{-1}$ (eq. (12)), $J$ (eq. (14)) and acceleration map
//!   (eq. (13));
//! - [`general`]: the general model (Sec. II-D): forward and inverse kinematics by Newton's
//!   method on the six closure equations;
//! - [`general_diff`]: velocity and acceleration maps of the general model;
//! - [`conditioning`]: singularity measures.
//!
//! [`Kinematics`] puts the three behind one interface for callers that pick a model at run time.

pub mod chain;
pub mod chain_diff;
pub mod conditioning;
pub mod general;
pub mod general_diff;
pub(crate) mod lu6;

use crate::error::KinematicsError;
use crate::math::{Mat3, Rot3, Vec3};
use crate::robot::{ChainModel, Robot};

/// A TCP position with the plate orientation that goes with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TcpPose {
    /// TCP position, world frame, m.
    pub tcp: Vec3,
    /// Plate orientation, `world_from_plate` (identity for the per-chain models).
    pub rotation: Rot3,
}

/// One interface over the per-chain models and the general model.
pub trait Kinematics {
    /// Inverse kinematics of the configured branch: cart positions $q$ (m) for a TCP position.
    ///
    /// # Errors
    /// Unreachable poses, out-of-stroke carts, non-finite input, solver failure.
    fn inverse(&self, tcp: &Vec3) -> Result<Vec3, KinematicsError>;
    /// Forward kinematics of the configured solution: TCP pose for cart positions $q$ (m).
    ///
    /// # Errors
    /// No assembly, out-of-stroke carts, non-finite input, solver failure.
    fn forward(&self, q: &Vec3) -> Result<TcpPose, KinematicsError>;
    /// $J = \partial x_{TCP} / \partial q$ at cart positions `q` (eq. (14) for the chain models).
    ///
    /// # Errors
    /// Serial or parallel singularity, plus the errors of [`Kinematics::forward`].
    fn jacobian(&self, q: &Vec3) -> Result<Mat3, KinematicsError>;
}

impl Kinematics for ChainModel {
    fn inverse(&self, tcp: &Vec3) -> Result<Vec3, KinematicsError> {
        chain::inverse(self, tcp)
    }
    fn forward(&self, q: &Vec3) -> Result<TcpPose, KinematicsError> {
        Ok(TcpPose {
            tcp: chain::forward(self, q)?,
            rotation: Rot3::identity(),
        })
    }
    fn jacobian(&self, q: &Vec3) -> Result<Mat3, KinematicsError> {
        let x = chain::forward(self, q)?;
        chain_diff::jacobian(self, &x, q)
    }
}

impl Kinematics for Robot {
    fn inverse(&self, tcp: &Vec3) -> Result<Vec3, KinematicsError> {
        Ok(general::inverse(self, tcp, None, &general::NewtonOptions::default())?.q)
    }
    fn forward(&self, q: &Vec3) -> Result<TcpPose, KinematicsError> {
        let s = general::forward(self, q, None, &general::NewtonOptions::default())?;
        Ok(TcpPose {
            tcp: s.pose.tcp(self),
            rotation: s.pose.rotation,
        })
    }
    fn jacobian(&self, q: &Vec3) -> Result<Mat3, KinematicsError> {
        let s = general::forward(self, q, None, &general::NewtonOptions::default())?;
        general_diff::tcp_jacobian(self, q, &s.pose)
    }
}

/// Checks that every component of `v` is finite.
#[inline]
pub(crate) fn check_finite(v: &Vec3, what: &'static str) -> Result<(), KinematicsError> {
    if crate::math::finite_values(v.as_slice()) {
        Ok(())
    } else {
        Err(KinematicsError::NonFinite { what })
    }
}

/// Checks that every component of a computed result is finite; an overflow (inputs so large
/// that the result is not representable) is reported as [`KinematicsError::NonFinite`] naming
/// the input `what`.
#[inline]
pub(crate) fn check_result<const R: usize, const C: usize>(
    m: &nalgebra::SMatrix<f64, R, C>,
    what: &'static str,
) -> Result<(), KinematicsError> {
    if crate::math::finite_values(m.as_slice()) {
        Ok(())
    } else {
        Err(KinematicsError::NonFinite { what })
    }
}

/// Checks `q[i]` against `strokes[i]` (a NaN is out of stroke).
#[inline]
pub(crate) fn check_stroke(q: &Vec3, strokes: [[f64; 2]; 3]) -> Result<(), KinematicsError> {
    for i in 0..3 {
        let [min, max] = strokes[i];
        if !(q[i] >= min && q[i] <= max) {
            return Err(KinematicsError::OutOfStroke {
                chain: i + 1,
                q: q[i],
                min,
                max,
            });
        }
    }
    Ok(())
}
