//! The simulation target.

use super::ctx::Ctx;
use super::input::SimInput;
use super::{Problem, finite};
use gantry_tau::dynamics::Friction;
use gantry_tau::robot::ChainModel;
use gantry_tau::simulation::{
    FeedforwardModel, PointToPoint, SimulationConfig, TrajectorySpec, simulate,
};
use std::sync::atomic::Ordering;

/// The simulation of `s`.
fn sim_config(ctx: &Ctx, s: &SimInput) -> SimulationConfig {
    let plant = &ctx.robots[s.plant];
    let model = ChainModel::nonparallel(plant);
    let mut config = SimulationConfig::with_model(&model);
    config.plant = plant.clone();
    config.feedforward = match s.feedforward {
        0 => FeedforwardModel::None,
        1 => FeedforwardModel::Paper(ctx.chains[s.plant][0].clone()),
        2 => FeedforwardModel::Nonparallel(model.clone()),
        _ => FeedforwardModel::General(plant.clone()),
    };
    let start = ctx.centres[s.plant];
    config.trajectory = TrajectorySpec::PointToPoint(PointToPoint {
        start,
        end: start + s.step,
        move_time: 0.8 * s.duration,
        hold: 0.2 * s.duration,
    });
    config.control_rate = s.control_rate;
    config.gains.kp *= s.gains[0];
    config.gains.ki *= s.gains[1];
    config.gains.kd *= s.gains[2];
    config.friction = Friction {
        viscous: [s.viscous; 3],
        coulomb: [s.coulomb; 3],
        ..config.friction
    };
    config.run.substeps = s.substeps;
    config.run.settling_time = s.settling_time;
    config.run.initial_offset = s.offset;
    config.run.force_limit = s.force_limit;
    config
}

/// Runs the simulation of `s` when its declared work fits the budget: the library's caps
/// ([`gantry_tau::simulation::run::MAX_INTEGRATION_STEPS`], 125 times the paper's run) are
/// sized for users, not for a 2 s watchdog, so a run within them but over the budget is only
/// checked through [`SimulationConfig::work`] (the caps' arithmetic on extreme numbers) and
/// counted in [`Ctx::not_run`].
pub(super) fn run_simulation(ctx: &Ctx, s: &SimInput) -> Result<(), Problem> {
    let config = sim_config(ctx, s);
    let Ok(work) = config.work() else {
        return Ok(());
    };
    if work.samples.saturating_add(work.integration_steps) > ctx.simulation_budget {
        ctx.not_run.fetch_add(1, Ordering::Relaxed);
        return Ok(());
    }
    if let Ok(result) = simulate(&config) {
        for sample in &result.log.samples {
            if let Some(v) = sample.values().iter().find(|v| !v.is_finite()) {
                return Err(Problem::NonFinite(format!(
                    "simulate: log sample at t = {} holds {v} ({:?})",
                    sample.t, result.termination
                )));
            }
        }
        finite(
            &format!("simulate: summary ({:?})", result.termination),
            &result.summary,
        )?;
    }
    Ok(())
}
