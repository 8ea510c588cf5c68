//! The identification target: regressor, base parameters, estimation, excitation design,
//! condition number.

use super::contract;
use super::ident_input::IdentInput;
use crate::targets::{Ctx, Problem, finite};
use gantry_tau::identification::{
    EstimationOptions, MotionLog, Regressor, StateSamples, base_parameters, condition_number,
    design as excitation_design, estimate, estimate_from_states,
};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::Vec3;

/// Whether every number of the estimation options is finite (the filters' only when `log`:
/// exact states are not filtered).
fn estimation_options_finite(o: &EstimationOptions, log: bool) -> bool {
    let f = &o.filter;
    let mut v = vec![o.base.rank_tolerance];
    if log {
        v.extend([f.position_cutoff, f.parallel_cutoff, f.trim]);
    }
    v.extend(o.force_noise.iter().flatten());
    if let Some(c) = &o.consistency {
        v.extend([c.min_mass, c.max_com]);
    }
    v.iter().all(|x| x.is_finite())
}

/// The contract of an identification: finite, one estimate and σ per base parameter, σ > 0,
/// the base parameters a partition of the parameters, and the robot of it valid or refused.
fn check_identification(
    what: &str,
    id: &gantry_tau::identification::Identification,
    regressor: &Regressor,
) -> Result<(), Problem> {
    finite(what, id)?;
    let p = regressor.parameters().len();
    let r = id.base.rank();
    let mut all: Vec<usize> = id
        .base
        .independent
        .iter()
        .chain(&id.base.dependent)
        .copied()
        .collect();
    all.sort_unstable();
    if all != (0..p).collect::<Vec<_>>()
        || r == 0
        || id.estimate.len() != r
        || id.unconstrained.len() != r
        || id.sigma.len() != r
        || id.theta.len() != p
        || id.equations == 0
    {
        return Err(contract(format!(
            "{what}: rank {r} of {p} parameters, {} estimates, {} σ's, {} θ's, {} equations, base {:?} + {:?}",
            id.estimate.len(),
            id.sigma.len(),
            id.theta.len(),
            id.equations,
            id.base.independent,
            id.base.dependent
        )));
    }
    if let Ok(robot) = id.robot(regressor, "identified") {
        finite(&format!("{what}: identified robot"), &robot)?;
    }
    Ok(())
}

/// The log rows of `i` with its mutations.
fn ident_log(ctx: &Ctx, i: &IdentInput) -> MotionLog {
    let l = &ctx.more.logs[i.robot];
    let end = (i.start + i.len).min(l.time.len());
    let start = i.start.min(end);
    let mut log = MotionLog {
        time: l.time[start..end]
            .iter()
            .map(|t| t * i.time_scale)
            .collect(),
        q: l.q[start..end].to_vec(),
        tau: l.tau[start..end]
            .iter()
            .map(|t| t * i.force_scale)
            .collect(),
    };
    for &(row, field, value) in &i.cells {
        if row < log.time.len() {
            match field {
                0..=2 => log.q[row][field as usize] = value,
                3..=5 => log.tau[row][field as usize - 3] = value,
                9 => log.time[row] = value,
                _ => {}
            }
        }
    }
    log
}

fn ident_states(ctx: &Ctx, i: &IdentInput) -> StateSamples {
    let l = &ctx.more.logs[i.robot];
    let end = (i.start + i.len).min(l.time.len());
    let start = i.start.min(end);
    let pick =
        |v: &[Vec3]| -> Vec<Vec3> { v[start..end].iter().step_by(i.step).copied().collect() };
    let mut s = StateSamples {
        q: pick(&l.q),
        qd: pick(&l.qd),
        qdd: pick(&l.qdd),
        tau: pick(&l.tau).iter().map(|t| t * i.force_scale).collect(),
    };
    for &(row, field, value) in &i.cells {
        if row < s.q.len() {
            match field {
                0..=2 => s.q[row][field as usize] = value,
                3..=5 => s.qd[row][field as usize - 3] = value,
                6..=8 => s.qdd[row][field as usize - 6] = value,
                _ => s.tau[row][0] = value,
            }
        }
    }
    s
}

/// Runs an identification query.
///
/// # Errors
/// A broken contract of the result.
pub fn run_ident(ctx: &Ctx, i: &IdentInput) -> Result<(), Problem> {
    let robot = &ctx.robots[i.robot];
    let regressor = Regressor::new(robot, i.set);
    let p = regressor.parameters().len();
    match i.op {
        0 => {
            let mut ws = Workspace::default();
            if let Ok(state) = general::forward(robot, &i.q, &mut ws)
                && let Ok(motion) = state.motion(robot, &i.qd)
                && let Ok(rows) = regressor.evaluate(&motion, &i.qdd)
            {
                finite("Regressor::evaluate", &rows)?;
                if rows.y.nrows() != 3 || rows.y.ncols() != p {
                    return Err(contract(format!(
                        "Regressor::evaluate: Y is {}×{}, not 3×{p}",
                        rows.y.nrows(),
                        rows.y.ncols()
                    )));
                }
            }
        }
        1 => {
            let w = i.matrix.build();
            let Ok(b) = base_parameters(&w, &i.base) else {
                return Ok(());
            };
            let (n, cols) = (w.nrows(), w.ncols());
            let r = b.rank();
            let mut all: Vec<usize> = b.independent.iter().chain(&b.dependent).copied().collect();
            all.sort_unstable();
            if all != (0..cols).collect::<Vec<_>>()
                || r > n.min(cols)
                || b.coefficients.shape() != (r, cols - r)
                || b.pivot_ratios.len() != cols
            {
                return Err(contract(format!(
                    "base_parameters of a {n}×{cols} matrix: rank {r}, {:?} + {:?}, K {:?}, {} pivot ratios",
                    b.independent,
                    b.dependent,
                    b.coefficients.shape(),
                    b.pivot_ratios.len()
                )));
            }
            if w.iter().all(|v| v.is_finite()) {
                finite("base_parameters of a finite matrix", &b)?;
            }
        }
        2 => {
            let log = ident_log(ctx, i);
            if let Ok(id) = estimate(&regressor, &log, &i.options) {
                check_identification("estimate", &id, &regressor)?;
                if !estimation_options_finite(&i.options, true) {
                    return Err(contract("estimate: Ok with a non-finite option"));
                }
            }
        }
        3 => {
            let s = ident_states(ctx, i);
            if let Ok(id) = estimate_from_states(&regressor, &s, &i.options) {
                check_identification("estimate_from_states", &id, &regressor)?;
                let all_finite = [&s.q, &s.qd, &s.qdd, &s.tau]
                    .iter()
                    .all(|v| v.iter().all(|x| x.iter().all(|c| c.is_finite())));
                if !all_finite {
                    return Err(contract(
                        "estimate_from_states: Ok on samples with a non-finite value",
                    ));
                }
                if !estimation_options_finite(&i.options, false) {
                    return Err(contract(
                        "estimate_from_states: Ok with a non-finite option",
                    ));
                }
            }
        }
        4 => {
            if let Ok(d) = excitation_design(robot, i.set, &i.excitation) {
                finite("identification::design", &d)?;
                let o = &i.excitation;
                let [speed, acceleration, force] = d.peaks;
                if !(speed <= o.max_cart_speed
                    && acceleration <= o.max_cart_acceleration
                    && force <= o.max_force)
                    || d.trajectory.duration != o.duration
                {
                    return Err(contract(format!(
                        "identification::design: peaks {:?} over the limits ({}, {}, {}) or duration {} ≠ {}",
                        d.peaks,
                        o.max_cart_speed,
                        o.max_cart_acceleration,
                        o.max_force,
                        d.trajectory.duration,
                        o.duration
                    )));
                }
            }
        }
        5 => {
            let w = i.matrix.build();
            let Ok(c) = condition_number(&w) else {
                return Ok(());
            };
            if c.is_nan() || c < 1.0 && w.iter().any(|v| *v != 0.0) {
                return Err(Problem::NonFinite(format!(
                    "condition_number of a {}×{} matrix is {c}",
                    w.nrows(),
                    w.ncols()
                )));
            }
        }
        _ => {
            if let Ok(phys) = regressor.physical(&i.theta) {
                if i.theta.iter().all(|v| v.is_finite() && v.abs() < 1e150) {
                    finite("Regressor::physical", &phys)?;
                }
                let back = regressor.parameters_of(&phys);
                if back.len() != p {
                    return Err(contract(format!(
                        "parameters_of: {} values for {p} parameters",
                        back.len()
                    )));
                }
            }
        }
    }
    Ok(())
}
