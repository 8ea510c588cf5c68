//! The identifiable subspace of a normal matrix ([`Subspace`]) from its eigen- or singular
//! decomposition.

use nalgebra::DMatrix;

/// A singular value of $E_G^TV_r$ within this of 1 (or of 0) counts as 1 (or 0).
pub(super) const ANGLE_TOLERANCE: f64 = 1e-6;

/// The identifiable subspace of a σ-scaled identification Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct Subspace {
    /// Singular values of $J_s$, descending
    /// ([`NUM_PARAMS`](crate::calibration::general_params::NUM_PARAMS) or the number of columns).
    pub singular_values: Vec<f64>,
    /// The numerical rank $r$.
    pub rank: usize,
    /// $V_r$: orthonormal basis of the identifiable combinations (columns, scaled parameters).
    pub basis: DMatrix<f64>,
}

impl Subspace {
    /// $s_1/s_r$, the condition number within the identifiable subspace.
    #[must_use]
    pub fn condition_number(&self) -> f64 {
        if self.rank == 0 {
            f64::INFINITY
        } else {
            self.singular_values[0] / self.singular_values[self.rank - 1]
        }
    }
}

/// The singular values (descending) and all right singular vectors (columns, same order) of a
/// Jacobian $J$ from its normal matrix `jtj` $= J^TJ$ (eigenvalues clipped at 0).
///
/// A matrix that is empty, not square or has a non-finite entry identifies nothing: its
/// singular values are all 0 and its basis the identity (nalgebra's eigen-decomposition is not
/// asked to work on it: it panics on an empty matrix and may not return on NaN).
#[must_use]
pub fn eigen_basis(jtj: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = jtj.ncols();
    if n == 0 || jtj.nrows() != n || !crate::math::finite_values(jtj.as_slice()) {
        return (vec![0.0; n], DMatrix::identity(n, n));
    }
    let eig = jtj.clone().symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let singular_values = order
        .iter()
        .map(|&i| eig.eigenvalues[i].max(0.0).sqrt())
        .collect();
    let basis = DMatrix::from_fn(n, n, |i, c| eig.eigenvectors[(i, order[c])]);
    (singular_values, basis)
}

/// The identifiable subspace of a Jacobian given by its normal matrix `jtj` $= J_s^TJ_s$:
/// singular values above `tolerance` times the largest.
#[must_use]
pub fn subspace_of_normal(jtj: &DMatrix<f64>, tolerance: f64) -> Subspace {
    let (singular_values, all) = eigen_basis(jtj);
    subspace_of(singular_values, &all, tolerance)
}

/// The identifiable subspace from the singular values and right singular vectors of
/// [`eigen_basis`]: singular values above `tolerance` times the largest.
#[must_use]
pub fn subspace_of(singular_values: Vec<f64>, all: &DMatrix<f64>, tolerance: f64) -> Subspace {
    let top = singular_values.first().copied().unwrap_or(0.0);
    let rank = singular_values
        .iter()
        .filter(|s| top > 0.0 && **s > tolerance * top)
        .count();
    Subspace {
        singular_values,
        rank,
        basis: all.columns(0, rank).into_owned(),
    }
}
