//! The kinematics and dynamics targets.

use super::ctx::Ctx;
use super::input::{DynInput, KinInput};
use super::{Problem, finite};
use gantry_tau::ModelKind;
use gantry_tau::kinematics::general::PlatePose;
use gantry_tau::kinematics::{GeneralState, Workspace, chain, conditioning, general};
use gantry_tau::math::Rot3;
use std::fmt::Debug;

pub(super) fn run_kinematics(ctx: &Ctx, k: &KinInput) -> Result<(), Problem> {
    let robot = &ctx.robots[k.robot];
    let cm = &ctx.chains[k.robot][k.layout];
    let mut ws = Workspace::default();
    if let Some(w) = k.warm {
        // A warm start from a solve elsewhere, as in a control loop.
        let _ = general::inverse(robot, &w, &mut ws);
    }
    match k.op {
        0 => {
            if let Ok(q) = chain::inverse(cm, &k.a) {
                finite("chain::inverse", &q)?;
            }
        }
        1 => {
            if let Ok(x) = chain::forward(cm, &k.a) {
                finite("chain::forward", &x)?;
            }
        }
        2 => {
            if let Ok(s) = general::forward(robot, &k.a, &mut ws) {
                finite("general::forward", &s)?;
            }
        }
        3 => {
            if let Ok(s) = general::inverse(robot, &k.a, &mut ws) {
                finite("general::inverse", &s)?;
            }
        }
        4 => {
            // Consistent (x, q) when the inverse exists, else the raw pair (a hostile caller).
            let q = chain::inverse(cm, &k.a).unwrap_or(k.b);
            let c = conditioning::chain_conditioning(cm, &k.a, &q);
            finite_conditioning("chain_conditioning", &c)?;
        }
        5 => {
            if let Ok(s) = general::forward(robot, &k.a, &mut ws) {
                let c = conditioning::general_conditioning(robot, &s);
                finite_conditioning("general_conditioning", &c)?;
            }
        }
        6 => {
            let pose = PlatePose {
                position: k.b - robot.plate().tcp,
                rotation: Rot3::from_scaled_axis(k.rotation),
            };
            if let Ok(s) = GeneralState::new(robot, &k.a, &pose, k.tolerance) {
                finite("GeneralState::new", &s)?;
                let c = conditioning::general_conditioning(robot, &s);
                finite_conditioning("general_conditioning of GeneralState::new", &c)?;
            }
        }
        7 => {
            let model = &ctx.models[k.robot][kind_index(k.kind)];
            if let Ok(j) = model.jacobian(&k.a) {
                finite(&format!("{} jacobian", k.kind), &j)?;
            }
        }
        _ => {
            let model = &ctx.models[k.robot][kind_index(k.kind)];
            if let Ok(q) = model.inverse(&k.b) {
                finite(&format!("{} inverse", k.kind), &q)?;
                if let Ok(p) = model.forward(&q) {
                    finite(&format!("{} forward(inverse)", k.kind), &p)?;
                }
            }
        }
    }
    Ok(())
}

/// Conditioning at a singular configuration is `inf` by design (a condition number); NaN is not.
fn finite_conditioning<T: Debug>(what: &str, c: &T) -> Result<(), Problem> {
    let text = format!("{c:?}");
    if text.contains("NaN") {
        return Err(Problem::NonFinite(format!("{what}: {text}")));
    }
    Ok(())
}

fn kind_index(kind: ModelKind) -> usize {
    ModelKind::ALL
        .iter()
        .position(|k| *k == kind)
        .unwrap_or_default()
}

pub(super) fn run_dynamics(ctx: &Ctx, d: &DynInput) -> Result<(), Problem> {
    let model = &ctx.models[d.robot][kind_index(d.kind)];
    if d.forward {
        if let Ok(qdd) = model.forward_dynamics(&d.q, &d.qd, &d.x) {
            finite(&format!("{} forward_dynamics", d.kind), &qdd)?;
        }
    } else if let Ok(tau) = model.inverse_dynamics(&d.q, &d.qd, &d.x) {
        finite(&format!("{} inverse_dynamics", d.kind), &tau)?;
    }
    Ok(())
}
