//! Tests of `gantry_tau::kinematics`: round trips of the three models, all IK branches, both FK
//! solutions, Jacobians and acceleration maps against finite differences, the general model
//! against the per-chain model, typed errors, no NaN, and golden values from an independent
//! implementation (`tools/golden_kinematics.py`).

use gantry_tau::KinematicsError;
use gantry_tau::kinematics::closure::LinkVectors;
use gantry_tau::kinematics::general::{self, NewtonOptions, PlatePose};
use gantry_tau::kinematics::{GeneralState, Workspace};
use gantry_tau::kinematics::{chain, chain_diff, conditioning, general_diff};
use gantry_tau::math::{Rot3, Vec3, Vec6};
use gantry_tau::model::Model;
use gantry_tau::robot::{
    AssemblyParams, ChainModel, FkSolution, IkBranch, Robot, TrackLayout, samples,
};
use proptest::prelude::*;

/// A TCP in the well-conditioned workspace box X∈[0,1.5], Y∈[2.0,2.6], Z∈[−1.0,−0.4] m.
fn workspace() -> impl Strategy<Value = Vec3> {
    (0.0..1.5f64, 2.0..2.6f64, -1.0..-0.4f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A fixed 5×3×3 grid over the workspace box, for deterministic sweeps.
fn grid() -> Vec<Vec3> {
    let mut v = Vec::new();
    for i in 0..5 {
        for j in 0..3 {
            for k in 0..3 {
                v.push(Vec3::new(
                    0.375 * f64::from(i),
                    2.0 + 0.3 * f64::from(j),
                    -1.0 + 0.3 * f64::from(k),
                ));
            }
        }
    }
    v
}

/// The per-chain models under test: parallel (ideal, lth), non-parallel (lth, ideal, sec2d).
fn chain_models() -> Vec<(&'static str, ChainModel)> {
    vec![
        (
            "ideal parallel",
            ChainModel::parallel(&samples::ideal(), None).unwrap(),
        ),
        (
            "lth parallel",
            ChainModel::parallel(&samples::lth_prototype(), None).unwrap(),
        ),
        (
            "lth nonparallel",
            ChainModel::nonparallel(&samples::lth_prototype()),
        ),
        (
            "sec2d nonparallel",
            ChainModel::nonparallel(&samples::sec2d_test()),
        ),
    ]
}

fn opts() -> NewtonOptions {
    NewtonOptions::default()
}

/// $|\Delta_i| - L_i$ per chain.
fn closure_errors(model: &ChainModel, x: &Vec3, q: &Vec3) -> [f64; 3] {
    let d = chain::link_vectors(model, x, q);
    std::array::from_fn(|i| d[i].norm() - model.chains()[i].length)
}

/// $|\Delta_k| - L_k$ per link of the general model.
fn general_closure_errors(robot: &Robot, q: &Vec3, pose: &PlatePose) -> [f64; 6] {
    let d = LinkVectors::new(robot, q, pose).delta;
    std::array::from_fn(|k| d[k].norm() - robot.links()[k].length)
}

fn rel_err(a: &Vec3, b: &Vec3) -> f64 {
    (a - b).norm() / b.norm().max(1.0)
}

// Tolerances. Positions are O(1–4 m) and every closed-form step is a few flops, so round-off
// is ~1e-15 m times the conditioning of the workspace (|J|, |J⁻¹| ≤ ~10): 1e-12 m leaves a
// margin of ~100. Newton stops at a closure residual of 1e-13 m² (2.5e-14 m in length) and
// converges quadratically, so the general model is at round-off too; 1e-10 m allows for the
// plate-rotation coupling of the tilting sec2d-test robot.
const ROUND_TRIP: f64 = 1e-12;
const GENERAL_ROUND_TRIP: f64 = 1e-10;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn chain_ik_fk_round_trip(x in workspace()) {
        for (name, model) in chain_models() {
            let q = chain::inverse(&model, &x).unwrap();
            let back = chain::forward(&model, &q).unwrap();
            prop_assert!((back - x).norm() < ROUND_TRIP, "{name}: {x:?} -> {back:?}");
            let m = Model::Chain(model.clone());
            let via_trait = m.forward(&m.inverse(&x).unwrap());
            prop_assert_eq!(via_trait.unwrap().tcp, back);
        }
    }

    #[test]
    fn every_ik_branch_closes_and_fk_finds_it(x in workspace()) {
        for (name, model) in chain_models() {
            let all = chain::inverse_all(&model, &x).unwrap();
            for (n, sol) in all.iter().enumerate() {
                // Branch n takes root (n >> i) & 1 on chain i.
                for i in 0..3 {
                    let expected = if (n >> i) & 1 == 0 { IkBranch::Ahead } else { IkBranch::Behind };
                    prop_assert_eq!(sol.branch[i], expected);
                }
                prop_assert_eq!(
                    chain::inverse_branch(&model, &x, sol.branch).ok(),
                    sol.within_stroke.then_some(sol.q)
                );
                let d = chain::link_vectors(&model, &x, &sol.q);
                for i in 0..3 {
                    let c = model.chains()[i].c;
                    // Closure to round-off (|Δ| ~ 2 m).
                    prop_assert!((d[i].norm() - model.chains()[i].length).abs() < 1e-13);
                    // The branch is the sign of c_i·Δ_i.
                    prop_assert_eq!(IkBranch::from_sign(c.dot(&d[i])), sol.branch[i], "{}", name);
                }
                // FK returns the TCP as the solution with the sign of det[Δ1; Δ2; Δ3].
                let det = gantry_tau::math::Mat3::from_rows(
                    &[d[0].transpose(), d[1].transpose(), d[2].transpose()],
                ).determinant();
                let both = chain::forward_both(&model, &sol.q).unwrap();
                let idx = usize::from(FkSolution::from_sign(det) == FkSolution::Negative);
                // Near a parallel singularity the two solutions merge and FK's round-off grows
                // like eps·|s|²/separation (a double root; sphere centres |s| ~ 4 m): 1e-12 m
                // plus ten times that.
                let sep = (both[0] - both[1]).norm();
                prop_assert!(
                    (both[idx] - x).norm() < 1e-12 * (1.0 + 1e-2 / sep),
                    "{name} branch {n}: det {det}, {both:?} vs {x:?}"
                );
            }
        }
    }

    /// Both FK solutions close all chains, also away from the IK images (random strokes).
    #[test]
    fn both_fk_solutions_close(q in proptest::array::uniform3(-0.5..3.0f64)) {
        for (name, model) in chain_models() {
            let q = Vec3::from(q);
            match chain::forward_both(&model, &q) {
                Ok(both) => {
                    for x in &both {
                        for e in closure_errors(&model, x, &q) {
                            prop_assert!(e.abs() < 1e-12, "{name}: {e}");
                        }
                    }
                    // And they are mirror images through the plane of the sphere centres.
                    let d0 = chain::link_vectors(&model, &both[0], &q);
                    let d1 = chain::link_vectors(&model, &both[1], &q);
                    let det = |d: &[Vec3; 3]| d[0].dot(&d[1].cross(&d[2]));
                    prop_assert!(det(&d0) >= 0.0 && det(&d1) <= 0.0);
                }
                Err(KinematicsError::NoAssembly { gap }) => prop_assert!(gap > 0.0),
                Err(e) => prop_assert!(false, "{name}: {e}"),
            }
        }
    }

    /// J⁻¹ (eq. 12) against central differences of IK, J (eq. 14) against central differences
    /// of FK. h = 1e-6 m: truncation ~h²·|q'''| ~ 1e-12, round-off ~1e-15/h ~ 1e-9; 1e-7 relative.
    #[test]
    fn jacobians_match_finite_differences(x in workspace()) {
        let h = 1e-6;
        for (name, model) in chain_models() {
            let q = chain::inverse(&model, &x).unwrap();
            let jinv = chain_diff::inverse_jacobian(&model, &x, &q).unwrap();
            let j = chain_diff::jacobian(&model, &x, &q).unwrap();
            for c in 0..3 {
                let e = Vec3::ith(c, h);
                let fd_ik = (chain::inverse(&model, &(x + e)).unwrap()
                    - chain::inverse(&model, &(x - e)).unwrap()) / (2.0 * h);
                let col: Vec3 = jinv.column(c).into_owned();
                prop_assert!(rel_err(&col, &fd_ik) < 1e-7, "{name} J⁻¹ col {c}: {col:?} vs {fd_ik:?}");
                let fd_fk = (chain::forward(&model, &(q + e)).unwrap()
                    - chain::forward(&model, &(q - e)).unwrap()) / (2.0 * h);
                let col: Vec3 = j.column(c).into_owned();
                prop_assert!(rel_err(&col, &fd_fk) < 1e-7, "{name} J col {c}: {col:?} vs {fd_fk:?}");
            }
            prop_assert!((j * jinv - gantry_tau::math::Mat3::identity()).amax() < 1e-12);
            let via_trait = Model::Chain(model.clone()).jacobian(&q).unwrap();
            prop_assert!((via_trait - j).amax() < 1e-12);
        }
    }

    /// The acceleration map (eq. 13) against FK along q(t) = q + q̇t + q̈t²/2, and its inverse.
    /// Second differences with h = 1e-4 s: truncation ~h²/12·|x''''| ~ 1e-9, round-off
    /// ~4·1e-15/h² ~ 4e-7; tolerance 2e-6 m s⁻².
    #[test]
    fn acceleration_map_matches_finite_differences(
        x in workspace(),
        qd in proptest::array::uniform3(-1.0..1.0f64),
        qdd in proptest::array::uniform3(-3.0..3.0f64),
    ) {
        let (qd, qdd) = (Vec3::from(qd), Vec3::from(qdd));
        for (name, model) in chain_models() {
            let q = chain::inverse(&model, &x).unwrap();
            let at = |t: f64| chain::forward(&model, &(q + qd * t + qdd * (t * t / 2.0))).unwrap();
            let (xd, xdd) = chain_diff::tcp_motion(&model, &x, &q, &qd, &qdd).unwrap();
            let h = 1e-4;
            let fd_v = (at(h) - at(-h)) / (2.0 * h);
            let fd_a = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
            prop_assert!((xd - fd_v).norm() < 1e-6, "{name}: {xd:?} vs {fd_v:?}");
            prop_assert!((xdd - fd_a).norm() < 2e-6, "{name}: {xdd:?} vs {fd_a:?}");
            let (qd2, qdd2) = chain_diff::joint_motion(&model, &x, &q, &xd, &xdd).unwrap();
            prop_assert!((qd2 - qd).norm() < 1e-11 && (qdd2 - qdd).norm() < 1e-10, "{name}");
        }
    }

    #[test]
    fn general_ik_fk_round_trip(x in workspace()) {
        for robot in [samples::lth_prototype(), samples::sec2d_test(), samples::ideal()] {
            let ik = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
            prop_assert!((ik.pose().tcp(&robot) - x).norm() < 1e-14);
            for e in general_closure_errors(&robot, ik.q(), ik.pose()) {
                prop_assert!(e.abs() < 1e-12);
            }
            let fk = general::forward(&robot, ik.q(), &mut Workspace::default()).unwrap();
            // Parallelogram robots (lth, ideal) to round-off like the closed form; the tilting
            // sec2d-test robot to GENERAL_ROUND_TRIP.
            let tol = if robot.params().name == "sec2d-test" { GENERAL_ROUND_TRIP } else { ROUND_TRIP };
            prop_assert!(
                (fk.pose().tcp(&robot) - x).norm() < tol,
                "{}: {:?}", robot.params().name, fk.pose().tcp(&robot) - x
            );
            prop_assert!((fk.pose().rotation.matrix() - ik.pose().rotation.matrix()).amax() < 1e-10);
            prop_assert!(fk.residual() <= opts().tolerance);
            let tq = Model::General(robot.clone()).inverse(&x).unwrap();
            prop_assert!((tq - ik.q()).norm() < 1e-12);
        }
    }

    /// The general model of a robot with exact parallelogram clusters equals its non-parallel
    /// chain model: here a randomly perturbed chain model rebuilt with `to_robot`.
    #[test]
    fn general_equals_nonparallel_for_parallelograms(
        x in workspace(),
        dl in proptest::array::uniform3(-5e-3..5e-3f64),
        da in proptest::array::uniform3(proptest::array::uniform3(-5e-3..5e-3f64)),
        dc in proptest::array::uniform3(proptest::array::uniform3(-1e-2..1e-2f64)),
    ) {
        let template = samples::lth_prototype();
        let nominal = ChainModel::nonparallel(&template);
        let mut chains = *nominal.chains();
        for i in 0..3 {
            chains[i].length += dl[i];
            chains[i].offset += Vec3::from(da[i]);
            chains[i].c += Vec3::from(dc[i]);
        }
        let model = ChainModel::new(
            TrackLayout::Nonparallel, chains, *nominal.masses(), nominal.gravity(),
            nominal.assembly(),
        ).unwrap();
        let robot = model.to_robot(&template, "perturbed").unwrap();
        assert_general_equals_chain(&robot, &model, &x);
    }

    /// `general_diff`: plate twist along q(t) = q + q̇t + q̈t²/2 against central differences of
    /// `general::forward` (position, and the rotation log(R(t+h)R(t−h)ᵀ)/2h), and the
    /// acceleration against central differences of the analytic twist (so Newton's round-off,
    /// ~1e-13 m, is divided by h and not by h²). h = 1e-4 s: truncation ~h²·|x⁽³⁾| ~ 1e-8,
    /// round-off ~1e-13/h ~ 1e-9; tolerance 1e-6 (relative to the acceleration for the
    /// second derivatives, whose truncation error scales with them). On a robot with a tilting plate and a TCP off
    /// the plate origin so every term matters.
    #[test]
    fn general_motion_matches_finite_differences(
        x in workspace(),
        qd in proptest::array::uniform3(-1.0..1.0f64),
        qdd in proptest::array::uniform3(-3.0..3.0f64),
    ) {
        let robot = sec2d_with_tcp();
        let (qd, qdd) = (Vec3::from(qd), Vec3::from(qdd));
        let q0 = *general::inverse(&robot, &x, &mut Workspace::default()).unwrap().q();
        let q_at = |t: f64| q0 + qd * t + qdd * (t * t / 2.0);
        let qd_at = |t: f64| qd + qdd * t;
        let guess = *general::forward(&robot, &q0, &mut Workspace::default()).unwrap().pose();
        let state_at = |t: f64| general::forward(&robot, &q_at(t), &mut Workspace::starting_at(&q_at(t), &guess)).unwrap();
        let h = 1e-4;
        let (sm, s0, sp) = (state_at(-h), state_at(0.0), state_at(h));
        let (pm, pp) = (*sm.pose(), *sp.pose());
        let twist_at = |t: f64, state: &GeneralState| -> Vec6 {
            *state.motion(&robot, &qd_at(t)).unwrap().twist()
        };

        let sys = s0.motion(&robot, &qd).unwrap();
        let (twist, acc) = (*sys.twist(), sys.acceleration(&qdd));
        let v: Vec3 = twist.fixed_rows::<3>(0).into_owned();
        let w: Vec3 = twist.fixed_rows::<3>(3).into_owned();
        let fd_v = (pp.position - pm.position) / (2.0 * h);
        let fd_w = gantry_tau::math::log_so3(&(pp.rotation * pm.rotation.inverse())) / (2.0 * h);
        prop_assert!((v - fd_v).norm() < 1e-6, "v {v:?} vs {fd_v:?}");
        prop_assert!((w - fd_w).norm() < 1e-7, "ω {w:?} vs {fd_w:?}");
        let fd_acc = (twist_at(h, &sp) - twist_at(-h, &sm)) / (2.0 * h);
        prop_assert!((acc - fd_acc).norm() < 1e-6 * (1.0 + fd_acc.norm()), "{acc:?} vs {fd_acc:?}");
        let bias = sys.bias_acceleration();
        prop_assert!((sys.acceleration(&Vec3::zeros()) - bias).norm() < 1e-15);

        // TCP velocity / acceleration (with the lever arm R t) and the TCP Jacobian.
        let (tv, ta) = general_diff::tcp_motion(&robot, &s0, &qd, &qdd).unwrap();
        let fd_tv = (pp.tcp(&robot) - pm.tcp(&robot)) / (2.0 * h);
        prop_assert!((tv - fd_tv).norm() < 1e-6, "{tv:?} vs {fd_tv:?}");
        let tcp_vel_at = |t: f64, state: &GeneralState| {
            general_diff::tcp_motion(&robot, state, &qd_at(t), &Vec3::zeros()).unwrap().0
        };
        let fd_ta = (tcp_vel_at(h, &sp) - tcp_vel_at(-h, &sm)) / (2.0 * h);
        prop_assert!((ta - fd_ta).norm() < 1e-6 * (1.0 + fd_ta.norm()), "{ta:?} vs {fd_ta:?}");
        let jt = general_diff::tcp_jacobian(&robot, &s0).unwrap();
        prop_assert!((jt * qd - tv).norm() < 1e-12);

        // joint_motion inverts tcp_motion.
        let (qd2, qdd2) = general_diff::joint_motion(&robot, &s0, &tv, &ta).unwrap();
        prop_assert!((qd2 - qd).norm() < 1e-10 && (qdd2 - qdd).norm() < 1e-9);
    }

    /// Warm-started FK from a neighbouring pose (carts moved ≤ 1 mm, a 1 ms control step at
    /// 1 m/s) converges in at most 3 Newton iterations.
    #[test]
    fn warm_started_general_fk_is_fast(x in workspace(), dq in proptest::array::uniform3(-1e-3..1e-3f64)) {
        for robot in [samples::lth_prototype(), samples::sec2d_test()] {
            let start = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
            let q = start.q() + Vec3::from(dq);
            let warm = general::forward(&robot, &q, &mut Workspace::starting_at(&q, start.pose())).unwrap();
            prop_assert!(warm.iterations() <= 3, "{} iterations", warm.iterations());
            let cold = general::forward(&robot, &q, &mut Workspace::default()).unwrap();
            prop_assert!((warm.pose().position - cold.pose().position).norm() < 1e-10);
            let ik_warm = general::inverse(&robot, &x, &mut Workspace::starting_at(start.q(), start.pose())).unwrap();
            prop_assert_eq!(ik_warm.iterations(), 0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Newton robustness: FK warm-started from the pose of any other workspace point (up to
    /// ~1.6 m and a few degrees away) converges to the cold-start solution, i.e. it stays on the
    /// configured assembly branch.
    #[test]
    fn general_fk_from_a_distant_guess(x in workspace(), y in workspace()) {
        for robot in [samples::lth_prototype(), samples::sec2d_test()] {
            let target = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
            let other = general::inverse(&robot, &y, &mut Workspace::default()).unwrap();
            let warm = general::forward(&robot, target.q(), &mut Workspace::starting_at(target.q(), other.pose())).unwrap();
            prop_assert!((warm.pose().tcp(&robot) - x).norm() < GENERAL_ROUND_TRIP);
            let ik = general::inverse(&robot, &x, &mut Workspace::starting_at(other.q(), other.pose())).unwrap();
            prop_assert!((ik.q() - target.q()).norm() < GENERAL_ROUND_TRIP);
        }
    }
}

#[test]
fn warm_start_does_not_flip_the_plate() {
    // Regression: warm-started from this other pose, IK converged with the plate turned 90°
    // about y (all six links closed, every c·Δ > 0).
    let robot = samples::sec2d_test();
    let x = Vec3::new(0.12121669514285137, 2.461325056304498, -0.4);
    let y = Vec3::new(1.426642046091432, 2.152803608550938, -0.5107827827831609);
    let target = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
    let other = general::inverse(&robot, &y, &mut Workspace::default()).unwrap();
    let ik = general::inverse(
        &robot,
        &x,
        &mut Workspace::starting_at(other.q(), other.pose()),
    )
    .unwrap();
    assert!(
        (ik.q() - target.q()).norm() < GENERAL_ROUND_TRIP,
        "{:?}",
        ik.q()
    );
    assert!(ik.pose().rotation.angle() < general::MAX_WARM_START_TILT);
    // A tilted warm guess is fine as long as the solution is not.
    let mut tilted = *other.pose();
    tilted.rotation = Rot3::from_scaled_axis(Vec3::new(0.0, 1.5, 0.0));
    let fk = general::forward(
        &robot,
        target.q(),
        &mut Workspace::starting_at(target.q(), &tilted),
    )
    .unwrap();
    assert!((fk.pose().tcp(&robot) - x).norm() < GENERAL_ROUND_TRIP);
}

/// A sec2d-test robot whose TCP is off the plate origin.
fn sec2d_with_tcp() -> Robot {
    let mut p = samples::sec2d_test().params().clone();
    p.plate.tcp = [0.05, 0.1, -0.2];
    Robot::new(p).unwrap()
}

/// IK and FK of the general `robot` agree with the per-chain `model` to 1e-9 m (Newton's
/// residual and the plate rotation, which must stay at identity, are at round-off).
fn assert_general_equals_chain(robot: &Robot, model: &ChainModel, x: &Vec3) {
    let q = chain::inverse(model, x).unwrap();
    let ik = general::inverse(robot, x, &mut Workspace::default()).unwrap();
    assert!((ik.q() - q).norm() < 1e-9, "{:?} vs {q:?}", ik.q());
    assert!(ik.pose().rotation.angle() < 1e-12);
    let fk = general::forward(robot, &q, &mut Workspace::default()).unwrap();
    assert!((fk.pose().tcp(robot) - x).norm() < 1e-9);
    assert!(fk.pose().rotation.angle() < 1e-12);
    let j = chain_diff::jacobian(model, x, &q).unwrap();
    let jg = general_diff::tcp_jacobian(robot, &fk).unwrap();
    assert!((j - jg).amax() < 1e-8);
}

#[test]
fn general_equals_nonparallel_on_lth_prototype() {
    let robot = samples::lth_prototype();
    let model = ChainModel::nonparallel(&robot);
    for x in grid() {
        assert_general_equals_chain(&robot, &model, &x);
    }
    let robot = samples::ideal();
    let model = ChainModel::parallel(&robot, None).unwrap();
    for x in grid() {
        assert_general_equals_chain(&robot, &model, &x);
    }
}

#[test]
fn sec2d_plate_tilts_and_round_trips() {
    let robot = samples::sec2d_test();
    let mut angles = Vec::new();
    for x in grid() {
        let ik = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
        let fk = general::forward(&robot, ik.q(), &mut Workspace::default()).unwrap();
        assert!((fk.pose().tcp(&robot) - x).norm() < GENERAL_ROUND_TRIP);
        angles.push(fk.pose().rotation.angle().to_degrees());
        // Per-chain model of the same robot is off by millimetres, not round-off.
        let q_np = chain::inverse(&ChainModel::nonparallel(&robot), &x).unwrap();
        assert!((q_np - ik.q()).norm() > 1e-4);
    }
    let max = angles.iter().copied().fold(0.0, f64::max);
    let min = angles.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(max > 1.0, "max tilt {max} deg");
    assert!(max - min > 0.1, "tilt does not vary: [{min}, {max}] deg");
}

/// A point at distance `L_i + extra` from chain `i`'s track line, towards the other two lines
/// (so the other chains still reach it).
fn beyond_reach(model: &ChainModel, i: usize, extra: f64) -> Vec3 {
    let ch = model.chains();
    let x0 = Vec3::new(0.75, 0.0, 0.0);
    let foot = |k: usize| {
        let c = ch[k].c;
        ch[k].offset + c * (c.dot(&(x0 - ch[k].offset)) / c.norm_squared())
    };
    let others: Vec3 = (0..3).filter(|&k| k != i).map(foot).sum::<Vec3>() / 2.0;
    let c = ch[i].c.normalize();
    let toward = others - foot(i);
    let n = (toward - c * c.dot(&toward)).normalize();
    foot(i) + n * (ch[i].length + extra)
}

#[test]
fn unreachable_tcp_names_chain_and_shortfall() {
    for (name, model) in chain_models() {
        for i in 0..3 {
            let x = beyond_reach(&model, i, 0.1);
            for e in [
                chain::inverse(&model, &x).unwrap_err(),
                chain::inverse_all(&model, &x).unwrap_err(),
            ] {
                match e {
                    KinematicsError::Unreachable { chain, shortfall } => {
                        assert_eq!(chain, i + 1, "{name}");
                        assert!((shortfall - 0.1).abs() < 1e-12, "{name}: {shortfall}");
                    }
                    other => panic!("{name}: {other:?}"),
                }
            }
        }
    }
    let robot = samples::lth_prototype();
    let model = ChainModel::nonparallel(&robot);
    for i in 0..3 {
        let x = beyond_reach(&model, i, 0.05);
        match general::inverse(&robot, &x, &mut Workspace::default()) {
            Err(KinematicsError::Unreachable { chain, shortfall }) => {
                assert_eq!(chain, i + 1);
                assert!((shortfall - 0.05).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn out_of_stroke_is_reported() {
    for (name, model) in chain_models() {
        // Far along the tracks: every cart beyond its 3.5 m stroke; chain 1 is reported first.
        let x = Vec3::new(6.5, 2.3, -0.7);
        match chain::inverse(&model, &x) {
            Err(KinematicsError::OutOfStroke { chain, q, min, max }) => {
                assert_eq!((chain, min, max), (1, -1.0, 3.5), "{name}");
                assert!(q > 3.5);
                let roots = chain::chain_roots(&model.chains()[0], 0, &x).unwrap();
                assert_eq!(q, roots[0]);
            }
            other => panic!("{name}: {other:?}"),
        }
        // inverse_all flags but does not enforce.
        assert!(
            chain::inverse_all(&model, &x)
                .unwrap()
                .iter()
                .all(|s| !s.within_stroke)
        );
        let q = Vec3::new(1.0, 3.6, 1.0);
        match chain::forward(&model, &q) {
            Err(KinematicsError::OutOfStroke { chain, q, .. }) => {
                assert_eq!((chain, q), (2, 3.6), "{name}")
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    let robot = samples::sec2d_test();
    let q = Vec3::new(1.0, 1.0, -1.5);
    assert!(matches!(
        general::forward(&robot, &q, &mut Workspace::default()),
        Err(KinematicsError::OutOfStroke { chain: 3, .. })
    ));
    assert!(matches!(
        general::inverse(
            &robot,
            &Vec3::new(6.5, 2.3, -0.7),
            &mut Workspace::default()
        ),
        Err(KinematicsError::OutOfStroke { .. })
    ));
}

#[test]
fn nan_inputs_are_non_finite_errors() {
    let robot = samples::sec2d_test();
    let model = ChainModel::nonparallel(&robot);
    let x = Vec3::new(0.75, 2.3, -0.7);
    let q = chain::inverse(&model, &x).unwrap();
    let bad = Vec3::new(f64::NAN, 0.0, 0.0);
    let inf = Vec3::new(0.0, f64::NEG_INFINITY, 0.0);
    let nonfinite = |r: Result<(), KinematicsError>| {
        assert!(matches!(r, Err(KinematicsError::NonFinite { .. })), "{r:?}")
    };
    for b in [bad, inf] {
        nonfinite(chain::inverse(&model, &b).map(drop));
        nonfinite(chain::inverse_all(&model, &b).map(drop));
        nonfinite(chain::forward(&model, &b).map(drop));
        nonfinite(chain::forward_both(&model, &b).map(drop));
        nonfinite(chain_diff::inverse_jacobian(&model, &b, &q).map(drop));
        nonfinite(chain_diff::jacobian(&model, &x, &b).map(drop));
        nonfinite(chain_diff::tcp_motion(&model, &x, &q, &b, &q).map(drop));
        nonfinite(chain_diff::joint_motion(&model, &x, &q, &x, &b).map(drop));
        nonfinite(general::forward(&robot, &b, &mut Workspace::default()).map(drop));
        nonfinite(general::inverse(&robot, &b, &mut Workspace::default()).map(drop));
        let pose = PlatePose {
            position: b,
            rotation: Rot3::identity(),
        };
        nonfinite(general::forward(&robot, &q, &mut Workspace::starting_at(&q, &pose)).map(drop));
        nonfinite(GeneralState::new(&robot, &q, &pose, 1e-13).map(drop));
        nonfinite(GeneralState::new(&robot, &b, &pose, 1e-13).map(drop));
        let state = general::forward(&robot, &q, &mut Workspace::default()).unwrap();
        nonfinite(general_diff::tcp_motion(&robot, &state, &b, &q).map(drop));
        nonfinite(state.motion(&robot, &b).map(drop));
        nonfinite(Model::General(robot.clone()).inverse(&b).map(drop));
        nonfinite(Model::Chain(model.clone()).forward(&b).map(drop));
        nonfinite(Model::General(robot.clone()).jacobian(&b).map(drop));
    }
}

/// The TCP with chain `i`'s link perpendicular to its track (c_i·Δ_i = 0, the double root of
/// its IK), and cart positions consistent with it.
fn serial_singular_configuration(model: &ChainModel, i: usize) -> (Vec3, Vec3) {
    let x = beyond_reach(model, i, 0.0);
    let mut q = chain::inverse_branch(model, &x, [IkBranch::Ahead; 3]).unwrap_or_else(|_| {
        // The double root may round to a tiny negative discriminant: take the foot point.
        let mut q = Vec3::zeros();
        for k in 0..3 {
            q[k] = chain::chain_roots(&model.chains()[k], k, &x).map_or(0.0, |r| r[0]);
        }
        q
    });
    let c = model.chains()[i].c;
    q[i] = c.dot(&(x - model.chains()[i].offset)) / c.norm_squared();
    (x, q)
}

#[test]
fn serial_singularity_is_reported() {
    for (name, model) in chain_models() {
        for i in 0..3 {
            let (x, q) = serial_singular_configuration(&model, i);
            assert!(closure_errors(&model, &x, &q)[i].abs() < 1e-12);
            for r in [
                chain_diff::inverse_jacobian(&model, &x, &q).map(drop),
                chain_diff::jacobian(&model, &x, &q).map(drop),
                chain_diff::tcp_motion(&model, &x, &q, &Vec3::zeros(), &Vec3::zeros()).map(drop),
                chain_diff::joint_motion(&model, &x, &q, &Vec3::zeros(), &Vec3::zeros()).map(drop),
            ] {
                match r {
                    Err(KinematicsError::SerialSingularity { chain, angle_deg }) => {
                        assert_eq!(chain, i + 1, "{name}");
                        assert!(angle_deg.abs() < 1e-6, "{name}: {angle_deg}");
                    }
                    other => panic!("{name} chain {}: {other:?}", i + 1),
                }
            }
            let cond = conditioning::chain_conditioning(&model, &x, &q).unwrap();
            assert!((cond.link_track_angle_deg[i] - 90.0).abs() < 1e-6);
        }
    }
}

/// The general model reports a serial singularity as the per-chain models do (it used to
/// return a finite J_TCP with J⁻¹ ~ 1e16, and `joint_motion` called it a parallel singularity).
#[test]
fn general_serial_singularity_is_reported() {
    let check = |robot: &Robot, state: &GeneralState, i: usize, what: &str| {
        for r in [
            general_diff::tcp_jacobian(robot, state).map(drop),
            general_diff::joint_motion(robot, state, &Vec3::x(), &Vec3::zeros()).map(drop),
            Model::General(robot.clone()).jacobian(state.q()).map(drop),
        ] {
            match r {
                Err(KinematicsError::SerialSingularity { chain, angle_deg }) => {
                    assert_eq!(chain, i + 1, "{what}");
                    assert!(angle_deg.abs() < 1e-6, "{what}: {angle_deg}");
                }
                other => panic!("{what} chain {}: {other:?}", i + 1),
            }
        }
    };
    // lth: parallelogram clusters, so the per-chain model's singular configurations are the
    // general model's.
    let robot = samples::lth_prototype();
    let model = ChainModel::nonparallel(&robot);
    for i in 0..3 {
        let (x, q) = serial_singular_configuration(&model, i);
        let pose = PlatePose {
            position: x - robot.plate().tcp,
            rotation: Rot3::identity(),
        };
        let state = GeneralState::new(&robot, &q, &pose, 1e-12).unwrap();
        check(&robot, &state, i, "lth");
    }
    // The pose of the report: chain 1 of the ideal robot exactly perpendicular to its track.
    let robot = samples::ideal();
    let x = Vec3::new(0.5, 1.835_552_226_015_919_4, -1.198_790_398_965_582);
    let state = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
    let singular = (0..3).find(|&i| {
        let d = state.links().delta[robot.representative_link(i)];
        (robot.tracks()[i].unit.dot(&d) / d.norm()).abs() < 1e-9
    });
    check(&robot, &state, singular.unwrap(), "ideal");
    // Away from it the general Jacobian is unchanged.
    let state = general::inverse(
        &robot,
        &Vec3::new(0.75, 2.3, -0.7),
        &mut Workspace::default(),
    )
    .unwrap();
    assert!(general_diff::tcp_jacobian(&robot, &state).is_ok());
}

/// Cart positions on the boundary of the assembly region (the two FK solutions coincide),
/// found by bisection along cart 1 from the workspace centre, with the TCP there.
fn parallel_singular_configuration(model: &ChainModel) -> (Vec3, Vec3) {
    let q0 = chain::inverse(model, &Vec3::new(0.75, 2.3, -0.7)).unwrap();
    let (mut lo, mut hi) = (0.0, 6.0);
    assert!(chain::forward_both(model, &(q0 + Vec3::x() * hi)).is_err());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chain::forward_both(model, &(q0 + Vec3::x() * mid)).is_ok() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let q = q0 + Vec3::x() * lo;
    let both = chain::forward_both(model, &q).unwrap();
    // At the boundary z = sqrt(gap) with gap ~ round-off: the two solutions meet to ~1e-7 m.
    assert!((both[0] - both[1]).norm() < 1e-6, "{both:?}");
    (0.5 * (both[0] + both[1]), q)
}

/// The quick conditioning test never passes a configuration the exact measure rejects, and
/// decides the well-conditioned workspace on its own.
#[test]
fn quick_conditioning_test_is_sufficient() {
    let exact_ok = |c: &conditioning::Conditioning, max: f64, margin: f64| {
        c.link_matrix_condition <= max
            && c.link_track_angle_deg
                .iter()
                .all(|a| (a - 90.0).abs() >= margin)
    };
    let limits = [
        (100.0, 5.0),
        (10.0, 20.0),
        (5.0, 40.0),
        (3.5, 60.0),
        (2.5, 5.0),
    ];
    let (mut quick, mut total) = (0, 0);
    for (name, model) in chain_models() {
        let (xs, qs) = parallel_singular_configuration(&model);
        let mut configs: Vec<(Vec3, Vec3)> = grid()
            .into_iter()
            .map(|x| (x, chain::inverse(&model, &x).unwrap()))
            .collect();
        configs.push((xs, qs));
        configs.extend((0..3).map(|i| serial_singular_configuration(&model, i)));
        for (x, q) in configs {
            let c = conditioning::chain_conditioning(&model, &x, &q).unwrap();
            for (max, margin) in limits {
                total += 1;
                if conditioning::chain_certainly_within(&model, &x, &q, max, margin) {
                    quick += 1;
                    assert!(
                        exact_ok(&c, max, margin),
                        "{name} {x} {max} {margin}: {c:?}"
                    );
                }
            }
            assert!(!conditioning::chain_certainly_within(
                &model, &xs, &qs, 100.0, 5.0
            ));
        }
        for x in grid() {
            let q = chain::inverse(&model, &x).unwrap();
            assert!(
                conditioning::chain_certainly_within(&model, &x, &q, 100.0, 5.0),
                "{name} {x}"
            );
        }
    }
    assert!(quick > total / 3 && quick < total, "{quick} of {total}");
    let robot = samples::sec2d_test();
    for x in grid() {
        let sol = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
        let (c, _) = conditioning::general_conditioning(&robot, &sol).unwrap();
        assert!(conditioning::general_certainly_within(
            &robot, &sol, 100.0, 5.0
        ));
        for (max, margin) in limits {
            if conditioning::general_certainly_within(&robot, &sol, max, margin) {
                assert!(exact_ok(&c, max, margin), "{x} {max} {margin}: {c:?}");
            }
        }
    }
    let nan = Vec3::repeat(f64::NAN);
    let model = ChainModel::nonparallel(&robot);
    assert!(!conditioning::chain_certainly_within(
        &model, &nan, &nan, 100.0, 5.0
    ));
}

#[test]
fn parallel_singularity_is_reported() {
    for (name, model) in chain_models() {
        let (x, q) = parallel_singular_configuration(&model);
        for e in closure_errors(&model, &x, &q) {
            assert!(e.abs() < 1e-12, "{name}: {e}");
        }
        for r in [
            chain_diff::link_matrices(&model, &x, &q).map(drop),
            chain_diff::jacobian(&model, &x, &q).map(drop),
            chain_diff::tcp_motion(&model, &x, &q, &Vec3::zeros(), &Vec3::zeros()).map(drop),
        ] {
            assert!(
                matches!(r, Err(KinematicsError::ParallelSingularity { .. })),
                "{name}: {r:?}"
            );
        }
        // J⁻¹ = B⁻¹A and the inverse motion map need only B⁻¹: finite here, and J⁻¹ still
        // matches central differences of the IK (h = 1e-6 m, as above).
        let jinv = chain_diff::inverse_jacobian(&model, &x, &q).unwrap();
        let h = 1e-6;
        let branch: [IkBranch; 3] = std::array::from_fn(|i| {
            let d = chain::link_vectors(&model, &x, &q)[i];
            IkBranch::from_sign(model.chains()[i].c.dot(&d))
        });
        let ik = |x: Vec3| {
            let all = chain::inverse_all(&model, &x).unwrap();
            all.into_iter().find(|s| s.branch == branch).unwrap().q
        };
        for c in 0..3 {
            let e = Vec3::ith(c, h);
            let fd = (ik(x + e) - ik(x - e)) / (2.0 * h);
            let col: Vec3 = jinv.column(c).into_owned();
            assert!(rel_err(&col, &fd) < 1e-7, "{name}: {col:?} vs {fd:?}");
        }
        let (qd, _) = chain_diff::joint_motion(&model, &x, &q, &Vec3::x(), &Vec3::zeros()).unwrap();
        assert!((qd - jinv.column(0)).norm() < 1e-12);
        let cond = conditioning::chain_conditioning(&model, &x, &q).unwrap();
        assert!(cond.link_matrix_condition > 1e8, "{name}: {cond:?}");
    }
    // The general model at the same singular configuration (lth: parallelograms).
    let robot = samples::lth_prototype();
    let (x, q) = parallel_singular_configuration(&ChainModel::nonparallel(&robot));
    let pose = PlatePose {
        position: x - robot.plate().tcp,
        rotation: Rot3::identity(),
    };
    let state = GeneralState::new(&robot, &q, &pose, 1e-12).unwrap();
    assert!(matches!(
        state.velocity_map(&robot),
        Err(KinematicsError::ParallelSingularity { .. })
    ));
    assert!(matches!(
        general_diff::tcp_jacobian(&robot, &state),
        Err(KinematicsError::ParallelSingularity { .. })
    ));
}

#[test]
fn general_fk_far_outside_assembly_is_an_error() {
    let robot = samples::sec2d_test();
    let good = general::inverse(
        &robot,
        &Vec3::new(0.75, 2.3, -0.7),
        &mut Workspace::default(),
    )
    .unwrap();
    // Carts 4.5 m apart: the links cannot close.
    let q = Vec3::new(3.5, -1.0, 3.5);
    assert!(matches!(
        general::forward(&robot, &q, &mut Workspace::default()),
        Err(KinematicsError::NoAssembly { .. })
    ));
    // A warm start does not help: Newton fails, the cold-start fallback reports NoAssembly.
    assert!(matches!(
        general::forward(&robot, &q, &mut Workspace::starting_at(&q, good.pose())),
        Err(KinematicsError::NoAssembly { .. })
    ));
    // An absurd warm start (plate 1e8 m away, turned 172°) diverges; the fallback recovers.
    let far = PlatePose {
        position: Vec3::new(1e8, -1e8, 1e8),
        rotation: Rot3::from_scaled_axis(Vec3::new(3.0, 0.0, 0.0)),
    };
    let sol = general::forward(
        &robot,
        good.q(),
        &mut Workspace::starting_at(good.q(), &far),
    )
    .unwrap();
    assert!((sol.pose().position - good.pose().position).norm() < GENERAL_ROUND_TRIP);
    let far_q = Vec3::new(-1e3, 1e3, 0.0);
    let mut far_pose = *good.pose();
    far_pose.rotation = far.rotation;
    let ik = general::inverse(
        &robot,
        &good.pose().tcp(&robot),
        &mut Workspace::starting_at(&far_q, &far_pose),
    )
    .unwrap();
    assert!((ik.q() - good.q()).norm() < GENERAL_ROUND_TRIP);
    // A one-iteration budget reports NotConverged with the residual.
    let tight = NewtonOptions {
        max_iterations: 1,
        ..opts()
    };
    assert!(matches!(
        general::forward(&robot, good.q(), &mut Workspace::new(tight)),
        Err(KinematicsError::NotConverged { iterations: 1, .. })
    ));
}

/// Huge, tiny, negative or ordinary components.
fn wide() -> impl Strategy<Value = f64> {
    prop_oneof![
        -5.0..5.0f64,
        (-300i32..300, -1.0..1.0f64).prop_map(|(e, m)| m * 10f64.powi(e)),
        Just(0.0),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(f64::MIN_POSITIVE),
    ]
}

fn wide3() -> impl Strategy<Value = Vec3> {
    (wide(), wide(), wide()).prop_map(|(a, b, c)| Vec3::new(a, b, c))
}

fn finite<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Every `Ok` value is finite and no error carries a NaN.
fn check<T>(
    what: &str,
    r: Result<T, KinematicsError>,
    ok: impl Fn(&T) -> bool,
) -> Result<(), TestCaseError> {
    match r {
        Ok(v) => prop_assert!(ok(&v), "{what}: non-finite Ok value"),
        Err(e) => prop_assert!(!format!("{e:?}").contains("NaN"), "{what}: {e:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn no_nan_escapes(x in wide3(), q in wide3(), v in wide3(), a in wide3(), rot in wide3()) {
        let robot = samples::sec2d_test();
        let model = ChainModel::nonparallel(&robot);
        check("chain::inverse", chain::inverse(&model, &x), finite)?;
        check("chain::inverse_all", chain::inverse_all(&model, &x), |s| s.iter().all(|s| finite(&s.q)))?;
        check("chain::forward", chain::forward(&model, &q), finite)?;
        check("chain::forward_both", chain::forward_both(&model, &q), |b| finite(&b[0]) && finite(&b[1]))?;
        check("chain_diff::inverse_jacobian", chain_diff::inverse_jacobian(&model, &x, &q), finite)?;
        check("chain_diff::jacobian", chain_diff::jacobian(&model, &x, &q), finite)?;
        check("chain_diff::tcp_motion", chain_diff::tcp_motion(&model, &x, &q, &v, &a), |(p, r)| finite(p) && finite(r))?;
        check("chain_diff::joint_motion", chain_diff::joint_motion(&model, &x, &q, &v, &a), |(p, r)| finite(p) && finite(r))?;
        let pose = PlatePose { position: x, rotation: Rot3::from_scaled_axis(rot.map(|r| r.clamp(-4.0, 4.0))) };
        let sol_ok = |s: &GeneralState| finite(s.q()) && finite(&s.pose().position)
            && finite(s.pose().rotation.matrix()) && s.residual().is_finite();
        check("general::forward", general::forward(&robot, &q, &mut Workspace::default()), sol_ok)?;
        check("general::forward", general::forward(&robot, &q, &mut Workspace::starting_at(&q, &pose)), sol_ok)?;
        check("general::inverse", general::inverse(&robot, &x, &mut Workspace::default()), sol_ok)?;
        check("GeneralState::new", GeneralState::new(&robot, &q, &pose, 1e-13), sol_ok)?;
        // The differential maps at an FK state (wide q are mostly rejected by the FK itself).
        let qn = Vec3::new(1.02, 0.76, 0.89) + q.map(|c| c.clamp(-0.3, 0.3));
        if let Ok(state) = general::forward(&robot, &qn, &mut Workspace::default()) {
            check("GeneralState::motion", state.motion(&robot, &v), |m| finite(m.velocity_map()) && finite(m.twist()) && finite(m.bias_acceleration()))?;
            check("general_diff::tcp_jacobian", general_diff::tcp_jacobian(&robot, &state), finite)?;
            check("general_diff::tcp_motion", general_diff::tcp_motion(&robot, &state, &v, &a), |(p, r)| finite(p) && finite(r))?;
            check("general_diff::joint_motion", general_diff::joint_motion(&robot, &state, &v, &a), |(p, r)| finite(p) && finite(r))?;
        }
        // Near-workspace inputs too (wide inputs are mostly rejected early).
        let xn = Vec3::new(0.75, 2.3, -0.7) + x.map(|c| c.clamp(-1.0, 1.0));
        check("chain::inverse", chain::inverse(&model, &xn), finite)?;
        check("general::inverse", general::inverse(&robot, &xn, &mut Workspace::default()), sol_ok)?;
        check("conditioning::chain_conditioning", conditioning::chain_conditioning(&model, &xn, &q.map(|c| c.clamp(-1.0, 3.5))),
            |c| !c.link_matrix_condition.is_nan() && c.link_track_angle_deg.iter().all(|a| a.is_finite()))?;
    }
}

#[test]
fn trait_matches_free_functions() {
    let robot = samples::sec2d_test();
    let x = Vec3::new(0.3, 2.5, -0.5);
    let model = Model::General(robot.clone());
    let q = model.inverse(&x).unwrap();
    let pose = model.forward(&q).unwrap();
    assert!((pose.tcp - x).norm() < GENERAL_ROUND_TRIP);
    let j = model.jacobian(&q).unwrap();
    let fk = general::forward(&robot, &q, &mut Workspace::default()).unwrap();
    assert_eq!(j, general_diff::tcp_jacobian(&robot, &fk).unwrap());
    // The twist map of the closure system is the general Jacobian's source.
    let sys = fk.motion(&robot, &Vec3::x()).unwrap();
    let tw: Vec6 = *sys.twist();
    assert!((tw.fixed_rows::<3>(0) - j.column(0)).norm() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `math::log_so3` inverts `exp_so3` to round-off from tiny angles up to π − 0.01 (where it
    /// switches to nalgebra's axis extraction).
    #[test]
    fn rotation_vector_inverts_exp(axis in proptest::array::uniform3(-1.0..1.0f64), e in -12.0..0.49f64) {
        let axis = Vec3::from(axis);
        prop_assume!(axis.norm() > 1e-3);
        let theta = axis.normalize() * (10f64.powf(e)).min(std::f64::consts::PI - 0.01);
        let r = gantry_tau::math::exp_so3(&theta);
        let back = PlatePose { position: Vec3::zeros(), rotation: r }.rotation_vector();
        prop_assert!((back - theta).norm() < 1e-15 * (1.0 + 10.0 * theta.norm()), "{theta:?} vs {back:?}");
    }
}

/// Golden values written by `tools/golden_kinematics.py` (an independent NumPy
/// implementation; format documented at the top of the script).
const GOLDEN: &str = include_str!("../data/kinematics_golden.json");

fn gv3(v: &serde_json::Value) -> Vec3 {
    let a = v.as_array().expect("3-vector");
    assert_eq!(a.len(), 3);
    Vec3::from_fn(|i, _| a[i].as_f64().expect("number"))
}

fn gm3(v: &serde_json::Value) -> gantry_tau::math::Mat3 {
    let rows: Vec<Vec3> = v.as_array().expect("3x3").iter().map(gv3).collect();
    assert_eq!(rows.len(), 3);
    gantry_tau::math::Mat3::from_rows(&[
        rows[0].transpose(),
        rows[1].transpose(),
        rows[2].transpose(),
    ])
}

/// `|a - b| ≤ 1e-10 · max(1, |b|)` componentwise: both sides are at round-off (~1e-14 m), the
/// margin covers the Jacobians' conditioning and NumPy's different operation order.
fn assert_golden<const R: usize, const C: usize>(
    what: &str,
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
) {
    for (x, y) in a.iter().zip(b.iter()) {
        assert!(
            (x - y).abs() <= 1e-10 * y.abs().max(1.0),
            "{what}: {a:?} vs golden {b:?}"
        );
    }
}

#[test]
fn golden_values_match_independent_implementation() {
    let golden: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    assert_eq!(golden["format"], 1);
    let sets = golden["chain"].as_array().unwrap();
    assert_eq!(sets.len(), 4);
    let mut checked = 0;
    for set in sets {
        let name = set["robot"].as_str().unwrap();
        let robot = samples::load(name).unwrap();
        let model = match set["model"].as_str().unwrap() {
            "nonparallel" => ChainModel::nonparallel(&robot),
            "parallel" => ChainModel::parallel(&robot, None).unwrap(),
            other => panic!("unknown model {other}"),
        };
        let cases = set["cases"].as_array().unwrap();
        assert!(cases.len() >= 20);
        for case in cases {
            let x = gv3(&case["tcp"]);
            for i in 0..3 {
                let roots = chain::chain_roots(&model.chains()[i], i, &x).unwrap();
                let g = &case["roots"][i];
                assert_golden(
                    "roots",
                    &nalgebra::Vector2::from(roots),
                    &nalgebra::Vector2::new(g[0].as_f64().unwrap(), g[1].as_f64().unwrap()),
                );
            }
            let all = chain::inverse_all(&model, &x).unwrap();
            for (n, sol) in all.iter().enumerate() {
                assert_golden(&format!("{name} ik[{n}]"), &sol.q, &gv3(&case["ik"][n]));
            }
            let q = all[0].q;
            assert_golden(
                "J⁻¹",
                &chain_diff::inverse_jacobian(&model, &x, &q).unwrap(),
                &gm3(&case["jinv"]),
            );
            assert_golden(
                "J",
                &chain_diff::jacobian(&model, &x, &q).unwrap(),
                &gm3(&case["j"]),
            );
            let both = chain::forward_both(&model, &gv3(&case["fk_q"])).unwrap();
            assert_golden("fk+", &both[0], &gv3(&case["fk"][0]));
            assert_golden("fk-", &both[1], &gv3(&case["fk"][1]));
            checked += 1;
        }
    }
    for set in golden["general"].as_array().unwrap() {
        let robot = samples::load(set["robot"].as_str().unwrap()).unwrap();
        let cases = set["cases"].as_array().unwrap();
        assert!(cases.len() >= 20);
        for case in cases {
            let ik =
                general::inverse(&robot, &gv3(&case["tcp"]), &mut Workspace::default()).unwrap();
            assert_golden("general ik q", ik.q(), &gv3(&case["ik_q"]));
            assert_golden(
                "general ik R",
                ik.pose().rotation.matrix(),
                &gm3(&case["ik_rotation"]),
            );
            let fk =
                general::forward(&robot, &gv3(&case["fk_q"]), &mut Workspace::default()).unwrap();
            assert_golden(
                "general fk x",
                &fk.pose().position,
                &gv3(&case["fk_position"]),
            );
            assert_golden(
                "general fk R",
                fk.pose().rotation.matrix(),
                &gm3(&case["fk_rotation"]),
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 4 * 20 + 2 * 20);
}

/// The robot with its strokes lifted, so that every IK branch is in stroke.
fn unbounded(robot: &Robot) -> Robot {
    let mut p = robot.params().clone();
    for t in &mut p.tracks {
        t.stroke = [-1e6, 1e6];
    }
    Robot::new(p).unwrap()
}

/// `inverse_branch` finds each of the 8 branches on the robots with and without parallelogram
/// clusters: the solution is on the requested branch, closes the links, puts the TCP where asked,
/// and the general FK of a robot assembled in that mode returns the same plate pose from a
/// nearby start. The eight solutions are distinct; `inverse` is the configured branch's.
#[test]
fn general_ik_on_every_branch_round_trips_through_fk() {
    use gantry_tau::robot::AssemblyParams;
    for robot in [samples::sec2d_test(), samples::lth_prototype()] {
        let free = unbounded(&robot);
        for x in [Vec3::new(0.75, 2.3, -0.7), Vec3::new(0.3, 2.5, -0.5)] {
            let branches = chain::inverse_all(&ChainModel::nonparallel(&robot), &x).unwrap();
            let mut found: Vec<Vec3> = Vec::new();
            for b in &branches {
                let name = robot.params().name.clone();
                let s = general::inverse_branch(&free, &x, b.branch, &mut Workspace::default())
                    .unwrap_or_else(|e| panic!("{name} {x:?} {:?}: {e}", b.branch));
                assert_eq!(general::ik_branch_of(&free, &s), b.branch);
                assert!((s.tcp(&free) - x).norm() < 1e-14);
                assert!(
                    general_closure_errors(&free, s.q(), s.pose())
                        .iter()
                        .all(|e| e.abs() < 1e-12)
                );
                let assembled = free.with_assembly(AssemblyParams {
                    ik_branch: b.branch,
                    fk_solution: general::fk_solution_of(&free, &s),
                });
                // From a start 1 mm and 0.6° away (the cold start, the chain model's FK, has no
                // solution near some of these branches' parallel singularities).
                let start = PlatePose {
                    position: s.pose().position + Vec3::repeat(1e-3),
                    rotation: Rot3::from_scaled_axis(Vec3::new(0.01, -0.005, 0.0))
                        * s.pose().rotation,
                };
                let fk = general::forward(
                    &assembled,
                    s.q(),
                    &mut Workspace::starting_at(s.q(), &start),
                )
                .unwrap_or_else(|e| panic!("{name} {x:?} {:?}: {e}", b.branch));
                assert!(
                    (fk.tcp(&assembled) - x).norm() < GENERAL_ROUND_TRIP,
                    "{name} {:?}",
                    b.branch
                );
                assert!((fk.pose().rotation.matrix() - s.pose().rotation.matrix()).amax() < 1e-9);
                assert!(
                    found.iter().all(|q| (q - s.q()).norm() > 1e-3),
                    "{name}: a branch twice"
                );
                found.push(*s.q());
                // With the robot's own strokes: the same solution, or out of stroke.
                match general::inverse_branch(&robot, &x, b.branch, &mut Workspace::default()) {
                    Ok(t) => assert!((t.q() - s.q()).norm() < 1e-12 && b.within_stroke),
                    Err(e) => assert!(matches!(e, KinematicsError::OutOfStroke { .. }), "{e}"),
                }
            }
            assert_eq!(found.len(), 8);
            let configured = general::inverse(&robot, &x, &mut Workspace::default()).unwrap();
            let branch = general::inverse_branch(
                &robot,
                &x,
                robot.assembly().ik_branch,
                &mut Workspace::default(),
            )
            .unwrap();
            assert_eq!(configured.q(), branch.q());
        }
    }
}

/// A state is only built from cart positions and a plate pose that close the six links.
#[test]
fn a_state_cannot_be_built_from_a_mismatched_pose() {
    let robot = samples::sec2d_test();
    let tol = NewtonOptions::default().tolerance;
    let fk =
        general::forward(&robot, &Vec3::new(1.0, 0.8, 0.9), &mut Workspace::default()).unwrap();
    let same = GeneralState::new(&robot, fk.q(), fk.pose(), tol).unwrap();
    assert_eq!(same.pose(), fk.pose());
    assert!(same.residual() <= tol);
    let moved = fk.q() + Vec3::new(1e-3, 0.0, 0.0);
    assert!(matches!(
        GeneralState::new(&robot, &moved, fk.pose(), tol),
        Err(KinematicsError::InconsistentState { .. })
    ));
    let mut turned = *fk.pose();
    turned.rotation = Rot3::from_scaled_axis(Vec3::new(0.0, 0.0, 1e-3)) * turned.rotation;
    let err = GeneralState::new(&robot, fk.q(), &turned, tol).unwrap_err();
    let KinematicsError::InconsistentState {
        residual,
        tolerance,
    } = err
    else {
        panic!("{err:?}");
    };
    assert!(residual > 1e-6 && tolerance == tol, "{residual}");
    assert!(err.to_string().contains("do not belong together"));
}

/// Conditioning never starts a singular value decomposition on a non-finite matrix (nalgebra's
/// SVD does not terminate on NaN): a NaN input, or a state whose link vectors overflow, is
/// reported as `NonFinite`.
#[test]
fn conditioning_of_non_finite_inputs_is_an_error() {
    let robot = samples::sec2d_test();
    let model = ChainModel::nonparallel(&robot);
    let x = Vec3::new(0.75, 2.3, -0.7);
    let q = chain::inverse(&model, &x).unwrap();
    assert!(conditioning::chain_conditioning(&model, &x, &q).is_ok());
    for (xb, qb, what) in [
        (x, Vec3::new(f64::NAN, q.y, q.z), "q"),
        (Vec3::new(0.75, f64::INFINITY, -0.7), q, "tcp"),
    ] {
        match conditioning::chain_conditioning(&model, &xb, &qb) {
            Err(KinematicsError::NonFinite { what: w }) => assert_eq!(w, what),
            other => panic!("{other:?}"),
        }
    }
    // A TCP on cart 1's joint: a zero link vector has no direction.
    let on_cart = model.chains()[0].offset;
    assert!(matches!(
        conditioning::chain_conditioning(&model, &on_cart, &Vec3::new(0.0, q.y, q.z)),
        Err(KinematicsError::NonFinite {
            what: "link vectors"
        })
    ));
    // The general model: with a track scale of 2, q = f64::MAX puts the carts at infinity. Such
    // a state (infinite link vectors) cannot be built: an infinite tolerance is refused, and
    // any finite one fails the closure check.
    let mut p = robot.params().clone();
    for t in &mut p.tracks {
        t.scale = 2.0;
    }
    let robot = Robot::new(p).unwrap();
    let far = PlatePose {
        position: x,
        rotation: Rot3::identity(),
    };
    for (tolerance, expected) in [(f64::INFINITY, true), (f64::NAN, true), (1e300, false)] {
        let r = GeneralState::new(&robot, &Vec3::repeat(f64::MAX), &far, tolerance);
        assert!(
            matches!(r, Err(KinematicsError::NonFinite { what: "tolerance" })) == expected
                && r.is_err(),
            "{tolerance}: {r:?}"
        );
    }
}

/// The batched FK equals the pose-by-pose one bit for bit, solution and failure alike: poses in
/// the workspace, out of stroke, without assembly, non-finite; both FK solutions; a count of
/// poses that is not a multiple of the lanes.
#[test]
fn batched_forward_kinematics_equals_the_pose_by_pose_one() {
    let negative = samples::lth_prototype().with_assembly(AssemblyParams {
        ik_branch: [IkBranch::Ahead; 3],
        fk_solution: FkSolution::Negative,
    });
    let mut models = chain_models();
    models.push(("lth negative", ChainModel::nonparallel(&negative)));
    for (name, model) in models {
        let mut q: Vec<Vec3> = grid()
            .iter()
            .filter_map(|x| chain::inverse(&model, x).ok())
            .collect();
        assert!(q.len() > 30, "{name}");
        q.extend([
            Vec3::new(-5.0, 0.5, 0.5),
            Vec3::new(0.5, 50.0, 0.5),
            Vec3::new(f64::NAN, 0.5, 0.5),
            Vec3::new(0.5, f64::INFINITY, 0.5),
            Vec3::new(1e300, 1e300, 0.5),
            Vec3::new(0.0, 2.5, 0.0),
            Vec3::new(0.7, 0.7, 0.7),
        ]);
        let batched = chain::forward_many(&model, &q);
        assert_eq!(batched.len(), q.len());
        let mut failures = 0;
        for (k, (qk, got)) in q.iter().zip(&batched).enumerate() {
            let want = chain::forward(&model, qk).ok();
            assert_eq!(got, &want, "{name}: pose {k}, q = {qk:?}");
            failures += usize::from(want.is_none());
        }
        assert!(failures >= 4, "{name}: the failing poses fail");
    }
}
