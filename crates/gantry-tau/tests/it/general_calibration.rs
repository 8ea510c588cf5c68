//! Tests of the general model's calibration: `calibration::{general_params, general_jacobian}`.

use gantry_tau::calibration::general_jacobian::predict;
use gantry_tau::calibration::general_params::{NUM_PARAMS, name};
use gantry_tau::calibration::{
    GeneralModel, GeneralParams, PriorSigmas, TrackerFrame, identification_jacobian,
    identification_jacobian_with_orientation,
};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::{Vec3, log_so3};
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
