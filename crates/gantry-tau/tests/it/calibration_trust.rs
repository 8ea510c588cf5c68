//! Calibration a lab can trust: the joint parallel fit against an independent SciPy solver,
//! blunders, degenerate pose sets, frames.

use gantry_tau::calibration::{
    CalibrationError, CalibrationOptions, CampaignOptions, GuardCheck, LmOptions, Measurement,
    OutlierOptions, OutlierPolicy, ParallelDirection, Split, TrackerFrame, TrueRobotErrors,
    calibrate_both, calibrate_nonparallel, generate, parse_csv, perturb, split, to_robot_frame,
    validate,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};

fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// No blunder detection and no guard: the plain least-squares fit.
fn keep_all() -> CalibrationOptions {
    CalibrationOptions {
        outliers: OutlierOptions {
            policy: OutlierPolicy::Keep,
            ..OutlierOptions::default()
        },
        enforce_guard: false,
        ..CalibrationOptions::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn vec3(v: &serde_json::Value) -> Vec3 {
    Vec3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

/// `tools/golden_calibration.py` (SciPy `least_squares`, analytic Jacobians, costs in extended
/// precision) on three committed campaigns, even and all rows: the non-parallel fit, the parallel
/// fit at the given mean direction, and the joint parallel fit.
#[test]
fn joint_parallel_fit_matches_scipy_and_beats_the_mean_direction() {
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(data_dir().join("calibration_golden.json")).unwrap(),
    )
    .unwrap();
    let nominal = ChainModel::nonparallel(&samples::lth_prototype());
    let mut worst = [0.0_f64; 3];
    for campaign in golden["campaigns"].as_array().unwrap() {
        let path = data_dir().join(campaign["data"].as_str().unwrap());
        let set = parse_csv(&std::fs::read_to_string(path).unwrap()).unwrap();
        for sel in campaign["selections"].as_array().unwrap() {
            let data: Vec<Measurement> = match sel["rows"].as_str().unwrap() {
                "even" => split(&set.measurements, Split::Alternate).0,
                _ => set.measurements.clone(),
            };
            let name = format!("{} {}", campaign["name"], sel["rows"]);
            let (np, joint) =
                calibrate_both(&data, &nominal, ParallelDirection::Fit, &keep_all()).unwrap();
            let cost = |r: &gantry_tau::calibration::ModelCalibration| {
                r.report.chains.iter().map(|c| c.cost).sum::<f64>()
            };
            let e_np = rel(cost(&np), sel["nonparallel"]["cost"].as_f64().unwrap());
            let e_joint = rel(
                cost(&joint),
                sel["parallel_joint"]["cost"].as_f64().unwrap(),
            );
            // The fit at the mean direction is not stationary in c: compare at SciPy's c.
            let c_mean = vec3(&sel["parallel_mean"]["c"]);
            let (_, mean) = calibrate_both(
                &data,
                &nominal,
                ParallelDirection::Given(c_mean),
                &keep_all(),
            )
            .unwrap();
            let e_mean = rel(cost(&mean), sel["parallel_mean"]["cost"].as_f64().unwrap());
            for (w, e) in worst.iter_mut().zip([e_np, e_mean, e_joint]) {
                *w = w.max(e);
            }
            assert!(
                e_np < 1e-8 && e_mean < 1e-8 && e_joint < 1e-8,
                "{name}: {e_np:e} {e_mean:e} {e_joint:e}"
            );
            let c = joint.model.chains()[0].c;
            let dc = (c - vec3(&sel["parallel_joint"]["c"])).amax();
            assert!(dc < 1e-8, "{name}: common c differs by {dc:e}");
            for (i, ch) in joint.model.chains().iter().enumerate() {
                let g = &sel["parallel_joint"]["chains"][i];
                assert!(
                    (ch.length - g["length"].as_f64().unwrap()).abs() < 1e-8,
                    "{name}"
                );
                assert!((ch.offset - vec3(&g["offset"])).amax() < 1e-8, "{name}");
            }
            assert!(cost(&joint) < 0.5 * cost(&mean), "{name}");
        }
    }
    eprintln!(
        "worst relative cost error vs SciPy: non-parallel {:.1e}, mean {:.1e}, joint {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

/// The indices of the poses the calibration found to be outliers.
fn rejected(fit: &gantry_tau::calibration::ModelCalibration) -> Vec<usize> {
    fit.report
        .outliers
        .outliers
        .iter()
        .map(|o| o.index)
        .collect()
}

fn campaign(options: &CampaignOptions) -> (ChainModel, Vec<Measurement>) {
    let nominal = samples::lth_prototype();
    let truth = perturb(&nominal, &TrueRobotErrors::default(), 7).unwrap();
    let model = ChainModel::nonparallel(&nominal);
    let c = generate(&truth, &model, &TrackerFrame::paper_like(), options).unwrap();
    (model, c.measurements.measurements)
}

#[test]
fn eight_blunders_of_five_mm_are_found_and_the_fit_equals_the_clean_one_within_sigma() {
    let (nominal, all) = campaign(&CampaignOptions::default());
    let (clean, _) = split(&all, Split::Alternate);
    let mut dirty = clean.clone();
    let rows = [3, 41, 77, 150, 201, 260, 333, 389];
    for (j, &k) in rows.iter().enumerate() {
        let u = Vec3::new(1.0, -0.5 + 0.1 * j as f64, 0.3).normalize();
        dirty[k].tcp += u * 5e-3;
    }
    let options = CalibrationOptions::default();
    let reference = calibrate_nonparallel(&clean, &nominal, &options).unwrap();
    assert!(reference.report.outliers.outliers.is_empty());
    let fit = calibrate_nonparallel(&dirty, &nominal, &options).unwrap();
    let found = rejected(&fit);
    assert_eq!(found, rows);
    for o in &fit.report.outliers.outliers {
        assert!(o.residual_m.unwrap() > 4e-3, "{o:?}");
    }
    assert_eq!(fit.report.measurements, clean.len() - rows.len());
    for (a, b) in fit.report.chains.iter().zip(&reference.report.chains) {
        let sd = &b.identifiability.std_dev;
        assert!((a.length - b.length).abs() < 3.0 * sd[0]);
        for m in 0..3 {
            assert!((a.offset[m] - b.offset[m]).abs() < 3.0 * sd[1 + m]);
            assert!((a.c[m] - b.c[m]).abs() < 3.0 * sd[4 + m]);
        }
    }
    // Kept, the blunders make the model clearly worse on clean validation poses.
    let (_, val) = split(&all, Split::Alternate);
    let kept = calibrate_nonparallel(&dirty, &nominal, &keep_all()).unwrap();
    let worse = validate(&kept.model, &val).stats.mean;
    let good = validate(&fit.model, &val).stats.mean;
    assert!(worse > 2.0 * good, "{worse} vs {good}");
}

#[test]
fn one_wild_row_is_rejected_instead_of_failing_the_fit() {
    // Issue 10: one row with q1 past the stroke among 779 made the fit fail with a negative length.
    let (nominal, all) = campaign(&CampaignOptions::default());
    let mut data = all.clone();
    data[100].q.x = 3.6;
    data[101].tcp.z += 1.0;
    let (np, par) =
        calibrate_both(&data, &nominal, ParallelDirection::Fit, &Default::default()).unwrap();
    let found = rejected(&np);
    assert_eq!(found, [100, 101]);
    assert!(validate(&np.model, &all).stats.median < 1e-4);
    assert!(par.report.guard.is_empty());
}

#[test]
fn a_one_layer_campaign_is_refused_with_the_reason() {
    let (nominal, all) = campaign(&CampaignOptions::default());
    let layer: Vec<Measurement> = all[..50].to_vec();
    let z: Vec<f64> = layer.iter().map(|m| m.tcp.z).collect();
    let spread = z.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - z.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread < 0.01, "the first 50 rows are one layer");
    match calibrate_nonparallel(&layer, &nominal, &Default::default()) {
        Err(CalibrationError::NotIdentifiable(f)) => {
            assert_eq!(f.check, GuardCheck::Precision, "{f}");
            let text = f.to_string();
            assert!(text.contains("one plane"), "{text}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let (good, _) = split(&all, Split::Alternate);
    assert!(calibrate_nonparallel(&good, &nominal, &Default::default()).is_ok());
}

#[test]
fn the_robot_frame_model_undoes_the_tracker_frame() {
    let (nominal, all) = campaign(&CampaignOptions::default());
    let (cal, val) = split(&all, Split::Alternate);
    let fit = calibrate_nonparallel(&cal, &nominal, &Default::default()).unwrap();
    let (robot_frame, frame) =
        to_robot_frame(&fit.model, &fit.report.outliers, &cal, &nominal).unwrap();
    let truth = TrackerFrame::paper_like();
    let (yaw, elevation, roll) = frame.angles_deg();
    // The registration aligns the nominal robot with the true one, whose tracks are turned by
    // ~0.1°: the recovered frame is the tracker's within the robot's own errors.
    assert!((yaw - 1.6).abs() < 0.2 && (elevation - 0.05).abs() < 0.1 && roll.abs() < 0.1);
    assert!((frame.translation - truth.translation).norm() < 1e-2);
    // Same validation once the measurements are mapped into the robot frame.
    let mapped: Vec<Measurement> = val
        .iter()
        .map(|m| Measurement::new(m.q, frame.point_to_robot(&m.tcp)))
        .collect();
    let a = validate(&fit.model, &val).stats.mean;
    let b = validate(&robot_frame, &mapped).stats.mean;
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    // And the robot-frame model is near the nominal one (mm), not metres away.
    for (c, n) in robot_frame.chains().iter().zip(nominal.chains()) {
        assert!((c.offset - n.offset).norm() < 5e-3);
    }
}

#[test]
fn a_robot_outside_the_models_family_is_misfit_not_blunders() {
    // `sec2d-test`: twisted clusters (the plate tilts by degrees), tracks turned by ±1°. The
    // non-parallel model's residuals are systematic (up to ~1 mm at σ̂ ≈ 0.1 mm): more than 5 %
    // of the poses exceed 5σ̂, so the limit rises and no real pose is thrown away — but a 5 mm
    // blunder still stands out.
    let truth = samples::sec2d_test();
    let nominal = ChainModel::nonparallel(&truth);
    let c = generate(
        &truth,
        &nominal,
        &TrackerFrame::default(),
        &CampaignOptions::default(),
    )
    .unwrap();
    let (mut cal, _) = split(&c.measurements.measurements, Split::Alternate);
    let fit = calibrate_nonparallel(&cal, &nominal, &Default::default()).unwrap();
    let o = &fit.report.outliers;
    assert!(o.systematic && o.outliers.is_empty(), "{o:?}");
    cal[200].tcp.z += 5e-3;
    let fit = calibrate_nonparallel(&cal, &nominal, &Default::default()).unwrap();
    let found = rejected(&fit);
    assert_eq!(found, [200]);
}

/// Issue 21: the blunder rule's options were never validated: `min_sigma = inf` made σ̂
/// infinite, so no pose was ever beyond the limit and blunder rejection was silently off (the
/// 1 cm blunder here stayed in the fit). Each option out of its range, and each limit of the
/// guard and option of the solver, is refused naming the option.
#[test]
fn calibration_options_out_of_range_are_refused_naming_the_option() {
    let (nominal, all) = campaign(&CampaignOptions {
        poses: 100,
        ..Default::default()
    });
    let mut data = all;
    data[10].tcp.z += 0.01;
    let fit = calibrate_nonparallel(&data, &nominal, &CalibrationOptions::default()).unwrap();
    assert_eq!(rejected(&fit), [10]);
    let outliers = |f: &dyn Fn(&mut OutlierOptions)| {
        let mut o = OutlierOptions::default();
        f(&mut o);
        CalibrationOptions {
            outliers: o,
            ..Default::default()
        }
    };
    let guard = |f: &dyn Fn(&mut gantry_tau::calibration::GuardLimits)| {
        let mut g = gantry_tau::calibration::GuardLimits::default();
        f(&mut g);
        CalibrationOptions {
            guard: g,
            ..Default::default()
        }
    };
    let lm = |f: &dyn Fn(&mut gantry_tau::calibration::LmOptions)| {
        let mut l = CalibrationOptions::default().lm;
        f(&mut l);
        CalibrationOptions {
            lm: l,
            ..Default::default()
        }
    };
    let mut cases = Vec::new();
    for v in [f64::INFINITY, f64::NAN, 0.0, -1e-6, 5e-324, 1.0] {
        cases.push(("outliers.min_sigma_m", outliers(&|o| o.min_sigma = v)));
    }
    for v in [f64::INFINITY, f64::NAN, 0.0, 0.5, 1e300] {
        cases.push(("outliers.threshold", outliers(&|o| o.threshold = v)));
    }
    for v in [f64::NAN, -0.1, 0.9, f64::INFINITY] {
        cases.push(("outliers.max_fraction", outliers(&|o| o.max_fraction = v)));
    }
    cases.push(("outliers.max_rounds", outliers(&|o| o.max_rounds = 0)));
    cases.push((
        "outliers.max_rounds",
        outliers(&|o| o.max_rounds = usize::MAX),
    ));
    for v in [f64::INFINITY, f64::NAN, 0.0, -1.0] {
        cases.push((
            "guard.max_sigma_length_m",
            guard(&|g| g.max_sigma_length_m = v),
        ));
        cases.push((
            "guard.max_condition_number",
            guard(&|g| g.max_condition_number = v),
        ));
        cases.push(("lm.initial_lambda", lm(&|l| l.initial_lambda = v)));
        cases.push((
            "lm.cost_tolerance",
            lm(&|l| l.cost_tolerance = v + f64::INFINITY),
        ));
    }
    cases.push(("lm.max_iterations", lm(&|l| l.max_iterations = 0)));
    cases.push(("lm.max_iterations", lm(&|l| l.max_iterations = usize::MAX)));
    for (option, options) in cases {
        let what = format!("{option} in {options:?}");
        let e = calibrate_nonparallel(&data, &nominal, &options);
        let e = e.map(|f| rejected(&f)).unwrap_err();
        assert!(
            matches!(&e, CalibrationError::InvalidOption { option: o, .. } if o == option),
            "{what}: {e}"
        );
        assert!(e.to_string().contains(option), "{e}");
        let e = calibrate_both(&data, &nominal, ParallelDirection::Fit, &options).unwrap_err();
        assert!(e.to_string().contains(option), "{what}: {e}");
    }
}

/// Two poses whose q₂ is read as 0 (1.3e-304 and −0): the first non-parallel fit, pulled by
/// them, has no forward kinematics at most poses, so the robust σ is infinite. The calibration
/// returned `Ok` with σ̂ = ∞ and a model that fits no pose (found by the fuzzer's
/// `general_calibration.extreme_cells`); it is a typed error naming how many poses failed.
#[test]
fn a_fit_without_forward_kinematics_at_most_poses_is_an_error_not_an_infinite_sigma() {
    let nominal = samples::lth_prototype();
    let truth = perturb(&nominal, &TrueRobotErrors::default(), 7).unwrap();
    let campaign = generate(
        &truth,
        &ChainModel::nonparallel(&nominal),
        &TrackerFrame::default(),
        &CampaignOptions {
            poses: 120,
            layers: 3,
            seed: 1,
            record_orientation: true,
            ..CampaignOptions::default()
        },
    )
    .unwrap();
    let mut data: Vec<Measurement> = campaign.measurements.measurements[49..84].to_vec();
    for m in &mut data {
        m.orientation = None;
    }
    data[10].q[1] = 1.287_334_610_674_595_1e-304;
    data[18].q[1] = -0.0;
    // The fuzzer's options: a short start fit from a small λ, the guard not enforced.
    let options = CalibrationOptions {
        lm: LmOptions {
            max_iterations: 14,
            initial_lambda: 1e-7,
            ..LmOptions::default()
        },
        enforce_guard: false,
        ..CalibrationOptions::default()
    };
    match calibrate_nonparallel(&data, &ChainModel::nonparallel(&nominal), &options) {
        Ok(c) => {
            let sigma = c.report.outliers.robust_sigma_m.unwrap();
            assert!(sigma.is_finite(), "Ok with robust σ {sigma}");
        }
        Err(e) => assert!(
            matches!(e, CalibrationError::NoForwardKinematics { .. }),
            "{e}"
        ),
    }
}
