//! Benchmarks of `gantry_tau::kinematics` (criterion), with the targets of issue 2:
//! closed-form IK one branch ≤ 20 ns, all 8 ≤ 60 ns, closed-form FK ≤ 100 ns, J⁻¹ ≤ 30 ns,
//! general FK warm-started ≤ 1.5 µs and cold ≤ 5 µs, general IK ≤ 3 µs.
//!
//! Inputs cycle through a fixed set of workspace poses so no call sees a constant.
//!
//! `batch/*`: the batched IK and FK of `kinematics::batch` on a 1024-pose helical path (targets
//! ≤ 5 ns and ≤ 15 ns per pose on one core), as slices of `Vec3` and as columns, and the scalar
//! functions in a loop over the same poses; per-pose time = time / 1024 (criterion prints the
//! throughput in poses/s).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gantry_tau::kinematics::batch::{self, PoseStatus, SoaVec3, SoaVec3Mut};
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

/// 1024 TCPs along a helix through the workspace box (two turns, radius 0.6 m in x and 0.25 m
/// in y, rising 0.6 m in z), every one reachable and in stroke.
fn path_1024(model: &ChainModel) -> Vec<Vec3> {
    let xs: Vec<Vec3> = (0..1024)
        .map(|k| {
            let t = f64::from(k) / 1024.0;
            let phi = 4.0 * std::f64::consts::PI * t;
            Vec3::new(
                0.75 + 0.6 * phi.cos(),
                2.3 + 0.25 * phi.sin(),
                -1.0 + 0.6 * t,
            )
        })
        .collect();
    assert!(xs.iter().all(|x| chain::inverse(model, x).is_ok()));
    xs
}

/// The columns of `v`.
fn columns(v: &[Vec3]) -> [Vec<f64>; 3] {
    std::array::from_fn(|m| v.iter().map(|x| x[m]).collect())
}

fn batched(c: &mut Criterion) {
    println!("batch code path: {}", batch::code_path());
    let model = ChainModel::nonparallel(&samples::lth_prototype());
    let xs = path_1024(&model);
    let qs: Vec<Vec3> = xs
        .iter()
        .map(|x| chain::inverse(&model, x).unwrap())
        .collect();
    let n = xs.len();
    let (xc, qc) = (columns(&xs), columns(&qs));
    let mut out = vec![Vec3::zeros(); n];
    let mut cols: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
    let mut status = vec![PoseStatus::Ok; n];
    let mut g = c.benchmark_group("batch");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("nonparallel_ik_1024", |b| {
        b.iter(|| batch::inverse_batch(black_box(&model), black_box(&xs), &mut out, &mut status))
    });
    g.bench_function("nonparallel_ik_1024_soa", |b| {
        b.iter(|| {
            let [x, y, z] = &mut cols;
            batch::inverse_batch_soa(
                black_box(&model),
                SoaVec3 {
                    x: black_box(&xc[0]),
                    y: &xc[1],
                    z: &xc[2],
                },
                SoaVec3Mut { x, y, z },
                &mut status,
            )
        })
    });
    g.bench_function("nonparallel_ik_1024_scalar", |b| {
        b.iter(|| {
            for (x, q) in black_box(&xs).iter().zip(&mut out) {
                *q = chain::inverse(black_box(&model), x).unwrap_or_default();
            }
        })
    });
    g.bench_function("nonparallel_fk_1024", |b| {
        b.iter(|| batch::forward_batch(black_box(&model), black_box(&qs), &mut out, &mut status))
    });
    g.bench_function("nonparallel_fk_1024_soa", |b| {
        b.iter(|| {
            let [x, y, z] = &mut cols;
            batch::forward_batch_soa(
                black_box(&model),
                SoaVec3 {
                    x: black_box(&qc[0]),
                    y: &qc[1],
                    z: &qc[2],
                },
                SoaVec3Mut { x, y, z },
                &mut status,
            )
        })
    });
    g.bench_function("nonparallel_fk_1024_scalar", |b| {
        b.iter(|| {
            for (q, x) in black_box(&qs).iter().zip(&mut out) {
                *x = chain::forward(black_box(&model), q).unwrap_or_default();
            }
        })
    });
    let parallel = ChainModel::parallel(&samples::lth_prototype(), None).unwrap();
    let xp = path_1024(&parallel);
    g.bench_function("parallel_ik_1024", |b| {
        b.iter(|| batch::inverse_batch(black_box(&parallel), black_box(&xp), &mut out, &mut status))
    });
    g.finish();
}

criterion_group!(benches, closed_form, general_model, batched);
criterion_main!(benches);
