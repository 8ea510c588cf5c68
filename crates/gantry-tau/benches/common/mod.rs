//! The campaign the calibration benchmarks run on: the default paper-like campaign (779 poses,
//! tracker frame as in the paper) of the LTH prototype with `errors` (seed 7), split alternately
//! into 390 calibration and 389 validation poses.

use gantry_tau::calibration::{
    CampaignOptions, Measurement, Split, TrackBends, TrackerFrame, TrueRobotErrors, bend_tracks,
    generate, perturb, split,
};
use gantry_tau::robot::{ChainModel, Robot, samples};

/// The poses of one benchmark campaign.
pub struct BenchCampaign {
    /// The nominal robot.
    pub nominal: Robot,
    /// Its non-parallel model (the commanded model and the calibrations' start).
    pub model: ChainModel,
    /// The true robot.
    pub truth: Robot,
    /// The 390 calibration poses.
    pub cal: Vec<Measurement>,
    /// The 389 validation poses.
    pub val: Vec<Measurement>,
}

/// The campaign of a true robot with `errors`.
pub fn campaign(errors: &TrueRobotErrors) -> BenchCampaign {
    campaign_of(perturb(&samples::lth_prototype(), errors, 7).expect("valid errors"))
}

/// The campaign of a true robot with `errors` and bent tracks (the default bends, seed 11).
pub fn bent_campaign(errors: &TrueRobotErrors) -> BenchCampaign {
    let straight = perturb(&samples::lth_prototype(), errors, 7).expect("valid errors");
    campaign_of(bend_tracks(&straight, &TrackBends::default(), 11).expect("valid bends"))
}

fn campaign_of(truth: Robot) -> BenchCampaign {
    let nominal = samples::lth_prototype();
    let model = ChainModel::nonparallel(&nominal);
    let campaign = generate(
        &truth,
        &model,
        &TrackerFrame::paper_like(),
        &CampaignOptions::default(),
    )
    .expect("reachable grid");
    let (cal, val) = split(&campaign.measurements.measurements, Split::Alternate);
    assert_eq!(cal.len(), 390);
    BenchCampaign {
        nominal,
        model,
        truth,
        cal,
        val,
    }
}
