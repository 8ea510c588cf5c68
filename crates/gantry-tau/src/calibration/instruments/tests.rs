//! The instruments' analytic Jacobian against central differences, and the gauges' generators
//! against the data: a generator the instrument cannot see has (numerically) no information.

use nalgebra::{DMatrix, DVector};
use std::sync::Mutex;

use super::gauges::{data_sigma, robot_information, rotation, scale, translation};
use super::nuisance;
use super::problem::Problem;
use super::session::InstrumentData;
use super::synthetic::{BallbarPlan, ProbePlan, ballbar_session, probe_session};
use crate::calibration::campaign::{TrueRobotErrors, perturb, perturb_joints};
use crate::calibration::frame::TrackerFrame;
use crate::calibration::general_jacobian::{GeneralModel, measure};
use crate::calibration::general_params::{
    DirectionBasis, FRAME_BASE, GeneralParams, NUM_PARAMS, PriorSigmas,
};
use crate::kinematics::Workspace;
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot, samples};

fn truth() -> Robot {
    let errors = TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..Default::default()
    };
    perturb_joints(
        &perturb(&samples::lth_prototype(), &errors, 7).unwrap(),
        0.2e-3,
        8,
    )
    .unwrap()
}

/// A small mixed data set (a few samples per instrument) and the problem at the nominal start.
fn with_problem<R>(
    length_known: bool,
    with_probe: bool,
    f: impl FnOnce(&Problem<'_>, Vec<f64>) -> R,
) -> R {
    let nominal = samples::lth_prototype();
    let truth = truth();
    let chain = ChainModel::nonparallel(&nominal);
    let mut bb = BallbarPlan::lth_default(1);
    bb.samples_per_pivot = 12;
    bb.length_known = length_known;
    let mut pr = ProbePlan::lth_default(2, true, 6, 2);
    pr.plates[1].offsets_known = false;
    let mut probe = probe_session(&truth, &chain, &pr).unwrap();
    probe.plates[1].offsets_m = vec![None, None];
    let data = InstrumentData {
        tracker: Vec::new(),
        ballbar: Some(ballbar_session(&truth, &chain, &bb).unwrap()),
        probe: with_probe.then_some(probe),
    };
    problem_at_nominal(&data, &nominal, f)
}

/// The problem of `data` at the nominal start (nuisance from the data, default priors).
fn problem_at_nominal<R>(
    data: &InstrumentData,
    nominal: &Robot,
    f: impl FnOnce(&Problem<'_>, Vec<f64>) -> R,
) -> R {
    let theta = GeneralParams::from_robot(nominal, &TrackerFrame::default());
    let model = GeneralModel::new(theta.clone(), nominal).unwrap();
    let mut ws = Workspace::default();
    let mut y = |q: &Vec3| measure(&model, q, &mut ws).unwrap().0;
    let by: Vec<Vec3> = data
        .ballbar
        .as_ref()
        .map_or(Vec::new(), |b| b.samples.iter().map(|s| y(&s.q)).collect());
    let py: Vec<Vec3> = data
        .probe
        .as_ref()
        .map_or(Vec::new(), |p| p.contacts.iter().map(|c| y(&c.q)).collect());
    let (layout, values) =
        nuisance::start(data.ballbar.as_ref(), &by, data.probe.as_ref(), &py).unwrap();
    let samples = by.len() + py.len();
    let problem = Problem {
        data,
        template: nominal,
        theta0: theta.values().to_vec(),
        prior_w: PriorSigmas::default()
            .per_param()
            .iter()
            .map(|s| 1.0 / s)
            .collect(),
        frame_free: false,
        tracker_w: Vec::new(),
        orientation_w: Vec::new(),
        layout,
        workspaces: (0..samples).map(|_| Mutex::default()).collect(),
    };
    let mut p = theta.values().to_vec();
    p.extend(values);
    f(&problem, p)
}

#[test]
fn jacobian_matches_central_differences() {
    with_problem(false, true, |problem, mut p| {
        // Away from the start: tilted plates, moved pivots, a longer bar, a perturbed robot.
        for (i, v) in p.iter_mut().enumerate().skip(NUM_PARAMS) {
            *v += 1e-4 * ((i % 5) as f64 - 2.0);
        }
        for (i, v) in p.iter_mut().enumerate().take(FRAME_BASE) {
            *v += 2e-4 * ((i % 3) as f64 - 1.0);
        }
        let (worst, _) = largest_jacobian_difference(problem, &p);
        // Whitened residuals (σ 1 µm): entries up to ~1e6 per unit; central differences of
        // FK solved to ~1e-15 m give a relative error of ~1e-6.
        assert!(worst < 1e-5, "largest relative difference {worst:e}");
    });
}

#[test]
fn the_instruments_do_not_see_the_placement_and_a_free_bar_length_hides_the_scale() {
    for (known, with_probe) in [(true, false), (false, false), (false, true)] {
        with_problem(known, with_probe, |problem, p| {
            let m = problem.measurement_rows() + NUM_PARAMS;
            let mut r = DVector::zeros(m);
            let mut j = DMatrix::zeros(m, problem.layout.total);
            problem.evaluate(&p, &mut r, Some(&mut j)).unwrap();
            let rows = problem.measurement_rows();
            let mut cols: Vec<usize> = (0..FRAME_BASE).collect();
            cols.extend(NUM_PARAMS..problem.layout.total);
            let js = j.rows(0, rows).select_columns(&cols);
            let s = robot_information(&(js.transpose() * &js), FRAME_BASE);
            for i in 0..3 {
                // Unseen: σ of a metre or a radian and more, against µm for what is seen.
                assert!(
                    data_sigma(&s, &translation(&p, i, false)) > 0.1,
                    "translation {i}"
                );
                assert!(
                    data_sigma(&s, &rotation(&p, [DirectionBasis::World; 3], i, false)) > 0.1,
                    "rotation {i}"
                );
            }
            // The bar's known length, or a plate at known offsets, fixes the scale to ppm; a
            // free length leaves it to the readings' spread over the robot's errors (≳ 1e-4).
            let sc = data_sigma(&s, &scale(&p));
            if known || with_probe {
                assert!(
                    sc < 1e-5,
                    "known {known}, probe {with_probe}: scale σ {sc:e}"
                );
            } else {
                assert!(sc > 1e-4, "free length: scale σ {sc:e}");
            }
        });
    }
}

/// The same on a linear delta (2-2-2, vertical tracks) probed on its bed and two gauge blocks.
#[test]
fn jacobian_matches_central_differences_on_a_delta() {
    use crate::calibration::delta::study::{BedPlan, DeltaErrors, generate};
    let nominal = samples::linear_delta();
    let study = generate(&nominal, &DeltaErrors::default(), &BedPlan::default()).unwrap();
    let data = InstrumentData {
        tracker: Vec::new(),
        ballbar: None,
        probe: Some(study.whole.clone()),
    };
    problem_at_nominal(&data, &nominal, |problem, p| {
        delta_jacobian_check(problem, p)
    });
}

fn delta_jacobian_check(problem: &Problem<'_>, mut p: Vec<f64>) {
    for (i, v) in p.iter_mut().enumerate().take(FRAME_BASE) {
        *v += 2e-5 * ((i % 3) as f64 - 1.0);
    }
    let (worst, column) = largest_jacobian_difference(problem, &p);
    assert!(
        worst < 1e-5,
        "largest relative difference {worst:e} in column {column}"
    );
}

/// The largest difference between the analytic Jacobian at `p` and central differences
/// (h = 1e-7), relative to its column's largest entry (at least 1), and its column; the tracker
/// frame's columns left out.
fn largest_jacobian_difference(problem: &Problem<'_>, p: &[f64]) -> (f64, usize) {
    let m = problem.measurement_rows() + NUM_PARAMS;
    let n = problem.layout.total;
    let mut r = DVector::zeros(m);
    let mut j = DMatrix::zeros(m, n);
    problem.evaluate(p, &mut r, Some(&mut j)).unwrap();
    let mut worst: (f64, usize) = (0.0, 0);
    for c in 0..n {
        if (FRAME_BASE..NUM_PARAMS).contains(&c) {
            continue;
        }
        let h = 1e-7;
        let (mut a, mut b) = (p.to_vec(), p.to_vec());
        a[c] += h;
        b[c] -= h;
        let (mut ra, mut rb) = (DVector::zeros(m), DVector::zeros(m));
        problem.evaluate(&a, &mut ra, None).unwrap();
        problem.evaluate(&b, &mut rb, None).unwrap();
        let fd = (ra - rb) / (2.0 * h);
        let scale = j.column(c).amax().max(1.0);
        let e = (fd - j.column(c)).amax() / scale;
        if e > worst.0 {
            worst = (e, c);
        }
    }
    worst
}

/// The truth's parameters in the problem's vector: the robot's 69 (tracker frame the identity),
/// the pivots, and per plate the tilts of the true normal and the $\delta$'s that put the true
/// surfaces where the plan has them. The normal's sign is the fit's (`fitted` its vector).
fn true_vector(
    problem: &Problem<'_>,
    truth: &Robot,
    ballbar: &BallbarPlan,
    probe: &ProbePlan,
    fitted: &[f64],
) -> Vec<f64> {
    let mut p = fitted.to_vec();
    p[..NUM_PARAMS]
        .copy_from_slice(GeneralParams::from_robot(truth, &TrackerFrame::default()).values());
    let layout = &problem.layout;
    for (k, c) in ballbar.pivots.iter().enumerate().take(layout.placements) {
        p[layout.pivots + 3 * k..layout.pivots + 3 * k + 3].copy_from_slice(c.as_slice());
    }
    for (plate, plan) in layout.plates.iter().zip(&probe.plates) {
        let [n0, t1, t2] = plate.basis;
        let (fit_n, _, _) = plate.normal(fitted[plate.tilt], fitted[plate.tilt + 1]);
        let n = plan.normal.normalize() * plan.normal.dot(&fit_n).signum();
        p[plate.tilt] = n.dot(&t1) / n.dot(&n0);
        p[plate.tilt + 1] = n.dot(&t2) / n.dot(&n0);
        for (&(di, h), offset) in plate.delta.iter().zip(&plan.offsets_m) {
            let along = plan.normal.normalize();
            let surface = along.dot(&plan.centre) + offset;
            p[di] = n.dot(&along) * surface - h;
        }
    }
    p
}

/// The identified combinations of a fit and their errors: with $A = P_\perp J_\theta D$ (the
/// whitened measurement rows' Jacobian in the robot's parameters scaled by their prior σ's,
/// projected off the nuisance columns) $= U S V^T$, the combination $k$ is the function
/// $\phi_k = u_k^T r / s_k$ of the parameters (linear part $v_k^T D^{-1}\theta$), and its
/// error is $\phi_k(\hat p) - \phi_k(p_{true})$. Returns per combination $(s_k^2, z_k)$.
fn combination_errors(problem: &Problem<'_>, p: &[f64], r_true: &DVector<f64>) -> Vec<(f64, f64)> {
    let rows = problem.measurement_rows();
    let m = rows + NUM_PARAMS;
    let mut r = DVector::zeros(m);
    let mut j = DMatrix::zeros(m, problem.layout.total);
    problem.evaluate(p, &mut r, Some(&mut j)).unwrap();
    let sigma = PriorSigmas::default().per_param();
    let robot = problem.robot_columns();
    let mut jt = j.view((0, 0), (rows, robot)).into_owned();
    for c in 0..robot {
        jt.column_mut(c).scale_mut(sigma[c]);
    }
    let jn = j
        .view((0, NUM_PARAMS), (rows, problem.layout.total - NUM_PARAMS))
        .into_owned();
    let q = jn.qr().q();
    let a = &jt - &q * (q.transpose() * &jt);
    let svd = a.svd(true, false);
    let u = svd.u.unwrap();
    let dr = r.rows(0, rows) - r_true;
    svd.singular_values
        .iter()
        .enumerate()
        .map(|(k, &s)| (s * s, u.column(k).dot(&dr) / s))
        .collect()
}

/// Issue 25: the identified combinations (σ-scaled information ≥ 10: the data determine them
/// 3× better than the priors) within 2σ of the truth over 20 truths, ≥ 90 % for each
/// instrument. The combinations are compared through the residuals they make
/// ([`combination_errors`]): as linear functions of the parameters their truth values are
/// defined only up to the curvature of the model along the prior-limited directions (errors of
/// ~0.3 mm, ~1 mrad), which on noise-free data leaves the best-determined ones (information
/// ≥ 1e7) 2–8σ off while their residuals agree.
#[test]
fn identified_combinations_are_recovered_within_their_sigmas_over_20_seeds() {
    let nominal = samples::lth_prototype();
    let lm = super::InstrumentOptions::default().lm;
    for instrument in ["ballbar", "probe"] {
        let (mut inside, mut total) = (0, 0);
        for seed in 1..=20 {
            let errors = TrueRobotErrors {
                link_length_spread: 0.3e-3,
                ..Default::default()
            };
            let truth = perturb_joints(
                &perturb(&nominal, &errors, 100 + seed).unwrap(),
                0.2e-3,
                600 + seed,
            )
            .unwrap();
            let chain = ChainModel::nonparallel(&nominal);
            let bb = BallbarPlan::lth_default(seed);
            let pr = ProbePlan::lth_default(3, true, 100, seed);
            let data = if instrument == "ballbar" {
                InstrumentData {
                    ballbar: Some(ballbar_session(&truth, &chain, &bb).unwrap()),
                    ..Default::default()
                }
            } else {
                InstrumentData {
                    probe: Some(probe_session(&truth, &chain, &pr).unwrap()),
                    ..Default::default()
                }
            };
            problem_at_nominal(&data, &nominal, |problem, p0| {
                let fit = crate::calibration::lm::minimize(problem, &p0, &lm);
                let p_true = true_vector(problem, &truth, &bb, &pr, &fit.params);
                let mut r_true = DVector::zeros(problem.measurement_rows() + NUM_PARAMS);
                problem.evaluate(&p_true, &mut r_true, None).unwrap();
                let r_true = r_true.rows(0, problem.measurement_rows()).into_owned();
                for (l, z) in combination_errors(problem, &fit.params, &r_true) {
                    if l >= 10.0 {
                        total += 1;
                        if z.abs() <= 2.0 / (l + 1.0).sqrt() {
                            inside += 1;
                        }
                    }
                }
            });
        }
        let coverage = f64::from(inside) / f64::from(total);
        eprintln!(
            "{instrument}: {inside} of {total} within 2σ ({:.1} %)",
            coverage * 100.0
        );
        assert!(coverage >= 0.90, "{instrument}: coverage {coverage}");
    }
}
