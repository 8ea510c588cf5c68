//! Benchmarks of the general model's calibration (criterion): the σ-scaled identification
//! Jacobian of 390 poses and the whole general calibration of the 390 calibration poses of a
//! campaign whose clusters are not parallelograms (target ≤ 5 ms; it includes the non-parallel
//! calibration that starts it).

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::calibration::{
    CampaignOptions, GeneralFitMode, GeneralOptions, PriorSigmas, Split, TrackerFrame,
    TrueRobotErrors, calibrate_general, generate, identification_jacobian, perturb, split,
};
use gantry_tau::robot::{ChainModel, samples};

fn bench(c: &mut Criterion) {
    let nominal = samples::lth_prototype();
    let errors = TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..Default::default()
    };
    let truth = perturb(&nominal, &errors, 7).expect("valid errors");
    let model = ChainModel::nonparallel(&nominal);
    let campaign = generate(
        &truth,
        &model,
        &TrackerFrame::paper_like(),
        &CampaignOptions::default(),
    )
    .expect("reachable grid");
    let (cal, _) = split(&campaign.measurements.measurements, Split::Alternate);
    assert_eq!(cal.len(), 390);
    let q: Vec<_> = cal.iter().map(|m| m.q).collect();
    c.bench_function("identification_jacobian_390_poses", |b| {
        b.iter(|| identification_jacobian(&nominal, &q, &PriorSigmas::default()).expect("runs"));
    });
    c.bench_function("calibrate_general_390_poses", |b| {
        b.iter(|| calibrate_general(&cal, &nominal, &GeneralOptions::default()).expect("runs"));
    });
    let subspace = GeneralOptions {
        mode: GeneralFitMode::Subspace,
        ..Default::default()
    };
    c.bench_function("calibrate_general_390_poses_subspace", |b| {
        b.iter(|| calibrate_general(&cal, &nominal, &subspace).expect("runs"));
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
