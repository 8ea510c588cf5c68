//! Tests of `calibration::design`: a D-optimal pose set against random ones, by the truth error
//! of the general model calibrated on each.

use gantry_tau::calibration::design::{
    DesignError, DesignOptions, design_d_optimal, design_general, general_observability,
    observability, pose_rows, random_subset,
};
use gantry_tau::calibration::{
    Campaign, CampaignOptions, GeneralOptions, Measurement, Noise, PriorSigmas, Split,
    TrackerFrame, calibrate_general, generate, split_indices,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot, samples};

use super::general_calibration::{truth_error, twisted};

fn campaign(truth: &Robot, poses: usize, seed: u64) -> Campaign {
    generate(
        truth,
        &ChainModel::nonparallel(&samples::lth_prototype()),
        &TrackerFrame::paper_like(),
        &CampaignOptions {
            poses,
            noise: Noise {
                sigma: 25e-6,
                per_metre: 0.0,
            },
            seed,
            ..Default::default()
        },
    )
    .unwrap()
}

fn picked(campaign: &Campaign, idx: &[usize]) -> Vec<Measurement> {
    idx.iter()
        .map(|&k| campaign.measurements.measurements[k])
        .collect()
}

/// Truth error (mean, m, over all candidates) of the general model calibrated on `idx`.
fn calibrated_error(nominal: &Robot, candidates: &Campaign, idx: &[usize]) -> f64 {
    let g = calibrate_general(
        &picked(candidates, idx),
        nominal,
        &GeneralOptions::default(),
    )
    .expect("calibration runs");
    let all: Vec<usize> = (0..candidates.measurements.len()).collect();
    truth_error(&g.robot, candidates, &all)
}

#[test]
fn sixty_designed_poses_beat_the_median_of_twenty_random_sets() {
    let nominal = samples::lth_prototype();
    let truth = twisted(&nominal, 4);
    let candidates = campaign(&truth, 2000, 3);
    let q: Vec<Vec3> = candidates
        .measurements
        .measurements
        .iter()
        .map(|m| m.q)
        .collect();
    let priors = PriorSigmas::default();
    let design = design_general(&nominal, &q, 60, &priors, &DesignOptions::default()).unwrap();
    assert_eq!(design.selected.len(), 60);
    assert_eq!(design.design.rank, design.candidates.rank);
    let designed = calibrated_error(&nominal, &candidates, &design.selected);
    let mut random: Vec<(f64, f64)> = (0..20)
        .map(|seed| {
            let idx = random_subset(q.len(), 60, seed);
            let sub: Vec<Vec3> = idx.iter().map(|&k| q[k]).collect();
            let o = general_observability(&nominal, &sub, &q, &priors, &DesignOptions::default())
                .unwrap();
            (calibrated_error(&nominal, &candidates, &idx), o.o1)
        })
        .collect();
    random.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = 0.5 * (random[9].0 + random[10].0);
    // The designed set's D-criterion beats every random set's.
    assert!(random.iter().all(|r| r.1 < design.design.o1));
    // All 390 poses of the paper-like campaign (every second of 779).
    let full = campaign(&truth, 779, 3);
    let (cal, _) = split_indices(full.measurements.len(), Split::Alternate);
    let g390 = calibrate_general(&picked(&full, &cal), &nominal, &GeneralOptions::default())
        .expect("calibration runs");
    let all: Vec<usize> = (0..candidates.measurements.len()).collect();
    let e390 = truth_error(&g390.robot, &candidates, &all);
    println!(
        "truth error: designed 60 {designed:.4e} m, random 60 median {median:.4e} m \
         (ratio {:.3}; best {:.4e}, worst {:.4e}), all 390 {e390:.4e} m (designed / 390 {:.2}); \
         O1 designed {:.4e}, random median {:.4e}, candidates {:.4e}; O2 designed {:.3e}, \
         candidates {:.3e}",
        designed / median,
        random[0].0,
        random[19].0,
        designed / e390,
        design.design.o1,
        {
            let mut o: Vec<f64> = random.iter().map(|r| r.1).collect();
            o.sort_by(f64::total_cmp);
            0.5 * (o[9] + o[10])
        },
        design.candidates.o1,
        design.design.o2_condition_number,
        design.candidates.o2_condition_number,
    );
    assert!(
        designed < median,
        "designed {designed:e} vs median {median:e}"
    );
}

/// A seeded random Jacobian of `count` poses of `m` rows and `p` columns, entries in ±0.5.
fn random_jacobian(count: usize, m: usize, p: usize, seed: u64) -> nalgebra::DMatrix<f64> {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    nalgebra::DMatrix::from_fn(count * m, p, |_, _| next())
}

/// Issue 21: `design_d_optimal` panicked on a Jacobian without columns (the eigen-solver of an
/// empty matrix); one whose $J^TJ$ overflows would have reached it with inf.
#[test]
fn a_design_of_an_empty_or_overflowing_jacobian_is_refused() {
    let o = DesignOptions::default();
    for j in [
        nalgebra::DMatrix::<f64>::zeros(30, 0),
        random_jacobian(10, 3, 6, 1) * 1e200,
    ] {
        let e = design_d_optimal(&j, 3, 5, &o).unwrap_err();
        assert!(matches!(e, DesignError::InvalidJacobian { .. }), "{e}");
    }
    assert!(matches!(
        design_d_optimal(&nalgebra::DMatrix::zeros(0, 6), 3, 1, &o),
        Err(DesignError::TooFewCandidates { .. })
    ));
}

/// Issue 21: with a small ridge the greedy Woodbury updates lost the positive definiteness of
/// the information: every gain became NaN and the search stopped quietly, an Ok with fewer
/// poses than asked (19 of 20 at a ridge of 1e-20, none at 1e-300). Ridges out of their range
/// are refused; within it the search forms the information anew when a gain is not a finite
/// number ≥ 0, and a design always has the poses asked for, each once.
#[test]
fn a_design_always_has_the_poses_asked_for() {
    let (count, m, p, n) = (60, 3, 12, 20);
    let base = random_jacobian(count, m, p, 7);
    let mut scaled = base.clone();
    for c in 0..p {
        scaled.column_mut(c).scale_mut(10f64.powi(c as i32 - 6));
    }
    for ridge in [1e-20, 1e-300, 0.0, f64::NAN, 1e300] {
        let o = DesignOptions {
            ridge,
            ..Default::default()
        };
        let e = design_d_optimal(&base, m, n, &o).unwrap_err();
        assert!(
            matches!(
                e,
                DesignError::InvalidOption {
                    option: "ridge",
                    ..
                }
            ),
            "{ridge:e}: {e}"
        );
    }
    for (j, what) in [
        (&base, "random"),
        (&scaled, "columns over 12 decades"),
        (&(&base * 1e-150), "tiny"),
    ] {
        for ridge in [1e-15, 1e-12, 1e-9, 1e-6, 1.0, 1e3] {
            for tol in [1e-12, 1e-6] {
                let o = DesignOptions {
                    ridge,
                    rank_tolerance: tol,
                };
                let d = design_d_optimal(j, m, n, &o).unwrap();
                let mut s = d.selected.clone();
                s.sort_unstable();
                s.dedup();
                assert_eq!(s.len(), n, "{what}, ridge {ridge:e}, tol {tol:e}");
                assert!(!d.design.log_det.is_nan(), "{what}, ridge {ridge:e}");
            }
        }
    }
}

/// Issue 21: `observability` panicked on a basis of the wrong shape, `pose_rows` on an index
/// out of range. Both are typed errors now.
#[test]
fn observability_and_pose_rows_refuse_bad_shapes_and_indices() {
    let j = random_jacobian(10, 3, 6, 2);
    let basis = nalgebra::DMatrix::<f64>::identity(6, 6);
    let o = observability(&j, &basis, 10).unwrap();
    assert_eq!(o.rank, 6);
    for bad in [
        nalgebra::DMatrix::<f64>::identity(5, 5),
        nalgebra::DMatrix::<f64>::identity(7, 3),
        nalgebra::DMatrix::<f64>::zeros(6, 0),
        nalgebra::DMatrix::<f64>::from_element(6, 2, f64::NAN),
    ] {
        let e = observability(&j, &bad, 10).unwrap_err();
        assert!(matches!(e, DesignError::BasisShape { .. }), "{e}");
    }
    let mut nan = j.clone();
    nan[(4, 2)] = f64::INFINITY;
    assert!(matches!(
        observability(&nan, &basis, 10),
        Err(DesignError::InvalidJacobian { .. })
    ));
    assert_eq!(pose_rows(&j, 3, &[9, 0]).unwrap().nrows(), 6);
    assert_eq!(
        pose_rows(&j, 3, &[0, 10]),
        Err(DesignError::IndexOutOfRange {
            index: 10,
            candidates: 10
        })
    );
    assert!(matches!(
        pose_rows(&j, 0, &[0]),
        Err(DesignError::InvalidJacobian { .. })
    ));
    assert!(matches!(
        pose_rows(&j, 4, &[0]),
        Err(DesignError::InvalidJacobian { .. })
    ));
}

/// Finite but wildly scaled columns (10⁻³ … 7·10³³, cells of 10⁸¹): the singular values of
/// the normal matrix left the solver's range and `observability` returned `Ok` with o₁ and
/// the log-determinant NaN (the fuzzer's `pose_design.observability_extreme`). An `Ok` is
/// finite where it is not documented as ±∞; otherwise the Jacobian is refused.
#[test]
fn observability_of_wildly_scaled_columns_is_finite_or_refused() {
    let scales = [
        1.0, 1.0, 10.0, 0.01, 0.001, 0.01, 100.0, 7.08e33, 0.01, 0.001, 1.0, 0.001,
    ];
    for seed in 0..40 {
        let mut j = random_jacobian(21, 1, 12, seed);
        for (c, s) in scales.iter().enumerate() {
            j.column_mut(c).scale_mut(*s);
        }
        j[(7, 8)] = 2.216e81;
        j[(11, 7)] = 1e-155;
        j[(19, 1)] = 2.635e72;
        let basis = nalgebra::DMatrix::identity(12, 12);
        if let Ok(o) = observability(&j, &basis, 21) {
            assert!(!o.o1.is_nan() && !o.log_det.is_nan(), "seed {seed}: {o:?}");
            assert!(o.o3_min_singular_value.is_finite() && o.o4_noise_amplification.is_finite());
        }
    }
}
