//! The control loop: reference → feedforward + PID → zero-order hold → RK4 plant, with
//! divergence detection [Dressler2007, Sec. III-B, Fig. 6].

use serde::{Deserialize, Serialize};

use super::controller::Controller;
use super::error::{DivergenceReason, SimulationError};
use super::feedforward::Feedforward;
use super::log::{LogSample, SimulationLog, Summary};
use super::plant::{CartState, Plant, integrate};
use super::reference::JointReference;
use super::trajectory::TrajectorySample;
use crate::math::{Vec3, log_so3};

/// When a run counts as diverged.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DivergenceLimits {
    /// How far a cart may leave its stroke before the run is stopped, m. Default 0.05.
    pub stroke_margin: f64,
    /// Largest allowed cart tracking error $|q_{ref,i} - q_i|$, m. Default 0.05 (50 mm, about
    /// 50 times the paper's start-up oscillations).
    pub max_tracking_error: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        Self {
            stroke_margin: 0.05,
            max_tracking_error: 0.05,
        }
    }
}

/// What the controller and the log see of the plant: measurement noise, encoder resolution and
/// a control delay (what real drives add). Default: none of them (exact, immediate).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Measurement {
    /// Standard deviation of white noise on each measured cart position, m. Default 0.
    pub position_noise: f64,
    /// Standard deviation of white noise on each logged (measured) drive force, N. It does not
    /// act on the plant. Default 0.
    pub force_noise: f64,
    /// Encoder resolution: measured positions are rounded to multiples of it, m (0: none).
    /// Default 0.
    pub encoder_resolution: f64,
    /// Control delay in whole samples: the force computed at $t_k$ acts over
    /// $[t_{k+d}, t_{k+d+1})$; until the first command arrives the drive holds it. Default 0.
    pub delay: usize,
    /// Seed of the noise. Default 0.
    pub seed: u64,
}

impl Measurement {
    /// `true` when the controller sees the exact state (no noise, no quantisation).
    #[must_use]
    pub fn is_exact(&self) -> bool {
        self.position_noise == 0.0 && self.encoder_resolution == 0.0
    }

    fn validate(&self) -> Result<(), SimulationError> {
        for (field, v) in [
            ("measurement.position_noise", self.position_noise),
            ("measurement.force_noise", self.force_noise),
            ("measurement.encoder_resolution", self.encoder_resolution),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimulationError::config(
                    field,
                    format!("must be a finite value >= 0 (got {v})"),
                ));
            }
        }
        if self.delay > 10_000 {
            return Err(SimulationError::config(
                "measurement.delay",
                format!("must be at most 10000 samples (got {})", self.delay),
            ));
        }
        Ok(())
    }
}

/// Most RK4 steps per control period ([`RunOptions::substeps`]).
pub const MAX_SUBSTEPS: usize = 1000;

/// Most RK4 steps of one run (samples × substeps): 125 times the paper's experiment.
pub const MAX_INTEGRATION_STEPS: usize = 10_000_000;

/// Options of the control loop (the period is the spacing of the samples).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunOptions {
    /// RK4 steps per control period, at most [`MAX_SUBSTEPS`]. Default 4 (RK4 at 4 kHz for a
    /// 1 kHz controller).
    pub substeps: usize,
    /// Limit of the total force $|\tau_{ff} + \tau_{PID}|$ per cart, N. Default 3 000.
    pub force_limit: f64,
    /// Initial cart state minus the reference's first sample, m (the paper's start-up
    /// oscillations come from such a mismatch). Default zero; velocities always start matched.
    pub initial_offset: Vec3,
    /// Hold the feedforward at the mean of its values at both ends of the period,
    /// $\tfrac12(\tau_{ff}(t_k) + \tau_{ff}(t_{k+1}))$, instead of $\tau_{ff}(t_k)$: this removes
    /// the first-order error of the zero-order hold (about $\dot\tau\Delta t/2$). Default `true`.
    pub zoh_compensation: bool,
    /// When to stop.
    pub divergence: DivergenceLimits,
    /// Start of the summary window, s. Default 5 (the paper: the carts follow after about 5 s).
    pub settling_time: f64,
    /// Measurement noise, encoder resolution and control delay. Default none.
    pub measurement: Measurement,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            substeps: 4,
            force_limit: 3000.0,
            initial_offset: Vec3::zeros(),
            zoh_compensation: true,
            divergence: DivergenceLimits::default(),
            settling_time: 5.0,
            measurement: Measurement::default(),
        }
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Termination {
    /// Every sample was simulated.
    Completed,
    /// The run was stopped at `time`: the log ends with the last sample before it.
    Diverged {
        /// Simulation time of the control sample at which the divergence was detected, s.
        time: f64,
        /// What happened.
        reason: DivergenceReason,
    },
}

/// A run: the time series (up to the divergence, if any), its summary and how it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationResult {
    /// One row per simulated control sample.
    pub log: SimulationLog,
    /// Statistics after the settling time.
    pub summary: Summary,
    /// Whether the run completed or why it was stopped.
    pub termination: Termination,
}

impl SimulationResult {
    /// The result if the run completed.
    ///
    /// # Errors
    /// [`SimulationError::Diverged`] with the time and reason of a stopped run.
    pub fn completed(self) -> Result<Self, SimulationError> {
        match self.termination {
            Termination::Completed => Ok(self),
            Termination::Diverged { time, reason } => {
                Err(SimulationError::Diverged { time, reason })
            }
        }
    }
}

fn check_state(
    s: &CartState,
    reference: &JointReference,
    strokes: [[f64; 2]; 3],
    limits: &DivergenceLimits,
) -> Result<(), DivergenceReason> {
    if !(s.q.iter().chain(s.qd.iter()).all(|x| x.is_finite())) {
        return Err(DivergenceReason::NonFinite);
    }
    for i in 0..3 {
        let [min, max] = strokes[i];
        let m = limits.stroke_margin;
        if s.q[i] < min - m || s.q[i] > max + m {
            return Err(DivergenceReason::OutOfStroke {
                cart: i + 1,
                q: s.q[i],
                min,
                max,
                margin: m,
            });
        }
        let e = (reference.q[i] - s.q[i]).abs();
        if e > limits.max_tracking_error {
            return Err(DivergenceReason::TrackingError {
                cart: i + 1,
                error: e,
                limit: limits.max_tracking_error,
            });
        }
    }
    Ok(())
}

/// The noise of a [`Measurement`], drawn from its seed (nothing drawn when it is zero).
struct NoiseSource {
    rng: rand::rngs::StdRng,
    position: Option<rand_distr::Normal<f64>>,
    force: Option<rand_distr::Normal<f64>>,
    resolution: f64,
}

impl NoiseSource {
    fn new(m: &Measurement) -> Self {
        use rand::SeedableRng;
        let normal = |s: f64| {
            (s > 0.0)
                .then(|| rand_distr::Normal::new(0.0, s).ok())
                .flatten()
        };
        Self {
            rng: rand::rngs::StdRng::seed_from_u64(m.seed),
            position: normal(m.position_noise),
            force: normal(m.force_noise),
            resolution: m.encoder_resolution,
        }
    }

    fn draw(rng: &mut rand::rngs::StdRng, d: Option<&rand_distr::Normal<f64>>, v: &Vec3) -> Vec3 {
        use rand_distr::Distribution;
        match d {
            Some(d) => v + Vec3::from_fn(|_, _| d.sample(rng)),
            None => *v,
        }
    }

    /// A measured position: noise, then rounding to the encoder resolution.
    fn position(&mut self, q: &Vec3) -> Vec3 {
        let noisy = Self::draw(&mut self.rng, self.position.as_ref(), q);
        if self.resolution > 0.0 {
            noisy.map(|x| (x / self.resolution).round() * self.resolution)
        } else {
            noisy
        }
    }

    fn force(&mut self, tau: &Vec3) -> Vec3 {
        Self::draw(&mut self.rng, self.force.as_ref(), tau)
    }
}

fn plant_failure(e: SimulationError) -> DivergenceReason {
    DivergenceReason::Plant {
        reason: Box::new(e),
    }
}

/// The RK4 steps of a run over `samples` trajectory samples with `substeps` steps per control
/// period: `samples × substeps`, checked against the caps before anything runs.
///
/// # Errors
/// [`SimulationError::InvalidConfig`] for `substeps` outside [1, [`MAX_SUBSTEPS`]] or more
/// than [`MAX_INTEGRATION_STEPS`] steps.
pub fn integration_steps(samples: usize, substeps: usize) -> Result<usize, SimulationError> {
    if !(1..=MAX_SUBSTEPS).contains(&substeps) {
        return Err(SimulationError::config(
            "substeps",
            format!("must be in [1, {MAX_SUBSTEPS}] (got {substeps})"),
        ));
    }
    let steps = samples.saturating_mul(substeps);
    if steps > MAX_INTEGRATION_STEPS {
        return Err(SimulationError::config(
            "substeps",
            format!(
                "{samples} samples × {substeps} substeps = {steps} RK4 steps exceed the limit of {MAX_INTEGRATION_STEPS}"
            ),
        ));
    }
    Ok(steps)
}

fn validate(
    trajectory: &[TrajectorySample],
    reference: &[JointReference],
    options: &RunOptions,
) -> Result<(), SimulationError> {
    if trajectory.is_empty() || trajectory.len() != reference.len() {
        return Err(SimulationError::config(
            "reference",
            format!(
                "need one reference per trajectory sample (got {} and {})",
                reference.len(),
                trajectory.len()
            ),
        ));
    }
    if trajectory.windows(2).any(|w| !(w[1].t > w[0].t)) {
        return Err(SimulationError::config(
            "trajectory",
            "sample times must increase",
        ));
    }
    integration_steps(trajectory.len(), options.substeps)?;
    if !(options.settling_time.is_finite() && options.settling_time >= 0.0) {
        return Err(SimulationError::config(
            "settling_time",
            format!(
                "must be a finite time >= 0 s (got {})",
                options.settling_time
            ),
        ));
    }
    if !(options.force_limit > 0.0) {
        return Err(SimulationError::config(
            "force_limit",
            format!("must be > 0 (got {})", options.force_limit),
        ));
    }
    if !options.initial_offset.iter().all(|x| x.is_finite()) {
        return Err(SimulationError::config("initial_offset", "must be finite"));
    }
    options.measurement.validate()?;
    let d = &options.divergence;
    if !(d.stroke_margin >= 0.0 && d.max_tracking_error > 0.0) {
        return Err(SimulationError::config(
            "divergence",
            "stroke margin must be >= 0 and the tracking-error limit > 0",
        ));
    }
    Ok(())
}

/// Runs the loop of [Dressler2007, Fig. 6] over the samples: at each $t_k$ the controller sees
/// the plant's $q_k, \dot q_k$, the force $\tau_k = \mathrm{sat}(\tau_{ff,k} + \tau_{PID,k})$ is
/// held over $[t_k, t_{k+1}]$ and the plant is integrated by
/// [`RunOptions::substeps`] RK4 steps. The plant starts at the first reference plus
/// [`RunOptions::initial_offset`] with the reference velocity.
///
/// With a [`Measurement`] ([`RunOptions::measurement`]) the controller sees the measured
/// positions (noise, then rounding to the encoder resolution) and their backward differences
/// as velocities, the force computed at $t_k$ acts from $t_{k+d}$ (delay $d$), and the log
/// records the measured positions and the applied force plus the force noise next to the
/// true values. Without one (the default) the loop is exactly the one above.
///
/// `trajectory[k]` and `reference[k]` are the TCP and cart references of sample $k$ (same
/// times); the controller must have been built for their spacing.
///
/// A run whose state or force command becomes non-finite, leaves the stroke or the
/// tracking-error limit, or whose plant fails, is stopped: the result has the log up to that sample and
/// [`Termination::Diverged`] with the time and reason ([`SimulationResult::completed`] turns it
/// into an error).
///
/// # Errors
/// [`SimulationError::InvalidConfig`]; [`SimulationError::Feedforward`] naming the sample.
pub fn run(
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    feedforward: &mut dyn Feedforward,
    trajectory: &[TrajectorySample],
    reference: &[JointReference],
    options: &RunOptions,
) -> Result<SimulationResult, SimulationError> {
    validate(trajectory, reference, options)?;
    let n = trajectory.len();
    let ff_at = trajectory
        .iter()
        .zip(reference)
        .enumerate()
        .map(|(index, (x, r))| {
            feedforward
                .force(r, x)
                .map_err(|e| SimulationError::Feedforward {
                    index,
                    time: x.t,
                    reason: Box::new(e),
                })
        })
        .collect::<Result<Vec<Vec3>, _>>()?;
    let strokes = plant.strokes();
    let mut state = CartState {
        q: reference[0].q + options.initial_offset,
        qd: reference[0].qd,
    };
    controller.reset();
    let mut log = SimulationLog {
        samples: Vec::with_capacity(n),
    };
    let limit = options.force_limit;
    let mut termination = Termination::Completed;
    let meas = options.measurement;
    let mut noise = NoiseSource::new(&meas);
    let mut pending: std::collections::VecDeque<Vec3> = std::collections::VecDeque::new();
    let mut previous_measured: Option<Vec3> = None;
    for k in 0..n {
        let (x, r) = (&trajectory[k], &reference[k]);
        let t = x.t;
        let pose = check_state(&state, r, strokes, &options.divergence)
            .and_then(|()| plant.pose(&state.q).map_err(plant_failure));
        let pose = match pose {
            Ok(p) => p,
            Err(reason) => {
                termination = Termination::Diverged { time: t, reason };
                break;
            }
        };
        let tcp = pose.tcp;
        let tau_ff = if options.zoh_compensation && k + 1 < n {
            (ff_at[k] + ff_at[k + 1]) * 0.5
        } else {
            ff_at[k]
        };
        let (q_measured, qd_measured) = if meas.is_exact() {
            (state.q, state.qd)
        } else {
            let q = noise.position(&state.q);
            let dt = if k + 1 < n {
                trajectory[k + 1].t - t
            } else {
                t - trajectory[k.max(1) - 1].t
            };
            let qd = previous_measured.map_or(state.qd, |p| (q - p) / dt.max(f64::MIN_POSITIVE));
            previous_measured = Some(q);
            (q, qd)
        };
        let tau_pid = controller.command(t, &q_measured, &qd_measured, r);
        // A non-finite command would be clamped (inf) or integrated into a NaN state (NaN)
        // whose log looks like a short, perfect run: it ends the run here, typed.
        if let Some(i) = (0..3).find(|&i| !(tau_ff[i] + tau_pid[i]).is_finite()) {
            termination = Termination::Diverged {
                time: t,
                reason: DivergenceReason::NonFiniteCommand {
                    cart: i + 1,
                    feedforward: tau_ff[i],
                    feedback: tau_pid[i],
                },
            };
            break;
        }
        let command = (tau_ff + tau_pid).map(|f| f.clamp(-limit, limit));
        // Control delay: the command of sample k acts from sample k + d; the drive holds the
        // first command until then.
        let tau = if meas.delay == 0 {
            command
        } else {
            if pending.is_empty() {
                pending.extend(std::iter::repeat_n(command, meas.delay));
            }
            pending.push_back(command);
            pending.pop_front().unwrap_or(command)
        };
        let tau_measured = noise.force(&tau);
        log.samples.push(LogSample {
            t,
            q_ref: r.q,
            q: state.q,
            cart_error: r.q - state.q,
            tau_ff,
            tau_pid,
            tau,
            tcp_ref: x.x,
            tcp,
            tcp_error: (x.x - tcp).norm(),
            plate_rotation: log_so3(&pose.rotation),
            q_measured,
            tau_measured,
        });
        if k + 1 < n {
            let dt = trajectory[k + 1].t - t;
            match integrate(plant, t, &state, &tau, dt, options.substeps) {
                Ok(next) => state = next,
                Err(e) => {
                    termination = Termination::Diverged {
                        time: t,
                        reason: plant_failure(e),
                    };
                    break;
                }
            }
        }
    }
    let summary = log.summary(options.settling_time);
    Ok(SimulationResult {
        log,
        summary,
        termination,
    })
}
