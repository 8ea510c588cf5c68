//! Errors of the dynamics layer.

use thiserror::Error;

use crate::error::KinematicsError;

/// Why a dynamic computation has no (finite, unique) answer.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The kinematics underneath failed (unreachable pose, singularity, FK not converged, …).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The joint-space mass matrix is not (numerically) symmetric positive definite, so the
    /// forward dynamics has no unique answer (happens only at or near singular configurations).
    #[error("mass matrix is singular or not positive definite (determinant {determinant:.3e})")]
    SingularMassMatrix {
        /// $\det M$, kg³ (or kg³ m⁻⁶ scaled by the track scales).
        determinant: f64,
    },
    /// An input or a result is NaN or infinite.
    #[error("`{what}` is not finite")]
    NonFinite {
        /// Which input or result.
        what: &'static str,
    },
    /// The paper's model [`crate::dynamics::paper`] needs a chain model with
    /// [`crate::robot::TrackLayout::Parallel`]; use [`crate::dynamics::nonparallel`] otherwise.
    #[error(
        "the paper's dynamic model needs parallel tracks (a TrackLayout::Parallel chain model)"
    )]
    NotParallel,
}

/// `Ok` when every component of `v` is finite, else [`DynamicsError::NonFinite`].
#[inline]
pub(crate) fn check_finite<const N: usize>(
    v: &crate::math::VecN<N>,
    what: &'static str,
) -> Result<(), DynamicsError> {
    if crate::math::all_finite(v) {
        Ok(())
    } else {
        Err(DynamicsError::NonFinite { what })
    }
}
