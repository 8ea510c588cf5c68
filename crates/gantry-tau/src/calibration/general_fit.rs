//! Geometric calibration of the general model: TCP-residual Levenberg–Marquardt over the 69
//! parameters of [`super::general_params`] with the analytic Jacobian of
//! [`super::general_jacobian`].
//!
//! The residual of pose $k$ is $\sqrt{w_k}\,(y_k(\theta) - x_k)$ (m; $w_k$ the pose weights
//! normalised to mean 1), and, for a pose with a measured orientation $R_k$ (the `rx,ry,rz`
//! columns) when [`GeneralOptions::orientation`] is set,
//! $\sqrt{w_k}\,(\sigma_p/\sigma_o)\log(R_m(\theta) R_k^T)$ with the position and orientation
//! σ's of [`GeneralOptions`]. Most of the 69 parameters are not identifiable from TCP positions
//! (rank 30 on a well-spread campaign: [`super::general_identify`]), so the fit is posed in one
//! of two ways ([`GeneralFitMode`]):
//! - **all parameters with the priors as regularisation** (default): the residuals
//!   $\sigma_p(\theta_j - \theta_{0,j})/(f\sigma_j)$ are appended ($f$ the prior's widening, 1 by
//!   default: the maximum a-posteriori estimate; on a campaign of a twisted robot it is 10–15 %
//!   closer to the truth than the subspace fit and converges in 3 iterations instead of ~30);
//! - **in the identifiable subspace**: $\theta = \theta_0 + D V_r z$ with
//!   $D = \operatorname{diag}(\sigma)$ the prior σ's and $V_r$ the right singular vectors of
//!   the σ-scaled Jacobian at the start with singular values above
//!   [`GeneralOptions::rank_tolerance`] of the largest; the invisible combinations keep their
//!   start values;
//!
//! The pipeline is that of the per-chain calibration: the non-parallel model is calibrated first
//! ([`super::per_chain::calibrate_nonparallel`], with its registration, blunder rule
//! ([`super::robust`]) and guard), its poses without the blunders are used, it is mapped to the
//! robot frame as [`super::per_chain::to_robot_frame`] maps it and becomes the start $\theta_0$
//! (exact parallelograms, tracker frame from the registration). The result is checked by the
//! guard's limits ([`GuardLimits`]): conditioning of the identifiable subspace, the σ of the
//! predicted TCP, the change of each parameter from the start.

use std::sync::{Mutex, PoisonError};

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;
use thiserror::Error;

use super::data::Measurement;
use super::frame::TrackerFrame;
use super::general_identify::{
    Combination, GeneralIdentifiability, STRUCTURED, Status, Subspace, eigen_basis, subspace_of,
    subspace_of_normal,
};
use super::general_jacobian::{GeneralModel, predict_factored};
use super::general_params::{GeneralParams, NUM_PARAMS, ParamGroup, PriorSigmas, group, name};
use super::guard::{GuardCheck, GuardLimits, pose_hint};
use super::lm::{LmOptions, Termination};
use super::normal_lm::{Normal, NormalEquations, minimize_normal_from};
use super::per_chain::{
    CalibrationError, CalibrationOptions, ModelCalibration, calibrate_nonparallel, to_robot_frame,
};
use super::registration::register;
use super::robust::{OutlierReport, normalised_sqrt_weights};
use crate::error::ModelError;
use crate::kinematics::Workspace;
use crate::math::{Mat3, Vec3, exp_so3, finite_values, left_jacobian_inv_so3, log_so3};
use crate::robot::{ChainModel, Robot};

/// How the unidentifiable combinations are handled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum GeneralFitMode {
    /// Least squares in the identifiable subspace at the start.
    Subspace,
    /// All parameters, the prior σ's (widened by `factor`) as regularisation (default, factor
    /// 1: the maximum a-posteriori estimate with the tolerances as priors).
    Prior {
        /// Widening of the prior σ's (> 0): 1 takes them as they are, 10 is a weak prior,
        /// $10^3$ nearly none (an exact fit of noise-free data).
        factor: f64,
    },
}

/// Options of [`calibrate_general`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GeneralOptions {
    /// Options of the non-parallel calibration that starts the fit (registration, blunders,
    /// guard limits and whether they are enforced). Default [`CalibrationOptions::default`].
    pub per_chain: CalibrationOptions,
    /// Solver options of the general fit. Default [`LmOptions::default`] with an initial
    /// damping of $10^{-9}$, a cost tolerance of $10^{-7}$ and a step tolerance of $10^{-9}$.
    pub lm: LmOptions,
    /// Prior σ's of the parameter groups. Default [`PriorSigmas::default`].
    pub priors: PriorSigmas,
    /// Subspace or prior. Default [`GeneralFitMode::Prior`] with factor 1.
    pub mode: GeneralFitMode,
    /// Singular values of the σ-scaled Jacobian below this fraction of the largest count as
    /// zero. Default $10^{-6}$ (the LTH campaign's smallest identifiable one is $3\cdot10^{-5}$,
    /// the invisible ones round-off, $\sim10^{-8}$ through the normal equations).
    pub rank_tolerance: f64,
    /// Use the measured orientations (`rx,ry,rz`) where a pose has them. Default `true`.
    pub orientation: bool,
    /// σ of a TCP coordinate, m: weights the orientation residuals against the positions (and
    /// the prior). Default 25 µm.
    pub position_sigma_m: f64,
    /// σ of a measured orientation component, rad. Default $10^{-4}$ (0.006°).
    pub orientation_sigma_rad: f64,
}

impl Default for GeneralOptions {
    fn default() -> Self {
        Self {
            per_chain: CalibrationOptions::default(),
            // The start is within ~0.1 mm of the solution and the problem nearly linear: two
            // or three Gauss–Newton steps (damping 1e-9) land there. The residuals carry the
            // round-off of 390 Newton solves (relative cost changes ~1e-9 at a 10 nm misfit), so
            // the cost and step tolerances stop there instead of crawling through it.
            lm: LmOptions {
                initial_lambda: 1e-9,
                cost_tolerance: 1e-7,
                step_tolerance: 1e-9,
                ..LmOptions::default()
            },
            priors: PriorSigmas::default(),
            mode: GeneralFitMode::Prior { factor: 1.0 },
            rank_tolerance: 1e-6,
            orientation: true,
            position_sigma_m: 25e-6,
            orientation_sigma_rad: 1e-4,
        }
    }
}

/// A failed check of the general model's guard.
#[derive(Clone, Debug, PartialEq, Error, Serialize)]
#[error(
    "the general model is not identifiable from these poses: {parameter}: {what} {value:.3e} exceeds the limit {limit:.3e}; {hint}",
    what = match check {
        GuardCheck::Conditioning => "condition number",
        GuardCheck::Precision => "σ",
        GuardCheck::Plausibility => "change from the start",
    }
)]
pub struct GeneralGuardFailure {
    /// The check.
    pub check: GuardCheck,
    /// The parameter (`L4`, `yaw2`, …), `TCP` for the precision or `subspace` for the
    /// conditioning.
    pub parameter: String,
    /// Its value (condition number; σ in m; change in m, degrees or relative scale).
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// What in the poses explains it.
    pub hint: String,
}

/// Why a general calibration could not be run or cannot be trusted.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeneralCalibrationError {
    /// The non-parallel calibration that starts it failed, or the result is not a valid robot.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The general model cannot be evaluated at a pose of the start.
    #[error("the general model cannot be evaluated at the start: pose {}: {reason}", .index + 1)]
    Start {
        /// 0-based index into the poses used.
        index: usize,
        /// Why.
        reason: String,
    },
    /// The guard failed.
    #[error(transparent)]
    NotIdentifiable(Box<GeneralGuardFailure>),
}

impl From<ModelError> for GeneralCalibrationError {
    fn from(e: ModelError) -> Self {
        Self::Calibration(CalibrationError::Model(e))
    }
}

/// The report of a general calibration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralReport {
    /// Poses used (after the blunders are left out).
    pub measurements: usize,
    /// Of them, poses whose orientation was used.
    pub orientation_measurements: usize,
    /// The mode.
    pub mode: GeneralFitMode,
    /// Cost of the measurement residuals at the start (the non-parallel calibration), m².
    pub initial_cost: f64,
    /// Cost of the measurement residuals at the solution, m² (prior rows not counted).
    pub cost: f64,
    /// RMS TCP residual per pose, $\sqrt{\sum_k w_k|y_k - x_k|^2/N}$, m.
    pub rms_tcp: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
    /// The identifiable combinations at the solution (with the measurements used).
    pub identifiability: GeneralIdentifiability,
    /// With orientations: the identifiability from the TCP positions alone.
    pub position_only: Option<GeneralIdentifiability>,
    /// With orientations: the structured combinations (gauges and splits) invisible to the
    /// positions that the orientations see (identified, or partly: together with others).
    pub gained_with_orientation: Vec<Combination>,
    /// Per parameter (order of [`super::general_params::names`]): its σ when it is identifiable
    /// by itself, else `f64::INFINITY`.
    pub std_dev: Vec<f64>,
    /// Largest σ of the predicted TCP over the poses used, m.
    pub max_tcp_sigma_m: f64,
    /// The blunders, as the non-parallel calibration found them.
    pub outliers: OutlierReport,
    /// Failed checks of the guard (empty when it passed, or listed when it is not enforced).
    pub guard: Vec<GeneralGuardFailure>,
}

impl GeneralReport {
    /// `true` when the solver converged.
    #[must_use]
    pub fn converged(&self) -> bool {
        self.termination.converged()
    }
}

/// A calibrated general model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralCalibration {
    /// The calibrated robot in the measurement frame (a robot file every command loads;
    /// encoder zeros folded into the track origins).
    #[serde(skip)]
    pub robot: Robot,
    /// $\theta$ at the solution: robot-frame geometry and the tracker frame.
    pub params: GeneralParams,
    /// $\theta_0$: the start (the non-parallel calibration in the robot frame).
    pub start_params: GeneralParams,
    /// The non-parallel calibration the fit started from.
    pub start: ModelCalibration,
    /// The report.
    pub report: GeneralReport,
}

/// Poses per block of the accumulated normal equations.
const POSE_BLOCK: usize = 32;

/// How the fit's coordinates $p$ map to $\theta$.
enum Map {
    /// $\theta = \theta_0 + T p$, $T = D V$ with $V$ all right singular vectors of the start;
    /// the coordinates from `rank` on (invisible) are pinned to 0 by a unit residual.
    Subspace { t: DMatrix<f64>, rank: usize },
    /// $\theta = p$ with the prior residuals $w_j(\theta_j - \theta_{0,j})$.
    Prior { w: Vec<f64> },
}

impl GeneralCalibration {
    /// The result as text: the fit, the identifiable combinations in words with their σ's, what
    /// orientations add, the σ of each parameter identifiable by itself, the guard's failures.
    #[must_use]
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let r = &self.report;
        let mut s = String::new();
        let fit = match r.mode {
            GeneralFitMode::Prior { factor } => {
                format!("all parameters, the prior σ's (× {factor}) as regularisation")
            }
            GeneralFitMode::Subspace => "in the identifiable subspace".to_owned(),
        };
        let _ = writeln!(
            s,
            "general model (69 parameters: per link L, e, b; per track origin, yaw, elevation, \
             scale, encoder zero; the tracker frame), fit {fit}; {} measurements ({} with \
             orientation)",
            r.measurements, r.orientation_measurements
        );
        let _ = writeln!(
            s,
            "rms TCP residual {:.4} mm (start {:.4} mm), {} iterations, {}; largest TCP σ {:.4} mm",
            r.rms_tcp * 1e3,
            (r.initial_cost / r.measurements.max(1) as f64).sqrt() * 1e3,
            r.iterations,
            r.termination,
            r.max_tcp_sigma_m * 1e3
        );
        s.push_str(&r.identifiability.text());
        if let Some(p) = &r.position_only {
            let _ = writeln!(
                s,
                "with orientations: {} identifiable combinations, {} from the positions alone; \
                 the orientations also see:",
                r.identifiability.rank, p.rank
            );
            for c in &r.gained_with_orientation {
                let how = if c.status == Status::Identifiable {
                    "identified"
                } else {
                    "partly (together with other invisible ones)"
                };
                let _ = writeln!(s, "  {} — {how}", c.words);
            }
        }
        let _ = writeln!(s, "parameters identifiable by themselves (value, σ):");
        let names = super::general_params::names();
        for (j, sd) in r.std_dev.iter().enumerate() {
            if sd.is_finite() {
                let v = self.params.values()[j];
                let (unit, scale) = match group(j) {
                    ParamGroup::TrackAngle | ParamGroup::FrameRotation => ("µrad", 1e6),
                    ParamGroup::TrackScale => ("ppm", 1e6),
                    _ => ("µm", 1e6),
                };
                let _ = writeln!(
                    s,
                    "  {:<8} {v:>14.9}  σ = {:.3} {unit}",
                    names[j],
                    sd * scale
                );
            }
        }
        for g in &r.guard {
            let _ = writeln!(s, "guard: {g}");
        }
        s
    }
}

/// The least-squares problem.
struct Problem<'a> {
    data: &'a [Measurement],
    sw: Vec<f64>,
    /// σ_p/σ_o, or 0 without orientation rows.
    orient_w: f64,
    /// Measurement rows.
    rows: usize,
    template: &'a Robot,
    theta0: Vec<f64>,
    map: Map,
    /// Per pose the forward kinematics' workspace of its last evaluation: the solution
    /// warm-starts the pose's next evaluation (θ moves by less than a millimetre between
    /// evaluations, the poses of a campaign by ~0.1 m), and Newton's method converges to the
    /// same closure tolerance from either start.
    workspaces: Vec<Mutex<Workspace>>,
}

type P69 = SVector<f64, NUM_PARAMS>;

/// A pose the model cannot be evaluated at: its index into the poses used, and why.
type PoseFailure = (usize, String);

/// The weighted measurement rows of a block of poses and their Jacobian by θ: the TCP rows
/// (3 per pose, in pose order) and the orientation rows (3 per pose with a used orientation).
struct Rows {
    r_tcp: DVector<f64>,
    j_tcp: DMatrix<f64>,
    r_rot: DVector<f64>,
    j_rot: DMatrix<f64>,
}

/// $V$, $J^TJ$ and $J^Tr$ of the measurement rows at one θ (without the prior or pin rows).
struct DataNormal {
    /// $V$ of the TCP rows and of the orientation rows.
    parts: [f64; 2],
    /// $J^TJ$ of the TCP rows.
    jtj_tcp: DMatrix<f64>,
    /// $J^TJ$ of the orientation rows.
    jtj_rot: DMatrix<f64>,
    /// $J^Tr$ of all rows.
    jtr: DVector<f64>,
}

impl DataNormal {
    fn zero() -> Self {
        Self {
            parts: [0.0; 2],
            jtj_tcp: DMatrix::zeros(NUM_PARAMS, NUM_PARAMS),
            jtj_rot: DMatrix::zeros(NUM_PARAMS, NUM_PARAMS),
            jtr: DVector::zeros(NUM_PARAMS),
        }
    }
    /// Adds the rows' shares (dense products, matrixmultiply, not nalgebra's dot-product
    /// `tr_mul`; of $J^TJ$ only the blocks on and above the diagonal of [`BLOCKS`]).
    fn add(&mut self, rows: &Rows) {
        self.parts[0] += rows.r_tcp.norm_squared();
        add_upper(&mut self.jtj_tcp, &mut self.jtr, &rows.j_tcp, &rows.r_tcp);
        if rows.r_rot.nrows() > 0 {
            self.parts[1] += rows.r_rot.norm_squared();
            add_upper(&mut self.jtj_rot, &mut self.jtr, &rows.j_rot, &rows.r_rot);
        }
    }
    fn merge(mut self, other: Self) -> Self {
        self.parts[0] += other.parts[0];
        self.parts[1] += other.parts[1];
        self.jtj_tcp += other.jtj_tcp;
        self.jtj_rot += other.jtj_rot;
        self.jtr += other.jtr;
        self
    }
    /// $V$ of all measurement rows.
    fn cost(&self) -> f64 {
        self.parts[0] + self.parts[1]
    }
    /// $J^TJ$ of all measurement rows.
    fn jtj(&self) -> DMatrix<f64> {
        &self.jtj_tcp + &self.jtj_rot
    }
}

/// Boundaries of the blocks of parameters in which $J^TJ$ is accumulated: only the blocks on
/// and above the diagonal are formed (two thirds of the products), [`mirror_upper`] fills the
/// rest.
const BLOCKS: [usize; 4] = [0, 23, 46, NUM_PARAMS];

/// Adds $J^TJ$ (its blocks on and above the diagonal of [`BLOCKS`]) to `jtj` and $J^Tr$ to
/// `jtr`.
///
/// Every operand of nalgebra's products here has row stride 1: $J^T$ is an owned copy, not a
/// strided view of $J$'s storage. A view with row stride > 1 reaches nalgebra's `axcpy`
/// through `gemm`'s small-matrix path (fewer than 6 rows: a block of one pose) and writes past
/// its bounding box (nalgebra issue #1616; `free(): invalid next size` on 65–67 poses). The
/// workspace's `clippy.toml` forbids creating such views.
fn add_upper(jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>, j: &DMatrix<f64>, r: &DVector<f64>) {
    let jt = j.transpose();
    for w in BLOCKS.windows(2) {
        let (a, b) = (w[0], w[1]);
        jtj.view_mut((a, a), (b - a, NUM_PARAMS - a)).gemm(
            1.0,
            &jt.rows(a, b - a),
            &j.columns(a, NUM_PARAMS - a),
            1.0,
        );
    }
    jtr.gemv(1.0, &jt, r, 1.0);
}

/// Copies the blocks of `m` above the diagonal of [`BLOCKS`] to those below it.
fn mirror_upper(m: &mut DMatrix<f64>) {
    for w in BLOCKS.windows(2) {
        for r in w[0]..w[1] {
            for c in 0..w[0] {
                m[(r, c)] = m[(c, r)];
            }
        }
    }
}

impl Problem<'_> {
    fn theta(&self, p: &P69) -> Vec<f64> {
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
                .copy_from(&((tcp - m.tcp) * s));
            f.write_rows(
                &Mat3::from_diagonal_element(s),
                false,
                &mut rows.j_tcp,
                3 * i,
            );
            if let (true, Some(or)) = (self.has_orientation(k), m.orientation) {
                let w = s * self.orient_w;
                let e = log_so3(&(rotation * exp_so3(&or).inverse()));
                rows.r_rot.fixed_rows_mut::<3>(3 * o).copy_from(&(e * w));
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
    fn data_normal(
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
    fn normal_of(&self, p: &P69, data: &DataNormal) -> Normal<NUM_PARAMS> {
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

/// Fewest poses of a general calibration.
const MIN_POSES: usize = 30;

/// Calibrates the general model (all 69 parameters of [`super::general_params`]) on the
/// measurements `data` (measurement frame), starting from the non-parallel calibration of
/// `nominal` (robot frame; it supplies strokes, masses, plate, TCP and assembly). See the
/// module documentation.
///
/// # Errors
/// [`GeneralCalibrationError::Calibration`] when the non-parallel calibration fails (too few
/// measurements — at least 30 —, invalid ones, its guard, the registration) or the priors or the
/// result are not valid; [`GeneralCalibrationError::Start`] when the start cannot be
/// evaluated; [`GeneralCalibrationError::NotIdentifiable`] when the guard fails and
/// [`CalibrationOptions::enforce_guard`] is set.
pub fn calibrate_general(
    data: &[Measurement],
    nominal: &Robot,
    options: &GeneralOptions,
) -> Result<GeneralCalibration, GeneralCalibrationError> {
    let (used, start, theta0) = start_of(data, nominal, options)?;
    fit(&used, nominal, theta0, start, options)
}

/// [`calibrate_general`] from the parameters `start` instead of the non-parallel calibration
/// (e.g. the previous general calibration of the same robot; frames as in
/// [`GeneralCalibration::params`]). The non-parallel calibration still runs: its blunder rule
/// chooses the poses, and it is the report's [`GeneralCalibration::start`]. In
/// [`GeneralFitMode::Subspace`] the subspace is that of the Jacobian at `start`, in
/// [`GeneralFitMode::Prior`] the prior is centred on `start`.
///
/// # Errors
/// As [`calibrate_general`].
pub fn calibrate_general_from(
    data: &[Measurement],
    nominal: &Robot,
    start: &GeneralParams,
    options: &GeneralOptions,
) -> Result<GeneralCalibration, GeneralCalibrationError> {
    let (used, nonparallel, _) = start_of(data, nominal, options)?;
    fit(&used, nominal, start.clone(), nonparallel, options)
}

/// The checks, the non-parallel calibration, the poses it keeps and its parameters in the
/// robot frame ($\theta_0$ of [`calibrate_general`]).
fn start_of(
    data: &[Measurement],
    nominal: &Robot,
    options: &GeneralOptions,
) -> Result<(Vec<Measurement>, ModelCalibration, GeneralParams), GeneralCalibrationError> {
    options.validate()?;
    if data.len() < MIN_POSES {
        return Err(CalibrationError::TooFewMeasurements {
            needed: MIN_POSES,
            got: data.len(),
        }
        .into());
    }
    let nominal_chain = ChainModel::nonparallel(nominal);
    let start = calibrate_nonparallel(data, &nominal_chain, &options.per_chain)?;
    let used = start
        .report
        .outliers
        .kept(data, &start.report.outliers.outliers);
    let (robot_frame_chain, frame) =
        to_robot_frame(&start.model, &start.report.outliers, data, &nominal_chain)?;
    let start_robot = robot_frame_chain.to_robot(nominal, &nominal.params().name)?;
    let theta0 = GeneralParams::from_robot(&start_robot, &frame);
    Ok((used, start, theta0))
}

/// Range of [`GeneralOptions::position_sigma_m`] (m) and
/// [`GeneralOptions::orientation_sigma_rad`] (rad): their ratio weighs the orientation rows and
/// the prior against the positions, so both stay within nine decades of each other.
pub const SIGMA_RANGE: std::ops::RangeInclusive<f64> = 1e-9..=1.0;
/// Range of the prior's widening factor of [`GeneralFitMode::Prior`].
pub const PRIOR_FACTOR_RANGE: std::ops::RangeInclusive<f64> = 1e-6..=1e6;
/// Range of [`GeneralOptions::rank_tolerance`].
pub const RANK_TOLERANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-12..=0.5;

impl GeneralOptions {
    /// Checks every option: [`GeneralOptions::per_chain`] ([`CalibrationOptions::validate`]),
    /// [`GeneralOptions::lm`], the prior σ's ([`PriorSigmas::validate`]), the σ's in
    /// [`SIGMA_RANGE`], the prior factor in [`PRIOR_FACTOR_RANGE`], the rank tolerance in
    /// [`RANK_TOLERANCE_RANGE`]. Within these ranges every weight of the fit
    /// ($\sigma_p/\sigma_o$, $\sigma_p/(f\sigma_j)$ and its square, $\sigma_j^2 (J^TJ)_{jj}$)
    /// is a normal, finite number.
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the option (`position_sigma_m`,
    /// `orientation_sigma_rad`, `mode.factor`, `rank_tolerance`, `priors.length_m`, `lm.…`,
    /// `outliers.…`, `guard.…`).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        self.per_chain.validate()?;
        super::per_chain::validate_lm(&self.lm, "lm")?;
        self.priors.validate().map_err(CalibrationError::option)?;
        CalibrationError::check_range("position_sigma_m", self.position_sigma_m, SIGMA_RANGE)?;
        CalibrationError::check_range(
            "orientation_sigma_rad",
            self.orientation_sigma_rad,
            SIGMA_RANGE,
        )?;
        CalibrationError::check_range("rank_tolerance", self.rank_tolerance, RANK_TOLERANCE_RANGE)?;
        if let GeneralFitMode::Prior { factor } = self.mode {
            CalibrationError::check_range("mode.factor", factor, PRIOR_FACTOR_RANGE)?;
        }
        Ok(())
    }
}

/// The fit from `theta0` on the poses `used`.
fn fit(
    used: &[Measurement],
    nominal: &Robot,
    theta0: GeneralParams,
    start: ModelCalibration,
    options: &GeneralOptions,
) -> Result<GeneralCalibration, GeneralCalibrationError> {
    let sigma = options.priors.per_param();
    let orient_w = if options.orientation {
        options.position_sigma_m / options.orientation_sigma_rad
    } else {
        0.0
    };
    let mut rows = 0;
    let mut with_orientation = 0;
    for m in used {
        rows += 3;
        if orient_w > 0.0 && m.orientation.is_some() {
            rows += 3;
            with_orientation += 1;
        }
    }
    let mut problem = Problem {
        data: used,
        sw: normalised_sqrt_weights(used),
        orient_w,
        rows,
        template: nominal,
        theta0: theta0.values().to_vec(),
        map: Map::Prior { w: Vec::new() },
        workspaces: used.iter().map(|_| Mutex::default()).collect(),
    };
    let model0 = GeneralModel::new(theta0.clone(), nominal)?;
    let start_error = |(index, reason)| GeneralCalibrationError::Start { index, reason };
    // One pass at the start gives its identifiable subspace, the TCP rows' Jacobian (for the
    // σ of the predicted TCP) and the solver's first normal equations.
    let (data0, j0) = problem.data_normal(&model0, true).map_err(start_error)?;
    let j0 = scaled(&j0.ok_or(CalibrationError::NonFinite)?, &sigma);
    let initial_cost = data0.cost();
    if !(initial_cost.is_finite()
        && finite_values(data0.jtj().as_slice())
        && finite_values(data0.jtr.as_slice())
        && finite_values(j0.as_slice()))
    {
        return Err(CalibrationError::NonFinite.into());
    }
    let start_subspace = || {
        let (singular_values0, full_basis) = eigen_basis(&scaled_normal(&data0.jtj(), &sigma));
        let sub0 = subspace_of(singular_values0, &full_basis, options.rank_tolerance);
        (full_basis, sub0)
    };
    let ((full_basis, sub0), rep) = match options.mode {
        GeneralFitMode::Subspace => {
            let (full_basis, sub0) = start_subspace();
            let v = DMatrix::from_fn(NUM_PARAMS, NUM_PARAMS, |i, c| sigma[i] * full_basis[(i, c)]);
            problem.map = Map::Subspace {
                t: v,
                rank: sub0.rank,
            };
            let p0 = P69::zeros();
            let ne0 = problem.normal_of(&p0, &data0);
            let rep = minimize_normal_from(&problem, p0, ne0, &options.lm);
            ((full_basis, sub0), rep)
        }
        GeneralFitMode::Prior { factor } => {
            problem.map = Map::Prior {
                w: sigma
                    .iter()
                    .map(|s| options.position_sigma_m / (factor * s))
                    .collect(),
            };
            let p0 = P69::from_column_slice(theta0.values());
            let ne0 = problem.normal_of(&p0, &data0);
            // The start's subspace is needed only after the fit: it is formed while the fit
            // runs (a thread of its own when one is free).
            rayon::join(start_subspace, || {
                minimize_normal_from(&problem, p0, ne0, &options.lm)
            })
        }
    };
    if sub0.rank == 0 {
        return Err(nothing_identifiable(
            used,
            nominal,
            &options.per_chain.guard,
        ));
    }
    let theta = GeneralParams::from_values(problem.theta(&rep.params))
        .filter(|t| t.values().iter().all(|v| v.is_finite()))
        .ok_or(CalibrationError::NonFinite)?;
    // The measurement cost (the solver's cost without the prior or pin residuals) and its TCP
    // part.
    let tcp_cost = rep.parts[0];
    let cost = rep.parts[0] + rep.parts[1];
    if !cost.is_finite() {
        return Err(CalibrationError::NonFinite.into());
    }
    // The σ-scaled normal matrix of the measurements at the solution, from the solver's last
    // normal equations (without the prior or the pins).
    let mut n = DMatrix::from_fn(NUM_PARAMS, NUM_PARAMS, |i, c| rep.jtj[(i, c)]);
    let n_scaled = match &problem.map {
        Map::Prior { w } => {
            for c in 0..NUM_PARAMS {
                n[(c, c)] -= w[c] * w[c];
            }
            scaled_normal(&n, &sigma)
        }
        Map::Subspace { rank, .. } => {
            for c in *rank..NUM_PARAMS {
                n[(c, c)] -= 1.0;
            }
            &full_basis * n * full_basis.transpose()
        }
    };
    if !finite_values(n_scaled.as_slice()) {
        return Err(CalibrationError::NonFinite.into());
    }
    // The identifiability at the solution, in the identifiable subspace of the start (the
    // joint splits that a twisted solution makes visible, weakly, are not counted).
    let sub = restrict(&n_scaled, &sub0.basis);
    let dof = rows.saturating_sub(sub.rank).max(1);
    let residual_sigma = (cost / dof as f64).sqrt();
    let identifiability =
        GeneralIdentifiability::new(&sub, &options.priors, residual_sigma, nominal, &theta0);
    let (position_only, gained) = if with_orientation > 0 {
        // The positions alone, at the start.
        let sp = subspace_of_normal(
            &scaled_normal(&data0.jtj_tcp, &sigma),
            options.rank_tolerance,
        );
        let dofp = (3 * used.len()).saturating_sub(sp.rank).max(1);
        let ip = GeneralIdentifiability::new(
            &sp,
            &options.priors,
            (tcp_cost / dofp as f64).sqrt(),
            nominal,
            &theta0,
        );
        let gained = gained_combinations(&ip, &identifiability);
        (Some(ip), gained)
    } else {
        (None, Vec::new())
    };
    let std_dev = std_devs(&sub, &sigma, residual_sigma);
    let max_tcp_sigma_m = max_tcp_sigma(&j0, &sub, residual_sigma);
    let robot_meas = theta.frame().transform_robot(
        &theta.to_robot(nominal, &format!("{}-general", nominal.params().name))?,
    )?;
    let mut report = GeneralReport {
        measurements: used.len(),
        orientation_measurements: with_orientation,
        mode: options.mode,
        initial_cost,
        cost,
        rms_tcp: (tcp_cost / used.len() as f64).sqrt(),
        iterations: rep.iterations,
        termination: rep.termination,
        identifiability,
        position_only,
        gained_with_orientation: gained,
        std_dev,
        max_tcp_sigma_m,
        outliers: start.report.outliers.clone(),
        guard: Vec::new(),
    };
    if !finite_report(&report) {
        return Err(CalibrationError::NonFinite.into());
    }
    report.guard = guard(
        &report,
        &theta,
        &theta0,
        used,
        nominal,
        &options.per_chain.guard,
    );
    if options.per_chain.enforce_guard
        && let Some(f) = report.guard.first()
    {
        return Err(GeneralCalibrationError::NotIdentifiable(Box::new(
            f.clone(),
        )));
    }
    Ok(GeneralCalibration {
        robot: robot_meas,
        params: theta,
        start_params: theta0,
        start,
        report,
    })
}

/// The error of a start whose σ-scaled Jacobian has rank 0 (nothing identifiable, e.g. all
/// of it round-off): the conditioning check of the guard with an infinite condition number,
/// whether the guard is enforced or not (there is no fit to report).
fn nothing_identifiable(
    used: &[Measurement],
    nominal: &Robot,
    limits: &GuardLimits,
) -> GeneralCalibrationError {
    let x: Vec<Vec3> = used.iter().map(|m| m.tcp).collect();
    let q: Vec<Vec3> = used.iter().map(|m| m.q).collect();
    let strokes = nominal.strokes().map(|s| s[1] - s[0]);
    GeneralCalibrationError::NotIdentifiable(Box::new(GeneralGuardFailure {
        check: GuardCheck::Conditioning,
        parameter: "subspace".into(),
        value: f64::INFINITY,
        limit: limits.max_condition_number,
        hint: pose_hint(&x, &q, strokes),
    }))
}

/// `true` when every number of the report is finite, except the σ's documented as infinite
/// (a parameter not identifiable by itself) — never NaN.
fn finite_report(r: &GeneralReport) -> bool {
    let identifiability = |i: &GeneralIdentifiability| {
        i.residual_sigma_m.is_finite()
            && !i.condition_number.is_nan()
            && finite_values(&i.singular_values)
            && i.combinations
                .iter()
                .all(|c| c.sigma.is_none_or(f64::is_finite) && finite_values(&c.coefficients))
    };
    [r.initial_cost, r.cost, r.rms_tcp, r.max_tcp_sigma_m]
        .iter()
        .all(|v| v.is_finite())
        && r.std_dev.iter().all(|v| !v.is_nan())
        && identifiability(&r.identifiability)
        && r.position_only.as_ref().is_none_or(identifiability)
}

/// $D N D$ with $D = \operatorname{diag}(\sigma)$: the normal matrix of $J D$ from that of $J$.
fn scaled_normal(n: &DMatrix<f64>, sigma: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(NUM_PARAMS, NUM_PARAMS, |i, c| {
        sigma[i] * n[(i, c)] * sigma[c]
    })
}

/// $J D$.
fn scaled(j: &DMatrix<f64>, sigma: &[f64]) -> DMatrix<f64> {
    let mut js = j.clone();
    for (c, s) in sigma.iter().enumerate() {
        js.column_mut(c).scale_mut(*s);
    }
    js
}

/// The subspace spanned by `basis` with the singular values of $J_s$ within it ($J_s^TJ_s$ =
/// `n_scaled`).
fn restrict(n_scaled: &DMatrix<f64>, basis: &DMatrix<f64>) -> Subspace {
    let inner = subspace_of_normal(&(basis.transpose() * n_scaled * basis), 0.0);
    let rank = inner.rank.min(basis.ncols());
    let mut singular_values = inner.singular_values;
    singular_values.resize(n_scaled.ncols(), 0.0);
    Subspace {
        singular_values,
        rank,
        basis: basis * inner.basis.columns(0, rank),
    }
}

/// σ of each parameter identifiable by itself, else infinity.
fn std_devs(sub: &Subspace, sigma: &[f64], residual_sigma: f64) -> Vec<f64> {
    (0..NUM_PARAMS)
        .map(|j| {
            let row = sub.basis.row(j);
            if (row.norm_squared() - 1.0).abs() > 1e-6 {
                return f64::INFINITY;
            }
            let var: f64 = (0..sub.rank)
                .map(|c| (row[c] / sub.singular_values[c]).powi(2))
                .sum();
            sigma[j] * residual_sigma * var.sqrt()
        })
        .collect()
}

/// The largest σ of a predicted TCP over the poses: $\hat\sigma\,|J_k V_r \Lambda^{-1/2}|_F$
/// (`js` the σ-scaled, weighted TCP rows, three per pose).
fn max_tcp_sigma(js: &DMatrix<f64>, sub: &Subspace, residual_sigma: f64) -> f64 {
    let jz = js * &sub.basis;
    (0..js.nrows())
        .step_by(3)
        .map(|i| {
            let mut v = 0.0;
            for a in 0..3 {
                for c in 0..sub.rank {
                    v += (jz[(i + a, c)] / sub.singular_values[c]).powi(2);
                }
            }
            residual_sigma * v.sqrt()
        })
        .fold(0.0, f64::max)
}

/// The structured combinations (gauges and splits) that are invisible to the positions and
/// seen (identified, or partly: together with other invisible ones) with orientations.
fn gained_combinations(
    positions: &GeneralIdentifiability,
    with: &GeneralIdentifiability,
) -> Vec<Combination> {
    with.combinations
        .iter()
        .filter(|c| c.group == STRUCTURED && c.status != Status::NotIdentifiable)
        .filter(|c| {
            positions
                .combinations
                .iter()
                .any(|p| p.words == c.words && p.status == Status::NotIdentifiable)
        })
        .cloned()
        .collect()
}

/// The guard's checks of a general fit.
fn guard(
    report: &GeneralReport,
    theta: &GeneralParams,
    theta0: &GeneralParams,
    used: &[Measurement],
    nominal: &Robot,
    limits: &GuardLimits,
) -> Vec<GeneralGuardFailure> {
    let x: Vec<Vec3> = used.iter().map(|m| m.tcp).collect();
    let q: Vec<Vec3> = used.iter().map(|m| m.q).collect();
    let strokes = nominal.strokes().map(|s| s[1] - s[0]);
    let hint = || pose_hint(&x, &q, strokes);
    let mut out = Vec::new();
    let cond = report.identifiability.condition_number;
    if !(cond <= limits.max_condition_number) {
        out.push(GeneralGuardFailure {
            check: GuardCheck::Conditioning,
            parameter: "subspace".into(),
            value: cond,
            limit: limits.max_condition_number,
            hint: hint(),
        });
    }
    if !(report.max_tcp_sigma_m <= limits.max_sigma_length_m) {
        out.push(GeneralGuardFailure {
            check: GuardCheck::Precision,
            parameter: "TCP".into(),
            value: report.max_tcp_sigma_m,
            limit: limits.max_sigma_length_m,
            hint: hint(),
        });
    }
    for j in 0..NUM_PARAMS {
        let (a, b) = (theta.values()[j], theta0.values()[j]);
        let (value, limit) = match group(j) {
            ParamGroup::Length => ((a - b).abs(), limits.max_length_change_m),
            ParamGroup::TrackAngle => ((a - b).abs().to_degrees(), limits.max_direction_change_deg),
            ParamGroup::TrackScale => ((a / b - 1.0).abs(), limits.max_scale_change),
            ParamGroup::FrameTranslation | ParamGroup::FrameRotation => continue,
            _ => ((a - b).abs(), limits.max_offset_change_m),
        };
        if !(value <= limit) {
            out.push(GeneralGuardFailure {
                check: GuardCheck::Plausibility,
                parameter: name(j),
                value,
                limit,
                hint: hint(),
            });
        }
    }
    out
}

/// A general calibration expressed in the robot frame, as [`to_robot_frame`] expresses a
/// per-chain one: the nominal model registered rigidly to the poses the calibration used gives
/// the tracker frame $x_T = R x_R + t$, and the measurement-frame robot is mapped by its
/// inverse ([`TrackerFrame::transform_robot`]).
///
/// # Errors
/// [`CalibrationError::Registration`] when the registration fails; [`CalibrationError::Model`].
pub fn general_to_robot_frame(
    calibration: &GeneralCalibration,
    data: &[Measurement],
    nominal: &Robot,
) -> Result<(Robot, TrackerFrame), CalibrationError> {
    let outliers = &calibration.report.outliers;
    let used = outliers.kept(data, &outliers.outliers);
    let registration =
        register(&used, &ChainModel::nonparallel(nominal)).ok_or(CalibrationError::Registration)?;
    let frame = TrackerFrame::from_registration(&registration);
    Ok((frame.inverse().transform_robot(&calibration.robot)?, frame))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The normal-matrix accumulation on blocks of 1, 2 and 32 poses (3, 6 and 96 rows) equals
    /// the naive $J^TJ$, $J^Tr$. With a strided view of $J$ as $J^T$ (nalgebra issue #1616) the
    /// block of one pose wrote past its columns: wrong sums here, a heap corruption in use.
    #[test]
    fn normal_accumulation_of_small_blocks_is_exact() {
        for m in [3, 6, 9, 96] {
            let j = DMatrix::from_fn(m, NUM_PARAMS, |r, c| ((r * 31 + c * 7) % 13) as f64 - 6.0);
            let r = DVector::from_fn(m, |i, _| i as f64 * 0.5 - 1.0);
            let mut jtj = DMatrix::zeros(NUM_PARAMS, NUM_PARAMS);
            let mut jtr = DVector::zeros(NUM_PARAMS);
            add_upper(&mut jtj, &mut jtr, &j, &r);
            mirror_upper(&mut jtj);
            let mut expect = DMatrix::<f64>::zeros(NUM_PARAMS, NUM_PARAMS);
            for a in 0..NUM_PARAMS {
                for b in 0..NUM_PARAMS {
                    expect[(a, b)] = (0..m).map(|k| j[(k, a)] * j[(k, b)]).sum();
                }
            }
            let expect_r =
                DVector::from_fn(NUM_PARAMS, |a, _| (0..m).map(|k| j[(k, a)] * r[k]).sum());
            assert_eq!(jtj, expect, "J^TJ of {m} rows");
            assert_eq!(jtr, expect_r, "J^Tr of {m} rows");
        }
    }
}
