//! Per-chain calibration by closure residuals [Dressler2007, Sec. III-A, eq. (15)].
//!
//! For chain $i$ and pose $k$ the closure residual is
//! $r_{ik} = L_i^2 - |x_k - a_i - c_i q_{ik}|^2$ and the cost is the sum of squares
//! $V = \sum_{ik} w_k r_{ik}^2$ (eq. (15) with T5 fixed; weights normalised to mean 1 over the
//! poses used). The problems are solved by Levenberg–Marquardt on their normal equations
//! (`calibration::closure_fit`, `calibration::normal_lm`, both private) with analytic derivatives.
//!
//! - **Non-parallel model**: per chain $L_i, a_i$ and the track vector $c_i$ — free (direction
//!   and scale, 7 parameters per chain; [`ScaleMode::Free`]) or by two angles at the nominal
//!   scale (6; [`ScaleMode::Fixed`]). The chains are independent problems.
//! - **Parallel model**: per chain $L_i, a_i$ with one common $c$: fitted jointly with all
//!   chains ([`ParallelDirection::Fit`], the model's least-squares fit; 15 parameters, 14 at a
//!   fixed scale), or fixed at the mean of the non-parallel $c_i$ (the paper's choice,
//!   [`ParallelDirection::NonparallelMean`]) or at a given vector.
//!
//! The pipeline: the nominal model is carried into the measurement frame by a rigid registration
//! ([`super::registration`]), so a tracker rotated by degrees and offset by metres converges as
//! fast as the identity; blunders are found and left out ([`super::robust`], with the
//! non-parallel model); the result is checked by the identifiability guard ([`super::guard`]).

use nalgebra::{DMatrix, SMatrix, SVector};
use serde::Serialize;
use thiserror::Error;

use super::campaign::CampaignError;
use super::closure_fit::{
    self, ChainFit, JointParallelFit, Poses, Reference, Track, basis, chain_point, joint_point,
};
use super::data::Measurement;
use super::frame::TrackerFrame;
use super::guard::{ChainCheck, GuardFailure, GuardLimits, check, pose_hint};
use super::identify::{Identifiability, analyse_normal};
use super::lm::{LmOptions, Termination};
use super::normal_lm::{NormalReport, minimize_normal};
use super::registration::{Registration, register, register_pairs, transform_chains};
use super::report::{CalibrationReport, ChainReport, frame_report, yaw_elevation_deg};
use super::robust::{
    OutlierOptions, OutlierPolicy, OutlierReport, SCREEN_THRESHOLD, inliers, limit,
    normalised_sqrt_weights, outliers, robust_sigma, selected, tcp_residuals,
};
use crate::error::{KinematicsError, ModelError};
use crate::kinematics::chain;
use crate::math::{Mat3, Vec3};
use crate::robot::{Chain, ChainModel, TrackLayout};

/// Whether the track scale $|c_i|$ is estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScaleMode {
    /// The track vector is free: direction and scale (default; absorbs encoder scale errors as
    /// Table I's non-unit $c_i$ do).
    #[default]
    Free,
    /// Direction by two angles; the scale stays at the initial (nominal) $|c_i|$.
    Fixed,
}

/// The common track vector of the parallel model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub enum ParallelDirection {
    /// Fitted jointly with the per-chain parameters (the parallel model's least-squares fit;
    /// default), starting from the mean of the non-parallel fit's $c_i$.
    #[default]
    Fit,
    /// The mean of the non-parallel fit's $c_i$, as the paper used the mean of earlier measured
    /// directions.
    NonparallelMean,
    /// A given $c$ (measurement frame; its norm is the scale).
    Given(Vec3),
}

/// Options of the per-chain calibration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationOptions {
    /// Solver options. Default [`LmOptions::default`] with an initial damping of $10^{-7}$.
    pub lm: LmOptions,
    /// Scale of the track vectors. Default [`ScaleMode::Free`].
    pub scale: ScaleMode,
    /// Register the nominal model rigidly to the data for the initial guess. Default `true`
    /// (needed when the measurement frame differs from the nominal model's frame).
    pub register: bool,
    /// Blunder detection. Default [`OutlierOptions::default`] (reject at 5 robust σ).
    pub outliers: OutlierOptions,
    /// Limits of the identifiability guard. Default [`GuardLimits::default`].
    pub guard: GuardLimits,
    /// Fail with [`CalibrationError::NotIdentifiable`] when a check of the guard fails (default
    /// `true`); with `false` the failures are only listed in [`CalibrationReport::guard`].
    pub enforce_guard: bool,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            // The registered nominal starts within ~mm of the solution: with the usual initial
            // damping of 1e-3 the first steps crawl along the weakly determined directions
            // (6–7 iterations per chain); 1e-7 needs 2–3, with the same minimum.
            lm: LmOptions {
                initial_lambda: 1e-7,
                ..LmOptions::default()
            },
            scale: ScaleMode::Free,
            register: true,
            outliers: OutlierOptions::default(),
            guard: GuardLimits::default(),
            enforce_guard: true,
        }
    }
}

/// A calibrated per-chain model with its report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelCalibration {
    /// The calibrated model (measurement frame; strokes and assembly from the nominal; cart and
    /// plate masses from the nominal, link-cluster masses scaled with the calibrated lengths).
    pub model: ChainModel,
    /// The report.
    pub report: CalibrationReport,
}

/// Why a calibration could not be run or cannot be trusted.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Not enough measurements for the number of parameters.
    #[error("{got} measurements, at least {needed} needed")]
    TooFewMeasurements {
        /// Minimum.
        needed: usize,
        /// Given (after outliers are removed).
        got: usize,
    },
    /// A measurement has a non-finite value (cart positions, TCP or orientation), an
    /// orientation component beyond ±[`super::data::MAX_COORDINATE`] rad, or a weight that is
    /// not finite and > 0.
    #[error(
        "measurement {} has a non-finite value (q, x,y,z or rx,ry,rz), an orientation beyond \
         ±1e6 rad or a weight that is not finite and > 0",
        .index + 1
    )]
    InvalidMeasurement {
        /// 0-based index into the measurements (the message counts from 1).
        index: usize,
    },
    /// The fitted parameters do not form a valid model (e.g. a diverged fit).
    #[error("the fitted parameters are not a valid model: {0}")]
    Model(#[from] ModelError),
    /// The nominal model cannot be registered to the data (fewer than 3 poses where its forward
    /// kinematics has a solution).
    #[error("cannot register the nominal model to the data")]
    Registration,
    /// The synthetic campaign of an experiment could not be generated.
    #[error("the campaign could not be generated: {0}")]
    Campaign(#[from] CampaignError),
    /// The result failed a check of the identifiability guard (the first failure; all are in
    /// the report when the guard is not enforced).
    #[error(transparent)]
    NotIdentifiable(Box<GuardFailure>),
    /// The solver's cost is not finite (extreme values in the data).
    #[error("the fit cannot be evaluated on these measurements (non-finite cost)")]
    NonFinite,
    /// The fitted model has no forward kinematics at more than half of the poses, so no
    /// robust σ of the residuals exists (a blunder so large that it pulls the whole fit, e.g.
    /// a cart position read as 0).
    #[error(
        "the fitted model has no forward kinematics at {failed} of {of} measurements: a blunder \
         too large for the fit pulls it (check the rows the report lists)"
    )]
    NoForwardKinematics {
        /// Measurements without forward kinematics at the fitted model.
        failed: usize,
        /// Measurements in the fit.
        of: usize,
    },
    /// An option is outside its range.
    #[error("option `{option}` {reason}")]
    InvalidOption {
        /// The option's path, e.g. `outliers.min_sigma_m` or `position_sigma_m`.
        option: String,
        /// Its range and the value given.
        reason: String,
    },
    /// The forward kinematics of the initial model has no solution at a measurement (an
    /// explicit fit cannot start; leave that pose out, e.g. as the blunder the closure fit
    /// found).
    #[error("the initial model has no forward kinematics at measurement {}: {source}", .index + 1)]
    Start {
        /// 0-based index into the measurements (the message counts from 1).
        index: usize,
        /// Why.
        #[source]
        source: KinematicsError,
    },
}

impl CalibrationError {
    /// [`CalibrationError::InvalidOption`] unless `value` is in `range` (NaN never is).
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming `option`, its range and `value`.
    pub(crate) fn check_range(
        option: &str,
        value: f64,
        range: std::ops::RangeInclusive<f64>,
    ) -> Result<(), Self> {
        if range.contains(&value) {
            Ok(())
        } else {
            Err(Self::InvalidOption {
                option: option.to_owned(),
                reason: format!(
                    "must be in [{:e}, {:e}] (got {value:e})",
                    range.start(),
                    range.end()
                ),
            })
        }
    }

    /// [`CalibrationError::InvalidOption`] for a validation error of an option struct (e.g.
    /// [`super::PriorSigmas::validate`]'s [`ModelError::Invalid`]).
    pub(crate) fn option(e: ModelError) -> Self {
        match e {
            ModelError::Invalid { field, reason } => Self::InvalidOption {
                option: field,
                reason,
            },
            other => Self::Model(other),
        }
    }
}

/// Largest [`LmOptions::max_iterations`] of a calibration.
pub const MAX_LM_ITERATIONS: usize = 100_000;

impl CalibrationOptions {
    /// Checks every option ([`LmOptions`], [`OutlierOptions`], [`GuardLimits`]; ranges in
    /// their `validate`).
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the first option out of its range.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        validate_lm(&self.lm, "lm")?;
        self.outliers.validate()?;
        self.guard.validate()
    }
}

/// Checks solver options: `max_iterations` in [1, [`MAX_LM_ITERATIONS`]], the tolerances in
/// [0, 1], `initial_lambda` in [1e-300, `max_lambda`], `max_lambda` at most 1e300 (`prefix`
/// names the struct in the error, e.g. `lm`).
///
/// # Errors
/// [`CalibrationError::InvalidOption`] naming the option.
pub(crate) fn validate_lm(lm: &LmOptions, prefix: &str) -> Result<(), CalibrationError> {
    if !(1..=MAX_LM_ITERATIONS).contains(&lm.max_iterations) {
        return Err(CalibrationError::InvalidOption {
            option: format!("{prefix}.max_iterations"),
            reason: format!(
                "must be in [1, {MAX_LM_ITERATIONS}] (got {})",
                lm.max_iterations
            ),
        });
    }
    let name = |field: &str| format!("{prefix}.{field}");
    CalibrationError::check_range(&name("cost_tolerance"), lm.cost_tolerance, 0.0..=1.0)?;
    CalibrationError::check_range(&name("step_tolerance"), lm.step_tolerance, 0.0..=1.0)?;
    CalibrationError::check_range(
        &name("gradient_tolerance"),
        lm.gradient_tolerance,
        0.0..=1.0,
    )?;
    CalibrationError::check_range(&name("max_lambda"), lm.max_lambda, 1e-300..=1e300)?;
    CalibrationError::check_range(
        &name("initial_lambda"),
        lm.initial_lambda,
        1e-300..=lm.max_lambda,
    )
}

/// Checks the measurements and returns the square roots of the weights normalised to mean 1.
pub(crate) fn sqrt_weights(
    data: &[Measurement],
    needed: usize,
) -> Result<Vec<f64>, CalibrationError> {
    if data.len() < needed {
        return Err(CalibrationError::TooFewMeasurements {
            needed,
            got: data.len(),
        });
    }
    for (index, m) in data.iter().enumerate() {
        let finite = m.q.iter().chain(m.tcp.iter()).all(|v| v.is_finite());
        let orientation = m.orientation.is_none_or(|r| {
            r.iter()
                .all(|v| v.is_finite() && v.abs() <= super::data::MAX_COORDINATE)
        });
        if !(finite && orientation && m.weight.is_finite() && m.weight > 0.0) {
            return Err(CalibrationError::InvalidMeasurement { index });
        }
    }
    Ok(normalised_sqrt_weights(data))
}

/// Fewest poses of a per-chain fit.
const MIN_POSES: usize = 8;

/// The fitted chains and their reports.
#[derive(Clone)]
struct Fitted {
    chains: [Chain; 3],
    reports: Vec<ChainReport>,
    joint: Option<Identifiability>,
    /// Per chain (separate fits only) $J^TJ$ at the solution in its parameters $(L, a, w)$, with
    /// the sign of $L$ taken as reported.
    normal: Vec<DMatrix<f64>>,
    /// Per chain, the exact sums at the solution (see `closure_fit::Reference`).
    references: [Reference; 3],
}

/// The parameter names of chain `i` (1-based): `L1, a1_x, a1_y, a1_z` and the track's
/// (`c1_x, c1_y, c1_z` or `theta1, phi1`).
fn chain_names(i: usize, track: &Track) -> Vec<String> {
    const NAMES: [[&str; 9]; 3] = [
        [
            "L1", "a1_x", "a1_y", "a1_z", "c1_x", "c1_y", "c1_z", "theta1", "phi1",
        ],
        [
            "L2", "a2_x", "a2_y", "a2_z", "c2_x", "c2_y", "c2_z", "theta2", "phi2",
        ],
        [
            "L3", "a3_x", "a3_y", "a3_z", "c3_x", "c3_y", "c3_z", "theta3", "phi3",
        ],
    ];
    let names = &NAMES[i - 1];
    let track_names: &[&str] = match track {
        Track::Given(_) => &[],
        Track::Free => &names[4..7],
        Track::Angles { .. } => &names[7..9],
    };
    names[..4]
        .iter()
        .chain(track_names)
        .map(|n| (*n).to_owned())
        .collect()
}

/// One chain's report. `cost` is its share of $V$ with `residuals` closure residuals.
#[allow(clippy::too_many_arguments)]
fn chain_report(
    i: usize,
    chain: &Chain,
    cost: f64,
    residuals: usize,
    iterations: usize,
    termination: Termination,
    identifiability: Identifiability,
) -> ChainReport {
    let (l, c) = (chain.length, chain.c);
    let rms = (cost / residuals.max(1) as f64).sqrt();
    let (yaw, el) = yaw_elevation_deg(&c);
    ChainReport {
        chain: i + 1,
        length: l,
        offset: chain.offset.into(),
        c: c.into(),
        unit: c.normalize().into(),
        scale: c.norm(),
        yaw_deg: yaw,
        elevation_deg: el,
        cost,
        rms_closure: rms,
        rms_length: rms / (2.0 * l.abs().max(f64::MIN_POSITIVE)),
        iterations,
        termination,
        identifiability,
    }
}

/// The relative difference between the cost of the moments' identities and the pose-by-pose
/// sum above which a fit is continued from a new reference (see [`refined`]).
const REFERENCE_DRIFT: f64 = 1e-9;

/// Runs `solve` from `p0` with the exact sums `initial` (taken at `p0` or near it), then sums the
/// poses at the solution (`at`). When that cost differs from the solver's by more than
/// [`REFERENCE_DRIFT`] (the identities' round-off grows with the reference's cost: on
/// noise-free data, where the cost falls by many orders of magnitude, it matters), the solver
/// continues from the solution with the new reference. Returns the solver's report with the
/// pose-by-pose cost, and the references at the solution.
///
/// On the campaigns of the tests the identities' cost is within ~1e-11 of the pose-by-pose one
/// (the features $\varphi$ are strongly collinear, so $\delta\vartheta^T H \delta\vartheta$
/// cancels); the reported costs are always the pose-by-pose sums.
fn refined<const N: usize, const R: usize>(
    p0: SVector<f64, N>,
    initial: [Reference; R],
    at: impl Fn(&SVector<f64, N>) -> [Reference; R],
    solve: impl Fn(SVector<f64, N>, [Reference; R]) -> NormalReport<N>,
) -> (NormalReport<N>, [Reference; R]) {
    let mut rep = solve(p0, initial);
    let mut references = initial;
    for round in 0..3 {
        let next = at(&rep.params);
        let exact: f64 = next.iter().map(|r| r.cost).sum();
        let drift = (exact - rep.cost).abs();
        let settled = !(drift > REFERENCE_DRIFT * exact) || !exact.is_finite();
        references = next;
        rep.cost = exact;
        for (part, r) in rep.parts.iter_mut().zip(&references) {
            *part = r.cost;
        }
        if settled || round == 2 {
            break;
        }
        let iterations = rep.iterations;
        rep = solve(rep.params, references);
        rep.iterations += iterations;
    }
    (rep, references)
}

/// Fits chain `i` from `start`; `near` are exact sums near it (else they are taken at `start`).
fn fit_chain_n<const N: usize>(
    poses: &Poses,
    i: usize,
    start: &Chain,
    near: Option<Reference>,
    track: Track,
    lm: &LmOptions,
) -> (Chain, ChainReport, DMatrix<f64>, Reference) {
    let problem = |reference| ChainFit {
        poses,
        chain: i,
        track,
        reference,
    };
    let w = track.start(&start.c);
    let mut p0 = SVector::<f64, N>::zeros();
    p0[0] = start.length;
    for m in 0..3 {
        p0[1 + m] = start.offset[m];
    }
    for m in 4..N {
        p0[m] = w[m - 4];
    }
    let unpack = |p: &SVector<f64, N>| chain_point(&track, p.as_slice());
    let at = |p: &SVector<f64, N>| [closure_fit::reference(poses, i, unpack(p))];
    let initial = near.map_or_else(|| at(&p0), |r| [r]);
    let (rep, [reference]) = refined(p0, initial, at, |p, [r]| {
        minimize_normal(&problem(r), p, lm)
    });
    let (l, a, c) = unpack(&rep.params);
    // $L$ enters squared: its sign is a gauge.
    let fitted = Chain {
        length: l.abs(),
        offset: a,
        c,
        stroke: start.stroke,
    };
    let mut jtj = DMatrix::from_column_slice(N, N, rep.jtj.as_slice());
    if rep.params[0] < 0.0 {
        jtj.row_mut(0).neg_mut();
        jtj.column_mut(0).neg_mut();
    }
    let id = analyse_normal(&jtj, poses.len(), rep.cost, chain_names(i + 1, &track));
    let report = chain_report(
        i,
        &fitted,
        rep.cost,
        poses.len(),
        rep.iterations,
        rep.termination,
        id,
    );
    (fitted, report, jtj, reference)
}

/// Fits the chains separately from `start`; `near` are exact sums near it (else they are
/// taken at `start`).
fn fit_chains(
    poses: &Poses,
    start: &[Chain; 3],
    near: Option<&[Reference; 3]>,
    track_of: impl Fn(&Chain) -> Track,
    lm: &LmOptions,
) -> Fitted {
    let fits: [_; 3] = std::array::from_fn(|i| {
        let track = track_of(&start[i]);
        let near = near.map(|r| r[i]);
        match track.dims() {
            0 => fit_chain_n::<4>(poses, i, &start[i], near, track, lm),
            2 => fit_chain_n::<6>(poses, i, &start[i], near, track, lm),
            _ => fit_chain_n::<7>(poses, i, &start[i], near, track, lm),
        }
    });
    let [a, b, c] = fits;
    let (chains, references) = ([a.0, b.0, c.0], [a.3, b.3, c.3]);
    Fitted {
        chains,
        reports: vec![a.1, b.1, c.1],
        joint: None,
        normal: vec![a.2, b.2, c.2],
        references,
    }
}

/// The start of the joint parallel fit from the separate (non-parallel, free track vector) fits:
/// with each chain's cost near its minimum $p_i^*$ modelled by $J_i^TJ_i$,
/// $V_i \approx V_i^* + (p_i - p_i^*)^T J_i^TJ_i (p_i - p_i^*)$, $p_i = (u_i, c_i)$ with
/// $u_i = (L_i, a_i)$, the common $c$ that minimises $\sum_i V_i$ is
/// $c = (\sum_i S_i)^{-1} \sum_i S_i c_i^*$ with the Schur complements
/// $S_i = H_{cc} - H_{cu} H_{uu}^{-1} H_{uc}$, and $u_i = u_i^* - H_{uu}^{-1} H_{uc} (c - c_i^*)$.
/// The fit then starts within the quadratic model's error of its minimum (one step instead of
/// three from the mean direction). `None` when a block is not positive definite.
fn combined_start(np: &Fitted) -> Option<([Chain; 3], Vec3)> {
    if np.normal.len() != 3 || np.normal.iter().any(|h| h.nrows() != 7) {
        return None;
    }
    let mut blocks = Vec::with_capacity(3);
    let (mut s_sum, mut b_sum) = (Mat3::zeros(), Vec3::zeros());
    for (h, ch) in np.normal.iter().zip(&np.chains) {
        let h = SMatrix::<f64, 7, 7>::from_column_slice(h.as_slice());
        let huu: SMatrix<f64, 4, 4> = h.fixed_view::<4, 4>(0, 0).into_owned();
        let huc: SMatrix<f64, 4, 3> = h.fixed_view::<4, 3>(0, 4).into_owned();
        let hcc: Mat3 = h.fixed_view::<3, 3>(4, 4).into_owned();
        let k = huu.cholesky()?.solve(&huc);
        let s = hcc - huc.transpose() * k;
        s_sum += s;
        b_sum += s * ch.c;
        blocks.push(k);
    }
    let c = s_sum.cholesky()?.solve(&b_sum);
    let chains = std::array::from_fn(|i| {
        let ch = &np.chains[i];
        let du = blocks[i] * (c - ch.c);
        Chain {
            length: ch.length - du[0],
            offset: ch.offset - Vec3::new(du[1], du[2], du[3]),
            c,
            stroke: ch.stroke,
        }
    });
    Some((chains, c))
}

/// The joint parallel fit from `start` and `c0`; `near` are exact sums near them (the
/// non-parallel solution's).
fn fit_joint_n<const N: usize>(
    poses: &Poses,
    start: &[Chain; 3],
    c0: Vec3,
    near: &[Reference; 3],
    track: Track,
    lm: &LmOptions,
) -> Fitted {
    let problem = |references| JointParallelFit {
        poses,
        track,
        references,
    };
    let mut p0 = SVector::<f64, N>::zeros();
    for (i, ch) in start.iter().enumerate() {
        p0[4 * i] = ch.length;
        for m in 0..3 {
            p0[4 * i + 1 + m] = ch.offset[m];
        }
    }
    let w = track.start(&c0);
    for m in 12..N {
        p0[m] = w[m - 12];
    }
    let unpack = |p: &SVector<f64, N>| joint_point(&track, p.as_slice());
    let at = |p: &SVector<f64, N>| {
        let (la, c) = unpack(p);
        std::array::from_fn(|i| closure_fit::reference(poses, i, (la[i].0, la[i].1, c)))
    };
    let (rep, references) = refined(p0, *near, at, |p, r| minimize_normal(&problem(r), p, lm));
    let (la, c) = unpack(&rep.params);
    let chains: [Chain; 3] = std::array::from_fn(|i| Chain {
        length: la[i].0.abs(),
        offset: la[i].1,
        c,
        stroke: start[i].stroke,
    });
    let mut names: Vec<String> = (1..=3)
        .flat_map(|i| chain_names(i, &Track::Given(c)))
        .collect();
    names.extend(track.names().iter().map(|n| (*n).to_owned()));
    let jtj = DMatrix::from_column_slice(N, N, rep.jtj.as_slice());
    let joint = analyse_normal(&jtj, 3 * poses.len(), rep.cost, names);
    let shared: Vec<usize> = (12..N).collect();
    let reports = (0..3)
        .map(|i| {
            let mut idx: Vec<usize> = (4 * i..4 * i + 4).collect();
            idx.extend(&shared);
            chain_report(
                i,
                &chains[i],
                rep.parts[i],
                poses.len(),
                rep.iterations,
                rep.termination,
                joint.subset(&idx),
            )
        })
        .collect();
    Fitted {
        chains,
        reports,
        joint: Some(joint),
        normal: Vec::new(),
        references,
    }
}

/// The nominal model in the measurement frame and the poses of the first fit.
#[derive(Clone)]
struct Start {
    registration: Option<Registration>,
    chains: [Chain; 3],
    use_it: Vec<bool>,
}

/// Registers the nominal model to the data; with [`OutlierPolicy::Reject`], screens gross
/// blunders by the registered nominal model's residuals ([`super::robust`]) and registers again
/// without them.
fn start(
    data: &[Measurement],
    s: &[f64],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Start {
    let mut use_it = vec![true; data.len()];
    // The nominal FK at every pose, once: for the registration and for the screen.
    let fk: Vec<Option<Vec3>> = if options.register {
        let q: Vec<Vec3> = data.iter().map(|m| m.q).collect();
        chain::forward_many(nominal, &q)
    } else {
        Vec::new()
    };
    let pairs = |keep: &[bool]| -> Vec<(Vec3, Vec3)> {
        fk.iter()
            .zip(data)
            .zip(keep)
            .filter_map(|((x, m), k)| x.filter(|_| *k).map(|x| (x, m.tcp)))
            .collect()
    };
    let mut registration = if options.register {
        register_pairs(&pairs(&use_it))
    } else {
        None
    };
    if let (Some(reg), OutlierPolicy::Reject) = (&registration, options.outliers.policy) {
        let residuals: Vec<Option<f64>> = fk
            .iter()
            .zip(data)
            .zip(s)
            .map(|((x, m), s)| x.map(|x| s * (reg.rotation * x + reg.translation - m.tcp).norm()))
            .collect();
        let sigma = robust_sigma(&residuals, options.outliers.min_sigma);
        let gross = outliers(&residuals, sigma, SCREEN_THRESHOLD * sigma);
        if !gross.is_empty() && data.len() - gross.len() >= MIN_POSES {
            use_it = inliers(data.len(), &gross);
            registration = register_pairs(&pairs(&use_it)).or(registration);
        }
    }
    let chains = registration
        .as_ref()
        .map_or(*nominal.chains(), |r| transform_chains(nominal, r));
    Start {
        registration,
        chains,
        use_it,
    }
}

/// A model of `layout` with the fitted chains; link-cluster masses follow the calibrated lengths
/// at the nominal mass per metre, as in [Dressler2007, Sec. III-B] ("the same density and
/// diameter ... different link lengths").
fn model_of(
    layout: TrackLayout,
    chains: [Chain; 3],
    nominal: &ChainModel,
) -> Result<ChainModel, CalibrationError> {
    let mut masses = *nominal.masses();
    for i in 0..3 {
        masses.cluster[i] *= chains[i].length / nominal.chains()[i].length;
    }
    Ok(ChainModel::new(
        layout,
        chains,
        masses,
        nominal.gravity(),
        nominal.assembly(),
    )?)
}

fn check_finite(fitted: &Fitted) -> Result<(), CalibrationError> {
    if fitted.reports.iter().all(|r| r.cost.is_finite()) {
        Ok(())
    } else {
        Err(CalibrationError::NonFinite)
    }
}

/// The non-parallel fit with blunder detection.
struct Nonparallel {
    start: Start,
    poses: Poses,
    use_it: Vec<bool>,
    fitted: Fitted,
    model: ChainModel,
    outliers: OutlierReport,
}

fn fit_nonparallel(
    data: &[Measurement],
    s: &[f64],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Result<Nonparallel, CalibrationError> {
    let start = start(data, s, nominal, options);
    let scale = options.scale;
    let track_of = |ch: &Chain| match scale {
        ScaleMode::Free => Track::Free,
        ScaleMode::Fixed => Track::Angles {
            basis: basis(&ch.c),
            scale: ch.c.norm(),
        },
    };
    let o = options.outliers;
    let mut use_it = start.use_it.clone();
    let mut rounds = 0;
    loop {
        rounds += 1;
        let poses = Poses::new(data, &use_it);
        if poses.len() < MIN_POSES {
            return Err(CalibrationError::TooFewMeasurements {
                needed: MIN_POSES,
                got: poses.len(),
            });
        }
        let fitted = fit_chains(&poses, &start.chains, None, track_of, &options.lm);
        check_finite(&fitted)?;
        let model = model_of(TrackLayout::Nonparallel, fitted.chains, nominal)?;
        let (done, report) = if o.policy == OutlierPolicy::Keep {
            (true, OutlierReport::none(o))
        } else {
            let residuals = tcp_residuals(&model, data, s);
            let sigma = robust_sigma(&residuals, o.min_sigma);
            if !sigma.is_finite() {
                return Err(CalibrationError::NoForwardKinematics {
                    failed: residuals.iter().filter(|e| e.is_none()).count(),
                    of: residuals.len(),
                });
            }
            let (limit_m, systematic) = limit(&residuals, sigma, &o);
            let found = outliers(&residuals, sigma, limit_m);
            let next = inliers(data.len(), &found);
            let usable = next.iter().filter(|u| **u).count() >= MIN_POSES;
            let done = o.policy == OutlierPolicy::Report
                || next == use_it
                || rounds >= o.max_rounds.max(1)
                || !usable;
            if !done {
                use_it = next;
            }
            let report = OutlierReport {
                options: o,
                robust_sigma_m: Some(sigma),
                limit_m: Some(limit_m),
                systematic,
                rounds,
                outliers: found,
            };
            (done, report)
        };
        if done {
            return Ok(Nonparallel {
                start,
                poses,
                use_it,
                fitted,
                model,
                outliers: report,
            });
        }
    }
}

fn hint(data: &[Measurement], use_it: &[bool], nominal: &ChainModel) -> String {
    let used = selected(data, use_it);
    let x: Vec<Vec3> = used.iter().map(|m| m.tcp).collect();
    let q: Vec<Vec3> = used.iter().map(|m| m.q).collect();
    let strokes = nominal.chains().map(|c| c.stroke[1] - c.stroke[0]);
    pose_hint(&x, &q, strokes)
}

/// The report, with the guard's verdict; an error when the guard fails and is enforced.
#[allow(clippy::too_many_arguments)]
fn finish(
    layout: TrackLayout,
    parameterisation: String,
    data: &[Measurement],
    use_it: &[bool],
    nominal: &ChainModel,
    start: &Start,
    fitted: Fitted,
    model: ChainModel,
    outliers: OutlierReport,
    noise_ratio: f64,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let checks: Vec<ChainCheck<'_>> = (0..3)
        .map(|i| ChainCheck {
            chain: i + 1,
            fitted: &fitted.chains[i],
            nominal: &start.chains[i],
            identifiability: &fitted.reports[i].identifiability,
            noise_ratio,
        })
        .collect();
    let guard = check(layout, &checks, &options.guard, &|| {
        hint(data, use_it, nominal)
    });
    if options.enforce_guard
        && let Some(first) = guard.first()
    {
        return Err(CalibrationError::NotIdentifiable(Box::new(first.clone())));
    }
    let frame = frame_report(&model, nominal);
    Ok(ModelCalibration {
        report: CalibrationReport {
            layout,
            parameterisation,
            measurements: use_it.iter().filter(|u| **u).count(),
            registration: start.registration,
            chains: fitted.reports,
            joint: fitted.joint,
            frame,
            outliers,
            guard,
        },
        model,
    })
}

/// Calibrates the non-parallel model [Dressler2007, eq. (3)] per chain by closure residuals.
///
/// `nominal` (e.g. [`ChainModel::nonparallel`] of the nominal robot, robot frame) supplies the
/// initial guess, strokes, masses and assembly mode. The result is in the measurement frame.
/// Blunders are handled by [`CalibrationOptions::outliers`]; a fit that does not converge is
/// reported in [`ChainReport::termination`].
///
/// # Errors
/// [`CalibrationError::InvalidOption`] for an option out of its range
/// ([`CalibrationOptions::validate`]); [`CalibrationError::TooFewMeasurements`] (fewer than 8),
/// [`CalibrationError::InvalidMeasurement`], [`CalibrationError::Model`] when the fitted values
/// are not a valid model, [`CalibrationError::NotIdentifiable`] when the guard fails.
pub fn calibrate_nonparallel(
    data: &[Measurement],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    options.validate()?;
    let s = sqrt_weights(data, MIN_POSES)?;
    let np = fit_nonparallel(data, &s, nominal, options)?;
    finish_nonparallel(data, nominal, np, options)
}

/// The report of the non-parallel fit `np`, with the guard's verdict.
fn finish_nonparallel(
    data: &[Measurement],
    nominal: &ChainModel,
    np: Nonparallel,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let words = match options.scale {
        ScaleMode::Free => "per chain L, a and the track vector c (direction and scale)",
        ScaleMode::Fixed => {
            "per chain L, a, direction by two angles, scale fixed at the nominal |c|"
        }
    };
    finish(
        TrackLayout::Nonparallel,
        words.to_owned(),
        data,
        &np.use_it,
        nominal,
        &np.start,
        np.fitted,
        np.model,
        np.outliers,
        1.0,
        options,
    )
}

/// The parallel model on the poses and from the start of a non-parallel fit.
fn fit_parallel(
    data: &[Measurement],
    nominal: &ChainModel,
    np: &Nonparallel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let mean = np.fitted.chains.iter().map(|c| c.c).sum::<Vec3>() / 3.0;
    let poses = &np.poses;
    // The non-parallel fit's chains start the parallel one: closer than the registered nominal.
    let begin = &np.fitted.chains;
    let near = &np.fitted.references;
    let (fitted, words) = match direction {
        ParallelDirection::Fit => {
            let (fitted, words) = match options.scale {
                ScaleMode::Free => (
                    {
                        let (begin, c0) = combined_start(&np.fitted)
                            .filter(|(ch, c)| {
                                c.iter().all(|v| v.is_finite())
                                    && ch.iter().all(|ch| ch.length.is_finite())
                            })
                            .unwrap_or((*begin, mean));
                        fit_joint_n::<15>(poses, &begin, c0, near, Track::Free, &options.lm)
                    },
                    "per chain L, a; the common track vector c (direction and scale) fitted jointly",
                ),
                ScaleMode::Fixed => (
                    fit_joint_n::<14>(
                        poses,
                        begin,
                        mean,
                        near,
                        Track::Angles {
                            basis: basis(&mean),
                            scale: mean.norm(),
                        },
                        &options.lm,
                    ),
                    "per chain L, a; the common direction fitted jointly (two angles), scale fixed",
                ),
            };
            (fitted, words.to_owned())
        }
        ParallelDirection::NonparallelMean | ParallelDirection::Given(_) => {
            let (c, rule) = match direction {
                ParallelDirection::Given(c) => (c, "given"),
                _ => (mean, "the mean of the non-parallel fit"),
            };
            let fitted = fit_chains(poses, begin, Some(near), |_| Track::Given(c), &options.lm);
            let words = format!(
                "per chain L, a; common c = ({:.6}, {:.6}, {:.6}), {rule}",
                c.x, c.y, c.z
            );
            (fitted, words)
        }
    };
    check_finite(&fitted)?;
    let model = model_of(TrackLayout::Parallel, fitted.chains, nominal)?;
    let total = |f: &Fitted| f.reports.iter().map(|r| r.cost).sum::<f64>();
    let noise_ratio = (total(&np.fitted) / total(&fitted)).sqrt().min(1.0);
    finish(
        TrackLayout::Parallel,
        words,
        data,
        &np.use_it,
        nominal,
        &np.start,
        fitted,
        model,
        np.outliers.clone(),
        if noise_ratio.is_finite() {
            noise_ratio
        } else {
            1.0
        },
        options,
    )
}

fn check_direction(direction: ParallelDirection) -> Result<(), CalibrationError> {
    if let ParallelDirection::Given(c) = direction
        && !(c.iter().all(|v| v.is_finite()) && c.norm() > 1e-9 && c.norm() < 1e6)
    {
        return Err(ModelError::Invalid {
            field: "parallel direction".into(),
            reason: "must be finite, non-zero and below 1e6".into(),
        }
        .into());
    }
    Ok(())
}

/// Calibrates the parallel model [Dressler2007, eqs. (1)–(2)]: per chain $L_i, a_i$ with the
/// common track vector chosen by `direction`. Blunders are found with a non-parallel fit (see
/// [`super::robust`]), whose mean direction also starts [`ParallelDirection::Fit`].
///
/// # Errors
/// As [`calibrate_nonparallel`]; [`CalibrationError::Model`] for a given direction that is zero
/// or not finite.
pub fn calibrate_parallel(
    data: &[Measurement],
    nominal: &ChainModel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    check_direction(direction)?;
    options.validate()?;
    let s = sqrt_weights(data, MIN_POSES)?;
    let np = fit_nonparallel(data, &s, nominal, options)?;
    fit_parallel(data, nominal, &np, direction, options)
}

/// Calibrates both models on the same poses: first the non-parallel (with blunder detection),
/// then the parallel with the common direction of `direction`. Returns `(nonparallel, parallel)`.
///
/// # Errors
/// As [`calibrate_nonparallel`] and [`calibrate_parallel`].
pub fn calibrate_both(
    data: &[Measurement],
    nominal: &ChainModel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<(ModelCalibration, ModelCalibration), CalibrationError> {
    check_direction(direction)?;
    options.validate()?;
    let s = sqrt_weights(data, MIN_POSES)?;
    let np = fit_nonparallel(data, &s, nominal, options)?;
    let parallel = fit_parallel(data, nominal, &np, direction, options);
    // The non-parallel model is judged first: its guard failure is the more telling one.
    let nonparallel = finish_nonparallel(data, nominal, np, options)?;
    Ok((nonparallel, parallel?))
}

/// A calibrated model (measurement frame; `outliers` from its calibration) expressed in the robot frame, and the tracker frame
/// that relates them: the nominal model registered rigidly to the poses the calibration used
/// (`data` without the rejected outliers) gives $x_T = R x_R + t$, and the model is mapped by
/// its inverse ([`TrackerFrame::chain_model_to_robot`]). Robot-frame coordinates then mean what
/// they mean for the nominal robot (up to its errors), so a robot-frame trajectory runs on the
/// calibrated model without conversion.
///
/// # Errors
/// [`CalibrationError::Registration`] when the registration fails; [`CalibrationError::Model`].
pub fn to_robot_frame(
    model: &ChainModel,
    outliers: &OutlierReport,
    data: &[Measurement],
    nominal: &ChainModel,
) -> Result<(ChainModel, TrackerFrame), CalibrationError> {
    let used = outliers.kept(data, &outliers.outliers);
    let registration = register(&used, nominal).ok_or(CalibrationError::Registration)?;
    let frame = TrackerFrame::from_registration(&registration);
    Ok((frame.chain_model_to_robot(model)?, frame))
}
