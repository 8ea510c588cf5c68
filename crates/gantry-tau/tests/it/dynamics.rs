//! Tests of `gantry_tau::dynamics`: the paper's model (T1–T4 fixed), the non-parallel model and
//! the exact general model against each other, against the Lagrangian by finite differences,
//! energy conservation, friction.

use gantry_tau::KinematicsError;
use gantry_tau::dynamics::paper::GravityTerm;
use gantry_tau::dynamics::{DynamicsError, Friction, general, nonparallel, paper};
use gantry_tau::kinematics::general::{self as kin, PlatePose};
use gantry_tau::kinematics::{GeneralState, Motion, Workspace, general_diff};
use gantry_tau::math::{Mat3, Vec3};
use gantry_tau::robot::{ChainModel, Robot, samples};
use proptest::prelude::*;

/// A state of the general robot: TCP motion and the cart motion that produces it.
struct State {
    x: Vec3,
    xd: Vec3,
    xdd: Vec3,
    q: Vec3,
    qd: Vec3,
    qdd: Vec3,
    general: GeneralState,
}

impl State {
    /// The general model's motion at this state.
    fn motion(&self, robot: &Robot) -> Motion<'_> {
        self.general.motion(robot, &self.qd).expect("regular pose")
    }
    /// The plate pose.
    fn pose(&self) -> PlatePose {
        *self.general.pose()
    }
}

/// The general robot at TCP `x` (well-conditioned workspace box) with TCP velocity `xd` and
/// acceleration `xdd`; cart motion from the general model's differential kinematics.
fn state(robot: &Robot, x: Vec3, xd: Vec3, xdd: Vec3) -> State {
    let sol = kin::inverse(robot, &x, &mut Workspace::default()).expect("IK in workspace");
    let (qd, qdd) = general_diff::joint_motion(robot, &sol, &xd, &xdd).expect("regular pose");
    State {
        x,
        xd,
        xdd,
        q: *sol.q(),
        qd,
        qdd,
        general: sol,
    }
}

/// A vector with components in [-1, 1] scaled to norm `max` at most.
fn capped(v: [f64; 3], max: f64) -> Vec3 {
    let v = Vec3::new(v[0], v[1], v[2]);
    if v.norm() > 1.0 {
        v / v.norm() * max
    } else {
        v * max
    }
}

fn tcp_box() -> impl Strategy<Value = Vec3> {
    (0.0..1.5f64, 2.0..2.6f64, -1.0..-0.4f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn unit3() -> impl Strategy<Value = [f64; 3]> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

/// The sec2d-test robot (tilting plate) with a plate inertia tensor and an off-centre centre of
/// mass, so the rotational terms of the general model are exercised.
fn sec2d_with_inertia() -> Robot {
    let mut p = samples::sec2d_test().params().clone();
    p.plate.com = [0.03, -0.02, 0.05];
    p.plate.inertia = Some([[0.20, 0.01, -0.02], [0.01, 0.15, 0.03], [-0.02, 0.03, 0.25]]);
    Robot::new(p).expect("valid robot")
}

/// The general dynamics keep every kilogram: when all carts of the ideal robot (one common
/// track vector $c$) move together, the whole mechanism translates rigidly, so
/// $\mathbf 1^T M \mathbf 1 = m|c|^2$ and $\sum_t Q_{g,t} = m\,c\cdot g$ with $m$ the total mass
/// of carts, links and plate — with a plate inertia and an off-centre centre of mass, which a
/// pure translation must not see. Tolerance: 1e-12 relative (a few hundred kg, sums of a
/// handful of terms).
#[test]
fn general_dynamics_keep_every_kilogram() {
    let mut p = samples::ideal().params().clone();
    p.plate.com = [0.03, -0.02, 0.05];
    p.plate.inertia = Some([[0.20, 0.01, -0.02], [0.01, 0.15, 0.03], [-0.02, 0.03, 0.25]]);
    let robot = Robot::new(p).expect("valid robot");
    let c = robot.tracks()[0].c;
    assert!(robot.tracks().iter().all(|t| t.c == c), "one common c");
    let total: f64 = robot.tracks().iter().map(|t| t.cart_mass).sum::<f64>()
        + robot.links().iter().map(|l| l.mass).sum::<f64>()
        + robot.plate().mass;
    let ones = Vec3::new(1.0, 1.0, 1.0);
    for x in [Vec3::new(0.75, 2.3, -0.7), Vec3::new(0.2, 2.1, -0.5)] {
        let st = state(&robot, x, Vec3::zeros(), Vec3::zeros());
        let t = general::terms(&robot, &st.motion(&robot)).unwrap();
        let m = ones.dot(&(t.mass_matrix * ones));
        let want_m = total * c.norm_squared();
        assert!((m - want_m).abs() < 1e-12 * want_m, "{m} vs {want_m}");
        let qg = t.gravity.sum();
        let want_g = total * c.dot(&robot.gravity());
        assert!(
            (qg - want_g).abs() <= 1e-12 * (total * 9.81),
            "{qg} vs {want_g}"
        );
    }
}

fn rel(a: &Vec3, b: &Vec3) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Ideal robot: the corrected paper model equals the general model to round-off; the printed
    /// G (T2) is off by > 10 N.
    #[test]
    fn ideal_general_equals_corrected_paper(x in tcp_box(), v in unit3(), a in unit3()) {
        let robot = samples::ideal();
        let model = ChainModel::parallel(&robot, None).unwrap();
        let s = state(&robot, x, capped(v, 1.0), capped(a, 10.0));
        let exact = general::inverse(&robot, &s.motion(&robot), &s.qdd).unwrap();
        let by_tcp = paper::inverse_tcp(&model, &s.x, &s.xd, &s.xdd).unwrap();
        let by_joint = paper::inverse_joint(&model, &s.q, &s.qd, &s.qdd).unwrap();
        // Both are exact for this robot: only round-off (~1e-13 relative) separates them.
        prop_assert!(rel(&by_tcp, &exact) < 1e-9, "tcp {by_tcp} vs {exact}");
        prop_assert!(rel(&by_joint, &exact) < 1e-9, "joint {by_joint} vs {exact}");
        // The fast virtual-work path equals the literal matrix form of eq. (11).
        let literal = paper::inverse_tcp_matrix_form(&model, &s.x, &s.xd, &s.xdd).unwrap();
        prop_assert!(rel(&by_tcp, &literal) < 1e-12, "fast {by_tcp} vs eq. (11) {literal}");
        let printed =
            paper::inverse_tcp_with(&model, &s.x, &s.xd, &s.xdd, GravityTerm::Printed).unwrap();
        // The printed G puts g (m_p + sum m_a/2) ~ 135 N into the Y row instead of the Z row.
        prop_assert!((printed - exact).norm() > 10.0, "printed {printed} vs {exact}");
    }

    /// LTH prototype (parallelogram clusters, non-parallel tracks): the non-parallel model equals
    /// the general model to round-off.
    #[test]
    fn lth_general_equals_nonparallel(x in tcp_box(), v in unit3(), a in unit3()) {
        let robot = samples::lth_prototype();
        let model = ChainModel::nonparallel(&robot);
        let s = state(&robot, x, capped(v, 1.0), capped(a, 10.0));
        let exact = general::inverse(&robot, &s.motion(&robot), &s.qdd).unwrap();
        let by_tcp = nonparallel::inverse_tcp(&model, &s.x, &s.xd, &s.xdd).unwrap();
        let by_joint = nonparallel::inverse_joint(&model, &s.q, &s.qd, &s.qdd).unwrap();
        prop_assert!(rel(&by_tcp, &exact) < 1e-9, "tcp {by_tcp} vs {exact}");
        prop_assert!(rel(&by_joint, &exact) < 1e-9, "joint {by_joint} vs {exact}");
        // Cross-check of the mass-matrix path (forward) against the direct inverse.
        let t = general::terms(&robot, &s.motion(&robot)).unwrap();
        prop_assert!(rel(&t.force(&s.qdd), &exact) < 1e-11);
    }

    /// forward(inverse(q̈)) = q̈ for the three models.
    #[test]
    fn forward_inverts_inverse(x in tcp_box(), v in unit3(), a in unit3()) {
        let tol = 1e-10; // relative; M is well conditioned in the workspace box
        let ideal = samples::ideal();
        let pm = ChainModel::parallel(&ideal, None).unwrap();
        let s = state(&ideal, x, capped(v, 1.0), capped(a, 10.0));
        let tau = paper::inverse_joint(&pm, &s.q, &s.qd, &s.qdd).unwrap();
        let back = paper::forward(&pm, &s.q, &s.qd, &tau).unwrap();
        prop_assert!(rel(&back, &s.qdd) < tol, "paper {back} vs {}", s.qdd);

        let lth = samples::lth_prototype();
        let nm = ChainModel::nonparallel(&lth);
        let s = state(&lth, x, capped(v, 1.0), capped(a, 10.0));
        let tau = nonparallel::inverse_joint(&nm, &s.q, &s.qd, &s.qdd).unwrap();
        let back = nonparallel::forward(&nm, &s.q, &s.qd, &tau).unwrap();
        prop_assert!(rel(&back, &s.qdd) < tol, "nonparallel {back} vs {}", s.qdd);

        let robot = sec2d_with_inertia();
        let s = state(&robot, x, capped(v, 1.0), capped(a, 10.0));
        let tau = general::inverse(&robot, &s.motion(&robot), &s.qdd).unwrap();
        let back = general::forward(&robot, &s.motion(&robot), &tau).unwrap();
        prop_assert!(rel(&back, &s.qdd) < tol, "general {back} vs {}", s.qdd);
        let sol = kin::forward(&robot, &s.q, &mut Workspace::starting_at(&s.q, &s.pose())).unwrap();
        let back = general::forward(&robot, &sol.motion(&robot, &s.qd).unwrap(), &tau).unwrap();
        prop_assert!(rel(&back, &s.qdd) < tol);
        prop_assert!((sol.pose().position - s.pose().position).norm() < 1e-9);
    }

    /// M symmetric positive definite, and ½ q̇ᵀMq̇ = T from the point velocities; every entry of
    /// M recovered from T by polarisation.
    #[test]
    fn mass_matrix_spd_and_matches_kinetic_energy(x in tcp_box(), v in unit3()) {
        let robot = sec2d_with_inertia();
        let s = state(&robot, x, capped(v, 1.0), Vec3::zeros());
        let t = general::terms(&robot, &s.motion(&robot)).unwrap();
        let m = t.mass_matrix;
        prop_assert!((m - m.transpose()).norm() <= 1e-14 * m.norm());
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 1.0, "eigenvalues {eig}"); // carts alone give > 20 kg
        let kin = |qd: &Vec3| general::energy(&robot, &s.general.motion(&robot, qd).unwrap()).unwrap().kinetic;
        let tk = kin(&s.qd);
        // Two independent computations of the same quadratic form: round-off only.
        prop_assert!((0.5 * s.qd.dot(&(m * s.qd)) - tk).abs() <= 1e-12 * m.norm() * s.qd.norm_squared().max(1e-300));
        let e = |i: usize| Vec3::from_fn(|r, _| f64::from(u8::from(r == i)));
        let polar = Mat3::from_fn(|i, j| kin(&(e(i) + e(j))) - kin(&e(i)) - kin(&e(j)));
        let diag = Mat3::from_fn(|i, j| if i == j { 2.0 * kin(&e(i)) } else { 0.0 });
        let from_t = Mat3::from_fn(|i, j| if i == j { diag[(i, i)] } else { polar[(i, j)] });
        prop_assert!((from_t - m).norm() <= 1e-12 * m.norm(), "{from_t} vs {m}");
    }

    /// h and Q_g against central finite differences of the Lagrangian built from `energy`:
    /// h = d/dt(∂T/∂q̇) − ∂T/∂q along q(t) = q + t q̇ (q̈ = 0), Q_g = −∂V/∂q.
    #[test]
    fn h_and_gravity_match_lagrangian(x in tcp_box(), v in unit3()) {
        let robot = sec2d_with_inertia();
        let s = state(&robot, x, capped(v, 1.0), Vec3::zeros());
        // Default Newton tolerance: closure residual ≤ 1e-13 m², ~1e-14 m in position.
        let state_at = |q: &Vec3| kin::forward(&robot, q, &mut Workspace::starting_at(q, &s.pose())).unwrap();
        let energy = |q: &Vec3, qd: &Vec3| general::energy(&robot, &state_at(q).motion(&robot, qd).unwrap()).unwrap();
        let e = |i: usize| Vec3::from_fn(|r, _| f64::from(u8::from(r == i)));
        // ∂T/∂q̇ by a central difference of a quadratic: exact up to round-off for any step.
        let momentum = |q: &Vec3, qd: &Vec3| {
            Vec3::from_fn(|i, _| (energy(q, &(qd + e(i))).kinetic - energy(q, &(qd - e(i))).kinetic) / 2.0)
        };
        let dt = 1e-4; // s; truncation ~dt²|q̇/L|²/6 ~ 1e-10 relative
        let ddt = (momentum(&(s.q + s.qd * dt), &s.qd) - momentum(&(s.q - s.qd * dt), &s.qd)) / (2.0 * dt);
        let dq = 1e-5; // m; truncation ~1e-11, round-off ~1e-16 T / dq
        let dtdq = Vec3::from_fn(|i, _| {
            (energy(&(s.q + e(i) * dq), &s.qd).kinetic - energy(&(s.q - e(i) * dq), &s.qd).kinetic) / (2.0 * dq)
        });
        let dvdq = Vec3::from_fn(|i, _| {
            (energy(&(s.q + e(i) * dq), &s.qd).potential - energy(&(s.q - e(i) * dq), &s.qd).potential) / (2.0 * dq)
        });
        let t = general::terms(&robot, &s.motion(&robot)).unwrap();
        let h_fd = ddt - dtdq;
        // Scale of h: |M| |q̇|² / (1 m) (50–250 N here, |h| ~ 10 N). The FD error seen is
        // ≤ 2e-9 of it (≤ 2e-7 N, dominated by the O(dt²) truncation); budget 1e-8.
        let h_scale = t.mass_matrix.norm() * s.qd.norm_squared();
        prop_assert!((h_fd - t.h).norm() <= 1e-8 * h_scale.max(1e-3), "h fd {h_fd} vs {}", t.h);
        // Seen ≤ 6e-11 relative (round-off of V ~ 1e3 J over 2e-5 m); budget 1e-9.
        prop_assert!(rel(&(-dvdq), &t.gravity) < 1e-9, "Q_g fd {} vs {}", -dvdq, t.gravity);
    }
}

/// The paper model's matrices are literally those of eq. (11) (M1 as printed, M2 and G as
/// corrected in T2/T3) and J^{-T} that of eq. (12) (T4 fixed) for the ideal robot (c = e_x).
#[test]
fn paper_matrices_are_eq_11_literally() {
    let robot = samples::ideal();
    let model = ChainModel::parallel(&robot, None).unwrap();
    let x = Vec3::new(0.7, 2.3, -0.75);
    let q = gantry_tau::kinematics::chain::inverse(&model, &x).unwrap();
    let d = gantry_tau::kinematics::chain::link_vectors(&model, &x, &q);
    let ms = model.masses();
    let (mc, ma, mp) = (ms.cart, ms.cluster, ms.plate);
    let g = 9.81;
    let ry = |i: usize| d[i].y / d[i].x;
    let rz = |i: usize| d[i].z / d[i].x;
    let m1 = Mat3::from_fn(|r, i| match r {
        0 => mc[i] + ma[i] / 2.0,
        1 => ry(i) * (mc[i] + ma[i] / 4.0),
        _ => rz(i) * (mc[i] + ma[i] / 4.0),
    });
    let sa: f64 = ma.iter().sum();
    let sy: f64 = (0..3).map(|i| ma[i] * ry(i) / 4.0).sum();
    let sz: f64 = (0..3).map(|i| ma[i] * rz(i) / 4.0).sum();
    let m2 = Mat3::new(
        mp + sa / 2.0,
        0.0,
        0.0,
        sy,
        mp + sa / 4.0,
        0.0,
        sz,
        0.0,
        mp + sa / 4.0,
    );
    let gv = Vec3::new(0.0, 0.0, g * (mp + sa / 2.0));
    let jit = Mat3::from_fn(|r, i| match r {
        0 => 1.0,
        1 => ry(i),
        _ => rz(i),
    });
    let mats = paper::matrices(&model, &x, &q, GravityTerm::Corrected).unwrap();
    // Same arithmetic up to summation order.
    assert!((mats.m1 - m1).norm() < 1e-12 * m1.norm());
    assert!((mats.m2 - m2).norm() < 1e-12 * m2.norm());
    assert!((mats.gravity_vector - gv).norm() < 1e-12 * gv.norm());
    assert!((mats.inverse_jacobian_t - jit).norm() < 1e-12 * jit.norm());
    let printed = paper::matrices(&model, &x, &q, GravityTerm::Printed).unwrap();
    assert!((printed.gravity_vector - Vec3::new(0.0, g * (mp + sa / 2.0), 0.0)).norm() < 1e-12);
}

/// How much the printed G of eq. (11) is off, over the workspace: max |Δτ| > 100 N.
#[test]
fn printed_gravity_error_size() {
    let robot = samples::ideal();
    let model = ChainModel::parallel(&robot, None).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..=6 {
        for j in 0..=3 {
            for k in 0..=3 {
                let x = Vec3::new(
                    0.25 * f64::from(i),
                    2.0 + 0.2 * f64::from(j),
                    -1.0 + 0.2 * f64::from(k),
                );
                let z = Vec3::zeros();
                let a = paper::inverse_tcp_with(&model, &x, &z, &z, GravityTerm::Printed).unwrap();
                let b = paper::inverse_tcp(&model, &x, &z, &z).unwrap();
                worst = worst.max((a - b).amax());
            }
        }
    }
    println!("printed G of eq. (11): max |Δτ_i| over the workspace box = {worst:.1} N");
    assert!(worst > 100.0, "{worst}");
}

#[test]
fn paper_rejects_nonparallel_models_and_non_finite_input() {
    let robot = samples::lth_prototype();
    let z = Vec3::zeros();
    let x = Vec3::new(0.7, 2.3, -0.7);
    assert_eq!(
        paper::inverse_tcp(&ChainModel::nonparallel(&robot), &x, &z, &z),
        Err(DynamicsError::NotParallel)
    );
    let pm = ChainModel::parallel(&robot, None).unwrap();
    let nan = Vec3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        paper::inverse_tcp(&pm, &x, &nan, &z),
        Err(DynamicsError::NonFinite { .. })
    ));
    let q = gantry_tau::kinematics::chain::inverse(&pm, &x).unwrap();
    assert!(matches!(
        paper::forward(&pm, &q, &z, &nan),
        Err(DynamicsError::NonFinite { .. })
    ));
    let sol = kin::forward(&robot, &q, &mut Workspace::default()).unwrap();
    assert!(matches!(
        sol.motion(&robot, &nan),
        Err(KinematicsError::NonFinite { .. })
    ));
    let still = sol.motion(&robot, &z).unwrap();
    assert!(matches!(
        general::forward(&robot, &still, &nan),
        Err(DynamicsError::NonFinite { .. })
    ));
    assert!(matches!(
        general::inverse(&robot, &still, &Vec3::new(0.0, f64::INFINITY, 0.0)),
        Err(DynamicsError::NonFinite { .. })
    ));
    // Unreachable TCP: a kinematic error, not NaN.
    assert!(matches!(
        paper::inverse_tcp(&pm, &Vec3::new(0.7, 2.3, 5.0), &z, &z),
        Err(DynamicsError::Kinematics(_))
    ));
}

/// One RK4 step of the unactuated, frictionless general model; FK warm-started at every stage.
fn rk4_step(robot: &Robot, q: &Vec3, qd: &Vec3, ws: &mut Workspace, h: f64) -> (Vec3, Vec3) {
    let tau = Vec3::zeros();
    let mut f = |q: &Vec3, qd: &Vec3| {
        let sol = kin::forward(robot, q, ws).unwrap();
        general::forward(robot, &sol.motion(robot, qd).unwrap(), &tau).unwrap()
    };
    let k1v = *qd;
    let k1a = f(q, qd);
    let k2v = qd + k1a * (h / 2.0);
    let k2a = f(&(q + k1v * (h / 2.0)), &k2v);
    let k3v = qd + k2a * (h / 2.0);
    let k3a = f(&(q + k2v * (h / 2.0)), &k3v);
    let k4v = qd + k3a * h;
    let k4a = f(&(q + k3v * h), &k4v);
    let q1 = q + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    let qd1 = qd + (k1a + k2a * 2.0 + k3a * 2.0 + k4a) * (h / 6.0);
    // Leave the warm start at the new q for the next step's first stage.
    kin::forward(robot, &q1, ws).unwrap();
    (q1, qd1)
}

/// Energy bookkeeping of an RK4 run.
struct Drift {
    /// max |E(t) − E(0)|, J.
    drift: f64,
    /// max T(t), J.
    kinetic_max: f64,
    /// |E(0)|, J.
    initial: f64,
    /// max plate rotation angle, rad.
    tilt: f64,
}

/// Runs `steps` RK4 steps of `h` s from (`q0`, `qd0`) with τ = 0 and records the energy.
fn energy_drift(robot: &Robot, q0: Vec3, qd0: Vec3, h: f64, steps: usize) -> Drift {
    let mut ws = Workspace::default();
    let energy = |q: &Vec3, qd: &Vec3, ws: &mut Workspace| {
        let state = kin::forward(robot, q, ws).unwrap();
        let e = general::energy(robot, &state.motion(robot, qd).unwrap()).unwrap();
        (e, state.pose().rotation.angle())
    };
    let (mut q, mut qd) = (q0, qd0);
    let (e0, _) = energy(&q, &qd, &mut ws);
    let mut out = Drift {
        drift: 0.0,
        kinetic_max: e0.kinetic,
        initial: e0.total().abs(),
        tilt: 0.0,
    };
    for _ in 0..steps {
        (q, qd) = rk4_step(robot, &q, &qd, &mut ws, h);
        let (e, tilt) = energy(&q, &qd, &mut ws);
        out.drift = out.drift.max((e.total() - e0.total()).abs());
        out.kinetic_max = out.kinetic_max.max(e.kinetic);
        out.tilt = out.tilt.max(tilt);
    }
    out
}

/// Energy conservation, τ = 0, no friction, gravity off, initial velocity: RK4 at 1 ms for 1 s
/// on the tilting-plate robot (sec2d-test, with a plate inertia) drifts ≤ 1e-9 of E(0) = T(0).
#[test]
fn energy_is_conserved_unactuated() {
    let mut p = sec2d_with_inertia().params().clone();
    p.gravity = [0.0, 0.0, 0.0];
    let robot = Robot::new(p).unwrap();
    let x0 = Vec3::new(0.6, 2.3, -0.7);
    let q0 = *kin::inverse(&robot, &x0, &mut Workspace::default())
        .unwrap()
        .q();
    let qd0 = Vec3::new(0.4, -0.3, 0.5);
    let d = energy_drift(&robot, q0, qd0, 1e-3, 1000);
    let rel = d.drift / d.initial;
    println!(
        "energy drift (gravity off, 1 s, h = 1 ms): {rel:.3e} of E0; max plate tilt {:.3} deg",
        d.tilt.to_degrees()
    );
    assert!(d.tilt.to_degrees() > 1.0, "the plate must tilt: {}", d.tilt);
    assert!(rel <= 1e-9, "relative energy drift {rel:.3e}");
}

/// Same with gravity on, from rest in a non-equilibrium pose (the robot falls freely for 1 s),
/// on the sec2d-test robot as shipped and with the plate inertia: drift ≤ 1e-9 of the largest
/// kinetic energy reached (|E(0)| depends on the zero of V).
#[test]
fn energy_is_conserved_falling() {
    for (name, robot) in [
        ("sec2d-test", samples::sec2d_test()),
        ("sec2d-test + inertia", sec2d_with_inertia()),
    ] {
        let x0 = Vec3::new(0.6, 2.3, -0.6);
        let q0 = *kin::inverse(&robot, &x0, &mut Workspace::default())
            .unwrap()
            .q();
        let d = energy_drift(&robot, q0, Vec3::zeros(), 1e-3, 1000);
        let rel = d.drift / d.kinetic_max;
        println!(
            "{name}: energy drift (gravity on, falling, 1 s, h = 1 ms): {rel:.3e} of max T = {:.1} J ({:.3e} of |E0|); tilt {:.2} deg",
            d.kinetic_max,
            d.drift / d.initial,
            d.tilt.to_degrees()
        );
        assert!(
            d.kinetic_max > 10.0,
            "the robot must fall: {}",
            d.kinetic_max
        );
        assert!(d.tilt.to_degrees() > 1.0, "the plate must tilt: {}", d.tilt);
        assert!(rel <= 1e-9, "{name}: relative energy drift {rel:.3e}");
    }
}

#[test]
fn friction_is_odd_bounded_smooth_and_off_by_default() {
    let off = Friction::default();
    assert!(off.is_off());
    assert_eq!(off.force(&Vec3::new(0.3, -1.0, 2.0)), Vec3::zeros());
    let f = Friction {
        viscous: [10.0, 20.0, 30.0],
        coulomb: [5.0, 6.0, 7.0],
        smoothing_velocity: 1e-2,
    };
    for v in [1e-6, 1e-3, 1e-2, 0.1, 1.0, 3.0] {
        let qd = Vec3::new(v, -2.0 * v, 0.5 * v);
        let a = f.force(&qd);
        let b = f.force(&-qd);
        assert!((a + b).norm() <= 1e-15 * a.norm(), "odd");
        for i in 0..3 {
            assert!(
                a[i].abs() <= f.viscous[i] * qd[i].abs() + f.coulomb[i] + 1e-12,
                "bounded"
            );
            assert!(a[i] * qd[i] > 0.0, "resists the motion");
        }
    }
    assert_eq!(f.force(&Vec3::zeros()), Vec3::zeros());
    // Smooth at rest: slope b + F_c / v_s, continuous (central difference matches it).
    let d = 1e-7;
    let slope = (f.force(&Vec3::repeat(d)) - f.force(&Vec3::repeat(-d))) / (2.0 * d);
    for i in 0..3 {
        let exact = f.viscous[i] + f.coulomb[i] / f.smoothing_velocity;
        assert!(
            (slope[i] - exact).abs() < 1e-6 * exact,
            "{} vs {exact}",
            slope[i]
        );
    }
    // Far from rest the Coulomb part saturates at its level.
    let big = f.force(&Vec3::repeat(10.0));
    assert!((big[0] - (100.0 + 5.0)).abs() < 1e-9);
    // v_s <= 0 gives the discontinuous sign, never NaN.
    let hard = Friction {
        smoothing_velocity: 0.0,
        ..f
    };
    assert_eq!(hard.force(&Vec3::zeros()), Vec3::zeros());
    assert_eq!(hard.force(&Vec3::new(1e-9, 0.0, 0.0))[0], 10.0 * 1e-9 + 5.0);
    assert_eq!(
        f.apply(&Vec3::repeat(1.0), &Vec3::zeros()),
        Vec3::repeat(1.0)
    );
}

/// Golden vectors from an independent engine (Pinocchio `constraintDynamics`, generated by
/// `tools/golden_dynamics.py`): `general::forward` and the mass matrix agree with every case
/// to the file's stated relative tolerance.
#[test]
fn general_forward_matches_golden_vectors() {
    let text = include_str!("../data/dynamics_golden.json");
    let doc: serde_json::Value = serde_json::from_str(text).expect("valid JSON");
    let tol = doc["tolerance_rel"].as_f64().expect("tolerance_rel");
    let v3 = |v: &serde_json::Value| {
        let a = v.as_array().expect("array of 3");
        assert_eq!(a.len(), 3);
        Vec3::from_fn(|i, _| a[i].as_f64().expect("number"))
    };
    let m3 = |v: &serde_json::Value| {
        let rows = v.as_array().expect("3 rows");
        assert_eq!(rows.len(), 3);
        let r: Vec<Vec3> = rows.iter().map(v3).collect();
        Mat3::from_rows(&[r[0].transpose(), r[1].transpose(), r[2].transpose()])
    };
    let cases = doc["cases"].as_array().expect("cases");
    assert!(!cases.is_empty());
    let mut worst: f64 = 0.0;
    let mut worst_m: f64 = 0.0;
    for (n, c) in cases.iter().enumerate() {
        let robot = match (c["robot"].as_str(), c["robot_toml"].as_str()) {
            (Some(name), _) => samples::load(name).expect("sample"),
            (None, Some(toml)) => Robot::from_toml_str(toml).expect("robot file"),
            _ => panic!("case {n}: no robot"),
        };
        let q = v3(&c["q"]);
        let stored = PlatePose {
            position: v3(&c["plate_position"]),
            rotation: gantry_tau::math::Rot3::from_matrix(&m3(&c["plate_rotation"])),
        };
        // Re-converge the FK from the stored pose: it must be the same assembly.
        let sol = kin::forward(&robot, &q, &mut Workspace::starting_at(&q, &stored)).unwrap();
        assert!(
            (sol.pose().position - stored.position).norm() < 1e-9,
            "case {n}: pose"
        );
        let motion = sol.motion(&robot, &v3(&c["qd"])).unwrap();
        let qdd = general::forward(&robot, &motion, &v3(&c["tau"])).unwrap();
        let expect = v3(&c["qdd"]);
        let e = rel(&qdd, &expect);
        worst = worst.max(e);
        assert!(
            e <= tol,
            "case {n}: qdd {qdd} vs golden {expect} (rel {e:.2e} > {tol:.0e})"
        );
        if !c["mass_matrix"].is_null() {
            let t = general::terms(&robot, &motion).unwrap();
            let m = m3(&c["mass_matrix"]);
            let em = (t.mass_matrix - m).norm() / m.norm();
            worst_m = worst_m.max(em);
            assert!(em <= tol, "case {n}: M rel {em:.2e}");
        }
    }
    println!(
        "golden vectors: {} cases, max rel error qdd {worst:.2e}, M {worst_m:.2e} (tolerance {tol:.0e})",
        cases.len()
    );
}
