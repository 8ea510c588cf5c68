//! The whole experiment in one call: [`SimulationConfig`] (defaults = the paper's helix
//! experiment [Dressler2007, Sec. III-B]) and [`simulate`].

use super::controller::{Controller, Pid, PidGains};
use super::error::SimulationError;
use super::feedforward::{
    Feedforward, GeneralFeedforward, NoFeedforward, NonparallelFeedforward, PaperFeedforward,
    WithFriction,
};
use super::plant::GeneralPlant;
use super::reference::{self, CheckOptions, ReferenceModel};
use super::run::{RunOptions, SimulationResult, integration_steps, run};
use super::trajectory::{self, TrajectorySpec};
use crate::dynamics::Friction;
use crate::dynamics::paper::GravityTerm;
use crate::robot::{ChainModel, FrictionParams, Robot, samples};

/// Which inverse dynamic model the feedforward evaluates on the reference.
// Built once per run; boxing would only make construction noisier.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum FeedforwardModel {
    /// No feedforward (PID only).
    None,
    /// The paper's model, eqs. (11)–(14), of this chain model ([`PaperFeedforward`]; projected
    /// to parallel tracks if needed).
    Paper(ChainModel),
    /// The paper's model with the gravity vector $G$ as printed in eq. (11) (errata T1/T2),
    /// for comparison ([`PaperFeedforward::with_gravity`]).
    PaperPrinted(ChainModel),
    /// The non-parallel point-mass model of this chain model ([`NonparallelFeedforward`]).
    Nonparallel(ChainModel),
    /// The exact general model of this robot ([`GeneralFeedforward`]).
    General(Robot),
}

/// Everything that defines a simulation run. `Default` is the paper's experiment with the
/// nominal model: the Sec. II-D test robot as the plant, the controller built from the
/// non-parallel chain model of the `ideal` robot (reference and the paper's feedforward), a
/// 20 s helix, PID at 1 kHz, RK4 at 4 kHz, no friction, matched initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationConfig {
    /// The "true" robot simulated by its general model. Default `sec2d-test`.
    pub plant: Robot,
    /// Cart friction of the plant. Default off.
    pub friction: Friction,
    /// Kinematic model of the reference generation. Default: non-parallel chain model of
    /// `ideal`.
    pub reference: ReferenceModel,
    /// Feedforward model. Default: the paper's model of the same chain model.
    pub feedforward: FeedforwardModel,
    /// Friction and force offsets the feedforward adds on the reference velocity
    /// ([`super::feedforward::WithFriction`]), e.g. the `[friction]` of an identified robot
    /// file. Default `None`.
    pub feedforward_friction: Option<FrictionParams>,
    /// The TCP trajectory. Default: [`super::Helix::default`] (centre (0.75, 2.3, −0.7) m,
    /// radius 0.2 m, pitch 0.1 m, period 4 s, 20 s, 2 s smooth start).
    pub trajectory: TrajectorySpec,
    /// Control rate, Hz. Default 1000.
    pub control_rate: f64,
    /// PID gains (see [`PidGains::default`]).
    pub gains: PidGains,
    /// Limits of the trajectory check.
    pub check: CheckOptions,
    /// Sub-steps, force limit, initial offset, divergence limits, settling time (see
    /// [`RunOptions::default`]).
    pub run: RunOptions,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self::with_model(&ChainModel::nonparallel(&samples::ideal()))
    }
}

impl SimulationConfig {
    /// The paper's experiment with the controller built from `model` (reference by its IK,
    /// the paper's feedforward of it), everything else default — e.g. the calibrated
    /// non-parallel model, as in [Dressler2007, Sec. III-B].
    #[must_use]
    pub fn with_model(model: &ChainModel) -> Self {
        Self {
            plant: samples::sec2d_test(),
            friction: Friction::default(),
            reference: ReferenceModel::Chain(model.clone()),
            feedforward: FeedforwardModel::Paper(model.clone()),
            feedforward_friction: None,
            trajectory: TrajectorySpec::default(),
            control_rate: 1000.0,
            gains: PidGains::default(),
            check: CheckOptions::default(),
            run: RunOptions::default(),
        }
    }
}

/// The work a run of a [`SimulationConfig`] declares ([`SimulationConfig::work`]); its time is
/// proportional to `samples + integration_steps`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Work {
    /// Trajectory samples: one reference (IK), one feedforward and one PID update each, and one
    /// log sample (about 0.5 kB).
    pub samples: usize,
    /// RK4 steps of the plant (four general-model forward dynamics each).
    pub integration_steps: usize,
}

impl SimulationConfig {
    /// The work of a run of this configuration, checked against the caps
    /// ([`trajectory::MAX_SAMPLES`], [`super::run::MAX_SUBSTEPS`],
    /// [`super::run::MAX_INTEGRATION_STEPS`]) without computing anything: [`simulate`] checks
    /// it first, so a run beyond a cap fails at once, and a caller (a fuzzer's watchdog, a
    /// progress bar) knows the size of a run before it starts.
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`]: an invalid trajectory, control rate or sub-step
    /// count, or work beyond a cap.
    pub fn work(&self) -> Result<Work, SimulationError> {
        self.trajectory.validate()?;
        let samples = trajectory::sample_count(&self.trajectory, self.control_rate)?;
        Ok(Work {
            samples,
            integration_steps: integration_steps(samples, self.run.substeps)?,
        })
    }
}

/// Runs the experiment of `config`: samples the trajectory at the control rate, generates and
/// checks the reference, builds the feedforward, the PID and the general-model plant, and runs
/// the loop ([`run()`]).
///
/// A diverged run is a result with [`super::run::Termination::Diverged`] and the log up to the
/// divergence.
///
/// ```
/// use gantry_tau::robot::{ChainModel, samples};
/// use gantry_tau::simulation::{
///     FeedforwardModel, ReferenceModel, SimulationConfig, TrajectorySpec, simulate,
/// };
///
/// // The paper's helix experiment on the Sec. II-D plant with the controller built from the
/// // plant's non-parallel model; 2 s of it (the paper: 20 s), summarised after 1 s.
/// let plant = samples::sec2d_test();
/// let mut config = SimulationConfig::with_model(&ChainModel::nonparallel(&plant));
/// if let TrajectorySpec::Helix(helix) = &mut config.trajectory {
///     helix.duration = 2.0;
/// }
/// config.run.settling_time = 1.0;
/// let chain = simulate(&config)?.completed()?;
/// assert_eq!(chain.log.samples.len(), 2001); // 1 kHz, both ends
/// // The same with the plant's own general model for the reference and the feedforward: the
/// // model is exact, so the PID is left with round-off only.
/// config.reference = ReferenceModel::General(plant.clone());
/// config.feedforward = FeedforwardModel::General(plant.clone());
/// let exact = simulate(&config)?.completed()?;
/// let (c, e) = (&chain.summary, &exact.summary);
/// println!(
///     "PID force max {:.2} N, TCP error RMS {:.2} mm (non-parallel model); \
///      {:.1e} N, {:.1e} mm (general model)",
///     c.pid_force_max_overall,
///     c.tcp_error_rms * 1e3,
///     e.pid_force_max_overall,
///     e.tcp_error_rms * 1e3
/// );
/// // The chain model does not know the plate's tilt: millimetres of TCP error.
/// assert!(chain.summary.tcp_error_rms > 1e-3);
/// assert!(exact.summary.tcp_error_max < 1e-9 && exact.summary.pid_force_max_overall < 1e-3);
/// # Ok::<(), gantry_tau::simulation::SimulationError>(())
/// ```
///
/// # Errors
/// [`SimulationError::InvalidConfig`]; [`SimulationError::Trajectory`] naming the first
/// untrackable sample; [`SimulationError::Feedforward`].
pub fn simulate(config: &SimulationConfig) -> Result<SimulationResult, SimulationError> {
    let mut pid = Pid::new(config.gains, 1.0 / config.control_rate)?;
    simulate_with(config, &mut pid)
}

/// [`simulate`] with another feedback controller in place of the PID of `config.gains` (e.g. a
/// computed-torque law, or a controller written in another language through the bindings); the
/// feedforward of `config.feedforward` is added to its output as to the PID's, and the log's
/// `tau_pid` is its output. The controller must have been built for the control period
/// `1 / config.control_rate`; it is reset before the run.
///
/// # Errors
/// As [`simulate`].
pub fn simulate_with(
    config: &SimulationConfig,
    controller: &mut dyn Controller,
) -> Result<SimulationResult, SimulationError> {
    config.work()?;
    let samples = trajectory::sample(&config.trajectory, config.control_rate)?;
    let refs = reference::generate(&config.reference, &samples, &config.check)?;
    let mut ff: Box<dyn Feedforward> = match &config.feedforward {
        FeedforwardModel::None => Box::new(NoFeedforward),
        FeedforwardModel::Paper(m) => Box::new(PaperFeedforward::new(m)?),
        FeedforwardModel::PaperPrinted(m) => {
            Box::new(PaperFeedforward::with_gravity(m, GravityTerm::Printed)?)
        }
        FeedforwardModel::Nonparallel(m) => Box::new(NonparallelFeedforward(m.clone())),
        FeedforwardModel::General(r) => Box::new(GeneralFeedforward::new(r.clone())),
    };
    if let Some(friction) = config.feedforward_friction {
        ff = Box::new(WithFriction {
            inner: ff,
            friction,
        });
    }
    let mut plant = GeneralPlant::new(config.plant.clone(), config.friction);
    run(
        &mut plant,
        controller,
        ff.as_mut(),
        &samples,
        &refs,
        &config.run,
    )
}
