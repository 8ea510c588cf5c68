//! Benchmarks of `gantry_tau::identification` (criterion, wall time).
//!
//! Target (issue 14): identification from a 20 s log at 1 kHz (20 001 samples: filters,
//! 5 000 warm-started general FKs and regressor rows at the default regressor stride 4,
//! parallel filtering, base parameters, weighted least squares and σ's) ≤ 20 ms.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::dynamics::general;
use gantry_tau::identification::{
    EstimationOptions, FourierExcitation, MotionLog, ParameterSet, Regressor, estimate,
};
use gantry_tau::kinematics::{Workspace, general as kin};
use gantry_tau::math::Vec3;
use gantry_tau::robot::samples;
use gantry_tau::simulation::reference::{CheckOptions, general_reference};
use gantry_tau::simulation::trajectory::Trajectory;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// A 20 s log at 1 kHz of the sec2d-test robot on a fixed Fourier excitation: exact positions
/// and inverse-dynamics forces plus 1 µm and 1 N of noise.
fn log() -> MotionLog {
    let robot = samples::sec2d_test();
    let trajectory = FourierExcitation {
        centre: Vec3::new(0.75, 2.3, -0.7),
        base_frequency: 0.2,
        amplitude: Vec3::new(0.2, 0.12, 0.12),
        phases: [
            vec![0.3, 1.9, 4.1, 2.2, 5.0],
            vec![1.1, 3.3, 0.4, 5.5, 2.7],
            vec![2.5, 0.2, 3.9, 1.4, 4.6],
        ],
        duration: 20.0,
        ramp: 1.0,
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    let (qn, fnoise) = (
        Normal::new(0.0, 1e-6).unwrap(),
        Normal::new(0.0, 1.0).unwrap(),
    );
    let mut ws = Workspace::default();
    let mut out = MotionLog::default();
    for k in 0..=20_000 {
        let t = k as f64 * 1e-3;
        let r = general_reference(&robot, &trajectory.at(t), &mut ws, &CheckOptions::default())
            .expect("reachable");
        let state = kin::forward(&robot, &r.q, &mut ws).expect("fk");
        let motion = state.motion(&robot, &r.qd).expect("motion");
        let tau = general::inverse(&robot, &motion, &r.qdd).expect("tau");
        out.time.push(t);
        out.q.push(r.q + Vec3::from_fn(|_, _| qn.sample(&mut rng)));
        out.tau
            .push(tau + Vec3::from_fn(|_, _| fnoise.sample(&mut rng)));
    }
    out
}

fn bench(c: &mut Criterion) {
    let log = log();
    let regressor = Regressor::new(&samples::sec2d_test(), ParameterSet::default());
    let options = EstimationOptions {
        force_noise: Some([1.0; 3]),
        ..EstimationOptions::default()
    };
    let mut group = c.benchmark_group("identification");
    group.sample_size(20);
    group.bench_function("estimate_20s_1khz_19_parameters", |b| {
        b.iter(|| estimate(black_box(&regressor), black_box(&log), black_box(&options)).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
