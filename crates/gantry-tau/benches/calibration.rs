//! Benchmarks of `gantry_tau::calibration` (criterion): calibrating both models on the 390
//! calibration poses of the default paper-like campaign, with the parallel model's direction
//! at the non-parallel mean (the paper) and fitted jointly (target ≤ 0.15 ms); designing 60
//! calibration poses of 2000 candidates for the general model (target ≤ 0.2 s).

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::calibration::design::{DesignOptions, design_general};
use gantry_tau::calibration::floor::{FloorOptions, monte_carlo};
use gantry_tau::calibration::lm::LmOptions;
use gantry_tau::calibration::{
    CampaignOptions, ParallelDirection, PriorSigmas, TrackerFrame, TrueRobotErrors, calibrate_both,
    calibrate_explicit, generate, validate,
};

// The bent-track campaign of the shared module is the general calibration bench's.
#[allow(dead_code)]
mod common;

fn bench(c: &mut Criterion) {
    let common::BenchCampaign {
        nominal,
        model,
        truth,
        cal,
        val,
    } = common::campaign(&TrueRobotErrors::default());
    let opts = Default::default();
    c.bench_function("calibrate_both_390_poses", |b| {
        b.iter(|| {
            calibrate_both(&cal, &model, ParallelDirection::NonparallelMean, &opts)
                .expect("calibration runs")
        });
    });
    c.bench_function("calibrate_both_390_poses_joint_parallel_fit", |b| {
        b.iter(|| {
            calibrate_both(&cal, &model, ParallelDirection::Fit, &opts).expect("calibration runs")
        });
    });
    let (np, _) = calibrate_both(&cal, &model, ParallelDirection::NonparallelMean, &opts)
        .expect("calibration runs");
    c.bench_function("explicit_refit_nonparallel_390_poses", |b| {
        b.iter(|| calibrate_explicit(&cal, &np.model, &LmOptions::default()).expect("runs"));
    });
    let floor_q =
        |s: &[gantry_tau::calibration::Measurement]| s.iter().map(|m| m.q).collect::<Vec<_>>();
    let (cq, vq) = (floor_q(&cal), floor_q(&val));
    // Run with RAYON_NUM_THREADS=1 and =2 to compare (the trials run in parallel).
    c.bench_function("noise_floor_20_trials", |b| {
        b.iter(|| {
            monte_carlo(&np.model, &model, &cq, &vq, &FloorOptions::default(), &opts)
                .expect("floor runs")
        });
    });
    c.bench_function("validate_389_poses", |b| {
        b.iter(|| validate(&np.model, &val))
    });
    let candidates = generate(
        &truth,
        &model,
        &TrackerFrame::paper_like(),
        &CampaignOptions {
            poses: 2000,
            ..CampaignOptions::default()
        },
    )
    .expect("reachable grid");
    let q: Vec<_> = candidates
        .measurements
        .measurements
        .iter()
        .map(|m| m.q)
        .collect();
    let priors = PriorSigmas::default();
    let design_options = DesignOptions::default();
    c.bench_function("design_60_of_2000_candidates_general", |b| {
        b.iter(|| design_general(&nominal, &q, 60, &priors, &design_options).expect("design"));
    });
    c.bench_function("campaign_779_poses", |b| {
        b.iter(|| {
            generate(
                &truth,
                &model,
                &TrackerFrame::paper_like(),
                &CampaignOptions::default(),
            )
            .expect("reachable grid")
        });
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
