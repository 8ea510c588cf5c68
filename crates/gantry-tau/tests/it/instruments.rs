//! Calibration with a ballbar, a touch probe and mixes with tracker poses (issue 25's "must
//! show"): relative accuracy on synthetic truths of a typical assembly, the gauges each
//! instrument leaves (the coverage of the identified combinations is a unit test in
//! `calibration::instruments::tests`, which needs the problem's rows).

use gantry_tau::calibration::instruments::accuracy::{absolute_error, relative_error};
use gantry_tau::calibration::instruments::gauges::GaugeKind;
use gantry_tau::calibration::instruments::synthetic::{
    BallbarPlan, ProbePlan, ballbar_session, probe_session,
};
use gantry_tau::calibration::instruments::{
    InstrumentCalibration, InstrumentData, InstrumentError, InstrumentOptions,
    calibrate_instruments,
};
use gantry_tau::calibration::{
    CampaignOptions, TrackerFrame, TrueRobotErrors, calibrate_general, campaign::grid, generate,
    perturb, perturb_joints,
};
use gantry_tau::kinematics::chain;
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot, samples};

/// A typical assembly: tracks misaligned ~0.1°, link lengths and cart joints ~0.3 mm, plate
/// joints ~0.2 mm (per link).
pub(crate) fn assembled(nominal: &Robot, seed: u64) -> Robot {
    let errors = TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..Default::default()
    };
    let base = perturb(nominal, &errors, seed).unwrap();
    perturb_joints(&base, 0.2e-3, seed + 500).unwrap()
}

/// Cart positions over the workspace (the campaign box, 200 points, by the nominal IK).
pub(crate) fn workspace_q(nominal: &Robot) -> Vec<Vec3> {
    let model = ChainModel::nonparallel(nominal);
    let options = CampaignOptions {
        poses: 200,
        layers: 5,
        ..Default::default()
    };
    grid(&options)
        .iter()
        .filter_map(|x| chain::inverse(&model, x).ok())
        .collect()
}

fn ballbar_data(truth: &Robot, nominal: &Robot, known: bool, seed: u64) -> InstrumentData {
    let mut plan = BallbarPlan::lth_default(seed);
    if !known {
        plan.length_known = false;
        plan.stated_length_m = plan.length_m + 40e-6;
    }
    let session = ballbar_session(truth, &ChainModel::nonparallel(nominal), &plan).unwrap();
    InstrumentData {
        ballbar: Some(session),
        ..Default::default()
    }
}

fn probe_data(truth: &Robot, nominal: &Robot, known: bool, seed: u64) -> InstrumentData {
    let plan = ProbePlan::lth_default(3, known, 100, seed);
    let session = probe_session(truth, &ChainModel::nonparallel(nominal), &plan).unwrap();
    InstrumentData {
        probe: Some(session),
        ..Default::default()
    }
}

fn relative(c: &InstrumentCalibration, truth: &Robot, nominal: &Robot) -> f64 {
    relative_error(&c.robot, truth, &workspace_q(nominal)).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn ballbar_with_a_known_length_reaches_a_micrometre_of_relative_accuracy() {
    let nominal = samples::lth_prototype();
    let mut worst: f64 = 0.0;
    for seed in 1..=5 {
        let truth = assembled(&nominal, seed);
        let data = ballbar_data(&truth, &nominal, true, seed);
        let c = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap();
        let rel = relative(&c, &truth, &nominal);
        let r = c.report.ballbar.unwrap();
        eprintln!(
            "seed {seed}: relative {:.5} mm (nominal {:.4} mm), rms {:.3} µm, {} combinations, {}",
            rel * 1e3,
            relative_error(&nominal, &truth, &workspace_q(&nominal)).unwrap() * 1e3,
            r.rms_m * 1e6,
            c.report.identifiability.determined,
            c.report.termination
        );
        assert!(c.report.termination.converged());
        assert!((r.rms_whitened - 1.0).abs() < 0.15);
        let gauges = &c.report.identifiability.gauges;
        assert!(
            gauges
                .iter()
                .filter(|g| g.kind == GaugeKind::Placement)
                .all(|g| !g.determined)
        );
        assert!(
            gauges
                .iter()
                .any(|g| g.kind == GaugeKind::Scale && g.determined)
        );
        worst = worst.max(rel);
    }
    assert!(worst <= 3e-6, "worst relative accuracy {worst:e} m");
}

#[test]
fn ballbar_without_a_known_length_is_refused_for_its_scale_unless_forced() {
    let nominal = samples::lth_prototype();
    let truth = assembled(&nominal, 2);
    let data = ballbar_data(&truth, &nominal, false, 2);
    let err = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap_err();
    let text = err.to_string();
    eprintln!("{text}");
    assert!(matches!(err, InstrumentError::NotDetermined { .. }));
    assert!(
        text.contains("scale") && text.contains("known length") && text.contains("combinations")
    );
    let forced = InstrumentOptions {
        force: true,
        ..Default::default()
    };
    let c = calibrate_instruments(&data, &nominal, &forced).unwrap();
    eprintln!(
        "forced: relative {:.4} mm",
        relative(&c, &truth, &nominal) * 1e3
    );
    assert!(c.report.held.contains(&"scale".to_owned()));
    assert!(
        c.report
            .identifiability
            .words
            .iter()
            .any(|w| w.contains("scale is not determined"))
    );
}

#[test]
fn probe_on_plates_at_known_offsets_reaches_ten_micrometres_and_unknown_offsets_are_refused() {
    let nominal = samples::lth_prototype();
    let mut worst: f64 = 0.0;
    for seed in 1..=5 {
        let truth = assembled(&nominal, seed);
        let c = calibrate_instruments(
            &probe_data(&truth, &nominal, true, seed),
            &nominal,
            &InstrumentOptions::default(),
        )
        .unwrap();
        let rel = relative(&c, &truth, &nominal);
        eprintln!(
            "seed {seed}: probe, known offsets: relative {:.4} mm",
            rel * 1e3
        );
        worst = worst.max(rel);
    }
    assert!(worst <= 10e-6, "worst relative accuracy {worst:e} m");
    let truth = assembled(&nominal, 1);
    let err = calibrate_instruments(
        &probe_data(&truth, &nominal, false, 1),
        &nominal,
        &InstrumentOptions::default(),
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("plates at unknown offsets"),
        "{err}"
    );
}

#[test]
fn tracker_poses_and_a_ballbar_together_are_no_worse_than_either_alone() {
    let nominal = samples::lth_prototype();
    let chain = ChainModel::nonparallel(&nominal);
    let q = workspace_q(&nominal);
    let tracker = TrackerFrame::paper_like();
    let (mut abs_t, mut abs_m, mut rel_b, mut rel_m) = (vec![], vec![], vec![], vec![]);
    for seed in 1..=20 {
        let truth = assembled(&nominal, 200 + seed);
        let campaign = generate(
            &truth,
            &chain,
            &tracker,
            &CampaignOptions {
                poses: 50,
                layers: 5,
                seed,
                ..Default::default()
            },
        )
        .unwrap();
        let poses = campaign.measurements.measurements;
        let alone = calibrate_general(&poses, &nominal, &Default::default()).unwrap();
        // Absolute errors in the tracker's frame, where the tracker measures: the robot frame
        // itself is placed by the priors (a gauge of the tracker too).
        let truth_t = tracker.transform_robot(&truth).unwrap();
        let ballbar = ballbar_data(&truth, &nominal, true, seed);
        let bb = calibrate_instruments(&ballbar, &nominal, &InstrumentOptions::default()).unwrap();
        let mixed = InstrumentData {
            tracker: poses,
            ..ballbar
        };
        let m = calibrate_instruments(&mixed, &nominal, &InstrumentOptions::default()).unwrap();
        let mixed_t = m.params.frame().transform_robot(&m.robot).unwrap();
        abs_t.push(absolute_error(&alone.robot, &truth_t, &q).unwrap());
        abs_m.push(absolute_error(&mixed_t, &truth_t, &q).unwrap());
        rel_b.push(relative_error(&bb.robot, &truth, &q).unwrap());
        rel_m.push(relative_error(&m.robot, &truth, &q).unwrap());
    }
    let (at, am, rb, rm) = (median(abs_t), median(abs_m), median(rel_b), median(rel_m));
    eprintln!(
        "medians: absolute tracker {:.4} mm, mixed {:.4} mm; relative ballbar {:.5} mm, mixed {:.5} mm",
        at * 1e3,
        am * 1e3,
        rb * 1e3,
        rm * 1e3
    );
    assert!(am <= at, "absolute: mixed {am:e} > tracker {at:e}");
    assert!(rm <= rb, "relative: mixed {rm:e} > ballbar {rb:e}");
}

/// Tracker poses whose per-point, per-axis uncertainties (as an export's `U(95)` columns give
/// them) vary tenfold: 10–100 µm, log-uniform per pose and axis. Fitted with the per-axis
/// weights the truth error is smaller than fitted unweighted.
#[test]
fn per_point_uncertainties_that_vary_tenfold_weigh_the_general_fit_to_a_smaller_truth_error() {
    use gantry_tau::kinematics::{Workspace, general};
    use rand::prelude::*;
    use rand_distr::StandardNormal;
    let nominal = samples::lth_prototype();
    let chain = ChainModel::nonparallel(&nominal);
    let tracker = TrackerFrame::paper_like();
    let mut errors = Vec::new();
    for seed in 1..=3 {
        let truth = assembled(&nominal, 300 + seed);
        let mut c = generate(
            &truth,
            &chain,
            &tracker,
            &CampaignOptions {
                poses: 400,
                layers: 8,
                noise: gantry_tau::calibration::Noise {
                    sigma: 0.0,
                    per_metre: 0.0,
                },
                ..Default::default()
            },
        )
        .unwrap();
        let mut rng = StdRng::seed_from_u64(seed);
        for m in &mut c.measurements.measurements {
            let s = Vec3::from_fn(|_, _| 10e-6 * 10f64.powf(rng.random::<f64>()));
            for a in 0..3 {
                let n: f64 = rng.sample(StandardNormal);
                m.tcp[a] += s[a] * n;
            }
            m.axis_sigma = Some(s);
            m.weight = 3.0 / s.norm_squared();
        }
        let weighted = c.measurements.measurements.clone();
        let unweighted: Vec<_> = weighted
            .iter()
            .map(|m| gantry_tau::calibration::Measurement {
                axis_sigma: None,
                weight: 1.0,
                ..*m
            })
            .collect();
        let options = gantry_tau::calibration::GeneralOptions {
            position_sigma_m: 40e-6,
            ..Default::default()
        };
        let truth_error = |data: &[gantry_tau::calibration::Measurement]| {
            let g = calibrate_general(data, &nominal, &options).unwrap();
            let mut ws = Workspace::default();
            let robot = &g.robot;
            let e: f64 = c
                .measurements
                .measurements
                .iter()
                .zip(&c.true_tcp)
                .map(|(m, t)| {
                    (general::forward(robot, &m.q, &mut ws).unwrap().tcp(robot) - t).norm()
                })
                .sum();
            e / c.true_tcp.len() as f64
        };
        let (w, u) = (truth_error(&weighted), truth_error(&unweighted));
        eprintln!(
            "seed {seed}: truth error weighted {:.4} mm, unweighted {:.4} mm",
            w * 1e3,
            u * 1e3
        );
        errors.push((w, u));
    }
    assert!(errors.iter().all(|(w, u)| w < u), "{errors:?}");
}

/// The prediction on the nominal robot ranks sessions as their calibrations on assembled
/// truths do: pivots on one line worse than spread ones, an unknown bar length much worse, one
/// plate placement worse than three.
#[test]
fn predicted_relative_accuracy_ranks_sessions_as_their_calibrations_do() {
    use gantry_tau::calibration::instruments::design::predict_session;
    let nominal = samples::lth_prototype();
    let chain = ChainModel::nonparallel(&nominal);
    let q = workspace_q(&nominal);
    let options = InstrumentOptions::default();
    let predict = |data: InstrumentData| predict_session(&data, &nominal, &q, &options).unwrap();
    let ballbar = |plan: &BallbarPlan| InstrumentData {
        ballbar: Some(ballbar_session(&nominal, &chain, plan).unwrap()),
        ..Default::default()
    };
    let spread = BallbarPlan::lth_default(1);
    let mut collinear = spread.clone();
    collinear.pivots = vec![
        Vec3::new(0.35, 2.3, -0.7),
        Vec3::new(0.75, 2.3, -0.7),
        Vec3::new(1.15, 2.3, -0.7),
    ];
    let mut unknown = spread.clone();
    unknown.length_known = false;
    let probe = |placements: usize| InstrumentData {
        probe: Some(
            probe_session(
                &nominal,
                &chain,
                &ProbePlan::lth_default(placements, true, 100, 1),
            )
            .unwrap(),
        ),
        ..Default::default()
    };
    let p = [
        predict(ballbar(&spread)),
        predict(ballbar(&collinear)),
        predict(ballbar(&unknown)),
        predict(probe(3)),
        predict(probe(1)),
    ];
    for (name, x) in [
        "ballbar spread",
        "ballbar collinear",
        "ballbar length unknown",
        "probe 3 placements",
        "probe 1 placement",
    ]
    .iter()
    .zip(&p)
    {
        eprintln!(
            "{name}: predicted relative σ {:.4} mm, {} combinations, scale σ {:.2e}",
            x.relative_sigma_m * 1e3,
            x.determined,
            x.scale_sigma
        );
    }
    assert!(p[0].relative_sigma_m < p[1].relative_sigma_m);
    assert!(p[2].relative_sigma_m > 10.0 * p[0].relative_sigma_m);
    assert!(p[3].relative_sigma_m < p[4].relative_sigma_m);
}

/// Three pivots chosen from a 3 × 2 × 2 grid of candidates by the greedy design predict no worse
/// than the hand-placed default (within 5 %), each choice and the exchanges improving the
/// prediction.
#[test]
fn designed_pivots_predict_at_least_the_default_accuracy() {
    use gantry_tau::calibration::instruments::design::{design_pivots, predict_session};
    let nominal = samples::lth_prototype();
    let chain = ChainModel::nonparallel(&nominal);
    let q = workspace_q(&nominal);
    let options = InstrumentOptions::default();
    let mut candidates = Vec::new();
    for x in [0.3, 0.75, 1.2] {
        for y in [2.2, 2.4] {
            for z in [-0.8, -0.6] {
                candidates.push(Vec3::new(x, y, z));
            }
        }
    }
    let plan = BallbarPlan::lth_default(1);
    let d = design_pivots(&nominal, &candidates, 3, &plan, &q, &options).unwrap();
    let default = predict_session(
        &InstrumentData {
            ballbar: Some(ballbar_session(&nominal, &chain, &plan).unwrap()),
            ..Default::default()
        },
        &nominal,
        &q,
        &options,
    )
    .unwrap();
    eprintln!(
        "designed pivots {:?}: predicted {:.4} mm (after each choice {:?} m); default {:.4} mm",
        d.chosen.iter().map(|&i| candidates[i]).collect::<Vec<_>>(),
        d.prediction.relative_sigma_m * 1e3,
        d.relative_sigma_m,
        default.relative_sigma_m * 1e3
    );
    assert_eq!(d.chosen.len(), 3);
    assert!(d.relative_sigma_m.windows(2).all(|w| w[1] <= w[0]));
    assert!(d.prediction.relative_sigma_m <= 1.05 * default.relative_sigma_m);
}
