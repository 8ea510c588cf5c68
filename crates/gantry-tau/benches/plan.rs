//! Benchmarks of `gantry_tau::motion` (criterion): the anchor, two turns of the paper's
//! helix on `sec2d-test` (general model) within 1.5 m/s, 15 m/s², 500 N, from the path to the
//! checked trajectory at 1 kHz (the path's IK, the passes, the check and every refinement
//! round), and its parts.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::motion::joint_path::{Geometry, PathEvaluator};
use gantry_tau::motion::path::{TcpPath, helix};
use gantry_tau::motion::{Limits, PlanOptions, plan};
use gantry_tau::robot::samples;

fn anchor(c: &mut Criterion) {
    let robot = samples::sec2d_test();
    let path = TcpPath::new(helix([0.75, 2.3, -0.7], 0.2, 0.1, 2.0)).unwrap();
    let geometry = vec![Geometry::Tcp {
        path,
        speed: vec![],
    }];
    let limits = Limits {
        velocity: [1.5; 3],
        acceleration: [15.0; 3],
        force: [500.0; 3],
        tcp_speed: None,
        friction: None,
    };
    let mut g = c.benchmark_group("plan");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    for grid in [200, 400, 800] {
        let options = PlanOptions {
            grid,
            ..PlanOptions::default()
        };
        let p = plan(&robot, &geometry, &limits, &options).unwrap();
        println!(
            "grid {grid}: duration {:.4} s, {} rounds {:?}",
            p.duration, p.rounds, p.round_durations
        );
        g.bench_function(format!("anchor_helix_grid_{grid}"), |b| {
            b.iter(|| plan(black_box(&robot), &geometry, &limits, &options).unwrap());
        });
    }
    g.bench_function("path_point_ik_and_coefficients", |b| {
        let mut eval = PathEvaluator::new(&robot, &geometry[0]);
        let mut s = 0.0;
        b.iter(|| {
            s = (s + 0.001) % 2.5;
            eval.at(black_box(s)).unwrap()
        });
    });
    g.bench_function("general_ik_warm_along_the_helix", |b| {
        let mut ws = Workspace::default();
        let Geometry::Tcp { path, .. } = &geometry[0] else {
            unreachable!()
        };
        let mut s = 0.0;
        b.iter(|| {
            s = (s + 0.001) % 2.5;
            general::inverse(&robot, &path.at(black_box(s))[0], &mut ws).unwrap()
        });
    });
    g.finish();
}

criterion_group!(benches, anchor);
criterion_main!(benches);
