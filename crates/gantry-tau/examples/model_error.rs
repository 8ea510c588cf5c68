//! How far the paper's dynamic model (and the non-parallel one) is from the exact general model
//! over random states of the well-conditioned workspace: the model-structure error a
//! feedforward built on them sees. Prints median and max |Δτ| (N, Euclidean norm over the three
//! carts) per robot.
//!
//! States: TCP uniform in X ∈ [0, 1.5], Y ∈ [2.0, 2.6], Z ∈ [−1.0, −0.4] m, |ẋ| ≤ 1 m/s,
//! |ẍ| ≤ 10 m/s² (fixed seed). "TCP space": both models get the same (x, ẋ, ẍ), each solves its
//! own inverse kinematics (what a feedforward from a Cartesian reference does). "Joint space":
//! both get the same (q, q̇, q̈) of the general robot.
//!
//! Run: `cargo run --release -p gantry-tau --example model_error [samples]`

use gantry_tau::dynamics::{general, nonparallel, paper};
use gantry_tau::kinematics::general_diff;
use gantry_tau::kinematics::{Workspace, general as kin};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn ball(rng: &mut StdRng, radius: f64) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.norm() <= 1.0 {
            return v * radius;
        }
    }
}

/// Median and maximum of `v` (sorted in place).
fn stats(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    (v[v.len() / 2], v[v.len() - 1])
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    println!("model error vs the general model over {n} random states (|Δτ| in N):");
    println!(
        "{:<14} {:<34} {:>10} {:>10} {:>6}",
        "robot", "model", "median", "max", "fails"
    );
    for name in ["lth-prototype", "sec2d-test", "ideal"] {
        let robot = samples::load(name).expect("sample");
        let pm = ChainModel::parallel(&robot, None).unwrap();
        let nm = ChainModel::nonparallel(&robot);
        let mut rng = StdRng::seed_from_u64(2007);
        let mut err: [Vec<f64>; 4] = Default::default();
        let mut fails = [0usize; 4];
        let mut tau_max: f64 = 0.0;
        for _ in 0..n {
            let x = Vec3::new(
                rng.random_range(0.0..1.5),
                rng.random_range(2.0..2.6),
                rng.random_range(-1.0..-0.4),
            );
            let xd = ball(&mut rng, 1.0);
            let xdd = ball(&mut rng, 10.0);
            let Ok(sol) = kin::inverse(&robot, &x, &mut Workspace::default()) else {
                continue;
            };
            let Ok((qd, qdd)) = general_diff::joint_motion(&robot, &sol, &xd, &xdd) else {
                continue;
            };
            let Ok(motion) = sol.motion(&robot, &qd) else {
                continue;
            };
            let Ok(exact) = general::inverse(&robot, &motion, &qdd) else {
                continue;
            };
            let q = *sol.q();
            tau_max = tau_max.max(exact.norm());
            let candidates = [
                paper::inverse_tcp(&pm, &x, &xd, &xdd),
                paper::inverse_joint(&pm, &q, &qd, &qdd),
                nonparallel::inverse_tcp(&nm, &x, &xd, &xdd),
                nonparallel::inverse_joint(&nm, &q, &qd, &qdd),
            ];
            for (k, c) in candidates.into_iter().enumerate() {
                match c {
                    Ok(t) => err[k].push((t - exact).norm()),
                    Err(_) => fails[k] += 1,
                }
            }
        }
        let labels = [
            "paper (parallel), TCP space",
            "paper (parallel), joint space",
            "nonparallel, TCP space",
            "nonparallel, joint space",
        ];
        for k in 0..4 {
            let (med, max) = stats(&mut err[k]);
            println!(
                "{name:<14} {:<34} {med:>10.3e} {max:>10.3e} {:>6}",
                labels[k], fails[k]
            );
        }
        println!("{name:<14} (largest |τ| of the general model: {tau_max:.1} N)");
    }
}
