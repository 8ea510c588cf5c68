//! Excitation design: a periodic TCP trajectory whose regressor is well conditioned.
//!
//! Each Cartesian axis follows a finite Fourier series of the base frequency $f_0$
//! (default 0.2 Hz, period 5 s) with amplitudes $\propto 1/k$,
//! $$x_i(t) = x_{c,i} + s(t)\,\sum_{k=1}^{K} \frac{a_i}{k}\sin(2\pi k f_0 t + \varphi_{ik}),$$
//! faded in by the quintic ramp $s(t)$ over [`DesignOptions::ramp`] so that it starts at rest.
//! [`design`] chooses the phases $\varphi_{ik}$ to minimise the condition number of the
//! column-normalised regressor stacked over one period, each candidate scaled (one factor for
//! all axes) to the largest amplitudes within the limits: strokes with the trajectory check's
//! margins, cart speed and acceleration, and the prior model's drive forces. The search is
//! random restarts followed by coordinate perturbations of decreasing size, seeded.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::base::{column_norm, first_non_finite, qr_pivoted};
use super::error::IdentificationError;
use super::parameters::ParameterSet;
use super::regressor::Regressor;
use crate::dynamics::general as dynamics;
use crate::kinematics::{Workspace, general as kinematics};
use crate::math::Vec3;
use crate::robot::Robot;
use crate::simulation::reference::{CheckOptions, general_reference};
use crate::simulation::trajectory::{Trajectory, TrajectorySample, smootherstep};
use nalgebra::DMatrix;

/// A Fourier-series TCP trajectory (see the module documentation).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourierExcitation {
    /// $x_c$: the centre, world frame, m.
    pub centre: Vec3,
    /// $f_0$, Hz.
    pub base_frequency: f64,
    /// Per axis: $a_i$, the first harmonic's amplitude, m (harmonic $k$ has $a_i/k$).
    pub amplitude: Vec3,
    /// Per axis, per harmonic $k = 1..K$: the phase $\varphi_{ik}$, rad.
    pub phases: [Vec<f64>; 3],
    /// Duration, s.
    pub duration: f64,
    /// Fade-in time $s(t)$, s (0: none).
    pub ramp: f64,
}

impl Trajectory for FourierExcitation {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, t: f64) -> TrajectorySample {
        let w0 = 2.0 * std::f64::consts::PI * self.base_frequency;
        let mut f = [Vec3::zeros(); 3];
        for i in 0..3 {
            for (k, phi) in self.phases[i].iter().enumerate() {
                let kk = (k + 1) as f64;
                let a = self.amplitude[i] / kk;
                let w = kk * w0;
                let arg = w * t + phi;
                f[0][i] += a * arg.sin();
                f[1][i] += a * w * arg.cos();
                f[2][i] -= a * w * w * arg.sin();
            }
        }
        let [s, sd, sdd] = if self.ramp > 0.0 {
            let [s, d, dd] = smootherstep(t / self.ramp);
            [s, d / self.ramp, dd / (self.ramp * self.ramp)]
        } else {
            [1.0, 0.0, 0.0]
        };
        TrajectorySample {
            t,
            x: self.centre + f[0] * s,
            xd: f[1] * s + f[0] * sd,
            xdd: f[2] * s + f[1] * (2.0 * sd) + f[0] * sdd,
        }
    }
}

impl FourierExcitation {
    /// Samples at `rate` (Hz) over $[0, T]$ with exact velocities and accelerations: the data
    /// of a trajectory file (`simulate --trajectory-file`), whose quintic Hermite interpolation
    /// matches position, velocity and acceleration at every sample.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] for a rate or a duration that is not finite and
    /// positive (`rate`, `duration`), or more than
    /// [`MAX_KNOTS`](crate::simulation::sampled::MAX_KNOTS) samples (`rate`).
    pub fn to_sampled(
        &self,
        rate: f64,
    ) -> Result<crate::simulation::SampledData, IdentificationError> {
        use crate::simulation::sampled::MAX_KNOTS;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(IdentificationError::invalid(
                "rate",
                format!("must be > 0 Hz (got {rate})"),
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(IdentificationError::invalid(
                "duration",
                format!("must be > 0 s (got {})", self.duration),
            ));
        }
        let intervals = (self.duration * rate).round().max(1.0);
        if intervals >= MAX_KNOTS as f64 {
            return Err(IdentificationError::invalid(
                "rate",
                format!(
                    "{} s at {rate} Hz is {intervals} samples, more than the limit of {MAX_KNOTS}",
                    self.duration
                ),
            ));
        }
        let n = intervals as usize;
        let samples: Vec<TrajectorySample> = (0..=n)
            .map(|k| self.at(self.duration * k as f64 / n as f64))
            .collect();
        Ok(crate::simulation::SampledData {
            t: samples.iter().map(|s| s.t).collect(),
            position: samples.iter().map(|s| s.x).collect(),
            velocity: Some(samples.iter().map(|s| s.xd).collect()),
            acceleration: Some(samples.iter().map(|s| s.xdd).collect()),
        })
    }
}

/// A candidate of the search: phases, scale, condition number, peaks.
type Candidate = ([Vec<f64>; 3], f64, f64, [f64; 3]);

/// Limits and search settings of [`design`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignOptions {
    /// Centre, world frame, m. Default (0.75, 2.3, −0.7), the helix's.
    pub centre: Vec3,
    /// $f_0$, Hz. Default 0.2.
    pub base_frequency: f64,
    /// Harmonics $K$ per axis. Default 5.
    pub harmonics: usize,
    /// Largest first-harmonic amplitude per axis before scaling, m. Default (0.35, 0.2, 0.2).
    pub max_amplitude: Vec3,
    /// Duration of the written trajectory, s, at most [`MAX_DURATION`]. Default 20.
    pub duration: f64,
    /// Fade-in, s. Default 1.
    pub ramp: f64,
    /// Largest $|\dot q_i|$, m/s. Default 0.8.
    pub max_cart_speed: f64,
    /// Largest $|\ddot q_i|$, m/s². Default 10.
    pub max_cart_acceleration: f64,
    /// Largest $|\tau_i|$ of the prior model, N. Default 1500.
    pub max_force: f64,
    /// Stroke margin and conditioning limits of the trajectory check.
    pub check: CheckOptions,
    /// Samples per period for the condition number and the limits, 10 to
    /// [`MAX_SAMPLES_PER_PERIOD`]. Default 250.
    pub samples_per_period: usize,
    /// Random candidates before the local search (0 counts as 1). Default 24.
    pub candidates: usize,
    /// Local perturbation steps. Default 120.
    pub iterations: usize,
    /// Seed of the search. Default 1.
    pub seed: u64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            centre: Vec3::new(0.75, 2.3, -0.7),
            base_frequency: 0.2,
            harmonics: 5,
            max_amplitude: Vec3::new(0.35, 0.2, 0.2),
            duration: 20.0,
            ramp: 1.0,
            max_cart_speed: 0.8,
            max_cart_acceleration: 10.0,
            max_force: 1500.0,
            check: CheckOptions::default(),
            samples_per_period: 250,
            candidates: 24,
            iterations: 120,
            seed: 1,
        }
    }
}

/// Longest [`DesignOptions::duration`], s (an hour; the written file at 1 kHz is then the
/// simulation's [`MAX_KNOTS`](crate::simulation::sampled::MAX_KNOTS)).
pub const MAX_DURATION: f64 = 3600.0;

/// Most [`DesignOptions::samples_per_period`] (the search stacks a regressor of three rows per
/// sample).
pub const MAX_SAMPLES_PER_PERIOD: usize = 10_000;

/// Most trajectory samples one [`design`] evaluates ([`DesignOptions::work`]): about 35 times
/// the default design's 298 000 (each sample one inverse kinematics, one inverse dynamics and
/// one regressor row; about a minute).
pub const MAX_DESIGN_SAMPLES: usize = 10_000_000;

/// Bisection steps of the scale of one candidate.
const SCALE_STEPS: usize = 8;

/// Amplitude shrinks of the faded-in trajectory.
const SHRINK_STEPS: usize = 10;

/// The work a [`design`] with some [`DesignOptions`] declares ([`DesignOptions::work`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DesignWork {
    /// Trajectory samples evaluated at most: the search's (candidates and iterations, each up
    /// to 8 scales of one period) and the written trajectory's checks (up to 10 shrinks).
    pub samples: usize,
    /// Samples of the written trajectory at the design's rate.
    pub written_samples: usize,
}

impl DesignOptions {
    /// Checks every option and the work of a [`design`] with them against the caps
    /// ([`MAX_DURATION`], [`MAX_SAMPLES_PER_PERIOD`], [`MAX_DESIGN_SAMPLES`]) without computing
    /// anything: [`design`] checks it first, so a design beyond a cap fails at once.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming the option (and the limit it exceeds).
    pub fn work(&self) -> Result<DesignWork, IdentificationError> {
        let o = self;
        for (field, v) in [
            ("base_frequency", o.base_frequency),
            ("duration", o.duration),
            ("max_cart_speed", o.max_cart_speed),
            ("max_cart_acceleration", o.max_cart_acceleration),
            ("max_force", o.max_force),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(IdentificationError::invalid(
                    field,
                    format!("must be > 0 (got {v})"),
                ));
            }
        }
        if o.duration > MAX_DURATION {
            return Err(IdentificationError::invalid(
                "duration",
                format!("must be at most {MAX_DURATION} s (got {} s)", o.duration),
            ));
        }
        if !(1..=50).contains(&o.harmonics) {
            return Err(IdentificationError::invalid(
                "harmonics",
                format!("must be in 1..=50 (got {})", o.harmonics),
            ));
        }
        if !(10..=MAX_SAMPLES_PER_PERIOD).contains(&o.samples_per_period) {
            return Err(IdentificationError::invalid(
                "samples_per_period",
                format!(
                    "must be in 10..={MAX_SAMPLES_PER_PERIOD} (got {})",
                    o.samples_per_period
                ),
            ));
        }
        if !(o.ramp.is_finite() && o.ramp >= 0.0) {
            return Err(IdentificationError::invalid(
                "ramp",
                format!("must be >= 0 s (got {})", o.ramp),
            ));
        }
        if !(o.centre.iter().all(|c| c.is_finite())
            && o.max_amplitude.iter().all(|a| a.is_finite() && *a >= 0.0))
        {
            return Err(IdentificationError::invalid(
                "max_amplitude",
                "the centre must be finite and the amplitudes >= 0 m",
            ));
        }
        // In f64: the counts of absurd options overflow usize.
        let spp = o.samples_per_period as f64;
        // As `design` computes it.
        let written = (o.duration / ((1.0 / o.base_frequency) / spp)).floor() + 1.0;
        let search = (o.candidates.max(1) as f64 + o.iterations as f64) * SCALE_STEPS as f64 * spp;
        let total = search + SHRINK_STEPS as f64 * written + spp;
        if total > MAX_DESIGN_SAMPLES as f64 {
            return Err(IdentificationError::invalid(
                "excitation",
                format!(
                    "the design would evaluate up to {total:e} trajectory samples, more than the limit of {MAX_DESIGN_SAMPLES} (fewer candidates, iterations or samples_per_period, or a shorter duration)"
                ),
            ));
        }
        Ok(DesignWork {
            samples: total as usize,
            written_samples: written as usize,
        })
    }
}

/// The designed excitation and its figures of merit.
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationDesign {
    /// The trajectory.
    pub trajectory: FourierExcitation,
    /// Condition number of the column-normalised regressor over one period.
    pub condition_number: f64,
    /// Largest $|\dot q_i|$, m/s, $|\ddot q_i|$, m/s², and prior $|\tau_i|$, N, over one period.
    pub peaks: [f64; 3],
    /// Candidates evaluated.
    pub evaluations: usize,
}

/// $|\dot q|_\infty$, $|\ddot q|_\infty$ and the prior's $|\tau|_\infty$ of one sample of
/// `trajectory` at `t` (s), and its regressor rows into `fill` (when given); `None` when the
/// sample fails the trajectory check.
fn sample_at(
    prior: &Robot,
    trajectory: &dyn Trajectory,
    t: f64,
    ws: &mut Workspace,
    check: &CheckOptions,
    fill: Option<(&Regressor, &mut [f64])>,
) -> Option<[f64; 3]> {
    let s = trajectory.at(t);
    let r = general_reference(prior, &s, ws, check).ok()?;
    let state = kinematics::inverse(prior, &s.x, ws).ok()?;
    let motion = state.motion(prior, &r.qd).ok()?;
    let tau = dynamics::inverse(prior, &motion, &r.qdd).ok()?;
    if let Some((regressor, rows)) = fill {
        regressor.fill(&motion, &r.qdd, rows);
    }
    Some([r.qd.amax(), r.qdd.amax(), tau.amax()])
}

/// The peaks of $|\dot q|$, $|\ddot q|$ and the prior's $|\tau|$ over the samples of
/// `trajectory` at `times` (s), without a regressor; `None` when a sample fails the trajectory
/// check.
fn peaks(
    prior: &Robot,
    trajectory: &dyn Trajectory,
    times: impl Iterator<Item = f64>,
    check: &CheckOptions,
) -> Option<[f64; 3]> {
    let mut ws = Workspace::default();
    let mut peaks = [0.0_f64; 3];
    for t in times {
        let p = sample_at(prior, trajectory, t, &mut ws, check, None)?;
        for (a, b) in peaks.iter_mut().zip(p) {
            *a = a.max(b);
        }
    }
    Some(peaks)
}

/// Column-normalised condition number of the regressor of `set` on `prior` stacked over the
/// samples of `trajectory` at `times` (s); also the peaks of $|\dot q|$, $|\ddot q|$ and the
/// prior's $|\tau|$. `None` when a sample fails the trajectory check or its regressor is not
/// finite.
fn evaluate(
    prior: &Robot,
    regressor: &Regressor,
    trajectory: &dyn Trajectory,
    times: &[f64],
    check: &CheckOptions,
) -> Option<(f64, [f64; 3])> {
    let p = regressor.parameters().len();
    let mut w = DMatrix::zeros(3 * times.len(), p);
    let mut rows = vec![0.0; 3 * p];
    let mut ws = Workspace::default();
    let mut peaks = [0.0_f64; 3];
    for (k, &t) in times.iter().enumerate() {
        let at = sample_at(
            prior,
            trajectory,
            t,
            &mut ws,
            check,
            Some((regressor, &mut rows)),
        )?;
        for (a, b) in peaks.iter_mut().zip(at) {
            *a = a.max(b);
        }
        for i in 0..3 {
            for j in 0..p {
                w[(3 * k + i, j)] = rows[i * p + j];
            }
        }
    }
    Some((condition_number(&w).ok()?, peaks))
}

/// Condition number of `w` with its columns scaled to unit norm (zero columns left out),
/// $\sigma_{max}/\sigma_{min}$ of $R$ of its pivoted QR; infinite when the scaled columns are
/// dependent (or `w` has no non-zero column).
///
/// # Errors
/// [`IdentificationError::Invalid`] naming the first non-finite entry of `w` (the SVD would
/// not terminate on it).
pub fn condition_number(w: &DMatrix<f64>) -> Result<f64, IdentificationError> {
    if let Some((i, j)) = first_non_finite(w) {
        return Err(IdentificationError::invalid(
            format!("w[({i}, {j})]"),
            format!("must be finite (got {})", w[(i, j)]),
        ));
    }
    let n = w.nrows();
    let norms: Vec<(usize, f64)> = (0..w.ncols())
        .map(|j| (j, column_norm(w, j)))
        .filter(|&(_, norm)| norm > 0.0)
        .collect();
    if norms.is_empty() {
        return Ok(f64::INFINITY);
    }
    let mut a = DMatrix::from_fn(n, norms.len(), |i, c| w[(i, norms[c].0)] / norms[c].1);
    let (r, _) = qr_pivoted(&mut a, None);
    let sv = r.singular_values();
    Ok(if sv.min() > 0.0 {
        sv.max() / sv.min()
    } else {
        f64::INFINITY
    })
}

/// The column-normalised condition number of the regressor of `set` on `prior` over one
/// period `period` (s) of `trajectory`, sampled `samples` times, skipping `skip` seconds at
/// the start (a fade-in). For comparing trajectories, e.g. an excitation with the helix.
///
/// # Errors
/// [`IdentificationError::Invalid`] for `samples` not in 1..=[`MAX_SAMPLES_PER_PERIOD`], `skip`
/// not finite and ≥ 0, `period` not finite and > 0, or when a sample fails the trajectory
/// check.
pub fn trajectory_condition_number(
    prior: &Robot,
    set: ParameterSet,
    trajectory: &dyn Trajectory,
    skip: f64,
    period: f64,
    samples: usize,
) -> Result<f64, IdentificationError> {
    if !(1..=MAX_SAMPLES_PER_PERIOD).contains(&samples) {
        return Err(IdentificationError::invalid(
            "samples",
            format!("must be in 1..={MAX_SAMPLES_PER_PERIOD} (got {samples})"),
        ));
    }
    if !(skip.is_finite() && skip >= 0.0 && period.is_finite() && period > 0.0) {
        return Err(IdentificationError::invalid(
            "period",
            format!("skip must be >= 0 s and period > 0 s (got {skip}, {period})"),
        ));
    }
    let regressor = Regressor::new(prior, set);
    let times: Vec<f64> = (0..samples)
        .map(|k| skip + period * k as f64 / samples as f64)
        .collect();
    evaluate(
        prior,
        &regressor,
        trajectory,
        &times,
        &CheckOptions::default(),
    )
    .map(|(c, _)| c)
    .ok_or_else(|| {
        IdentificationError::invalid("trajectory", "a sample fails the trajectory check")
    })
}

/// Designs an excitation for the parameters `set` of `prior` (see the module documentation).
///
/// # Errors
/// [`IdentificationError::Invalid`] for bad options, or when no candidate fits the limits.
pub fn design(
    prior: &Robot,
    set: ParameterSet,
    options: &DesignOptions,
) -> Result<ExcitationDesign, IdentificationError> {
    let o = options;
    let work = o.work()?;
    let regressor = Regressor::new(prior, set);
    let period = 1.0 / o.base_frequency;
    let times: Vec<f64> = (0..o.samples_per_period)
        .map(|k| period * k as f64 / o.samples_per_period as f64)
        .collect();
    let trajectory = |phases: &[Vec<f64>; 3], scale: f64| FourierExcitation {
        centre: o.centre,
        base_frequency: o.base_frequency,
        amplitude: o.max_amplitude * scale,
        phases: phases.clone(),
        duration: o.duration,
        ramp: 0.0,
    };
    let within = |peaks: [f64; 3]| {
        peaks[0] <= o.max_cart_speed
            && peaks[1] <= o.max_cart_acceleration
            && peaks[2] <= o.max_force
    };
    let mut evaluations = 0;
    // The largest scale in (0, 1] within the limits (bisection), and the condition there.
    let mut score = |phases: &[Vec<f64>; 3]| -> Option<(f64, f64, [f64; 3])> {
        let mut ok: Option<(f64, f64, [f64; 3])> = None;
        let (mut lo, mut hi) = (0.0, 1.0);
        for attempt in 0..SCALE_STEPS {
            let s = if attempt == 0 { 1.0 } else { 0.5 * (lo + hi) };
            evaluations += 1;
            match evaluate(prior, &regressor, &trajectory(phases, s), &times, &o.check) {
                Some((c, peaks)) if within(peaks) => {
                    ok = Some((s, c, peaks));
                    if s == 1.0 {
                        break;
                    }
                    lo = s;
                }
                _ => hi = s,
            }
        }
        ok
    };
    let mut rng = StdRng::seed_from_u64(o.seed);
    let two_pi = 2.0 * std::f64::consts::PI;
    let random_phases = |rng: &mut StdRng| -> [Vec<f64>; 3] {
        std::array::from_fn(|_| {
            (0..o.harmonics)
                .map(|_| rng.random_range(0.0..two_pi))
                .collect()
        })
    };
    let mut best: Option<Candidate> = None;
    for _ in 0..o.candidates.max(1) {
        let phases = random_phases(&mut rng);
        if let Some((s, c, peaks)) = score(&phases)
            && best.as_ref().is_none_or(|b| c < b.2)
        {
            best = Some((phases, s, c, peaks));
        }
    }
    let Some(mut best) = best else {
        return Err(IdentificationError::invalid(
            "excitation",
            "no candidate trajectory stays within the limits (lower max_amplitude or move the centre)",
        ));
    };
    for it in 0..o.iterations {
        let step = std::f64::consts::PI * (1.0 - it as f64 / o.iterations as f64).max(0.05);
        let mut phases = best.0.clone();
        let axis = rng.random_range(0..3);
        let k = rng.random_range(0..o.harmonics);
        phases[axis][k] = (phases[axis][k] + rng.random_range(-step..step)).rem_euclid(two_pi);
        if let Some((s, c, peaks)) = score(&phases)
            && c < best.2
        {
            best = (phases, s, c, peaks);
        }
    }
    let (phases, scale, condition, _) = best;
    let mut trajectory = trajectory(&phases, scale);
    trajectory.ramp = o.ramp;
    // The fade-in changes the path: check the whole written trajectory at the design's rate,
    // and shrink the amplitudes until it keeps the limits too.
    let step = period / o.samples_per_period as f64;
    let all = (0..work.written_samples).map(|k| k as f64 * step);
    let mut written = None;
    for _ in 0..SHRINK_STEPS {
        let Some(p) = peaks(prior, &trajectory, all.clone(), &o.check) else {
            break;
        };
        if within(p) {
            written = Some(p);
            break;
        }
        let shrink = (o.max_cart_speed / p[0])
            .min(o.max_cart_acceleration / p[1])
            .min(o.max_force / p[2])
            .min(1.0);
        trajectory.amplitude *= 0.99 * shrink;
    }
    let Some(written_peaks) = written else {
        return Err(IdentificationError::invalid(
            "excitation",
            "the faded-in trajectory fails the trajectory check or the limits (lengthen the ramp)",
        ));
    };
    let condition_number = if trajectory.amplitude == o.max_amplitude * scale {
        condition
    } else {
        // Shrunk for the fade-in: the condition number of what is written.
        let times: Vec<f64> = (0..o.samples_per_period).map(|k| k as f64 * step).collect();
        let unramped = FourierExcitation {
            ramp: 0.0,
            ..trajectory.clone()
        };
        evaluate(prior, &regressor, &unramped, &times, &o.check).map_or(condition, |(c, _)| c)
    };
    Ok(ExcitationDesign {
        trajectory,
        condition_number,
        peaks: written_peaks,
        evaluations,
    })
}
