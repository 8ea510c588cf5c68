//! The D-optimal choice of poses by greedy exchange ([`design_d_optimal`], [`design_general`]).

use super::error::DesignError;
use super::observability::{check_priors, observability, subspace};
use super::options::DesignOptions;
use super::result::Design;
use crate::calibration::general_jacobian::identification_jacobian;
use crate::calibration::general_params::PriorSigmas;
use crate::math::Vec3;
use crate::robot::Robot;
use nalgebra::DMatrix;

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

/// Chooses `n` of the candidate cart positions `candidates` for calibrating `robot`'s general
/// model from TCP positions ([`design_d_optimal`] on
/// [`crate::calibration::general_jacobian::identification_jacobian`] with the prior σ's `priors`).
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

/// A random subset of `n` of `count` indices (for comparing a design with random pose sets),
/// from a seeded generator.
#[must_use]
pub fn random_subset(count: usize, n: usize, seed: u64) -> Vec<usize> {
    use rand::SeedableRng;
    use rand::seq::index::sample;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    sample(&mut rng, count, n.min(count)).into_vec()
}
