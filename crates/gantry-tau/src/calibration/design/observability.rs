//! The observability of a pose set: its normal matrix restricted to the identifiable subspace.

use super::error::DesignError;
use super::options::DesignOptions;
use super::result::Observability;
use crate::calibration::general_identify::subspace_of_normal;
use crate::calibration::general_jacobian::identification_jacobian;
use crate::calibration::general_params::PriorSigmas;
use crate::math::Vec3;
use crate::robot::Robot;
use nalgebra::DMatrix;

/// $J^TJ$ of `jacobian`, or [`DesignError::InvalidJacobian`] when it is empty or not finite
/// (no eigen-solver is asked to work on it then).
fn normal_of(jacobian: &DMatrix<f64>, m: usize) -> Result<DMatrix<f64>, DesignError> {
    let invalid = DesignError::InvalidJacobian {
        rows: jacobian.nrows(),
        rows_per_pose: m,
    };
    if jacobian.ncols() == 0 || !crate::math::finite_values(jacobian.as_slice()) {
        return Err(invalid);
    }
    let jtj = jacobian.tr_mul(jacobian);
    if crate::math::finite_values(jtj.as_slice()) {
        Ok(jtj)
    } else {
        Err(invalid)
    }
}

/// The identifiable subspace $V_r$ of the rows of `jacobian`.
pub(super) fn subspace(
    jacobian: &DMatrix<f64>,
    m: usize,
    tolerance: f64,
) -> Result<DMatrix<f64>, DesignError> {
    Ok(subspace_of_normal(&normal_of(jacobian, m)?, tolerance).basis)
}

/// The indices of a set of $N$ poses whose scaled Jacobian rows are `jacobian`, in the subspace
/// `basis` ($V_r$, parameters × $r$).
///
/// # Errors
/// [`DesignError::BasisShape`] when `basis` has not as many rows as `jacobian` has columns,
/// no column, or a non-finite entry; [`DesignError::InvalidJacobian`] when `jacobian` is empty
/// or not finite (or its products overflow).
pub fn observability(
    jacobian: &DMatrix<f64>,
    basis: &DMatrix<f64>,
    poses: usize,
) -> Result<Observability, DesignError> {
    let r = basis.ncols();
    if basis.nrows() != jacobian.ncols() || r == 0 || !crate::math::finite_values(basis.as_slice())
    {
        return Err(DesignError::BasisShape {
            columns: jacobian.ncols(),
            basis_rows: basis.nrows(),
            basis_cols: r,
        });
    }
    let invalid = DesignError::InvalidJacobian {
        rows: jacobian.nrows(),
        rows_per_pose: 0,
    };
    if jacobian.nrows() == 0 || !crate::math::finite_values(jacobian.as_slice()) {
        return Err(invalid);
    }
    let reduced = jacobian * basis;
    let normal = reduced.tr_mul(&reduced);
    if !crate::math::finite_values(normal.as_slice()) {
        return Err(invalid);
    }
    let s = crate::calibration::symmetric::singular_values_of_normal(&normal);
    // A normal matrix whose eigenvalues span more than the floating-point range (columns
    // scaled by 10³⁰ against 10⁻³) gives singular values of inf or NaN: no measure exists.
    if s.iter().any(|v| !v.is_finite() || *v < 0.0) {
        return Err(invalid);
    }
    let (top, bottom) = (
        s.first().copied().unwrap_or(0.0),
        s.last().copied().unwrap_or(0.0),
    );
    let log_det = 2.0 * s.iter().map(|v| v.ln()).sum::<f64>();
    Ok(Observability {
        poses,
        rank: r,
        o1: (log_det / (2.0 * r as f64)).exp() / (poses.max(1) as f64).sqrt(),
        o2_condition_number: if bottom > 0.0 {
            top / bottom
        } else {
            f64::INFINITY
        },
        o3_min_singular_value: bottom,
        o4_noise_amplification: if top > 0.0 {
            bottom * bottom / top
        } else {
            0.0
        },
        log_det,
    })
}

/// The observability indices of the poses `q` of `robot`'s general model (TCP positions, prior
/// σ's `priors`), in the identifiable subspace of `reference_q` (the candidate set the indices
/// are compared within; pass `q` itself to judge a set on its own).
///
/// # Errors
/// [`DesignError::InvalidOption`] for options or prior σ's out of their ranges;
/// [`DesignError::Jacobian`] when a pose's forward kinematics fails; as [`observability`].
pub fn general_observability(
    robot: &Robot,
    q: &[Vec3],
    reference_q: &[Vec3],
    priors: &PriorSigmas,
    options: &DesignOptions,
) -> Result<Observability, DesignError> {
    options.validate()?;
    check_priors(priors)?;
    let reference = identification_jacobian(robot, reference_q, priors)?;
    let basis = subspace(&reference, 3, options.rank_tolerance)?;
    if basis.ncols() == 0 {
        return Err(DesignError::NothingIdentifiable);
    }
    let j = identification_jacobian(robot, q, priors)?;
    observability(&j, &basis, q.len())
}

/// [`PriorSigmas::validate`] as a [`DesignError::InvalidOption`].
pub(super) fn check_priors(priors: &PriorSigmas) -> Result<(), DesignError> {
    priors.validate().map_err(|e| DesignError::InvalidOption {
        option: "priors",
        reason: e.to_string(),
    })
}
