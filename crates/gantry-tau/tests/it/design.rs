//! Tests of `calibration::design`: a D-optimal pose set against random ones, by the truth error
//! of the general model calibrated on each.

use gantry_tau::calibration::design::{
    DesignOptions, design_general, general_observability, random_subset,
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
