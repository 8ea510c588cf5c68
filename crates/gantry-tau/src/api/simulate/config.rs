//! From a [`SimulateRequest`] to the library's [`SimulationConfig`]: the controller model, the
//! option checks, the feedforward, the gains, the plant's friction and the run options.

use super::error::SimulateError;
use super::options::{FeedforwardKind, PerCart, SimulateOptions};
use super::trajectory;
use super::{ModelRobot, SimulateRequest};
use crate::api::failure::num;
use crate::calibration::{
    CalibrationOptions, CampaignOptions, TrackerFrame, calibrate_nonparallel, generate, split,
    validation::Split,
};
use crate::dynamics::Friction;
use crate::math::Vec3;
use crate::model::Model;
use crate::robot::{ChainModel, Robot, WorkRegion};
use crate::simulation::{
    DivergenceLimits, FeedforwardModel, Measurement, PidGains, RunOptions, SimulationConfig,
    Trajectory,
};

/// Most RK4 substeps per control period (`substeps`).
pub const MAX_SUBSTEPS: usize = 1000;
/// Most RK4 steps of one run (samples × substeps): 125 times the default run's 80 000.
pub const MAX_STEPS: f64 = 1e7;

/// Seed of the campaign of the calibrated controller model: `reproduce`'s (its default
/// `--seed 1`, plus 1 for the control step).
const CALIBRATION_SEED: u64 = 2;

/// A configuration ready to run, and the controller model robot's name.
pub(super) struct Prepared {
    pub config: SimulationConfig,
    pub model_robot_name: String,
}

/// The non-parallel model of `plant` calibrated as `reproduce` does (default campaign, seed 2,
/// alternate rows for calibration), as a robot named `calibrated-on-plant`; the campaign's poses
/// in the plant's [`WorkRegion::campaign_box`] (the default box on the Gantry-Tau).
///
/// # Errors
/// [`SimulateError::Failed`]: the campaign or the calibration failed.
pub fn calibrated_model(plant: &Robot) -> Result<Robot, SimulateError> {
    let nominal = ChainModel::nonparallel(plant);
    let [min, max] = WorkRegion::of(plant).campaign_box();
    let options = CampaignOptions {
        seed: CALIBRATION_SEED,
        min,
        max,
        ..CampaignOptions::default()
    };
    let campaign = generate(plant, &nominal, &TrackerFrame::default(), &options)
        .map_err(SimulateError::context("measurement campaign of the plant"))?;
    let (calib, _) = split(&campaign.measurements.measurements, Split::Alternate);
    let fit = calibrate_nonparallel(&calib, &nominal, &CalibrationOptions::default())
        .map_err(SimulateError::context("calibrating the controller model"))?;
    fit.model
        .to_robot(plant, "calibrated-on-plant")
        .map_err(SimulateError::wrap)
}

/// `settling_time`, or its default: 5 s, or half the duration when the run is not longer.
fn settling_time(o: &SimulateOptions, duration: f64) -> f64 {
    let default = if duration > 5.0 { 5.0 } else { 0.5 * duration };
    o.settling_time.unwrap_or(default)
}

/// Checks that `v` is finite and positive; the error names the option.
fn check_positive(option: &str, v: f64) -> Result<(), SimulateError> {
    if !(f64::MIN_POSITIVE..=f64::MAX).contains(&v) {
        return Err(SimulateError::Usage(format!(
            "{option} must be in [{}, {}] (got {})",
            num(f64::MIN_POSITIVE),
            num(f64::MAX),
            num(v)
        )));
    }
    Ok(())
}

/// The option checks the simulation leaves to its caller: work bounds, settling time, friction.
fn check_options(o: &SimulateOptions, duration: f64) -> Result<(), SimulateError> {
    let invalid = |m: String| Err(SimulateError::Invalid(m));
    if o.substeps == 0 || o.substeps > MAX_SUBSTEPS {
        return invalid(format!(
            "--substeps must be in [1, {MAX_SUBSTEPS}] (got {})",
            o.substeps
        ));
    }
    check_positive("duration", duration)?;
    check_positive("--control-rate", o.control_rate)?;
    let steps = (duration * o.control_rate).ceil() * o.substeps as f64;
    if !(steps <= MAX_STEPS) {
        return invalid(format!(
            "duration × --control-rate × --substeps = {} integration steps exceed the limit of {}",
            num(steps),
            num(MAX_STEPS)
        ));
    }
    let settling = settling_time(o, duration);
    if !(settling.is_finite() && settling >= 0.0 && settling < duration) {
        return invalid(format!(
            "--settling-time must be in [0, duration = {}) (got {})",
            num(duration),
            num(settling)
        ));
    }
    for (what, v) in [
        ("--friction-viscous", o.friction_viscous),
        ("--friction-coulomb", o.friction_coulomb),
    ] {
        if let Some(v) = v {
            check_finite(what, v)?;
            if v.values().iter().any(|c| *c < 0.0) {
                return invalid(format!("{what} must be >= 0 (got {v})"));
            }
        }
    }
    check_finite("--initial-offset", o.initial_offset)
}

/// Checks that every value of `v` is finite.
fn check_finite(what: &str, v: PerCart) -> Result<(), SimulateError> {
    if v.values().iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(SimulateError::Invalid(format!(
            "{what}: `{v}` is not finite"
        )))
    }
}

/// The feedforward of `kind`: the chain models take the feedforward robot's masses on the
/// reference's geometry (the non-parallel model of a general reference).
fn feedforward(
    kind: FeedforwardKind,
    reference: &Model,
    model_robot: &Robot,
    ff_robot: Option<&Robot>,
) -> Result<FeedforwardModel, SimulateError> {
    let chain_model = match reference {
        Model::Chain(m) => m.clone(),
        Model::General(r) => ChainModel::nonparallel(r),
    };
    let chain_model = match ff_robot {
        Some(r) => chain_model
            .with_masses(*ChainModel::nonparallel(r).masses())
            .map_err(SimulateError::context("--feedforward-robot masses"))?,
        None => chain_model,
    };
    Ok(match kind {
        FeedforwardKind::Paper => FeedforwardModel::Paper(chain_model),
        FeedforwardKind::PaperPrinted => FeedforwardModel::PaperPrinted(chain_model),
        FeedforwardKind::Nonparallel => FeedforwardModel::Nonparallel(chain_model),
        FeedforwardKind::General => {
            FeedforwardModel::General(ff_robot.unwrap_or(model_robot).clone())
        }
        FeedforwardKind::None => FeedforwardModel::None,
    })
}

/// The PID gains of the options (where not given, those for the region's cart mass).
fn gains(o: &SimulateOptions, region: &WorkRegion) -> PidGains {
    let d = PidGains::for_mass(region.cart_mass);
    PidGains {
        kp: o.kp.unwrap_or(d.kp),
        ki: o.ki.unwrap_or(d.ki),
        kd: o.kd.unwrap_or(d.kd),
        derivative_filter: o.derivative_filter.unwrap_or(d.derivative_filter),
        output_limit: o.pid_limit.unwrap_or(d.output_limit),
    }
}

/// The plant's friction: the options' when given, else the plant's `[friction]`, else none.
fn friction(o: &SimulateOptions, plant: &Robot) -> Friction {
    match (
        plant.params().friction,
        o.friction_viscous,
        o.friction_coulomb,
    ) {
        (Some(f), None, None) => Friction::from(&f),
        (_, viscous, coulomb) => Friction {
            viscous: viscous.unwrap_or_default().values(),
            coulomb: coulomb.unwrap_or_default().values(),
            ..Friction::default()
        },
    }
}

/// The run options of `o` for a trajectory of `duration` (s).
fn run_options(o: &SimulateOptions, duration: f64) -> RunOptions {
    let defaults = RunOptions::default();
    RunOptions {
        substeps: o.substeps,
        force_limit: o.force_limit,
        initial_offset: Vec3::from(o.initial_offset.values()),
        settling_time: settling_time(o, duration),
        divergence: DivergenceLimits {
            max_tracking_error: o.max_tracking_error,
            ..defaults.divergence
        },
        measurement: Measurement {
            position_noise: o.position_noise,
            force_noise: o.force_noise,
            encoder_resolution: o.encoder_resolution,
            delay: o.delay,
            seed: o.noise_seed,
        },
        ..defaults
    }
}

/// The configuration of `request`.
pub(super) fn prepare(request: &SimulateRequest) -> Result<Prepared, SimulateError> {
    let o = &request.options;
    let ff_robot = request.feedforward_robot.as_ref();
    if ff_robot.is_some() && o.feedforward == FeedforwardKind::None {
        return Err(SimulateError::Invalid(
            "--feedforward-robot needs a feedforward (not `--feedforward none`)".into(),
        ));
    }
    let calibrated;
    let model_robot = match &request.model_robot {
        ModelRobot::Robot(r) => r,
        ModelRobot::Calibrated => {
            calibrated = calibrated_model(&request.robot)
                .map_err(SimulateError::context("--model-robot calibrated"))?;
            &calibrated
        }
    };
    let plant = request.plant.as_ref().unwrap_or(&request.robot).clone();
    let reference = Model::new(model_robot, o.reference_model).map_err(SimulateError::wrap)?;
    // The defaults of the trajectory and the gains are placed by the robot's work region.
    let region = WorkRegion::of(&request.robot);
    let trajectory = trajectory::spec(o, &request.trajectory, &reference, model_robot, &region)?;
    let duration = trajectory.duration();
    check_options(o, duration)?;
    let feedforward = feedforward(o.feedforward, &reference, model_robot, ff_robot)?;
    Ok(Prepared {
        config: SimulationConfig {
            friction: friction(o, &plant),
            plant,
            reference,
            feedforward,
            feedforward_friction: ff_robot.and_then(|r| r.params().friction),
            trajectory,
            control_rate: o.control_rate,
            gains: gains(o, &region),
            check: Default::default(),
            run: run_options(o, duration),
        },
        model_robot_name: model_robot.params().name.clone(),
    })
}
