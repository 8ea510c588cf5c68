//! Identifiability of a fit: singular values of the (column-normalised) identification Jacobian,
//! the combinations of parameters the data cannot determine, and parameter standard deviations.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A normalised singular value below this fraction of the largest marks a combination of
/// parameters as not identifiable (condition number above $10^8$).
pub const UNIDENTIFIABLE_RATIO: f64 = 1e-8;

/// The identifiability analysis of a least-squares fit at its solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Identifiability {
    /// Parameter names, in parameter order.
    pub names: Vec<String>,
    /// Singular values of $J D^{-1}$ (columns scaled to unit norm, so the numbers do not depend
    /// on the parameters' units), descending.
    pub singular_values: Vec<f64>,
    /// Largest over smallest singular value (`f64::INFINITY` when the smallest is 0).
    pub condition_number: f64,
    /// The combinations (right singular vectors, in normalised parameters) whose singular value
    /// is below [`UNIDENTIFIABLE_RATIO`] times the largest, e.g. `0.71·L + 0.70·a_x`.
    pub unidentifiable: Vec<String>,
    /// Standard deviations of the parameters from the residual noise,
    /// $\hat\sigma^2 = V/(N-p)$, $\operatorname{cov} = \hat\sigma^2 (J^TJ)^{-1}$ (in the parameters'
    /// own units; `f64::INFINITY` for parameters in an unidentifiable combination).
    pub std_dev: Vec<f64>,
    /// $\hat\sigma$: the residual standard deviation, in the residuals' units.
    pub residual_sigma: f64,
}

/// Analyses the Jacobian `j` ($m\times n$) of a fit with final cost `cost` $= \sum r^2$.
///
/// A Jacobian without parameters, or with a non-finite entry (the model could not be evaluated
/// at some pose), identifies nothing: every parameter is reported unidentifiable, condition
/// number infinite (nalgebra's eigen-decomposition is not asked to work on it: it panics on an
/// empty matrix and may not return on NaN).
#[must_use]
pub fn analyse(j: &DMatrix<f64>, cost: f64, names: Vec<String>) -> Identifiability {
    let (m, n) = j.shape();
    if n == 0 || !crate::math::finite_values(j.as_slice()) {
        return nothing_identified(m, n, cost, names);
    }
    analyse_normal(&j.tr_mul(j), m, cost, names)
}

fn nothing_identified(m: usize, n: usize, cost: f64, names: Vec<String>) -> Identifiability {
    let unidentifiable = if names.is_empty() {
        Vec::new()
    } else {
        vec![format!("all parameters ({})", names.join(", "))]
    };
    Identifiability {
        std_dev: vec![f64::INFINITY; names.len()],
        singular_values: Vec::new(),
        condition_number: f64::INFINITY,
        unidentifiable,
        residual_sigma: (cost / m.saturating_sub(n).max(1) as f64).sqrt(),
        names,
    }
}

/// [`analyse`] from the normal matrix $J^TJ$ ($n\times n$) of a fit with `m` residuals.
#[must_use]
pub fn analyse_normal(
    jtj: &DMatrix<f64>,
    m: usize,
    cost: f64,
    names: Vec<String>,
) -> Identifiability {
    let n = jtj.nrows();
    if n == 0 || jtj.ncols() != n || !crate::math::finite_values(jtj.as_slice()) {
        return nothing_identified(m, n, cost, names);
    }
    let d = DVector::from_fn(n, |k, _| jtj[(k, k)].sqrt().max(f64::MIN_POSITIVE));
    let norm = DMatrix::from_fn(n, n, |a, b| jtj[(a, b)] / (d[a] * d[b]));
    let sv = super::symmetric::singular_values_of_normal(&norm);
    let smax = sv.first().copied().unwrap_or(0.0);
    let smin = sv.last().copied().unwrap_or(0.0);
    let condition_number = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let dof = m.saturating_sub(n).max(1) as f64;
    let s2 = cost / dof;
    let mut unidentifiable = Vec::new();
    let mut bad = vec![false; n];
    // Every combination identifiable (the usual case): the inverse's diagonal by Cholesky, no
    // eigenvectors.
    let well_posed = smin >= UNIDENTIFIABLE_RATIO * smax && smin > 0.0;
    let inv = match super::symmetric::inverse_diagonal(&norm).filter(|_| well_posed) {
        Some(diag) => diag,
        None => {
            let eig = norm.symmetric_eigen();
            let mut inv = DMatrix::zeros(n, n);
            for k in 0..n {
                let lam = eig.eigenvalues[k];
                let v = eig.eigenvectors.column(k);
                if lam.max(0.0).sqrt() < UNIDENTIFIABLE_RATIO * smax || lam <= 0.0 {
                    let mut terms = Vec::new();
                    for p in 0..n {
                        if v[p].abs() > 0.1 {
                            bad[p] = true;
                            terms.push(format!("{:+.2}·{}", v[p], names[p]));
                        }
                    }
                    unidentifiable.push((lam, terms.join(" ")));
                } else {
                    inv += v * v.transpose() / lam;
                }
            }
            unidentifiable.sort_by(|a, b| b.0.total_cmp(&a.0));
            (0..n).map(|p| inv[(p, p)]).collect()
        }
    };
    let unidentifiable = unidentifiable.into_iter().map(|(_, t)| t).collect();
    let std_dev = (0..n)
        .map(|p| {
            if bad[p] {
                f64::INFINITY
            } else {
                (s2 * inv[p]).max(0.0).sqrt() / d[p]
            }
        })
        .collect();
    Identifiability {
        names,
        singular_values: sv,
        condition_number,
        unidentifiable,
        std_dev,
        residual_sigma: s2.sqrt(),
    }
}

impl Identifiability {
    /// The parameters at `indices` (names and σ's; the singular values, condition number and
    /// unidentifiable combinations stay those of the whole problem).
    #[must_use]
    pub fn subset(&self, indices: &[usize]) -> Self {
        Self {
            names: indices.iter().map(|&k| self.names[k].clone()).collect(),
            std_dev: indices.iter().map(|&k| self.std_dev[k]).collect(),
            ..self.clone()
        }
    }
}
