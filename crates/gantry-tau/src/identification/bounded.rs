//! Least squares under linear inequalities, $\min_x \tfrac12 x^THx - g^Tx$ s.t. $Cx \le d$
//! ($H$ positive definite), by the primal active-set method [Nocedal & Wright, Alg. 16.3]
//! from a feasible start.

use nalgebra::{DMatrix, DVector};

/// The solution and which constraints hold with equality.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Constrained {
    /// The minimiser.
    pub x: DVector<f64>,
    /// Indices of the active constraints at the minimiser.
    pub active: Vec<usize>,
    /// Iterations used.
    pub iterations: usize,
    /// `false` when the iteration limit stopped it (the point is feasible, not optimal).
    pub converged: bool,
}

/// Solves the equality-constrained step $[H, C_W^T; C_W, 0][p; \lambda] = [-\nabla; 0]$.
fn kkt_step(
    h: &DMatrix<f64>,
    grad: &DVector<f64>,
    c: &DMatrix<f64>,
    work: &[usize],
) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = h.nrows();
    let m = work.len();
    let mut k = DMatrix::zeros(n + m, n + m);
    k.view_mut((0, 0), (n, n)).copy_from(h);
    for (r, &i) in work.iter().enumerate() {
        for j in 0..n {
            k[(n + r, j)] = c[(i, j)];
            k[(j, n + r)] = c[(i, j)];
        }
    }
    let mut rhs = DVector::zeros(n + m);
    rhs.rows_mut(0, n).copy_from(&(-grad));
    let sol = k.lu().solve(&rhs)?;
    Some((sol.rows(0, n).into_owned(), sol.rows(n, m).into_owned()))
}

/// Minimises $\tfrac12x^THx - g^Tx$ subject to $Cx \le d$ from the feasible `start`.
pub(crate) fn solve(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    c: &DMatrix<f64>,
    d: &DVector<f64>,
    start: &DVector<f64>,
) -> Constrained {
    let scale = h.diagonal().amax().max(1e-300);
    let mut x = start.clone();
    let tight = |x: &DVector<f64>, i: usize| {
        let lhs = (c.row(i) * x)[0];
        lhs >= d[i] - 1e-12 * (1.0 + d[i].abs())
    };
    let mut work: Vec<usize> = (0..c.nrows()).filter(|&i| tight(&x, i)).collect();
    let max_iterations = 10 * (c.nrows() + h.nrows()) + 10;
    for it in 0..max_iterations {
        let grad = h * &x - g;
        let Some((p, lambda)) = kkt_step(h, &grad, c, &work) else {
            // Dependent active rows: drop the last one added.
            work.pop();
            continue;
        };
        // A step this small is the KKT solve's round-off at a minimiser of the working set
        // (seen 5e-11 (1 + |x|) on the identification's problems; a bound of 1e-12 took it
        // for a step and cycled).
        if p.norm() <= 1e-9 * (1.0 + x.norm()) {
            // Multipliers of the inequalities Cx ≤ d are ≥ 0 at the optimum (λ here is
            // the multiplier of C_W p = 0 in H p + C_Wᵀ λ = −∇).
            match lambda
                .iter()
                .enumerate()
                .filter(|(_, l)| **l < -1e-12 * scale)
                .min_by(|a, b| a.1.total_cmp(b.1))
            {
                None => {
                    return Constrained {
                        x,
                        active: work,
                        iterations: it + 1,
                        converged: true,
                    };
                }
                Some((r, _)) => {
                    work.remove(r);
                }
            }
            continue;
        }
        let mut alpha = 1.0;
        let mut blocking = None;
        for i in 0..c.nrows() {
            if work.contains(&i) {
                continue;
            }
            let cp = (c.row(i) * &p)[0];
            if cp > 0.0 {
                let room = (d[i] - (c.row(i) * &x)[0]).max(0.0) / cp;
                if room < alpha {
                    alpha = room;
                    blocking = Some(i);
                }
            }
        }
        x += &p * alpha;
        if let Some(i) = blocking {
            work.push(i);
        }
    }
    Constrained {
        x,
        active: work,
        iterations: max_iterations,
        converged: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-D problem with a known answer: min |x − (2, 2)|² s.t. x₀ ≤ 1, x₁ ≤ 3, from the
    /// origin: (1, 2) with the first constraint active; the unconstrained optimum when it is
    /// feasible.
    #[test]
    fn active_set_on_a_box() {
        let h = DMatrix::identity(2, 2) * 2.0;
        let g = DVector::from_vec(vec![4.0, 4.0]);
        let c = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
        let d = DVector::from_vec(vec![1.0, 3.0]);
        let s = solve(&h, &g, &c, &d, &DVector::zeros(2));
        assert!(s.converged);
        assert!(
            (s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 2.0).abs() < 1e-12,
            "{}",
            s.x
        );
        assert_eq!(s.active, vec![0]);
        let d = DVector::from_vec(vec![5.0, 5.0]);
        let s = solve(&h, &g, &c, &d, &DVector::zeros(2));
        assert!((s.x[0] - 2.0).abs() < 1e-12 && s.active.is_empty());
    }
}
