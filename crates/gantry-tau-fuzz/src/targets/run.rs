//! The execution of an input ([`execute`]) and the text targets (robot TOML, measurement CSV).

use super::calibration::run_calibration;
use super::ctx::{Ctx, mid_stroke};
use super::input::Input;
use super::kinematics::{run_dynamics, run_kinematics};
use super::simulation::run_simulation;
use super::{Problem, finite};
use gantry_tau::calibration::{
    CalibrationOptions, LmOptions, calibrate_nonparallel, parse_csv, to_csv,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::Robot;
use gantry_tau::{Model, ModelKind};

/// Runs one input.
///
/// # Errors
/// The [`Problem`] found in a successful result.
pub fn execute(ctx: &Ctx, input: &Input) -> Result<(), Problem> {
    match input {
        Input::Robot { text, .. } => run_robot(text),
        Input::Csv {
            text, calibrate, ..
        } => run_csv(ctx, text, *calibrate),
        Input::Kinematics(k) => run_kinematics(ctx, k),
        Input::Dynamics(d) => run_dynamics(ctx, d),
        Input::Calibration(c) => run_calibration(ctx, c),
        Input::Simulation(s) => run_simulation(ctx, s),
        Input::GeneralCalibration(c) => crate::more::run_gen_cal(ctx, c),
        Input::PoseDesign(d) => crate::more::run_pose_design(ctx, d),
        Input::Identification(i) => crate::more::run_ident(ctx, i),
        Input::Export(e) => crate::more::run_export(ctx, e),
        Input::Plan(p) => crate::more::run_plan(ctx, p),
        Input::Instruments(i) => crate::more::run_instruments(ctx, i),
    }
}

fn run_robot(text: &str) -> Result<(), Problem> {
    let Ok(robot) = Robot::from_toml_str(text) else {
        return Ok(());
    };
    finite("the validated robot (derived values included)", &robot)?;
    let written = robot.to_toml_string();
    if let Err(e) = Robot::from_toml_str(&written) {
        return Err(Problem::RoundTrip(format!(
            "a validated robot's to_toml_string() does not reload: {e}"
        )));
    }
    let q = mid_stroke(&robot);
    for kind in ModelKind::ALL {
        // A robot whose mean track vector cancels has no parallel model: a typed error.
        let Ok(model) = Model::new(&robot, kind) else {
            continue;
        };
        if let Ok(pose) = model.forward(&q) {
            finite(&format!("{kind} forward(mid-stroke)"), &pose)?;
            if let Ok(back) = model.inverse(&pose.tcp) {
                finite(&format!("{kind} inverse(forward(mid-stroke))"), &back)?;
            }
        }
        if let Ok(j) = model.jacobian(&q) {
            finite(&format!("{kind} jacobian(mid-stroke)"), &j)?;
        }
        let zero = Vec3::zeros();
        if let Ok(tau) = model.inverse_dynamics(&q, &zero, &zero) {
            finite(
                &format!("{kind} inverse_dynamics(mid-stroke, at rest)"),
                &tau,
            )?;
        }
    }
    Ok(())
}

fn run_csv(ctx: &Ctx, text: &str, calibrate: bool) -> Result<(), Problem> {
    let Ok(set) = parse_csv(text) else {
        return Ok(());
    };
    finite("the parsed measurement set", &set)?;
    match parse_csv(&to_csv(&set)) {
        Ok(back) if back.len() == set.len() => {}
        Ok(back) => {
            return Err(Problem::RoundTrip(format!(
                "to_csv of {} measurements reads back as {}",
                set.len(),
                back.len()
            )));
        }
        Err(e) => {
            return Err(Problem::RoundTrip(format!(
                "a parsed set written by to_csv does not parse again: {e}"
            )));
        }
    }
    if calibrate && (8..=64).contains(&set.len()) {
        let options = CalibrationOptions {
            lm: LmOptions {
                max_iterations: 20,
                ..LmOptions::default()
            },
            ..CalibrationOptions::default()
        };
        if let Ok(fit) = calibrate_nonparallel(&set.measurements, &ctx.chains[0][1], &options) {
            finite("calibrate_nonparallel on the parsed set", &fit)?;
        }
    }
    Ok(())
}
