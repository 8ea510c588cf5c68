//! Other link layouts than the Gantry-Tau's 3-2-1: the linear-delta sample (2-2-2) passes the
//! kinematic and dynamic checks of the Gantry-Tau samples, and layouts that do not constrain the
//! plate are refused with the reason.

use gantry_tau::ModelError;
use gantry_tau::dynamics::{general as dyn_general, paper};
use gantry_tau::kinematics::general::{self, PlatePose};
use gantry_tau::kinematics::{Workspace, chain, chain_diff, general_diff};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Layout, Robot, RobotParams, home_pose, samples};
use proptest::prelude::*;

/// A nozzle position in the delta's build volume: a cylinder of radius 0.09 m, z ∈ [0, 0.25] m.
fn build_volume() -> impl Strategy<Value = Vec3> {
    (0.0..0.09f64, 0.0..std::f64::consts::TAU, 0.0..0.25f64)
        .prop_map(|(r, a, z)| Vec3::new(r * a.cos(), r * a.sin(), z))
}

fn unit3() -> impl Strategy<Value = [f64; 3]> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

fn rel(a: &Vec3, b: &Vec3) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

/// The delta with rod `k`'s length changed by `dl[k]` (m): the pairs are no longer
/// parallelograms, so the effector tilts.
fn delta_with_rod_errors(dl: [f64; 6]) -> Robot {
    let mut p = samples::linear_delta().params().clone();
    for (l, d) in p.links.iter_mut().zip(dl) {
        l.length += d;
    }
    Robot::new(p).expect("valid")
}

#[test]
fn delta_sample_is_2_2_2_and_assembles_at_home() {
    let robot = samples::linear_delta();
    assert_eq!(Layout::of(&robot), Layout([2, 2, 2]));
    assert_eq!(Layout::of(&robot).name(), "2-2-2");
    assert_eq!(Layout::of(&samples::lth_prototype()).name(), "3-2-1");
    let (q, pose) = home_pose(&robot).expect("home pose");
    // Mid-stroke on every tower; the effector then sits on the tower axis.
    assert!((q - Vec3::repeat(0.35)).norm() < 1e-15);
    assert!(pose.position.xy().norm() < 1e-12, "{:?}", pose.position);
    // The nozzle on the bed at the centre puts every carriage at 0.02 + sqrt(L² - R²).
    let model = ChainModel::parallel(&robot, None).unwrap();
    let q0 = chain::inverse(&model, &Vec3::zeros()).unwrap();
    let want = 0.02 + (0.27f64.powi(2) - 0.135f64.powi(2)).sqrt();
    assert!((q0 - Vec3::repeat(want)).norm() < 1e-15, "{q0}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Per-chain IK → FK, general IK → FK, and the general model equal to the per-chain model of
    /// the ideal delta: all to 1e-12 m.
    #[test]
    fn delta_round_trips_and_general_equals_per_chain(x in build_volume()) {
        let robot = samples::linear_delta();
        for model in [ChainModel::parallel(&robot, None).unwrap(), ChainModel::nonparallel(&robot)] {
            let q = chain::inverse(&model, &x).unwrap();
            let back = chain::forward(&model, &q).unwrap();
            prop_assert!((back - x).norm() < 1e-12, "{x} -> {back}");
            // Every IK branch closes, and FK returns the assembled one.
            for sol in chain::inverse_all(&model, &x).unwrap() {
                let d = chain::link_vectors(&model, &x, &sol.q);
                for i in 0..3 {
                    prop_assert!((d[i].norm() - model.chains()[i].length).abs() < 1e-14);
                }
            }
        }
        let model = ChainModel::parallel(&robot, None).unwrap();
        let q = chain::inverse(&model, &x).unwrap();
        let ik = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
        prop_assert!((ik.q() - q).norm() < 1e-12, "general {} vs per-chain {q}", ik.q());
        prop_assert!(ik.pose().rotation.angle() < 1e-12);
        let fk = general::forward(&robot, &q, &mut Workspace::default()).unwrap();
        prop_assert!((fk.pose().tcp(&robot) - x).norm() < 1e-12);
        prop_assert!(fk.pose().rotation.angle() < 1e-12);
    }

    /// The per-chain Jacobian J⁻¹ against central differences of IK, and the general model's
    /// TCP Jacobian against it.
    #[test]
    fn delta_jacobians_match_finite_differences(x in build_volume()) {
        let robot = samples::linear_delta();
        let model = ChainModel::parallel(&robot, None).unwrap();
        let q = chain::inverse(&model, &x).unwrap();
        let jinv = chain_diff::inverse_jacobian(&model, &x, &q).unwrap();
        let h = 1e-6;
        for j in 0..3 {
            let e = Vec3::ith(j, h);
            let fd = (chain::inverse(&model, &(x + e)).unwrap()
                - chain::inverse(&model, &(x - e)).unwrap())
                / (2.0 * h);
            prop_assert!((jinv.column(j) - fd).norm() < 1e-7 * (1.0 + fd.norm()), "{j}: {fd}");
        }
        let state = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
        let jt = general_diff::tcp_jacobian(&robot, &state).unwrap();
        prop_assert!((jt * jinv - gantry_tau::math::Mat3::identity()).amax() < 1e-10);
    }

    /// Dynamics: the general model's inverse dynamics equals the paper's model (parallel tracks,
    /// here vertical) on the ideal delta, and forward dynamics inverts it.
    #[test]
    fn delta_dynamics_general_equals_paper_and_forward_inverts_inverse(
        x in build_volume(), v in unit3(), a in unit3(),
    ) {
        let robot = samples::linear_delta();
        let model = ChainModel::parallel(&robot, None).unwrap();
        let (xd, xdd) = (Vec3::from(v) * 0.3, Vec3::from(a) * 5.0);
        let state = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
        let (qd, qdd) = general_diff::joint_motion(&robot, &state, &xd, &xdd).unwrap();
        let motion = state.motion(&robot, &qd).unwrap();
        let exact = dyn_general::inverse(&robot, &motion, &qdd).unwrap();
        let by_tcp = paper::inverse_tcp(&model, &x, &xd, &xdd).unwrap();
        let by_joint = paper::inverse_joint(&model, state.q(), &qd, &qdd).unwrap();
        prop_assert!(rel(&by_tcp, &exact) < 1e-9, "tcp {by_tcp} vs {exact}");
        prop_assert!(rel(&by_joint, &exact) < 1e-9, "joint {by_joint} vs {exact}");
        let back = dyn_general::forward(&robot, &motion, &exact).unwrap();
        prop_assert!(rel(&back, &qdd) < 1e-10, "general {back} vs {qdd}");
        let back = paper::forward(&model, state.q(), &qd, &by_joint).unwrap();
        prop_assert!(rel(&back, &qdd) < 1e-10, "paper {back} vs {qdd}");
        // ½ q̇ᵀMq̇ equals the kinetic energy from the point velocities.
        let t = dyn_general::terms(&robot, &motion).unwrap();
        let kinetic = dyn_general::energy(&robot, &motion).unwrap().kinetic;
        let quad = 0.5 * qd.dot(&(t.mass_matrix * qd));
        prop_assert!((quad - kinetic).abs() <= 1e-12 * kinetic.max(1e-12));
    }

    /// Rods of unequal length (±0.1 mm) break the parallelograms: the effector tilts, and the
    /// general model still round-trips.
    #[test]
    fn delta_with_rod_errors_tilts_and_round_trips(x in build_volume()) {
        let robot = delta_with_rod_errors([1e-4, -1e-4, 0.0, 1e-4, -1e-4, 0.0]);
        let ik = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
        prop_assert!((ik.pose().tcp(&robot) - x).norm() < 1e-12);
        prop_assert!(ik.pose().rotation.angle() > 1e-4, "tilt {}", ik.pose().rotation.angle());
        let fk = general::forward(&robot, ik.q(), &mut Workspace::default()).unwrap();
        prop_assert!((fk.pose().tcp(&robot) - x).norm() < 1e-12);
    }
}

fn params_with_chains(base: &Robot, chains: [usize; 6]) -> RobotParams {
    let mut p = base.params().clone();
    for (l, c) in p.links.iter_mut().zip(chains) {
        l.chain = c;
    }
    p
}

fn invalid_reason(p: RobotParams) -> (String, String) {
    match Robot::new(p) {
        Err(ModelError::Invalid { field, reason }) => (field, reason),
        other => panic!("expected Invalid, got {other:?}"),
    }
}

#[test]
fn a_cart_without_links_is_refused() {
    let p = params_with_chains(&samples::linear_delta(), [1, 1, 2, 2, 2, 2]);
    let (field, reason) = invalid_reason(p);
    assert_eq!(field, "links");
    assert!(
        reason.contains("cart 3 carries no link") && reason.contains("4-2-0"),
        "{reason}"
    );
}

/// Four parallel rods of equal length on one carriage (a 4-1-1 of parallelograms) leave the
/// effector free: refused with the rank and the free motion.
#[test]
fn a_layout_that_leaves_the_plate_free_is_refused() {
    let delta = samples::linear_delta();
    let mut p = delta.params().clone();
    // Tower A carries four parallel rods: its own pair and a second pair 10 mm above it
    // (tower B's rods moved); towers B and C keep one rod each.
    let up = Vec3::new(0.0, 0.0, 0.01);
    for (k, from) in [(2, 0), (3, 1)] {
        p.links[k].chain = 1;
        p.links[k].cart_joint = (Vec3::from(p.links[from].cart_joint) + up).into();
        p.links[k].plate_joint = (Vec3::from(p.links[from].plate_joint) + up).into();
    }
    p.links[4].chain = 2;
    p.links[4].plate_joint = delta.params().links[2].plate_joint;
    p.links[4].cart_joint = delta.params().links[2].cart_joint;
    let (field, reason) = invalid_reason(p);
    assert_eq!(field, "links");
    println!("{reason}");
    assert!(reason.contains("4-1-1"), "{reason}");
    assert!(
        reason.contains("rank") && reason.contains("the plate can"),
        "{reason}"
    );
}

/// The closure matrix is checked at the home pose; a robot that does not assemble there is
/// refused with that reason rather than accepted unchecked.
#[test]
fn a_robot_that_never_assembles_is_refused() {
    let mut p = samples::linear_delta().params().clone();
    for l in &mut p.links {
        l.length = 0.05; // shorter than the horizontal reach of every rod
    }
    let (field, reason) = invalid_reason(p);
    assert_eq!(field, "links");
    assert!(reason.contains("does not assemble"), "{reason}");
}

/// Re-ordering the delta's links (cart 3's pair first) is the same robot.
#[test]
fn link_order_does_not_matter() {
    let delta = samples::linear_delta();
    let mut p = delta.params().clone();
    p.links.rotate_left(4);
    let shuffled = Robot::new(p).unwrap();
    let x = Vec3::new(0.03, -0.02, 0.1);
    let a = general::inverse(&delta, &x, &mut Workspace::default()).unwrap();
    let b = general::inverse(&shuffled, &x, &mut Workspace::default()).unwrap();
    assert!((a.q() - b.q()).norm() < 1e-13);
    let _: PlatePose = *b.pose();
}
