//! Step 1 of `reproduce`: the calibration experiment of Sec. III-A (Table I, Fig. 5), run by
//! [`run_calibration_experiment`], with the general model calibrated on the same poses beside
//! the paper's two.
//!
//! Re-implements part of what `api::calibrate` does (the general model's calibration and
//! validation on the experiment's poses); switch to it once it exists.

use serde::Serialize;

use super::{ReproduceError, push, step};
use crate::api::OutputFile;
use crate::calibration::{
    CalibrationExperiment, CalibrationExperimentResult, GeneralCalibration, GeneralOptions,
    GeneralParams, TrackerFrame, Validation, calibrate_general, run_calibration_experiment, to_csv,
    validate_robot,
};
use crate::robot::{Chain, ChainModel, Robot};

/// The directory (in the report directory) of this step's files.
pub const DIR: &str = "calibration";

/// File stem (in [`DIR`]) of the drawing of the nominal robot at mid-stroke.
pub const ROBOT_DRAWING: &str = "robot";

/// One link of the general model calibrated beside Table I (robot frame; extends Table I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralLinkRow {
    /// Its length, m.
    pub length: f64,
    /// The length's σ, m (infinite: identifiable only in combinations).
    pub length_sigma: f64,
    /// Distance of the cart-side joint from the nominal's, m.
    pub cart_joint_moved: f64,
    /// Distance of the plate-side joint from the nominal's, m.
    pub plate_joint_moved: f64,
}

/// One track of the general model calibrated beside Table I (robot frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralTrackRow {
    /// Its yaw, degrees.
    pub yaw_deg: f64,
    /// Its elevation, degrees.
    pub elevation_deg: f64,
    /// Its scale (m of travel per m of q).
    pub scale: f64,
    /// The scale's σ (infinite: identifiable only in combinations).
    pub scale_sigma: f64,
    /// Its encoder zero, m.
    pub encoder_zero: f64,
}

/// The general model's own parameters that the per-chain models cannot express: per link
/// (`general_params::name`: L, e the cart joint, b the plate joint) and per track (origin,
/// yaw, elevation, scale, encoder zero), with σ's and the joints' distances from `nominal`.
fn general_rows(
    g: &GeneralCalibration,
    nominal: &Robot,
) -> ([GeneralLinkRow; 6], [GeneralTrackRow; 3]) {
    use crate::calibration::general_params::{PER_LINK, PER_TRACK, TRACK_BASE};
    let (theta, sd) = (g.params.values(), &g.report.std_dev);
    let nominal = GeneralParams::from_robot(nominal, &TrackerFrame::default());
    // |θ − θ_nominal| of the 3-vector at `j..j + 3`, m.
    let moved = |j: usize| {
        let d: f64 = (j..j + 3)
            .map(|i| (theta[i] - nominal.values()[i]).powi(2))
            .sum();
        d.sqrt()
    };
    let links = std::array::from_fn(|k| {
        let j = k * PER_LINK;
        GeneralLinkRow {
            length: theta[j],
            length_sigma: sd[j],
            cart_joint_moved: moved(j + 1),
            plate_joint_moved: moved(j + 4),
        }
    });
    let tracks = std::array::from_fn(|t| {
        let j = TRACK_BASE + t * PER_TRACK;
        GeneralTrackRow {
            yaw_deg: theta[j + 3].to_degrees(),
            elevation_deg: theta[j + 4].to_degrees(),
            scale: theta[j + 5],
            scale_sigma: sd[j + 5],
            encoder_zero: theta[j + 6],
        }
    });
    (links, tracks)
}

/// The calibration experiment: what ran and what it found (`calibration` of the JSON).
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationSection {
    /// Poses measured.
    pub poses: usize,
    /// Poses calibrating.
    pub calibration_poses: usize,
    /// Poses validating.
    pub validation_poses: usize,
    /// The parallel model's validation statistics (mm in the JSON).
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub parallel: crate::calibration::ErrorStats,
    /// The non-parallel model's.
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub nonparallel: crate::calibration::ErrorStats,
    /// The general model's.
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub general: crate::calibration::ErrorStats,
    /// The true robot's (the noise floor).
    #[serde(serialize_with = "crate::api::calibrate::stats_mm")]
    pub noise_floor: crate::calibration::ErrorStats,
    /// Angle between each recovered track direction and the true one, degrees.
    pub direction_error_deg: [f64; 3],
    /// The nominal robot.
    #[serde(skip)]
    pub nominal: Robot,
    /// The options of the experiment.
    #[serde(skip)]
    pub experiment: CalibrationExperiment,
    /// Its results.
    #[serde(skip)]
    pub result: CalibrationExperimentResult,
    /// The general model calibrated on the same poses (beyond the paper; its per-chain
    /// reduction extends Table I, its validation Fig. 5).
    #[serde(skip)]
    pub general_fit: GeneralCalibration,
    /// The general model's validation.
    #[serde(skip)]
    pub general_validation: Validation,
    /// The general model's per-chain reduction (each chain's first link; Table I's column).
    #[serde(skip)]
    pub general_chains: [Chain; 3],
    /// The general model's links (Table I's extension).
    #[serde(skip)]
    pub general_links: [GeneralLinkRow; 6],
    /// The general model's tracks (Table I's extension).
    #[serde(skip)]
    pub general_tracks: [GeneralTrackRow; 3],
}

/// Runs the experiment with `seed` on `nominal`; its files (data, robot files, reports) go
/// into `files` under [`DIR`]; `advance` is told of the steps done.
///
/// # Errors
/// The experiment's or the general calibration's.
pub fn run(
    nominal: &Robot,
    seed: u64,
    files: &mut Vec<OutputFile>,
    advance: impl Fn(u64),
) -> Result<CalibrationSection, ReproduceError> {
    let experiment = CalibrationExperiment::seeded(seed);
    let result = step(run_calibration_experiment(nominal, &experiment), None)?;
    let general_fit = step(
        calibrate_general(
            &result.calibration_data,
            nominal,
            &GeneralOptions::default(),
        ),
        Some("the general model on the poses of Table I"),
    )?;
    let general_validation = validate_robot(&general_fit.robot, &result.validation_data);
    advance(2);

    push(
        files,
        format!("{DIR}/measurements.csv"),
        to_csv(&result.campaign.measurements),
    );
    push(
        files,
        format!("{DIR}/true_robot.toml"),
        result.truth.to_toml_string(),
    );
    for (name, m) in [
        ("parallel", &result.parallel),
        ("nonparallel", &result.nonparallel),
    ] {
        let robot = step(
            m.model.to_robot(nominal, &format!("calibrated-{name}")),
            None,
        )?;
        push(
            files,
            format!("{DIR}/calibrated_{name}.toml"),
            robot.to_toml_string(),
        );
        push(files, format!("{DIR}/report_{name}.txt"), m.report.table());
    }
    push(
        files,
        format!("{DIR}/calibrated_general.toml"),
        general_fit.robot.to_toml_string(),
    );
    push(
        files,
        format!("{DIR}/report_general.txt"),
        general_fit.table(),
    );
    advance(1);
    let general_chains = *ChainModel::nonparallel(&general_fit.robot).chains();
    let (general_links, general_tracks) = general_rows(&general_fit, nominal);
    Ok(CalibrationSection {
        poses: result.campaign.measurements.measurements.len(),
        calibration_poses: result.calibration_data.len(),
        validation_poses: result.validation_data.len(),
        parallel: result.parallel_validation.stats,
        nonparallel: result.nonparallel_validation.stats,
        general: general_validation.stats,
        noise_floor: result.floor.stats,
        direction_error_deg: result.direction_error_deg,
        nominal: nominal.clone(),
        experiment,
        result,
        general_fit,
        general_validation,
        general_chains,
        general_links,
        general_tracks,
    })
}
