//! The weighted least squares of the base parameters and the σ's of the estimate.

use super::checks::{finite, weights};
use super::constrained::{Problem, constrained, snap_to_bounds};
use super::options::EstimationOptions;
use super::result::{Identification, ROUND_OFF, SigmaSource};
use crate::identification::base::{Factored, back_substitute, factor};
use crate::identification::error::IdentificationError;
use crate::identification::guard::{self, CartMotion};
use crate::identification::parameters::PhysicalParameters;
use crate::identification::regressor::Regressor;
use crate::math::Vec3;
use nalgebra::{DMatrix, DVector};

/// The stacked weighted equations $W\theta = y$ and what the result reports of them.
pub(super) struct Equations<'a> {
    pub(super) w: &'a DMatrix<f64>,
    pub(super) y: &'a DVector<f64>,
    /// Every how many log samples an equation was kept.
    pub(super) decimation: usize,
    /// The log's rate, Hz (0 for exact states).
    pub(super) rate: f64,
    /// The positions of the equations (for the structural rank).
    pub(super) positions: &'a [Vec3],
    /// The carts' motion.
    pub(super) motion: CartMotion,
}

/// Steps 6–8 on the stacked weighted equations, and the guard.
pub(super) fn solve(
    regressor: &Regressor,
    data: &Equations,
    options: &EstimationOptions,
) -> Result<Identification, IdentificationError> {
    let (w, y) = (data.w, data.y);
    let parameters = regressor.parameters().to_vec();
    let Factored {
        base,
        r11,
        qty,
        norms,
    } = factor(w, Some(y), &options.base)?;
    let r = base.rank();
    if r == 0 {
        return Err(IdentificationError::NoExcitation);
    }
    let rows = w.nrows();
    // β for unit-norm columns, then in the parameters' units (base parameter i belongs to
    // the i-th pivot).
    let z = back_substitute(&r11, &DMatrix::from_column_slice(r, 1, &qty));
    let beta: Vec<f64> = (0..r).map(|i| z[(i, 0)] / norms[i]).collect();
    let w1_raw = DMatrix::from_fn(rows, r, |i, c| w[(i, base.independent[c])]);
    // Covariance: (W₁ᵀW₁)⁻¹ = D⁻¹ R₁₁⁻¹R₁₁⁻ᵀ D⁻¹, times the noise factor.
    let rinv = back_substitute(&r11, &DMatrix::identity(r, r));
    let cov_n = &rinv * rinv.transpose();
    let residual = y - &w1_raw * DVector::from_column_slice(&beta);
    let (factor, sigma_source) = noise_factor(&residual, y, r, data.decimation, options);
    let sigma: Vec<f64> = (0..r)
        .map(|i| (cov_n[(i, i)] * factor).sqrt() / norms[i])
        .collect();
    finite("estimate", &beta)?;
    finite("sigma", &sigma)?;
    // R₁₁ of unit-norm columns with finite β: finite, so its SVD terminates.
    finite("r11", r11.as_slice())?;
    let sv = r11.singular_values();
    let condition_number = sv.max() / sv.min();
    finite("condition_number", &[condition_number])?;
    let weights = weights(options)?;
    let mut residual_rms = [0.0; 3];
    for i in 0..3 {
        let (s, count) = residual
            .iter()
            .skip(i)
            .step_by(3)
            .fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
        residual_rms[i] = (s / count.max(1) as f64).sqrt() / weights[i];
    }
    finite("residual_rms", &residual_rms)?;
    let theta_prior = regressor.parameters_of(&PhysicalParameters::of(regressor.prior()));
    let prior = base.of(&theta_prior);
    let (estimate, active_constraints) = match &options.consistency {
        None => (beta.clone(), Vec::new()),
        Some(c) => {
            let problem = Problem {
                base: &base,
                parameters: &parameters,
                theta_prior: &theta_prior,
                w1: &w1_raw,
                y,
                prior: &prior,
            };
            constrained(&problem, &beta, c)?
        }
    };
    finite("estimate", &estimate)?;
    let mut theta = base.parameters(&estimate, &theta_prior);
    if let Some(c) = &options.consistency {
        snap_to_bounds(&parameters, c, &mut theta);
    }
    finite("theta", &theta)?;
    let physical = regressor.physical(&theta)?;
    let structural = guard::structural_base(regressor, data.positions, &options.base)?;
    let unidentifiable = guard::check(regressor, &base, &structural, data.motion);
    Ok(Identification {
        parameters,
        base,
        estimate,
        unconstrained: beta,
        sigma,
        sigma_source,
        prior,
        theta,
        physical,
        condition_number,
        equations: rows,
        residual_rms,
        decimation: data.decimation,
        rate: data.rate,
        active_constraints,
        structural_rank: structural.rank(),
        unidentifiable,
    })
}

/// The factor of the covariance of the unit-norm estimate (step 7) and where it comes from:
/// $1/(sD)$ for a known noise; else the residual's variance per degree of freedom, floored at
/// ([`ROUND_OFF`] × the RMS of `y`)² ([`SigmaSource::RoundOff`]).
fn noise_factor(
    residual: &DVector<f64>,
    y: &DVector<f64>,
    rank: usize,
    decimation: usize,
    options: &EstimationOptions,
) -> (f64, SigmaSource) {
    if options.force_noise.is_some() {
        return (1.0 / decimation as f64, SigmaSource::ForceNoise);
    }
    let rows = residual.len();
    let variance = residual.norm_squared() / (rows.saturating_sub(rank).max(1)) as f64;
    let floor = (ROUND_OFF * y.norm() / (rows.max(1) as f64).sqrt()).powi(2);
    if variance > floor {
        (variance, SigmaSource::Residual)
    } else {
        // y = 0 exactly leaves no scale at all: the round-off of unit forces.
        (floor.max(ROUND_OFF * ROUND_OFF), SigmaSource::RoundOff)
    }
}
