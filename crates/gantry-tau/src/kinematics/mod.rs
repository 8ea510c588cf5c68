//! Kinematics of the three models of the same robot.
//!
//! - [`chain`]: closed-form inverse and forward kinematics of the per-chain models (parallel
//!   tracks, eqs. (1)–(2); non-parallel tracks, eq. (3)), all branches;
//! - [`batch`]: the closed-form IK and FK of many poses at once (SIMD), with a status per pose;
//! - [`chain_diff`]: their Jacobians $J^{-1}$ (eq. (12)), $J$ (eq. (14)) and acceleration map
//!   (eq. (13));
//! - [`closure`]: the general model's six closure equations (Sec. II-D): link vectors, the
//!   closure matrix $A$, the track matrix $B$, the factorisation of $A$ and its conditioning;
//! - [`state`]: [`GeneralState`] (a consistent configuration), [`Motion`] (with velocities) and
//!   the caller's [`Workspace`] (warm start, pivot orders);
//! - [`general`]: forward and inverse kinematics of the general model by Newton's method on
//!   the closures, on the configured or any IK branch;
//! - [`general_diff`]: velocity and acceleration maps of the general model;
//! - [`conditioning`]: singularity measures.
//!
//! [`crate::model::Model`] puts the three behind one selector for callers that pick a model at
//! run time.

pub mod batch;
pub mod chain;
pub mod chain_diff;
pub mod closure;
pub mod conditioning;
pub mod general;
pub mod general_diff;
pub(crate) mod lu6;
pub mod state;

pub use state::{GeneralState, Motion, Workspace};

use crate::error::KinematicsError;
use crate::math::{Rot3, Vec3};

/// A TCP position with the plate orientation that goes with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TcpPose {
    /// TCP position, world frame, m.
    pub tcp: Vec3,
    /// Plate orientation, `world_from_plate` (identity for the per-chain models).
    pub rotation: Rot3,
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
