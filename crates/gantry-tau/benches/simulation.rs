//! Benchmarks of `gantry_tau::simulation` (criterion): the paper's 20 s helix experiment at
//! 1 kHz control with RK4 at 4 kHz on the general-model plant, and its parts.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::kinematics::general::forward;
use gantry_tau::kinematics::{GeneralState, Workspace};
use gantry_tau::math::Vec3;
use gantry_tau::robot::samples;
use gantry_tau::simulation::plant::{CartState, integrate};
use gantry_tau::simulation::reference::generate;
use gantry_tau::simulation::trajectory::sample;
use gantry_tau::simulation::{GeneralPlant, Plant, SimulationConfig, TrajectorySpec, simulate};

fn helix_experiment(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulation");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    // The whole experiment: 20 s helix, paper feedforward (nominal model), general plant,
    // PID at 1 kHz, RK4 at 4 kHz.
    let config = SimulationConfig::default();
    g.bench_function("helix_20s_paper_ff_general_plant", |b| {
        b.iter(|| simulate(black_box(&config)).expect("the default experiment runs"));
    });
    // The same with RK4 at the control rate (1 kHz): the summary agrees to 1e-9 N.
    let mut coarse = config.clone();
    coarse.run.substeps = 1;
    g.bench_function("helix_20s_paper_ff_general_plant_rk4_1khz", |b| {
        b.iter(|| simulate(black_box(&coarse)).expect("runs"));
    });
    // Sampling + reference generation (non-parallel IK with the checks).
    let samples = sample(&TrajectorySpec::default(), 1000.0).expect("valid");
    g.bench_function("reference_20s_nonparallel_ik", |b| {
        b.iter(|| generate(black_box(&config.reference), &samples, &config.check).expect("ok"));
    });
    g.finish();
}

fn plant(c: &mut Criterion) {
    let robot = samples::sec2d_test();
    let q = Vec3::new(2.6, 2.6, 2.6);
    let qd = Vec3::new(0.2, -0.1, 0.3);
    let tau = Vec3::new(100.0, 50.0, 150.0);
    // One control period: 4 RK4 steps = 16 plant evaluations (FK + forward dynamics).
    let mut plant = GeneralPlant::new(robot.clone(), Default::default());
    plant.pose(&q).expect("assembles");
    let start = CartState { q, qd };
    c.bench_function("plant/one_control_period_rk4x4", |b| {
        b.iter(|| integrate(&mut plant, 0.0, black_box(&start), &tau, 1e-3, 4).expect("ok"));
    });
    // The parts of one evaluation.
    let s0 = forward(&robot, &q, &mut Workspace::default()).expect("ok");
    let q1 = q + Vec3::new(4e-5, -4e-5, 2e-5);
    c.bench_function("plant/fk_warm_start_from_previous_pose", |b| {
        b.iter(|| {
            forward(
                &robot,
                black_box(&q1),
                &mut Workspace::starting_at(&q1, s0.pose()),
            )
        })
    });
    c.bench_function("plant/general_forward_dynamics", |b| {
        b.iter(|| {
            let motion = s0.motion(&robot, black_box(&qd))?;
            gantry_tau::dynamics::general::forward(&robot, &motion, &tau)
        })
    });
    c.bench_function("plant/closure_system (state + G)", |b| {
        b.iter(|| GeneralState::new(&robot, black_box(&q), s0.pose(), 1e-12)?.velocity_map(&robot))
    });
}

criterion_group!(benches, helix_experiment, plant);
criterion_main!(benches);
