//! The estimation from exact states ([`estimate_from_states`]): the noise-free check of the
//! regression.

use super::checks::{check_values, weights};
use super::input::{MAX_FORCE, MAX_STATE, StateSamples};
use super::options::EstimationOptions;
use super::result::Identification;
use super::solve::{Equations, solve};
use crate::identification::error::IdentificationError;
use crate::identification::guard::CartMotion;
use crate::identification::regressor::Regressor;
use crate::kinematics::{Workspace, general};
use nalgebra::{DMatrix, DVector};

/// Estimates the base parameters from exact states (see the module documentation).
///
/// # Errors
/// [`IdentificationError::Invalid`] for mismatched lengths, a value that is not finite or
/// beyond [`MAX_STATE`] ([`MAX_FORCE`] for τ; named by its sample and component, e.g.
/// `samples.qdd[12][0]`), or invalid options;
/// [`IdentificationError::StateKinematics`] at an unreachable sample;
/// [`IdentificationError::NoExcitation`]; [`IdentificationError::NotFinite`].
pub fn estimate_from_states(
    regressor: &Regressor,
    samples: &StateSamples,
    options: &EstimationOptions,
) -> Result<Identification, IdentificationError> {
    let n = samples.q.len();
    if samples.qd.len() != n || samples.qdd.len() != n || samples.tau.len() != n {
        return Err(IdentificationError::invalid(
            "samples",
            "q, qd, qdd and tau need the same length",
        ));
    }
    check_values("samples.q", &samples.q, MAX_STATE, "m")?;
    check_values("samples.qd", &samples.qd, MAX_STATE, "m/s")?;
    check_values("samples.qdd", &samples.qdd, MAX_STATE, "m/s²")?;
    check_values("samples.tau", &samples.tau, MAX_FORCE, "N")?;
    options.validate()?;
    let p = regressor.parameters().len();
    let robot = regressor.prior();
    let mut ws = Workspace::default();
    let mut rows = vec![0.0; 3 * p];
    let mut w = DMatrix::zeros(3 * n, p);
    let mut y = DVector::zeros(3 * n);
    let weights = weights(options)?;
    for k in 0..n {
        let (q, qd, qdd) = (&samples.q[k], &samples.qd[k], &samples.qdd[k]);
        let state = general::forward(robot, q, &mut ws)
            .map_err(|reason| IdentificationError::StateKinematics { index: k, reason })?;
        let motion = state
            .motion(robot, qd)
            .map_err(|reason| IdentificationError::StateKinematics { index: k, reason })?;
        let known = regressor.fill(&motion, qdd, &mut rows);
        for i in 0..3 {
            for j in 0..p {
                w[(3 * k + i, j)] = rows[i * p + j] * weights[i];
            }
            y[3 * k + i] = (samples.tau[k][i] - known[i]) * weights[i];
        }
    }
    let data = Equations {
        w: &w,
        y: &y,
        decimation: 1,
        rate: 0.0,
        positions: &samples.q,
        motion: CartMotion::of(&samples.q, &samples.qd),
    };
    solve(regressor, &data, options)
}
