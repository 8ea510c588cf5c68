//! The general-calibration target.

use super::{contract, maybe};
use crate::mutate::extreme;
use crate::targets::{Ctx, Problem, finite};
use gantry_tau::calibration::{
    CalibrationOptions, GeneralFitMode, GeneralOptions, GuardCheck, LmOptions, Measurement,
    OutlierOptions, OutlierPolicy, PriorSigmas, calibrate_general,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::Robot;
use rand::Rng;
use rand::rngs::StdRng;

/// A general calibration on a subset of a robot's campaign, possibly corrupted.
#[derive(Clone, Debug)]
pub struct GenCalInput {
    robot: usize,
    /// Campaign rows, in order (duplicates possible).
    rows: Vec<usize>,
    /// Drop the orientation of every row (0: keep all; 1: drop all; 2: drop every other).
    drop_orientation: u8,
    /// `(row, field, value)`: 0–2 q, 3–5 TCP, 6 weight, 7–9 orientation.
    cells: Vec<(usize, u8, f64)>,
    /// A row whose orientation is set to zero.
    zero_orientation: Option<usize>,
    options: GeneralOptions,
}

/// `mode`: 0 clean, 1 extreme options, 2 extreme priors, 3 extreme outlier options, 4 extreme
/// cells, 5 degenerate poses.
pub fn gen_cal_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> GenCalInput {
    let candidates: Vec<usize> = (0..ctx.more.campaigns.len())
        .filter(|&k| ctx.more.campaigns[k].len() >= 30)
        .collect();
    let robot = candidates[rng.random_range(0..candidates.len())];
    let available = ctx.more.campaigns[robot].len();
    let n = rng.random_range(30..=70.min(available));
    let rows: Vec<usize> = if mode == 5 {
        // Few distinct poses, repeated.
        let distinct = rng.random_range(1..=6);
        let base: Vec<usize> = (0..distinct)
            .map(|_| rng.random_range(0..available))
            .collect();
        (0..n).map(|k| base[k % distinct]).collect()
    } else {
        let start = rng.random_range(0..=available - n);
        (start..start + n).collect()
    };
    let mut cells = Vec::new();
    if mode == 4 {
        for _ in 0..rng.random_range(1..=3) {
            cells.push((
                rng.random_range(0..n),
                rng.random_range(0..10u8),
                extreme(rng),
            ));
        }
    }
    let zero_orientation = (mode == 4 && rng.random_bool(0.3)).then(|| rng.random_range(0..n));
    let d = GeneralOptions::default();
    let p = match mode {
        1..=3 => 0.3,
        _ => 0.0,
    };
    let mut options = GeneralOptions {
        lm: LmOptions {
            max_iterations: rng.random_range(1..=12),
            ..d.lm
        },
        per_chain: CalibrationOptions {
            lm: LmOptions {
                max_iterations: rng.random_range(3..=20),
                ..d.per_chain.lm
            },
            enforce_guard: rng.random_bool(0.3),
            ..d.per_chain
        },
        orientation: rng.random_bool(0.7),
        mode: if rng.random_bool(0.3) {
            GeneralFitMode::Subspace
        } else {
            GeneralFitMode::Prior {
                factor: 10f64.powi(rng.random_range(0..=3)),
            }
        },
        ..d
    };
    if mode == 1 {
        options.rank_tolerance = maybe(rng, options.rank_tolerance, p);
        options.position_sigma_m = maybe(rng, options.position_sigma_m, p);
        options.orientation_sigma_rad = maybe(rng, options.orientation_sigma_rad, p);
        if let GeneralFitMode::Prior { factor } = &mut options.mode {
            *factor = maybe(rng, *factor, p);
        }
    }
    if mode == 2 {
        let s = &mut options.priors;
        for v in [
            &mut s.length_m,
            &mut s.cart_joint_m,
            &mut s.plate_joint_m,
            &mut s.track_origin_m,
            &mut s.track_angle_rad,
            &mut s.track_scale,
            &mut s.encoder_zero_m,
            &mut s.frame_translation_m,
            &mut s.frame_rotation_rad,
        ] {
            *v = maybe(rng, *v, p);
        }
        if rng.random_bool(0.2) {
            // Every σ tiny: nothing identifiable at the start.
            let tiny = f64::from_bits(rng.random_range(1..1u64 << 52));
            options.priors = PriorSigmas {
                length_m: tiny,
                cart_joint_m: tiny,
                plate_joint_m: tiny,
                track_origin_m: tiny,
                track_angle_rad: tiny,
                track_scale: tiny,
                encoder_zero_m: tiny,
                frame_translation_m: tiny,
                frame_rotation_rad: tiny,
            };
        }
    }
    if mode == 3 {
        let o = &mut options.per_chain.outliers;
        *o = OutlierOptions {
            policy: [
                OutlierPolicy::Reject,
                OutlierPolicy::Report,
                OutlierPolicy::Keep,
            ][rng.random_range(0..3)],
            threshold: maybe(rng, o.threshold, p),
            min_sigma: maybe(rng, o.min_sigma, p),
            max_rounds: if rng.random_bool(p) {
                [0, 1, usize::MAX][rng.random_range(0..3)]
            } else {
                o.max_rounds
            },
            max_fraction: maybe(rng, o.max_fraction, p),
        };
    }
    GenCalInput {
        robot,
        rows,
        drop_orientation: rng.random_range(0..3),
        cells,
        zero_orientation,
        options,
    }
}

fn gen_cal_data(ctx: &Ctx, c: &GenCalInput) -> Vec<Measurement> {
    let campaign = &ctx.more.campaigns[c.robot];
    let mut data: Vec<Measurement> = c.rows.iter().map(|&k| campaign[k]).collect();
    for (k, m) in data.iter_mut().enumerate() {
        if c.drop_orientation == 1 || (c.drop_orientation == 2 && k % 2 == 1) {
            m.orientation = None;
        }
    }
    if let Some(m) = c.zero_orientation.and_then(|k| data.get_mut(k)) {
        m.orientation = Some(Vec3::zeros());
    }
    for &(row, field, value) in &c.cells {
        if let Some(m) = data.get_mut(row) {
            match field {
                0..=2 => m.q[field as usize] = value,
                3..=5 => m.tcp[field as usize - 3] = value,
                6 => m.weight = value,
                _ => {
                    let mut o = m.orientation.unwrap_or_else(Vec3::zeros);
                    o[field as usize - 7] = value;
                    m.orientation = Some(o);
                }
            }
        }
    }
    data
}

/// Whether every number of the options is finite (a non-finite option must be refused).
fn options_finite(o: &GeneralOptions) -> bool {
    let s = &o.priors;
    let factor = match o.mode {
        GeneralFitMode::Prior { factor } => factor,
        GeneralFitMode::Subspace => 1.0,
    };
    [
        o.rank_tolerance,
        o.position_sigma_m,
        o.orientation_sigma_rad,
        factor,
        s.length_m,
        s.cart_joint_m,
        s.plate_joint_m,
        s.track_origin_m,
        s.track_angle_rad,
        s.track_scale,
        s.encoder_zero_m,
        s.frame_translation_m,
        s.frame_rotation_rad,
        o.per_chain.outliers.threshold,
        o.per_chain.outliers.min_sigma,
        o.per_chain.outliers.max_fraction,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// Runs a general calibration.
///
/// # Errors
/// A non-finite number in the result, an `Ok` on non-finite data or options, or a calibrated
/// robot that does not reload.
pub fn run_gen_cal(ctx: &Ctx, c: &GenCalInput) -> Result<(), Problem> {
    let data = gen_cal_data(ctx, c);
    let Ok(cal) = calibrate_general(&data, &ctx.robots[c.robot], &c.options) else {
        return Ok(());
    };
    // A failed check of the guard (not enforced) reports its value: a condition number or a σ,
    // +inf when singular or unidentifiable.
    let mut checked = cal.clone();
    let inf = |check: GuardCheck, v: &mut f64| {
        if check != GuardCheck::Plausibility && *v == f64::INFINITY {
            *v = f64::MAX;
        }
    };
    for g in &mut checked.report.guard {
        inf(g.check, &mut g.value);
    }
    for g in &mut checked.start.report.guard {
        inf(g.check, &mut g.value);
    }
    finite("calibrate_general", &checked)?;
    let bad_row = data.iter().position(|m| {
        !(m.q.iter().chain(m.tcp.iter()).all(|v| v.is_finite())
            && m.weight.is_finite()
            && (!c.options.orientation
                || m.orientation
                    .is_none_or(|o| o.iter().all(|v| v.is_finite()))))
    });
    if let Some(k) = bad_row
        && !cal.report.outliers.outliers.iter().any(|o| o.index == k)
    {
        return Err(contract(format!(
            "calibrate_general: Ok although row {k} holds a non-finite number and is not reported as an outlier"
        )));
    }
    if !options_finite(&c.options) {
        return Err(contract(
            "calibrate_general: Ok with a non-finite option".to_owned(),
        ));
    }
    if let Err(e) = Robot::from_toml_str(&cal.robot.to_toml_string()) {
        return Err(Problem::RoundTrip(format!(
            "the calibrated robot's TOML does not reload: {e}"
        )));
    }
    Ok(())
}
