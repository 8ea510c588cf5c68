//! Calibration-pose design: observability indices of a pose set, and the greedy D-optimal choice
//! of $N$ poses from a candidate set, so that a lab measures fewer poses for the same accuracy.
//!
//! Everything is computed on the σ-scaled identification Jacobian $J_s$ (rows: the measured
//! coordinates of each pose; columns: the parameters times their prior σ, e.g.
//! [`super::general_jacobian::identification_jacobian`]) restricted to its identifiable
//! subspace: with $V_r$ the $r$ right singular vectors of the *candidate set's* $J_s$ above the
//! rank tolerance, a pose set is judged by the singular values $s_1 \ge \dots \ge s_r$ of
//! $J_s V_r$ (the gauges and the splits no pose can see are left out, so they do not make every
//! set look singular).
//!
//! Observability indices [Borm & Menq 1991; Nahvi & Hollerbach 1996], for $N$ poses:
//! - $O_1 = (s_1 s_2 \cdots s_r)^{1/r} / \sqrt N$ — the D-optimality criterion (volume of the
//!   confidence ellipsoid), per pose;
//! - $O_2 = s_1/s_r$ — the condition number (the O2; Borm–Menq use its inverse);
//! - $O_3 = s_r$ — the minimum singular value (the worst-determined combination);
//! - $O_4 = s_r^2/s_1$ — the noise amplification index.
//!
//! The design maximises $\log\det(J_s^TJ_s)$ in the subspace greedily: starting from a small
//! ridge $\varepsilon I$, each step adds the candidate $k$ with the largest gain
//! $\log\det(I_m + B_k M^{-1} B_k^T)$ ($B_k$ the candidate's $m$ rows of $J_s V_r$, $M$ the
//! information so far), and every candidate's $B_k M^{-1} B_k^T$ is updated by the rank-$m$
//! Woodbury identity — $9r$ multiply-adds per candidate and step for $m = 3$.

use nalgebra::DMatrix;
use serde::Serialize;
use thiserror::Error;

use super::general_identify::subspace_of_normal;
use super::general_jacobian::{JacobianError, identification_jacobian};
use super::general_params::PriorSigmas;
use crate::math::Vec3;
use crate::robot::Robot;

/// Observability indices of a pose set (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Observability {
    /// Number of poses $N$.
    pub poses: usize,
    /// Dimension $r$ of the identifiable subspace the indices are computed in.
    pub rank: usize,
    /// $O_1 = (\prod s_i)^{1/r}/\sqrt N$, m (the scaled Jacobian's singular values are metres
    /// of measurement per prior σ).
    #[serde(rename = "o1_m")]
    pub o1: f64,
    /// $O_2 = s_1/s_r$, the condition number (`inf` when $s_r = 0$).
    pub o2_condition_number: f64,
    /// $O_3 = s_r$, m.
    #[serde(rename = "o3_min_singular_value_m")]
    pub o3_min_singular_value: f64,
    /// $O_4 = s_r^2/s_1$, m.
    #[serde(rename = "o4_noise_amplification_m")]
    pub o4_noise_amplification: f64,
    /// $\log\det$ of $J_s^TJ_s$ in the subspace, $2\sum\log s_i$ with $s_i$ in m (`-inf` when
    /// singular).
    pub log_det: f64,
}

/// Options of [`design_d_optimal`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignOptions {
    /// Singular values of the candidates' $J_s$ below this fraction of the largest are not
    /// identifiable. Default $10^{-6}$ (as the general calibration's rank tolerance); in
    /// [`RANK_TOLERANCE_RANGE`].
    pub rank_tolerance: f64,
    /// The ridge $\varepsilon$ that starts the greedy search, relative to the mean information
    /// per pose and direction ($\operatorname{tr}(J_s^TJ_s)/(N_c r)$). Default $10^{-6}$; in
    /// [`RIDGE_RANGE`].
    pub ridge: f64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-6,
            ridge: 1e-6,
        }
    }
}

/// Range of [`DesignOptions::rank_tolerance`].
pub const RANK_TOLERANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-12..=0.5;
/// Range of [`DesignOptions::ridge`]: the greedy search starts from $M^{-1} = I/\varepsilon$,
/// at most $10^{15}$ times the mean information.
pub const RIDGE_RANGE: std::ops::RangeInclusive<f64> = 1e-15..=1e3;

impl DesignOptions {
    /// Checks the options against [`RANK_TOLERANCE_RANGE`] and [`RIDGE_RANGE`].
    ///
    /// # Errors
    /// [`DesignError::InvalidOption`] naming the option.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (option, v, range) in [
            ("rank_tolerance", self.rank_tolerance, RANK_TOLERANCE_RANGE),
            ("ridge", self.ridge, RIDGE_RANGE),
        ] {
            if !range.contains(&v) {
                return Err(DesignError::InvalidOption {
                    option,
                    reason: format!(
                        "must be in [{:e}, {:e}] (got {v:e})",
                        range.start(),
                        range.end()
                    ),
                });
            }
        }
        Ok(())
    }
}

/// A designed pose set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Design {
    /// Indices of the chosen candidates, in the order they were chosen (always as many as
    /// requested).
    pub selected: Vec<usize>,
    /// The indices of the chosen set.
    pub design: Observability,
    /// The indices of the whole candidate set.
    pub candidates: Observability,
}

/// Why no design could be made.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DesignError {
    /// The Jacobian does not hold whole poses, has no columns, or has a non-finite entry (or
    /// one so large that $J^TJ$ overflows).
    #[error(
        "the identification Jacobian ({rows} rows) is not {rows_per_pose} finite rows per pose \
         with at least one column (and a finite J^TJ)"
    )]
    InvalidJacobian {
        /// Rows of the Jacobian.
        rows: usize,
        /// Rows per pose.
        rows_per_pose: usize,
    },
    /// More poses asked for than there are candidates.
    #[error("{requested} poses requested from {candidates} candidates")]
    TooFewCandidates {
        /// Poses requested.
        requested: usize,
        /// Candidates given.
        candidates: usize,
    },
    /// The requested poses measure fewer coordinates than there are identifiable combinations.
    #[error(
        "{requested} poses give {equations} equations, fewer than the {rank} identifiable \
         combinations: ask for at least {minimum}"
    )]
    TooFewPoses {
        /// Poses requested.
        requested: usize,
        /// Equations they give.
        equations: usize,
        /// Identifiable combinations.
        rank: usize,
        /// The fewest poses that could identify them.
        minimum: usize,
    },
    /// The candidates identify nothing.
    #[error("the candidate poses identify no parameter combination")]
    NothingIdentifiable,
    /// The Jacobian of a candidate could not be evaluated.
    #[error(transparent)]
    Jacobian(#[from] JacobianError),
    /// An option is outside its range.
    #[error("option `{option}` {reason}")]
    InvalidOption {
        /// The option (`rank_tolerance`, `ridge`, `priors.length_m`, …).
        option: &'static str,
        /// Its range and the value given.
        reason: String,
    },
    /// The subspace basis does not fit the Jacobian: it must have as many rows as the Jacobian
    /// has columns, at least one column, and finite entries.
    #[error(
        "the subspace basis ({basis_rows}×{basis_cols}) does not fit a Jacobian of {columns} \
         columns (finite, at least one basis column)"
    )]
    BasisShape {
        /// Columns of the Jacobian (parameters).
        columns: usize,
        /// Rows of the basis.
        basis_rows: usize,
        /// Columns of the basis.
        basis_cols: usize,
    },
    /// A pose index is not a candidate.
    #[error("pose index {index} is out of range ({candidates} candidates)")]
    IndexOutOfRange {
        /// The index (0-based).
        index: usize,
        /// Number of candidates.
        candidates: usize,
    },
    /// The greedy search lost the positive definiteness of its information matrix even after
    /// forming it anew (not seen on finite input within the option ranges).
    #[error("the greedy design became numerically singular after {chosen} of {requested} poses")]
    Degenerate {
        /// Poses chosen when it stopped.
        chosen: usize,
        /// Poses requested.
        requested: usize,
    },
}

/// $J^TJ$ of `jacobian`, or [`DesignError::InvalidJacobian`] when it is empty or not finite
/// (no eigen-solver is asked to work on it then).
fn normal_of(jacobian: &DMatrix<f64>, m: usize) -> Result<DMatrix<f64>, DesignError> {
    let invalid = DesignError::InvalidJacobian {
        rows: jacobian.nrows(),
        rows_per_pose: m,
    };
    if jacobian.ncols() == 0 || !crate::math::finite_values(jacobian.as_slice()) {
        return Err(invalid);
    }
    let jtj = jacobian.tr_mul(jacobian);
    if crate::math::finite_values(jtj.as_slice()) {
        Ok(jtj)
    } else {
        Err(invalid)
    }
}

/// The identifiable subspace $V_r$ of the rows of `jacobian`.
fn subspace(
    jacobian: &DMatrix<f64>,
    m: usize,
    tolerance: f64,
) -> Result<DMatrix<f64>, DesignError> {
    Ok(subspace_of_normal(&normal_of(jacobian, m)?, tolerance).basis)
}

/// The indices of a set of $N$ poses whose scaled Jacobian rows are `jacobian`, in the subspace
/// `basis` ($V_r$, parameters × $r$).
///
/// # Errors
/// [`DesignError::BasisShape`] when `basis` has not as many rows as `jacobian` has columns,
/// no column, or a non-finite entry; [`DesignError::InvalidJacobian`] when `jacobian` is empty
/// or not finite (or its products overflow).
pub fn observability(
    jacobian: &DMatrix<f64>,
    basis: &DMatrix<f64>,
    poses: usize,
) -> Result<Observability, DesignError> {
    let r = basis.ncols();
    if basis.nrows() != jacobian.ncols() || r == 0 || !crate::math::finite_values(basis.as_slice())
    {
        return Err(DesignError::BasisShape {
            columns: jacobian.ncols(),
            basis_rows: basis.nrows(),
            basis_cols: r,
        });
    }
    let invalid = DesignError::InvalidJacobian {
        rows: jacobian.nrows(),
        rows_per_pose: 0,
    };
    if jacobian.nrows() == 0 || !crate::math::finite_values(jacobian.as_slice()) {
        return Err(invalid);
    }
    let reduced = jacobian * basis;
    let normal = reduced.tr_mul(&reduced);
    if !crate::math::finite_values(normal.as_slice()) {
        return Err(invalid);
    }
    let s = super::symmetric::singular_values_of_normal(&normal);
    // A normal matrix whose eigenvalues span more than the floating-point range (columns
    // scaled by 10³⁰ against 10⁻³) gives singular values of inf or NaN: no measure exists.
    if s.iter().any(|v| !v.is_finite() || *v < 0.0) {
        return Err(invalid);
    }
    let (top, bottom) = (
        s.first().copied().unwrap_or(0.0),
        s.last().copied().unwrap_or(0.0),
    );
    let log_det = 2.0 * s.iter().map(|v| v.ln()).sum::<f64>();
    Ok(Observability {
        poses,
        rank: r,
        o1: (log_det / (2.0 * r as f64)).exp() / (poses.max(1) as f64).sqrt(),
        o2_condition_number: if bottom > 0.0 {
            top / bottom
        } else {
            f64::INFINITY
        },
        o3_min_singular_value: bottom,
        o4_noise_amplification: if top > 0.0 {
            bottom * bottom / top
        } else {
            0.0
        },
        log_det,
    })
}

/// The poses of a Jacobian with `m` rows per pose.
///
/// # Errors
/// [`DesignError::InvalidJacobian`] when `m` is 0 or does not divide the rows.
fn pose_count(jacobian: &DMatrix<f64>, m: usize) -> Result<usize, DesignError> {
    let rows = jacobian.nrows();
    if m == 0 || !rows.is_multiple_of(m) {
        return Err(DesignError::InvalidJacobian {
            rows,
            rows_per_pose: m,
        });
    }
    Ok(rows / m)
}

/// The rows of the poses `idx` of a Jacobian with `m` rows per pose.
///
/// # Errors
/// [`DesignError::InvalidJacobian`] when `m` is 0 or does not divide the rows;
/// [`DesignError::IndexOutOfRange`] for an index that is not a pose of `jacobian`.
pub fn pose_rows(
    jacobian: &DMatrix<f64>,
    m: usize,
    idx: &[usize],
) -> Result<DMatrix<f64>, DesignError> {
    let count = pose_count(jacobian, m)?;
    if let Some(&index) = idx.iter().find(|&&k| k >= count) {
        return Err(DesignError::IndexOutOfRange {
            index,
            candidates: count,
        });
    }
    Ok(DMatrix::from_fn(
        m * idx.len(),
        jacobian.ncols(),
        |row, c| jacobian[(m * idx[row / m] + row % m, c)],
    ))
}

/// The state of the greedy search: $M^{-1}$ and every candidate's $C_k = B_k M^{-1} B_k^T$.
struct Greedy<'a> {
    /// $B = J_s V_r$, normalised to a mean information of 1 per pose and direction.
    b: &'a DMatrix<f64>,
    m: usize,
    eps: f64,
    m_inv: DMatrix<f64>,
    c: Vec<DMatrix<f64>>,
}

impl<'a> Greedy<'a> {
    fn new(b: &'a DMatrix<f64>, m: usize, eps: f64, count: usize) -> Self {
        let r = b.ncols();
        let c = (0..count)
            .map(|k| {
                let bk = b.rows(m * k, m);
                bk * bk.transpose() / eps
            })
            .collect();
        Self {
            b,
            m,
            eps,
            m_inv: DMatrix::identity(r, r) / eps,
            c,
        }
    }

    /// The unchosen candidate with the largest gain $\log\det(I + C_k)$ (ties: the lowest
    /// index), or `None` when a gain is not a finite number $\ge 0$ (the updates lost the
    /// positive definiteness of $M$).
    fn best(&self, chosen: &[bool]) -> Option<usize> {
        let identity = DMatrix::<f64>::identity(self.m, self.m);
        let mut best: Option<(f64, usize)> = None;
        for k in (0..chosen.len()).filter(|&k| !chosen[k]) {
            let gain = (&identity + &self.c[k]).determinant().ln();
            if !(gain.is_finite() && gain >= -1e-9) {
                return None;
            }
            if best.is_none_or(|(g, _)| gain > g) {
                best = Some((gain, k));
            }
        }
        best.map(|(_, k)| k)
    }

    /// The rank-$m$ Woodbury update for the chosen candidate `j`: $M^{-1} \leftarrow M^{-1} -
    /// U S U^T$ with $U = M^{-1}B_j^T$, $S = (I + C_j)^{-1}$. `false` when $I + C_j$ is singular.
    fn add(&mut self, j: usize, chosen: &[bool]) -> bool {
        let m = self.m;
        let identity = DMatrix::<f64>::identity(m, m);
        let bj = self.b.rows(m * j, m).into_owned();
        let u = &self.m_inv * bj.transpose();
        let Some(s) = (&identity + &self.c[j]).try_inverse() else {
            return false;
        };
        for k in (0..chosen.len()).filter(|&k| !chosen[k]) {
            let w = self.b.rows(m * k, m) * &u;
            self.c[k] -= &w * &s * w.transpose();
        }
        self.m_inv -= &u * &s * u.transpose();
        true
    }

    /// Forms $M = \varepsilon I + \sum_{j\ \text{chosen}} B_j^TB_j$ anew, factors it
    /// (Cholesky, $M = LL^T$) and sets $M^{-1}$ and every $C_k = W_k^TW_k$ with
    /// $W_k = L^{-1}B_k^T$: positive semi-definite by construction. `false` when $M$ is not
    /// positive definite to working precision.
    fn refactor(&mut self, chosen: &[bool]) -> bool {
        let (m, r) = (self.m, self.b.ncols());
        let mut info = DMatrix::<f64>::identity(r, r) * self.eps;
        for j in (0..chosen.len()).filter(|&j| chosen[j]) {
            let bj = self.b.rows(m * j, m);
            info += bj.transpose() * bj;
        }
        let Some(ch) = info.cholesky() else {
            return false;
        };
        self.m_inv = ch.inverse();
        for k in (0..chosen.len()).filter(|&k| !chosen[k]) {
            let mut w = self.b.rows(m * k, m).transpose();
            // `l_dirty` holds L in its lower triangle (the upper one is not read).
            if !ch.l_dirty().solve_lower_triangular_mut(&mut w) {
                return false;
            }
            self.c[k] = w.tr_mul(&w);
        }
        true
    }
}

/// Chooses `n` of the candidate poses whose σ-scaled identification Jacobian is `jacobian`
/// (`m` = `rows_per_pose` rows per candidate) by greedy D-optimal selection in the
/// candidates' identifiable subspace (see the module documentation). Deterministic: ties go to
/// the lowest index.
///
/// The Woodbury updates lose the positive definiteness of the information in round-off when
/// it spans many decades (a small ridge, weakly identifiable combinations): a gain that is not
/// a finite number $\ge 0$ makes the search form $M$ anew and factor it (Cholesky) before it
/// goes on, so the design always has `n` poses.
///
/// # Errors
/// [`DesignError::InvalidOption`]; [`DesignError::InvalidJacobian`] (not whole poses, no
/// columns, not finite); [`DesignError::TooFewCandidates`];
/// [`DesignError::NothingIdentifiable`]; [`DesignError::TooFewPoses`] when $nm < r$;
/// [`DesignError::Degenerate`] should the information matrix formed anew not be positive
/// definite.
pub fn design_d_optimal(
    jacobian: &DMatrix<f64>,
    rows_per_pose: usize,
    n: usize,
    options: &DesignOptions,
) -> Result<Design, DesignError> {
    options.validate()?;
    let m = rows_per_pose;
    let count = pose_count(jacobian, m)?;
    if n > count || n == 0 {
        return Err(DesignError::TooFewCandidates {
            requested: n,
            candidates: count,
        });
    }
    let basis = subspace(jacobian, m, options.rank_tolerance)?;
    let r = basis.ncols();
    if r == 0 {
        return Err(DesignError::NothingIdentifiable);
    }
    if n * m < r {
        return Err(DesignError::TooFewPoses {
            requested: n,
            equations: n * m,
            rank: r,
            minimum: r.div_ceil(m),
        });
    }
    // B normalised to a mean information of 1 per pose and direction (log det gains do not
    // depend on the scale): the ridge ε is then the options' number, and M⁻¹ = I/ε finite.
    let mut b = jacobian * &basis;
    let trace: f64 = b.iter().map(|v| v * v).sum();
    b /= (trace / (count * r) as f64).sqrt();
    let mut greedy = Greedy::new(&b, m, options.ridge, count);
    let mut chosen = vec![false; count];
    let mut selected = Vec::with_capacity(n);
    while selected.len() < n {
        let j = match greedy.best(&chosen) {
            Some(j) => j,
            None => {
                let degenerate = DesignError::Degenerate {
                    chosen: selected.len(),
                    requested: n,
                };
                if !greedy.refactor(&chosen) {
                    return Err(degenerate);
                }
                greedy.best(&chosen).ok_or(degenerate)?
            }
        };
        chosen[j] = true;
        selected.push(j);
        if selected.len() < n && !greedy.add(j, &chosen) && !greedy.refactor(&chosen) {
            return Err(DesignError::Degenerate {
                chosen: selected.len(),
                requested: n,
            });
        }
    }
    let design = observability(&pose_rows(jacobian, m, &selected)?, &basis, selected.len())?;
    let candidates = observability(jacobian, &basis, count)?;
    Ok(Design {
        selected,
        design,
        candidates,
    })
}

/// The observability indices of the poses `q` of `robot`'s general model (TCP positions, prior
/// σ's `priors`), in the identifiable subspace of `reference_q` (the candidate set the indices
/// are compared within; pass `q` itself to judge a set on its own).
///
/// # Errors
/// [`DesignError::InvalidOption`] for options or prior σ's out of their ranges;
/// [`DesignError::Jacobian`] when a pose's forward kinematics fails; as [`observability`].
pub fn general_observability(
    robot: &Robot,
    q: &[Vec3],
    reference_q: &[Vec3],
    priors: &PriorSigmas,
    options: &DesignOptions,
) -> Result<Observability, DesignError> {
    options.validate()?;
    check_priors(priors)?;
    let reference = identification_jacobian(robot, reference_q, priors)?;
    let basis = subspace(&reference, 3, options.rank_tolerance)?;
    if basis.ncols() == 0 {
        return Err(DesignError::NothingIdentifiable);
    }
    let j = identification_jacobian(robot, q, priors)?;
    observability(&j, &basis, q.len())
}

/// Chooses `n` of the candidate cart positions `candidates` for calibrating `robot`'s general
/// model from TCP positions ([`design_d_optimal`] on
/// [`super::general_jacobian::identification_jacobian`] with the prior σ's `priors`).
///
/// # Errors
/// As [`design_d_optimal`]; [`DesignError::InvalidOption`] for prior σ's out of their range;
/// [`DesignError::Jacobian`] when a candidate's forward kinematics fails (leave unreachable
/// candidates out first).
pub fn design_general(
    robot: &Robot,
    candidates: &[Vec3],
    n: usize,
    priors: &PriorSigmas,
    options: &DesignOptions,
) -> Result<Design, DesignError> {
    check_priors(priors)?;
    let j = identification_jacobian(robot, candidates, priors)?;
    design_d_optimal(&j, 3, n, options)
}

/// [`PriorSigmas::validate`] as a [`DesignError::InvalidOption`].
fn check_priors(priors: &PriorSigmas) -> Result<(), DesignError> {
    priors.validate().map_err(|e| DesignError::InvalidOption {
        option: "priors",
        reason: e.to_string(),
    })
}

/// A random subset of `n` of `count` indices (for comparing a design with random pose sets),
/// from a seeded generator.
#[must_use]
pub fn random_subset(count: usize, n: usize, seed: u64) -> Vec<usize> {
    use rand::SeedableRng;
    use rand::seq::index::sample;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    sample(&mut rng, count, n.min(count)).into_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random Jacobian whose last two columns are combinations of the others (rank p − 2).
    fn jacobian(count: usize, m: usize, p: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut j = DMatrix::from_fn(count * m, p, |_, _| next());
        for row in 0..count * m {
            j[(row, p - 1)] = j[(row, 0)] + j[(row, 1)];
            j[(row, p - 2)] = 2.0 * j[(row, 2)];
        }
        j
    }

    /// The greedy Woodbury updates give the same choice as recomputing log det from scratch.
    #[test]
    fn greedy_updates_equal_a_brute_force_greedy_search() {
        let (count, m, p, n) = (40, 3, 9, 6);
        let j = jacobian(count, m, p, 3);
        let d = design_d_optimal(&j, m, n, &DesignOptions::default()).unwrap();
        let basis = subspace(&j, m, 1e-6).unwrap();
        assert_eq!(basis.ncols(), p - 2);
        let b = &j * &basis;
        let r = basis.ncols();
        let trace: f64 = b.iter().map(|v| v * v).sum();
        let eps = 1e-6 * trace / (count * r) as f64;
        let mut info = DMatrix::<f64>::identity(r, r) * eps;
        let mut chosen: Vec<usize> = Vec::new();
        for _ in 0..n {
            let best = (0..count)
                .filter(|k| !chosen.contains(k))
                .map(|k| {
                    let bk = b.rows(m * k, m);
                    ((&info + bk.transpose() * bk).determinant().ln(), k)
                })
                .fold((f64::NEG_INFINITY, 0), |a, x| if x.0 > a.0 { x } else { a });
            let bk = b.rows(m * best.1, m).into_owned();
            info += bk.transpose() * bk;
            chosen.push(best.1);
        }
        assert_eq!(d.selected, chosen);
        assert_eq!(d.design.rank, p - 2);
        assert!(d.design.o3_min_singular_value > 0.0);
    }

    #[test]
    fn indices_follow_their_definitions() {
        let j = jacobian(30, 3, 6, 9);
        let basis = subspace(&j, 3, 1e-6).unwrap();
        let o = observability(&j, &basis, 30).unwrap();
        let s = (&j * &basis).singular_values();
        let mut s: Vec<f64> = s.iter().copied().collect();
        s.sort_by(|a, b| b.total_cmp(a));
        let r = s.len();
        let geo = s.iter().product::<f64>().powf(1.0 / r as f64) / 30f64.sqrt();
        assert!((o.o1 - geo).abs() < 1e-12 * geo);
        assert!((o.o2_condition_number - s[0] / s[r - 1]).abs() < 1e-9 * o.o2_condition_number);
        assert!((o.o3_min_singular_value - s[r - 1]).abs() < 1e-12);
        assert!((o.o4_noise_amplification - s[r - 1] * s[r - 1] / s[0]).abs() < 1e-12);
    }

    #[test]
    fn bad_requests_are_refused() {
        let j = jacobian(10, 3, 9, 1);
        let o = DesignOptions::default();
        assert!(matches!(
            design_d_optimal(&j, 3, 11, &o),
            Err(DesignError::TooFewCandidates { .. })
        ));
        assert!(matches!(
            design_d_optimal(&j, 3, 2, &o),
            Err(DesignError::TooFewPoses { minimum: 3, .. })
        ));
        assert!(matches!(
            design_d_optimal(&j, 4, 2, &o),
            Err(DesignError::InvalidJacobian { .. })
        ));
        let mut nan = j.clone();
        nan[(0, 0)] = f64::NAN;
        assert!(matches!(
            design_d_optimal(&nan, 3, 5, &o),
            Err(DesignError::InvalidJacobian { .. })
        ));
        let zero = DMatrix::zeros(30, 4);
        assert_eq!(
            design_d_optimal(&zero, 3, 5, &o),
            Err(DesignError::NothingIdentifiable)
        );
    }

    #[test]
    fn random_subsets_are_distinct_indices() {
        let s = random_subset(100, 60, 4);
        let mut t = s.clone();
        t.sort_unstable();
        t.dedup();
        assert_eq!(t.len(), 60);
        assert!(t.iter().all(|&k| k < 100));
        assert_eq!(random_subset(100, 60, 4), s);
    }

    #[test]
    fn observability_of_a_rank_deficient_set_is_singular() {
        let j = jacobian(30, 3, 6, 2);
        let basis = subspace(&j, 3, 1e-6).unwrap();
        let few = pose_rows(&j, 3, &[0]).unwrap();
        let o = observability(&few, &basis, 1).unwrap();
        assert_eq!(o.rank, 4);
        assert!(o.o2_condition_number > 1e6, "{}", o.o2_condition_number);
    }
}
