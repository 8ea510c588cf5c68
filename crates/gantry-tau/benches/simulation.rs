//! Benchmarks of `gantry_tau::simulation` (criterion): the paper's 20 s helix experiment at
//! 1 kHz control with RK4 at 4 kHz on the general-model plant, and its parts.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::math::Vec3;
use gantry_tau::robot::samples;
use gantry_tau::simulation::plant::{CartState, integrate};
use gantry_tau::simulation::reference::generate;
use gantry_tau::simulation::trajectory::sample;
use gantry_tau::simulation::{GeneralPlant, Plant, SimulationConfig, TrajectorySpec, simulate};

fn helix_experiment(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulation");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    // The whole experiment: 20 s helix, paper feedforward (nominal model), general plant.
    let config = SimulationConfig::default();
    g.bench_function("helix_20s_paper_ff_general_plant", |b| {
        b.iter(|| simulate(black_box(&config)).expect("the default experiment runs"));
    });
    // Its parts: sampling + reference generation, and one control period of the plant.
    let samples = sample(&TrajectorySpec::default(), 1000.0).expect("valid");
    g.bench_function("reference_20s_nonparallel_ik", |b| {
        b.iter(|| generate(black_box(&config.reference), &samples, &config.check).expect("ok"));
    });
    g.finish();
    let robot = samples::sec2d_test();
    let mut plant = GeneralPlant::new(robot, Default::default());
    let q = Vec3::new(2.6, 2.6, 2.6);
    let start = CartState {
        q,
        qd: Vec3::new(0.2, -0.1, 0.3),
    };
    let tau = Vec3::new(100.0, 50.0, 150.0);
    plant.tcp(&q).expect("assembles");
    c.bench_function("plant_one_control_period_rk4x4", |b| {
        b.iter(|| integrate(&mut plant, 0.0, black_box(&start), &tau, 1e-3, 4).expect("ok"));
    });
}

fn pieces(c: &mut Criterion) {
    use gantry_tau::kinematics::general::{NewtonOptions, forward};
    let robot = samples::sec2d_test();
    let q = Vec3::new(2.6, 2.6, 2.6);
    let s0 = forward(&robot, &q, None, &NewtonOptions::default()).expect("ok");
    let q1 = q + Vec3::new(4e-5, -4e-5, 2e-5);
    c.bench_function("piece_fk_warm", |b| {
        b.iter(|| {
            forward(
                &robot,
                black_box(&q1),
                Some(&s0.pose),
                &NewtonOptions::default(),
            )
        })
    });
    let qd = Vec3::new(0.2, -0.1, 0.3);
    let tau = Vec3::new(100.0, 50.0, 150.0);
    c.bench_function("piece_forward_dynamics", |b| {
        b.iter(|| {
            gantry_tau::dynamics::general::forward(&robot, black_box(&q), &qd, &tau, &s0.pose)
        })
    });
    c.bench_function("piece_closure_system", |b| {
        b.iter(|| {
            gantry_tau::kinematics::general_diff::closure_system(&robot, black_box(&q), &s0.pose)
        })
    });
}

criterion_group!(benches, pieces, helix_experiment);
criterion_main!(benches);
