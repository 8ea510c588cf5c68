//! The gauge-free coordinates of a track map and its smoothness penalty.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::math::Vec3;
use crate::robot::track_map::UniformBasis;

/// The coordinates of one track's maps: $\beta = N z$ with $N$ (`n × (n-2)`, orthonormal
/// columns) spanning the coefficient vectors whose spline is orthogonal to $\{1, q\}$ over the
/// data's $q_k$, and the second-difference penalty $N^T D_2^T D_2 N$ in those coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct GaugeFree {
    /// $N$.
    pub null: DMatrix<f64>,
    /// $N^T D_2^T D_2 N$.
    pub penalty: DMatrix<f64>,
}

impl GaugeFree {
    /// The coordinates of `basis` for the data's cart positions `q` (m).
    #[must_use]
    pub fn new(basis: &UniformBasis, q: &[f64]) -> Self {
        let n = basis.len();
        let mut c: DMatrix<f64> = DMatrix::zeros(2, n);
        // Scaled abscissa, so that both rows have the size of the first.
        let [a, b] = basis.range();
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for &qk in q {
            let (first, w) = basis.weights(qk);
            let s = (qk - mid) / half;
            for j in 0..4 {
                c[(0, first + j)] += w[j];
                c[(1, first + j)] += s * w[j];
            }
        }
        // The projector onto the null space of C; its unit eigenvalues' vectors are N.
        let cct: DMatrix<f64> = &c * c.transpose();
        let inv = cct.try_inverse().unwrap_or_else(|| DMatrix::zeros(2, 2));
        let projector = DMatrix::identity(n, n) - c.transpose() * inv * &c;
        let eigen = SymmetricEigen::new(projector);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
        let m = n - 2;
        let null = DMatrix::from_fn(n, m, |r, k| eigen.eigenvectors[(r, order[k])]);
        let d2 = DMatrix::from_fn(n - 2, n, |r, j| match j as isize - r as isize {
            0 | 2 => 1.0,
            1 => -2.0,
            _ => 0.0,
        });
        let dn = d2 * &null;
        let penalty = dn.transpose() * dn;
        Self { null, penalty }
    }
    /// Number of free coordinates.
    #[must_use]
    pub fn len(&self) -> usize {
        self.null.ncols()
    }
    /// Always `false` (a basis has at least four functions).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.null.ncols() == 0
    }
}

/// Per track the basis of `knots` knots over the range of the cart positions `q` (a range of
/// 1 mm when they do not move) and its gauge-free coordinates over them.
#[must_use]
pub fn track_bases(q: &[Vec3], knots: usize) -> [(UniformBasis, GaugeFree); 3] {
    std::array::from_fn(|t| {
        let qt: Vec<f64> = q.iter().map(|v| v[t]).collect();
        let (lo, hi) = qt
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let hi = if hi > lo { hi } else { lo + 1e-3 };
        let basis = UniformBasis::new(lo, hi, knots + 2);
        let gauge = GaugeFree::new(&basis, &qt);
        (basis, gauge)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_space_splines_are_orthogonal_to_constants_and_lines_over_the_data() {
        let basis = UniformBasis::new(-0.2, 1.6, 18);
        let q: Vec<f64> = (0..97)
            .map(|k| -0.2 + 1.8 * ((k * 37) % 97) as f64 / 96.0)
            .collect();
        let g = GaugeFree::new(&basis, &q);
        assert_eq!(g.len(), 16);
        let ntn = g.null.transpose() * &g.null;
        assert!((ntn - DMatrix::identity(16, 16)).norm() < 1e-12);
        for k in 0..16 {
            let beta: Vec<f64> = g.null.column(k).iter().copied().collect();
            let (s0, s1) = q.iter().fold((0.0, 0.0), |(a, b), &qk| {
                let e = basis.evaluate(&beta, qk)[0];
                (a + e, b + qk * e)
            });
            assert!(s0.abs() < 1e-12 && s1.abs() < 1e-12, "{s0} {s1}");
        }
        // The penalty does not see the gauge (it is zero on lines), and is positive elsewhere.
        assert!(g.penalty.symmetric_eigenvalues().min() > 1e-6);
    }
}
