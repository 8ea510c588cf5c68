//! The linear delta's firmware tools and the bed-probe study against Klipper's
//! `DELTA_CALIBRATE` (its results come from `tools/klipper_delta.py` into `tests/data/`).

use gantry_tau::calibration::delta::study::{
    self, BedPlan, DeltaErrors, KlipperInputs, KlipperParams, KlipperResults,
};
use gantry_tau::calibration::delta::{
    DeltaConvention, DeltaError, FirmwareDelta, fit_firmware, klipper_config, rrf_config,
};
use gantry_tau::calibration::instruments::{
    InstrumentData, InstrumentError, calibrate_instruments,
};
use gantry_tau::kinematics::{Workspace, chain, general};
use gantry_tau::robot::samples;

fn committed_inputs() -> KlipperInputs {
    serde_json::from_str(include_str!("../data/delta_klipper_inputs.json")).expect("inputs")
}

fn committed_results() -> KlipperResults {
    serde_json::from_str(include_str!("../data/delta_klipper_results.json")).expect("results")
}

fn study_data() -> study::StudyData {
    study::generate(
        &samples::linear_delta(),
        &DeltaErrors::default(),
        &BedPlan::default(),
    )
    .expect("study")
}

fn max_abs_diff(a: &[(f64, [f64; 3])], b: &[(f64, [f64; 3])]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|((h, p), (g, q))| {
            std::iter::once((h - g).abs()).chain(p.iter().zip(q).map(|(x, y)| (x - y).abs()))
        })
        .fold(0.0, f64::max)
}

/// Klipper ran on what the study generates now: the committed inputs equal the regenerated ones
/// (to 1e-6 steps, i.e. 1e-11 m; JSON keeps every digit).
#[test]
fn the_committed_klipper_inputs_are_current() {
    let data = study_data();
    let committed = committed_inputs();
    assert!(max_abs_diff(&data.klipper.heights, &committed.heights) < 1e-6);
    assert!(max_abs_diff(&data.klipper.block_heights, &committed.block_heights) < 1e-6);
    let params = |k: &KlipperParams| {
        let mut v = vec![k.delta_radius];
        v.extend(k.angles);
        v.extend(k.arm_lengths);
        v.extend(k.position_endstops);
        v
    };
    for (a, b) in [
        (&data.klipper.start, &committed.start),
        (
            &data.klipper.export_check.config,
            &committed.export_check.config,
        ),
    ] {
        for (x, y) in params(a).iter().zip(params(b)) {
            assert!((x - y).abs() < 1e-9, "{a:?} vs {b:?}");
        }
    }
}

/// The export is right: the exported Klipper values, evaluated by Klipper's own kinematics
/// (`DeltaCalibration.get_position_from_stable`), give our per-chain model's effector positions
/// of the same values to 1e-9 m; and the configuration text holds exactly those values.
#[test]
fn exported_klipper_values_evaluated_by_klipper_equal_our_restricted_model() {
    let inputs = committed_inputs();
    let results = committed_results();
    let check = &inputs.export_check;
    assert!(check.positions_mm.len() >= 80);
    assert_eq!(results.export_positions_mm.len(), check.positions_mm.len());
    let worst = results
        .export_positions_mm
        .iter()
        .zip(&check.positions_mm)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    println!("Klipper vs ours on the exported values: largest difference {worst:.2e} mm");
    assert!(worst * 1e-3 <= 1e-9, "{worst:e} mm");

    // The configuration text of the same fit parses back to those values.
    let data = study_data();
    let fit = fit_firmware(&data.truth, &data.grid_q).unwrap();
    let text = klipper_config(&fit, "truth");
    let value = |section: &str, key: &str| -> f64 {
        let body = text.split(&format!("[{section}]")).nth(1).expect("section");
        let line = body
            .lines()
            .find(|l| l.starts_with(&format!("{key}:")))
            .expect("key");
        line[key.len() + 1..].trim().parse().expect("number")
    };
    let parsed = KlipperParams {
        delta_radius: value("printer", "delta_radius"),
        angles: ["a", "b", "c"].map(|s| value(&format!("stepper_{s}"), "angle")),
        arm_lengths: ["a", "b", "c"].map(|s| value(&format!("stepper_{s}"), "arm_length")),
        position_endstops: ["a", "b", "c"]
            .map(|s| value(&format!("stepper_{s}"), "position_endstop")),
    };
    let exact = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
    assert!(
        exact(parsed.delta_radius, check.config.delta_radius),
        "{text}"
    );
    for i in 0..3 {
        assert!(exact(parsed.angles[i], check.config.angles[i]), "{text}");
        assert!(
            exact(parsed.arm_lengths[i], check.config.arm_lengths[i]),
            "{text}"
        );
        assert!(exact(
            parsed.position_endstops[i],
            check.config.position_endstops[i]
        ));
    }
    assert!(text.contains("kinematics: delta"));
    assert!(text.contains("tower lean"), "{text}");
    assert!(text.contains("per-rod lengths"), "{text}");
}

/// RRF's M665/M666 hold the same model: its towers at 210°+X, 330°+Y, 90°+Z, carriage heights
/// H + √(L² − R²) + M666 adjustment (`LinearDeltaKinematics::Recalc`), which are Klipper's
/// `position_endstop` + √(L² − R²).
#[test]
fn rrf_lines_hold_the_same_values() {
    let data = study_data();
    let fit = fit_firmware(&data.truth, &data.grid_q).unwrap();
    let text = rrf_config(&fit, "truth");
    let m665 = text.lines().find(|l| l.starts_with("M665")).expect("M665");
    let m666 = text.lines().find(|l| l.starts_with("M666")).expect("M666");
    let word = |line: &str, c: char| -> String {
        line.split_whitespace()
            .find(|w| w.starts_with(c))
            .expect("word")[1..]
            .to_owned()
    };
    let num = |s: &str| -> f64 { s.parse().expect("number") };
    let arms: Vec<f64> = word(m665, 'L').split(':').map(num).collect();
    let homed = num(&word(m665, 'H'));
    let f = &fit.firmware;
    for (i, (corr, adj)) in [('X', 'X'), ('Y', 'Y'), ('Z', 'Z')].iter().enumerate() {
        assert!((arms[i] - f.arms_m[i] * 1e3).abs() < 1e-9);
        let angle = [210.0, 330.0, 90.0][i] + num(&word(m665, *corr));
        assert!((angle - f.angles_deg[i]).abs() < 1e-9);
        let endstop = homed + num(&word(m666, *adj));
        assert!((endstop - f.endstops_m[i] * 1e3).abs() < 2e-9);
    }
    assert!((num(&word(m665, 'R')) - f.radius_m * 1e3).abs() < 1e-9);
}

/// On the ideal delta the firmware's model is exact: the fit leaves nothing (round-off) and
/// holds every feature; its per-chain model is the robot's.
#[test]
fn the_firmware_model_is_exact_on_the_ideal_delta() {
    let nominal = samples::linear_delta();
    let data = study_data();
    let fit = fit_firmware(&nominal, &data.grid_q).unwrap();
    assert!(
        fit.rms_m < 1e-12 && fit.max_m < 1e-12,
        "{} {}",
        fit.rms_m,
        fit.max_m
    );
    assert!(fit.unheld.lines().is_empty(), "{:?}", fit.unheld.lines());
    let f = &fit.firmware;
    assert!((f.radius_m - 0.135).abs() < 1e-12);
    assert!((f.arms_m[0] - 0.27).abs() < 1e-12);
    for (a, b) in f.angles_deg.iter().zip([210.0, 330.0, 90.0]) {
        assert!((a - b).abs() < 1e-9);
    }
    let model = f
        .chain_model(&nominal, &DeltaConvention::of(&nominal))
        .unwrap();
    let mut ws = Workspace::default();
    for q in &data.grid_q {
        let x = chain::forward(&model, q).unwrap();
        let y = general::forward(&nominal, q, &mut ws)
            .unwrap()
            .tcp(&nominal);
        assert!((x - y).norm() < 1e-12);
    }
    // The convention: travel below the endstop at the top of each stroke.
    let c = DeltaConvention::of(&nominal);
    assert_eq!(c.endstop_q_m, [0.65; 3]);
    let back = FirmwareDelta::from_chain_model(&model, &c);
    assert!((back.endstops_m[0] - f.endstops_m[0]).abs() < 1e-12);
}

#[test]
fn the_gantry_tau_is_not_a_firmware_delta() {
    let robot = samples::lth_prototype();
    match fit_firmware(&robot, &[]) {
        Err(DeltaError::NotADelta { reason }) => {
            assert!(
                reason.contains("track 1") && reason.contains("+z"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// What the bed alone determines and what the blocks add: without the blocks the scale is not
/// determined (refused unless forced), nor the tower lean; with them the scale is, and the
/// other lean is known far better than its prior. The common lean (every tower tilted alike, a
/// shear) and the common tangential lean (a twist) are seen by no height on a horizontal plane.
#[test]
fn bed_alone_does_not_see_scale_or_lean_and_the_blocks_add_them() {
    let data = study_data();
    let nominal = samples::linear_delta();
    let run = |session: &gantry_tau::calibration::instruments::ProbeSession, force| {
        calibrate_instruments(
            &InstrumentData {
                probe: Some(session.clone()),
                ..InstrumentData::default()
            },
            &nominal,
            &study::study_options(force),
        )
    };
    match run(&data.bed, false) {
        Err(InstrumentError::NotDetermined { gauge, .. }) => assert_eq!(gauge, "the scale"),
        other => panic!("{:?}", other.map(|c| c.report.held)),
    }
    let whole = run(&data.whole, false).unwrap();
    assert!(whole.report.held.iter().all(|h| h != "scale"));
    let lean = study::lean_sigmas(&data, &nominal).unwrap();
    println!("tower lean σ (deg): {lean:?}");
    // The shear and twist are seen by neither; the other combinations by the blocks.
    // (Measured: unseen 0.237° of the prior's 0.3° with and without the blocks; the others
    // 0.098° on the bed alone, 0.024° with the blocks.)
    assert!(lean.bed.unseen_deg > 0.7 * lean.prior_deg, "{lean:?}");
    assert!(lean.whole.unseen_deg > 0.7 * lean.prior_deg, "{lean:?}");
    assert!((lean.whole.unseen_deg - lean.bed.unseen_deg).abs() < 0.05 * lean.bed.unseen_deg);
    assert!(lean.bed.seen_deg > 0.25 * lean.prior_deg, "{lean:?}");
    assert!(lean.whole.seen_deg < 0.35 * lean.bed.seen_deg, "{lean:?}");
}

/// The comparison of the issue: ours on the whole session has at most half Klipper's effector
/// error over the build volume (after the best rigid alignment, which no probe sees).
#[test]
fn ours_on_the_whole_session_beats_klipper_by_half() {
    let data = study_data();
    let results = committed_results();
    assert!(study::same_inputs(&data.klipper, &committed_inputs()));
    let report = study::compare(&data, Some(&results)).unwrap();
    println!(
        "{} grid points, {} bed and {} block contacts (Klipper {})",
        report.grid_points, report.contacts[0], report.contacts[1], results.klipper_version
    );
    for r in &report.rows {
        println!(
            "{:64} relative {:.4} mm, absolute {:.4} mm",
            r.method,
            r.relative_rms_m * 1e3,
            r.absolute_rms_m * 1e3
        );
    }
    let rel = |m: &str| report.relative(m).unwrap();
    let (nominal, klipper, ours_bed, ours) = (
        rel("nominal model"),
        rel(study::KLIPPER_BED),
        rel(study::OURS_BED),
        rel(study::OURS_WHOLE),
    );
    assert!(klipper < nominal, "Klipper improves on the nominal");
    assert!(ours_bed < klipper, "ours on the same heights beats Klipper");
    assert!(
        ours <= 0.5 * klipper,
        "ours {ours:e} vs Klipper {klipper:e}"
    );
    // The export's own fit error is what the exported row shows against the truth, roughly.
    assert!(report.export.rms_m > ours);
}

/// Errors and plans out of range are typed errors naming the field, never a panic of the
/// random ranges (NaN or negative bounds).
#[test]
fn hostile_study_options_are_named() {
    let nominal = samples::linear_delta();
    let cases: [(DeltaErrors, BedPlan, &str); 5] = [
        (
            DeltaErrors {
                lean_deg: f64::NAN,
                ..DeltaErrors::default()
            },
            BedPlan::default(),
            "errors.lean_deg",
        ),
        (
            DeltaErrors {
                rod_m: -1e-4,
                ..DeltaErrors::default()
            },
            BedPlan::default(),
            "errors.rod_m",
        ),
        (
            DeltaErrors::default(),
            BedPlan {
                rings: 10_000,
                ..BedPlan::default()
            },
            "plan.rings",
        ),
        (
            DeltaErrors::default(),
            BedPlan {
                bed_radius_m: f64::INFINITY,
                ..BedPlan::default()
            },
            "plan.bed_radius_m",
        ),
        (
            DeltaErrors::default(),
            BedPlan {
                sigma_m: 1.0,
                ..BedPlan::default()
            },
            "plan.sigma_m",
        ),
    ];
    for (errors, plan, field) in cases {
        match study::generate(&nominal, &errors, &plan) {
            Err(DeltaError::InvalidOption { option, .. }) => assert_eq!(option, field),
            other => panic!("{field}: {:?}", other.err()),
        }
    }
}
