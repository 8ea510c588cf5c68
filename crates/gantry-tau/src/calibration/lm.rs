//! A small dense Levenberg–Marquardt solver with analytic Jacobians.
//!
//! Minimises $V(p) = \sum_k r_k(p)^2$ (a sum of squares, [Dressler2007, eq. (15)] with T5
//! fixed) by solving $(J^TJ + \lambda D)\,\delta = -J^Tr$ with Marquardt's scaling
//! $D = \operatorname{diag}(J^TJ)$. Not converging is a [`LmReport`] with a [`Termination`]
//! reason, never an error or a panic.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A nonlinear least-squares problem $\min_p \sum_k r_k(p)^2$.
pub trait LeastSquaresProblem {
    /// Number of parameters $n$.
    fn num_params(&self) -> usize;
    /// Number of residuals $m$ ($\ge n$ for a well-posed fit).
    fn num_residuals(&self) -> usize;
    /// Fills `r` (length $m$) with the residuals at `p` (length $n$). Returns `false` when the
    /// residuals cannot be evaluated at `p` (e.g. the kinematics has no solution); the solver then
    /// treats the step as rejected.
    fn residuals(&self, p: &DVector<f64>, r: &mut DVector<f64>) -> bool;
    /// Fills `j` ($m\times n$) with $\partial r/\partial p$ at `p`. Returns `false` on failure.
    fn jacobian(&self, p: &DVector<f64>, j: &mut DMatrix<f64>) -> bool;
}

/// Stopping rules of [`minimize`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LmOptions {
    /// Maximum number of iterations (accepted or rejected steps). Default 100; the calibration
    /// problems converge in 3–10.
    pub max_iterations: usize,
    /// Stop when the relative cost decrease of an accepted step is below this. Default `1e-14`.
    pub cost_tolerance: f64,
    /// Stop when $|\delta| \le$ `step_tolerance` $\cdot (|p| + $ `step_tolerance`$)$.
    /// Default `1e-13`.
    pub step_tolerance: f64,
    /// Stop when $\max_j |(J^Tr)_j| / \sqrt{(J^TJ)_{jj} V}$ (the cosine between the residual and
    /// each column) is below this. Default `1e-12`.
    pub gradient_tolerance: f64,
    /// Initial damping $\lambda$. Default `1e-3`.
    pub initial_lambda: f64,
    /// Give up (stalled) when $\lambda$ exceeds this. Default `1e16`.
    pub max_lambda: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            cost_tolerance: 1e-14,
            step_tolerance: 1e-13,
            gradient_tolerance: 1e-12,
            initial_lambda: 1e-3,
            max_lambda: 1e16,
        }
    }
}

/// Which convergence test was met.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConvergenceTest {
    /// The residual is orthogonal to every Jacobian column (a stationary point).
    Gradient,
    /// The step became negligible relative to the parameters.
    Step,
    /// The relative cost decrease became negligible.
    Cost,
    /// The cost is exactly zero (a perfect fit).
    ZeroCost,
}

/// Why [`minimize`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
#[non_exhaustive]
pub enum Termination {
    /// A convergence test was met.
    Converged {
        /// Which one.
        test: ConvergenceTest,
    },
    /// `max_iterations` reached without convergence.
    MaxIterations,
    /// No step reduced the cost although the damping reached `max_lambda`.
    Stalled,
    /// The residuals or the Jacobian could not be evaluated (or were not finite) at the start.
    NonFinite,
    /// The problem has fewer residuals than parameters or no parameters.
    Underdetermined,
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Converged { test } => match test {
                ConvergenceTest::Gradient => "converged (gradient)",
                ConvergenceTest::Step => "converged (step)",
                ConvergenceTest::Cost => "converged (cost)",
                ConvergenceTest::ZeroCost => "converged (zero cost)",
            },
            Self::MaxIterations => "NOT converged (iteration limit)",
            Self::Stalled => "NOT converged (stalled)",
            Self::NonFinite => "NOT converged (not finite)",
            Self::Underdetermined => "NOT converged (underdetermined)",
        })
    }
}

impl Termination {
    /// `true` for [`Termination::Converged`].
    #[must_use]
    pub fn converged(&self) -> bool {
        matches!(self, Self::Converged { .. })
    }
}

/// The outcome of [`minimize`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LmReport {
    /// The final parameters (the best found).
    pub params: Vec<f64>,
    /// The final residuals.
    pub residuals: Vec<f64>,
    /// The final cost $V = \sum_k r_k^2$.
    pub cost: f64,
    /// The initial cost.
    pub initial_cost: f64,
    /// Iterations performed (accepted and rejected steps).
    pub iterations: usize,
    /// Residual and Jacobian evaluations.
    pub evaluations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
}

/// Minimises `problem` from `p0` by Levenberg–Marquardt: steps
/// $(J^TJ + \lambda\,\mathrm{diag}(J^TJ))h = -J^Tr$, the damping updated by Nielsen's rule
/// (Madsen, Nielsen & Tingleff 2004, eq. 2.21 for the cost $\sum r^2$): after a success
/// $\lambda \mathrel{*}= \max(1/3, 1 - (2\rho - 1)^3)$ with the gain ratio $\rho$, after a failure
/// $\lambda \mathrel{*}= \nu$, $\nu \mathrel{*}= 2$. (The ÷10/×10 rule it replaces alternated
/// in the probe fit's curved valley, the robot and the plates turned together that only the
/// priors hold: one failed step per success, 100 iterations without converging; now 30–43.)
#[must_use]
pub fn minimize<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    p0: &[f64],
    options: &LmOptions,
) -> LmReport {
    let n = problem.num_params();
    let m = problem.num_residuals();
    let mut p = DVector::from_column_slice(p0);
    let mut r = DVector::zeros(m);
    let report =
        |p: &DVector<f64>, r: &DVector<f64>, c0: f64, it: usize, ev: usize, t: Termination| {
            LmReport {
                params: p.iter().copied().collect(),
                residuals: r.iter().copied().collect(),
                cost: r.norm_squared(),
                initial_cost: c0,
                iterations: it,
                evaluations: ev,
                termination: t,
            }
        };
    if n == 0 || m < n || p0.len() != n {
        return report(&p, &r, f64::INFINITY, 0, 0, Termination::Underdetermined);
    }
    let mut j = DMatrix::zeros(m, n);
    let finite = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
    if !problem.residuals(&p, &mut r) || !finite(&r) {
        r.fill(0.0);
        return report(&p, &r, f64::INFINITY, 0, 1, Termination::NonFinite);
    }
    let mut cost = r.norm_squared();
    let c0 = cost;
    let mut evaluations = 1;
    let mut lambda = options.initial_lambda;
    // Nielsen's growth factor of λ after a failed step (doubling while failures repeat).
    let mut nu: f64 = 2.0;
    let mut trial = DVector::zeros(m);
    let mut need_jacobian = true;
    let mut jtj = DMatrix::zeros(n, n);
    let mut g = DVector::zeros(n);
    for it in 0..options.max_iterations {
        if cost == 0.0 {
            let t = Termination::Converged {
                test: ConvergenceTest::ZeroCost,
            };
            return report(&p, &r, c0, it, evaluations, t);
        }
        if need_jacobian {
            evaluations += 1;
            if !problem.jacobian(&p, &mut j) || !j.iter().all(|x| x.is_finite()) {
                return report(&p, &r, c0, it, evaluations, Termination::NonFinite);
            }
            jtj = j.tr_mul(&j);
            g = j.tr_mul(&r);
            let cos_max = (0..n)
                .map(|k| g[k].abs() / (jtj[(k, k)] * cost).sqrt().max(f64::MIN_POSITIVE))
                .fold(0.0_f64, f64::max);
            if cos_max <= options.gradient_tolerance {
                let t = Termination::Converged {
                    test: ConvergenceTest::Gradient,
                };
                return report(&p, &r, c0, it, evaluations, t);
            }
            need_jacobian = false;
        }
        let mut a = jtj.clone();
        for k in 0..n {
            a[(k, k)] += lambda * jtj[(k, k)].max(1e-300);
        }
        let step = a.cholesky().map(|ch| ch.solve(&(-&g)));
        let Some(step) = step.filter(finite) else {
            lambda *= 10.0;
            if lambda > options.max_lambda {
                return report(&p, &r, c0, it + 1, evaluations, Termination::Stalled);
            }
            continue;
        };
        let p_new = &p + &step;
        evaluations += 1;
        let ok = problem.residuals(&p_new, &mut trial) && finite(&trial);
        let new_cost = if ok {
            trial.norm_squared()
        } else {
            f64::INFINITY
        };
        if new_cost < cost {
            let decrease = (cost - new_cost) / cost;
            let small_step =
                step.norm() <= options.step_tolerance * (p.norm() + options.step_tolerance);
            // Nielsen's update: the damping follows the gain ratio ρ (the actual decrease
            // over the one the linear model predicts, −2gᵀh − hᵀJᵀJh): a step that went as
            // predicted (ρ → 1) lowers λ by up to 3×, a poor one raises it. (Dividing λ by 10
            // at every success and multiplying it by 10 at every failure makes it alternate
            // in a curved valley, one failed step per success.)
            let predicted = -(2.0 * g.dot(&step) + step.dot(&(&jtj * &step)));
            let rho = (cost - new_cost) / predicted.max(f64::MIN_POSITIVE);
            lambda = (lambda * (1.0 / 3.0_f64).max(1.0 - (2.0 * rho - 1.0).powi(3))).max(1e-300);
            nu = 2.0;
            p = p_new;
            std::mem::swap(&mut r, &mut trial);
            cost = new_cost;
            need_jacobian = true;
            if small_step {
                let t = Termination::Converged {
                    test: ConvergenceTest::Step,
                };
                return report(&p, &r, c0, it + 1, evaluations, t);
            }
            if decrease <= options.cost_tolerance {
                let t = Termination::Converged {
                    test: ConvergenceTest::Cost,
                };
                return report(&p, &r, c0, it + 1, evaluations, t);
            }
        } else {
            if step.norm() <= options.step_tolerance * (p.norm() + options.step_tolerance) {
                let t = Termination::Converged {
                    test: ConvergenceTest::Step,
                };
                return report(&p, &r, c0, it + 1, evaluations, t);
            }
            lambda *= nu;
            nu *= 2.0;
            if lambda > options.max_lambda {
                return report(&p, &r, c0, it + 1, evaluations, Termination::Stalled);
            }
        }
    }
    report(
        &p,
        &r,
        c0,
        options.max_iterations,
        evaluations,
        Termination::MaxIterations,
    )
}
