//! Calibration with a ballbar, a touch probe and mixes with tracker poses (issue 25's "must
//! show"): relative accuracy on synthetic truths of a typical assembly, the gauges each
//! instrument leaves, the coverage of the identified combinations.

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
    CampaignOptions, TrueRobotErrors, campaign::grid, perturb, perturb_joints,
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

fn report(label: &str, c: &InstrumentCalibration, truth: &Robot, nominal: &Robot) -> f64 {
    let q = workspace_q(nominal);
    let rel = relative_error(&c.robot, truth, &q).unwrap();
    let nom = relative_error(nominal, truth, &q).unwrap();
    eprintln!(
        "{label}: relative {:.4} mm (nominal {:.4} mm), cost {:.1} -> {:.1}, residuals {:?} {:?}, {} iterations, {}, determined {}, gauges {:?}",
        rel * 1e3,
        nom * 1e3,
        c.report.initial_cost,
        c.report.cost,
        c.report.ballbar,
        c.report.probe,
        c.report.iterations,
        c.report.termination,
        c.report.identifiability.determined,
        c.report
            .identifiability
            .gauges
            .iter()
            .map(|g| (g.name.clone(), g.data_sigma, g.determined))
            .collect::<Vec<_>>()
    );
    rel
}

#[test]
fn ballbar_with_a_known_length_reaches_micrometres() {
    let nominal = samples::lth_prototype();
    let truth = assembled(&nominal, 1);
    let data = ballbar_data(&truth, &nominal, true, 1);
    let c = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap();
    let rel = report("ballbar known", &c, &truth, &nominal);
    assert!(rel <= 3e-6, "relative accuracy {rel:e} m");
}

#[test]
fn ballbar_without_a_known_length_is_refused_for_its_scale() {
    let nominal = samples::lth_prototype();
    let truth = assembled(&nominal, 2);
    let data = ballbar_data(&truth, &nominal, false, 2);
    let err = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap_err();
    eprintln!("{err}");
    assert!(
        matches!(err, InstrumentError::NotDetermined { .. }),
        "{err}"
    );
    let forced = InstrumentOptions {
        force: true,
        ..Default::default()
    };
    let c = calibrate_instruments(&data, &nominal, &forced).unwrap();
    report("ballbar unknown, forced", &c, &truth, &nominal);
    assert!(c.report.held.contains(&"scale".to_owned()));
}

#[test]
fn probe_on_plates_at_known_offsets_reaches_ten_micrometres() {
    let nominal = samples::lth_prototype();
    let truth = assembled(&nominal, 3);
    let plan = ProbePlan::lth_default(3, true, 60, 3);
    let session = probe_session(&truth, &ChainModel::nonparallel(&nominal), &plan).unwrap();
    let data = InstrumentData {
        probe: Some(session),
        ..Default::default()
    };
    let c = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap();
    let rel = report("probe known offsets", &c, &truth, &nominal);
    let _ = absolute_error(&c.robot, &truth, &workspace_q(&nominal));
    assert!(rel <= 10e-6, "relative accuracy {rel:e} m");
    assert!(
        c.report
            .identifiability
            .gauges
            .iter()
            .filter(|g| g.kind == GaugeKind::Placement)
            .all(|g| !g.determined)
    );
}

#[test]
#[ignore]
fn scratch_designs() {
    let nominal = samples::lth_prototype();
    let q = workspace_q(&nominal);
    let chain = ChainModel::nonparallel(&nominal);
    for design in 0..0 {
        let mut rels = Vec::new();
        for seed in 1..=5 {
            let truth = assembled(&nominal, seed);
            let mut plan = BallbarPlan::lth_default(seed);
            match design {
                1 => {
                    plan.pivots = vec![
                        Vec3::new(0.3, 2.2, -0.8),
                        Vec3::new(0.75, 2.4, -0.6),
                        Vec3::new(1.2, 2.2, -0.8),
                    ]
                }
                2 => {
                    plan.pivots = vec![
                        Vec3::new(0.3, 2.3, -0.85),
                        Vec3::new(0.3, 2.3, -0.55),
                        Vec3::new(0.75, 2.3, -0.7),
                        Vec3::new(1.2, 2.3, -0.85),
                        Vec3::new(1.2, 2.3, -0.55),
                    ]
                }
                3 => {
                    plan.samples_per_pivot = 300;
                }
                _ => {}
            }
            let s = ballbar_session(&truth, &chain, &plan).unwrap();
            let data = InstrumentData {
                ballbar: Some(s),
                ..Default::default()
            };
            let c = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap();
            rels.push(relative_error(&c.robot, &truth, &q).unwrap() * 1e3);
        }
        eprintln!("ballbar design {design}: {rels:.4?}");
    }
    for design in 0..3 {
        let mut rels = Vec::new();
        for seed in 1..=3 {
            let truth = assembled(&nominal, seed);
            let mut plan = ProbePlan::lth_default(3, true, 60, seed);
            match design {
                1 => {
                    for p in &mut plan.plates {
                        p.half_size_m[0] *= 0.5;
                        p.half_size_m[1] *= 0.5;
                    }
                }
                2 => {
                    plan.contacts_per_placement = 150;
                }
                _ => {}
            }
            let s = probe_session(&truth, &chain, &plan).unwrap();
            let data = InstrumentData {
                probe: Some(s),
                ..Default::default()
            };
            let c = calibrate_instruments(&data, &nominal, &InstrumentOptions::default()).unwrap();
            rels.push((
                relative_error(&c.robot, &truth, &q).unwrap() * 1e3,
                c.report.iterations,
            ));
        }
        eprintln!("probe design {design}: {rels:.4?}");
    }
}
