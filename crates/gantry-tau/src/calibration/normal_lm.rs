//! Levenberg–Marquardt on the normal equations, for small fixed-size problems with many
//! residuals (the closure fits of [`super::per_chain`]).
//!
//! The problem supplies $V(p) = \sum_k r_k^2$, $J^TJ$ and $J^Tr$ accumulated pose by pose — the $m\times n$ Jacobian is never stored, and a residual row that
//! touches 7 of 15 parameters costs 49 multiply-adds, not 225. The iteration, damping and
//! stopping rules are those of [`super::lm::minimize`] (same [`LmOptions`], same
//! [`Termination`]), plus one: a step whose predicted decrease is below the cost tolerance ends
//! the fit (the cost cannot be lowered beyond round-off; without it the solver spends its last
//! iterations on rejected steps until the damping shrinks the step below the step tolerance).

use nalgebra::{SMatrix, SVector};

use super::lm::{ConvergenceTest, LmOptions, Termination};

/// $V$, $J^TJ$ and $J^Tr$ at one point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Normal<const N: usize> {
    /// $V = \sum_k r_k^2$.
    pub cost: f64,
    /// The shares of $V$ of up to three blocks of residuals (the chains of a joint problem;
    /// zero where the problem has no blocks).
    pub parts: [f64; 3],
    /// $J^TJ$.
    pub jtj: SMatrix<f64, N, N>,
    /// $J^Tr$.
    pub jtr: SVector<f64, N>,
}

impl<const N: usize> Normal<N> {
    pub(crate) fn zero() -> Self {
        Self {
            cost: 0.0,
            parts: [0.0; 3],
            jtj: SMatrix::zeros(),
            jtr: SVector::zeros(),
        }
    }
}

/// A least-squares problem given by its normal equations.
pub(crate) trait NormalEquations<const N: usize> {
    /// $V$, $J^TJ$, $J^Tr$ at `p`; `None` when they cannot be evaluated.
    fn normal(&self, p: &SVector<f64, N>) -> Option<Normal<N>>;
    /// Number of residuals $m$.
    fn num_residuals(&self) -> usize;
}

/// The outcome of [`minimize_normal`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct NormalReport<const N: usize> {
    /// The final (best) parameters.
    pub params: SVector<f64, N>,
    /// $V$ at `params`.
    pub cost: f64,
    /// [`Normal::parts`] at `params`.
    pub parts: [f64; 3],
    /// $J^TJ$ at `params` (for the identifiability analysis).
    pub jtj: SMatrix<f64, N, N>,
    /// Iterations (accepted and rejected steps).
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
}

/// The relative round-off of a cost below which a rejected step ends the fit.
const ROUND_OFF: f64 = 1e-11;

fn finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Whether normal equations are finite (usable by the solver).
fn evaluated<const N: usize>(ne: &Normal<N>) -> bool {
    ne.cost.is_finite() && finite(&ne.jtr) && ne.jtj.iter().all(|x| x.is_finite())
}

/// Minimises `problem` from `p0` (rules of [`super::lm::minimize`]).
pub(crate) fn minimize_normal<const N: usize, P: NormalEquations<N>>(
    problem: &P,
    p0: SVector<f64, N>,
    options: &LmOptions,
) -> NormalReport<N> {
    let ne0 = if N == 0 || problem.num_residuals() < N {
        // Not evaluated: [`minimize_normal_from`] reports the problem underdetermined.
        Normal::zero()
    } else {
        problem.normal(&p0).unwrap_or_else(nonfinite)
    };
    minimize_normal_from(problem, p0, ne0, options)
}

/// Normal equations that could not be evaluated: an infinite cost.
fn nonfinite<const N: usize>() -> Normal<N> {
    Normal {
        cost: f64::INFINITY,
        ..Normal::zero()
    }
}

/// [`minimize_normal`] from `p0` whose normal equations `ne0` the caller has already evaluated
/// (e.g. in a pass over the data that also formed the start's identifiability): the same
/// iterations as [`minimize_normal`] without its first evaluation.
pub(crate) fn minimize_normal_from<const N: usize, P: NormalEquations<N>>(
    problem: &P,
    p0: SVector<f64, N>,
    ne0: Normal<N>,
    options: &LmOptions,
) -> NormalReport<N> {
    let mut p = p0;
    let done = |p: SVector<f64, N>, ne: &Normal<N>, iterations, termination| NormalReport {
        params: p,
        cost: ne.cost,
        parts: ne.parts,
        jtj: ne.jtj,
        iterations,
        termination,
    };
    if N == 0 || problem.num_residuals() < N {
        return done(p, &nonfinite(), 0, Termination::Underdetermined);
    }
    if !evaluated(&ne0) {
        return done(p, &nonfinite(), 0, Termination::NonFinite);
    }
    let mut ne = ne0;
    let mut lambda = options.initial_lambda;
    let mut fresh = true;
    let small = |step: &SVector<f64, N>, p: &SVector<f64, N>| {
        step.norm() <= options.step_tolerance * (p.norm() + options.step_tolerance)
    };
    let converged = |test| Termination::Converged { test };
    for it in 0..options.max_iterations {
        if ne.cost == 0.0 {
            return done(p, &ne, it, converged(ConvergenceTest::ZeroCost));
        }
        if fresh {
            let cos_max = (0..N)
                .map(|k| ne.jtr[k].abs() / (ne.jtj[(k, k)] * ne.cost).sqrt().max(f64::MIN_POSITIVE))
                .fold(0.0_f64, f64::max);
            if cos_max <= options.gradient_tolerance {
                return done(p, &ne, it, converged(ConvergenceTest::Gradient));
            }
            fresh = false;
        }
        let mut a = ne.jtj;
        for k in 0..N {
            a[(k, k)] += lambda * ne.jtj[(k, k)].max(1e-300);
        }
        let Some(step) = a.cholesky().map(|ch| ch.solve(&(-ne.jtr))).filter(finite) else {
            lambda *= 10.0;
            if lambda > options.max_lambda {
                return done(p, &ne, it + 1, Termination::Stalled);
            }
            continue;
        };
        // The decrease the linearised model predicts for this step,
        // $-(2 g^T\delta + \delta^T J^TJ \delta)$: when even that is below the cost tolerance, the
        // minimum is reached to the precision of the cost (MINPACK's `ftol` test), and the
        // remaining steps would only chase round-off.
        let predicted = -(2.0 * ne.jtr.dot(&step) + step.dot(&(ne.jtj * step)));
        if predicted <= options.cost_tolerance * ne.cost {
            return done(p, &ne, it, converged(ConvergenceTest::Cost));
        }
        // Near the solution nearly every step is accepted, so the trial point's normal
        // equations are accumulated in the same pass as its cost.
        let p_new = p + step;
        let trial = problem.normal(&p_new).filter(evaluated);
        if let Some(next) = trial.filter(|n| n.cost < ne.cost) {
            let decrease = (ne.cost - next.cost) / ne.cost;
            let small_step = small(&step, &p);
            p = p_new;
            ne = next;
            lambda = (lambda / 10.0).max(1e-300);
            fresh = true;
            if small_step {
                return done(p, &ne, it + 1, converged(ConvergenceTest::Step));
            }
            if decrease <= options.cost_tolerance {
                return done(p, &ne, it + 1, converged(ConvergenceTest::Cost));
            }
        } else {
            // Rejected although the model predicted a decrease within the round-off of $V$
            // (the residuals are differences of squares of metres: $V$ itself carries a relative
            // error of ~1e-12): the minimum is reached.
            if small(&step, &p) || predicted <= ROUND_OFF * ne.cost {
                return done(p, &ne, it + 1, converged(ConvergenceTest::Step));
            }
            lambda *= 10.0;
            if lambda > options.max_lambda {
                return done(p, &ne, it + 1, Termination::Stalled);
            }
        }
    }
    done(p, &ne, options.max_iterations, Termination::MaxIterations)
}
