//! The models of a calibration study's result: each per-chain model's fit, validation, refit and
//! robot file, and the general model's.

use serde::Serialize;

use super::json::{chains_of, closure_report, general_parameters, stats_of, tcp_identifiability};
use super::result::Names;
use super::{CalibrateError, Frame};
use crate::api::{OutputFile, units};
use crate::calibration::identify::Identifiability;
use crate::calibration::lm::Termination;
use crate::calibration::track_maps::{Adequacy, TrackMapFit};
use crate::calibration::{
    ExplicitCalibration, GeneralCalibration, Measurement, ModelCalibration, TrackerFrame,
    Validation, general_to_robot_frame, to_robot_frame, validate, validate_robot,
};
use crate::error::ModelError;
use crate::robot::{ChainModel, Robot};

/// A per-chain model's calibration, validation, refit and robot file.
#[derive(Clone, Debug, Serialize)]
pub struct ModelResult {
    /// `parallel` or `nonparallel`.
    #[serde(skip)]
    pub key: &'static str,
    /// The calibration (`parameters`: its report).
    #[serde(rename = "parameters", serialize_with = "closure_report")]
    pub fit: ModelCalibration,
    /// Whether every chain's fit converged.
    pub converged: bool,
    /// The validation (`validation`: its statistics in mm).
    #[serde(serialize_with = "stats_of")]
    pub validation: Validation,
    /// The validation errors, m (`None`: no forward kinematics).
    #[serde(rename = "errors_mm", serialize_with = "units::opt_mm_seq")]
    pub errors: Vec<Option<f64>>,
    /// The robot file's path.
    pub robot_file: Option<String>,
    /// What the robot file holds, in words.
    pub robot_file_holds: Option<String>,
    /// The explicit TCP-residual refit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub explicit: Option<ExplicitRefit>,
    /// The robot file.
    #[serde(skip)]
    pub file: Option<OutputFile>,
    /// The tracker frame of the robot-frame conversion.
    #[serde(skip)]
    pub frame: Option<TrackerFrame>,
}

impl ModelResult {
    pub(super) fn new(
        key: &'static str,
        fit: ModelCalibration,
        explicit: Option<ExplicitCalibration>,
        cal: &[Measurement],
        val: &[Measurement],
        nominal: &ChainModel,
        names: &Names<'_>,
    ) -> Result<Self, CalibrateError> {
        let validation = validate(&fit.model, val);
        let explicit = explicit.map(|ex| ExplicitRefit::new(ex, val));
        let mut frame = None;
        let mut file = None;
        let mut holds = None;
        if let Some(path) = names.model(key) {
            let (chosen, what) = match &explicit {
                Some(ex) => (&ex.model, "the explicit TCP-residual refit"),
                None => (&fit.model, "the closure-residual calibration"),
            };
            let (written, frame_words) = match names.request.options.frame {
                Frame::Robot => {
                    let (m, tf) = to_robot_frame(chosen, &fit.report.outliers, cal, nominal)?;
                    frame = Some(tf);
                    (m, "robot frame")
                }
                Frame::Tracker => (chosen.clone(), "tracker frame"),
            };
            let name = format!("{}-calibrated-{key}", names.nominal().params().name);
            let contents = written.to_robot(names.nominal(), &name)?.to_toml_string();
            Robot::from_toml_str(&contents).map_err(CalibrateError::Reload)?;
            let model_name = if key == "parallel" {
                "parallel"
            } else {
                "non-parallel"
            };
            holds = Some(format!("{what} of the {model_name} model, {frame_words}"));
            file = Some(OutputFile { path, contents });
        }
        Ok(Self {
            key,
            converged: fit.report.converged(),
            fit,
            errors: validation.errors.clone(),
            validation,
            robot_file: file.as_ref().map(|f| f.path.clone()),
            robot_file_holds: holds,
            explicit,
            file,
            frame,
        })
    }
}

impl ModelResult {
    /// The model the robot file holds (the explicit refit with `explicit`), as a robot in the
    /// tracker (measurement) frame named `<nominal>-calibrated-<key>`, whether or not a robot
    /// file was asked for.
    ///
    /// # Errors
    /// [`ModelError`] when the calibrated model is not a valid robot.
    pub fn tracker_robot(&self, nominal: &Robot) -> Result<Robot, ModelError> {
        let model = self.explicit.as_ref().map_or(&self.fit.model, |e| &e.model);
        model.to_robot(
            nominal,
            &format!("{}-calibrated-{}", nominal.params().name, self.key),
        )
    }
}

/// The explicit TCP-residual refit of a per-chain model and its validation.
#[derive(Clone, Debug, Serialize)]
pub struct ExplicitRefit {
    /// The refitted model (`chains`).
    #[serde(rename = "chains", serialize_with = "chains_of")]
    pub model: ChainModel,
    /// RMS TCP residual on the calibration poses, m.
    #[serde(rename = "rms_tcp_mm", serialize_with = "units::mm")]
    pub rms_tcp: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Whether it converged.
    pub converged: bool,
    /// The joint fit's identifiability (residuals in m).
    #[serde(serialize_with = "tcp_identifiability")]
    pub identifiability: Identifiability,
    /// The validation of the refit (statistics in mm).
    #[serde(serialize_with = "stats_of")]
    pub validation: Validation,
}

impl ExplicitRefit {
    fn new(ex: ExplicitCalibration, val: &[Measurement]) -> Self {
        Self {
            validation: validate(&ex.model, val),
            converged: ex.termination.converged(),
            model: ex.model,
            rms_tcp: ex.rms_tcp,
            iterations: ex.iterations,
            termination: ex.termination,
            identifiability: ex.identifiability,
        }
    }
}

/// The general model's calibration, validation and robot file.
#[derive(Clone, Debug, Serialize)]
pub struct GeneralResult {
    /// The calibration (`parameters`).
    #[serde(rename = "parameters", serialize_with = "general_parameters")]
    pub calibration: GeneralCalibration,
    /// Whether the fit converged.
    pub converged: bool,
    /// The validation (`validation`: statistics in mm).
    #[serde(serialize_with = "stats_of")]
    pub validation: Validation,
    /// The validation errors, m.
    #[serde(rename = "errors_mm", serialize_with = "units::opt_mm_seq")]
    pub errors: Vec<Option<f64>>,
    /// The robot file's path.
    pub robot_file: Option<String>,
    /// What the robot file holds, in words.
    pub robot_file_holds: Option<String>,
    /// The robot file.
    #[serde(skip)]
    pub file: Option<OutputFile>,
    /// The tracker frame of the robot-frame conversion.
    #[serde(skip)]
    pub frame: Option<TrackerFrame>,
    /// The adequacy test of the straight-track fit against the stated σ (`--tcp-sigma`).
    pub adequacy: Adequacy,
    /// The track maps, when `--track-maps` asked for them.
    pub track_maps: Option<TrackMapsResult>,
}

/// The track maps of a general calibration (`--track-maps`).
#[derive(Clone, Debug, Serialize)]
pub struct TrackMapsResult {
    /// Knots per map.
    pub knots: usize,
    /// Why the maps were or were not fitted, in words.
    pub decision: String,
    /// The fitted maps (`None`: not fitted, the straight fit stands).
    pub fitted: Option<TrackMapFit>,
}

impl GeneralResult {
    pub(super) fn new(
        g: GeneralCalibration,
        adequacy: Adequacy,
        track_maps: Option<TrackMapsResult>,
        cal: &[Measurement],
        val: &[Measurement],
        names: &Names<'_>,
    ) -> Result<Self, CalibrateError> {
        let validation = validate_robot(&g.robot, val);
        let nominal = names.nominal();
        let mut frame = None;
        let mut file = None;
        let mut holds = None;
        if let Some(path) = names.model("general") {
            let (robot, frame_words) = match names.request.options.frame {
                Frame::Robot => {
                    let (r, tf) = general_to_robot_frame(&g, cal, nominal)?;
                    frame = Some(tf);
                    (r, "robot frame")
                }
                Frame::Tracker => (g.robot.clone(), "tracker frame"),
            };
            let mut p = robot.params().clone();
            p.name = format!("{}-calibrated-general", nominal.params().name);
            let mapped = track_maps.as_ref().is_some_and(|m| m.fitted.is_some());
            p.description = format!(
                "general-model calibration (69 parameters{}) of `{}` from {} poses of {}",
                if mapped { " and track error maps" } else { "" },
                nominal.params().name,
                g.report.measurements,
                names.request.data
            );
            let contents = Robot::new(p)?.to_toml_string();
            Robot::from_toml_str(&contents).map_err(CalibrateError::Reload)?;
            holds = Some(format!("the general-model calibration, {frame_words}"));
            file = Some(OutputFile { path, contents });
        }
        Ok(Self {
            converged: g.report.converged(),
            calibration: g,
            errors: validation.errors.clone(),
            validation,
            robot_file: file.as_ref().map(|f| f.path.clone()),
            robot_file_holds: holds,
            file,
            frame,
            adequacy,
            track_maps,
        })
    }
}

impl GeneralResult {
    /// The calibrated robot in the tracker (measurement) frame, named
    /// `<nominal>-calibrated-general`.
    ///
    /// # Errors
    /// [`ModelError`] when the calibrated robot is not a valid robot.
    pub fn tracker_robot(&self, nominal: &Robot) -> Result<Robot, ModelError> {
        let mut p = self.calibration.robot.params().clone();
        p.name = format!("{}-calibrated-general", nominal.params().name);
        Robot::new(p)
    }
}
