//! The choice of the maps' roughness τ by the marginal likelihood (empirical Bayes, σ profiled
//! out), on the joint problem linearised at the straight solution with flat maps.
//!
//! With the θ block eliminated once (a Schur complement onto the map coordinates $z$), the
//! normal matrix of the maps is $S(w) = S_0 + \sum_x w_x E_x P_t E_x^T$: $S_0$ holds the data and
//! the ridge, $P_t$ is the second-difference penalty of map $x$'s track in its gauge-free
//! coordinates, $w_x = (\sigma_p/\tau_x)^2$. The score of a set of τ's is
//! $-2\log L = N\log\hat f + \log\det A - \log\det R$, with $\hat f$ the least-squares cost
//! (data, prior and penalty) after the Gauss–Newton step, $A$ the normal matrix, $R$ the
//! regularisation's and $N$ the data rows.
//!
//! **One τ per kind of error.** The positioning errors of the three tracks share one τ, their
//! horizontal straightness errors another, their vertical ones a third: a Gantry-Tau's three
//! linear axes are of one make, and a cart that carries one link (track 1 of the 3-2-1
//! layout) shows its maps to the data too little to choose a τ of its own. Chosen per map, the
//! marginal likelihood of such a map fell to the 3 µm end of the range on some campaigns and
//! its σ band covered 29–67 % of the truth; shared, the bands of 8 campaigns cover 85–100 %
//! (pooled per map) against 79–100 %, and the truth errors are the same or smaller.
//!
//! **The search.** One τ for all maps on a log grid from 3 µm to 1 mm (one factorisation of
//! $S$ per point); then, twice, each kind's τ on its own with the others held (all kinds
//! against the same factorisation). Changing a kind's weight by $\Delta$ is a low-rank update
//! of $S$: with $C$ the kind's maps' block of $S^{-1}$, $P$ their penalties (block diagonal)
//! $= L_P L_P^T$, $L_P^T C L_P = V \operatorname{diag}(\mu) V^T$,
//! $y = V^T L_P^T E^T S^{-1} g$,
//! $$\log\det S(w + \Delta) = \log\det S + \sum_i \log(1 + \Delta\mu_i),\qquad
//!   g^T S(w+\Delta)^{-1} g = g^T S^{-1} g - \sum_i \frac{\Delta\, y_i^2}{1 + \Delta\mu_i}$$
//! (the matrix determinant lemma and Woodbury), so a kind's whole log-τ range costs $O(m)$
//! per point and is searched on a fine grid. The common grid's points are scored in parallel
//! (rayon).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Points of the common log-τ grid (3 µm to 1 mm).
const GRID: usize = 5;
/// Points of each map's own log-τ grid over the same range.
const FINE_GRID: usize = 49;
/// Rounds of the per-map search.
const ROUNDS: usize = 2;
/// Smallest and largest τ, m.
const TAU_RANGE: [f64; 2] = [3e-6, 1e-3];

/// The linearised problem, the θ block eliminated.
pub(super) struct RoughnessProblem<'a> {
    /// $S_0$: the maps' block of the normal matrix after the Schur complement, ridge included.
    pub s0: DMatrix<f64>,
    /// The gradient of the map coordinates after the elimination.
    pub g_z: DVector<f64>,
    /// $g_\theta^T A_{\theta\theta}^{-1} g_\theta$.
    pub quad_t: f64,
    /// $\log\det A_{\theta\theta}$.
    pub log_det_tt: f64,
    /// The cost at the linearisation point (data and regularisation without the penalty).
    pub cost0: f64,
    /// Data rows $N$.
    pub rows: f64,
    /// $\sigma_p$, m.
    pub sigma_p: f64,
    /// The ridge weight of every map coordinate.
    pub ridge_w: f64,
    /// Per map its first coordinate in $z$ and its track.
    pub maps: Vec<(usize, usize)>,
    /// The maps that share one τ (each map in one group).
    pub groups: Vec<Vec<usize>>,
    /// Per track the penalty $P_t$.
    pub penalties: [&'a DMatrix<f64>; 3],
    /// Per track the eigenvalues of $P_t$.
    pub penalty_eigen: &'a [Vec<f64>; 3],
}

/// A factorisation of $S(w)$ and the score's parts there.
struct Factored {
    /// $L^{-1}$ of $S = LL^T$.
    inverse_l: DMatrix<f64>,
    /// $L^{-1} g_z$.
    z: DVector<f64>,
    /// $g_z^T S^{-1} g_z$.
    quad: f64,
    /// $\log\det S$.
    log_det: f64,
}

impl RoughnessProblem<'_> {
    fn weights(&self, lt: &[f64]) -> Vec<f64> {
        lt.iter()
            .map(|l| (self.sigma_p / l.exp()).powi(2))
            .collect()
    }
    /// $\log\det R$ of the maps' part at weights `w` (the θ prior's part is constant).
    fn log_det_r(&self, w: &[f64]) -> f64 {
        w.iter()
            .zip(&self.maps)
            .map(|(w, &(_, t))| {
                self.penalty_eigen[t]
                    .iter()
                    .map(|mu| (w * mu + self.ridge_w).ln())
                    .sum::<f64>()
            })
            .sum()
    }
    fn score_of(&self, quad: f64, log_det_s: f64, log_det_r: f64) -> f64 {
        let fitted = self.cost0 - self.quad_t - quad;
        let value = self.rows * fitted.max(f64::MIN_POSITIVE).ln() + self.log_det_tt + log_det_s
            - log_det_r;
        if value.is_finite() {
            value
        } else {
            f64::INFINITY
        }
    }
    /// $S$ at the weights `w`, factored; `None` when it is not positive definite.
    fn factor(&self, w: &[f64], with_inverse: bool) -> Option<Factored> {
        let mut s = self.s0.clone();
        for (w, &(o, t)) in w.iter().zip(&self.maps) {
            let p = self.penalties[t];
            let m = p.nrows();
            let mut block = s.view_mut((o, o), (m, m));
            block += p * *w;
        }
        let chol = s.cholesky()?;
        let log_det = 2.0
            * chol
                .l_dirty()
                .diagonal()
                .iter()
                .map(|v| v.ln())
                .sum::<f64>();
        let quad = self.g_z.dot(&chol.solve(&self.g_z));
        let (inverse_l, z) = if with_inverse {
            let x = super::fit::lower_inverse(&chol.l());
            let z = &x * &self.g_z;
            (x, z)
        } else {
            (DMatrix::zeros(0, 0), DVector::zeros(0))
        };
        Some(Factored {
            inverse_l,
            z,
            quad,
            log_det,
        })
    }
    /// The score at the log-τ's `lt`.
    fn score(&self, lt: &[f64]) -> f64 {
        let w = self.weights(lt);
        self.factor(&w, false).map_or(f64::INFINITY, |f| {
            self.score_of(f.quad, f.log_det, self.log_det_r(&w))
        })
    }
    /// The log-τ shared by the maps `group` (their weights equal in `w`) that minimises the
    /// score with the other maps' weights held, on [`FINE_GRID`] points refined by a
    /// parabola; `None` when the update is not defined.
    fn best_for(&self, f: &Factored, w: &[f64], group: &[usize]) -> Option<f64> {
        let sizes: Vec<usize> = group
            .iter()
            .map(|&x| self.penalties[self.maps[x].1].nrows())
            .collect();
        let total: usize = sizes.iter().sum();
        let n = f.inverse_l.nrows();
        // The group's columns of L⁻¹ (S⁻¹ = L⁻ᵀL⁻¹) and the block-diagonal factor of its
        // penalties.
        let mut cols = DMatrix::zeros(n, total);
        let mut lp = DMatrix::zeros(total, total);
        let mut at = 0;
        for (&x, &m) in group.iter().zip(&sizes) {
            let (o, t) = self.maps[x];
            cols.columns_mut(at, m)
                .copy_from(&f.inverse_l.columns(o, m));
            let l = self.penalties[t].clone().cholesky()?.l();
            lp.view_mut((at, at), (m, m)).copy_from(&l);
            at += m;
        }
        let c = cols.transpose() * &cols;
        let xg = cols.transpose() * &f.z;
        let eig = (lp.transpose() * &c * &lp).symmetric_eigen();
        let y = eig.eigenvectors.transpose() * (lp.transpose() * xg);
        let group_log_det_r = |wx: f64| -> f64 {
            group
                .iter()
                .map(|&x| {
                    self.penalty_eigen[self.maps[x].1]
                        .iter()
                        .map(|mu| (wx * mu + self.ridge_w).ln())
                        .sum::<f64>()
                })
                .sum()
        };
        let w0 = w[group[0]];
        let log_det_r_rest = self.log_det_r(w) - group_log_det_r(w0);
        let [lo, hi] = TAU_RANGE.map(f64::ln);
        let step = (hi - lo) / (FINE_GRID - 1) as f64;
        let values: Vec<f64> = (0..FINE_GRID)
            .map(|i| {
                let wx = (self.sigma_p / (lo + step * i as f64).exp()).powi(2);
                let delta = wx - w0;
                let mut log_det = f.log_det;
                let mut quad = f.quad;
                for (mu, yi) in eig.eigenvalues.iter().zip(y.iter()) {
                    let d = 1.0 + delta * mu;
                    if d <= 0.0 {
                        return f64::INFINITY;
                    }
                    log_det += d.ln();
                    quad -= delta * yi * yi / d;
                }
                self.score_of(quad, log_det, log_det_r_rest + group_log_det_r(wx))
            })
            .collect();
        let (k, value) = minimum(&values);
        value
            .is_finite()
            .then(|| lo + step * k as f64 + refine(&values, k, step))
    }
    /// The roughness of every map, m (the search of the module documentation); `None` when
    /// no τ of the common grid gives a finite score.
    pub(super) fn choose(&self) -> Option<Vec<f64>> {
        let [lo, hi] = TAU_RANGE.map(f64::ln);
        let step = (hi - lo) / (GRID - 1) as f64;
        let count = self.maps.len();
        let common: Vec<f64> = (0..GRID)
            .into_par_iter()
            .map(|i| self.score(&vec![lo + step * i as f64; count]))
            .collect();
        let (best, value) = minimum(&common);
        if !value.is_finite() {
            return None;
        }
        let mut lt = vec![lo + step * best as f64; count];
        for _ in 0..ROUNDS {
            let w = self.weights(&lt);
            let Some(f) = self.factor(&w, true) else {
                break;
            };
            let mut next = lt.clone();
            for group in &self.groups {
                let best = self
                    .best_for(&f, &w, group)
                    .unwrap_or(lt[group[0]])
                    .clamp(lo, hi);
                for &x in group {
                    next[x] = best;
                }
            }
            // Each map's optimum was found with the others held: keep the joint move only
            // where it improves the score.
            if self.score(&next) <= self.score_of(f.quad, f.log_det, self.log_det_r(&w)) {
                lt = next;
            } else {
                break;
            }
        }
        Some(lt.iter().map(|l| l.exp()).collect())
    }
}

/// Index and value of the smallest entry.
fn minimum(values: &[f64]) -> (usize, f64) {
    values
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, f64::INFINITY))
}

/// The parabola's shift of the minimum at `k` of equally spaced `values` (spacing `h`),
/// within ±h; 0 at an end or without curvature.
fn refine(values: &[f64], k: usize, h: f64) -> f64 {
    if k == 0 || k + 1 >= values.len() {
        return 0.0;
    }
    let (y0, y1, y2) = (values[k - 1], values[k], values[k + 1]);
    let curvature = y0 - 2.0 * y1 + y2;
    if curvature > 0.0 && curvature.is_finite() {
        (0.5 * h * (y0 - y2) / curvature).clamp(-h, h)
    } else {
        0.0
    }
}
