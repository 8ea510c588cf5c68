//! Small dense symmetric matrices (the normal matrices of the calibration fits, $n \le$ a few
//! dozen): eigenvalues without eigenvectors, and the diagonal of the inverse of a positive
//! definite matrix. Both are what the identifiability analysis needs in the usual
//! (well-posed) case, at a fraction of the cost of a full eigen-decomposition.

use nalgebra::DMatrix;

/// Most implicit QL sweeps per eigenvalue before [`eigenvalues`] gives up.
const MAX_SWEEPS: usize = 60;

/// The eigenvalues of the symmetric matrix `a` (only its lower triangle is read), unsorted:
/// Householder reduction to tridiagonal form, then the implicit QL iteration with Wilkinson
/// shifts (EISPACK `tred1`/`tql1`; Press et al., *Numerical Recipes*, §11.2–11.3). Backward
/// stable: each eigenvalue is exact for a matrix within a few $\varepsilon \lVert a\rVert$ of `a`.
/// `None` when the iteration does not converge (not seen on finite input) or `a` is not
/// square. For matrices scaled to entries of order 1 (the rotations use `sqrt(f² + g²)`, not
/// the overflow-safe but slow `hypot`).
#[must_use]
pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<f64>> {
    let n = a.nrows();
    if a.ncols() != n {
        return None;
    }
    // Row-major copy: row i is a.column(i) (symmetric).
    let mut w = a.as_slice().to_vec();
    let (mut d, mut e) = tridiagonalise(&mut w, n);
    ql_implicit(&mut d, &mut e)?;
    Some(d)
}

/// The singular values of a matrix $J$ from its normal matrix `jtj` $= J^TJ$, descending:
/// the square roots of [`eigenvalues`] clipped at 0 (nalgebra's eigenvalues should the QL
/// iteration not converge).
#[must_use]
pub(crate) fn singular_values_of_normal(jtj: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = eigenvalues(jtj)
        .unwrap_or_else(|| jtj.symmetric_eigenvalues().as_slice().to_vec())
        .iter()
        .map(|lam| lam.max(0.0).sqrt())
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// Householder reduction of the `n`×`n` row-major `w` (lower triangle; overwritten) to a
/// tridiagonal matrix with diagonal `d` and sub-diagonal `e[1..]` (`e[0] = 0`).
fn tridiagonalise(w: &mut [f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut d = vec![0.0; n];
    let mut e = vec![0.0; n];
    for i in (1..n).rev() {
        let l = i - 1;
        let scale: f64 = w[i * n..=i * n + l].iter().map(|v| v.abs()).sum();
        if l == 0 || scale == 0.0 {
            e[i] = w[i * n + l];
            continue;
        }
        let mut h = 0.0;
        for k in 0..=l {
            w[i * n + k] /= scale;
            h += w[i * n + k] * w[i * n + k];
        }
        let f = w[i * n + l];
        let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
        e[i] = scale * g;
        h -= f * g;
        w[i * n + l] = f - g;
        let mut f = 0.0;
        for j in 0..=l {
            let mut g = 0.0;
            for k in 0..=j {
                g += w[j * n + k] * w[i * n + k];
            }
            for k in j + 1..=l {
                g += w[k * n + j] * w[i * n + k];
            }
            e[j] = g / h;
            f += e[j] * w[i * n + j];
        }
        let hh = f / (h + h);
        for j in 0..=l {
            let f = w[i * n + j];
            let g = e[j] - hh * f;
            e[j] = g;
            for k in 0..=j {
                w[j * n + k] -= f * e[k] + g * w[i * n + k];
            }
        }
    }
    for i in 0..n {
        d[i] = w[i * n + i];
    }
    (d, e)
}

/// The eigenvalues of the tridiagonal matrix (`d`, `e[1..]`) into `d`; `e` is destroyed.
fn ql_implicit(d: &mut [f64], e: &mut [f64]) -> Option<()> {
    let n = d.len();
    if n == 0 {
        return Some(());
    }
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    for l in 0..n {
        let mut sweeps = 0;
        loop {
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            sweeps += 1;
            if sweeps > MAX_SWEEPS {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut deflated = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    deflated = true;
                    break;
                }
                let inv_r = 1.0 / r;
                s = f * inv_r;
                c = g * inv_r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
            }
            if deflated {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Some(())
}

/// The diagonal of $a^{-1}$ for a symmetric positive definite `a` (lower triangle read), from
/// its Cholesky factor $a = LL^T$: $(a^{-1})_{pp} = \sum_i (L^{-1})_{ip}^2$. `None` when a pivot
/// is not positive (not positive definite to working precision).
#[must_use]
pub(crate) fn inverse_diagonal(a: &DMatrix<f64>) -> Option<Vec<f64>> {
    let n = a.nrows();
    // Row-major L: row i holds L[i][0..=i].
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let (row_j, _) = l.split_at(j * n + j);
        let pivot = a[(j, j)] - row_j[j * n..].iter().map(|v| v * v).sum::<f64>();
        if !(pivot > 0.0) {
            return None;
        }
        let ljj = pivot.sqrt();
        l[j * n + j] = ljj;
        for i in j + 1..n {
            let dot: f64 = l[i * n..i * n + j]
                .iter()
                .zip(&l[j * n..j * n + j])
                .map(|(x, y)| x * y)
                .sum();
            l[i * n + j] = (a[(i, j)] - dot) / ljj;
        }
    }
    // Z = L^{-1}, lower triangular, column by column: L z_p = e_p.
    let mut diag = vec![0.0; n];
    let mut z = vec![0.0; n];
    for p in 0..n {
        z[p] = 1.0 / l[p * n + p];
        let mut sum = z[p] * z[p];
        for i in p + 1..n {
            let dot: f64 = l[i * n + p..i * n + i]
                .iter()
                .zip(&z[p..i])
                .map(|(x, y)| x * y)
                .sum();
            z[i] = -dot / l[i * n + i];
            sum += z[i] * z[i];
        }
        diag[p] = sum;
    }
    Some(diag)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn random_symmetric(n: usize, rng: &mut StdRng) -> DMatrix<f64> {
        let b = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        &b + b.transpose()
    }

    #[test]
    fn eigenvalues_equal_nalgebra_on_random_matrices() {
        let mut rng = StdRng::seed_from_u64(3);
        for n in 1..=16 {
            for _ in 0..20 {
                let a = random_symmetric(n, &mut rng);
                let mut ours = eigenvalues(&a).expect("converges");
                let mut theirs: Vec<f64> =
                    a.clone().symmetric_eigenvalues().iter().copied().collect();
                ours.sort_by(f64::total_cmp);
                theirs.sort_by(f64::total_cmp);
                let norm = a.norm();
                for (x, y) in ours.iter().zip(&theirs) {
                    assert!((x - y).abs() <= 1e-13 * norm, "n {n}: {x} vs {y}");
                }
            }
        }
    }

    #[test]
    fn eigenvalues_of_a_rotated_diagonal_matrix_are_its_diagonal() {
        let mut rng = StdRng::seed_from_u64(5);
        let n = 9;
        let q = random_symmetric(n, &mut rng).qr().q();
        let lam: Vec<f64> = (0..n).map(|k| 10f64.powi(-(k as i32))).collect();
        let a =
            &q * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lam.clone())) * q.transpose();
        let mut ours = eigenvalues(&a).expect("converges");
        ours.sort_by(|a, b| b.total_cmp(a));
        for (x, y) in ours.iter().zip(&lam) {
            assert!((x - y).abs() <= 1e-14, "{x} vs {y}");
        }
    }

    #[test]
    fn inverse_diagonal_equals_the_inverse_and_refuses_an_indefinite_matrix() {
        let mut rng = StdRng::seed_from_u64(7);
        for n in 1..=15 {
            let b = DMatrix::from_fn(n + 2, n, |_, _| rng.random_range(-1.0..1.0));
            let a = b.transpose() * &b;
            let inv = a.clone().try_inverse().expect("invertible");
            let ours = inverse_diagonal(&a).expect("positive definite");
            for p in 0..n {
                assert!(
                    (ours[p] - inv[(p, p)]).abs() <= 1e-10 * inv[(p, p)].abs(),
                    "n {n} p {p}"
                );
            }
        }
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(inverse_diagonal(&indefinite).is_none());
    }
}
