//! Estimation of the base parameters from a log of cart positions and forces.
//!
//! From a log at the control rate $f_s$ (positions $q_k$, forces $\tau_k$, what a drive
//! gives), [`estimate`]:
//! 1. low-passes $q$ by a zero-phase Butterworth filter ([`super::filter`], order 4 forward and
//!    backward, $f_q$ = 100 Hz by default) and differentiates by central differences for
//!    $\dot q$, $\ddot q$;
//! 2. corrects the zero-order hold: the force logged at $t_k$ acts over $[t_k, t_{k+1})$, and the
//!    central difference at $t_k$ averages the acceleration over $[t_{k-1}, t_{k+1}]$ with a
//!    triangular weight, so the force that belongs to it is $\tfrac12(\tau_{k-1} + \tau_k)$
//!    (regressing $\tau_k$ instead biases the viscous friction by many σ). These forces and the
//!    Coulomb columns $\tanh(\dot q_k/v_s)$ are low-passed at the full rate by the position
//!    filter, as $\ddot q$ was: the acceleration is the filtered one, so the step of the
//!    friction at a velocity reversal is smoothed in $M\ddot q$ and must be in the Coulomb
//!    column too, and the forces' content above $f_q$ (the drive's reaction to what the
//!    filter removed from $\ddot q$, and the noise) is removed alike. Both sides are then
//!    band-limited to about $f_q$; without this, a sharp step sampled at the regressor's
//!    rate misplaces each reversal by up to half a row interval, which biased strided
//!    estimates by up to 2σ;
//! 3. evaluates the regressor $Y(q_k, \dot q_k, \ddot q_k)$ at every $s$-th sample, at
//!    $f_r = f_s/s \ge 2.5 f_q$ ([`FilterOptions::regressor_stride`]; general forward
//!    kinematics warm-started along the log) and subtracts the known term;
//! 4. low-passes every regressor column and the forces by the same zero-phase filter
//!    ("parallel filtering", $f_p$ = 10 Hz by default, at $f_r$): what the $q$ filter and the
//!    differences leave at high frequency, and the force noise, are removed alike from both
//!    sides of $\tau = Y\theta$;
//! 5. drops a margin at each end (0.5 s) and keeps every $D$-th row
//!    ($D = \lfloor f_r/(10 f_p)\rfloor$; the filtered signals have no content above $f_p$);
//! 6. finds the base parameters ([`super::base`]) and solves the weighted least squares with
//!    rows scaled by $1/\sigma_{\tau,i}$ (the force noise of cart $i$);
//! 7. gives each base parameter its σ from the known noise: for white force noise the
//!    covariance of the estimate is $(W^TW)^{-1}$ over the weighted rows at the full rate,
//!    i.e. $(W_D^TW_D)^{-1}/(sD)$ over the decimated filtered rows (the zero-phase filters pass
//!    the band-limited columns unchanged, and the noise low-passed at $f_q$ keeps its density
//!    in the band $f_p$ when it is subsampled at $f_r$). The position noise's share is neglected (after
//!    both filters it is far below the force noise's at 1 µm and 1 N). Without a known noise,
//!    the σ's come from the residual of the filtered equations, which counts the filtered
//!    noise only and understates them;
//! 8. optionally imposes physical consistency — masses ≥ a minimum, $|s_j| \le r_{max}m_p$ for
//!    each component of the plate's first moment, friction ≥ 0 — as a least squares under
//!    these linear inequalities (active set from the prior), never by clipping.
//!
//! [`estimate_from_states`] takes exact $q, \dot q, \ddot q$ (no filtering, no hold): the
//! noise-free check of the regression itself.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::base::{BaseOptions, BaseParameters, Factored, back_substitute, factor};
use super::bounded;
use super::error::IdentificationError;
use super::filter::{Butterworth, central_differences};
use super::guard::{self, CartMotion, Unidentifiable};
use super::parameters::{Parameter, PhysicalParameters};
use super::regressor::Regressor;
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;
use crate::robot::Robot;

/// A log of cart positions and drive forces at a uniform rate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotionLog {
    /// Sample times, s, uniformly spaced.
    pub time: Vec<f64>,
    /// Cart positions $q_k$, m.
    pub q: Vec<Vec3>,
    /// Drive forces $\tau_k$ acting over $[t_k, t_{k+1})$, N.
    pub tau: Vec<Vec3>,
}

/// Exact states and forces (no filtering or hold): for synthetic data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateSamples {
    /// $q$, m.
    pub q: Vec<Vec3>,
    /// $\dot q$, m/s.
    pub qd: Vec<Vec3>,
    /// $\ddot q$, m/s².
    pub qdd: Vec<Vec3>,
    /// $\tau$, N.
    pub tau: Vec<Vec3>,
}

/// The smallest regressor rate $f_r$ of the automatic [`FilterOptions::regressor_stride`], in
/// multiples of the position cutoff $f_q$: subsampling at $f_r$ folds the content near $f_r$
/// into the parallel filter's band, and at $2.5 f_q$ the position filter has attenuated it to
/// $1/(1 + 2.4^8) \approx 10^{-3}$ in amplitude (order 4; the $\ddot q$ noise of the position
/// noise, which grows as $f^4$, included: coverage unchanged up to $f_r = 2 f_q$ in the tests,
/// degraded at $1.7 f_q$).
pub const ROW_RATE_PER_POSITION_CUTOFF: f64 = 2.5;

/// Largest $|\tau|$ of a log or of exact states, N: far beyond any drive (a gantry's are
/// kN), and small enough that the weighted equations' squares stay finite.
pub const MAX_FORCE: f64 = 1e9;

/// Largest $|q|$, $|\dot q|$, $|\ddot q|$ of exact states (m, m/s, m/s²), and $|q|$ of a log.
pub const MAX_STATE: f64 = 1e6;

/// Highest sample rate of a log, Hz (a time step of at least 1 µs).
pub const MAX_RATE: f64 = 1e6;

/// Largest [`FilterOptions::trim`], s (a day).
pub const MAX_TRIM: f64 = 86_400.0;

/// Largest [`FilterOptions::decimation`] and [`FilterOptions::regressor_stride`].
pub const MAX_STEP: usize = 1_000_000;

/// The filters of [`estimate`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterOptions {
    /// Cutoff $f_q$ of the low-pass on the positions before differentiation, Hz. Default 100;
    /// must be below half the sample rate.
    pub position_cutoff: f64,
    /// Cutoff $f_p$ of the parallel low-pass on the regressor and the forces, Hz. Default 10.
    pub parallel_cutoff: f64,
    /// Order of each Butterworth pass (even, 2–16). Default 4.
    pub order: usize,
    /// Time dropped at each end of the log, s. Default 0.5.
    pub trim: f64,
    /// Keep every `decimation`-th filtered sample (of the regressor's samples); 0 (default)
    /// chooses $\max(1, \lfloor f_r/(10 f_p)\rfloor)$ at the regressor's rate $f_r$.
    pub decimation: usize,
    /// Evaluate the regressor (and run the parallel filter) at every `regressor_stride`-th
    /// sample only, at $f_r = f_s/$stride. 0 (default) chooses the largest stride with
    /// $f_r \ge$ [`ROW_RATE_PER_POSITION_CUTOFF`] $f_q$ (4 at 1 kHz and 100 Hz); 1: every
    /// sample. The held forces and the Coulomb columns are low-passed at the full rate by the
    /// position filter first, so that both sides of $\tau = Y\theta$ are band-limited to about
    /// $f_q$ before they are subsampled (see the module documentation, step 2).
    pub regressor_stride: usize,
}

impl Default for FilterOptions {
    fn default() -> Self {
        Self {
            position_cutoff: 100.0,
            parallel_cutoff: 10.0,
            order: 4,
            trim: 0.5,
            decimation: 0,
            regressor_stride: 0,
        }
    }
}

/// Physical consistency imposed by [`EstimationOptions::consistency`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Consistency {
    /// Smallest mass of a cart, link, cluster or the plate, kg. Default 0.
    pub min_mass: f64,
    /// Largest $|r_{g,j}|$, each component of the plate's centre of mass, m. Default 0.2.
    pub max_com: f64,
    /// Viscous and Coulomb friction ≥ 0. Default `true`.
    pub nonnegative_friction: bool,
}

impl Consistency {
    /// Checks the options.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming `consistency.min_mass` (finite, ≥ 0 kg) or
    /// `consistency.max_com` (finite, > 0 m).
    pub fn validate(&self) -> Result<(), IdentificationError> {
        if !(self.min_mass.is_finite() && self.min_mass >= 0.0) {
            return Err(IdentificationError::invalid(
                "consistency.min_mass",
                format!("must be finite and >= 0 kg (got {})", self.min_mass),
            ));
        }
        if !(self.max_com.is_finite() && self.max_com > 0.0) {
            return Err(IdentificationError::invalid(
                "consistency.max_com",
                format!("must be finite and > 0 m (got {})", self.max_com),
            ));
        }
        Ok(())
    }
}

impl Default for Consistency {
    fn default() -> Self {
        Self {
            min_mass: 0.0,
            max_com: 0.2,
            nonnegative_friction: true,
        }
    }
}

/// Options of [`estimate`] and [`estimate_from_states`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimationOptions {
    /// The filters (log path only).
    pub filter: FilterOptions,
    /// Regress $\tfrac12(\tau_{k-1} + \tau_k)$ instead of $\tau_k$ (log path only). Default
    /// `true`.
    pub zoh_correction: bool,
    /// Standard deviation of the force noise per cart, N (white, at the log's rate): the row
    /// weights and the σ's. `None` (default): unit weights, σ's from the residual.
    pub force_noise: Option<[f64; 3]>,
    /// The rank decision.
    pub base: BaseOptions,
    /// Physical consistency as inequality constraints; `None` (default): plain least squares.
    pub consistency: Option<Consistency>,
}

impl EstimationOptions {
    /// Checks the options every estimation uses (the filters are checked against the log's
    /// rate by [`estimate`]).
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming the option.
    pub fn validate(&self) -> Result<(), IdentificationError> {
        weights(self)?;
        self.base.validate()?;
        if let Some(c) = &self.consistency {
            c.validate()?;
        }
        Ok(())
    }
}

impl Default for EstimationOptions {
    fn default() -> Self {
        Self {
            filter: FilterOptions::default(),
            zoh_correction: true,
            force_noise: None,
            base: BaseOptions::default(),
            consistency: None,
        }
    }
}

/// The result of an identification.
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// The parameters of the regressor.
    pub parameters: Vec<Parameter>,
    /// The base parameters the data determine.
    pub base: BaseParameters,
    /// $\hat\beta$: the estimate (the constrained one when consistency was asked for).
    pub estimate: Vec<f64>,
    /// The weighted least-squares estimate without constraints.
    pub unconstrained: Vec<f64>,
    /// σ of each base parameter (of the unconstrained estimate); never 0 merely because the
    /// residual is ([`SigmaSource::RoundOff`]).
    pub sigma: Vec<f64>,
    /// Where the σ's come from.
    pub sigma_source: SigmaSource,
    /// $\beta$ of the prior robot.
    pub prior: Vec<f64>,
    /// The parameters $\theta$ (dependent ones at the prior's values).
    pub theta: Vec<f64>,
    /// The physical parameters of $\theta$.
    pub physical: PhysicalParameters,
    /// Condition number of the column-normalised, weighted base regressor.
    pub condition_number: f64,
    /// Number of equations (3 per kept sample).
    pub equations: usize,
    /// RMS of the residual of the (filtered) equations per cart, N.
    pub residual_rms: [f64; 3],
    /// Every how many log samples an equation was kept (regressor stride × decimation; 1 for
    /// exact states).
    pub decimation: usize,
    /// Sample rate of the log, Hz (0 for exact states).
    pub rate: f64,
    /// The constraints active at the constrained estimate, in words.
    pub active_constraints: Vec<String>,
    /// The rank exciting motion through the data's positions gives ([`super::guard`]).
    pub structural_rank: usize,
    /// The identifiability guard's failure: what the data leave undetermined (`None`: the data
    /// reach the structural rank).
    pub unidentifiable: Option<Unidentifiable>,
}

/// Where the σ's of an [`Identification`] come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SigmaSource {
    /// The stated [`EstimationOptions::force_noise`].
    ForceNoise,
    /// The residual of the (filtered) equations, which understates them.
    Residual,
    /// No force noise given and the residual at round-off (the equations fit exactly: exact
    /// synthetic data, or data too poor to leave a residual): the residual's variance is
    /// floored at [`ROUND_OFF`] of the equations' RMS, so the σ's are the round-off of the
    /// solution, not a measure of the noise. State the force noise.
    RoundOff,
}

/// The relative round-off floor of the residual of [`SigmaSource::RoundOff`]: 64 ε.
pub const ROUND_OFF: f64 = 64.0 * f64::EPSILON;

impl Identification {
    /// The identified robot: the prior's geometry with the identified masses, centre of mass,
    /// (plate inertia, if estimated) and `[friction]`, named `name`.
    ///
    /// # Errors
    /// [`IdentificationError::Robot`] when the values do not make a valid robot (e.g. a
    /// negative mass from an unconstrained fit).
    pub fn robot(&self, regressor: &Regressor, name: &str) -> Result<Robot, IdentificationError> {
        let params =
            self.physical
                .robot_params(regressor.prior(), name, regressor.set().plate_inertia);
        Ok(Robot::new(params)?)
    }
}

/// Estimates the base parameters from exact states (see the module documentation).
///
/// # Errors
/// [`IdentificationError::Invalid`] for mismatched lengths, a value that is not finite or
/// beyond [`MAX_STATE`] ([`MAX_FORCE`] for τ; named by its sample and component, e.g.
/// `samples.qdd[12][0]`), or invalid options;
/// [`IdentificationError::StateKinematics`] at an unreachable sample;
/// [`IdentificationError::NoExcitation`]; [`IdentificationError::NotFinite`].
pub fn estimate_from_states(
    regressor: &Regressor,
    samples: &StateSamples,
    options: &EstimationOptions,
) -> Result<Identification, IdentificationError> {
    let n = samples.q.len();
    if samples.qd.len() != n || samples.qdd.len() != n || samples.tau.len() != n {
        return Err(IdentificationError::invalid(
            "samples",
            "q, qd, qdd and tau need the same length",
        ));
    }
    check_values("samples.q", &samples.q, MAX_STATE, "m")?;
    check_values("samples.qd", &samples.qd, MAX_STATE, "m/s")?;
    check_values("samples.qdd", &samples.qdd, MAX_STATE, "m/s²")?;
    check_values("samples.tau", &samples.tau, MAX_FORCE, "N")?;
    options.validate()?;
    let p = regressor.parameters().len();
    let robot = regressor.prior();
    let mut ws = Workspace::default();
    let mut rows = vec![0.0; 3 * p];
    let mut w = DMatrix::zeros(3 * n, p);
    let mut y = DVector::zeros(3 * n);
    let weights = weights(options)?;
    for k in 0..n {
        let (q, qd, qdd) = (&samples.q[k], &samples.qd[k], &samples.qdd[k]);
        let state = general::forward(robot, q, &mut ws)
            .map_err(|reason| IdentificationError::StateKinematics { index: k, reason })?;
        let motion = state
            .motion(robot, qd)
            .map_err(|reason| IdentificationError::StateKinematics { index: k, reason })?;
        let known = regressor.fill(&motion, qdd, &mut rows);
        for i in 0..3 {
            for j in 0..p {
                w[(3 * k + i, j)] = rows[i * p + j] * weights[i];
            }
            y[3 * k + i] = (samples.tau[k][i] - known[i]) * weights[i];
        }
    }
    let data = Equations {
        w: &w,
        y: &y,
        decimation: 1,
        rate: 0.0,
        positions: &samples.q,
        motion: CartMotion::of(&samples.q, &samples.qd),
    };
    solve(regressor, &data, options)
}

/// Smallest [`EstimationOptions::force_noise`], N (a µN; below it $1/\sigma$ scales the
/// equations towards overflow: a subnormal σ made the weight infinite).
pub const MIN_FORCE_NOISE: f64 = 1e-6;

/// `1/σ_i` per cart, or ones.
fn weights(options: &EstimationOptions) -> Result<[f64; 3], IdentificationError> {
    match options.force_noise {
        None => Ok([1.0; 3]),
        Some(s) => {
            if let Some(i) = s
                .iter()
                .position(|v| !(v.is_finite() && (MIN_FORCE_NOISE..=MAX_FORCE).contains(v)))
            {
                return Err(IdentificationError::invalid(
                    format!("force_noise[{i}]"),
                    format!(
                        "must be in [{MIN_FORCE_NOISE:e}, {MAX_FORCE:e}] N (got {})",
                        s[i]
                    ),
                ));
            }
            Ok(s.map(|v| 1.0 / v))
        }
    }
}

/// The first entry of `values` (index, component) that is not finite or beyond `limit`.
fn out_of_range(values: &[Vec3], limit: f64) -> Option<(usize, usize)> {
    values.iter().enumerate().find_map(|(k, v)| {
        v.iter()
            .position(|x| !(x.is_finite() && x.abs() <= limit))
            .map(|i| (k, i))
    })
}

/// Checks every value of `values` (named `name`, unit `unit`): finite and within `limit`.
fn check_values(
    name: &str,
    values: &[Vec3],
    limit: f64,
    unit: &str,
) -> Result<(), IdentificationError> {
    match out_of_range(values, limit) {
        None => Ok(()),
        Some((k, i)) => Err(IdentificationError::invalid(
            format!("{name}[{k}][{i}]"),
            format!(
                "must be finite and within ±{limit:e} {unit} (got {})",
                values[k][i]
            ),
        )),
    }
}

/// The uniform spacing of `time`, s.
fn spacing(time: &[f64]) -> Result<f64, IdentificationError> {
    let n = time.len();
    if let Some(k) = time.iter().position(|t| !t.is_finite()) {
        return Err(IdentificationError::invalid(
            format!("t[{k}]"),
            "must be finite",
        ));
    }
    let h = (time[n - 1] - time[0]) / (n - 1) as f64;
    if !(h > 0.0) {
        return Err(IdentificationError::invalid("t", "times must increase"));
    }
    if !(h.is_finite() && h >= 1.0 / MAX_RATE) {
        return Err(IdentificationError::invalid(
            "t",
            format!(
                "the time step {h} s is below 1/{MAX_RATE:e} Hz or not finite (are the times in s?)"
            ),
        ));
    }
    for k in 1..n {
        let d = time[k] - time[k - 1];
        if (d - h).abs() > 1e-3 * h {
            return Err(IdentificationError::invalid(
                format!("t[{k}]"),
                format!(
                    "samples must be uniformly spaced (step {d} s, mean {h} s); log every control sample"
                ),
            ));
        }
    }
    Ok(h)
}

/// Estimates the base parameters from a log of positions and forces (see the module
/// documentation for the steps and their defaults).
///
/// # Errors
/// [`IdentificationError::Invalid`] for mismatched lengths, non-uniform or too few samples, a
/// sample rate above [`MAX_RATE`], values that are not finite or beyond [`MAX_STATE`] (q) or
/// [`MAX_FORCE`] (τ), cutoffs not below half the sample rate, or other options out of their
/// ranges (named by their field);
/// [`IdentificationError::Kinematics`] at a sample whose positions have no forward kinematics;
/// [`IdentificationError::NoExcitation`]; [`IdentificationError::NotFinite`].
pub fn estimate(
    regressor: &Regressor,
    log: &MotionLog,
    options: &EstimationOptions,
) -> Result<Identification, IdentificationError> {
    let n = log.time.len();
    if log.q.len() != n || log.tau.len() != n {
        return Err(IdentificationError::invalid(
            "log",
            format!(
                "t, q and tau need the same length (got {}, {}, {})",
                n,
                log.q.len(),
                log.tau.len()
            ),
        ));
    }
    if n < 10 {
        return Err(IdentificationError::invalid(
            "log",
            format!("needs at least 10 samples (got {n})"),
        ));
    }
    for (k, (q, tau)) in log.q.iter().zip(&log.tau).enumerate() {
        if !(q.iter().chain(tau.iter()).all(|v| v.is_finite())) {
            return Err(IdentificationError::invalid(
                format!("log row {k}"),
                "q and tau must be finite",
            ));
        }
    }
    check_values("log.q", &log.q, MAX_STATE, "m")?;
    check_values("log.tau", &log.tau, MAX_FORCE, "N")?;
    options.validate()?;
    let h = spacing(&log.time)?;
    let rate = 1.0 / h;
    let f = &options.filter;
    let filter = |cutoff: f64, what: &str, rate: f64| {
        Butterworth::low_pass(f.order, cutoff, rate).ok_or_else(|| {
            IdentificationError::invalid(
                format!("filter.{what}"),
                format!(
                    "needs an even order in [2, 16] (got {}) and a cutoff in (0, {}) Hz, half the sample rate (got {cutoff})",
                    f.order,
                    0.5 * rate
                ),
            )
        })
    };
    let position_filter = filter(f.position_cutoff, "position_cutoff", rate)?;
    for (what, v) in [
        ("decimation", f.decimation),
        ("regressor_stride", f.regressor_stride),
    ] {
        if v > MAX_STEP {
            return Err(IdentificationError::invalid(
                format!("filter.{what}"),
                format!("must be at most {MAX_STEP} (got {v})"),
            ));
        }
    }
    let stride = match f.regressor_stride {
        0 => ((rate / (ROW_RATE_PER_POSITION_CUTOFF * f.position_cutoff)).floor() as usize)
            .clamp(1, MAX_STEP),
        s => s,
    };
    let row_rate = rate / stride as f64;
    let parallel_filter = filter(f.parallel_cutoff, "parallel_cutoff", row_rate)?;
    if !(f.trim.is_finite() && (0.0..=MAX_TRIM).contains(&f.trim)) {
        return Err(IdentificationError::invalid(
            "filter.trim",
            format!("must be in [0, {MAX_TRIM}] s (got {})", f.trim),
        ));
    }
    let trim = ((f.trim * row_rate).ceil() as usize).max(1);
    let decimation = if f.decimation == 0 {
        ((row_rate / (10.0 * f.parallel_cutoff)).floor() as usize).clamp(1, MAX_STEP)
    } else {
        f.decimation
    };
    let count = (n - 2).div_ceil(stride);
    // Bounded (rate ≤ MAX_RATE, trim ≤ MAX_TRIM, decimation ≤ MAX_STEP): no overflow.
    if count <= 2 * trim + 3 * decimation {
        return Err(IdentificationError::invalid(
            "log",
            format!(
                "{n} samples leave too few after dropping {} s at each end (filter.trim)",
                f.trim
            ),
        ));
    }
    let weights = weights(options)?;

    // 1. Positions: zero-phase low-pass, central differences; at the same time (rayon) the
    // held forces at every sample with both neighbours (k = 1 … n − 2), low-passed by the
    // position filter like q̈ (step 2).
    let positions = || {
        let mut qf: Vec<f64> = log.q.iter().flat_map(|q| [q.x, q.y, q.z]).collect();
        position_filter.filtfilt(&mut qf, 3, &[true; 3]);
        let derivatives: Vec<(Vec<f64>, Vec<f64>)> = (0..3)
            .map(|i| {
                let qi: Vec<f64> = (0..n).map(|k| qf[3 * k + i]).collect();
                central_differences(&qi, h)
            })
            .collect();
        (qf, derivatives)
    };
    let forces = || {
        let mut held: Vec<f64> = Vec::with_capacity(3 * (n - 2));
        for k in 1..n - 1 {
            let tau = if options.zoh_correction {
                (log.tau[k - 1] + log.tau[k]) * 0.5
            } else {
                log.tau[k]
            };
            held.extend_from_slice(tau.as_slice());
        }
        let active = non_constant(&held, 3);
        position_filter.filtfilt(&mut held, 3, &active);
        held
    };
    let ((qf, derivatives), held) = rayon::join(positions, forces);
    // 2. The Coulomb columns' sign at the same samples, low-passed likewise.
    let mut sign: Vec<f64> = Vec::with_capacity(3 * (n - 2));
    for k in 1..n - 1 {
        for d in &derivatives {
            sign.push(regressor.coulomb_sign(d.0[k]));
        }
    }
    let active = non_constant(&sign, 3);
    position_filter.filtfilt(&mut sign, 3, &active);
    let held_at = |k: usize| {
        let (t, c) = (&held[3 * (k - 1)..3 * k], &sign[3 * (k - 1)..3 * k]);
        (Vec3::new(t[0], t[1], t[2]), Vec3::new(c[0], c[1], c[2]))
    };
    let state_at = |k: usize| {
        (
            Vec3::new(qf[3 * k], qf[3 * k + 1], qf[3 * k + 2]),
            Vec3::from_fn(|i, _| derivatives[i].0[k]),
            Vec3::from_fn(|i, _| derivatives[i].1[k]),
        )
    };

    // 2.–3. Regressor rows and the held forces, sample-major: 3p columns of Y, 3 of y.
    let p = regressor.parameters().len();
    let m = 3 * p + 3;
    // Rows at k = 1, 1 + stride, … < n − 1 (central differences and τ_{k−1} need both
    // neighbours).
    let (first, last) = (1, n - 1);
    let mut block = vec![0.0; count * m];
    let robot = regressor.prior();
    // In chunks on the rayon pool: each chunk starts its forward kinematics cold and then
    // warm-starts from its previous sample; the rows do not depend on the chunking.
    let chunk = count.div_ceil(rayon::current_num_threads().max(1)).max(1);
    block.par_chunks_mut(chunk * m).enumerate().try_for_each(
        |(c, rows)| -> Result<(), IdentificationError> {
            let mut ws = Workspace::default();
            for (row, out) in rows.chunks_exact_mut(m).enumerate() {
                let k = first + (c * chunk + row) * stride;
                let (q, qd, qdd) = state_at(k);
                let kin_error = |reason| IdentificationError::Kinematics {
                    index: k,
                    time: log.time[k],
                    reason,
                };
                let state = general::forward(robot, &q, &mut ws).map_err(kin_error)?;
                let motion = state.motion(robot, &qd).map_err(kin_error)?;
                let (tau, sign) = held_at(k);
                let known = regressor.fill_with_sign(&motion, &qdd, &sign, &mut out[..3 * p]);
                // Newton's start for the next sample: the pose moved along the plate twist,
                // [δx; δθ] = G Δq + ½ A⁻¹γ h² (as the plant predicts its stages).
                if k + stride < last {
                    let dt = h * stride as f64;
                    let dq = state_at(k + stride).0 - q;
                    let step =
                        motion.velocity_map() * dq + motion.bias_acceleration() * (0.5 * dt * dt);
                    if crate::math::all_finite(&step) {
                        let pose = crate::kinematics::general::PlatePose {
                            position: state.pose().position + Vec3::new(step[0], step[1], step[2]),
                            rotation: crate::math::exp_so3(&Vec3::new(step[3], step[4], step[5]))
                                * state.pose().rotation,
                        };
                        ws.start_at(&(q + dq), &pose);
                    }
                }
                for i in 0..3 {
                    out[3 * p + i] = tau[i] - known[i];
                }
            }
            Ok(())
        },
    )?;

    // 4. Parallel filtering of the non-constant signals.
    let active = non_constant(&block, m);
    parallel_filter.filtfilt(&mut block, m, &active);

    // 5. Trim and decimate; weight the rows.
    let kept: Vec<usize> = (trim..count - trim).step_by(decimation).collect();
    let mut w = DMatrix::zeros(3 * kept.len(), p);
    let mut y = DVector::zeros(3 * kept.len());
    for (r, &row) in kept.iter().enumerate() {
        let values = &block[row * m..(row + 1) * m];
        for i in 0..3 {
            for j in 0..p {
                w[(3 * r + i, j)] = values[i * p + j] * weights[i];
            }
            y[3 * r + i] = values[3 * p + i] * weights[i];
        }
    }
    // The guard's positions (those `guard::structural_base` picks) and the carts' motion.
    let picks = kept.len().min(guard::STRUCTURAL_POSITIONS);
    let positions: Vec<Vec3> = (0..picks)
        .map(|c| state_at(first + kept[c * kept.len() / picks] * stride).0)
        .collect();
    let motion = CartMotion::from_samples((first..last).map(|k| {
        let (q, qd, _) = state_at(k);
        (q, qd)
    }));
    // The full-rate signals are not needed any more: free them before the factorisation
    // (about half of the peak memory of a long log).
    drop((block, held, sign, qf, derivatives));
    let data = Equations {
        w: &w,
        y: &y,
        decimation: stride * decimation,
        rate,
        positions: &positions,
        motion,
    };
    solve(regressor, &data, options)
}

/// Which of the `m` interleaved signals of `data` (sample-major) are not constant (bit for
/// bit: a signal mixing 0 and −0 counts as varying, and is filtered to zeros).
fn non_constant(data: &[f64], m: usize) -> Vec<bool> {
    let Some(row0) = data.get(..m) else {
        return vec![false; m];
    };
    let row0: Vec<u64> = row0.iter().map(|v| v.to_bits()).collect();
    let mut differs = vec![0_u64; m];
    for row in data.chunks_exact(m).skip(1) {
        for ((d, v), v0) in differs.iter_mut().zip(row).zip(&row0) {
            *d |= v.to_bits() ^ v0;
        }
    }
    differs.into_iter().map(|d| d != 0).collect()
}

/// The stacked weighted equations $W\theta = y$ and what the result reports of them.
struct Equations<'a> {
    w: &'a DMatrix<f64>,
    y: &'a DVector<f64>,
    /// Every how many log samples an equation was kept.
    decimation: usize,
    /// The log's rate, Hz (0 for exact states).
    rate: f64,
    /// The positions of the equations (for the structural rank).
    positions: &'a [Vec3],
    /// The carts' motion.
    motion: CartMotion,
}

/// Steps 6–8 on the stacked weighted equations, and the guard.
fn solve(
    regressor: &Regressor,
    data: &Equations,
    options: &EstimationOptions,
) -> Result<Identification, IdentificationError> {
    let (w, y) = (data.w, data.y);
    let parameters = regressor.parameters().to_vec();
    let Factored {
        base,
        r11,
        qty,
        norms,
    } = factor(w, Some(y), &options.base)?;
    let r = base.rank();
    if r == 0 {
        return Err(IdentificationError::NoExcitation);
    }
    let rows = w.nrows();
    // β for unit-norm columns, then in the parameters' units (base parameter i belongs to
    // the i-th pivot).
    let z = back_substitute(&r11, &DMatrix::from_column_slice(r, 1, &qty));
    let beta: Vec<f64> = (0..r).map(|i| z[(i, 0)] / norms[i]).collect();
    let w1_raw = DMatrix::from_fn(rows, r, |i, c| w[(i, base.independent[c])]);
    // Covariance: (W₁ᵀW₁)⁻¹ = D⁻¹ R₁₁⁻¹R₁₁⁻ᵀ D⁻¹, times the noise factor.
    let rinv = back_substitute(&r11, &DMatrix::identity(r, r));
    let cov_n = &rinv * rinv.transpose();
    let residual = y - &w1_raw * DVector::from_column_slice(&beta);
    let (factor, sigma_source) = noise_factor(&residual, y, r, data.decimation, options);
    let sigma: Vec<f64> = (0..r)
        .map(|i| (cov_n[(i, i)] * factor).sqrt() / norms[i])
        .collect();
    finite("estimate", &beta)?;
    finite("sigma", &sigma)?;
    // R₁₁ of unit-norm columns with finite β: finite, so its SVD terminates.
    finite("r11", r11.as_slice())?;
    let sv = r11.singular_values();
    let condition_number = sv.max() / sv.min();
    finite("condition_number", &[condition_number])?;
    let weights = weights(options)?;
    let mut residual_rms = [0.0; 3];
    for i in 0..3 {
        let (s, count) = residual
            .iter()
            .skip(i)
            .step_by(3)
            .fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
        residual_rms[i] = (s / count.max(1) as f64).sqrt() / weights[i];
    }
    finite("residual_rms", &residual_rms)?;
    let theta_prior = regressor.parameters_of(&PhysicalParameters::of(regressor.prior()));
    let prior = base.of(&theta_prior);
    let (estimate, active_constraints) = match &options.consistency {
        None => (beta.clone(), Vec::new()),
        Some(c) => {
            let problem = Problem {
                base: &base,
                parameters: &parameters,
                theta_prior: &theta_prior,
                w1: &w1_raw,
                y,
                prior: &prior,
            };
            constrained(&problem, &beta, c)?
        }
    };
    finite("estimate", &estimate)?;
    let theta = base.parameters(&estimate, &theta_prior);
    finite("theta", &theta)?;
    let physical = regressor.physical(&theta)?;
    let structural = guard::structural_base(regressor, data.positions, &options.base)?;
    let unidentifiable = guard::check(regressor, &base, &structural, data.motion);
    Ok(Identification {
        parameters,
        base,
        estimate,
        unconstrained: beta,
        sigma,
        sigma_source,
        prior,
        theta,
        physical,
        condition_number,
        equations: rows,
        residual_rms,
        decimation: data.decimation,
        rate: data.rate,
        active_constraints,
        structural_rank: structural.rank(),
        unidentifiable,
    })
}

/// The factor of the covariance of the unit-norm estimate (step 7) and where it comes from:
/// $1/(sD)$ for a known noise; else the residual's variance per degree of freedom, floored at
/// ([`ROUND_OFF`] × the RMS of `y`)² ([`SigmaSource::RoundOff`]).
fn noise_factor(
    residual: &DVector<f64>,
    y: &DVector<f64>,
    rank: usize,
    decimation: usize,
    options: &EstimationOptions,
) -> (f64, SigmaSource) {
    if options.force_noise.is_some() {
        return (1.0 / decimation as f64, SigmaSource::ForceNoise);
    }
    let rows = residual.len();
    let variance = residual.norm_squared() / (rows.saturating_sub(rank).max(1)) as f64;
    let floor = (ROUND_OFF * y.norm() / (rows.max(1) as f64).sqrt()).powi(2);
    if variance > floor {
        (variance, SigmaSource::Residual)
    } else {
        // y = 0 exactly leaves no scale at all: the round-off of unit forces.
        (floor.max(ROUND_OFF * ROUND_OFF), SigmaSource::RoundOff)
    }
}

/// [`IdentificationError::NotFinite`] naming the first non-finite entry of `values`.
fn finite(what: &str, values: &[f64]) -> Result<(), IdentificationError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(IdentificationError::NotFinite {
            what: format!("{what}[{i}]"),
        }),
    }
}

/// The linear constraints $c^T\theta \le d$ of `consistency`, each with its description.
fn constraints(parameters: &[Parameter], c: &Consistency) -> Vec<(Vec<f64>, f64, String)> {
    let p = parameters.len();
    let unit = |j: usize, s: f64| {
        let mut v = vec![0.0; p];
        v[j] = s;
        v
    };
    let mut out = Vec::new();
    let plate = parameters.iter().position(|x| *x == Parameter::PlateMass);
    for (j, par) in parameters.iter().enumerate() {
        if par.is_mass() {
            out.push((
                unit(j, -1.0),
                -c.min_mass,
                format!("{} >= {} kg", par.name(), c.min_mass),
            ));
        }
        if c.nonnegative_friction && matches!(par, Parameter::Viscous(_) | Parameter::Coulomb(_)) {
            out.push((unit(j, -1.0), 0.0, format!("{} >= 0", par.name())));
        }
        if let (Parameter::PlateFirstMoment(_), Some(mp)) = (par, plate) {
            for s in [1.0, -1.0] {
                let mut v = unit(j, s);
                v[mp] = -c.max_com;
                let side = if s > 0.0 { "<=" } else { ">=" };
                let bound = if s > 0.0 { "" } else { "-" };
                out.push((
                    v,
                    0.0,
                    format!("{} {side} {bound}{} m * m_p", par.name(), c.max_com),
                ));
            }
        }
    }
    out
}

/// The weighted base least squares $W_1\beta \approx y$ and what maps β back to θ.
struct Problem<'a> {
    base: &'a BaseParameters,
    parameters: &'a [Parameter],
    theta_prior: &'a [f64],
    w1: &'a DMatrix<f64>,
    y: &'a DVector<f64>,
    prior: &'a [f64],
}

/// The least squares in β under the consistency constraints (mapped from θ to β through
/// $\theta = \theta(\beta)$, affine), from the prior's β.
fn constrained(
    problem: &Problem,
    unconstrained: &[f64],
    consistency: &Consistency,
) -> Result<(Vec<f64>, Vec<String>), IdentificationError> {
    let Problem {
        base,
        parameters,
        theta_prior,
        w1,
        y,
        prior,
    } = *problem;
    let r = base.rank();
    let theta0 = base.parameters(&vec![0.0; r], theta_prior);
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    let mut names = Vec::new();
    for (c, d, what) in constraints(parameters, consistency) {
        let cb: Vec<f64> = base.independent.iter().map(|&j| c[j]).collect();
        let offset: f64 = c.iter().zip(&theta0).map(|(a, b)| a * b).sum();
        if cb.iter().all(|v| *v == 0.0) {
            continue;
        }
        let at_prior: f64 = cb.iter().zip(prior).map(|(a, b)| a * b).sum::<f64>() + offset;
        if at_prior > d + 1e-9 * (1.0 + d.abs()) {
            return Err(IdentificationError::invalid(
                "consistency",
                format!("the prior robot violates `{what}`: it cannot start the constrained fit"),
            ));
        }
        rows.push(cb);
        rhs.push(d - offset);
        names.push(what);
    }
    if rows.is_empty() {
        return Ok((unconstrained.to_vec(), Vec::new()));
    }
    let cmat = DMatrix::from_fn(rows.len(), r, |i, j| rows[i][j]);
    let h = w1.transpose() * w1;
    let g = w1.transpose() * y;
    let sol = bounded::solve(
        &h,
        &g,
        &cmat,
        &DVector::from_vec(rhs),
        &DVector::from_column_slice(prior),
    );
    if !sol.converged {
        return Err(IdentificationError::invalid(
            "consistency",
            format!(
                "the constrained fit did not converge in {} iterations",
                sol.iterations
            ),
        ));
    }
    Ok((
        sol.x.iter().copied().collect(),
        sol.active.iter().map(|&i| names[i].clone()).collect(),
    ))
}
