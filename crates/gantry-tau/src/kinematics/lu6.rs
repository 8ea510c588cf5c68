//! LU factorisation of 6×6 matrices (the general model's closure matrix $A$), with partial
//! pivoting or with the pivot order of a previous factorisation (threshold pivoting).
//!
//! A simulation factors a closure matrix that changes little from one evaluation to the next,
//! so the row order partial pivoting chose last time is almost always acceptable again.
//! Reusing it removes the pivot searches, which sit on the factorisation's critical path
//! (the factorisation is latency-bound: about 75 instead of 130 ns here). The order is kept only
//! while every multiplier stays within [`GROWTH_LIMIT`] (partial pivoting keeps them within 1);
//! otherwise the matrix is factored again with partial pivoting and its order becomes the new
//! hint. With the same order both paths perform identical arithmetic.

/// Largest multiplier $|l_{ik}|$ accepted with a reused pivot order (threshold pivoting; partial
/// pivoting has $|l_{ik}| \le 1$). Bounds the element growth as partial pivoting does, up to a
/// factor $2^k$ at step $k$.
pub(crate) const GROWTH_LIMIT: f64 = 2.0;

/// The pivot order (and its sign) of a previous factorisation, for [`Lu6::with_hint`]; empty
/// until the first factorisation. Scratch data of one caller (e.g. one simulated plant).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct PivotHint(Option<([u8; 6], bool)>);

impl PivotHint {
    /// The hint of a factorisation with row order `perm` of parity `odd` (stored compactly:
    /// it travels inside every general-model state).
    fn of(perm: [usize; 6], odd: bool) -> Self {
        Self(Some((perm.map(|i| i as u8), odd)))
    }
}

/// LU factors with row pivoting of a 6×6 matrix, $PA = LU$. The rows stay in their original
/// places: row `perm[i]` holds row $i$ of $L$ (unit, strictly left of column $i$) and of $U$;
/// the reciprocals of $U$'s diagonal are kept, and the determinant comes for free.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lu6 {
    lu: [[f64; 6]; 6],
    inv_diag: [f64; 6],
    perm: [usize; 6],
    odd: bool,
    det: f64,
}

impl Lu6 {
    /// Factors `a` (rows) with partial pivoting. A zero pivot column is skipped (the
    /// determinant is then zero and [`Lu6::solve`] fails), as nalgebra's LU does.
    #[inline]
    pub(crate) fn new(a: [[f64; 6]; 6]) -> Self {
        Self::eliminate::<true>(a, [0, 1, 2, 3, 4, 5], false).0
    }

    /// Factors `a` with the pivot order of `hint` when that order keeps every multiplier
    /// within [`GROWTH_LIMIT`] and every pivot non-zero; otherwise with partial pivoting
    /// ([`Lu6::new`]), whose order is stored in `hint` for the next call.
    #[inline]
    pub(crate) fn with_hint(a: [[f64; 6]; 6], hint: &mut PivotHint) -> Self {
        if let Some((perm, odd)) = hint.0 {
            let (lu, stable) = Self::eliminate::<false>(a, perm.map(usize::from), odd);
            if stable {
                return lu;
            }
        }
        let lu = Self::new(a);
        *hint = PivotHint::of(lu.perm, lu.odd);
        lu
    }

    /// Gaussian elimination of `a` in the row order `perm` (of parity `odd`); with `SEARCH`,
    /// partial pivoting chooses the order on the way, starting from `perm`. Also returns
    /// whether the order was stable: every pivot non-zero and finite, every multiplier within
    /// [`GROWTH_LIMIT`] (always so with `SEARCH`, unless a pivot column is zero, which partial
    /// pivoting skips).
    #[inline]
    #[allow(clippy::needless_range_loop)]
    fn eliminate<const SEARCH: bool>(
        mut a: [[f64; 6]; 6],
        mut perm: [usize; 6],
        mut odd: bool,
    ) -> (Self, bool) {
        let mut inv_diag = [0.0; 6];
        let mut det = 1.0;
        let mut stable = true;
        for k in 0..6 {
            if SEARCH {
                let mut best = k;
                let mut max = a[perm[k]][k].abs();
                for i in k + 1..6 {
                    let v = a[perm[i]][k].abs();
                    if v > max {
                        max = v;
                        best = i;
                    }
                }
                if best != k {
                    perm.swap(best, k);
                    odd = !odd;
                }
            }
            let pivot_row = a[perm[k]];
            let pivot = pivot_row[k];
            det *= pivot;
            // Partial pivoting skips a zero pivot column; a given order is just marked unstable
            // (a zero or non-finite pivot makes its reciprocal or the multipliers non-finite).
            if SEARCH && pivot == 0.0 {
                stable = false;
                continue;
            }
            let inv = 1.0 / pivot;
            stable &= inv.is_finite();
            inv_diag[k] = inv;
            for i in k + 1..6 {
                let row = &mut a[perm[i]];
                let f = row[k] * inv;
                // `!(|f| > limit)` would let NaN through.
                stable &= f.abs() <= GROWTH_LIMIT;
                row[k] = f;
                for j in k + 1..6 {
                    row[j] -= f * pivot_row[j];
                }
            }
        }
        let lu = Self {
            lu: a,
            inv_diag,
            perm,
            odd,
            det: if odd { -det } else { det },
        };
        (lu, stable)
    }

    /// $\det A$.
    #[inline]
    pub(crate) fn determinant(&self) -> f64 {
        self.det
    }

    /// $A^{-1}b$, `None` when a pivot is zero.
    #[inline]
    pub(crate) fn solve(&self, b: &crate::math::Vec6) -> Option<crate::math::Vec6> {
        let [x] = self.solve_n([[b[0], b[1], b[2], b[3], b[4], b[5]]])?;
        Some(crate::math::Vec6::from(x))
    }

    /// $A^{-1}b_j$ for `N` right-hand sides at once (one pass over the factors), `None` when a
    /// pivot is zero. Always inlined: the plant's acceleration calls it once per RK4 stage, and a
    /// call moves the right-hand sides through memory (+8 M instructions in a 6 s simulation).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn solve_n<const N: usize>(&self, b: [[f64; 6]; N]) -> Option<[[f64; 6]; N]> {
        if self.det == 0.0 {
            return None;
        }
        let mut x = [[0.0; 6]; N];
        for i in 0..6 {
            let row = &self.lu[self.perm[i]];
            for n in 0..N {
                let mut s = b[n][self.perm[i]];
                for j in 0..i {
                    s -= row[j] * x[n][j];
                }
                x[n][i] = s;
            }
        }
        for i in (0..6).rev() {
            let row = &self.lu[self.perm[i]];
            for n in 0..N {
                let mut s = x[n][i];
                for j in i + 1..6 {
                    s -= row[j] * x[n][j];
                }
                x[n][i] = s * self.inv_diag[i];
            }
        }
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat6, Vec6};

    fn rows(m: &Mat6) -> [[f64; 6]; 6] {
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }

    fn test_matrix(shift: f64) -> Mat6 {
        Mat6::from_fn(|i, j| {
            let (i, j) = (i as f64, j as f64);
            (1.0 + 2.3 * i + 0.7 * j + 0.31 * i * j).sin() + shift * (i + 2.0 * j)
        })
    }

    #[test]
    fn partial_pivoting_solves_and_gives_the_determinant() {
        let a = test_matrix(0.0);
        let lu = Lu6::new(rows(&a));
        let b = Vec6::new(1.0, -2.0, 3.0, 0.5, -1.5, 2.5);
        let x = lu.solve(&b).expect("regular");
        assert!((a * x - b).norm() < 1e-12 * b.norm() * a.norm());
        let det = a.determinant();
        assert!((lu.determinant() - det).abs() < 1e-12 * det.abs());
    }

    #[test]
    fn a_reused_order_gives_the_same_factors_when_it_is_still_the_pivoting_order() {
        let a = test_matrix(0.0);
        let mut hint = PivotHint::default();
        let first = Lu6::with_hint(rows(&a), &mut hint);
        let stored = hint;
        // A small change keeps partial pivoting's order: both paths do the same arithmetic.
        let a2 = test_matrix(1e-6);
        let reused = Lu6::with_hint(rows(&a2), &mut hint);
        let fresh = Lu6::new(rows(&a2));
        assert_eq!(hint, stored, "the hint was accepted");
        assert_eq!(first.perm, fresh.perm);
        assert_eq!(reused.lu, fresh.lu);
        assert_eq!(reused.inv_diag, fresh.inv_diag);
        assert_eq!(reused.det, fresh.det);
    }

    #[test]
    fn an_order_that_needs_large_multipliers_is_replaced() {
        let mut a = test_matrix(0.0);
        // A small first pivot: the identity order would need multipliers ~1e3.
        a.row_mut(0).scale_mut(1e-3);
        let identity = PivotHint::of([0, 1, 2, 3, 4, 5], false);
        let fresh = Lu6::new(rows(&a));
        assert_ne!(fresh.perm, [0, 1, 2, 3, 4, 5], "the test needs pivoting");
        let mut hint = identity;
        let lu = Lu6::with_hint(rows(&a), &mut hint);
        assert_eq!(hint, PivotHint::of(fresh.perm, fresh.odd));
        assert_eq!(lu.lu, fresh.lu);
        // A zero pivot in the hinted order also falls back.
        let mut z = a;
        z[(0, 0)] = 0.0;
        let mut hint = identity;
        let lu = Lu6::with_hint(rows(&z), &mut hint);
        let b = Vec6::repeat(1.0);
        assert!((z * lu.solve(&b).expect("regular") - b).norm() < 1e-10);
    }

    #[test]
    fn a_singular_matrix_has_no_solution() {
        let mut a = test_matrix(0.0);
        let r = a.row(1).into_owned();
        a.set_row(4, &(r * 2.0));
        let mut hint = PivotHint::default();
        let lu = Lu6::with_hint(rows(&a), &mut hint);
        assert!(lu.determinant().abs() < 1e-10);
        let mut zero = a;
        zero.fill_column(2, 0.0);
        assert!(Lu6::new(rows(&zero)).solve(&Vec6::repeat(1.0)).is_none());
    }
}
