//! The explicit alternative: fit the TCP residual of the forward kinematics over all chains at
//! once, $e_k = \mathrm{FK}(p, q_k) - x_k$ (3 residuals per pose).
//!
//! The Jacobian follows from the implicit function theorem: the closures
//! $f_i = |\Delta_i|^2 - L_i^2 = 0$, $\Delta_i = x - a_i - c_i q_i$, give
//! $\Delta_i^T dx = L_i\, dL_i + \Delta_i^T da_i + q_i \Delta_i^T dc_i$, so with
//! $A = [\Delta_1^T; \Delta_2^T; \Delta_3^T]$ and $w_i = A^{-1} e_i$:
//! $\partial x/\partial L_i = L_i w_i$, $\partial x/\partial a_i = w_i \Delta_i^T$,
//! $\partial x/\partial c_i = q_i w_i \Delta_i^T$ (i.e. $dx/dp = -A^{-1}\,\partial f/\partial p$
//! up to the factor 2 that cancels).
//!
//! Parameters: per chain $L_i, a_i$ and, for the non-parallel layout, the three components of
//! $c_i$ (track vectors: unit direction and scale); for the parallel layout the common $c$ stays fixed.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::data::Measurement;
use super::guard::{GuardCheck, GuardFailure, GuardLimits, pose_hint};
use super::identify::{Identifiability, analyse};
use super::lm::{LeastSquaresProblem, LmOptions, Termination, minimize};
use super::per_chain::{CalibrationError, sqrt_weights, validate_lm};
use crate::kinematics::chain;
use crate::math::{Mat3, Vec3};
use crate::robot::{Chain, ChainModel, TrackLayout};

/// The result of [`calibrate_explicit`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExplicitCalibration {
    /// The calibrated model (same layout as the initial model).
    pub model: ChainModel,
    /// Cost $\sum_k w_k |e_k|^2$, m².
    pub cost: f64,
    /// RMS TCP residual $\sqrt{\text{cost}/N}$, m.
    pub rms_tcp: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Identifiability of the joint fit.
    pub identifiability: Identifiability,
}

struct Explicit<'a> {
    data: &'a [Measurement],
    sw: Vec<f64>,
    template: &'a ChainModel,
    free_c: bool,
}

impl Explicit<'_> {
    fn per_chain(&self) -> usize {
        if self.free_c { 7 } else { 4 }
    }
    fn model(&self, p: &DVector<f64>) -> Option<ChainModel> {
        let k = self.per_chain();
        let chains = std::array::from_fn(|i| {
            let o = &self.template.chains()[i];
            let b = i * k;
            Chain {
                length: p[b],
                offset: Vec3::new(p[b + 1], p[b + 2], p[b + 3]),
                c: if self.free_c {
                    Vec3::new(p[b + 4], p[b + 5], p[b + 6])
                } else {
                    o.c
                },
                stroke: o.stroke,
            }
        });
        ChainModel::new(
            self.template.layout(),
            chains,
            *self.template.masses(),
            self.template.gravity(),
            self.template.assembly(),
        )
        .ok()
    }
}

impl LeastSquaresProblem for Explicit<'_> {
    fn num_params(&self) -> usize {
        3 * self.per_chain()
    }
    fn num_residuals(&self) -> usize {
        3 * self.data.len()
    }
    fn residuals(&self, p: &DVector<f64>, r: &mut DVector<f64>) -> bool {
        let Some(model) = self.model(p) else {
            return false;
        };
        for (k, m) in self.data.iter().enumerate() {
            let Ok(x) = chain::forward(&model, &m.q) else {
                return false;
            };
            let e = (x - m.tcp) * self.sw[k];
            r.fixed_rows_mut::<3>(3 * k).copy_from(&e);
        }
        true
    }
    fn jacobian(&self, p: &DVector<f64>, j: &mut DMatrix<f64>) -> bool {
        let Some(model) = self.model(p) else {
            return false;
        };
        let pc = self.per_chain();
        j.fill(0.0);
        for (k, m) in self.data.iter().enumerate() {
            let Ok(x) = chain::forward(&model, &m.q) else {
                return false;
            };
            let d = chain::link_vectors(&model, &x, &m.q);
            let a = Mat3::from_rows(&[d[0].transpose(), d[1].transpose(), d[2].transpose()]);
            let Some(ainv) = a.try_inverse() else {
                return false;
            };
            for i in 0..3 {
                let w = ainv.column(i) * self.sw[k];
                let b = i * pc;
                let ch = &model.chains()[i];
                for row in 0..3 {
                    let rr = 3 * k + row;
                    j[(rr, b)] = ch.length * w[row];
                    for c in 0..3 {
                        j[(rr, b + 1 + c)] = w[row] * d[i][c];
                        if self.free_c {
                            j[(rr, b + 4 + c)] = m.q[i] * w[row] * d[i][c];
                        }
                    }
                }
            }
        }
        true
    }
}

/// Calibrates all chains at once by the TCP residual of the forward kinematics, starting from
/// `initial` (measurement frame, e.g. the per-chain result). A parallel `initial` keeps its common
/// direction fixed; a non-parallel one has free $c_i$.
///
/// # Errors
/// [`CalibrationError::InvalidOption`] for solver options out of their ranges;
/// [`CalibrationError::TooFewMeasurements`] (fewer than 8),
/// [`CalibrationError::InvalidMeasurement`]; [`CalibrationError::Start`] when the forward
/// kinematics of `initial` has no solution at a pose (leave it out: e.g. the blunders of the
/// calibration that gave `initial`, [`super::OutlierReport::kept`]);
/// [`CalibrationError::Model`] if the result is not a
/// valid model; [`CalibrationError::NonFinite`] when the cost overflows;
/// [`CalibrationError::NotIdentifiable`] when a parameter is not identifiable (unbounded σ).
pub fn calibrate_explicit(
    data: &[Measurement],
    initial: &ChainModel,
    options: &LmOptions,
) -> Result<ExplicitCalibration, CalibrationError> {
    validate_lm(options, "lm")?;
    let sw = sqrt_weights(data, 8)?;
    // The solver cannot start where the initial model has no forward kinematics (its report
    // would be a cost of 0 at the start, "not finite"): name the first such pose.
    for (index, m) in data.iter().enumerate() {
        chain::forward(initial, &m.q)
            .map_err(|source| CalibrationError::Start { index, source })?;
    }
    let problem = Explicit {
        data,
        sw,
        template: initial,
        free_c: initial.layout() == TrackLayout::Nonparallel,
    };
    let mut p0 = Vec::with_capacity(problem.num_params());
    for ch in initial.chains() {
        p0.extend([ch.length, ch.offset.x, ch.offset.y, ch.offset.z]);
        if problem.free_c {
            p0.extend(ch.c.iter());
        }
    }
    let rep = minimize(&problem, &p0, options);
    let p = DVector::from_vec(rep.params.clone());
    let model = match problem.model(&p) {
        Some(m) => m,
        None => {
            // The final parameters are the best evaluated ones, so this only happens when even the
            // start was invalid; surface the validation error.
            let chains = initial.chains();
            ChainModel::new(
                initial.layout(),
                *chains,
                *initial.masses(),
                initial.gravity(),
                initial.assembly(),
            )?
        }
    };
    let names: Vec<String> = (1..=3)
        .flat_map(|i| {
            let mut v = vec![
                format!("L{i}"),
                format!("a{i}_x"),
                format!("a{i}_y"),
                format!("a{i}_z"),
            ];
            if problem.free_c {
                v.extend([format!("c{i}_x"), format!("c{i}_y"), format!("c{i}_z")]);
            }
            v
        })
        .collect();
    let mut j = DMatrix::zeros(problem.num_residuals(), problem.num_params());
    let identifiability = if problem.jacobian(&p, &mut j) {
        analyse(&j, rep.cost, names)
    } else {
        analyse(&DMatrix::zeros(1, 0), rep.cost, Vec::new())
    };
    if !rep.cost.is_finite() {
        return Err(CalibrationError::NonFinite);
    }
    if let Some((name, _)) = identifiability
        .names
        .iter()
        .zip(&identifiability.std_dev)
        .find(|(_, sd)| !sd.is_finite())
    {
        let x: Vec<Vec3> = data.iter().map(|m| m.tcp).collect();
        let q: Vec<Vec3> = data.iter().map(|m| m.q).collect();
        let strokes = initial.chains().map(|c| c.stroke[1] - c.stroke[0]);
        return Err(CalibrationError::NotIdentifiable(Box::new(GuardFailure {
            layout: initial.layout(),
            check: GuardCheck::Precision,
            parameter: name.clone(),
            value: f64::INFINITY,
            limit: GuardLimits::default().max_sigma_length_m,
            hint: pose_hint(&x, &q, strokes),
        })));
    }
    Ok(ExplicitCalibration {
        model,
        cost: rep.cost,
        rms_tcp: (rep.cost / data.len() as f64).sqrt(),
        iterations: rep.iterations,
        termination: rep.termination,
        identifiability,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::samples;

    #[test]
    fn jacobian_matches_finite_differences() {
        let model = ChainModel::nonparallel(&samples::lth_prototype());
        let data: Vec<Measurement> = [
            Vec3::new(0.2, 2.1, -0.5),
            Vec3::new(1.3, 2.5, -0.9),
            Vec3::new(0.7, 2.3, -0.6),
        ]
        .iter()
        .map(|x| {
            let q = chain::inverse(&model, x).unwrap();
            Measurement::new(q, x + Vec3::new(1e-4, -2e-4, 3e-4))
        })
        .collect();
        for free_c in [true, false] {
            let pr = Explicit {
                data: &data,
                sw: vec![1.0, 0.8, 1.2],
                template: &model,
                free_c,
            };
            let mut p = Vec::new();
            for ch in model.chains() {
                p.extend([ch.length, ch.offset.x, ch.offset.y, ch.offset.z]);
                if free_c {
                    p.extend(ch.c.iter());
                }
            }
            let p = DVector::from_vec(p);
            let (m, n) = (pr.num_residuals(), pr.num_params());
            let mut j = DMatrix::zeros(m, n);
            assert!(pr.jacobian(&p, &mut j));
            let (mut rp, mut rm) = (DVector::zeros(m), DVector::zeros(m));
            for c in 0..n {
                let h = 1e-6;
                let mut pp = p.clone();
                pp[c] += h;
                assert!(pr.residuals(&pp, &mut rp));
                pp[c] -= 2.0 * h;
                assert!(pr.residuals(&pp, &mut rm));
                for k in 0..m {
                    let fd = (rp[k] - rm[k]) / (2.0 * h);
                    // O(h²) truncation and ~1e-16/h round-off of the FK.
                    assert!(
                        (fd - j[(k, c)]).abs() < 1e-6 * (1.0 + fd.abs()),
                        "col {c}: {fd} vs {}",
                        j[(k, c)]
                    );
                }
            }
        }
    }
}
