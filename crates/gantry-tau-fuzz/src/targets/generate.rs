//! The generation of an input from the RNG ([`generate`]).

use super::cases::Case;
use super::corpus::{CSV_DICT, ROBOT_DICT};
use super::ctx::{Ctx, random_q};
use super::input::{CalInput, DynInput, Input, KinInput, SimInput};
use crate::mutate::{TextMutation, extreme, mutate_text, near, spoil};
use gantry_tau::ModelKind;
use gantry_tau::math::Vec3;
use rand::Rng;
use rand::SeedableRng;
use rand::rngs::StdRng;

/// The input of execution `index` of `target` under `seed`, with the enabled cases.
pub fn generate(
    ctx: &Ctx,
    enabled: &[&'static Case],
    seed: u64,
    index: u64,
) -> (&'static str, Input) {
    // splitmix-style mixing: executions are independent and replayable one by one.
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    let mut rng = StdRng::seed_from_u64(z ^ (z >> 31));
    let case = enabled[rng.random_range(0..enabled.len())];
    (case.name, (case.generate)(ctx, &mut rng))
}

pub(super) fn robot_input(ctx: &Ctx, rng: &mut StdRng, how: TextMutation) -> Input {
    let (seed, text) = &ctx.robot_seeds[rng.random_range(0..ctx.robot_seeds.len())];
    Input::Robot {
        seed: seed.clone(),
        text: mutate_text(rng, text, how, &ROBOT_DICT, 6),
    }
}

pub(super) fn csv_input(ctx: &Ctx, rng: &mut StdRng, how: TextMutation, calibrate: bool) -> Input {
    let (seed, text) = &ctx.csv_seeds[rng.random_range(0..ctx.csv_seeds.len())];
    Input::Csv {
        seed: seed.clone(),
        text: mutate_text(rng, text, how, &CSV_DICT, 6),
        calibrate,
    }
}

pub(super) fn kin_input(ctx: &Ctx, rng: &mut StdRng, op: u8, extreme_values: bool) -> Input {
    let robot = rng.random_range(0..ctx.robots.len());
    let r = &ctx.robots[robot];
    let p = if extreme_values { 0.4 } else { 0.0 };
    let tcp = {
        let v = near(rng, &ctx.centres[robot], 0.8);
        spoil(rng, v, p)
    };
    let q = {
        let v = random_q(rng, r);
        spoil(rng, v, p)
    };
    let (a, b) = match op {
        0 | 3 => (tcp, q),
        4 => (tcp, q),
        _ => (q, tcp),
    };
    let rotation = {
        let v = near(rng, &Vec3::zeros(), 0.1);
        spoil(rng, v, p)
    };
    Input::Kinematics(KinInput {
        robot,
        op,
        layout: rng.random_range(0..2),
        kind: ModelKind::ALL[rng.random_range(0..3)],
        a,
        b,
        rotation,
        tolerance: if extreme_values { extreme(rng) } else { 1e-6 },
        warm: rng
            .random_bool(0.5)
            .then(|| near(rng, &ctx.centres[robot], 0.3)),
    })
}

pub(super) fn dyn_input(ctx: &Ctx, rng: &mut StdRng, forward: bool, extreme_values: bool) -> Input {
    let robot = rng.random_range(0..ctx.robots.len());
    let p = if extreme_values { 0.3 } else { 0.0 };
    let q = {
        let v = random_q(rng, &ctx.robots[robot]);
        spoil(rng, v, p)
    };
    let qd = {
        let v = near(rng, &Vec3::zeros(), 2.0);
        spoil(rng, v, p)
    };
    let scale = if forward { 2000.0 } else { 20.0 };
    let x = {
        let v = near(rng, &Vec3::zeros(), scale);
        spoil(rng, v, p)
    };
    Input::Dynamics(DynInput {
        robot,
        kind: ModelKind::ALL[rng.random_range(0..3)],
        forward,
        q,
        qd,
        x,
    })
}

/// `mode`: 0 clean data, 1 extreme cells, 2 one blundered row, 3 degenerate data.
pub(super) fn cal_input(ctx: &Ctx, rng: &mut StdRng, op: u8, mode: u8) -> Input {
    let robot = rng.random_range(0..ctx.robots.len());
    let poses = rng.random_range(8..=40);
    let op = if op == 3 { rng.random_range(0..3) } else { op };
    let mut cells = Vec::new();
    match mode {
        1 => {
            for _ in 0..rng.random_range(1..=3) {
                cells.push((
                    rng.random_range(0..poses),
                    rng.random_range(0..7u8),
                    extreme(rng),
                ));
            }
        }
        2 => {
            // A plausible blunder: a cart position past the stroke or a TCP off by metres.
            let field = rng.random_range(0..7u8);
            let value = match field {
                0..=2 => rng.random_range(-5.0..5.0),
                3..=5 => rng.random_range(-5.0..5.0),
                _ => 10f64.powi(rng.random_range(-12..12)),
            };
            cells.push((rng.random_range(0..poses), field, value));
        }
        _ => {}
    }
    let c = ctx.chains[robot][1].chains()[0].c;
    Input::Calibration(CalInput {
        robot,
        op,
        poses,
        data_seed: rng.random(),
        noise: if mode == 1 && rng.random_bool(0.2) {
            extreme(rng).abs()
        } else {
            10f64.powf(rng.random_range(-7.0..-3.0))
        },
        cells,
        degenerate: if mode == 3 {
            rng.random_range(1..=2)
        } else {
            0
        },
        fixed_scale: rng.random_bool(0.3),
        register: rng.random_bool(0.7),
        max_iterations: rng.random_range(1..=30),
        direction: if mode == 1 { spoil(rng, c, 0.5) } else { c },
    })
}

/// `mode`: 0 plausible options, 1 extreme option values (bounded work), 2 extreme amounts of
/// work (duration, control rate, substeps).
pub(super) fn sim_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> Input {
    let x = |rng: &mut StdRng, plausible: f64| {
        if mode == 1 && rng.random_bool(0.25) {
            extreme(rng)
        } else {
            plausible
        }
    };
    let duration = rng.random_range(0.005..0.05);
    let control_rate = rng.random_range(200.0..2000.0);
    let substeps = rng.random_range(1..=6);
    let gains = [
        {
            let v = rng.random_range(0.5..2.0);
            x(rng, v)
        },
        {
            let v = rng.random_range(0.5..2.0);
            x(rng, v)
        },
        {
            let v = rng.random_range(0.5..2.0);
            x(rng, v)
        },
    ];
    let mut input = SimInput {
        plant: rng.random_range(0..ctx.robots.len()),
        feedforward: rng.random_range(0..4),
        duration,
        control_rate,
        substeps,
        gains,
        viscous: {
            let v = rng.random_range(0.0..50.0);
            x(rng, v)
        },
        coulomb: {
            let v = rng.random_range(0.0..20.0);
            x(rng, v)
        },
        settling_time: {
            let v = rng.random_range(0.0..0.05);
            x(rng, v)
        },
        offset: {
            let v = near(rng, &Vec3::zeros(), 1e-3);
            spoil(rng, v, if mode == 1 { 0.2 } else { 0.0 })
        },
        force_limit: x(rng, 3000.0),
        step: {
            let v = near(rng, &Vec3::zeros(), 0.05);
            spoil(rng, v, if mode == 1 { 0.2 } else { 0.0 })
        },
    };
    if mode == 2 {
        match rng.random_range(0..3u8) {
            0 => input.duration = extreme(rng),
            1 => input.control_rate = extreme(rng),
            _ => input.substeps = 10usize.pow(rng.random_range(3..=9)),
        }
    }
    Input::Simulation(input)
}
