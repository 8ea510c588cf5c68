//! The inputs of the identification target ([`IdentInput`]).

use super::data::LOG_SAMPLES;
use super::maybe;
use super::pose_design::MatrixSpec;
use crate::mutate::{extreme, near, spoil};
use crate::targets::{Ctx, random_q};
use gantry_tau::identification::{
    BaseOptions, Consistency, DesignOptions as ExcitationOptions, EstimationOptions, FilterOptions,
    LinkMasses, ParameterSet, Regressor,
};
use gantry_tau::math::Vec3;
use rand::Rng;
use rand::rngs::StdRng;

/// An identification query.
#[derive(Clone, Debug)]
pub struct IdentInput {
    /// 0 regressor, 1 base parameters, 2 estimate, 3 estimate from states, 4 excitation design,
    /// 5 condition number, 6 physical parameters of θ.
    pub(super) op: u8,
    pub(super) robot: usize,
    pub(super) set: ParameterSet,
    /// The state of the regressor query.
    pub(super) q: Vec3,
    pub(super) qd: Vec3,
    pub(super) qdd: Vec3,
    pub(super) matrix: MatrixSpec,
    pub(super) base: BaseOptions,
    /// Log rows `[start, start + len)`, every `step`-th.
    pub(super) start: usize,
    pub(super) len: usize,
    pub(super) step: usize,
    /// Time axis scaled by this (the sample period becomes `scale / 500` s).
    pub(super) time_scale: f64,
    /// `(row, field, value)`: 0–2 q, 3–5 τ (or q̇ for states), 6–8 q̈ (states), 9 t.
    pub(super) cells: Vec<(usize, u8, f64)>,
    /// Forces scaled by this.
    pub(super) force_scale: f64,
    pub(super) options: EstimationOptions,
    pub(super) excitation: ExcitationOptions,
    pub(super) theta: Vec<f64>,
}

/// `mode`: 0 plausible, 1 extreme values, 2 extreme options, 3 (condition number, excitation)
/// non-finite input or unbounded work — the known hangs and aborts, a case of its own
/// so that it can be skipped.
pub fn ident_input(ctx: &Ctx, rng: &mut StdRng, op: u8, mode: u8) -> IdentInput {
    let robot = rng.random_range(0..ctx.robots.len());
    let r = &ctx.robots[robot];
    let x = mode == 1;
    let o = mode == 2;
    let set = ParameterSet {
        links: if rng.random_bool(0.3) {
            LinkMasses::PerLink
        } else {
            LinkMasses::PerCluster
        },
        plate_inertia: rng.random_bool(0.3),
        friction: rng.random_bool(0.7),
        offset: rng.random_bool(0.7),
    };
    let q = {
        let v = random_q(rng, r);
        spoil(rng, v, if x { 0.3 } else { 0.0 })
    };
    let qd = {
        let v = near(rng, &Vec3::zeros(), 1.0);
        spoil(rng, v, if x { 0.3 } else { 0.0 })
    };
    let qdd = {
        let v = near(rng, &Vec3::zeros(), 10.0);
        spoil(rng, v, if x { 0.3 } else { 0.0 })
    };
    let (rows, cols) = (rng.random_range(0..=120), rng.random_range(0..=12));
    let mut matrix = MatrixSpec::generate(rng, rows, cols, x || mode == 3);
    if mode == 3 && op == 5 {
        // One non-finite entry.
        let v = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN][rng.random_range(0..3)];
        matrix.rows = matrix.rows.max(1);
        matrix.cols = matrix.cols.max(1);
        matrix.cells = vec![(
            rng.random_range(0..matrix.rows),
            rng.random_range(0..matrix.cols),
            v,
        )];
    } else if mode != 3 {
        matrix.cells.retain(|c| c.2.is_finite());
        matrix.scales.iter_mut().for_each(|s| {
            if !s.is_finite() {
                *s = 1.0;
            }
        });
    }
    let base = BaseOptions {
        rank_tolerance: if x || o {
            maybe(rng, 1e-3, 0.5)
        } else {
            10f64.powi(rng.random_range(-8..=-1))
        },
    };
    let len = if op == 3 {
        rng.random_range(0..=80)
    } else {
        rng.random_range(0..=LOG_SAMPLES)
    };
    let start = rng.random_range(0..=LOG_SAMPLES - len);
    let step = if op == 3 { rng.random_range(1..=10) } else { 1 };
    let mut cells = Vec::new();
    if x {
        for _ in 0..rng.random_range(1..=3) {
            cells.push((
                rng.random_range(0..len.max(1)),
                rng.random_range(0..10u8),
                extreme(rng),
            ));
        }
    }
    let time_scale = if x && rng.random_bool(0.3) {
        extreme(rng)
    } else {
        1.0
    };
    let force_scale = if x && rng.random_bool(0.3) {
        extreme(rng)
    } else {
        1.0
    };
    let pick = |rng: &mut StdRng, v: f64| if o { maybe(rng, v, 0.25) } else { v };
    let filter = FilterOptions {
        position_cutoff: {
            let v = rng.random_range(20.0..120.0);
            pick(rng, v)
        },
        parallel_cutoff: {
            let v = rng.random_range(2.0..15.0);
            pick(rng, v)
        },
        order: if o && rng.random_bool(0.25) {
            [0, 1, 3, 17, 1000, usize::MAX][rng.random_range(0..6)]
        } else {
            [2, 4, 6][rng.random_range(0..3)]
        },
        trim: {
            let v = rng.random_range(0.0..0.3);
            pick(rng, v)
        },
        decimation: if o && rng.random_bool(0.25) {
            [usize::MAX, usize::MAX / 2, 1 << 40][rng.random_range(0..3)]
        } else {
            rng.random_range(0..=4)
        },
        regressor_stride: if o && rng.random_bool(0.25) {
            [usize::MAX, usize::MAX / 3, 1 << 40][rng.random_range(0..3)]
        } else {
            rng.random_range(0..=3)
        },
    };
    let options = EstimationOptions {
        filter,
        zoh_correction: rng.random_bool(0.5),
        force_noise: rng.random_bool(0.4).then(|| {
            std::array::from_fn(|_| {
                let v = rng.random_range(0.1..10.0);
                pick(rng, v)
            })
        }),
        base,
        consistency: rng.random_bool(0.3).then(|| Consistency {
            min_mass: {
                let v = rng.random_range(0.0..0.5);
                pick(rng, v)
            },
            max_com: {
                let v = rng.random_range(0.05..0.5);
                pick(rng, v)
            },
            nonnegative_friction: rng.random_bool(0.7),
        }),
    };
    let de = ExcitationOptions::default();
    let base_frequency = if o {
        maybe(rng, 0.5, 0.2)
    } else {
        rng.random_range(0.2..2.0)
    };
    let periods = if mode == 3 {
        10f64.powf(rng.random_range(8.0..300.0))
    } else {
        rng.random_range(0.5..3.0)
    };
    let duration = if mode == 3 && rng.random_bool(0.3) {
        extreme(rng).abs()
    } else if base_frequency.is_finite() && base_frequency > 0.0 {
        periods / base_frequency
    } else {
        periods
    };
    let excitation = ExcitationOptions {
        centre: ctx.centres[robot] + near(rng, &Vec3::zeros(), 0.05),
        base_frequency,
        harmonics: if o && rng.random_bool(0.2) {
            [0, 51, usize::MAX][rng.random_range(0..3)]
        } else {
            rng.random_range(1..=4)
        },
        max_amplitude: {
            let v = Vec3::from_fn(|_, _| rng.random_range(0.01..0.1));
            spoil(rng, v, if o { 0.1 } else { 0.0 })
        },
        duration,
        ramp: {
            let v = rng.random_range(0.0..0.5) * duration.min(1e3);
            pick(rng, v)
        },
        max_cart_speed: pick(rng, de.max_cart_speed),
        max_cart_acceleration: pick(rng, de.max_cart_acceleration),
        max_force: pick(rng, de.max_force),
        samples_per_period: if o && rng.random_bool(0.2) {
            [0, 9, 10][rng.random_range(0..3)]
        } else {
            rng.random_range(10..=30)
        },
        candidates: rng.random_range(0..=2),
        iterations: rng.random_range(0..=3),
        seed: rng.random(),
        ..de
    };
    let p = Regressor::new(r, set).parameters().len();
    let theta_len = if rng.random_bool(0.8) {
        p
    } else {
        rng.random_range(0..=40)
    };
    let theta = (0..theta_len)
        .map(|_| {
            let v = rng.random_range(-5.0..20.0);
            maybe(rng, v, if x { 0.2 } else { 0.0 })
        })
        .collect();
    IdentInput {
        op,
        robot,
        set,
        q,
        qd,
        qdd,
        matrix,
        base,
        start,
        len,
        step,
        time_scale,
        cells,
        force_scale,
        options,
        excitation,
        theta,
    }
}
