//! Benchmarks of `gantry_tau::kinematics` (criterion), with the targets of issue 2:
//! closed-form IK one branch ≤ 20 ns, all 8 ≤ 60 ns, closed-form FK ≤ 100 ns, J⁻¹ ≤ 30 ns,
//! general FK warm-started ≤ 1.5 µs and cold ≤ 5 µs, general IK ≤ 3 µs.
//!
//! Inputs cycle through a fixed set of workspace poses so no call sees a constant.

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::kinematics::{GeneralState, Workspace, general};
use gantry_tau::kinematics::{chain, chain_diff};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};
use std::hint::black_box;

/// 16 TCPs (a power of two: the benches cycle with a mask, not a division) spread over the workspace box X∈[0,1.5], Y∈[2.0,2.6], Z∈[−1.0,−0.4] m.
fn poses() -> Vec<Vec3> {
    (0..16)
        .map(|n| {
            let f = |k: u32, m: u32| f64::from((n * k + 3) % m) / f64::from(m - 1);
            Vec3::new(1.5 * f(5, 7), 2.0 + 0.6 * f(3, 5), -1.0 + 0.6 * f(7, 6))
        })
        .collect()
}

fn closed_form(c: &mut Criterion) {
    let model = ChainModel::nonparallel(&samples::lth_prototype());
    let xs = poses();
    let qs: Vec<Vec3> = xs
        .iter()
        .map(|x| chain::inverse(&model, x).unwrap())
        .collect();
    let n = xs.len();
    assert!(n.is_power_of_two());
    let mut i = 0;
    let mut next = || {
        i = (i + 1) & (n - 1);
        i
    };
    c.bench_function("chain IK one branch", |b| {
        b.iter(|| chain::inverse(black_box(&model), black_box(&xs[next()])))
    });
    c.bench_function("chain IK all 8 branches", |b| {
        b.iter(|| chain::inverse_all(black_box(&model), black_box(&xs[next()])))
    });
    c.bench_function("chain FK", |b| {
        b.iter(|| chain::forward(black_box(&model), black_box(&qs[next()])))
    });
    c.bench_function("chain FK both", |b| {
        b.iter(|| chain::forward_both(black_box(&model), black_box(&qs[next()])))
    });
    c.bench_function("chain J^-1", |b| {
        b.iter(|| {
            let k = next();
            chain_diff::inverse_jacobian(black_box(&model), black_box(&xs[k]), black_box(&qs[k]))
        })
    });
    c.bench_function("chain J", |b| {
        b.iter(|| {
            let k = next();
            chain_diff::jacobian(black_box(&model), black_box(&xs[k]), black_box(&qs[k]))
        })
    });
}

fn general_model(c: &mut Criterion) {
    let robot = samples::sec2d_test();
    let xs = poses();
    let sols: Vec<GeneralState> = xs
        .iter()
        .map(|x| general::inverse(&robot, x, &mut Workspace::default()).unwrap())
        .collect();
    // Warm start: the previous control step, carts 1 mm away (1 m/s at 1 kHz).
    let steps: Vec<Vec3> = sols.iter().map(|s| s.q() + Vec3::repeat(1e-3)).collect();
    let n = xs.len();
    assert!(n.is_power_of_two());
    let mut i = 0;
    let mut next = || {
        i = (i + 1) & (n - 1);
        i
    };
    c.bench_function("general FK warm", |b| {
        b.iter(|| {
            let k = next();
            general::forward(
                black_box(&robot),
                black_box(&steps[k]),
                &mut Workspace::starting_at(&steps[k], sols[k].pose()),
            )
        })
    });
    c.bench_function("general FK cold", |b| {
        b.iter(|| {
            general::forward(
                black_box(&robot),
                black_box(sols[next()].q()),
                &mut Workspace::default(),
            )
        })
    });
    c.bench_function("general IK cold", |b| {
        b.iter(|| {
            general::inverse(
                black_box(&robot),
                black_box(&xs[next()]),
                &mut Workspace::default(),
            )
        })
    });
}

criterion_group!(benches, closed_form, general_model);
criterion_main!(benches);
