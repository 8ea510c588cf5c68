//! Benchmarks of the general model's calibration (criterion): the σ-scaled identification
//! Jacobian of 390 poses and the whole general calibration of the 390 calibration poses of a
//! campaign whose clusters are not parallelograms (target ≤ 5 ms; it includes the non-parallel
//! calibration that starts it), and the calibration with track maps on a bent-track campaign
//! (target ≤ 20 ms: the straight fit, the adequacy test, the choice of the roughness and the
//! joint fit).

use criterion::{Criterion, criterion_group, criterion_main};
use gantry_tau::calibration::{
    GeneralFitMode, GeneralOptions, PriorSigmas, TrackMapOptions, TrueRobotErrors,
    calibrate_general, calibrate_general_with_maps, identification_jacobian,
};

// This bench needs only the nominal robot and the calibration poses of the shared campaign.
#[allow(dead_code)]
mod common;

fn bench(c: &mut Criterion) {
    let common::BenchCampaign { nominal, cal, .. } = common::campaign(&TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..Default::default()
    });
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
    let bent = common::bent_campaign(&TrueRobotErrors {
        link_length_spread: 0.3e-3,
        ..Default::default()
    });
    let maps = TrackMapOptions::default();
    c.bench_function("calibrate_general_with_maps_390_poses_bent", |b| {
        b.iter(|| {
            calibrate_general_with_maps(&bent.cal, &nominal, &GeneralOptions::default(), &maps)
                .expect("runs")
        });
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
