//! Tests of the general model's calibration: `calibration::{general_params, general_jacobian}`.

use gantry_tau::calibration::general_identify::{Status, eigen_basis, subspace_of};
use gantry_tau::calibration::general_jacobian::predict;
use gantry_tau::calibration::general_params::{
    DirectionBasis, NUM_PARAMS, PER_TRACK, TRACK_BASE, direction, name,
};
use gantry_tau::calibration::{
    CalibrationError, Campaign, CampaignOptions, GeneralCalibrationError, GeneralFitMode,
    GeneralModel, GeneralOptions, GeneralParams, Measurement, Noise, PriorSigmas, Split,
    TrackerFrame, calibrate_general, calibrate_general_from, general_to_robot_frame, generate,
    identification_jacobian, identification_jacobian_with_orientation, split_indices,
    to_robot_frame, validate, validate_robot,
};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::{Vec3, log_so3};
use gantry_tau::robot::ChainModel;
use gantry_tau::robot::{Robot, samples};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

/// `nominal` with every parameter of the general model perturbed by `size` prior σ's (normal,
/// seeded): per-link lengths and both joints, track origins, directions, scales, encoder zeros
/// and a tracker frame.
fn every_error(nominal: &Robot, frame: &TrackerFrame, size: f64, seed: u64) -> GeneralModel {
    let mut rng = StdRng::seed_from_u64(seed);
    let sigma = PriorSigmas::default().per_param();
    let theta: Vec<f64> = GeneralParams::from_robot(nominal, frame)
        .values()
        .iter()
        .zip(&sigma)
        .map(|(v, s)| v + size * s * rng.sample::<f64, _>(StandardNormal))
        .collect();
    GeneralModel::new(GeneralParams::from_values(theta).unwrap(), nominal).unwrap()
}

/// Cart positions of a few poses spread over the workspace of `robot`.
fn some_q(robot: &Robot) -> Vec<Vec3> {
    let model = gantry_tau::robot::ChainModel::nonparallel(robot);
    [
        Vec3::new(0.2, 2.1, -0.5),
        Vec3::new(1.3, 2.5, -0.9),
        Vec3::new(0.7, 2.3, -0.6),
        Vec3::new(1.1, 2.05, -0.45),
    ]
    .iter()
    .map(|x| gantry_tau::kinematics::chain::inverse(&model, x).unwrap())
    .collect()
}

#[test]
fn params_round_trip_through_a_robot() {
    let robot = samples::lth_prototype();
    let frame = TrackerFrame::paper_like();
    let p = GeneralParams::from_robot(&robot, &frame);
    let back = GeneralParams::from_robot(&p.to_robot(&robot, "x").unwrap(), &p.frame());
    for (j, (a, b)) in p.values().iter().zip(back.values()).enumerate() {
        assert!((a - b).abs() < 1e-14, "{}: {a} vs {b}", name(j));
    }
    // An encoder zero is folded into the origin: the same kinematics.
    let model = every_error(&robot, &frame, 1.0, 3);
    let q = some_q(&robot)[0];
    let mut ws = Workspace::default();
    let via_robot = general::forward(model.robot(), &q, &mut ws).unwrap();
    let z: Vec3 = Vec3::from_fn(|t, _| model.params().encoder_zero(t));
    assert!(z.norm() > 1e-4);
    let p = predict(&model, &q, &mut Workspace::default()).unwrap();
    let frame = model.params().frame();
    assert!((frame.point(&via_robot.tcp(model.robot())) - p.tcp).norm() < 1e-12);
}

#[test]
fn parameter_jacobian_matches_finite_differences() {
    let nominal = samples::lth_prototype();
    let model = every_error(&nominal, &TrackerFrame::paper_like(), 1.0, 7);
    let sigma = PriorSigmas::default().per_param();
    for q in some_q(&nominal) {
        let p = predict(&model, &q, &mut Workspace::default()).unwrap();
        for j in 0..NUM_PARAMS {
            let h = 1e-3 * sigma[j];
            let at = |sign: f64| {
                let mut v = model.params().values().to_vec();
                v[j] += sign * h;
                let m =
                    GeneralModel::new(GeneralParams::from_values(v).unwrap(), &nominal).unwrap();
                predict(&m, &q, &mut Workspace::default()).unwrap()
            };
            let (plus, minus) = (at(1.0), at(-1.0));
            let fd = (plus.tcp - minus.tcp) / (2.0 * h);
            let fd_rot = (log_so3(&(plus.rotation * p.rotation.inverse()))
                - log_so3(&(minus.rotation * p.rotation.inverse())))
                / (2.0 * h);
            // Per prior σ: O(h²) truncation ~1e-12 and ~1e-16·3 m/1e-6 round-off.
            let err = (fd - p.d_tcp.column(j)).norm() * sigma[j];
            let err_rot = (fd_rot - p.d_rotation.column(j)).norm() * sigma[j];
            assert!(err < 1e-9, "{}: {fd} vs {}", name(j), p.d_tcp.column(j));
            assert!(
                err_rot < 1e-9,
                "{}: {fd_rot} vs {}",
                name(j),
                p.d_rotation.column(j)
            );
        }
    }
}

#[test]
fn identification_jacobian_stacks_scaled_pose_blocks() {
    let robot = samples::lth_prototype();
    let q = some_q(&robot);
    let priors = PriorSigmas::default();
    let j = identification_jacobian(&robot, &q, &priors).unwrap();
    let jo = identification_jacobian_with_orientation(&robot, &q, &priors).unwrap();
    assert_eq!(j.shape(), (3 * q.len(), NUM_PARAMS));
    let model = GeneralModel::new(
        GeneralParams::from_robot(&robot, &TrackerFrame::default()),
        &robot,
    )
    .unwrap();
    let sigma = priors.per_param();
    for (k, qk) in q.iter().enumerate() {
        let p = predict(&model, qk, &mut Workspace::default()).unwrap();
        for c in 0..NUM_PARAMS {
            for i in 0..3 {
                // The stacked FK is warm-started from the previous pose: equal to round-off.
                let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * (1.0 + b.abs());
                assert!(close(j[(3 * k + i, c)], p.d_tcp[(i, c)] * sigma[c]));
                assert!(close(jo[(6 * k + i, c)], p.d_tcp[(i, c)] * sigma[c]));
                assert!(close(
                    jo[(6 * k + 3 + i, c)],
                    p.d_rotation[(i, c)] * sigma[c]
                ));
            }
        }
    }
    // A pose out of stroke is named.
    let mut bad = q.clone();
    bad[2].x = 1e3;
    let e = identification_jacobian(&robot, &bad, &priors).unwrap_err();
    assert!(e.to_string().starts_with("pose 3:"), "{e}");
    let e = identification_jacobian(
        &robot,
        &q,
        &PriorSigmas {
            track_scale: 0.0,
            ..priors
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("priors.track_scale"), "{e}");
}

/// Cart positions of the 390-pose, 12-layer campaign grid, commanded through the nominal model.
fn campaign_q(robot: &Robot, poses: usize) -> Vec<Vec3> {
    let options = gantry_tau::calibration::CampaignOptions {
        poses,
        ..Default::default()
    };
    let model = gantry_tau::robot::ChainModel::nonparallel(robot);
    gantry_tau::calibration::campaign::grid(&options)
        .iter()
        .filter_map(|x| gantry_tau::kinematics::chain::inverse(&model, x).ok())
        .collect()
}

/// The numerical rank of `j` (singular values above `1e-9` of the largest) and the gap ratio.
fn rank(j: &nalgebra::DMatrix<f64>) -> (usize, f64, f64) {
    let mut s: Vec<f64> = j
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let r = s.iter().filter(|v| **v > 1e-9 * s[0]).count();
    (r, s[r - 1] / s[0], s[r] / s[0])
}

#[test]
fn tcp_positions_identify_30_combinations_and_orientations_more() {
    let robot = samples::lth_prototype();
    let q = campaign_q(&robot, 390);
    assert_eq!(q.len(), 390);
    let priors = PriorSigmas::default();
    let (r, last, next) = rank(&identification_jacobian(&robot, &q, &priors).unwrap());
    // As the independent SciPy implementation: rank 30, a clean gap.
    assert_eq!(r, 30, "σ_r/σ_1 {last:e}, σ_r+1/σ_1 {next:e}");
    assert!(last > 1e-6 && next < 1e-12, "{last:e} {next:e}");
    let (ro, _, next) =
        rank(&identification_jacobian_with_orientation(&robot, &q, &priors).unwrap());
    assert!(ro > r && next < 1e-12, "{ro} {next:e}");
}

/// A robot whose clusters are not parallelograms: `perturb` with a link-length spread of
/// 0.3 mm, tracks misaligned by 0.1°, and every cart- and plate-side joint moved by 0.3 mm
/// (normal, per link and axis).
pub(crate) fn twisted(nominal: &Robot, seed: u64) -> Robot {
    let errors = gantry_tau::calibration::TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..Default::default()
    };
    let base = gantry_tau::calibration::perturb(nominal, &errors, seed).unwrap();
    let truth = gantry_tau::calibration::perturb_joints(&base, 0.3e-3, seed + 1000).unwrap();
    // Every joint moved on its own: no cluster is a parallelogram any more.
    for (a, b) in truth.links().iter().zip(base.links()) {
        assert!((a.cart_joint - b.cart_joint).norm() > 1e-6);
        assert!((a.plate_joint - b.plate_joint).norm() > 1e-6);
    }
    truth
}

/// Mean |FK(q) − true TCP| of `robot` (measurement frame) over the poses `idx` of `campaign`.
pub(crate) fn truth_error(
    robot: &Robot,
    campaign: &gantry_tau::calibration::Campaign,
    idx: &[usize],
) -> f64 {
    let mut ws = Workspace::default();
    idx.iter()
        .map(|&k| {
            let m = &campaign.measurements.measurements[k];
            let s = general::forward(robot, &m.q, &mut ws).unwrap();
            (s.tcp(robot) - campaign.true_tcp[k]).norm()
        })
        .sum::<f64>()
        / idx.len() as f64
}

fn chain_truth_error(
    model: &gantry_tau::robot::ChainModel,
    campaign: &gantry_tau::calibration::Campaign,
    idx: &[usize],
) -> f64 {
    idx.iter()
        .map(|&k| {
            let m = &campaign.measurements.measurements[k];
            let x = gantry_tau::kinematics::chain::forward(model, &m.q).unwrap();
            (x - campaign.true_tcp[k]).norm()
        })
        .sum::<f64>()
        / idx.len() as f64
}

/// A campaign of `truth` (robot frame) measured through `tracker` with noise `sigma`, split
/// every second pose: (campaign, calibration poses, validation indices).
fn campaign_of(
    truth: &Robot,
    tracker: &TrackerFrame,
    sigma: f64,
    orientation: bool,
) -> (Campaign, Vec<Measurement>, Vec<usize>) {
    let nominal = samples::lth_prototype();
    let campaign = generate(
        truth,
        &ChainModel::nonparallel(&nominal),
        tracker,
        &CampaignOptions {
            noise: Noise {
                sigma,
                per_metre: 0.0,
            },
            record_orientation: orientation,
            ..Default::default()
        },
    )
    .unwrap();
    let data = &campaign.measurements.measurements;
    let (ci, vi) = split_indices(data.len(), Split::Alternate);
    let cal = ci.iter().map(|&k| data[k]).collect();
    (campaign, cal, vi)
}

fn poses(campaign: &Campaign, idx: &[usize]) -> Vec<Measurement> {
    idx.iter()
        .map(|&k| campaign.measurements.measurements[k])
        .collect()
}

#[test]
fn noise_free_data_of_a_robot_with_every_kind_of_error_is_fitted_to_round_off() {
    let nominal = samples::lth_prototype();
    // Every parameter of the general model off by 0.3 prior σ (per-link lengths and joints,
    // track origins, directions, scales, encoder zeros) and a tracker frame off the default.
    let truth = every_error(&nominal, &TrackerFrame::paper_like(), 0.3, 11);
    let (campaign, cal, vi) = campaign_of(truth.robot(), &truth.params().frame(), 0.0, false);
    // A vanishing prior (σ's × 1000): the exact general model, fitted to noise-free data.
    let options = GeneralOptions {
        mode: GeneralFitMode::Prior { factor: 1e3 },
        ..Default::default()
    };
    let g = calibrate_general(&cal, &nominal, &options).unwrap();
    assert!(g.report.converged(), "{}", g.report.termination);
    assert_eq!(g.report.identifiability.rank, 30);
    let val = validate_robot(&g.robot, &poses(&campaign, &vi));
    // Noise-free validation: ~0 (round-off of the closure solves and the invisible splits).
    assert!(
        val.stats.mean < 1e-9 && val.stats.max < 3e-9,
        "{:?}",
        val.stats
    );
    // The non-parallel model it started from is 20 µm off: the general model is not.
    let np = validate(&g.start.model, &poses(&campaign, &vi));
    assert!(np.stats.mean > 1e-5, "{:?}", np.stats);
    // The identifiable, gauge-invariant parameters: each track's direction in the tracker
    // frame and its scale.
    let (t, f) = (truth.params().values(), g.params.values());
    for tr in 0..3 {
        let b = TRACK_BASE + PER_TRACK * tr;
        let u = |v: &[f64], p: &GeneralParams| {
            p.frame().rotation * direction(DirectionBasis::World, v[b + 3], v[b + 4]).0
        };
        let angle = u(t, truth.params()).cross(&u(f, &g.params)).norm();
        assert!(angle < 3e-9, "track {tr}: {angle:e} rad");
        assert!((t[b + 5] - f[b + 5]).abs() < 3e-9, "scale {tr}");
    }
}

#[test]
fn the_general_model_beats_the_nonparallel_one_on_robots_whose_clusters_are_not_parallelograms() {
    let nominal = samples::lth_prototype();
    let tracker = TrackerFrame::paper_like();
    for seed in [4, 9] {
        // Link-length spread 0.3 mm, joints 0.3 mm, tracks 0.1°, σ = 25 µm.
        let truth = twisted(&nominal, seed);
        let (campaign, cal, vi) = campaign_of(&truth, &tracker, 25e-6, false);
        let g = calibrate_general(&cal, &nominal, &GeneralOptions::default()).unwrap();
        assert!(g.report.converged(), "{}", g.report.termination);
        assert!(g.report.guard.is_empty(), "{:?}", g.report.guard);
        let general = truth_error(&g.robot, &campaign, &vi);
        let nonparallel = chain_truth_error(&g.start.model, &campaign, &vi);
        let ratio = general / nonparallel;
        assert!(
            ratio <= 0.6,
            "seed {seed}: {general:e} / {nonparallel:e} = {ratio}"
        );
        let val = validate_robot(&g.robot, &poses(&campaign, &vi));
        let floor = validate_robot(
            &tracker.transform_robot(&truth).unwrap(),
            &poses(&campaign, &vi),
        );
        let excess = val.stats.mean / floor.stats.mean - 1.0;
        assert!(
            excess <= 0.05,
            "seed {seed}: {:e} vs floor {:e}",
            val.stats.mean,
            floor.stats.mean
        );
        // The subspace fit (the independent SciPy fit's way) meets the same bound.
        let s = calibrate_general(
            &cal,
            &nominal,
            &GeneralOptions {
                mode: GeneralFitMode::Subspace,
                ..Default::default()
            },
        )
        .unwrap();
        let ratio_s = truth_error(&s.robot, &campaign, &vi) / nonparallel;
        assert!(ratio_s <= 0.6, "seed {seed}: subspace {ratio_s}");
        println!(
            "seed {seed}: truth error general {general:.3e} m (prior), {:.3e} m (subspace), \
             non-parallel {nonparallel:.3e} m: ratios {ratio:.3} / {ratio_s:.3}; validation \
             {:.3e} m, floor {:.3e} m ({:+.1} %)",
            ratio_s * nonparallel,
            val.stats.mean,
            floor.stats.mean,
            100.0 * excess
        );
    }
}

/// Orientation noise of 0.1 mrad on every pose (the campaign records them noise-free).
fn add_orientation_noise(data: &mut [Measurement]) {
    use gantry_tau::math::exp_so3;
    let mut rng = StdRng::seed_from_u64(3);
    for m in data {
        let n = Vec3::from_fn(|_, _| 1e-4 * rng.sample::<f64, _>(StandardNormal));
        m.orientation = Some(log_so3(&(exp_so3(&n) * exp_so3(&m.orientation.unwrap()))));
    }
}

/// A 6-DOF probe mounted turned on the plate by 25° ($R_{probe} = R_{plate}M$): with the
/// mounting taken as known the fit is refused, naming the offset; estimated, it recovers $M$
/// and the fit equals the one of the same data with the probe aligned (the estimate is
/// equivariant), with the plate frame's rotation no longer gained from the orientations.
#[test]
fn a_probe_mounted_turned_is_refused_as_known_and_recovered_when_estimated() {
    use gantry_tau::calibration::OrientationMount;
    use gantry_tau::math::exp_so3;
    let nominal = samples::lth_prototype();
    let tracker = TrackerFrame::paper_like();
    let truth = twisted(&nominal, 4);
    let (campaign, mut aligned, vi) = campaign_of(&truth, &tracker, 25e-6, true);
    add_orientation_noise(&mut aligned);
    let mount_vector = Vec3::new(0.2, -0.5, 0.8).normalize() * 25f64.to_radians();
    let mount = exp_so3(&mount_vector);
    let turned: Vec<Measurement> = aligned
        .iter()
        .map(|m| Measurement {
            orientation: Some(log_so3(&(exp_so3(&m.orientation.unwrap()) * mount))),
            ..*m
        })
        .collect();
    let err = calibrate_general(&turned, &nominal, &GeneralOptions::default()).unwrap_err();
    println!("{err}");
    match err {
        GeneralCalibrationError::MountedProbe { angle_deg, .. } => {
            assert!((angle_deg - 25.0).abs() < 0.2, "{angle_deg}");
        }
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("--orientation-mount estimated"));
    let estimated = GeneralOptions {
        orientation_mount: OrientationMount::Estimated,
        ..Default::default()
    };
    let on_turned = calibrate_general(&turned, &nominal, &estimated).unwrap();
    let on_aligned = calibrate_general(&aligned, &nominal, &estimated).unwrap();
    let known = calibrate_general(&aligned, &nominal, &GeneralOptions::default()).unwrap();
    let m_turned = on_turned.report.orientation_mount.unwrap().rotation();
    let m_aligned = on_aligned.report.orientation_mount.unwrap().rotation();
    // The turned data's mounting is the aligned data's turned by M.
    let off = log_so3(&(m_aligned * mount * m_turned.inverse())).norm();
    println!(
        "mount: estimated {:.4}°, error against the aligned estimate × M {off:.2e} rad; aligned {:.4}°",
        on_turned.report.orientation_mount.unwrap().angle_deg,
        on_aligned.report.orientation_mount.unwrap().angle_deg
    );
    assert!(off < 1e-9, "{off:e}");
    let sigma = PriorSigmas::default().per_param();
    let worst = on_turned
        .params
        .values()
        .iter()
        .zip(on_aligned.params.values())
        .zip(&sigma)
        .map(|((a, b), s)| ((a - b) / s).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-6,
        "largest parameter difference {worst:e} prior σ"
    );
    // What M absorbs is no longer gained from the orientations.
    let plate_gained = |c: &gantry_tau::calibration::GeneralCalibration| {
        c.report
            .gained_with_orientation
            .iter()
            .filter(|g| g.words.starts_with("the plate frame's rotation"))
            .count()
    };
    assert_eq!(plate_gained(&known), 3);
    assert_eq!(plate_gained(&on_turned), 0);
    let (e_turned, e_known) = (
        truth_error(&on_turned.robot, &campaign, &vi),
        truth_error(&known.robot, &campaign, &vi),
    );
    println!(
        "truth error: mounting estimated {:.4} mm, known (aligned probe) {:.4} mm",
        e_turned * 1e3,
        e_known * 1e3
    );
    assert!(e_turned < 1.5 * e_known, "{e_turned:e} vs {e_known:e}");
}

#[test]
fn orientation_measurements_identify_the_plate_frame_and_the_robot_frame_turns() {
    let nominal = samples::lth_prototype();
    let tracker = TrackerFrame::paper_like();
    let truth = twisted(&nominal, 4);
    let (campaign, mut cal, vi) = campaign_of(&truth, &tracker, 25e-6, true);
    add_orientation_noise(&mut cal);
    let with = calibrate_general(&cal, &nominal, &GeneralOptions::default()).unwrap();
    let without = calibrate_general(
        &cal,
        &nominal,
        &GeneralOptions {
            orientation: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(with.report.orientation_measurements, cal.len());
    assert_eq!(without.report.identifiability.rank, 30);
    assert_eq!(with.report.position_only.as_ref().unwrap().rank, 30);
    // Three more: the plate frame's orientation, which TCP positions cannot see.
    assert_eq!(with.report.identifiability.rank, 33);
    let gained: Vec<&str> = with
        .report
        .gained_with_orientation
        .iter()
        .map(|c| c.words.as_str())
        .collect();
    assert_eq!(gained.len(), 6, "{gained:?}");
    assert!(
        gained
            .iter()
            .filter(|w| w.starts_with("the plate frame's rotation"))
            .count()
            == 3
    );
    assert!(
        gained
            .iter()
            .filter(|w| w.starts_with("the robot frame turned"))
            .count()
            == 3
    );
    // Turning the robot frame and the plate frame together stays invisible.
    let together: Vec<_> = with
        .report
        .identifiability
        .combinations
        .iter()
        .filter(|c| c.words.contains("turned together"))
        .collect();
    assert_eq!(together.len(), 3);
    assert!(together.iter().all(|c| c.status == Status::NotIdentifiable));
    let text = with.report.identifiability.text();
    assert!(
        text.contains("identifiable combinations: 33 of 69"),
        "{text}"
    );
    // Both fit the TCPs alike.
    let e_with = truth_error(&with.robot, &campaign, &vi);
    let e_without = truth_error(&without.robot, &campaign, &vi);
    assert!(e_with < 1.2 * e_without, "{e_with:e} vs {e_without:e}");
    println!("truth error with orientations {e_with:.3e} m, without {e_without:.3e} m");
}

#[test]
fn the_report_says_which_combinations_are_identifiable() {
    let nominal = samples::lth_prototype();
    let truth = twisted(&nominal, 4);
    let (_, cal, _) = campaign_of(&truth, &TrackerFrame::paper_like(), 25e-6, false);
    let g = calibrate_general(&cal, &nominal, &GeneralOptions::default()).unwrap();
    let id = &g.report.identifiability;
    let text = id.text();
    assert!(
        text.contains("identifiable combinations: 30 of 69"),
        "{text}"
    );
    // All 39 invisible directions are named: 18 joint splits, 9 track origins against their
    // cart joints, 3 encoder zeros, 3 plate-frame rotations, 6 robot-frame moves.
    let hidden = |prefix: &str| {
        id.combinations
            .iter()
            .filter(|c| c.status == Status::NotIdentifiable && c.words.contains(prefix))
            .count()
    };
    assert_eq!(hidden("cart and plate joints moved together"), 18);
    assert_eq!(hidden("origin against its cluster's cart joints"), 9);
    assert_eq!(hidden("encoder zero"), 3);
    assert_eq!(hidden("the plate frame's rotation"), 3);
    assert_eq!(hidden("the robot frame moved"), 3);
    assert_eq!(hidden("the robot frame turned about"), 3);
    // The identifiable ones have σ's; individual link lengths of a cluster are determined
    // only in combinations, and the scales are.
    let scale = id
        .identifiable()
        .find(|c| c.words == "s1")
        .expect("the scale of track 1 is identifiable");
    assert!(scale.sigma.unwrap() < 1e-4, "{scale:?}");
    assert!(id.identifiable().any(|c| c.group == "cluster 3 lengths"));
    assert_eq!(g.report.std_dev.len(), 69);
    assert!(g.report.std_dev[TRACK_BASE + 5].is_finite());
    assert!(g.report.std_dev[TRACK_BASE + 6].is_infinite());
}

#[test]
fn the_calibrated_robot_is_a_robot_file_and_maps_to_the_robot_frame() {
    let nominal = samples::lth_prototype();
    let tracker = TrackerFrame::paper_like();
    let truth = twisted(&nominal, 9);
    let (campaign, cal, vi) = campaign_of(&truth, &tracker, 25e-6, false);
    let g = calibrate_general(&cal, &nominal, &GeneralOptions::default()).unwrap();
    let text = g.robot.to_toml_string();
    let back = Robot::from_toml_str(&text).unwrap();
    let val = poses(&campaign, &vi);
    assert_eq!(
        validate_robot(&back, &val).stats,
        validate_robot(&g.robot, &val).stats
    );
    let (robot_frame, frame) = general_to_robot_frame(&g, &cal, &nominal).unwrap();
    let mut ws = Workspace::default();
    for m in &val[..20] {
        let a = general::forward(&robot_frame, &m.q, &mut ws)
            .unwrap()
            .tcp(&robot_frame);
        let b = general::forward(&g.robot, &m.q, &mut Workspace::default())
            .unwrap()
            .tcp(&g.robot);
        assert!((frame.point(&a) - b).norm() < 1e-9);
    }
    // The same frame as the per-chain calibration's.
    let (_, chain_frame) = to_robot_frame(
        &g.start.model,
        &g.start.report.outliers,
        &cal,
        &ChainModel::nonparallel(&nominal),
    )
    .unwrap();
    assert_eq!(frame, chain_frame);
}

#[test]
fn poses_on_one_plane_fail_the_guard() {
    let nominal = samples::lth_prototype();
    let truth = twisted(&nominal, 4);
    let campaign = generate(
        &truth,
        &ChainModel::nonparallel(&nominal),
        &TrackerFrame::paper_like(),
        &CampaignOptions {
            poses: 200,
            layers: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let e = calibrate_general(
        &campaign.measurements.measurements,
        &nominal,
        &GeneralOptions::default(),
    )
    .unwrap_err();
    // The non-parallel calibration that starts the fit fails its guard first.
    assert!(
        matches!(
            e,
            GeneralCalibrationError::Calibration(CalibrationError::NotIdentifiable(_))
                | GeneralCalibrationError::NotIdentifiable(_)
        ),
        "{e}"
    );
    assert!(e.to_string().contains("plane"), "{e}");
    let few = &campaign.measurements.measurements[..20];
    let e = calibrate_general(few, &nominal, &GeneralOptions::default()).unwrap_err();
    assert!(e.to_string().contains("at least 30"), "{e}");
}

/// The largest |entry| of `v`.
fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn noise_free_data_of_a_truth_in_the_identifiable_subspace_is_recovered_to_1e_9_of_its_prior_sigmas()
 {
    let nominal = samples::lth_prototype();
    let tracker = TrackerFrame::paper_like();
    let sigma = PriorSigmas::default().per_param();
    // The start: the nominal robot (exact parallelograms) seen through the tracker frame.
    let start = GeneralParams::from_robot(&nominal, &tracker);
    // The calibration poses (commanded through the nominal model: the same for every truth).
    let (_, cal0, _) = campaign_of(&nominal, &tracker, 0.0, false);
    // The σ-scaled normal matrix at the start and its right singular vectors V (the subspace
    // fit's $V_r$ is the first 30 of them, to round-off).
    let model0 = GeneralModel::new(start.clone(), &nominal).unwrap();
    let mut n = nalgebra::DMatrix::zeros(NUM_PARAMS, NUM_PARAMS);
    let mut ws = Workspace::default();
    for m in &cal0 {
        assert_eq!(m.weight, 1.0);
        let p = predict(&model0, &m.q, &mut ws).unwrap();
        let js = nalgebra::DMatrix::from_fn(3, NUM_PARAMS, |i, c| p.d_tcp[(i, c)] * sigma[c]);
        n += js.transpose() * js;
    }
    let (sv, v) = eigen_basis(&n);
    let r = subspace_of(sv.clone(), &v, 1e-6).rank;
    assert_eq!(r, 30);
    // The truth θ = θ₀ + D V_r z with z ~ 0.3 N(0, 1): every identifiable combination off,
    // and with them every kind of parameter (each of the 20 groups by more than 1e-3 of its σ).
    let mut rng = StdRng::seed_from_u64(5);
    let z = nalgebra::DVector::from_fn(r, |_, _| 0.3 * rng.sample::<f64, _>(StandardNormal));
    let dz = v.columns(0, r) * &z;
    let theta: Vec<f64> = (0..NUM_PARAMS)
        .map(|j| start.values()[j] + sigma[j] * dz[j])
        .collect();
    let truth = GeneralModel::new(GeneralParams::from_values(theta).unwrap(), &nominal).unwrap();
    let group_of =
        |j: usize| -> String { name(j).chars().filter(|c| !c.is_ascii_digit()).collect() };
    let mut groups = std::collections::BTreeMap::<String, f64>::new();
    for j in 0..NUM_PARAMS {
        let e = groups.entry(group_of(j)).or_default();
        *e = e.max(dz[j].abs());
    }
    assert_eq!(groups.len(), 20, "{groups:?}");
    assert!(groups.values().all(|d| *d > 1e-3), "{groups:?}");
    let (campaign, cal, vi) = campaign_of(truth.robot(), &truth.params().frame(), 0.0, false);
    assert!(cal.iter().zip(&cal0).all(|(a, b)| a.q == b.q));
    // The fit in the identifiable subspace at the start: the truth lies in it, with zero
    // residual, and is its unique solution.
    let options = GeneralOptions {
        mode: GeneralFitMode::Subspace,
        orientation: false,
        ..Default::default()
    };
    let g = calibrate_general_from(&cal, &nominal, &start, &options).unwrap();
    assert!(g.report.converged(), "{}", g.report.termination);
    assert_eq!(g.start_params, start);
    let val = validate_robot(&g.robot, &poses(&campaign, &vi));
    assert!(val.stats.max < 1e-13, "{:?}", val.stats);
    // The error per identifiable combination v_iᵀ D⁻¹(θ̂ − θ), in prior σ's: within 1e-9 for
    // all but the weakest, which the round-off of the predicted TCPs (~1e-15 m) limits to
    // ~1e-15 m / s_30 (s_30/s_1 = 1.4e-5): within 1e-8.
    let err = nalgebra::DVector::from_fn(NUM_PARAMS, |j, _| {
        (g.params.values()[j] - truth.params().values()[j]) / sigma[j]
    });
    let along = v.transpose() * &err;
    let weakest = sv[r - 1] / sv[0];
    assert!(weakest < 1e-4 && sv[r - 2] / sv[0] > 1e-5, "{weakest:e}");
    let strong = max_abs(along.rows(0, r - 1).iter().copied());
    assert!(strong < 1e-9, "{strong:e} σ");
    assert!(along[r - 1].abs() < 1e-8, "{:e} σ", along[r - 1]);
    // The invisible combinations keep their start values up to the tilt of the subspace that
    // the round-off of the normal matrix leaves (ε (s_1/s_30)² ≈ 6e-7 at most): every
    // parameter within 1e-7 of its σ.
    let invisible = max_abs(along.rows(r, NUM_PARAMS - r).iter().copied());
    assert!(invisible < 1e-7, "{invisible:e} σ");
    assert!(max_abs(err.iter().copied()) < 1e-7, "{err}");
}

/// The general calibration of 65, 66 and 67 poses (split all), on one and on two threads:
/// the chunk of poses on a thread then ends with a block of one or two poses, whose normal
/// matrix nalgebra's small-matrix product formed through a strided view of $J$ and wrote past
/// its buffer (nalgebra issue #1616; the CLI aborted with `free(): invalid next size`). A
/// single orientation row in a campaign did the same through the orientation block.
#[test]
fn campaigns_whose_last_block_holds_one_pose_calibrate() {
    let nominal = samples::lth_prototype();
    let truth = every_error(&nominal, &TrackerFrame::paper_like(), 0.3, 5);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for poses in [65, 66, 67] {
            let campaign = generate(
                truth.robot(),
                &ChainModel::nonparallel(&nominal),
                &truth.params().frame(),
                &CampaignOptions {
                    poses,
                    noise: Noise {
                        sigma: 1e-5,
                        per_metre: 0.0,
                    },
                    ..Default::default()
                },
            )
            .unwrap();
            let mut data = campaign.measurements.measurements.clone();
            let g = pool
                .install(|| calibrate_general(&data, &nominal, &GeneralOptions::default()))
                .unwrap();
            assert!(
                g.report.converged(),
                "{poses} poses: {}",
                g.report.termination
            );
            // One orientation (of the identity, as a tracker export's zeros) among the poses.
            data[7].orientation = Some(Vec3::zeros());
            let options = GeneralOptions {
                orientation: true,
                ..Default::default()
            };
            // The measured orientation is the identity, not the truth's: a residual the fit
            // spreads, but a result (or a typed refusal), and finite where it is one.
            if let Ok(g) = pool.install(|| calibrate_general(&data, &nominal, &options)) {
                assert!(
                    g.params.values().iter().all(|v| v.is_finite()),
                    "{poses} poses"
                );
            }
        }
    }
}

/// A small noisy campaign (96 poses, 48 calibrating) of a robot with every kind of error.
fn small_campaign(orientation: bool) -> (Robot, Vec<Measurement>) {
    let nominal = samples::lth_prototype();
    let truth = every_error(&nominal, &TrackerFrame::paper_like(), 0.3, 3);
    let campaign = generate(
        truth.robot(),
        &ChainModel::nonparallel(&nominal),
        &truth.params().frame(),
        &CampaignOptions {
            poses: 96,
            noise: Noise {
                sigma: 1e-5,
                per_metre: 0.0,
            },
            record_orientation: orientation,
            ..Default::default()
        },
    )
    .unwrap();
    (nominal, campaign.measurements.measurements)
}

/// Every finite number of a result is finite: θ, the costs, the σ's (infinite only for a
/// parameter not identifiable by itself, never NaN).
fn assert_finite(g: &gantry_tau::calibration::GeneralCalibration, what: &str) {
    let r = &g.report;
    assert!(g.params.values().iter().all(|v| v.is_finite()), "{what}: θ");
    for v in [r.cost, r.initial_cost, r.rms_tcp, r.max_tcp_sigma_m] {
        assert!(v.is_finite(), "{what}: {v}");
    }
    assert!(r.std_dev.iter().all(|v| !v.is_nan()), "{what}: σ NaN");
    assert!(
        r.identifiability
            .singular_values
            .iter()
            .all(|v| v.is_finite()),
        "{what}: singular values"
    );
}

/// Issue 21: prior σ's whose squares underflow scaled the Jacobian to zero: the start's
/// identifiable subspace had rank 0, and the subspace fit panicked ("empty matrix") in the
/// tridiagonalisation. Now the σ's are refused before anything runs, and a start with nothing
/// identifiable is the guard's conditioning failure, never a panic.
#[test]
fn a_start_with_nothing_identifiable_is_a_typed_error_not_a_panic() {
    let (nominal, data) = small_campaign(false);
    let tiny = 1e-200;
    let priors = PriorSigmas {
        length_m: tiny,
        cart_joint_m: tiny,
        plate_joint_m: tiny,
        track_origin_m: tiny,
        track_angle_rad: tiny,
        track_scale: tiny,
        encoder_zero_m: tiny,
        frame_translation_m: tiny,
        frame_rotation_rad: tiny,
    };
    for mode in [
        GeneralFitMode::Subspace,
        GeneralFitMode::Prior { factor: 1.0 },
    ] {
        let options = GeneralOptions {
            priors,
            mode,
            ..Default::default()
        };
        let e = calibrate_general(&data, &nominal, &options).unwrap_err();
        assert!(e.to_string().contains("priors.length_m"), "{mode:?}: {e}");
    }
}

/// Issue 21: a measured orientation with NaN or inf was never checked: the rows of its pose
/// were NaN, and the fit panicked or returned NaN. It is a data error naming the row, for the
/// general and the per-chain calibrations alike (a file never has one: `parse_csv` refuses it).
#[test]
fn an_orientation_that_is_not_finite_is_refused_naming_its_row() {
    let (nominal, data) = small_campaign(true);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300] {
        let mut d = data.clone();
        d[17].orientation = Some(Vec3::new(0.0, bad, 0.0));
        let e = calibrate_general(&d, &nominal, &GeneralOptions::default()).unwrap_err();
        assert!(
            matches!(
                e,
                GeneralCalibrationError::Calibration(CalibrationError::InvalidMeasurement {
                    index: 17
                })
            ),
            "{bad}: {e}"
        );
        assert!(e.to_string().contains("measurement 18"), "{e}");
        let e = gantry_tau::calibration::calibrate_nonparallel(
            &d,
            &ChainModel::nonparallel(&nominal),
            &Default::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("measurement 18"), "{bad}: {e}");
    }
    for (column, value) in [("rx", "nan"), ("ry", "inf"), ("rz", "-inf"), ("rx", "2e6")] {
        let text = format!(
            "q1,q2,q3,x,y,z,rx,ry,rz\n0.5,0.5,0.5,1,2,3,0,0,0\n0.5,0.5,0.5,1,2,3,{}\n",
            ["rx", "ry", "rz"]
                .map(|c| if c == column { value } else { "0" })
                .join(",")
        );
        let e = gantry_tau::calibration::parse_csv(&text).unwrap_err();
        assert!(
            e.to_string().contains("line 3") && e.to_string().contains(column),
            "{e}"
        );
    }
}

/// Issue 21: the σ options of the general fit took 0, subnormal, infinite, NaN and absurd
/// values (1e300): weights of 0, inf or NaN in the fit. Each is refused naming the option.
#[test]
fn extreme_sigma_options_are_refused_naming_the_option() {
    let (nominal, data) = small_campaign(true);
    let bad = [0.0, 5e-324, 1e-300, f64::INFINITY, f64::NAN, 1e300, -1e-5];
    for v in bad {
        let cases = [
            (
                "position_sigma_m",
                GeneralOptions {
                    position_sigma_m: v,
                    ..Default::default()
                },
            ),
            (
                "orientation_sigma_rad",
                GeneralOptions {
                    orientation_sigma_rad: v,
                    ..Default::default()
                },
            ),
            (
                "mode.factor",
                GeneralOptions {
                    mode: GeneralFitMode::Prior { factor: v },
                    ..Default::default()
                },
            ),
            (
                "rank_tolerance",
                GeneralOptions {
                    rank_tolerance: v,
                    ..Default::default()
                },
            ),
        ];
        for (option, options) in cases {
            let e = calibrate_general(&data, &nominal, &options).unwrap_err();
            assert!(
                matches!(
                    &e,
                    GeneralCalibrationError::Calibration(CalibrationError::InvalidOption {
                        option: o, ..
                    }) if o == option
                ),
                "{option} = {v:e}: {e}"
            );
            assert!(e.to_string().contains(option), "{e}");
        }
    }
}

/// Issue 21: subnormal prior σ's passed the check (> 0) and gave inf/NaN in an Ok result.
/// They are refused naming the field; the smallest accepted σ gives a finite result.
#[test]
fn subnormal_prior_sigmas_are_refused_and_the_smallest_accepted_ones_are_finite() {
    let (nominal, data) = small_campaign(false);
    let unguarded = gantry_tau::calibration::CalibrationOptions {
        enforce_guard: false,
        ..Default::default()
    };
    for v in [5e-324, 1e-310, 1e-160] {
        let options = GeneralOptions {
            priors: PriorSigmas {
                track_scale: v,
                ..Default::default()
            },
            per_chain: unguarded,
            ..Default::default()
        };
        let e = calibrate_general(&data, &nominal, &options).unwrap_err();
        assert!(
            matches!(
                &e,
                GeneralCalibrationError::Calibration(CalibrationError::InvalidOption {
                    option, ..
                }) if option == "priors.track_scale"
            ),
            "{v:e}: {e}"
        );
    }
    for mode in [
        GeneralFitMode::Prior { factor: 1.0 },
        GeneralFitMode::Subspace,
    ] {
        let options = GeneralOptions {
            priors: PriorSigmas {
                track_scale: 1e-9,
                length_m: 1e-9,
                ..Default::default()
            },
            mode,
            per_chain: unguarded,
            ..Default::default()
        };
        let g = calibrate_general(&data, &nominal, &options).unwrap();
        assert_finite(&g, &format!("{mode:?}"));
    }
}
