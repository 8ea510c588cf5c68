//! The least squares under the physical-consistency constraints.

use super::options::Consistency;
use crate::identification::base::BaseParameters;
use crate::identification::bounded;
use crate::identification::error::IdentificationError;
use crate::identification::parameters::Parameter;
use nalgebra::{DMatrix, DVector};

/// The linear constraints $c^T\theta \le d$ of `consistency`, each with its description.
fn constraints(parameters: &[Parameter], c: &Consistency) -> Vec<(Vec<f64>, f64, String)> {
    let p = parameters.len();
    let unit = |j: usize, s: f64| {
        let mut v = vec![0.0; p];
        v[j] = s;
        v
    };
    let mut out = Vec::new();
    let plate = parameters.iter().position(|x| *x == Parameter::PlateMass);
    for (j, par) in parameters.iter().enumerate() {
        if par.is_mass() {
            out.push((
                unit(j, -1.0),
                -c.min_mass,
                format!("{} >= {} kg", par.name(), c.min_mass),
            ));
        }
        if c.nonnegative_friction && matches!(par, Parameter::Viscous(_) | Parameter::Coulomb(_)) {
            out.push((unit(j, -1.0), 0.0, format!("{} >= 0", par.name())));
        }
        if let (Parameter::PlateFirstMoment(_), Some(mp)) = (par, plate) {
            for s in [1.0, -1.0] {
                let mut v = unit(j, s);
                v[mp] = -c.max_com;
                let side = if s > 0.0 { "<=" } else { ">=" };
                let bound = if s > 0.0 { "" } else { "-" };
                out.push((
                    v,
                    0.0,
                    format!("{} {side} {bound}{} m * m_p", par.name(), c.max_com),
                ));
            }
        }
    }
    out
}

/// The weighted base least squares $W_1\beta \approx y$ and what maps β back to θ.
pub(super) struct Problem<'a> {
    pub(super) base: &'a BaseParameters,
    pub(super) parameters: &'a [Parameter],
    pub(super) theta_prior: &'a [f64],
    pub(super) w1: &'a DMatrix<f64>,
    pub(super) y: &'a DVector<f64>,
    pub(super) prior: &'a [f64],
}

/// The least squares in β under the consistency constraints (mapped from θ to β through
/// $\theta = \theta(\beta)$, affine), from the prior's β.
pub(super) fn constrained(
    problem: &Problem,
    unconstrained: &[f64],
    consistency: &Consistency,
) -> Result<(Vec<f64>, Vec<String>), IdentificationError> {
    let Problem {
        base,
        parameters,
        theta_prior,
        w1,
        y,
        prior,
    } = *problem;
    let r = base.rank();
    let theta0 = base.parameters(&vec![0.0; r], theta_prior);
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    let mut names = Vec::new();
    for (c, d, what) in constraints(parameters, consistency) {
        let cb: Vec<f64> = base.independent.iter().map(|&j| c[j]).collect();
        let offset: f64 = c.iter().zip(&theta0).map(|(a, b)| a * b).sum();
        if cb.iter().all(|v| *v == 0.0) {
            continue;
        }
        let at_prior: f64 = cb.iter().zip(prior).map(|(a, b)| a * b).sum::<f64>() + offset;
        if at_prior > d + 1e-9 * (1.0 + d.abs()) {
            return Err(IdentificationError::invalid(
                "consistency",
                format!("the prior robot violates `{what}`: it cannot start the constrained fit"),
            ));
        }
        rows.push(cb);
        rhs.push(d - offset);
        names.push(what);
    }
    if rows.is_empty() {
        return Ok((unconstrained.to_vec(), Vec::new()));
    }
    let cmat = DMatrix::from_fn(rows.len(), r, |i, j| rows[i][j]);
    let h = w1.transpose() * w1;
    let g = w1.transpose() * y;
    let sol = bounded::solve(
        &h,
        &g,
        &cmat,
        &DVector::from_vec(rhs),
        &DVector::from_column_slice(prior),
    );
    if !sol.converged {
        return Err(IdentificationError::invalid(
            "consistency",
            format!(
                "the constrained fit did not converge in {} iterations",
                sol.iterations
            ),
        ));
    }
    Ok((
        sol.x.iter().copied().collect(),
        sol.active.iter().map(|&i| names[i].clone()).collect(),
    ))
}

/// Moves the parameters that miss a bound of `consistency` (a mass ≥ its minimum, friction
/// ≥ 0) by round-off only (the constrained β holds the bounds to round-off; the map back to θ
/// adds its own: −2e-19 N of Coulomb friction seen on the linear delta) onto the bound, so that
/// the identified robot file is valid.
pub(super) fn snap_to_bounds(
    parameters: &[Parameter],
    consistency: &Consistency,
    theta: &mut [f64],
) {
    for (par, value) in parameters.iter().zip(theta.iter_mut()) {
        let bound = if par.is_mass() {
            consistency.min_mass
        } else if consistency.nonnegative_friction
            && matches!(par, Parameter::Viscous(_) | Parameter::Coulomb(_))
        {
            0.0
        } else {
            continue;
        };
        if *value < bound && *value >= bound - 1e-9 * (1.0 + bound.abs()) {
            *value = bound;
        }
    }
}
