//! The least-squares problem of the general fit: the map from the fit's coordinates to θ, the
//! weighted TCP and orientation residuals with their Jacobian, and its normal equations.

use std::sync::{Mutex, PoisonError};

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use crate::calibration::data::Measurement;
use crate::calibration::general_jacobian::{GeneralModel, predict_factored};
use crate::calibration::general_params::{GeneralParams, NUM_PARAMS};
use crate::calibration::normal_lm::{Normal, NormalEquations};
use crate::kinematics::Workspace;
use crate::math::{Mat3, Rot3, exp_so3, left_jacobian_inv_so3, log_so3};
use crate::robot::Robot;

use super::normal::{DataNormal, Rows, mirror_upper};

/// Poses per block of the accumulated normal equations.
const POSE_BLOCK: usize = 32;

/// How the fit's coordinates $p$ map to $\theta$.
pub(super) enum Map {
    /// $\theta = \theta_0 + T p$, $T = D V$ with $V$ all right singular vectors of the start;
    /// the coordinates from `rank` on (invisible) are pinned to 0 by a unit residual.
    Subspace { t: DMatrix<f64>, rank: usize },
    /// $\theta = p$ with the prior residuals $w_j(\theta_j - \theta_{0,j})$.
    Prior { w: Vec<f64> },
}

/// The least-squares problem.
pub(super) struct Problem<'a> {
    pub(super) data: &'a [Measurement],
    /// Per pose the square roots of its coordinates' normalised weights.
    pub(super) sw: Vec<crate::math::Vec3>,
    /// σ_p/σ_o, or 0 without orientation rows.
    pub(super) orient_w: f64,
    /// The probe's mounting rotation $M$ the orientations are compared with
    /// ($\log(R_{model} M R_{measured}^T)$; the identity when it is known).
    pub(super) mount: Rot3,
    /// Whether the mounting is eliminated from the normal equations (estimated).
    pub(super) estimate_mount: bool,
    /// Measurement rows.
    pub(super) rows: usize,
    pub(super) template: &'a Robot,
    pub(super) theta0: Vec<f64>,
    pub(super) map: Map,
    /// Per pose the forward kinematics' workspace of its last evaluation: the solution
    /// warm-starts the pose's next evaluation (θ moves by less than a millimetre between
    /// evaluations, the poses of a campaign by ~0.1 m), and Newton's method converges to the
    /// same closure tolerance from either start.
    pub(super) workspaces: Vec<Mutex<Workspace>>,
}

pub(super) type P69 = SVector<f64, NUM_PARAMS>;

/// A pose the model cannot be evaluated at: its index into the poses used, and why.
type PoseFailure = (usize, String);

impl Problem<'_> {
    pub(super) fn theta(&self, p: &P69) -> Vec<f64> {
        match &self.map {
            Map::Subspace { t, .. } => {
                let d = t * DVector::from_column_slice(p.as_slice());
                self.theta0
                    .iter()
                    .zip(d.iter())
                    .map(|(a, b)| a + b)
                    .collect()
            }
            Map::Prior { .. } => p.iter().copied().collect(),
        }
    }
    fn has_orientation(&self, k: usize) -> bool {
        self.orient_w > 0.0 && self.data[k].orientation.is_some()
    }
    /// The rows of the poses `range` at `model`. A pose evaluated for the first time starts
    /// from the previous pose's solution.
    fn evaluate_range(
        &self,
        model: &GeneralModel,
        range: std::ops::Range<usize>,
    ) -> Result<Rows, PoseFailure> {
        let n = range.len();
        let n_rot = range.clone().filter(|&k| self.has_orientation(k)).count();
        let mut rows = Rows {
            r_tcp: DVector::zeros(3 * n),
            j_tcp: DMatrix::zeros(3 * n, NUM_PARAMS),
            r_rot: DVector::zeros(3 * n_rot),
            j_rot: DMatrix::zeros(3 * n_rot, NUM_PARAMS),
            b_rot: DMatrix::zeros(if self.estimate_mount { 3 * n_rot } else { 0 }, 3),
        };
        let mut previous: Option<Workspace> = None;
        let mut o = 0;
        for (i, k) in range.enumerate() {
            let m = &self.data[k];
            let mut ws = self.workspaces[k]
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            if let (None, Some(w)) = (ws.start(), previous) {
                *ws = w;
            }
            let (tcp, rotation, f) =
                predict_factored(model, &m.q, &mut ws).map_err(|e| (k, e.to_string()))?;
            previous = Some(*ws);
            drop(ws);
            let s = self.sw[k];
            rows.r_tcp
                .fixed_rows_mut::<3>(3 * i)
                .copy_from(&(tcp - m.tcp).component_mul(&s));
            f.write_rows(&Mat3::from_diagonal(&s), false, &mut rows.j_tcp, 3 * i);
            if let (true, Some(or)) = (self.has_orientation(k), m.orientation) {
                // The orientation rows take the pose's mean weight.
                let w = (s.norm_squared() / 3.0).sqrt() * self.orient_w;
                let measured = exp_so3(&or);
                let e = log_so3(&(rotation * self.mount * measured.inverse()));
                rows.r_rot.fixed_rows_mut::<3>(3 * o).copy_from(&(e * w));
                if self.estimate_mount {
                    // M → M exp(δ): e → e + J_r⁻¹(e) R_measured δ, J_r⁻¹(e) = J_l⁻¹(−e).
                    rows.b_rot
                        .fixed_view_mut::<3, 3>(3 * o, 0)
                        .copy_from(&(left_jacobian_inv_so3(&-e) * measured.matrix() * w));
                }
                f.write_rows(
                    &(left_jacobian_inv_so3(&e) * w),
                    true,
                    &mut rows.j_rot,
                    3 * o,
                );
                o += 1;
            }
        }
        Ok(rows)
    }
    /// The normal equations of the measurement rows at `model`, accumulated over chunks of
    /// poses in parallel (rayon) and within a chunk over blocks of [`POSE_BLOCK`] poses; with
    /// `keep`, also the weighted TCP rows' Jacobian (3 rows per pose, pose order).
    pub(super) fn data_normal(
        &self,
        model: &GeneralModel,
        keep: bool,
    ) -> Result<(DataNormal, Option<DMatrix<f64>>), PoseFailure> {
        use rayon::prelude::*;
        let n = self.data.len();
        let chunks = rayon::current_num_threads().clamp(1, 8).min(n.max(1));
        let parts: Vec<(DataNormal, Vec<DMatrix<f64>>)> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let (from, to) = (c * n / chunks, (c + 1) * n / chunks);
                let mut acc = DataNormal::zero();
                let mut kept = Vec::new();
                // Blocks of poses small enough (≤ 32 poses, ≤ 106 KB) to stay in the
                // allocator's heap and the cache: a 390-pose Jacobian (645 KB) would be
                // mapped, zeroed and unmapped at every evaluation.
                let mut k = from;
                while k < to {
                    let end = (k + POSE_BLOCK).min(to);
                    let rows = self.evaluate_range(model, k..end)?;
                    acc.add(&rows);
                    if keep {
                        kept.push(rows.j_tcp);
                    }
                    k = end;
                }
                Ok((acc, kept))
            })
            .collect::<Result<_, _>>()?;
        let mut total = DataNormal::zero();
        let mut blocks = Vec::new();
        for (acc, kept) in parts {
            total = total.merge(acc);
            blocks.extend(kept);
        }
        mirror_upper(&mut total.jtj_tcp);
        mirror_upper(&mut total.jtj_rot);
        if self.estimate_mount {
            total.mount_step = total.eliminate_mount();
        }
        let jacobian = keep.then(|| {
            let mut j = DMatrix::zeros(3 * n, NUM_PARAMS);
            let mut i = 0;
            for b in &blocks {
                j.view_mut((i, 0), (b.nrows(), NUM_PARAMS)).copy_from(b);
                i += b.nrows();
            }
            j
        });
        Ok((total, jacobian))
    }
    /// The solver's normal equations at `p` from the measurements' `data` there: with the
    /// prior residuals, or mapped to the subspace coordinates with the pins.
    pub(super) fn normal_of(&self, p: &P69, data: &DataNormal) -> Normal<NUM_PARAMS> {
        let jtj = data.jtj();
        let jtr = &data.jtr;
        let mut ne = Normal::zero();
        ne.cost = data.cost();
        ne.parts = [data.parts[0], data.parts[1], 0.0];
        match &self.map {
            Map::Subspace { t, rank } => {
                let tt = t.transpose();
                let a = &tt * &jtj * t;
                let g = &tt * jtr;
                ne.jtj = SMatrix::from_fn(|i, c| a[(i, c)]);
                ne.jtr = SVector::from_fn(|i, _| g[i]);
                for c in *rank..NUM_PARAMS {
                    ne.jtj[(c, c)] += 1.0;
                    ne.jtr[c] += p[c];
                    ne.cost += p[c] * p[c];
                }
            }
            Map::Prior { w } => {
                ne.jtj = SMatrix::from_fn(|i, c| jtj[(i, c)]);
                ne.jtr = SVector::from_fn(|i, _| jtr[i]);
                for c in 0..NUM_PARAMS {
                    let d = p[c] - self.theta0[c];
                    ne.jtj[(c, c)] += w[c] * w[c];
                    ne.jtr[c] += w[c] * w[c] * d;
                    ne.cost += (w[c] * d).powi(2);
                }
            }
        }
        ne
    }
}

impl NormalEquations<NUM_PARAMS> for Problem<'_> {
    fn normal(&self, p: &P69) -> Option<Normal<NUM_PARAMS>> {
        let params = GeneralParams::from_values(self.theta(p))?;
        let model = GeneralModel::new(params, self.template).ok()?;
        let (data, _) = self.data_normal(&model, false).ok()?;
        Some(self.normal_of(p, &data))
    }
    fn num_residuals(&self) -> usize {
        self.rows + NUM_PARAMS
    }
}
