//! Base parameters: the combinations of the parameters that a stacked regressor identifies.
//!
//! The columns of the stacked regressor $W$ ($n\times p$) are scaled to unit norm,
//! $W_n = WD^{-1}$, and factored by Householder QR with column pivoting,
//! $W_nP = QR$ (at each step the remaining column of largest norm is taken). Its numerical rank
//! $r$ is the number of pivots with $|R_{ii}| > \epsilon|R_{00}|$ ([`BaseOptions::rank_tolerance`]).
//! With $P = [P_1, P_2]$ (the first $r$ pivots: the *independent* parameters $\theta_1$; the
//! others *dependent*, $\theta_2$) and $R = [R_{11}, R_{12}; 0, R_{22}]$, $W_2 \approx W_1K$ with
//! $K = D_1^{-1}R_{11}^{-1}R_{12}D_2$, so
//! $$W\theta \approx W_1\beta,\qquad \beta = \theta_1 + K\theta_2:$$
//! the base parameters $\beta$ are what the data determine; exact when $R_{22} = 0$ (a
//! structural dependency), an approximation of relative size $|R_{22}|$ otherwise.
//!
//! A column whose norm is at most [`ZERO_COLUMN`] of the largest is round-off of a parameter
//! the motion does not excite (the plate's first moment and inertia when the plate keeps its
//! orientation, as the linear delta's parallelograms make it: seen ~1e-14 of the largest) and
//! is taken as zero before the scaling, so its parameter is dependent, held at the prior.

use nalgebra::{DMatrix, DVector};

use super::error::IdentificationError;
use super::parameters::Parameter;

/// Options of [`base_parameters`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseOptions {
    /// A pivot counts while $|R_{ii}|/|R_{00}|$ exceeds this; in
    /// [[`MIN_RANK_TOLERANCE`], 1) (a smaller one counts round-off as rank). Default `1e-3`: on the
    /// sec2d-test robot the per-link masses' differences within a cluster (which act only
    /// through the plate's few-degree tilt) fall below it (seen ~2e-4), the parameters of the
    /// default set stay above it (seen ≥ 4e-3 on an excitation).
    pub rank_tolerance: f64,
}

/// The smallest [`BaseOptions::rank_tolerance`]: pivots below a few units of round-off are
/// noise, whatever the tolerance.
pub const MIN_RANK_TOLERANCE: f64 = 1e-14;

impl BaseOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming `base.rank_tolerance` when it is not in
    /// [[`MIN_RANK_TOLERANCE`], 1).
    pub fn validate(&self) -> Result<(), IdentificationError> {
        let t = self.rank_tolerance;
        if !(t.is_finite() && (MIN_RANK_TOLERANCE..1.0).contains(&t)) {
            return Err(IdentificationError::invalid(
                "base.rank_tolerance",
                format!("must be in [{MIN_RANK_TOLERANCE:e}, 1) (got {t})"),
            ));
        }
        Ok(())
    }
}

impl Default for BaseOptions {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-3,
        }
    }
}

/// The base parameters of a stacked regressor.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseParameters {
    /// Indices (into the parameter list) of the independent parameters, in pivot order.
    pub independent: Vec<usize>,
    /// Indices of the dependent parameters, in pivot order.
    pub dependent: Vec<usize>,
    /// $K$ ($r \times (p - r)$): $\beta_i = \theta_{a_i} + \sum_j K_{ij}\theta_{d_j}$ with
    /// $a$ = `independent`, $d$ = `dependent`.
    pub coefficients: DMatrix<f64>,
    /// $K$ for unit-norm columns, $R_{11}^{-1}R_{12}$: entry $(i, j)$ is how much of dependent
    /// column $j$ (scaled to unit norm) independent column $i$ (likewise) stands for.
    pub normalised: DMatrix<f64>,
    /// $|R_{ii}|/|R_{00}|$ of every pivot, in pivot order (length $p$).
    pub pivot_ratios: Vec<f64>,
}

/// A column of the regressor counts as zero when its norm is at most this fraction of the
/// largest column's (round-off is ~1e-14 of it on the linear delta; the smallest excited
/// column of the sec2d-test robot's excitation, the plate inertia's on a plate tilting by
/// degrees, is ~4e-5 of it).
pub const ZERO_COLUMN: f64 = 1e-10;

/// A dependent parameter counts as part of a base parameter in [`BaseParameters::words`] when
/// its normalised coefficient exceeds this.
pub const MEMBER_THRESHOLD: f64 = 0.1;

impl BaseParameters {
    /// The numerical rank $r$.
    #[must_use]
    pub fn rank(&self) -> usize {
        self.independent.len()
    }

    /// $\beta$ of full parameter values `theta` (length $p$).
    #[must_use]
    pub fn of(&self, theta: &[f64]) -> Vec<f64> {
        self.independent
            .iter()
            .enumerate()
            .map(|(i, &ind)| {
                theta[ind]
                    + self
                        .dependent
                        .iter()
                        .enumerate()
                        .map(|(j, &d)| self.coefficients[(i, j)] * theta[d])
                        .sum::<f64>()
            })
            .collect()
    }

    /// The parameters for base values `beta` with the dependent ones at `theta_prior`'s:
    /// $\theta_2 = \theta_{2,prior}$, $\theta_1 = \beta - K\theta_{2,prior}$.
    #[must_use]
    pub fn parameters(&self, beta: &[f64], theta_prior: &[f64]) -> Vec<f64> {
        let mut theta = theta_prior.to_vec();
        for (i, &ind) in self.independent.iter().enumerate() {
            theta[ind] = beta[i]
                - self
                    .dependent
                    .iter()
                    .enumerate()
                    .map(|(j, &d)| self.coefficients[(i, j)] * theta_prior[d])
                    .sum::<f64>();
        }
        theta
    }

    /// Each base parameter as a formula in the parameters' names, e.g. `m_l2 + 1.002 m_l3`
    /// (terms whose normalised coefficient is below `1e-3` are left out).
    #[must_use]
    pub fn formulas(&self, parameters: &[Parameter]) -> Vec<String> {
        self.independent
            .iter()
            .enumerate()
            .map(|(i, &ind)| {
                let mut s = parameters[ind].name();
                for (j, &d) in self.dependent.iter().enumerate() {
                    let k = self.coefficients[(i, j)];
                    if self.normalised[(i, j)].abs() > 1e-3 {
                        let sign = if k < 0.0 { '-' } else { '+' };
                        s.push_str(&format!(" {sign} {:.4} {}", k.abs(), parameters[d].name()));
                    }
                }
                s
            })
            .collect()
    }

    /// The base parameters in words: one line per base parameter that combines several
    /// parameters ("link 2 mass and link 3 mass: only their sum (m_l2 + 1.0002 m_l3)"), one
    /// line for the parameters identified alone, and one per dependent parameter that no base
    /// parameter contains ("… not identifiable: held at the prior"). A dependent parameter is
    /// a member of a base parameter when its normalised coefficient exceeds
    /// [`MEMBER_THRESHOLD`]; smaller terms stay in the formula.
    #[must_use]
    pub fn words(&self, parameters: &[Parameter]) -> Vec<String> {
        let formulas = self.formulas(parameters);
        let mut lines = Vec::new();
        let mut alone = Vec::new();
        for (i, &ind) in self.independent.iter().enumerate() {
            let mut members: Vec<(usize, f64)> = std::iter::once((ind, 1.0))
                .chain(
                    self.dependent
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| self.normalised[(i, *j)].abs() > MEMBER_THRESHOLD)
                        .map(|(j, &d)| (d, self.coefficients[(i, j)])),
                )
                .collect();
            members.sort_by_key(|(p, _)| *p);
            if members.len() == 1 {
                alone.push((ind, parameters[ind].name()));
                continue;
            }
            let names: Vec<String> = members
                .iter()
                .map(|(p, _)| parameters[*p].words())
                .collect();
            let sum = members.iter().all(|(_, k)| (k - 1.0).abs() < 0.05);
            let what = if sum {
                "only their sum"
            } else {
                "only this combination"
            };
            lines.push(format!("{}: {what} ({})", join_words(&names), formulas[i]));
        }
        for (j, &d) in self.dependent.iter().enumerate() {
            let used = (0..self.rank()).any(|i| self.normalised[(i, j)].abs() > MEMBER_THRESHOLD);
            if !used {
                lines.push(format!(
                    "{}: not identifiable, held at the prior",
                    parameters[d].words()
                ));
            }
        }
        if !alone.is_empty() {
            alone.sort();
            let names: Vec<String> = alone.into_iter().map(|(_, n)| n).collect();
            lines.insert(0, format!("identified alone: {}", names.join(", ")));
        }
        lines
    }
}

fn join_words(names: &[String]) -> String {
    match names {
        [] => String::new(),
        [a] => a.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// $\sum_i a_ib_i$ in four interleaved partial sums (independent additions pipeline; the
/// rounding differs from one running sum only at round-off level).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            s[l] += x[l] * y[l];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// `col -= f v` and returns $\sum_{i \ge 1}$ col$_i^2$ of the result (the column's norm below
/// the current row, for the next pivot), in four partial sums as [`dot`].
#[inline]
fn reflect_and_norm(col: &mut [f64], v: &[f64], f: f64) -> f64 {
    let Some((c0, rest)) = col.split_first_mut() else {
        return 0.0;
    };
    *c0 -= f * v[0];
    let v = &v[1..];
    let mut s = [0.0; 4];
    let mut tail = 0.0;
    let mut cc = rest.chunks_exact_mut(4);
    let mut cv = v.chunks_exact(4);
    for (c, x) in (&mut cc).zip(&mut cv) {
        for l in 0..4 {
            c[l] -= f * x[l];
            s[l] += c[l] * c[l];
        }
    }
    for (c, x) in cc.into_remainder().iter_mut().zip(cv.remainder()) {
        *c -= f * x;
        tail += *c * *c;
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// Householder QR with column pivoting of `a` ($n\times p$, overwritten), applied to `rhs` as
/// well ($Q^T b$). Returns $R$ ($p\times p$; rows beyond $n$ zero) and the pivot order. The
/// pivot is the remaining column of largest norm below the current row, recomputed from the
/// reflected entries at every step (no downdating error).
pub(crate) fn qr_pivoted(
    a: &mut DMatrix<f64>,
    mut rhs: Option<&mut DVector<f64>>,
) -> (DMatrix<f64>, Vec<usize>) {
    let (n, p) = a.shape();
    let mut perm: Vec<usize> = (0..p).collect();
    let steps = n.min(p);
    let mut norms: Vec<f64> = (0..p)
        .map(|j| {
            let c = &a.as_slice()[j * n..(j + 1) * n];
            dot(c, c)
        })
        .collect();
    let mut v = Vec::with_capacity(n);
    for k in 0..steps {
        let mut best = k;
        let mut best_norm = -1.0;
        for (j, &value) in norms.iter().enumerate().skip(k) {
            if value > best_norm {
                best_norm = value;
                best = j;
            }
        }
        if best != k {
            a.swap_columns(k, best);
            perm.swap(k, best);
            norms.swap(k, best);
        }
        let norm = best_norm.sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if a[(k, k)] > 0.0 { -norm } else { norm };
        // v = x − alpha e1; H = I − 2 v vᵀ / (vᵀv).
        let data = a.as_mut_slice();
        v.clear();
        v.extend_from_slice(&data[k * n + k..(k + 1) * n]);
        v[0] -= alpha;
        let vv = dot(&v, &v);
        if vv == 0.0 {
            continue;
        }
        for j in k..p {
            let col = &mut data[j * n + k..(j + 1) * n];
            let f = 2.0 * dot(&v, col) / vv;
            norms[j] = reflect_and_norm(col, &v, f);
        }
        if let Some(b) = rhs.as_deref_mut() {
            let col = &mut b.as_mut_slice()[k..n];
            let f = 2.0 * dot(&v, col) / vv;
            reflect_and_norm(col, &v, f);
        }
    }
    let r = DMatrix::from_fn(p, p, |i, j| if i <= j && i < n { a[(i, j)] } else { 0.0 });
    (r, perm)
}

/// Solves the upper-triangular $R_{[0..r,0..r]}X = B$ by back substitution.
pub(crate) fn back_substitute(r: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let n = b.nrows();
    let mut x = b.clone();
    for c in 0..b.ncols() {
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| r[(i, j)] * x[(j, c)]).sum();
            x[(i, c)] = (x[(i, c)] - s) / r[(i, i)];
        }
    }
    x
}

/// The base parameters of the stacked regressor `w` (rows: equations, columns: parameters).
///
/// # Errors
/// [`IdentificationError::Invalid`] for a matrix without columns, a non-finite entry (named
/// by its row and column), column norms so far apart that the coefficients $K$ overflow, or
/// an invalid [`BaseOptions::rank_tolerance`].
pub fn base_parameters(
    w: &DMatrix<f64>,
    options: &BaseOptions,
) -> Result<BaseParameters, IdentificationError> {
    Ok(factor(w, None, options)?.base)
}

/// The first non-finite entry of `w`, as `(row, column)`.
pub(crate) fn first_non_finite(w: &DMatrix<f64>) -> Option<(usize, usize)> {
    let n = w.nrows();
    w.as_slice()
        .iter()
        .position(|v| !v.is_finite())
        .map(|i| (i % n.max(1), i / n.max(1)))
}

/// The Euclidean norm of column `j` of `w`: nalgebra's (the sum of squares), unless its squares
/// overflow or underflow, then [`scaled_norm`] (the same results as before on ordinary data).
pub(crate) fn column_norm(w: &DMatrix<f64>, j: usize) -> f64 {
    let plain = w.column(j).norm();
    if plain.is_finite() && plain > 1e-150 {
        plain
    } else {
        let n = w.nrows();
        scaled_norm(&w.as_slice()[j * n..(j + 1) * n])
    }
}

/// The Euclidean norm of `x` without overflow or underflow of its squares: scaled by the
/// largest magnitude (finite entries give a finite norm up to $\sqrt n$ times `f64::MAX`).
pub(crate) fn scaled_norm(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * x.iter().map(|v| (v / m) * (v / m)).sum::<f64>().sqrt()
}

/// The factorisation behind [`base_parameters`], for the least squares on the base columns:
/// the first $r$ Householder steps of the pivoted QR are the QR of the independent columns
/// (in pivot order), so $W_1 = Q_1R_{11}$ and $Q_1^Ty$ come with it.
pub(crate) struct Factored {
    /// The base parameters.
    pub base: BaseParameters,
    /// $R_{11}$ of the column-normalised independent columns ($r\times r$, pivot order).
    pub r11: DMatrix<f64>,
    /// The first $r$ entries of $Q^Ty$ (zero without a right-hand side).
    pub qty: Vec<f64>,
    /// The norms of the independent columns (pivot order).
    pub norms: Vec<f64>,
}

/// Factors `w` (and `y`, if given) as described on [`Factored`].
///
/// # Errors
/// As [`base_parameters`]; a non-finite entry of `y` names `y[i]`.
pub(crate) fn factor(
    w: &DMatrix<f64>,
    y: Option<&DVector<f64>>,
    options: &BaseOptions,
) -> Result<Factored, IdentificationError> {
    options.validate()?;
    let (n, p) = w.shape();
    if p == 0 {
        return Err(IdentificationError::invalid(
            "w",
            "the regressor has no columns (no parameter)",
        ));
    }
    if let Some((i, j)) = first_non_finite(w) {
        return Err(IdentificationError::invalid(
            format!("w[({i}, {j})]"),
            format!("must be finite (got {})", w[(i, j)]),
        ));
    }
    if let Some(i) = y.and_then(|y| y.iter().position(|v| !v.is_finite())) {
        return Err(IdentificationError::invalid(
            format!("y[{i}]"),
            "must be finite",
        ));
    }
    let mut norms: Vec<f64> = (0..p).map(|j| column_norm(w, j)).collect();
    let mut a = w.clone();
    // Round-off columns are zero columns: normalised, they would be unit columns of noise,
    // independent of everything, and their parameters "identified" at any value.
    let largest = norms.iter().fold(0.0_f64, |m, v| m.max(*v));
    for (j, norm) in norms.iter_mut().enumerate() {
        if *norm <= ZERO_COLUMN * largest {
            a.column_mut(j).fill(0.0);
            *norm = 0.0;
        }
    }
    for (j, &norm) in norms.iter().enumerate() {
        if norm > 0.0 {
            let inverse = 1.0 / norm;
            if inverse.is_finite() {
                a.column_mut(j).scale_mut(inverse);
            } else {
                // The reciprocal of a tiny norm overflows: divide.
                a.column_mut(j).apply(|v| *v /= norm);
            }
        }
    }
    let mut rhs = y.cloned();
    let (r, perm) = qr_pivoted(&mut a, rhs.as_mut());
    let r00 = r[(0, 0)].abs();
    let pivot_ratios: Vec<f64> = (0..p)
        .map(|i| {
            if r00 > 0.0 {
                r[(i, i)].abs() / r00
            } else {
                0.0
            }
        })
        .collect();
    // At most min(n, p) pivots: R has no more non-zero rows.
    let rank = pivot_ratios
        .iter()
        .take(n.min(p))
        .take_while(|x| **x > options.rank_tolerance)
        .count();
    let r11 = r.view((0, 0), (rank, rank)).into_owned();
    let r12 = r.view((0, rank), (rank, p - rank)).into_owned();
    let kn = back_substitute(&r11, &r12);
    let independent: Vec<usize> = perm[..rank].to_vec();
    let dependent: Vec<usize> = perm[rank..].to_vec();
    let coefficients = DMatrix::from_fn(rank, p - rank, |i, j| {
        let d1 = norms[independent[i]];
        let d2 = norms[dependent[j]];
        if d1 > 0.0 { kn[(i, j)] * d2 / d1 } else { 0.0 }
    });
    if let Some(k) = coefficients.iter().position(|v| !v.is_finite()) {
        let (i, j) = (k % rank, k / rank);
        return Err(IdentificationError::invalid(
            "w",
            format!(
                "the coefficient of parameter {} in base parameter {i} overflows: the column norms ({:e}, {:e}) are too far apart; scale the columns",
                dependent[j], norms[dependent[j]], norms[independent[i]]
            ),
        ));
    }
    let qty = rhs.map_or_else(|| vec![0.0; rank], |b| b.as_slice()[..rank].to_vec());
    let independent_norms = independent.iter().map(|&j| norms[j]).collect();
    Ok(Factored {
        base: BaseParameters {
            independent,
            dependent,
            coefficients,
            normalised: kn,
            pivot_ratios,
        },
        r11,
        qty,
        norms: independent_norms,
    })
}
