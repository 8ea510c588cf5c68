//! Tests of `gantry_tau::calibration`.

use gantry_tau::calibration::lm::LmOptions;
use gantry_tau::calibration::validation::noise_floor_mean;
use gantry_tau::calibration::{
    CalibrationExperiment, Campaign, CampaignOptions, DataError, Measurement, MeasurementSet,
    Noise, ParallelDirection, Split, Termination, TrackerFrame, TrueRobotErrors, calibrate_both,
    calibrate_explicit, calibrate_nonparallel, generate, parse_csv, perturb,
    run_calibration_experiment, split, to_csv, validate, validate_robot,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot, samples};

const HEADER: &str = "q1,q2,q3,x,y,z\n";

#[test]
fn csv_errors_name_line_and_column() {
    let text = format!("{HEADER}0.1,0.2,0.3,1,2,3\n0.1,0.2,0.3,1,NaN,3\n");
    match parse_csv(&text) {
        Err(DataError::InvalidValue { line, column, .. }) => {
            assert_eq!(line, 3);
            assert_eq!(column, "y");
        }
        other => panic!("expected InvalidValue, got {other:?}"),
    }
    let text = format!("{HEADER}0.1,0.2,0.3,1,2,3\n0.1,0.2,0.3,1,2,inf\n");
    assert!(matches!(
        parse_csv(&text),
        Err(DataError::InvalidValue { line: 3, ref column, .. }) if column == "z"
    ));
    let text = format!("{HEADER}0.1,abc,0.3,1,2,3\n");
    let e = parse_csv(&text).unwrap_err();
    assert!(matches!(e, DataError::InvalidValue { line: 2, ref column, .. } if column == "q2"));
    assert!(e.to_string().contains("line 2"), "{e}");
    assert!(e.to_string().contains("q2"), "{e}");
}

#[test]
fn csv_rejects_bad_headers_and_rows() {
    let dup = "q1,q2,q3,x,y,z,x\n0,0,0,1,2,3,1\n";
    assert!(
        matches!(parse_csv(dup), Err(DataError::DuplicateColumn { ref column }) if column == "x")
    );
    let missing = "q1,q2,x,y,z\n0,0,1,2,3\n";
    assert!(
        matches!(parse_csv(missing), Err(DataError::MissingColumn { ref column }) if column == "q3")
    );
    let unknown = "q1,q2,q3,x,y,z,foo\n0,0,0,1,2,3,4\n";
    assert!(matches!(
        parse_csv(unknown),
        Err(DataError::UnknownColumn { .. })
    ));
    let both = "q1,q2,q3,x,y,z,sigma,weight\n0,0,0,1,2,3,1,1\n";
    assert_eq!(parse_csv(both), Err(DataError::ConflictingColumns));
    let partial_orientation = "q1,q2,q3,x,y,z,rx\n0,0,0,1,2,3,0\n";
    assert!(
        matches!(parse_csv(partial_orientation), Err(DataError::MissingColumn { ref column }) if column == "ry")
    );
    let short = format!("{HEADER}0,0,0,1,2\n");
    assert!(matches!(
        parse_csv(&short),
        Err(DataError::FieldCount {
            line: 2,
            expected: 6,
            got: 5
        })
    ));
    let neg_sigma = "q1,q2,q3,x,y,z,sigma\n0,0,0,1,2,3,-1\n";
    assert!(
        matches!(parse_csv(neg_sigma), Err(DataError::InvalidValue { line: 2, ref column, .. }) if column == "sigma")
    );
    assert_eq!(parse_csv(HEADER), Err(DataError::Empty));
}

#[test]
fn csv_accepts_any_column_order_comments_and_sigma() {
    let text = "# a comment\nz,y,x,q3,q2,q1,sigma\n3,2,1,0.3,0.2,0.1,0.5\n";
    let set = parse_csv(text).unwrap();
    let m = set.measurements[0];
    assert_eq!(m.q, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(m.tcp, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(m.weight, 4.0);
}

fn lth() -> Robot {
    samples::lth_prototype()
}

fn small_options(poses: usize, sigma: f64, seed: u64) -> CampaignOptions {
    CampaignOptions {
        poses,
        layers: 4,
        noise: Noise {
            sigma,
            per_metre: 0.0,
        },
        seed,
        ..CampaignOptions::default()
    }
}

/// A true robot (default errors) and a campaign measured in `tracker`.
fn campaign(options: &CampaignOptions, tracker: &TrackerFrame) -> (Robot, Campaign) {
    let nominal = lth();
    let truth = perturb(&nominal, &TrueRobotErrors::default(), 7).unwrap();
    let c = generate(&truth, &ChainModel::nonparallel(&nominal), tracker, options).unwrap();
    (truth, c)
}

#[test]
fn csv_round_trip_is_exact() {
    let (_, c) = campaign(&small_options(40, 25e-6, 3), &TrackerFrame::paper_like());
    let back = parse_csv(&to_csv(&c.measurements)).unwrap();
    assert_eq!(back, c.measurements);
}

#[test]
fn campaign_is_reproducible_and_seeded() {
    let o = small_options(30, 25e-6, 5);
    let t = TrackerFrame::paper_like();
    let (_, a) = campaign(&o, &t);
    let (_, b) = campaign(&o, &t);
    assert_eq!(a, b);
    let (_, c) = campaign(&CampaignOptions { seed: 6, ..o }, &t);
    assert_ne!(a.measurements, c.measurements);
    assert_eq!(a.true_tcp, c.true_tcp, "the seed changes only the noise");
    assert_eq!(a.measurements.len(), 30);
    assert_eq!(a.skipped, 0);
}

#[test]
fn default_campaign_has_the_papers_layout() {
    let opts = CampaignOptions::default();
    let pts = gantry_tau::calibration::campaign::grid(&opts);
    assert_eq!(pts.len(), 779);
    let mut zs: Vec<f64> = pts.iter().map(|p| p.z).collect();
    zs.dedup();
    assert_eq!(zs.len(), 12, "12 layers");
    // The same pattern on each layer.
    assert_eq!((pts[0].x, pts[0].y), (pts[65].x, pts[65].y));
    let (cal, val) = split(
        &vec![Measurement::new(Vec3::zeros(), Vec3::zeros()); 779],
        Split::Alternate,
    );
    assert_eq!((cal.len(), val.len()), (390, 389));
}

/// The true robot's non-parallel model in the tracker frame (exact: its clusters are
/// parallelograms).
fn truth_model(truth: &Robot, tracker: &TrackerFrame) -> ChainModel {
    ChainModel::nonparallel(&tracker.transform_robot(truth).unwrap())
}

#[test]
fn noise_free_in_family_recovers_parameters() {
    // Identity, the paper-like frame, and a far-off frame (the registration makes the start
    // robust to any rigid transform).
    let far = TrackerFrame::from_angles_deg(40.0, 5.0, 3.0, Vec3::new(5.0, -3.0, 1.0));
    for tracker in [TrackerFrame::default(), TrackerFrame::paper_like(), far] {
        let (truth, c) = campaign(&small_options(120, 0.0, 1), &tracker);
        let exact = truth_model(&truth, &tracker);
        // The truth model reproduces the noise-free data (the family claim itself).
        let v = validate(&exact, &c.measurements.measurements);
        assert!(v.stats.max < 1e-11, "truth max error {}", v.stats.max);
        let (cal, val) = split(&c.measurements.measurements, Split::Alternate);
        let fit =
            calibrate_nonparallel(&cal, &ChainModel::nonparallel(&lth()), &Default::default())
                .unwrap();
        assert!(fit.report.converged(), "{:?}", fit.report.chains);
        for (got, want) in fit.model.chains().iter().zip(exact.chains()) {
            // 1e-9: the data are exact to ~1e-13 m; the fit is well conditioned.
            assert!((got.length - want.length).abs() < 1e-9);
            assert!((got.offset - want.offset).norm() < 1e-9, "{got:?} {want:?}");
            assert!((got.c - want.c).norm() < 1e-9);
        }
        let v = validate(&fit.model, &val);
        assert!(v.stats.max < 1e-9, "validation max {}", v.stats.max);
        assert_eq!(v.stats.failed, 0);
    }
}

#[test]
fn paper_like_campaign_nonparallel_reaches_the_noise_floor() {
    let sigma = 25e-6;
    let tracker = TrackerFrame::paper_like();
    let opts = CampaignOptions::default();
    let (truth, c) = campaign(&opts, &tracker);
    let ms = &c.measurements.measurements;
    let (cal, val) = split(ms, Split::Alternate);
    let nominal = ChainModel::nonparallel(&lth());
    let (np, par) = calibrate_both(
        &cal,
        &nominal,
        ParallelDirection::NonparallelMean,
        &Default::default(),
    )
    .unwrap();
    assert!(np.report.converged() && par.report.converged());
    let vn = validate(&np.model, &val).stats;
    let vp = validate(&par.model, &val).stats;
    // The floor: the true model's own error against the noisy validation measurements
    // (Monte Carlo with this campaign's noise), and its expectation 2σ√(2/π).
    let floor = validate(&truth_model(&truth, &tracker), &val).stats.mean;
    let analytic = noise_floor_mean(sigma);
    assert!(
        (floor - analytic).abs() < 0.1 * analytic,
        "{floor} vs {analytic}"
    );
    // 21 parameters from 390 poses add a few per cent over the floor.
    assert!(
        vn.mean < 1.08 * floor,
        "nonparallel {} vs floor {floor}",
        vn.mean
    );
    assert!(
        vp.mean > 2.0 * vn.mean,
        "parallel {} vs nonparallel {}",
        vp.mean,
        vn.mean
    );
    // Recovered directions: the truth is in the family, so compare directly.
    let exact = truth_model(&truth, &tracker);
    for (got, want) in np.model.chains().iter().zip(exact.chains()) {
        let ang = got.c.angle(&want.c).to_degrees();
        assert!(ang < 0.01, "direction off by {ang}°");
    }
    // The frame: the mean direction turned by the tracker's 1.6° yaw relative to the nominal.
    let f = &np.report.frame;
    assert!((f.yaw_vs_nominal_deg - 1.6).abs() < 0.15, "{f:?}");
    // The explicit fit minimises the TCP error on the calibration set: never worse there.
    let ex = calibrate_explicit(&cal, &np.model, &LmOptions::default()).unwrap();
    assert!(ex.termination.converged(), "{:?}", ex.termination);
    let per_chain_rms = validate(&np.model, &cal).stats.rms;
    assert!(
        ex.rms_tcp <= per_chain_rms * (1.0 + 1e-9),
        "{} vs {per_chain_rms}",
        ex.rms_tcp
    );
    let ve = validate(&ex.model, &val).stats;
    assert!(
        ve.mean < 1.08 * floor,
        "explicit {} vs floor {floor}",
        ve.mean
    );
}

#[test]
fn explicit_fit_recovers_noise_free_parameters() {
    let tracker = TrackerFrame::paper_like();
    let (truth, c) = campaign(&small_options(80, 0.0, 2), &tracker);
    let exact = truth_model(&truth, &tracker);
    // Start 0.5 mm / 0.05° away from the truth.
    let start_chains = exact.chains().map(|ch| gantry_tau::robot::Chain {
        length: ch.length + 5e-4,
        offset: ch.offset + Vec3::new(-3e-4, 4e-4, 2e-4),
        c: ch.c + Vec3::new(0.0, 8e-4, -5e-4),
        ..ch
    });
    let start = ChainModel::new(
        exact.layout(),
        start_chains,
        *exact.masses(),
        exact.gravity(),
        exact.assembly(),
    )
    .unwrap();
    let ex =
        calibrate_explicit(&c.measurements.measurements, &start, &LmOptions::default()).unwrap();
    assert!(ex.termination.converged(), "{:?}", ex.termination);
    for (got, want) in ex.model.chains().iter().zip(exact.chains()) {
        assert!((got.length - want.length).abs() < 1e-9);
        assert!((got.offset - want.offset).norm() < 1e-9);
        assert!((got.c - want.c).norm() < 1e-9);
    }
    assert!(ex.identifiability.unidentifiable.is_empty());
}

#[test]
fn non_convergence_is_a_report() {
    let (_, c) = campaign(&small_options(60, 25e-6, 4), &TrackerFrame::paper_like());
    let opts = gantry_tau::calibration::CalibrationOptions {
        lm: LmOptions {
            max_iterations: 1,
            ..LmOptions::default()
        },
        ..Default::default()
    };
    let fit = calibrate_nonparallel(
        &c.measurements.measurements,
        &ChainModel::nonparallel(&lth()),
        &opts,
    )
    .unwrap();
    assert!(!fit.report.converged());
    for ch in &fit.report.chains {
        assert_eq!(ch.termination, Termination::MaxIterations);
        assert_eq!(ch.iterations, 1);
    }
}

#[test]
fn too_few_or_invalid_measurements_are_errors() {
    let nominal = ChainModel::nonparallel(&lth());
    let few = vec![Measurement::new(Vec3::zeros(), Vec3::zeros()); 3];
    assert!(calibrate_nonparallel(&few, &nominal, &Default::default()).is_err());
    let mut bad = vec![Measurement::new(Vec3::zeros(), Vec3::new(0.5, 2.3, -0.7)); 20];
    bad[4].weight = 0.0;
    assert!(calibrate_nonparallel(&bad, &nominal, &Default::default()).is_err());
}

#[test]
fn report_names_unidentifiable_combinations() {
    // A degenerate campaign: one pose repeated. Nothing but the closure at that pose is
    // determined, so most combinations of parameters are not identifiable.
    let m = Measurement::new(Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.5, 2.3, -0.7));
    let set: Vec<Measurement> = vec![m; 20];
    let nominal = ChainModel::nonparallel(&lth());
    // The guard refuses it, naming a parameter and the poses' geometry.
    let err = calibrate_nonparallel(&set, &nominal, &Default::default()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("not identifiable") && text.contains("σ(L1)") && text.contains("one line"),
        "{text}"
    );
    let unguarded = gantry_tau::calibration::CalibrationOptions {
        enforce_guard: false,
        ..Default::default()
    };
    let fit = calibrate_nonparallel(&set, &nominal, &unguarded).unwrap();
    assert!(!fit.report.guard.is_empty());
    let id = &fit.report.chains[0].identifiability;
    assert!(!id.unidentifiable.is_empty(), "{id:?}");
    assert!(id.condition_number > 1e8);
    assert!(id.std_dev.iter().any(|s| s.is_infinite()));
}

#[test]
fn calibrated_model_becomes_a_loadable_robot_file() {
    let (_, c) = campaign(&small_options(80, 25e-6, 8), &TrackerFrame::paper_like());
    let nominal = lth();
    let fit = calibrate_nonparallel(
        &c.measurements.measurements,
        &ChainModel::nonparallel(&nominal),
        &Default::default(),
    )
    .unwrap();
    let robot = fit.model.to_robot(&nominal, "calibrated").unwrap();
    let reloaded = Robot::from_toml_str(&robot.to_toml_string()).unwrap();
    let a = validate(&fit.model, &c.measurements.measurements);
    let b = gantry_tau::calibration::validate_robot(&reloaded, &c.measurements.measurements);
    for (x, y) in a.errors.iter().zip(&b.errors) {
        // The general model of the rebuilt robot is the same kinematics (Newton to ~1e-14 m).
        assert!((x.unwrap() - y.unwrap()).abs() < 1e-9);
    }
}

#[test]
fn stats_are_the_order_statistics() {
    let e: Vec<Option<f64>> = (1..=21).map(|k| Some(f64::from(k))).chain([None]).collect();
    let s = gantry_tau::calibration::validation::stats(&e);
    assert_eq!((s.count, s.failed), (21, 1));
    assert_eq!(s.mean, 11.0);
    assert_eq!(s.median, 11.0);
    assert_eq!(s.max, 21.0);
    assert!((s.p95 - 20.0).abs() < 1e-12);
    let set = MeasurementSet::default();
    assert!(set.is_empty());
}

#[test]
fn fixed_scale_fits_six_parameters_and_misses_the_scale_error() {
    let tracker = TrackerFrame::paper_like();
    let (truth, c) = campaign(&small_options(160, 0.0, 9), &tracker);
    let nominal = ChainModel::nonparallel(&lth());
    let ms = &c.measurements.measurements;
    let opts = gantry_tau::calibration::CalibrationOptions {
        scale: gantry_tau::calibration::ScaleMode::Fixed,
        ..Default::default()
    };
    let fixed = calibrate_nonparallel(ms, &nominal, &opts).unwrap();
    assert!(fixed.report.converged());
    for (ch, nom) in fixed.report.chains.iter().zip(nominal.chains()) {
        assert_eq!(ch.identifiability.names.len(), 6);
        // The scale is held at the nominal one (the registration is a rotation).
        assert!((ch.scale - nom.c.norm()).abs() < 1e-12);
    }
    // The true scales differ by ~2e-4, which a fixed scale cannot absorb on noise-free data.
    let free = calibrate_nonparallel(ms, &nominal, &Default::default()).unwrap();
    let exact = truth_model(&truth, &tracker);
    let (ef, ex) = (
        validate(&free.model, ms).stats,
        validate(&fixed.model, ms).stats,
    );
    assert!(ef.max < 1e-9, "{}", ef.max);
    assert!(ex.mean > 1e-6, "{}", ex.mean);
    assert!(validate(&exact, ms).stats.max < 1e-11);
}

#[test]
fn distance_dependent_noise_gives_weights() {
    let opts = CampaignOptions {
        noise: Noise {
            sigma: 10e-6,
            per_metre: 10e-6,
        },
        ..small_options(50, 0.0, 3)
    };
    let (_, c) = campaign(&opts, &TrackerFrame::paper_like());
    for (m, (s, x)) in c
        .measurements
        .measurements
        .iter()
        .zip(c.sigma.iter().zip(&c.true_tcp))
    {
        assert!((s - (10e-6 + 10e-6 * x.norm())).abs() < 1e-18);
        assert!((m.weight - (10e-6 / s).powi(2)).abs() < 1e-12);
    }
    let back = parse_csv(&to_csv(&c.measurements)).unwrap();
    assert_eq!(back, c.measurements, "the weight column round-trips");
}

#[test]
fn split_rules() {
    let ms: Vec<Measurement> = (0..10)
        .map(|k| Measurement::new(Vec3::new(f64::from(k), 0.0, 0.0), Vec3::zeros()))
        .collect();
    let (c, v) = split(&ms, Split::FirstFraction(0.7));
    assert_eq!((c.len(), v.len()), (7, 3));
    assert_eq!(v[0].q.x, 7.0);
    let (c, v) = split(&ms, Split::EveryNth(3));
    assert_eq!((c.len(), v.len()), (7, 3));
    assert_eq!(
        v.iter().map(|m| m.q.x).collect::<Vec<_>>(),
        vec![2.0, 5.0, 8.0]
    );
}

#[test]
fn monte_carlo_floor_matches_the_analytic_expectation() {
    use gantry_tau::calibration::floor::{FloorOptions, monte_carlo};
    let tracker = TrackerFrame::paper_like();
    let (truth, c) = campaign(&small_options(200, 0.0, 1), &tracker);
    let (cal, val) = split(&c.measurements.measurements, Split::Alternate);
    let q = |s: &[Measurement]| s.iter().map(|m| m.q).collect::<Vec<_>>();
    let opts = FloorOptions {
        sigma: 25e-6,
        trials: 8,
        seed: 3,
    };
    let f = monte_carlo(
        &truth_model(&truth, &tracker),
        &ChainModel::nonparallel(&lth()),
        &q(&cal),
        &q(&val),
        &opts,
        &Default::default(),
    )
    .unwrap();
    // 8 trials × 100 poses: the sample mean of a Maxwell variable (sd ≈ 0.67σ) is within ~1 %
    // of 2σ√(2/π) (5 % is > 5 standard errors).
    assert!(
        (f.truth.mean - f.analytic_mean).abs() < 0.05 * f.analytic_mean,
        "{f:?}"
    );
    // A fitted model is a little worse than the truth (21 parameters from 100 poses), not much.
    assert!(f.calibrated.mean > f.truth.mean, "{f:?}");
    assert!(f.calibrated.mean < 1.25 * f.truth.mean, "{f:?}");
}

/// Rosenbrock as least squares: r = (10(y − x²), 1 − x), minimum 0 at (1, 1).
struct Rosenbrock;

impl gantry_tau::calibration::LeastSquaresProblem for Rosenbrock {
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        2
    }
    fn residuals(&self, p: &nalgebra::DVector<f64>, r: &mut nalgebra::DVector<f64>) -> bool {
        r[0] = 10.0 * (p[1] - p[0] * p[0]);
        r[1] = 1.0 - p[0];
        true
    }
    fn jacobian(&self, p: &nalgebra::DVector<f64>, j: &mut nalgebra::DMatrix<f64>) -> bool {
        j[(0, 0)] = -20.0 * p[0];
        j[(0, 1)] = 10.0;
        j[(1, 0)] = -1.0;
        j[(1, 1)] = 0.0;
        true
    }
}

#[test]
fn lm_solves_rosenbrock_and_reports_limits() {
    use gantry_tau::calibration::lm::minimize;
    let rep = minimize(&Rosenbrock, &[-1.2, 1.0], &LmOptions::default());
    assert!(rep.termination.converged(), "{rep:?}");
    assert!((rep.params[0] - 1.0).abs() < 1e-10 && (rep.params[1] - 1.0).abs() < 1e-10);
    let short = minimize(
        &Rosenbrock,
        &[-1.2, 1.0],
        &LmOptions {
            max_iterations: 2,
            ..LmOptions::default()
        },
    );
    assert_eq!(short.termination, Termination::MaxIterations);
    assert!(short.cost <= short.initial_cost);
    let bad = minimize(&Rosenbrock, &[f64::NAN, 1.0], &LmOptions::default());
    assert_eq!(bad.termination, Termination::NonFinite);
    let wrong = minimize(&Rosenbrock, &[1.0], &LmOptions::default());
    assert_eq!(wrong.termination, Termination::Underdetermined);
}

#[test]
fn reported_standard_deviations_match_the_scatter() {
    // 24 noisy campaigns of 100 poses from the same in-family truth: the scatter of the fitted
    // lengths around the truth, in units of the reported standard deviation, has RMS ≈ 1.
    let tracker = TrackerFrame::paper_like();
    let nominal = ChainModel::nonparallel(&lth());
    let mut z2 = 0.0;
    let mut n = 0.0;
    let mut exact = None;
    for seed in 0..24 {
        let (truth, c) = campaign(&small_options(100, 25e-6, 100 + seed), &tracker);
        let exact = exact.get_or_insert_with(|| truth_model(&truth, &tracker));
        let fit =
            calibrate_nonparallel(&c.measurements.measurements, &nominal, &Default::default())
                .unwrap();
        for (i, ch) in fit.report.chains.iter().enumerate() {
            let sd = ch.identifiability.std_dev[0];
            let z = (ch.length - exact.chains()[i].length) / sd;
            z2 += z * z;
            n += 1.0;
        }
    }
    let rms = (z2 / n).sqrt();
    // 72 samples of a unit normal: the RMS is 1 ± ~0.08 (1σ); [0.7, 1.35] is > 3.5σ wide.
    assert!((0.7..1.35).contains(&rms), "rms z = {rms}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    #[test]
    fn csv_round_trips_any_finite_values(
        v in proptest::collection::vec(proptest::array::uniform6(-1e6f64..1e6), 1..20),
        w in 1e-6f64..1e6,
    ) {
        let set = MeasurementSet {
            measurements: v
                .iter()
                .map(|r| Measurement {
                    weight: w,
                    ..Measurement::new(Vec3::new(r[0], r[1], r[2]), Vec3::new(r[3], r[4], r[5]))
                })
                .collect(),
        };
        proptest::prop_assert_eq!(parse_csv(&to_csv(&set)).unwrap(), set);
    }
}

#[test]
fn calibration_experiment_is_the_pipeline_and_reaches_the_floor() {
    let nominal = lth();
    let sigma = 25e-6;
    let options = CalibrationExperiment {
        campaign: small_options(160, sigma, 3),
        errors_seed: 5,
        ..CalibrationExperiment::default()
    };
    let r = run_calibration_experiment(&nominal, &options).unwrap();
    // The experiment is its steps: the same true robot, campaign, split and fits.
    let truth = perturb(&nominal, &options.errors, 5).unwrap();
    assert_eq!(r.truth, truth);
    let commanded = ChainModel::nonparallel(&nominal);
    let c = generate(&truth, &commanded, &options.tracker, &options.campaign).unwrap();
    assert_eq!(r.campaign, c);
    let (cal, val) = split(&c.measurements.measurements, Split::Alternate);
    assert_eq!((&r.calibration_data, &r.validation_data), (&cal, &val));
    let (np, par) = calibrate_both(
        &cal,
        &commanded,
        ParallelDirection::NonparallelMean,
        &Default::default(),
    )
    .unwrap();
    assert_eq!((&r.nonparallel, &r.parallel), (&np, &par));
    assert_eq!(r.nonparallel_validation, validate(&np.model, &val));
    assert_eq!(r.parallel_validation, validate(&par.model, &val));
    assert_eq!(r.floor, validate_robot(&truth, &val));
    // The floor is the truth's own error on noisy poses: E = 2σ√(2/π); 80 poses put the sample
    // mean (sd ≈ 0.67σ/√80 ≈ 5 % of E) well within 20 %.
    let floor = r.floor.stats.mean;
    let analytic = noise_floor_mean(sigma);
    assert!(
        (floor - analytic).abs() < 0.2 * analytic,
        "{floor} vs {analytic}"
    );
    // The truth is in the non-parallel family: 21 parameters from 80 poses stay near the floor;
    // the parallel model cannot follow the ~0.1° track misalignments.
    let (vn, vp) = (r.nonparallel_validation.stats, r.parallel_validation.stats);
    assert!(
        vn.mean < 1.3 * floor,
        "nonparallel {} vs floor {floor}",
        vn.mean
    );
    assert!(
        vp.mean > vn.mean,
        "parallel {} vs nonparallel {}",
        vp.mean,
        vn.mean
    );
    // The direction errors are the angles to the true tracks.
    let true_chains = ChainModel::nonparallel(&truth);
    for i in 0..3 {
        let want = true_chains.chains()[i].c;
        let got = np.model.chains()[i].c.angle(&want).to_degrees();
        assert!((r.direction_error_deg[i] - got).abs() < 1e-9, "track {i}");
    }
}

/// The identifiability analysis of a Jacobian without parameters or with a non-finite entry (a
/// pose the model cannot evaluate) reports nothing identifiable instead of panicking in the
/// eigen-decomposition (`calibrate --explicit` with one row past the stroke panicked there).
#[test]
fn identifiability_of_an_empty_or_non_finite_jacobian_is_a_report() {
    use gantry_tau::calibration::identify::analyse;
    use nalgebra::DMatrix;
    let empty = analyse(&DMatrix::zeros(1, 0), 2.0, Vec::new());
    assert!(empty.condition_number.is_infinite() && empty.singular_values.is_empty());
    let mut j = DMatrix::from_element(4, 2, 1.0);
    j[(1, 1)] = f64::NAN;
    let r = analyse(&j, 1.0, vec!["L".into(), "a_x".into()]);
    assert!(r.condition_number.is_infinite());
    assert_eq!(r.std_dev, vec![f64::INFINITY; 2]);
    assert_eq!(r.unidentifiable.len(), 1);
    assert!(r.residual_sigma.is_finite());
}
