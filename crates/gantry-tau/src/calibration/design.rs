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
    /// identifiable. Default $10^{-6}$ (as the general calibration's rank tolerance).
    pub rank_tolerance: f64,
    /// The ridge $\varepsilon$ that starts the greedy search, relative to the mean information
    /// per pose and direction ($\operatorname{tr}(J_s^TJ_s)/(N_c r)$). Default $10^{-6}$.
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

/// A designed pose set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Design {
    /// Indices of the chosen candidates, in the order they were chosen.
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
    /// The Jacobian does not hold whole poses, or has a non-finite entry.
    #[error(
        "the identification Jacobian ({rows} rows) is not {rows_per_pose} finite rows per pose"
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
}

/// The identifiable subspace $V_r$ of the rows of `jacobian`.
fn subspace(jacobian: &DMatrix<f64>, tolerance: f64) -> DMatrix<f64> {
    subspace_of_normal(&jacobian.tr_mul(jacobian), tolerance).basis
}

/// The indices of a set of $N$ poses whose scaled Jacobian rows are `jacobian`, in the subspace
/// `basis` ($V_r$, parameters × $r$).
#[must_use]
pub fn observability(jacobian: &DMatrix<f64>, basis: &DMatrix<f64>, poses: usize) -> Observability {
    let r = basis.ncols();
    let reduced = jacobian * basis;
    let s = super::symmetric::singular_values_of_normal(&reduced.tr_mul(&reduced));
    let (top, bottom) = (
        s.first().copied().unwrap_or(0.0),
        s.last().copied().unwrap_or(0.0),
    );
    let log_det = 2.0 * s.iter().map(|v| v.ln()).sum::<f64>();
    Observability {
        poses,
        rank: r,
        o1: (log_det / (2.0 * r.max(1) as f64)).exp() / (poses.max(1) as f64).sqrt(),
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
    }
}

/// The rows of the poses `idx` of a Jacobian with `m` rows per pose.
#[must_use]
pub fn pose_rows(jacobian: &DMatrix<f64>, m: usize, idx: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(m * idx.len(), jacobian.ncols(), |row, c| {
        jacobian[(m * idx[row / m] + row % m, c)]
    })
}

/// Chooses `n` of the candidate poses whose σ-scaled identification Jacobian is `jacobian`
/// (`m` = `rows_per_pose` rows per candidate) by greedy D-optimal selection in the
/// candidates' identifiable subspace (see the module documentation). Deterministic: ties go to
/// the lowest index.
///
/// # Errors
/// [`DesignError::InvalidJacobian`], [`DesignError::TooFewCandidates`],
/// [`DesignError::NothingIdentifiable`], [`DesignError::TooFewPoses`] when $nm < r$.
pub fn design_d_optimal(
    jacobian: &DMatrix<f64>,
    rows_per_pose: usize,
    n: usize,
    options: &DesignOptions,
) -> Result<Design, DesignError> {
    let m = rows_per_pose;
    let rows = jacobian.nrows();
    if m == 0 || !rows.is_multiple_of(m) || !crate::math::finite_values(jacobian.as_slice()) {
        return Err(DesignError::InvalidJacobian {
            rows,
            rows_per_pose: m,
        });
    }
    let count = rows / m;
    if n > count || n == 0 {
        return Err(DesignError::TooFewCandidates {
            requested: n,
            candidates: count,
        });
    }
    let basis = subspace(jacobian, options.rank_tolerance);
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
    let b = jacobian * &basis;
    let trace: f64 = b.iter().map(|v| v * v).sum();
    let eps = (options.ridge * trace / (count * r) as f64).max(f64::MIN_POSITIVE);
    // M⁻¹ and every candidate's C_k = B_k M⁻¹ B_kᵀ (m×m, row-major), from M = εI.
    let mut m_inv = DMatrix::<f64>::identity(r, r) / eps;
    let mut c: Vec<DMatrix<f64>> = (0..count)
        .map(|k| {
            let bk = b.rows(m * k, m);
            bk * bk.transpose() / eps
        })
        .collect();
    let mut chosen = vec![false; count];
    let mut selected = Vec::with_capacity(n);
    let identity = DMatrix::<f64>::identity(m, m);
    for _ in 0..n {
        let mut best = (f64::NEG_INFINITY, usize::MAX);
        for k in (0..count).filter(|&k| !chosen[k]) {
            let gain = (&identity + &c[k]).determinant().ln();
            if gain > best.0 {
                best = (gain, k);
            }
        }
        let j = best.1;
        if j == usize::MAX {
            break;
        }
        chosen[j] = true;
        selected.push(j);
        // Woodbury: M⁻¹ ← M⁻¹ − U S Uᵀ with U = M⁻¹B_jᵀ, S = (I + C_j)⁻¹.
        let bj = b.rows(m * j, m).into_owned();
        let u = &m_inv * bj.transpose();
        let Some(s) = (&identity + &c[j]).try_inverse() else {
            break;
        };
        for k in (0..count).filter(|&k| !chosen[k]) {
            let w = b.rows(m * k, m) * &u;
            c[k] -= &w * &s * w.transpose();
        }
        m_inv -= &u * &s * u.transpose();
    }
    let design = observability(&pose_rows(jacobian, m, &selected), &basis, selected.len());
    let candidates = observability(jacobian, &basis, count);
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
/// [`DesignError::Jacobian`] when a pose's forward kinematics fails.
pub fn general_observability(
    robot: &Robot,
    q: &[Vec3],
    reference_q: &[Vec3],
    priors: &PriorSigmas,
    options: &DesignOptions,
) -> Result<Observability, DesignError> {
    let reference = identification_jacobian(robot, reference_q, priors)?;
    let basis = subspace(&reference, options.rank_tolerance);
    let j = identification_jacobian(robot, q, priors)?;
    Ok(observability(&j, &basis, q.len()))
}

/// Chooses `n` of the candidate cart positions `candidates` for calibrating `robot`'s general
/// model from TCP positions ([`design_d_optimal`] on
/// [`super::general_jacobian::identification_jacobian`] with the prior σ's `priors`).
///
/// # Errors
/// As [`design_d_optimal`]; [`DesignError::Jacobian`] when a candidate's forward kinematics
/// fails (leave unreachable candidates out first).
pub fn design_general(
    robot: &Robot,
    candidates: &[Vec3],
    n: usize,
    priors: &PriorSigmas,
    options: &DesignOptions,
) -> Result<Design, DesignError> {
    let j = identification_jacobian(robot, candidates, priors)?;
    design_d_optimal(&j, 3, n, options)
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
        let basis = subspace(&j, 1e-6);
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
        let basis = subspace(&j, 1e-6);
        let o = observability(&j, &basis, 30);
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
        let basis = subspace(&j, 1e-6);
        let few = pose_rows(&j, 3, &[0]);
        let o = observability(&few, &basis, 1);
        assert_eq!(o.rank, 4);
        assert!(o.o2_condition_number > 1e6, "{}", o.o2_condition_number);
    }
}
