//! The time-optimal planner: every limit on every sample by an independent evaluation (forward
//! kinematics of the written cart positions, the general model's inverse dynamics), the
//! analytic optimum of a straight cart-space line, stops at corners, friction, typed errors.

use gantry_tau::dynamics::{Friction, general as gd};
use gantry_tau::kinematics::{Workspace, general as gk};
use gantry_tau::math::Vec3;
use gantry_tau::motion::joint_path::{Geometry, JointSpline};
use gantry_tau::motion::path::{Segment, TcpPath, helix};
use gantry_tau::motion::{Limits, Plan, PlanError, PlanOptions, plan};
use gantry_tau::robot::{Robot, samples};

fn anchor_limits() -> Limits {
    Limits {
        velocity: [1.5; 3],
        acceleration: [15.0; 3],
        force: [500.0; 3],
        tcp_speed: None,
        friction: None,
    }
}

fn helix_path() -> Vec<Geometry> {
    let path = TcpPath::new(helix([0.75, 2.3, -0.7], 0.2, 0.1, 2.0)).unwrap();
    vec![Geometry::Tcp {
        path,
        speed: vec![],
    }]
}

/// The largest value / limit over the plan's samples, recomputed from q, q̇, q̈ alone: FK of
/// q (cold workspace per call would be slow: warm from the previous sample), the exact inverse
/// dynamics, the friction on q̇.
fn independent_ratios(robot: &Robot, p: &Plan, limits: &Limits) -> [f64; 3] {
    let mut ws = Workspace::default();
    let fr = limits.friction.unwrap_or_default();
    let mut worst = [0.0_f64; 3];
    for s in &p.samples {
        let state = gk::forward(robot, &s.q, &mut ws).unwrap();
        let motion = state.motion(robot, &s.qd).unwrap();
        let tau = gd::inverse(robot, &motion, &s.qdd).unwrap() + fr.force(&s.qd);
        for j in 0..3 {
            worst[0] = worst[0].max(s.qd[j].abs() / limits.velocity[j]);
            worst[1] = worst[1].max(s.qdd[j].abs() / limits.acceleration[j]);
            worst[2] = worst[2].max(tau[j].abs() / limits.force[j]);
        }
    }
    worst
}

#[test]
fn the_helix_respects_every_limit_on_every_sample_and_lies_on_the_helix() {
    let robot = samples::sec2d_test();
    let limits = anchor_limits();
    let p = plan(&robot, &helix_path(), &limits, &PlanOptions::default()).unwrap();
    let worst = independent_ratios(&robot, &p, &limits);
    for (w, name) in worst.iter().zip(["velocity", "acceleration", "force"]) {
        assert!(*w <= 1.0 + 1e-9, "{name}: {w}");
    }
    // Time-optimal: some limit is reached (to the check's tightening).
    assert!(
        worst.iter().copied().fold(0.0, f64::max) > 0.999,
        "{worst:?}"
    );
    // On the path: every FK of the written q is on the helix (radius 0.2 m about its axis).
    let mut ws = Workspace::default();
    for s in p.samples.iter().step_by(7) {
        let tcp = gk::forward(&robot, &s.q, &mut ws).unwrap().tcp(&robot);
        let r = (tcp.x - 0.75).hypot(tcp.y - 2.3);
        assert!((r - 0.2).abs() < 1e-9, "radius {r} at t = {}", s.t);
    }
    let (first, last) = (p.samples[0], p.samples[p.samples.len() - 1]);
    assert_eq!(first.t, 0.0);
    assert!((last.t - p.duration).abs() < 1e-12);
    assert!(first.qd.norm() < 1e-12 && last.qd.norm() < 1e-9);
    // The samples are at the control rate.
    assert!((p.samples[1].t - 1e-3).abs() < 1e-15);
}

#[test]
fn a_straight_cart_space_line_takes_the_analytic_trapezoid_time() {
    let robot = samples::sec2d_test();
    let q0 = *gk::inverse(
        &robot,
        &Vec3::new(0.75, 2.3, -0.7),
        &mut Workspace::default(),
    )
    .unwrap()
    .q();
    let d = Vec3::new(0.3, -0.1, 0.2);
    let path = JointSpline::new(&[q0, q0 + d]).unwrap();
    let limits = Limits {
        velocity: [0.5, 1.0, 1.0],
        acceleration: [2.0, 10.0, 10.0],
        force: [1e6; 3],
        tcp_speed: None,
        friction: None,
    };
    let options = PlanOptions {
        grid: 2000,
        ..PlanOptions::default()
    };
    let p = plan(&robot, &[Geometry::Joint(path)], &limits, &options).unwrap();
    // Cart 1 binds: s-speed ≤ 0.5/(0.3/|d|), s-acceleration ≤ 2/(0.3/|d|).
    let len = d.norm();
    let v = 0.5 * len / 0.3;
    let a = 2.0 * len / 0.3;
    let exact = len / v + v / a;
    assert!(
        (p.duration - exact).abs() < 2e-3 * exact,
        "{} vs {exact}",
        p.duration
    );
    assert!(
        p.duration >= exact * (1.0 - 1e-9),
        "faster than the optimum"
    );
}

#[test]
fn friction_is_within_the_limits_and_costs_time() {
    let robot = samples::sec2d_test();
    let mut limits = anchor_limits();
    let rigid = plan(&robot, &helix_path(), &limits, &PlanOptions::default()).unwrap();
    limits.friction = Some(Friction {
        viscous: [40.0, 55.0, 30.0],
        coulomb: [12.0, 8.0, 15.0],
        ..Friction::default()
    });
    let p = plan(&robot, &helix_path(), &limits, &PlanOptions::default()).unwrap();
    let worst = independent_ratios(&robot, &p, &limits);
    assert!(worst[2] <= 1.0 + 1e-9, "{worst:?}");
    assert!(
        p.duration > rigid.duration,
        "{} vs {}",
        p.duration,
        rigid.duration
    );
    // The rigid plan, evaluated with the friction, exceeds the force limit.
    let rigid_with = independent_ratios(&robot, &rigid, &limits);
    assert!(rigid_with[2] > 1.0, "{rigid_with:?}");
}

#[test]
fn the_motion_stops_at_a_sharp_corner() {
    let robot = samples::sec2d_test();
    let l = |a: [f64; 3], b: [f64; 3]| Segment::Line { from: a, to: b };
    let path = TcpPath::new(vec![
        l([0.6, 2.2, -0.7], [0.9, 2.2, -0.7]),
        l([0.9, 2.2, -0.7], [0.9, 2.4, -0.7]),
    ])
    .unwrap();
    let pieces: Vec<Geometry> = path
        .split_at_corners()
        .into_iter()
        .map(|(path, _)| Geometry::Tcp {
            path,
            speed: vec![],
        })
        .collect();
    assert_eq!(pieces.len(), 2);
    let p = plan(&robot, &pieces, &anchor_limits(), &PlanOptions::default()).unwrap();
    assert_eq!(p.stops, vec![0.30000000000000004]);
    let near = p
        .samples
        .iter()
        .min_by(|a, b| (a.s - 0.3).abs().total_cmp(&(b.s - 0.3).abs()))
        .unwrap();
    assert!(near.sd < 0.02, "speed {} at the corner", near.sd);
}

#[test]
fn a_tcp_speed_limit_holds() {
    let robot = samples::sec2d_test();
    let mut limits = anchor_limits();
    limits.tcp_speed = Some(0.25);
    let p = plan(&robot, &helix_path(), &limits, &PlanOptions::default()).unwrap();
    let top = p.samples.iter().map(|s| s.tcp_speed).fold(0.0, f64::max);
    assert!(top <= 0.25 * (1.0 + 1e-9) && top > 0.249, "{top}");
}

#[test]
fn impossible_limits_and_paths_are_typed_errors() {
    let robot = samples::sec2d_test();
    let mut weak = anchor_limits();
    weak.force = [1.0; 3];
    assert!(matches!(
        plan(&robot, &helix_path(), &weak, &PlanOptions::default()),
        Err(PlanError::Infeasible { .. })
    ));
    let far = TcpPath::new(vec![Segment::Line {
        from: [0.75, 2.3, -0.7],
        to: [0.75, 2.3, 5.0],
    }])
    .unwrap();
    let err = plan(
        &robot,
        &[Geometry::Tcp {
            path: far,
            speed: vec![],
        }],
        &anchor_limits(),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, PlanError::Kinematics { s_m, .. } if s_m > 0.0),
        "{err}"
    );
    let mut bad = anchor_limits();
    bad.acceleration[1] = f64::NAN;
    assert!(matches!(
        plan(&robot, &helix_path(), &bad, &PlanOptions::default()),
        Err(PlanError::Option {
            field: "acceleration",
            ..
        })
    ));
    let zero_rate = PlanOptions {
        rate: 0.0,
        ..PlanOptions::default()
    };
    assert!(matches!(
        plan(&robot, &helix_path(), &anchor_limits(), &zero_rate),
        Err(PlanError::Option { field: "rate", .. })
    ));
    let huge_rate = PlanOptions {
        rate: 1e308,
        ..PlanOptions::default()
    };
    assert!(matches!(
        plan(&robot, &helix_path(), &anchor_limits(), &huge_rate),
        Err(PlanError::TooLarge {
            what: "samples",
            ..
        })
    ));
}

#[test]
fn the_path_derivatives_are_those_of_its_ik_by_finite_differences() {
    use gantry_tau::motion::joint_path::PathEvaluator;
    let robot = samples::sec2d_test();
    let geometry = &helix_path()[0];
    let mut eval = PathEvaluator::new(&robot, geometry);
    let h = 1e-4;
    for s in [0.1, 0.9, 1.7, 2.4] {
        let p = eval.at(s).unwrap();
        let (lo, hi) = (eval.at(s - h).unwrap(), eval.at(s + h).unwrap());
        let dq = (hi.q() - lo.q()) / (2.0 * h);
        let ddq = (hi.q() - p.q() * 2.0 + lo.q()) / (h * h);
        assert!((dq - p.dq).norm() < 1e-7 * p.dq.norm(), "q' at {s}");
        assert!(
            (ddq - p.ddq).norm() < 1e-4 * p.ddq.norm().max(1.0),
            "q'' at {s}"
        );
        // The force coefficients are the inverse dynamics: τ(q, q'ṡ, q'u + q''ṡ²).
        let (u, x) = (3.0, 1.7_f64);
        let motion = p.state.motion(&robot, &(p.dq * x.sqrt())).unwrap();
        let tau = gantry_tau::dynamics::general::inverse(&robot, &motion, &(p.dq * u + p.ddq * x))
            .unwrap();
        assert!(
            (tau - p.force(u, x)).norm() < 1e-9 * tau.norm(),
            "force at {s}"
        );
    }
}

#[test]
fn the_written_positions_are_the_ik_of_the_path_to_round_off() {
    let robot = samples::sec2d_test();
    let p = plan(
        &robot,
        &helix_path(),
        &anchor_limits(),
        &PlanOptions::default(),
    )
    .unwrap();
    let path = TcpPath::new(helix([0.75, 2.3, -0.7], 0.2, 0.1, 2.0)).unwrap();
    let mut ws = Workspace::default();
    let mut worst = 0.0_f64;
    for s in &p.samples {
        let ik = gk::inverse(&robot, &path.at(s.s)[0], &mut ws).unwrap();
        worst = worst.max((ik.q() - s.q).norm());
    }
    assert!(worst < 1e-11, "spline vs IK: {worst:e} m");
}
