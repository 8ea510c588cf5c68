//! The per-chain calibration target.

use super::ctx::{Ctx, random_q};
use super::input::CalInput;
use super::{Problem, finite};
use crate::mutate::near;
use gantry_tau::calibration::{
    CalibrationOptions, LmOptions, Measurement, ParallelDirection, ScaleMode, calibrate_explicit,
    calibrate_nonparallel, calibrate_parallel,
};
use gantry_tau::kinematics::chain;
use gantry_tau::math::Vec3;
use rand::SeedableRng;
use rand::rngs::StdRng;

fn cal_data(ctx: &Ctx, c: &CalInput) -> Vec<Measurement> {
    let robot = &ctx.robots[c.robot];
    let model = &ctx.chains[c.robot][1];
    let mut rng = StdRng::seed_from_u64(c.data_seed);
    let mut data = Vec::with_capacity(c.poses);
    let first = random_q(&mut rng, robot);
    // Bounded: degenerate poses may be unreachable (then the set is short or empty).
    for _ in 0..20 * c.poses {
        if data.len() == c.poses {
            break;
        }
        let mut q = random_q(&mut rng, robot);
        match c.degenerate {
            1 => q = first,
            2 => {
                q.y = first.y;
                q.z = first.z;
            }
            _ => {}
        }
        if let Ok(x) = chain::forward(model, &q) {
            let noise = near(&mut rng, &Vec3::zeros(), 1.0) * c.noise;
            data.push(Measurement::new(q, x + noise));
        }
    }
    for &(row, field, value) in &c.cells {
        if let Some(m) = data.get_mut(row) {
            match field {
                0..=2 => m.q[field as usize] = value,
                3..=5 => m.tcp[field as usize - 3] = value,
                _ => m.weight = value,
            }
        }
    }
    data
}

pub(super) fn run_calibration(ctx: &Ctx, c: &CalInput) -> Result<(), Problem> {
    let data = cal_data(ctx, c);
    let nominal = &ctx.chains[c.robot][1];
    let options = CalibrationOptions {
        lm: LmOptions {
            max_iterations: c.max_iterations,
            ..LmOptions::default()
        },
        scale: if c.fixed_scale {
            ScaleMode::Fixed
        } else {
            ScaleMode::Free
        },
        register: c.register,
        ..CalibrationOptions::default()
    };
    match c.op {
        0 => {
            if let Ok(fit) = calibrate_nonparallel(&data, nominal, &options) {
                finite("calibrate_nonparallel", &fit)?;
            }
        }
        1 => {
            let direction = if c.fixed_scale {
                ParallelDirection::Given(c.direction)
            } else {
                ParallelDirection::Fit
            };
            if let Ok(fit) = calibrate_parallel(&data, nominal, direction, &options) {
                finite("calibrate_parallel", &fit)?;
            }
        }
        _ => {
            let initial = calibrate_nonparallel(&data, nominal, &options)
                .map_or_else(|_| nominal.clone(), |f| f.model);
            if let Ok(ex) = calibrate_explicit(&data, &initial, &options.lm) {
                finite("calibrate_explicit", &ex)?;
            }
        }
    }
    Ok(())
}
