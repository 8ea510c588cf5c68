//! Tests of `gantry_tau::simulation`.

use gantry_tau::kinematics::{Workspace, chain};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};
use gantry_tau::simulation::plant::{CartState, integrate};
use gantry_tau::simulation::reference::{chain_reference, general_reference, generate};
use gantry_tau::simulation::trajectory::sample;
use gantry_tau::simulation::{
    CartFeedforward, CartPlant, CheckOptions, Controller, DivergenceReason, Helix, JointReference,
    NoFeedforward, Pid, PidGains, PointToPoint, ReferenceModel, RunOptions, SampleFault,
    SimulationError, StraightLine, Trajectory, TrajectorySample, TrajectorySpec, run,
};

/// Central-difference check of velocity and acceleration of a trajectory at interior times.
fn check_derivatives(traj: &dyn Trajectory, times: &[f64]) {
    let h = 1e-5;
    for &t in times {
        let (a, b, c) = (traj.at(t - h), traj.at(t), traj.at(t + h));
        let v = (c.x - a.x) / (2.0 * h);
        let acc = (c.xd - a.xd) / (2.0 * h);
        // Central differences with h = 1e-5 on O(1) m signals: truncation ~h²·x''' ≈ 1e-10,
        // round-off ~1e-16/1e-5 = 1e-11.
        assert!((v - b.xd).norm() < 1e-7, "t = {t}: xd {} vs fd {}", b.xd, v);
        assert!(
            (acc - b.xdd).norm() < 1e-6,
            "t = {t}: xdd {} vs fd {}",
            b.xdd,
            acc
        );
    }
}

#[test]
fn helix_starts_from_rest_and_is_consistent() {
    let h = Helix::default();
    let s0 = h.at(0.0);
    assert_eq!(s0.xd, Vec3::zeros());
    assert_eq!(s0.xdd, Vec3::zeros());
    // Starts on the circle at angle 0, at the bottom of the helix.
    assert!((s0.x.x - (h.centre.x + h.radius)).abs() < 1e-15);
    assert!(s0.x.z < h.centre.z);
    check_derivatives(&h, &[0.3, 1.0, 1.999, 2.0, 2.001, 7.7, 19.5]);
    // Full speed after the ramp: |xd| = sqrt((r ω)² + (h/P)²).
    let w = std::f64::consts::TAU / h.period;
    let speed = ((h.radius * w).powi(2) + (h.pitch / h.period).powi(2)).sqrt();
    assert!((h.at(10.0).xd.norm() - speed).abs() < 1e-12);
    // Symmetric about the centre height.
    let mid = 0.5 * (h.at(0.0).x.z + h.at(h.duration).x.z);
    assert!((mid - h.centre.z).abs() < 1e-12);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Any helix and point-to-point move: velocity and acceleration are the derivatives of
    /// position, and the motion starts from rest.
    #[test]
    fn trajectories_are_differentially_consistent(
        cx in 0.3..1.2_f64, cy in 2.1..2.5_f64, cz in -0.9..-0.5_f64,
        radius in 0.0..0.4_f64, pitch in -0.2..0.2_f64, period in 1.0..8.0_f64,
        ramp in 0.0..3.0_f64, u in 0.01..0.99_f64,
    ) {
        let h = Helix {
            centre: Vec3::new(cx, cy, cz),
            radius,
            pitch,
            period,
            duration: 10.0,
            ramp,
        };
        check_derivatives(&h, &[u * 10.0]);
        proptest::prop_assert!(h.at(0.0).xd.norm() < 1e-15 || ramp == 0.0);
        let p = PointToPoint {
            start: h.at(0.0).x,
            end: h.at(3.0).x,
            move_time: period,
            hold: 0.0,
        };
        check_derivatives(&p, &[u * period]);
        proptest::prop_assert!(p.at(0.0).xd.norm() == 0.0);
    }
}

#[test]
fn moves_are_consistent_and_rest_to_rest() {
    let p = PointToPoint {
        start: Vec3::new(0.5, 2.2, -0.8),
        end: Vec3::new(1.0, 2.4, -0.6),
        move_time: 2.0,
        hold: 0.5,
    };
    check_derivatives(&p, &[0.1, 1.0, 1.7]);
    assert_eq!(p.at(0.0).xd, Vec3::zeros());
    assert!((p.at(2.2).x - p.end).norm() < 1e-15);
    let l = StraightLine {
        start: p.start,
        end: p.end,
        speed: 0.2,
        ramp: 0.5,
    };
    check_derivatives(&l, &[0.2, 0.5, 1.0, l.duration() - 0.3]);
    assert!((l.at(l.duration()).x - l.end).norm() < 1e-12);
    assert!(l.at(l.duration()).xd.norm() < 1e-12);
    assert!((l.at(1.0).xd.norm() - 0.2).abs() < 1e-12);
    let too_short = TrajectorySpec::StraightLine(StraightLine { speed: 5.0, ..l });
    assert!(matches!(
        too_short.validate(),
        Err(SimulationError::InvalidConfig { .. })
    ));
}

#[test]
fn sampling_at_the_control_rate() {
    let s = sample(&Helix::default(), 1000.0).unwrap();
    assert_eq!(s.len(), 20_001);
    assert!((s[1234].t - 1.234).abs() < 1e-12);
    assert!(sample(&Helix::default(), 0.0).is_err());
}

fn nominal() -> ChainModel {
    ChainModel::nonparallel(&samples::ideal())
}

#[test]
fn trajectory_check_names_the_first_bad_sample() {
    // A line from the middle of the workspace far down in z: links become perpendicular to
    // their tracks or unreachable somewhere along the way.
    let line = StraightLine {
        start: Vec3::new(0.75, 2.3, -0.7),
        end: Vec3::new(0.75, 2.3, -4.0),
        speed: 0.5,
        ramp: 0.5,
    };
    let rate = 100.0;
    let s = sample(&line, rate).unwrap();
    let model = nominal();
    let options = CheckOptions::default();
    let err = generate(&ReferenceModel::Chain(model.clone()), &s, &options).unwrap_err();
    let SimulationError::Trajectory {
        index,
        time,
        reason,
    } = err
    else {
        panic!("expected a trajectory error, got {err:?}");
    };
    assert!(index > 0, "the start is fine");
    assert!((time - index as f64 / rate).abs() < 1e-12);
    // The previous sample passes, this one fails with the same reason.
    assert!(chain_reference(&model, &s[index - 1], &options).is_ok());
    assert_eq!(
        chain_reference(&model, &s[index], &options).unwrap_err(),
        reason
    );
    // The same for the general model.
    let robot = samples::sec2d_test();
    let err = generate(&ReferenceModel::General(robot), &s, &options).unwrap_err();
    assert!(matches!(err, SimulationError::Trajectory { index: i, .. } if i > 0));
    // A non-finite sample is named as such.
    let mut bad = s[..3].to_vec();
    bad[2].xd.y = f64::NAN;
    let err = generate(&ReferenceModel::Chain(model), &bad, &options).unwrap_err();
    assert!(matches!(
        err,
        SimulationError::Trajectory {
            index: 2,
            reason: SampleFault::NonFinite,
            ..
        }
    ));
}

#[test]
fn the_stroke_margin_is_checked() {
    let model = nominal();
    let x = Vec3::new(0.75, 2.3, -0.7);
    let q = chain::inverse(&model, &x).unwrap();
    let stroke = model.chains()[0].stroke;
    // Ask for a margin just larger than cart 1's distance to its nearer stroke end.
    let margin = (q[0] - stroke[0]).min(stroke[1] - q[0]) + 1e-6;
    let options = CheckOptions {
        stroke_margin: margin,
        ..CheckOptions::default()
    };
    let s = TrajectorySample {
        t: 0.0,
        x,
        xd: Vec3::zeros(),
        xdd: Vec3::zeros(),
    };
    assert!(matches!(
        chain_reference(&model, &s, &options),
        Err(SampleFault::StrokeMargin { .. })
    ));
}

/// Finite-difference check of a reference's velocity and acceleration.
fn check_reference_derivatives(r: &[JointReference], dt: f64) {
    for k in (1..r.len() - 1).step_by(37) {
        let v = (r[k + 1].q - r[k - 1].q) / (2.0 * dt);
        let a = (r[k + 1].qd - r[k - 1].qd) / (2.0 * dt);
        // dt = 1e-3 s: truncation dt²·q'''/6 with |q'''| < 10 m/s³ gives < 2e-6.
        assert!((v - r[k].qd).norm() < 2e-6, "k = {k}: {} vs {}", r[k].qd, v);
        assert!(
            (a - r[k].qdd).norm() < 2e-5,
            "k = {k}: {} vs {}",
            r[k].qdd,
            a
        );
    }
}

#[test]
fn references_are_consistent_with_their_models() {
    let h = Helix {
        duration: 3.0,
        ..Helix::default()
    };
    let s = sample(&h, 1000.0).unwrap();
    let options = CheckOptions::default();
    let model = nominal();
    let r = generate(&ReferenceModel::Chain(model.clone()), &s, &options).unwrap();
    check_reference_derivatives(&r, 1e-3);
    for (ri, si) in r.iter().zip(&s).step_by(101) {
        assert!((chain::forward(&model, &ri.q).unwrap() - si.x).norm() < 1e-10);
    }
    let robot = samples::sec2d_test();
    let r = generate(&ReferenceModel::General(robot.clone()), &s, &options).unwrap();
    check_reference_derivatives(&r, 1e-3);
    for (ri, si) in r.iter().zip(&s).step_by(101) {
        assert!((ri.pose.unwrap().tcp(&robot) - si.x).norm() < 1e-10);
    }
    // Warm and cold starts agree.
    let cold = general_reference(&robot, &s[1500], &mut Workspace::default(), &options).unwrap();
    assert!((cold.q - r[1500].q).norm() < 1e-10);
}

/// The free harmonic oscillator $m\ddot q = -kq$: RK4's global error falls as $h^4$.
#[test]
fn rk4_has_fourth_order_convergence() {
    let (m, k) = (2.0_f64, 800.0_f64);
    let w = (k / m).sqrt(); // 20 rad/s
    let mut plant = CartPlant {
        stiffness: Vec3::repeat(k),
        ..CartPlant::free(m)
    };
    let start = CartState {
        q: Vec3::new(0.01, 0.02, -0.03),
        qd: Vec3::zeros(),
    };
    let t_end = 1.0;
    let mut errors = Vec::new();
    for substeps in [100, 200, 400, 800] {
        let s = integrate(&mut plant, 0.0, &start, &Vec3::zeros(), t_end, substeps).unwrap();
        let exact = start.q * (w * t_end).cos();
        errors.push((s.q - exact).norm());
    }
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        // 2⁴ = 16 in the asymptotic range; ω h = 0.2 … 0.025 is close enough for 14.5–17.
        assert!(
            (14.5..17.0).contains(&ratio),
            "ratio {ratio}, errors {errors:?}"
        );
    }
}

fn still_reference(n: usize, dt: f64) -> (Vec<TrajectorySample>, Vec<JointReference>) {
    let traj = (0..n)
        .map(|k| TrajectorySample {
            t: k as f64 * dt,
            x: Vec3::zeros(),
            xd: Vec3::zeros(),
            xdd: Vec3::zeros(),
        })
        .collect::<Vec<_>>();
    let reference = traj
        .iter()
        .map(|s| JointReference {
            t: s.t,
            q: s.x,
            qd: s.xd,
            qdd: s.xdd,
            pose: None,
        })
        .collect();
    (traj, reference)
}

/// Integral action: a constant disturbance is rejected and the PID force converges to it; a
/// start-up offset decays without much overshoot (triple pole at −30 rad/s for m = 30 kg).
#[test]
fn pid_rejects_a_constant_force_and_is_well_damped() {
    let dt = 1e-3;
    let bias = Vec3::new(100.0, -50.0, 200.0);
    let mut plant = CartPlant {
        bias,
        ..CartPlant::free(30.0)
    };
    let mut pid = Pid::new(PidGains::default(), dt).unwrap();
    let (traj, reference) = still_reference(3001, dt);
    let offset = Vec3::new(1e-3, -1e-3, 5e-4);
    let options = RunOptions {
        initial_offset: offset,
        settling_time: 2.0,
        ..RunOptions::default()
    };
    let res = run(
        &mut plant,
        &mut pid,
        &mut NoFeedforward,
        &traj,
        &reference,
        &options,
    )
    .unwrap();
    let last = res.log.samples.last().unwrap();
    // After 3 s the loop is settled to round-off: e^{-90}-small transients.
    assert!((last.tau_pid + bias).norm() < 1e-6, "{}", last.tau_pid);
    assert!(last.cart_error.norm() < 1e-9);
    assert!(res.summary.cart_error_max.iter().all(|e| *e < 1e-7));
    // Well damped: the error never exceeds twice the initial offset plus the disturbance's
    // deflection and is below 1 % of it after 0.5 s.
    let early = res.log.samples[500].cart_error;
    assert!(early.amax() < 0.01 * 1e-3 + 1e-5, "{early}");
    assert!(res.summary.cart_error_max_total < 5e-3);
}

/// The default gains stay stable for effective masses below $9 \cdot 30 = 270$ kg
/// (Routh–Hurwitz $k_d k_p > m k_i$) and go unstable above.
#[test]
fn default_gains_are_stable_below_the_routh_hurwitz_mass() {
    let dt = 1e-3;
    let (traj, reference) = still_reference(6001, dt);
    let final_error = |m: f64| {
        let mut plant = CartPlant::free(m);
        let mut pid = Pid::new(PidGains::default(), dt).unwrap();
        let options = RunOptions {
            initial_offset: Vec3::new(1e-3, 0.0, 0.0),
            divergence: gantry_tau::simulation::DivergenceLimits {
                max_tracking_error: 1.0,
                ..Default::default()
            },
            ..RunOptions::default()
        };
        match run(
            &mut plant,
            &mut pid,
            &mut NoFeedforward,
            &traj,
            &reference,
            &options,
        ) {
            Ok(r) => r.log.samples.last().unwrap().cart_error.amax(),
            Err(_) => f64::INFINITY,
        }
    };
    for m in [10.0, 30.0, 100.0, 200.0] {
        assert!(final_error(m) < 1e-6, "m = {m}: {}", final_error(m));
    }
    // Above the bound the oscillation grows from 1 mm.
    assert!(final_error(400.0) > 1e-3, "{}", final_error(400.0));
}

#[test]
fn exact_feedforward_leaves_the_pid_nothing_to_do() {
    let dt = 1e-3;
    let mass = Vec3::new(25.0, 30.0, 35.0);
    let bias = Vec3::new(10.0, 0.0, -120.0);
    let mut plant = CartPlant {
        mass,
        bias,
        ..CartPlant::free(1.0)
    };
    // The cart plant's "kinematics" is the identity: the TCP reference is the cart reference.
    let h = Helix {
        duration: 8.0,
        ..Helix::default()
    };
    let traj = sample(&h, 1.0 / dt).unwrap();
    let reference: Vec<JointReference> = traj
        .iter()
        .map(|s| JointReference {
            t: s.t,
            q: s.x,
            qd: s.xd,
            qdd: s.xdd,
            pose: None,
        })
        .collect();
    let mut ff = CartFeedforward { mass, bias: -bias };
    let mut pid = Pid::new(PidGains::default(), dt).unwrap();
    let res = run(
        &mut plant,
        &mut pid,
        &mut ff,
        &traj,
        &reference,
        &RunOptions::default(),
    )
    .unwrap();
    // The hold error of the compensated feedforward is O(dt²·τ̈) ≈ 1e-6·30 kg·1 m/s⁴: µN level.
    assert!(
        res.summary.pid_force_max_overall < 1e-3,
        "{:?}",
        res.summary
    );
    assert!(res.summary.tcp_error_max < 1e-7);
    // Without the compensation the hold error is about m·|x'''|·dt/2 ≈ 30·0.3·5e-4 ≈ 5e-3 N.
    let plain = run(
        &mut plant,
        &mut pid,
        &mut ff,
        &traj,
        &reference,
        &RunOptions {
            zoh_compensation: false,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(plain.summary.pid_force_max_overall > 10.0 * res.summary.pid_force_max_overall);
}

#[test]
fn anti_windup_stops_the_integrator_in_saturation() {
    let gains = PidGains {
        output_limit: 50.0,
        ..PidGains::default()
    };
    let mut pid = Pid::new(gains, 1e-3).unwrap();
    let r = JointReference {
        t: 0.0,
        q: Vec3::new(0.1, -0.1, 0.0),
        qd: Vec3::zeros(),
        qdd: Vec3::zeros(),
        pose: None,
    };
    let mut u = Vec3::zeros();
    for k in 0..1000 {
        u = pid.command(k as f64 * 1e-3, &Vec3::zeros(), &Vec3::zeros(), &r);
    }
    assert_eq!(u, Vec3::new(50.0, -50.0, 0.0));
    // Carts 1 and 2 saturated from the first call: no integration; cart 3 has no error.
    assert_eq!(pid.integral(), Vec3::zeros());
    pid.reset();
    let small = JointReference {
        q: Vec3::new(1e-5, 0.0, 0.0),
        ..r
    };
    pid.command(0.0, &Vec3::zeros(), &Vec3::zeros(), &small);
    assert!((pid.integral().x - 1e-8).abs() < 1e-20);
}

#[test]
fn divergence_is_reported_with_its_time() {
    let dt = 1e-3;
    let (traj, reference) = still_reference(2001, dt);
    let mut plant = CartPlant::free(25.0);
    // kd = 1e6 N s/m on 25 kg at 1 kHz: the discrete derivative loop is violently unstable.
    let absurd = PidGains {
        kd: 1e6,
        output_limit: 1e12,
        ..PidGains::default()
    };
    let mut pid = Pid::new(absurd, dt).unwrap();
    let options = RunOptions {
        initial_offset: Vec3::new(1e-6, 0.0, 0.0),
        force_limit: 1e12,
        ..RunOptions::default()
    };
    let err = run(
        &mut plant,
        &mut pid,
        &mut NoFeedforward,
        &traj,
        &reference,
        &options,
    )
    .unwrap()
    .completed()
    .unwrap_err();
    let SimulationError::Diverged { time, reason } = err else {
        panic!("expected divergence, got {err:?}");
    };
    assert!(time > 0.0 && time < 0.2, "time {time}");
    assert!(matches!(
        reason,
        DivergenceReason::TrackingError { cart: 1, .. }
    ));
    // A tracking-error limit below the initial offset stops the run at t = 0.
    let mut pid = Pid::new(PidGains::default(), dt).unwrap();
    let strict = RunOptions {
        initial_offset: Vec3::new(0.0, 0.0, 1e-3),
        divergence: gantry_tau::simulation::DivergenceLimits {
            max_tracking_error: 5e-4,
            ..Default::default()
        },
        ..RunOptions::default()
    };
    let err = run(
        &mut plant,
        &mut pid,
        &mut NoFeedforward,
        &traj,
        &reference,
        &strict,
    )
    .unwrap()
    .completed()
    .unwrap_err();
    assert!(matches!(
        err,
        SimulationError::Diverged {
            time: 0.0,
            reason: DivergenceReason::TrackingError { cart: 3, .. }
        }
    ));
}

/// A cart pushed by a constant force without feedback leaves its stroke at the analytic time
/// $t = \sqrt{2(q_{max} + \text{margin})\,m/F}$.
#[test]
fn leaving_the_stroke_is_detected_at_the_right_time() {
    let dt = 1e-3;
    let (traj, reference) = still_reference(3001, dt);
    let (m, f) = (30.0_f64, 60.0_f64);
    let mut plant = CartPlant {
        bias: Vec3::new(0.0, f, 0.0),
        strokes: [[-1.0, 1.0]; 3],
        ..CartPlant::free(m)
    };
    let off = PidGains {
        kp: 0.0,
        ki: 0.0,
        kd: 0.0,
        ..PidGains::default()
    };
    let mut pid = Pid::new(off, dt).unwrap();
    let options = RunOptions {
        divergence: gantry_tau::simulation::DivergenceLimits {
            stroke_margin: 0.05,
            max_tracking_error: 10.0,
        },
        ..RunOptions::default()
    };
    let err = run(
        &mut plant,
        &mut pid,
        &mut NoFeedforward,
        &traj,
        &reference,
        &options,
    )
    .unwrap()
    .completed()
    .unwrap_err();
    let SimulationError::Diverged { time, reason } = err else {
        panic!("expected divergence, got {err:?}");
    };
    let expected = (2.0 * 1.05 * m / f).sqrt();
    // Detected at the first control sample after the crossing.
    assert!(
        time >= expected && time < expected + dt,
        "{time} vs {expected}"
    );
    assert!(matches!(
        reason,
        DivergenceReason::OutOfStroke { cart: 2, .. }
    ));
}

#[test]
fn log_columns_and_summary_window() {
    let dt = 1e-3;
    let (traj, reference) = still_reference(1001, dt);
    let mut plant = CartPlant {
        bias: Vec3::new(0.0, 30.0, 0.0),
        ..CartPlant::free(30.0)
    };
    let mut pid = Pid::new(PidGains::default(), dt).unwrap();
    let res = run(
        &mut plant,
        &mut pid,
        &mut NoFeedforward,
        &traj,
        &reference,
        &RunOptions {
            settling_time: 0.5,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert_eq!(res.log.samples.len(), 1001);
    assert_eq!(res.summary.samples, 501);
    let row = res.log.samples[700].values();
    assert_eq!(row.len(), gantry_tau::simulation::log::COLUMNS.len());
    assert_eq!(row[0], res.log.samples[700].t);
    assert_eq!(row[14], res.log.samples[700].tau_pid.y);
    // The PID holds the 30 N disturbance on cart 2 after settling.
    assert!((res.summary.pid_force_max[1] - 30.0).abs() < 0.05);
    assert!(res.summary.pid_force_max[0] < 1e-9);
}

// ---- The general-model plant (sec2d-test) and the model feedforwards ----

mod general_plant {
    use gantry_tau::dynamics::Friction;
    use gantry_tau::math::Vec3;
    use gantry_tau::robot::{ChainModel, samples};
    use gantry_tau::simulation::{
        DivergenceReason, FeedforwardModel, Helix, PidGains, ReferenceModel, RunOptions,
        SimulationConfig, SimulationError, SimulationResult, TrajectorySpec, simulate,
    };

    /// The paper's experiment shortened to 7 s (the loop settles in < 1 s; the window
    /// 4–7 s covers three quarters of a turn) to keep the test suite fast.
    fn short(config: SimulationConfig) -> SimulationConfig {
        SimulationConfig {
            trajectory: TrajectorySpec::Helix(Helix {
                duration: 7.0,
                ..Helix::default()
            }),
            run: RunOptions {
                settling_time: 4.0,
                ..config.run
            },
            ..config
        }
    }

    fn run(config: SimulationConfig) -> SimulationResult {
        simulate(&short(config)).expect("the experiment runs")
    }

    fn exact() -> SimulationConfig {
        let plant = samples::sec2d_test();
        SimulationConfig {
            reference: ReferenceModel::General(plant.clone()),
            feedforward: FeedforwardModel::General(plant),
            ..SimulationConfig::default()
        }
    }

    /// A feedback controller that counts its calls and commands nothing.
    #[derive(Default)]
    struct Silent {
        resets: usize,
        calls: usize,
    }

    impl gantry_tau::simulation::Controller for Silent {
        fn reset(&mut self) {
            self.resets += 1;
        }
        fn command(
            &mut self,
            _t: f64,
            _q: &Vec3,
            _qd: &Vec3,
            _r: &gantry_tau::simulation::JointReference,
        ) -> Vec3 {
            self.calls += 1;
            Vec3::zeros()
        }
    }

    /// `simulate` is `simulate_with` the configured PID; another controller takes its place
    /// (reset once, called once per sample, its output in the log's `tau_pid`).
    #[test]
    fn simulate_with_takes_any_controller() {
        let config = SimulationConfig {
            trajectory: TrajectorySpec::Helix(Helix {
                duration: 1.0,
                ..Helix::default()
            }),
            run: RunOptions {
                settling_time: 0.5,
                ..RunOptions::default()
            },
            ..exact()
        };
        let mut pid = gantry_tau::simulation::Pid::new(config.gains, 1.0 / config.control_rate)
            .expect("default gains");
        let with_pid = gantry_tau::simulation::simulate_with(&config, &mut pid).expect("runs");
        assert_eq!(with_pid, simulate(&config).expect("runs"));
        let mut silent = Silent::default();
        let open_loop = gantry_tau::simulation::simulate_with(&config, &mut silent)
            .expect("runs")
            .completed()
            .expect("completes");
        assert_eq!((silent.resets, silent.calls), (1, 1001));
        assert!(
            open_loop
                .log
                .samples
                .iter()
                .all(|s| s.tau_pid == Vec3::zeros())
        );
        assert!(open_loop.log.samples.iter().all(|s| s.tau == s.tau_ff));
        // The exact feedforward alone tracks (the matched start), to the hold error.
        assert!(
            open_loop.summary.tcp_error_max < 1e-5,
            "{:?}",
            open_loop.summary
        );
        assert_ne!(open_loop.log, with_pid.log);
    }

    /// Plant and model agree: the PID has nothing to correct but the numerical noise.
    #[test]
    fn general_feedforward_of_the_true_plant_leaves_only_noise() {
        let r = run(exact());
        let s = &r.summary;
        // The requirement is 0.1 N; what is left is the O(dt²) hold error and the Newton
        // tolerance (measured ~1e-5 N), against feedforward forces of 60–170 N.
        assert!(s.pid_force_max_overall <= 0.1, "{s:?}");
        assert!(s.pid_force_max_overall <= 1e-3, "{s:?}");
        assert!(s.ff_force_max.iter().all(|f| *f > 50.0), "{s:?}");
        // The TCP follows the reference to far below a micrometre.
        assert!(s.tcp_error_max < 1e-8, "{s:?}");
    }

    /// The paper's model of the nominal robot on the test robot: the model error the PID must
    /// supply is a few newtons (the tracks turned by ±1° tilt the Jacobian), well above the
    /// exact model's noise and below the paper's 0–60 N (see the report for why).
    #[test]
    fn paper_feedforward_leaves_newtons_to_the_pid() {
        let paper = run(SimulationConfig::default());
        let s = &paper.summary;
        assert!(
            (1.0..10.0).contains(&s.pid_force_max_overall),
            "PID force {s:?}"
        );
        // The nominal kinematics put the TCP centimetres off (carts ~2.5 m along 1°-turned
        // tracks), while the carts follow their references to micrometres.
        assert!((0.01..0.08).contains(&s.tcp_error_rms), "{s:?}");
        assert!(s.cart_error_max.iter().all(|e| *e < 1e-4), "{s:?}");
        // The gravity vector as printed (errata T1/T2) is off by ~100–200 N.
        let nominal = ChainModel::nonparallel(&samples::ideal());
        let printed = run(SimulationConfig {
            feedforward: FeedforwardModel::PaperPrinted(nominal),
            ..SimulationConfig::default()
        });
        assert!(
            printed.summary.pid_force_max_overall > 50.0,
            "{:?}",
            printed.summary
        );
        // Better models buy less PID effort: the non-parallel model of the true robot beats the
        // paper's (parallel-projected) model of it.
        let true_np = ChainModel::nonparallel(&samples::sec2d_test());
        let paper_true = run(SimulationConfig::with_model(&true_np));
        let nonpar_true = run(SimulationConfig {
            feedforward: FeedforwardModel::Nonparallel(true_np.clone()),
            ..SimulationConfig::with_model(&true_np)
        });
        assert!(
            nonpar_true.summary.pid_force_max_overall
                < 0.5 * paper_true.summary.pid_force_max_overall,
            "{:?} vs {:?}",
            nonpar_true.summary,
            paper_true.summary
        );
    }

    /// A 1 mm start-up offset makes the carts oscillate at first and has decayed after the
    /// settling time.
    #[test]
    fn an_initial_offset_decays() {
        let base = run(exact());
        let mut cfg = exact();
        cfg.run.initial_offset = Vec3::new(1e-3, -1e-3, 1e-3);
        let off = run(cfg);
        assert!((off.summary.cart_error_max_total - 1e-3).abs() < 2e-4);
        // PID effort at the start (the first 0.1 s) is of the order of kp·1 mm = 81 N.
        let start_max = off.log.samples[..100]
            .iter()
            .map(|s| s.tau_pid.amax())
            .fold(0.0, f64::max);
        assert!(start_max > 50.0, "{start_max}");
        // After settling the difference to the matched start is gone (transient ~e^{-120}).
        assert!(
            (off.summary.pid_force_max_overall - base.summary.pid_force_max_overall).abs() < 1e-3
        );
        assert!(off.summary.cart_error_max.iter().all(|e| *e < 1e-9));
    }

    /// Unmodelled viscous friction in the plant is supplied by the PID: after settling
    /// $\tau_{PID} \approx b\,\dot q_{ref}$.
    #[test]
    fn pid_supplies_unmodelled_friction() {
        let b = [40.0, 60.0, 80.0];
        let mut cfg = exact();
        cfg.friction = Friction {
            viscous: b,
            ..Friction::default()
        };
        let r = run(cfg);
        let dt = 1e-3;
        let mut worst = 0.0_f64;
        for k in 4000..r.log.samples.len() - 1 {
            let s = &r.log.samples[k];
            // Reference velocity by central difference of the logged reference.
            let qd = (r.log.samples[k + 1].q_ref - r.log.samples[k - 1].q_ref) / (2.0 * dt);
            for i in 0..3 {
                worst = worst.max((s.tau_pid[i] - b[i] * qd[i]).abs());
            }
        }
        // Friction forces are up to ~27 N and vary slowly (4 s period); the PID's lag behind
        // them (measured 0.03 N) plus the finite-difference error of q̇_ref stay below 0.1 N.
        assert!(worst < 0.1, "worst {worst}");
        assert!(r.summary.pid_force_max_overall > 5.0);
    }

    /// A controller that commands nothing until its `at`-th call, then `value` on cart 2.
    struct Broken {
        calls: usize,
        at: usize,
        value: f64,
    }

    impl gantry_tau::simulation::Controller for Broken {
        fn reset(&mut self) {
            self.calls = 0;
        }
        fn command(
            &mut self,
            _t: f64,
            _q: &Vec3,
            _qd: &Vec3,
            _r: &gantry_tau::simulation::JointReference,
        ) -> Vec3 {
            self.calls += 1;
            if self.calls > self.at {
                Vec3::new(0.0, self.value, 0.0)
            } else {
                Vec3::zeros()
            }
        }
    }

    /// A NaN or infinite command ends the run, typed, at its sample: never clamped (inf) nor
    /// integrated into a NaN state whose short log summarises as perfect tracking (NaN).
    #[test]
    fn a_non_finite_command_ends_the_run_as_diverged_at_its_sample() {
        let config = SimulationConfig {
            trajectory: TrajectorySpec::Helix(Helix {
                duration: 1.0,
                ..Helix::default()
            }),
            run: RunOptions {
                settling_time: 0.5,
                ..RunOptions::default()
            },
            ..exact()
        };
        for (at, value) in [
            (0, f64::NAN),
            (700, f64::NAN),
            (3, f64::INFINITY),
            (600, -f64::INFINITY),
        ] {
            let mut c = Broken {
                calls: 0,
                at,
                value,
            };
            let r = gantry_tau::simulation::simulate_with(&config, &mut c).expect("runs");
            assert_eq!(
                r.log.samples.len(),
                at,
                "the log ends before the bad command"
            );
            match &r.termination {
                gantry_tau::simulation::Termination::Diverged {
                    time,
                    reason:
                        DivergenceReason::NonFiniteCommand {
                            cart: 2, feedback, ..
                        },
                } => {
                    assert!((time - at as f64 * 1e-3).abs() < 1e-9, "{time}");
                    assert!(feedback.is_nan() == value.is_nan());
                }
                other => panic!("{at} {value}: {other:?}"),
            }
            assert!(
                r.log
                    .samples
                    .iter()
                    .all(|s| s.tau.iter().all(|f| f.is_finite()))
            );
            assert!(matches!(
                r.completed(),
                Err(SimulationError::Diverged {
                    reason: DivergenceReason::NonFiniteCommand { .. },
                    ..
                })
            ));
        }
    }

    #[test]
    fn divergence_on_the_general_plant_is_reported_with_its_time() {
        let mut cfg = exact();
        cfg.gains = PidGains {
            kp: 1e9,
            output_limit: 1e12,
            ..PidGains::default()
        };
        cfg.run.force_limit = 1e12;
        cfg.run.initial_offset = Vec3::new(1e-6, 0.0, 0.0);
        let result = simulate(&short(cfg)).unwrap();
        assert!(
            !result.log.samples.is_empty(),
            "the log up to the divergence is kept"
        );
        let err = result.completed().unwrap_err();
        let SimulationError::Diverged { time, reason } = err else {
            panic!("expected divergence, got {err:?}");
        };
        assert!(time > 0.0 && time < 1.0, "{time}");
        assert!(matches!(
            reason,
            DivergenceReason::TrackingError { .. }
                | DivergenceReason::NonFinite
                | DivergenceReason::Plant { .. }
        ));
    }

    #[test]
    fn an_unreachable_helix_is_rejected_before_running() {
        let cfg = SimulationConfig {
            trajectory: TrajectorySpec::Helix(Helix {
                radius: 1.5,
                ..Helix::default()
            }),
            ..SimulationConfig::default()
        };
        let err = simulate(&cfg).unwrap_err();
        assert!(
            matches!(err, SimulationError::Trajectory { index, .. } if index > 0),
            "{err:?}"
        );
        assert!(err.to_string().contains("t = "), "{err}");
    }

    /// The plant's warm start only picks Newton's starting point: a plant reused from another
    /// run (far away) gives the same trajectory as a fresh one.
    #[test]
    fn warm_start_does_not_change_the_result() {
        use gantry_tau::simulation::reference::generate;
        use gantry_tau::simulation::trajectory::sample;
        use gantry_tau::simulation::{GeneralFeedforward, GeneralPlant, Pid, run as run_loop};
        let robot = samples::sec2d_test();
        let reference_model = ReferenceModel::General(robot.clone());
        let helix = |x: f64| Helix {
            centre: Vec3::new(x, 2.3, -0.7),
            duration: 1.0,
            ramp: 0.5,
            ..Helix::default()
        };
        let go = |plant: &mut GeneralPlant, x: f64| {
            let s = sample(&helix(x), 1000.0).unwrap();
            let r = generate(&reference_model, &s, &Default::default()).unwrap();
            let mut pid = Pid::new(PidGains::default(), 1e-3).unwrap();
            let mut ff = GeneralFeedforward::new(robot.clone());
            let options = RunOptions {
                initial_offset: Vec3::new(1e-3, 0.0, -1e-3),
                ..RunOptions::default()
            };
            run_loop(plant, &mut pid, &mut ff, &s, &r, &options).unwrap()
        };
        let mut reused = GeneralPlant::new(robot.clone(), Friction::default());
        go(&mut reused, 0.4);
        let a = go(&mut reused, 1.1);
        let b = go(
            &mut GeneralPlant::new(robot.clone(), Friction::default()),
            1.1,
        );
        for (x, y) in a.log.samples.iter().zip(&b.log.samples) {
            // Both converge Newton to 1e-13 m² from different starts: positions agree to
            // round-off amplified over 1000 steps.
            assert!((x.q - y.q).amax() < 1e-12, "{} vs {}", x.q, y.q);
        }
    }

    /// The chain-model feedforwards are the exact inverse of the chain-model plant: the paper's
    /// model on a parallel-track plant, the non-parallel one on a non-parallel plant.
    #[test]
    fn chain_feedforwards_invert_the_chain_plant() {
        use gantry_tau::simulation::reference::generate;
        use gantry_tau::simulation::trajectory::sample;
        use gantry_tau::simulation::{
            ChainPlant, Feedforward, NonparallelFeedforward, PaperFeedforward, Pid, run as run_loop,
        };
        let np = ChainModel::nonparallel(&samples::lth_prototype());
        let par = ChainModel::parallel(&samples::lth_prototype(), None).unwrap();
        let s = sample(
            &Helix {
                duration: 3.0,
                ramp: 1.0,
                ..Helix::default()
            },
            1000.0,
        )
        .unwrap();
        let cases: [(ChainModel, Box<dyn Feedforward>); 2] = [
            (np.clone(), Box::new(NonparallelFeedforward(np.clone()))),
            (par.clone(), Box::new(PaperFeedforward::new(&par).unwrap())),
        ];
        for (model, mut ff) in cases {
            let r = generate(
                &ReferenceModel::Chain(model.clone()),
                &s,
                &Default::default(),
            )
            .unwrap();
            let mut plant = ChainPlant {
                model: model.clone(),
                friction: Friction::default(),
            };
            let mut pid = Pid::new(PidGains::default(), 1e-3).unwrap();
            let options = RunOptions {
                settling_time: 1.0,
                ..RunOptions::default()
            };
            let res = run_loop(&mut plant, &mut pid, ff.as_mut(), &s, &r, &options).unwrap();
            // Only the O(dt²) hold error remains (µN against ~100 N of feedforward).
            assert!(
                res.summary.pid_force_max_overall < 1e-3,
                "{:?}",
                res.summary
            );
            // Cart errors of ~1e-9 m from the same hold error map to the TCP one to one.
            assert!(res.summary.tcp_error_max < 1e-8, "{:?}", res.summary);
        }
        // The paper's model of a non-parallel chain model is its parallel projection.
        let projected = PaperFeedforward::new(&np).unwrap();
        assert_eq!(
            projected.model().layout(),
            gantry_tau::robot::TrackLayout::Parallel
        );
    }
}

/// Every evaluation of the warm-started general plant (pose prediction, reused pivot order,
/// the FK kept from `tcp`) equals a cold evaluation of the general dynamics to round-off, at
/// helix speeds, at rest and at speeds so small that the prediction's 1/|q̇|² would overflow.
#[test]
fn the_warm_started_plant_equals_cold_evaluations() {
    use gantry_tau::dynamics::Friction;
    use gantry_tau::dynamics::general;
    use gantry_tau::kinematics::{Workspace, general as kin};
    use gantry_tau::simulation::{GeneralPlant, Plant};
    let robot = samples::sec2d_test();
    let tau = Vec3::new(120.0, 60.0, 160.0);
    for speed in [0.4, 1e-3, 1e-160, 0.0] {
        let mut plant = GeneralPlant::new(robot.clone(), Friction::default());
        let mut q = Vec3::new(2.6, 2.5, 2.7);
        let qd = Vec3::new(0.7, -0.4, 0.6).normalize() * speed;
        plant.pose(&q).unwrap();
        let h = 2.5e-4;
        for k in 0..40 {
            let stage = q + qd * (0.5 * h * (k % 3) as f64);
            let warm = plant.acceleration(0.0, &stage, &qd, &tau).unwrap();
            let cold_state = kin::forward(&robot, &stage, &mut Workspace::default()).unwrap();
            let cold =
                general::forward(&robot, &cold_state.motion(&robot, &qd).unwrap(), &tau).unwrap();
            assert!(
                (warm - cold).norm() < 1e-9 * cold.norm(),
                "speed {speed} k {k}: {warm} vs {cold}"
            );
            q += qd * h;
        }
    }
}

/// Work and settling time are bounded: too many sub-steps, too many RK4 steps in total, or a
/// settling time that is not a finite time are configuration errors before anything runs.
#[test]
fn run_options_bound_the_work_and_the_settling_time() {
    use gantry_tau::simulation::run::{MAX_INTEGRATION_STEPS, MAX_SUBSTEPS};
    let dt = 1e-3;
    let (traj, reference) = still_reference(11, dt);
    let mut plant = CartPlant::free(10.0);
    let mut pid = Pid::new(PidGains::default(), dt).unwrap();
    let bad = [
        RunOptions {
            substeps: MAX_SUBSTEPS + 1,
            ..RunOptions::default()
        },
        RunOptions {
            settling_time: f64::NAN,
            ..RunOptions::default()
        },
        RunOptions {
            settling_time: f64::NEG_INFINITY,
            ..RunOptions::default()
        },
    ];
    for options in bad {
        let r = run(
            &mut plant,
            &mut pid,
            &mut NoFeedforward,
            &traj,
            &reference,
            &options,
        );
        assert!(
            matches!(r, Err(SimulationError::InvalidConfig { .. })),
            "{options:?}: {r:?}"
        );
    }
    let n = MAX_INTEGRATION_STEPS / MAX_SUBSTEPS + 2;
    let (traj, reference) = still_reference(n, dt);
    let options = RunOptions {
        substeps: MAX_SUBSTEPS,
        ..RunOptions::default()
    };
    let r = run(
        &mut plant,
        &mut pid,
        &mut NoFeedforward,
        &traj,
        &reference,
        &options,
    );
    let Err(SimulationError::InvalidConfig { field, reason }) = r else {
        panic!("{r:?}");
    };
    assert_eq!(field, "substeps");
    assert!(reason.contains("exceed the limit"), "{reason}");
}

/// The work of a run is known before it starts, and a run beyond a cap fails before anything
/// is computed (it used to sample the trajectory and generate the reference first: 4 × 10⁶
/// samples, seconds and about a gigabyte, before the RK4-step cap rejected them).
#[test]
fn the_work_of_a_run_is_checked_before_anything_runs() {
    use gantry_tau::simulation::run::MAX_INTEGRATION_STEPS;
    use gantry_tau::simulation::{SimulationConfig, Work, simulate};
    let config = SimulationConfig::default();
    assert_eq!(
        config.work().unwrap(),
        Work {
            samples: 20_001,
            integration_steps: 80_004
        }
    );
    let huge = SimulationConfig {
        trajectory: TrajectorySpec::Helix(Helix {
            duration: 4000.0,
            ..Helix::default()
        }),
        run: RunOptions {
            substeps: 1000,
            ..RunOptions::default()
        },
        ..SimulationConfig::default()
    };
    let started = std::time::Instant::now();
    let r = simulate(&huge);
    let Err(SimulationError::InvalidConfig { field, reason }) = &r else {
        panic!("{r:?}");
    };
    assert!(
        started.elapsed().as_secs_f64() < 0.5,
        "{:?}",
        started.elapsed()
    );
    assert_eq!(*field, "substeps");
    assert!(
        reason.contains(&format!("exceed the limit of {MAX_INTEGRATION_STEPS}")),
        "{reason}"
    );
    assert_eq!(
        huge.work().map_err(|e| e.to_string()),
        Err(r.unwrap_err().to_string())
    );
    // Non-finite or absurd rates and durations are configuration errors, not work.
    for (rate, duration) in [
        (f64::NAN, 1.0),
        (1e300, 1.0),
        (1e3, 1e300),
        (f64::INFINITY, 1.0),
    ] {
        let c = SimulationConfig {
            control_rate: rate,
            trajectory: TrajectorySpec::Helix(Helix {
                duration,
                ..Helix::default()
            }),
            ..SimulationConfig::default()
        };
        assert!(
            matches!(c.work(), Err(SimulationError::InvalidConfig { .. })),
            "{rate} Hz, {duration} s"
        );
    }
}

/// Measurement noise, encoder resolution and control delay (`RunOptions::measurement`).
mod measurement {
    use gantry_tau::dynamics::Friction;
    use gantry_tau::robot::{FrictionParams, samples};
    use gantry_tau::simulation::{
        FeedforwardModel, Helix, Measurement, ReferenceModel, RunOptions, SimulationConfig,
        SimulationResult, TrajectorySpec, simulate,
    };

    /// 2 s of the exact-model helix on sec2d-test, with `measurement`.
    fn run(measurement: Measurement) -> SimulationResult {
        let plant = samples::sec2d_test();
        let cfg = SimulationConfig {
            reference: ReferenceModel::General(plant.clone()),
            feedforward: FeedforwardModel::General(plant),
            trajectory: TrajectorySpec::Helix(Helix {
                duration: 2.0,
                ..Helix::default()
            }),
            run: RunOptions {
                settling_time: 1.0,
                measurement,
                ..RunOptions::default()
            },
            ..SimulationConfig::default()
        };
        simulate(&cfg).unwrap().completed().unwrap()
    }

    /// Without a measurement model the log's measured columns are the true ones.
    #[test]
    fn default_measures_exactly() {
        let r = run(Measurement::default());
        assert!(
            r.log
                .samples
                .iter()
                .all(|s| s.q_measured == s.q && s.tau_measured == s.tau)
        );
    }

    /// A delay of d samples applies the command of sample k − d at sample k (before: the
    /// first command, held).
    #[test]
    fn delay_shifts_the_applied_force() {
        let d = 3;
        let r = run(Measurement {
            delay: d,
            ..Measurement::default()
        });
        let s = &r.log.samples;
        for k in 0..s.len() {
            let j = k.saturating_sub(d);
            let command = s[j].tau_ff + s[j].tau_pid;
            assert!((s[k].tau - command).norm() < 1e-12, "sample {k}");
        }
    }

    /// Position noise of 1 µm: the measured positions scatter by 1 µm around the true ones
    /// (sample standard deviation within 5 %), reproducibly for a seed; force noise of 1 N on
    /// the logged force only; an encoder of 0.1 µm rounds every measured position.
    #[test]
    fn noise_and_resolution() {
        let m = Measurement {
            position_noise: 1e-6,
            force_noise: 1.0,
            encoder_resolution: 1e-7,
            delay: 0,
            seed: 7,
        };
        let a = run(m);
        let b = run(m);
        assert_eq!(a.log, b.log);
        let n = a.log.samples.len() as f64 * 3.0;
        let (mut sq, mut fq) = (0.0, 0.0);
        for s in &a.log.samples {
            sq += (s.q_measured - s.q).norm_squared();
            fq += (s.tau_measured - s.tau).norm_squared();
            for v in s.q_measured.iter() {
                let units = v / 1e-7;
                assert!(
                    (units - units.round()).abs() < 1e-6,
                    "{v} is not a multiple of 0.1 µm"
                );
            }
        }
        let (sq, fq) = ((sq / n).sqrt(), (fq / n).sqrt());
        assert!((sq / 1e-6 - 1.0).abs() < 0.05, "position noise {sq}");
        assert!((fq - 1.0).abs() < 0.05, "force noise {fq}");
    }

    /// The feedforward's friction term removes what the plant's friction leaves to the PID.
    #[test]
    fn feedforward_friction_compensates_the_plant() {
        let plant = samples::sec2d_test();
        let friction = FrictionParams {
            viscous: [40.0, 55.0, 30.0],
            coulomb: [12.0, 8.0, 15.0],
            offset: [0.0; 3],
            smoothing_velocity: 1e-3,
        };
        let base = SimulationConfig {
            friction: Friction::from(&friction),
            reference: ReferenceModel::General(plant.clone()),
            feedforward: FeedforwardModel::General(plant),
            trajectory: TrajectorySpec::Helix(Helix {
                duration: 6.0,
                ..Helix::default()
            }),
            ..SimulationConfig::default()
        };
        let without = simulate(&base).unwrap().completed().unwrap();
        let with = simulate(&SimulationConfig {
            feedforward_friction: Some(friction),
            ..base
        })
        .unwrap()
        .completed()
        .unwrap();
        let (a, b) = (
            without.summary.pid_force_rms_overall,
            with.summary.pid_force_rms_overall,
        );
        assert!(a > 10.0 && b < 0.05 * a, "without {a} N, with {b} N");
    }
}
