//! The time-optimal planner target ([`gantry_tau::api::plan::plan`]).
//!
//! Inputs: odd paths (helices of any radius, pitch and turns, lines of zero or huge length or
//! far outside the workspace, segment lists with odd arcs and gaps, polylines with duplicate,
//! collinear and reversed points and any blend tolerance, cart-space waypoints, and mutated
//! G-code from `docs/examples/pocket.nc` and a few small programs), odd limits (tiny, huge,
//! zero, negative, non-finite velocity, acceleration, force and TCP speed, force margins outside
//! (0, 1], friction with and without a `[friction]` section), odd options (grid, rate, rounds),
//! on every sample robot.
//!
//! Contract of an `Ok`: a finite duration > 0; samples from t = 0 to the duration, strictly
//! increasing in t and non-decreasing in s, ending at the path's length; every number finite;
//! every limit of `result.limits` held on every sample to 1 + 1e-6 (|q̇|, |q̈|, |τ|, and the
//! TCP speed under `tcp_speed` and the G-code feeds); the reported worst ratios within the
//! same; finite nodes. (Not checked: a node's ṡ under the maximum-velocity curve of
//! `phase.csv`, which can read 0 or below it, e.g. at velocity limits of 10⁻⁸ m/s.) An `Ok`
//! of a request with an invalid limit or option is a broken contract. An `Err`'s message is one
//! non-empty line.
//!
//! Work: the planner's cost is about (grid nodes + samples) per round, and the samples are the
//! duration × the control rate, which nothing bounds before planning (tiny limits make a path
//! take years). So every valid request is first planned at [`PROBE_RATE`] (two samples: the
//! cost of the grid alone), and run at its own rate only when (nodes + [`GROWTH`] × the probe's
//! duration × rate) × (rounds + 1) fits [`Ctx::plan_budget`]; the others are counted in the
//! summary as not run at the control rate, as are those whose probe fails.

use super::contract;
use crate::mutate::{TextMutation, extreme, mutate_text, near};
use crate::targets::{Ctx, Problem, finite, random_q};
use gantry_tau::api::plan::{LimitOptions, PathSpec, PlanRequest, Planned, plan};
use gantry_tau::api::simulate::PerCart;
use gantry_tau::math::Vec3;
use gantry_tau::motion::PlanOptions;
use gantry_tau::motion::blend::blend_moves;
use gantry_tau::motion::gcode::{GcodeOptions, parse as parse_gcode};
use gantry_tau::motion::path::{Segment, TcpPath};
use gantry_tau::motion::plan::MAX_GRID;
use gantry_tau::robot::{FrictionParams, Robot};
use rand::Rng;
use rand::rngs::StdRng;
use std::f64::consts::TAU;
use std::sync::atomic::Ordering;

/// The control rate of the probe, Hz: two samples (t = 0 and the end) for any duration under
/// 10²⁹⁰ s, and a duration × rate far below 2⁶⁴ for any finite duration (see
/// [`plan_input`]'s `plan.sample_count_overflow`).
pub const PROBE_RATE: f64 = 1e-290;

/// How much longer than the probe's duration a plan at its own rate may take (its rounds
/// tighten the limits where the samples exceed them).
pub const GROWTH: f64 = 2.0;

/// Most samples of a plan the fuzzer runs.
pub const MAX_FUZZ_SAMPLES: f64 = 200_000.0;

/// A sample over its limit by more than this fraction is a finding.
const LIMIT_TOLERANCE: f64 = 1e-6;

/// Seed programs of the G-code case.
const GCODE_SEEDS: [(&str, &str); 4] = [
    (
        "docs/examples/pocket.nc",
        include_str!("../../../../docs/examples/pocket.nc"),
    ),
    (
        "helix.nc",
        "G21 G90 G17\nG0 X0 Y0 Z0\nG1 X20 F1200\nG3 X20 Y0 I-20 J0 Z5\nG2 X-20 Y0 R20 Z10\nG0 Z20\nM30\n",
    ),
    (
        "inch-incremental.nc",
        "G20 G91 G91.1\nG1 X1 Y0 F100\nG1 X0 Y1\nG3 X-1 Y1 I-1 J0\nG1 X-1 Y-1 F40\nG0 X1\nM2\n",
    ),
    (
        "polyline.nc",
        "G21\nG1 X0 Y0 F3000\nG1 X100 Y0\nG1 X100 Y100\nG1 X0 Y100\nG1 X0 Y0\nG1 X100 Y100\n",
    ),
];

/// Words inserted into G-code.
const GCODE_DICT: [&str; 48] = [
    "G0 ",
    "G1 ",
    "G2 ",
    "G3 ",
    "G17 ",
    "G18 ",
    "G19 ",
    "G20 ",
    "G21 ",
    "G90 ",
    "G91 ",
    "G90.1 ",
    "G91.1 ",
    "G4 P1 ",
    "G64 P0.01 ",
    "G28 ",
    "G92 X0 ",
    "X1e9 ",
    "Y-1e9 ",
    "X999999999 ",
    "X1000000001 ",
    "Z1e300 ",
    "I0 ",
    "J0 ",
    "R0 ",
    "R-1 ",
    "R1e-9 ",
    "F0 ",
    "F-1 ",
    "F1e9 ",
    "F1e-9 ",
    "(",
    ")",
    ";",
    "%",
    "M30 ",
    "M2 ",
    "N5 ",
    "#1=2 ",
    "[",
    "X",
    "Y",
    "K1 ",
    "E3 ",
    "nan ",
    "X-0 ",
    "\n",
    "G2 X0 Y0 I0 J0 ",
];

/// A plan request.
#[derive(Clone, Debug)]
pub struct PlanInput {
    /// Index into the sample robots.
    robot: usize,
    /// A `[friction]` section given to the robot (`None`: the sample as it is).
    friction: Option<FrictionParams>,
    path: PathSpec,
    limits: LimitOptions,
    options: PlanOptions,
    /// Run at the rate without the probe (the duration is known to be huge).
    unprobed: bool,
}

/// A log-uniform value in `[10^lo, 10^hi]`.
fn decades(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    10f64.powf(rng.random_range(lo..=hi))
}

/// An odd value of a limit or option: tiny, huge, zero, negative, non-finite, or [`extreme`].
fn odd(rng: &mut StdRng) -> f64 {
    match rng.random_range(0..9u8) {
        0 => decades(rng, -12.0, -4.0),
        1 => decades(rng, 4.0, 12.0),
        2 => 0.0,
        3 => -0.0,
        4 => -decades(rng, -3.0, 3.0),
        5 => f64::NAN,
        6 => f64::INFINITY,
        7 => f64::NEG_INFINITY,
        _ => extreme(rng),
    }
}

/// `v`, or an [`odd`] value with probability `p`.
fn or_odd(rng: &mut StdRng, v: f64, p: f64) -> f64 {
    if rng.random_bool(p) { odd(rng) } else { v }
}

/// A length: mostly `typical`, sometimes tiny, zero, negative, huge or [`odd`].
fn length(rng: &mut StdRng, typical: (f64, f64)) -> f64 {
    match rng.random_range(0..40u8) {
        0 => decades(rng, -13.0, -6.0),
        1 => 0.0,
        2 => -rng.random_range(typical.0..=typical.1),
        3 => decades(rng, 1.0, 7.0),
        4 => odd(rng),
        _ => rng.random_range(typical.0..=typical.1),
    }
}

/// A point near `c` (within `spread`), sometimes far out of the workspace or [`odd`].
fn point(rng: &mut StdRng, c: &Vec3, spread: f64) -> [f64; 3] {
    let mut p = near(rng, c, spread);
    match rng.random_range(0..40u8) {
        0 => p[rng.random_range(0..3)] += decades(rng, 1.0, 9.0),
        1 => p[rng.random_range(0..3)] = odd(rng),
        _ => {}
    }
    p.into()
}

/// A blend tolerance: mostly 0.5 mm or 0, sometimes tiny, huge, negative or non-finite.
fn tolerance(rng: &mut StdRng) -> f64 {
    match rng.random_range(0..10u8) {
        0..=3 => 5e-4,
        4 => 0.0,
        5 => decades(rng, -15.0, -6.0),
        6 => decades(rng, -4.0, -1.0),
        7 => decades(rng, 0.0, 6.0),
        _ => odd(rng),
    }
}

/// A direction: a random unit-ish vector, sometimes zero, tiny, huge or non-finite.
fn axis(rng: &mut StdRng) -> [f64; 3] {
    let mut a = [0.0; 3];
    match rng.random_range(0..30u8) {
        0 => {}
        1 => a = [0.0, 0.0, decades(rng, -300.0, -100.0)],
        2 => a = [decades(rng, 100.0, 300.0), 0.0, 1.0],
        3 => a[rng.random_range(0..3)] = odd(rng),
        4..=9 => a[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 },
        _ => {
            for c in &mut a {
                *c = rng.random_range(-1.0..=1.0);
            }
        }
    }
    a
}

/// The end of an arc segment (as [`Segment::Arc`] defines it; `start` when degenerate).
fn arc_end(centre: [f64; 3], axis: [f64; 3], start: [f64; 3], sweep: f64, rise: f64) -> [f64; 3] {
    let a = Vec3::from(axis);
    let n = a.norm();
    if !(n > 0.0 && n.is_finite()) {
        return start;
    }
    let a = a / n;
    let arm = Vec3::from(start) - Vec3::from(centre);
    let h0 = arm.dot(&a);
    let radial = arm - a * h0;
    let r = radial.norm();
    if !(r > 0.0 && r.is_finite()) {
        return start;
    }
    let e1 = radial / r;
    let e2 = a.cross(&e1);
    let end = Vec3::from(centre) + a * h0 + (e1 * sweep.cos() + e2 * sweep.sin()) * r + a * rise;
    end.into()
}

fn helix_path(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PathSpec {
    let c = ctx.centres[robot];
    let radius = match rng.random_range(0..10u8) {
        0 => decades(rng, -12.0, -3.0),
        1 => length(rng, (0.01, 0.4)),
        _ => rng.random_range(0.01..=0.4),
    };
    let pitch = match rng.random_range(0..10u8) {
        0 => 0.0,
        1 => -rng.random_range(0.0..=0.3),
        2 => length(rng, (0.0, 0.3)),
        _ => rng.random_range(0.0..=0.3),
    };
    let turns = match rng.random_range(0..12u8) {
        0 => decades(rng, 1.0, 9.0),
        1 => decades(rng, -9.0, -1.0),
        2 => length(rng, (0.1, 5.0)),
        _ => rng.random_range(0.05..=5.0),
    };
    PathSpec::Helix {
        centre: point(rng, &c, 0.2),
        radius,
        pitch,
        turns,
    }
}

fn line_path(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PathSpec {
    let c = ctx.centres[robot];
    let from = point(rng, &c, 0.5);
    let mut to = from;
    let d = Vec3::from(axis(rng));
    let l = match rng.random_range(0..20u8) {
        0 => 0.0,
        1 => decades(rng, -13.0, -8.0),
        2 => decades(rng, 1.0, 7.0),
        _ => rng.random_range(0.001..=1.0),
    };
    for (k, t) in to.iter_mut().enumerate() {
        *t += d[k] * l;
    }
    PathSpec::Line { from, to }
}

fn segments_path(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PathSpec {
    let c = ctx.centres[robot];
    let mut p = point(rng, &c, 0.3);
    let mut segments = Vec::new();
    let count = if rng.random_bool(0.03) {
        0
    } else {
        rng.random_range(1..=8)
    };
    for _ in 0..count {
        let mut start = p;
        if rng.random_bool(0.04) {
            // A gap: below, near or far above the join tolerance.
            let g = [1e-10, 2e-9, 1e-6, 0.1][rng.random_range(0..4)];
            start[rng.random_range(0..3)] += g;
        }
        if rng.random_bool(0.4) {
            let mut to = start;
            let d = Vec3::from(axis(rng));
            let l = length(rng, (0.0, 0.4));
            for (k, t) in to.iter_mut().enumerate() {
                *t += d[k] * l;
            }
            segments.push(Segment::Line { from: start, to });
            p = to;
        } else {
            let r = length(rng, (0.005, 0.3));
            let dir = Vec3::from(axis(rng));
            let mut centre = start;
            for (k, t) in centre.iter_mut().enumerate() {
                *t += dir[k] * r;
            }
            let a = if rng.random_bool(0.1) {
                dir.into()
            } else {
                axis(rng)
            };
            let sweep = match rng.random_range(0..20u8) {
                0 => 0.0,
                1 => decades(rng, -12.0, -4.0),
                2 => rng.random_range(-1e6..=1e6),
                3 => odd(rng),
                4 => TAU * if rng.random_bool(0.5) { 1.0 } else { -1.0 },
                _ => rng.random_range(-TAU..=TAU),
            };
            let rise = match rng.random_range(0..4u8) {
                0 => length(rng, (0.0, 0.2)),
                1 => rng.random_range(-0.2..=0.2),
                _ => 0.0,
            };
            segments.push(Segment::Arc {
                centre,
                axis: a,
                start,
                sweep,
                rise,
            });
            p = arc_end(centre, a, start, sweep, rise);
        }
    }
    PathSpec::Segments { segments }
}

fn polyline_path(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PathSpec {
    let c = ctx.centres[robot];
    let mut points: Vec<[f64; 3]> = vec![point(rng, &c, 0.3)];
    let count = if rng.random_bool(0.03) {
        0
    } else {
        rng.random_range(1..=12)
    };
    for _ in 0..count {
        let last = points[points.len() - 1];
        let prev = points.len().checked_sub(2).map(|i| points[i]);
        let next = match (rng.random_range(0..30u8), prev) {
            (0, _) => last,
            (1, Some(b)) => {
                let k = rng.random_range(0.1..=1.5);
                std::array::from_fn(|i| last[i] + k * (last[i] - b[i]))
            }
            (2, Some(b)) => {
                let k = rng.random_range(0.1..=0.9);
                std::array::from_fn(|i| last[i] - k * (last[i] - b[i]))
            }
            (3, _) => {
                let mut p = last;
                p[rng.random_range(0..3)] += decades(rng, -13.0, -7.0);
                p
            }
            _ => point(rng, &Vec3::from(last), 0.25),
        };
        points.push(next);
    }
    PathSpec::Polyline {
        points,
        tolerance: tolerance(rng),
    }
}

fn joint_path(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PathSpec {
    let r = &ctx.robots[robot];
    let mut waypoints: Vec<[f64; 3]> = Vec::new();
    let count = if rng.random_bool(0.05) {
        rng.random_range(0..=1)
    } else {
        rng.random_range(2..=10)
    };
    for _ in 0..count {
        let last = waypoints.last().copied();
        let w = match (rng.random_range(0..30u8), last) {
            (0, Some(l)) => l,
            (1, Some(l)) => {
                let mut p = l;
                p[rng.random_range(0..3)] += decades(rng, -14.0, -8.0);
                p
            }
            (2, Some(l)) => {
                let mut p = l;
                p[rng.random_range(0..3)] += 0.05;
                p
            }
            (3, _) => {
                let mut p: [f64; 3] = random_q(rng, r).into();
                p[rng.random_range(0..3)] = odd(rng);
                p
            }
            (4, _) => {
                let mut p: [f64; 3] = random_q(rng, r).into();
                p[rng.random_range(0..3)] += decades(rng, 0.0, 6.0);
                p
            }
            _ => random_q(rng, r).into(),
        };
        waypoints.push(w);
    }
    PathSpec::Joint { waypoints }
}

/// One structural edit of G-code text.
fn gcode_edit(rng: &mut StdRng, t: &mut String) {
    let mut chars: Vec<char> = t.chars().collect();
    let len = chars.len();
    let pos = |rng: &mut StdRng| {
        if len == 0 {
            0
        } else {
            rng.random_range(0..=len)
        }
    };
    match rng.random_range(0..8u8) {
        0 if len > 0 => {
            let s = rng.random_range(0..len);
            let e = (s + rng.random_range(1..=8)).min(len);
            chars.drain(s..e);
        }
        1 if len > 0 => {
            let s = rng.random_range(0..len);
            let e = (s + rng.random_range(1..=24)).min(len);
            let copy: Vec<char> = chars[s..e].to_vec();
            chars.splice(e..e, copy);
        }
        2 if len > 0 => {
            const SET: &[u8] = b"GXYZIJRFNMKP0123456789.-+ ()%;\n\t";
            let p = rng.random_range(0..len);
            chars[p] = char::from(SET[rng.random_range(0..SET.len())]);
        }
        3 => {
            let p = pos(rng);
            let w = GCODE_DICT[rng.random_range(0..GCODE_DICT.len())];
            chars.splice(p..p, w.chars());
        }
        4 => {
            // An arc with bad or odd I/J/R.
            let v = |rng: &mut StdRng| match rng.random_range(0..4u8) {
                0 => 0.0,
                1 => rng.random_range(-300.0..=300.0),
                2 => decades(rng, -9.0, 9.0),
                _ => rng.random_range(-30.0..=30.0),
            };
            let g = if rng.random_bool(0.5) { "G2" } else { "G3" };
            let line = if rng.random_bool(0.5) {
                format!("\n{g} X{} Y{} I{} J{}\n", v(rng), v(rng), v(rng), v(rng))
            } else {
                format!("\n{g} X{} Y{} R{}\n", v(rng), v(rng), v(rng) - 15.0)
            };
            let p = pos(rng);
            chars.splice(p..p, line.chars());
        }
        5 => {
            let p = pos(rng);
            let w = format!(
                " {}{} ",
                ['X', 'Y', 'Z', 'F', 'I', 'J', 'R'][rng.random_range(0..7)],
                crate::mutate::extreme_number_text(rng)
            );
            chars.splice(p..p, w.chars());
        }
        _ => {
            let p = pos(rng);
            chars.splice(p..p, "(an unclosed comment G1 X1".chars());
        }
    }
    *t = chars.into_iter().collect();
}

fn gcode_path(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PathSpec {
    let c = ctx.centres[robot];
    let (_, seed) = GCODE_SEEDS[rng.random_range(0..GCODE_SEEDS.len())];
    let mut text = match rng.random_range(0..6u8) {
        0 => mutate_text(rng, seed, TextMutation::ExtremeNumbers, &GCODE_DICT, 3),
        1 => mutate_text(rng, seed, TextMutation::ScaledNumbers, &GCODE_DICT, 3),
        2 => mutate_text(rng, seed, TextMutation::Structure, &GCODE_DICT, 3),
        _ => seed.to_owned(),
    };
    for _ in 0..rng.random_range(0..=4) {
        gcode_edit(rng, &mut text);
    }
    let mut origin: [f64; 3] = (c - Vec3::new(0.15, 0.1, 0.0)).into();
    if rng.random_bool(0.05) {
        origin[rng.random_range(0..3)] = odd(rng);
    }
    PathSpec::Gcode {
        text,
        start: point(rng, &c, 0.05),
        origin,
        tolerance: tolerance(rng),
    }
}

fn per_cart(rng: &mut StdRng, lo: f64, hi: f64, p: f64) -> PerCart {
    if rng.random_bool(0.7) {
        let v = decades(rng, lo, hi);
        PerCart::One(or_odd(rng, v, p))
    } else {
        PerCart::Three(std::array::from_fn(|_| {
            let v = decades(rng, lo, hi);
            or_odd(rng, v, p / 2.0)
        }))
    }
}

fn limits(rng: &mut StdRng, p: f64, friction: bool) -> LimitOptions {
    let tcp_speed = rng.random_bool(0.3).then(|| {
        let v = decades(rng, -1.0, 0.5);
        or_odd(rng, v, p)
    });
    let force_margin = if rng.random_bool(p) {
        [
            0.0,
            -0.5,
            1.000_000_1,
            2.0,
            f64::NAN,
            f64::INFINITY,
            1e-300,
            odd(rng),
        ][rng.random_range(0..8)]
    } else if rng.random_bool(0.6) {
        1.0
    } else {
        rng.random_range(0.05..=1.0)
    };
    LimitOptions {
        velocity: per_cart(rng, -0.5, 0.5, p),
        acceleration: per_cart(rng, 0.5, 1.7, p),
        force: per_cart(rng, 2.3, 3.5, p),
        tcp_speed,
        force_margin,
        friction,
    }
}

fn options(rng: &mut StdRng, p: f64) -> PlanOptions {
    let mut o = PlanOptions {
        grid: decades(rng, 0.31, 3.31).round() as usize,
        rate: decades(rng, 0.0, 4.0),
        max_rounds: rng.random_range(1..=12),
    };
    if rng.random_bool(p) {
        match rng.random_range(0..3u8) {
            0 => o.grid = [0, 1, MAX_GRID + 1, usize::MAX][rng.random_range(0..4)],
            1 => {
                o.rate = [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300, 1e300][rng.random_range(0..6)]
            }
            _ => o.max_rounds = 0,
        }
    }
    o
}

fn friction_params(rng: &mut StdRng) -> FrictionParams {
    let pick = |rng: &mut StdRng, hi: f64| match rng.random_range(0..8u8) {
        0 => 0.0,
        1 => decades(rng, 2.0, 4.0),
        _ => rng.random_range(0.0..=hi),
    };
    FrictionParams {
        viscous: std::array::from_fn(|_| pick(rng, 200.0)),
        coulomb: std::array::from_fn(|_| pick(rng, 100.0)),
        offset: std::array::from_fn(|_| rng.random_range(-10.0..=10.0)),
        smoothing_velocity: decades(rng, -4.0, -1.0),
    }
}

/// A plan whose duration × rate is at least 10²⁰ (a line of ≥ 1 cm at a TCP speed ≤ 10⁻²⁴ m/s,
/// ≥ 1 Hz), run at its rate without the probe: the planner must refuse it (too many samples)
/// at once. A fixed finding: `(duration × rate).floor() as usize + 2` wrapped to 1 over 2⁶⁴ in a
/// release build, and the sampling loop then ran for ever (the count now saturates).
fn overflow_input(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PlanInput {
    let c = ctx.centres[robot];
    let from: [f64; 3] = near(rng, &c, 0.2).into();
    let d = Vec3::from(axis(rng));
    let n = d.norm();
    let d = if n > 1e-3 && n.is_finite() {
        d / n
    } else {
        Vec3::x()
    };
    let l = rng.random_range(0.01..=0.3);
    let to = std::array::from_fn(|k| from[k] + d[k] * l);
    let mut limits = limits(rng, 0.0, false);
    limits.tcp_speed = Some(decades(rng, -150.0, -24.0));
    PlanInput {
        robot,
        friction: None,
        path: PathSpec::Line { from, to },
        limits,
        options: PlanOptions {
            rate: decades(rng, 0.0, 4.0),
            ..options(rng, 0.0)
        },
        unprobed: true,
    }
}

/// A plane circle in the workspace of 10³⁰⁶·⁵–10³⁰⁷·⁵ turns (a finite length over 10³⁰⁵ m)
/// on a grid whose product with that length overflows. A fixed finding: `build_piece`'s share
/// of the grid, `(grid × length / total).ceil() as usize`, was `usize::MAX`, and the nodes
/// were evaluated (and stored) one by one before the [`MAX_GRID`] check: no end, and memory
/// without bound (the nodes are now counted first).
fn grid_overflow_input(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PlanInput {
    let c = ctx.centres[robot];
    let radius = rng.random_range(0.05..=0.3);
    let turns = decades(rng, 306.5, 307.5);
    let length = TAU * radius * turns;
    let mut options = options(rng, 0.0);
    while (options.grid as f64 * length).is_finite() {
        options.grid *= 2;
    }
    PlanInput {
        robot,
        friction: None,
        path: PathSpec::Helix {
            centre: near(rng, &c, 0.1).into(),
            radius,
            pitch: 0.0,
            turns,
        },
        limits: limits(rng, 0.0, false),
        options,
        unprobed: false,
    }
}

/// An arc in the workspace whose axis has a component of 10¹⁵⁵–10³⁰⁰ (its norm overflows to
/// inf), with a rise of 10⁻³–10⁹ m, under a TCP speed limit. A fixed finding: the arc was
/// built with the axis divided by an infinite norm, a zero axis (no rise, no `e2`), while its
/// length counted the rise: the plan's TCP speed never met its limit, and at the control rate
/// the sampling did not end (the axis is now scaled by its largest component first).
fn axis_overflow_input(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PlanInput {
    let c = ctx.centres[robot];
    let start: [f64; 3] = near(rng, &c, 0.1).into();
    let centre = [start[0] + rng.random_range(0.05..=0.2), start[1], start[2]];
    let mut axis = [0.0, 0.0, 1.0];
    axis[rng.random_range(0..2)] = decades(rng, 155.0, 300.0);
    let mut limits = limits(rng, 0.0, false);
    limits.tcp_speed = Some(decades(rng, -1.0, 0.5));
    PlanInput {
        robot,
        friction: None,
        path: PathSpec::Segments {
            segments: vec![Segment::Arc {
                centre,
                axis,
                start,
                sweep: rng.random_range(-TAU..=TAU),
                rise: decades(rng, -3.0, 9.0),
            }],
        },
        limits,
        options: options(rng, 0.0),
        unprobed: false,
    }
}

/// A path whose arc lengths repeat: a short line, an arc of 10²⁰–10⁴³ rad (a length of
/// 10¹⁸–10⁴² m), then two to four 5 cm lines at corners, each shorter than the rounding of the
/// arc length at its start. A fixed finding: `TcpPath::split_at_corners` found each corner's
/// segment by the first start equal to its arc length, so two corners at one arc length cut an
/// empty piece, and `Interpolant::new` indexed its first node: a panic (corners are now cut by
/// segment index).
fn below_rounding_input(ctx: &Ctx, rng: &mut StdRng, robot: usize) -> PlanInput {
    let c = ctx.centres[robot];
    let p0: [f64; 3] = near(rng, &c, 0.1).into();
    let p1 = [p0[0] - 0.05, p0[1], p0[2]];
    let centre = [p1[0] + rng.random_range(0.01..=0.1), p1[1], p1[2]];
    let arc = Segment::Arc {
        centre,
        axis: [0.0, 0.0, 1.0],
        start: p1,
        sweep: decades(rng, 20.0, 43.0),
        rise: 0.0,
    };
    let mut segments = vec![Segment::Line { from: p0, to: p1 }, arc];
    let mut p: [f64; 3] = TcpPath::new(vec![arc]).map_or(p1, |t| t.at(t.length())[0].into());
    for k in 0..rng.random_range(2..=4) {
        let mut to = p;
        to[k % 3] += 0.05;
        segments.push(Segment::Line { from: p, to });
        p = to;
    }
    PlanInput {
        robot,
        friction: None,
        path: PathSpec::Segments { segments },
        limits: limits(rng, 0.0, false),
        options: options(rng, 0.0),
        unprobed: false,
    }
}

/// `mode`: 0 helix, 1 line, 2 segments, 3 polyline, 4 cart-space waypoints, 5 G-code, 6 odd
/// limits and options on a plain path, 7 friction, 8 a duration × rate over 2⁶⁴
/// ([`overflow_input`]), 9 a segment below the rounding of its arc length
/// ([`below_rounding_input`]), 10 a grid × segment length that overflows
/// ([`grid_overflow_input`]), 11 an arc axis whose norm overflows ([`axis_overflow_input`]);
/// the other modes draw their path again when it has any of the last three.
pub fn plan_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> PlanInput {
    let robot = rng.random_range(0..ctx.robots.len());
    match mode {
        8 => return overflow_input(ctx, rng, robot),
        9 => return below_rounding_input(ctx, rng, robot),
        10 => return grid_overflow_input(ctx, rng, robot),
        11 => return axis_overflow_input(ctx, rng, robot),
        _ => {}
    }
    let options = options(rng, if mode == 6 { 0.3 } else { 0.02 });
    let kind = if mode >= 6 {
        rng.random_range(0..6u8)
    } else {
        mode
    };
    let path = match kind {
        0 => helix_path(ctx, rng, robot),
        1 => line_path(ctx, rng, robot),
        2 => segments_path(ctx, rng, robot),
        3 => polyline_path(ctx, rng, robot),
        4 => joint_path(ctx, rng, robot),
        _ => gcode_path(ctx, rng, robot),
    };
    let p = if mode == 6 { 0.4 } else { 0.05 };
    let (friction, on) = if mode == 7 {
        (
            rng.random_bool(0.85).then(|| friction_params(rng)),
            rng.random_bool(0.9),
        )
    } else {
        (None, rng.random_bool(0.02))
    };
    PlanInput {
        robot,
        friction,
        path,
        limits: limits(rng, p, on),
        options,
        unprobed: false,
    }
}

/// Whether `plan` must refuse the request before planning: a limit that is not positive and
/// finite (after the margin), a margin outside (0, 1], friction without a `[friction]`, a rate,
/// grid or round count out of range.
fn invalid(robot: &Robot, l: &LimitOptions, o: &PlanOptions) -> Option<&'static str> {
    let positive = |v: &[f64]| v.iter().all(|x| x.is_finite() && *x > 0.0);
    let m = l.force_margin;
    if !(m.is_finite() && m > 0.0 && m <= 1.0) {
        return Some("force_margin");
    }
    if l.friction && robot.params().friction.is_none() {
        return Some("friction without a [friction] section");
    }
    if !positive(&l.velocity.values()) {
        return Some("velocity");
    }
    if !positive(&l.acceleration.values()) {
        return Some("acceleration");
    }
    if !positive(&l.force.values().map(|f| f * m)) {
        return Some("force");
    }
    if l.tcp_speed.is_some_and(|v| !positive(&[v])) {
        return Some("tcp_speed");
    }
    if !positive(&[o.rate]) {
        return Some("rate");
    }
    if !(2..=MAX_GRID).contains(&o.grid) {
        return Some("grid");
    }
    if o.max_rounds == 0 {
        return Some("max_rounds");
    }
    None
}

/// An error's message is one non-empty line.
fn check_message(what: &str, e: &dyn std::fmt::Display) -> Result<(), Problem> {
    let m = e.to_string();
    if m.trim().is_empty() || m.contains(['\n', '\r']) {
        return Err(contract(format!(
            "{what}: the error's message {m:?} is not one line"
        )));
    }
    Ok(())
}

/// The TCP-speed caps of a G-code path: the segment starts (m along the whole path) and each
/// segment's feed (`None` for a rapid).
fn feed_caps(path: &PathSpec) -> Option<(Vec<f64>, Vec<Option<f64>>)> {
    let PathSpec::Gcode {
        text,
        start,
        origin,
        tolerance,
    } = path
    else {
        return None;
    };
    let options = GcodeOptions {
        start: *start,
        origin: *origin,
    };
    let program = parse_gcode(text, &options).ok()?;
    let moves = blend_moves(&program.moves, *tolerance).ok()?;
    let feeds = moves.iter().map(|m| m.feed).collect();
    let tcp = TcpPath::new(moves.into_iter().map(|m| m.segment).collect()).ok()?;
    Some((tcp.segment_starts().to_vec(), feeds))
}

/// The loosest feed of the segments at `s` (within `tol` of their ends); `None`: no feed.
fn feed_at(caps: &(Vec<f64>, Vec<Option<f64>>), s: f64, tol: f64) -> Option<f64> {
    let (starts, feeds) = caps;
    let mut cap: Option<f64> = Some(0.0);
    let mut any = false;
    for (k, f) in feeds.iter().enumerate() {
        if s >= starts[k] - tol && s <= starts[k + 1] + tol {
            any = true;
            cap = match (cap, f) {
                (Some(a), Some(b)) => Some(a.max(*b)),
                _ => None,
            };
        }
    }
    if any { cap } else { None }
}

/// The contract of an `Ok` result at `rate`.
fn check_ok(what: &str, p: &Planned, path: &PathSpec, rate: f64) -> Result<(), Problem> {
    finite(
        what,
        &(
            p.length_m,
            p.duration_s,
            &p.stops_m,
            &p.round_durations_s,
            &p.limits,
            &p.friction,
            &p.worst,
            (
                p.peak_velocity_m_s,
                p.peak_acceleration_m_s2,
                p.peak_force_n,
            ),
            p.peak_jerk_m_s3,
        ),
    )?;
    let d = p.duration_s;
    if !(d.is_finite() && d > 0.0) {
        return Err(contract(format!("{what}: duration {d} s")));
    }
    if !(p.length_m.is_finite() && p.length_m > 0.0) {
        return Err(contract(format!("{what}: length {} m", p.length_m)));
    }
    let samples = &p.trajectory;
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return Err(contract(format!("{what}: no samples")));
    };
    if p.samples != samples.len() {
        return Err(contract(format!(
            "{what}: reports {} samples, has {}",
            p.samples,
            samples.len()
        )));
    }
    if first.t != 0.0 || (last.t - d).abs() > 1e-9 * d {
        return Err(contract(format!(
            "{what}: samples from t = {} to {} s, duration {d} s",
            first.t, last.t
        )));
    }
    let expected = (d * rate).floor() + 2.0;
    if samples.len() as f64 > expected {
        return Err(contract(format!(
            "{what}: {} samples for {d} s at {rate} Hz",
            samples.len()
        )));
    }
    let l = &p.limits;
    let bound = 1.0 + LIMIT_TOLERANCE;
    let caps = feed_caps(path);
    let s_tol = 1e-9 * p.length_m.max(1.0);
    for (k, x) in samples.iter().enumerate() {
        let values = [x.t, x.s, x.sd, x.tcp_speed]
            .into_iter()
            .chain(x.q.iter().copied())
            .chain(x.qd.iter().copied())
            .chain(x.qdd.iter().copied())
            .chain(x.tau.iter().copied());
        if let Some(v) = values.clone().find(|v| !v.is_finite()) {
            return Err(Problem::NonFinite(format!(
                "{what}: sample {k} (t = {} s) holds {v}: {x:?}",
                x.t
            )));
        }
        if k > 0 {
            let prev = &samples[k - 1];
            if !(x.t > prev.t) || x.s < prev.s {
                return Err(contract(format!(
                    "{what}: sample {k} at t = {} s, s = {} m after t = {} s, s = {} m",
                    x.t, x.s, prev.t, prev.s
                )));
            }
        }
        if x.s < -s_tol || x.s > p.length_m + s_tol || x.sd < 0.0 {
            return Err(contract(format!(
                "{what}: sample {k} at s = {} m, ṡ = {} m/s on a path of {} m",
                x.s, x.sd, p.length_m
            )));
        }
        for j in 0..3 {
            let checks = [
                ("velocity", x.qd[j], l.velocity[j]),
                ("acceleration", x.qdd[j], l.acceleration[j]),
                ("force", x.tau[j], l.force[j]),
            ];
            for (name, v, lim) in checks {
                if v.abs() > lim * bound {
                    return Err(contract(format!(
                        "{what}: {name} of cart {} at {} × its limit {lim} at t = {} s (sample {k} of {})",
                        j + 1,
                        v.abs() / lim,
                        x.t,
                        samples.len()
                    )));
                }
            }
        }
        let feed = caps.as_ref().and_then(|c| feed_at(c, x.s, s_tol));
        let cap = match (l.tcp_speed, feed) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        if let Some(v) = cap
            && x.tcp_speed > v * bound
        {
            return Err(contract(format!(
                "{what}: TCP speed {} m/s at {} × its limit {v} at t = {} s, s = {} m (sample {k} of {})",
                x.tcp_speed,
                x.tcp_speed / v,
                x.t,
                x.s,
                samples.len()
            )));
        }
    }
    if (last.s - p.length_m).abs() > 1e-6 * p.length_m.max(1e-3) {
        return Err(contract(format!(
            "{what}: the last sample at s = {} m, the path is {} m",
            last.s, p.length_m
        )));
    }
    let w = &p.worst;
    let worst = w
        .velocity
        .iter()
        .chain(&w.acceleration)
        .chain(&w.force)
        .chain(std::iter::once(&w.tcp_speed))
        .fold(0.0_f64, |m, v| m.max(*v));
    if !(worst <= bound) {
        return Err(contract(format!("{what}: worst ratio {worst}: {w:?}")));
    }
    for (i, n) in p.nodes.iter().enumerate() {
        if !(n.s.is_finite() && n.sd.is_finite() && n.sd_max.is_finite()) {
            return Err(Problem::NonFinite(format!("{what}: node {i}: {n:?}")));
        }
    }
    Ok(())
}

/// Runs a plan request (see the module doc for the probe and the budget).
///
/// # Errors
/// A broken contract of the result or of an error's message.
pub fn run_plan(ctx: &Ctx, input: &PlanInput) -> Result<(), Problem> {
    let robot = match &input.friction {
        None => ctx.robots[input.robot].clone(),
        Some(f) => {
            let mut params = ctx.robots[input.robot].params().clone();
            params.friction = Some(*f);
            match Robot::new(params) {
                Ok(r) => r,
                Err(_) => ctx.robots[input.robot].clone(),
            }
        }
    };
    let mut request = PlanRequest {
        robot,
        path: input.path.clone(),
        limits: input.limits,
        options: input.options,
    };
    if let Some(field) = invalid(&request.robot, &request.limits, &request.options) {
        return match plan(&request) {
            Ok(_) => Err(contract(format!("plan: Ok with an invalid {field}"))),
            Err(e) => check_message("plan", &e),
        };
    }
    let rate = request.options.rate;
    if input.unprobed {
        return match plan(&request) {
            Ok(p) => check_ok("plan", &p, &request.path, rate),
            Err(e) => check_message("plan", &e),
        };
    }
    request.options.rate = PROBE_RATE;
    let probe = match plan(&request) {
        Ok(p) => p,
        Err(e) => {
            ctx.plan_probe_failed.fetch_add(1, Ordering::Relaxed);
            return check_message("plan (probe)", &e);
        }
    };
    check_ok("plan (probe)", &probe, &request.path, PROBE_RATE)?;
    let samples = GROWTH * probe.duration_s * rate + 2.0;
    let rounds = (request.options.max_rounds + 1) as f64;
    let work = (probe.nodes.len() as f64 + samples) * rounds;
    if !(samples <= MAX_FUZZ_SAMPLES && work <= ctx.plan_budget as f64) {
        ctx.not_run.fetch_add(1, Ordering::Relaxed);
        return Ok(());
    }
    request.options.rate = rate;
    match plan(&request) {
        Ok(p) => check_ok("plan", &p, &request.path, rate),
        Err(e) => check_message("plan", &e),
    }
}
