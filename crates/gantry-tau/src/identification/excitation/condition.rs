//! The condition number of the regressor along a trajectory and the peaks that bound it.

use super::options::MAX_SAMPLES_PER_PERIOD;
use crate::dynamics::general as dynamics;
use crate::identification::base::{column_norm, first_non_finite, qr_pivoted};
use crate::identification::error::IdentificationError;
use crate::identification::parameters::ParameterSet;
use crate::identification::regressor::Regressor;
use crate::kinematics::{Workspace, general as kinematics};
use crate::robot::Robot;
use crate::simulation::reference::{CheckOptions, general_reference};
use crate::simulation::trajectory::Trajectory;
use nalgebra::DMatrix;

/// $|\dot q|_\infty$, $|\ddot q|_\infty$ and the prior's $|\tau|_\infty$ of one sample of
/// `trajectory` at `t` (s), and its regressor rows into `fill` (when given); `None` when the
/// sample fails the trajectory check.
fn sample_at(
    prior: &Robot,
    trajectory: &dyn Trajectory,
    t: f64,
    ws: &mut Workspace,
    check: &CheckOptions,
    fill: Option<(&Regressor, &mut [f64])>,
) -> Option<[f64; 3]> {
    let s = trajectory.at(t);
    let r = general_reference(prior, &s, ws, check).ok()?;
    let state = kinematics::inverse(prior, &s.x, ws).ok()?;
    let motion = state.motion(prior, &r.qd).ok()?;
    let tau = dynamics::inverse(prior, &motion, &r.qdd).ok()?;
    if let Some((regressor, rows)) = fill {
        regressor.fill(&motion, &r.qdd, rows);
    }
    Some([r.qd.amax(), r.qdd.amax(), tau.amax()])
}

/// The peaks of $|\dot q|$, $|\ddot q|$ and the prior's $|\tau|$ over the samples of
/// `trajectory` at `times` (s), without a regressor; `None` when a sample fails the trajectory
/// check.
pub(super) fn peaks(
    prior: &Robot,
    trajectory: &dyn Trajectory,
    times: impl Iterator<Item = f64>,
    check: &CheckOptions,
) -> Option<[f64; 3]> {
    let mut ws = Workspace::default();
    let mut peaks = [0.0_f64; 3];
    for t in times {
        let p = sample_at(prior, trajectory, t, &mut ws, check, None)?;
        for (a, b) in peaks.iter_mut().zip(p) {
            *a = a.max(b);
        }
    }
    Some(peaks)
}

/// Column-normalised condition number of the regressor of `set` on `prior` stacked over the
/// samples of `trajectory` at `times` (s); also the peaks of $|\dot q|$, $|\ddot q|$ and the
/// prior's $|\tau|$. `None` when a sample fails the trajectory check or its regressor is not
/// finite.
pub(super) fn evaluate(
    prior: &Robot,
    regressor: &Regressor,
    trajectory: &dyn Trajectory,
    times: &[f64],
    check: &CheckOptions,
) -> Option<(f64, [f64; 3])> {
    let p = regressor.parameters().len();
    let mut w = DMatrix::zeros(3 * times.len(), p);
    let mut rows = vec![0.0; 3 * p];
    let mut ws = Workspace::default();
    let mut peaks = [0.0_f64; 3];
    for (k, &t) in times.iter().enumerate() {
        let at = sample_at(
            prior,
            trajectory,
            t,
            &mut ws,
            check,
            Some((regressor, &mut rows)),
        )?;
        for (a, b) in peaks.iter_mut().zip(at) {
            *a = a.max(b);
        }
        for i in 0..3 {
            for j in 0..p {
                w[(3 * k + i, j)] = rows[i * p + j];
            }
        }
    }
    Some((condition_number(&w).ok()?, peaks))
}

/// Condition number of `w` with its columns scaled to unit norm (zero columns left out),
/// $\sigma_{max}/\sigma_{min}$ of $R$ of its pivoted QR; infinite when the scaled columns are
/// dependent (or `w` has no non-zero column).
///
/// # Errors
/// [`IdentificationError::Invalid`] naming the first non-finite entry of `w` (the SVD would
/// not terminate on it).
pub fn condition_number(w: &DMatrix<f64>) -> Result<f64, IdentificationError> {
    if let Some((i, j)) = first_non_finite(w) {
        return Err(IdentificationError::invalid(
            format!("w[({i}, {j})]"),
            format!("must be finite (got {})", w[(i, j)]),
        ));
    }
    let n = w.nrows();
    let norms: Vec<(usize, f64)> = (0..w.ncols())
        .map(|j| (j, column_norm(w, j)))
        .filter(|&(_, norm)| norm > 0.0)
        .collect();
    if norms.is_empty() {
        return Ok(f64::INFINITY);
    }
    let mut a = DMatrix::from_fn(n, norms.len(), |i, c| w[(i, norms[c].0)] / norms[c].1);
    let (r, _) = qr_pivoted(&mut a, None);
    let sv = r.singular_values();
    Ok(if sv.min() > 0.0 {
        sv.max() / sv.min()
    } else {
        f64::INFINITY
    })
}

/// The column-normalised condition number of the regressor of `set` on `prior` over one
/// period `period` (s) of `trajectory`, sampled `samples` times, skipping `skip` seconds at
/// the start (a fade-in). For comparing trajectories, e.g. an excitation with the helix.
///
/// # Errors
/// [`IdentificationError::Invalid`] for `samples` not in 1..=[`MAX_SAMPLES_PER_PERIOD`], `skip`
/// not finite and ≥ 0, `period` not finite and > 0, or when a sample fails the trajectory
/// check.
pub fn trajectory_condition_number(
    prior: &Robot,
    set: ParameterSet,
    trajectory: &dyn Trajectory,
    skip: f64,
    period: f64,
    samples: usize,
) -> Result<f64, IdentificationError> {
    if !(1..=MAX_SAMPLES_PER_PERIOD).contains(&samples) {
        return Err(IdentificationError::invalid(
            "samples",
            format!("must be in 1..={MAX_SAMPLES_PER_PERIOD} (got {samples})"),
        ));
    }
    if !(skip.is_finite() && skip >= 0.0 && period.is_finite() && period > 0.0) {
        return Err(IdentificationError::invalid(
            "period",
            format!("skip must be >= 0 s and period > 0 s (got {skip}, {period})"),
        ));
    }
    let regressor = Regressor::new(prior, set);
    let times: Vec<f64> = (0..samples)
        .map(|k| skip + period * k as f64 / samples as f64)
        .collect();
    evaluate(
        prior,
        &regressor,
        trajectory,
        &times,
        &CheckOptions::default(),
    )
    .map(|(c, _)| c)
    .ok_or_else(|| {
        IdentificationError::invalid("trajectory", "a sample fails the trajectory check")
    })
}
