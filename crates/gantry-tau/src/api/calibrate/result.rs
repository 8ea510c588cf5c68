//! The result of a calibration study (its serialisation is `calibrate --json`, `docs/json.md`:
//! lengths in mm where the key says so): the study, its outliers, the tracker frame, the noise
//! floor, and the names of its robot files.

use std::path::Path;

use serde::{Serialize, Serializer};

use super::models::{GeneralResult, ModelResult};
use super::{CalibrateRequest, Halves};
use crate::api::{OutputFile, units};
use crate::calibration::floor::{FloorStats, NoiseFloor};
use crate::calibration::{Outlier, OutlierPolicy, OutlierReport, TrackerFrame};
use crate::robot::Robot;

/// The names of the robot files of one study.
pub(super) struct Names<'a> {
    pub(super) request: &'a CalibrateRequest,
    several: bool,
}

impl<'a> Names<'a> {
    pub(super) fn new(request: &'a CalibrateRequest, several: bool) -> Self {
        Self { request, several }
    }

    /// `<stem>-<suffix>.toml` beside the output file (`calibrated` without a stem).
    fn beside(out: &str, suffix: &str) -> String {
        let out = Path::new(out);
        let stem = out.file_stem().map_or_else(
            || "calibrated".to_owned(),
            |s| s.to_string_lossy().into_owned(),
        );
        out.with_file_name(format!("{stem}-{suffix}.toml"))
            .display()
            .to_string()
    }

    /// The robot file of model `key`: the output itself with one model, else beside it.
    pub(super) fn model(&self, key: &str) -> Option<String> {
        let out = self.request.out.as_deref()?;
        Some(if self.several {
            Self::beside(out, key)
        } else {
            out.to_owned()
        })
    }

    fn tracker(&self) -> Option<String> {
        self.request
            .out
            .as_deref()
            .map(|out| Self::beside(out, "tracker"))
    }

    pub(super) fn nominal(&self) -> &Robot {
        &self.request.nominal
    }
}

/// A calibration study's result: every fit with its validation, the outliers of both halves,
/// the refits, the tracker frame, the noise floor and the robot files.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// The nominal robot's name.
    pub robot: String,
    /// The models calibrated, in the order of the text output (`nonparallel`, `parallel`,
    /// `general`).
    pub models: Vec<&'static str>,
    /// What the measurements are called (the request's `data`).
    pub data: String,
    /// Calibration poses (the split's first half, blunders included).
    pub calibration_poses: usize,
    /// Validation poses used (the split's second half without its blunders).
    pub validation_poses: usize,
    /// The split rule as given.
    pub split: String,
    /// The blunders of both halves.
    pub outliers: OutlierSummary,
    /// The parallel model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parallel: Option<ModelResult>,
    /// The non-parallel model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonparallel: Option<ModelResult>,
    /// The general model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub general: Option<GeneralResult>,
    /// The registered tracker frame and its file (robot files in the robot frame).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracker_frame: Option<TrackerFrameFile>,
    /// The Monte Carlo noise floor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<NoiseFloorResult>,
}

impl Calibration {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        request: &CalibrateRequest,
        halves: &Halves,
        models: Vec<ModelResult>,
        general: Option<GeneralResult>,
        val_outliers: Vec<Outlier>,
        validation_poses: usize,
        noise_floor: Option<NoiseFloor>,
        names: &Names<'_>,
    ) -> Self {
        let mut keys: Vec<&'static str> = models.iter().map(|m| m.key).collect();
        if general.is_some() {
            keys.push("general");
        }
        // The last frame conversion's frame (the general model's when there is one).
        let frame = models
            .iter()
            .filter_map(|m| m.frame)
            .chain(general.as_ref().and_then(|g| g.frame))
            .next_back();
        let tracker_frame = names
            .tracker()
            .zip(frame)
            .map(|(file, frame)| TrackerFrameFile::new(file, frame));
        let cal_outliers = models
            .first()
            .map(|m| m.fit.report.outliers.clone())
            .or_else(|| {
                general
                    .as_ref()
                    .map(|g| g.calibration.report.outliers.clone())
            })
            .expect("one model at least");
        let outliers = OutlierSummary::new(
            request.options.policy(),
            cal_outliers,
            &val_outliers,
            halves,
        );
        let mut parallel = None;
        let mut nonparallel = None;
        for m in models {
            if m.key == "parallel" {
                parallel = Some(m);
            } else {
                nonparallel = Some(m);
            }
        }
        Self {
            robot: request.nominal.params().name.clone(),
            models: keys,
            data: request.data.clone(),
            calibration_poses: halves.cal.len(),
            validation_poses,
            split: request.options.split.clone(),
            outliers,
            parallel,
            nonparallel,
            general,
            tracker_frame,
            noise_floor: noise_floor.map(NoiseFloorResult),
        }
    }

    /// The per-chain models in the order of `models`.
    #[must_use]
    pub fn per_chain(&self) -> Vec<&ModelResult> {
        self.models
            .iter()
            .filter_map(|k| match *k {
                "parallel" => self.parallel.as_ref(),
                "nonparallel" => self.nonparallel.as_ref(),
                _ => None,
            })
            .collect()
    }

    /// The robot files of the models by model key, in the order of `models`.
    #[must_use]
    pub fn robot_files(&self) -> Vec<(&'static str, &OutputFile)> {
        let mut files: Vec<(&'static str, &OutputFile)> = self
            .per_chain()
            .into_iter()
            .filter_map(|m| m.file.as_ref().map(|f| (m.key, f)))
            .collect();
        if let Some(f) = self.general.as_ref().and_then(|g| g.file.as_ref()) {
            files.push(("general", f));
        }
        files
    }

    /// Every file to write, as one set: the robot files, then the tracker frame's.
    #[must_use]
    pub fn files(&self) -> Vec<&OutputFile> {
        self.robot_files()
            .into_iter()
            .map(|(_, f)| f)
            .chain(self.tracker_frame.as_ref().map(|t| &t.output))
            .collect()
    }
}

/// The blunders of both halves, by the calibration's rule.
#[derive(Clone, Debug, Serialize)]
pub struct OutlierSummary {
    /// The policy.
    pub policy: OutlierPolicy,
    /// The threshold, robust σ's.
    #[serde(rename = "threshold_sigma")]
    pub threshold: f64,
    /// σ̂ of the calibration's residuals, m.
    #[serde(rename = "robust_sigma_mm", serialize_with = "units::opt_mm")]
    pub robust_sigma: Option<f64>,
    /// The limit beyond which a pose is a blunder, m.
    #[serde(rename = "limit_mm", serialize_with = "units::opt_mm")]
    pub limit: Option<f64>,
    /// Whether the limit is the misfit's (too many poses beyond the threshold).
    pub systematic: bool,
    /// The blunders, calibration half first.
    pub rows: Vec<OutlierRow>,
    /// The calibration's outlier report (of the first model).
    #[serde(skip)]
    pub report: OutlierReport,
}

impl OutlierSummary {
    fn new(
        policy: OutlierPolicy,
        report: OutlierReport,
        val_outliers: &[Outlier],
        halves: &Halves,
    ) -> Self {
        let rows = |list: &[Outlier], rows: &[usize], set: &'static str| {
            list.iter()
                .map(|o| OutlierRow {
                    row: rows[o.index] + 1,
                    set,
                    residual: o.residual_m,
                    standardized: o.standardized,
                })
                .collect::<Vec<_>>()
        };
        let mut all = rows(&report.outliers, &halves.cal_rows, "calibration");
        all.extend(rows(val_outliers, &halves.val_rows, "validation"));
        Self {
            policy,
            threshold: report.options.threshold,
            robust_sigma: report.robust_sigma_m,
            limit: report.limit_m,
            systematic: report.systematic,
            rows: all,
            report,
        }
    }
}

/// One blunder.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct OutlierRow {
    /// The 1-based data row of the measurements.
    pub row: usize,
    /// `calibration` or `validation`.
    pub set: &'static str,
    /// Its residual, m (`None`: no forward kinematics).
    #[serde(rename = "residual_mm", serialize_with = "units::opt_mm")]
    pub residual: Option<f64>,
    /// The residual in robust σ's.
    pub standardized: Option<f64>,
}

/// The registered tracker frame and its file.
#[derive(Clone, Debug, Serialize)]
pub struct TrackerFrameFile {
    /// The file's path.
    pub file: String,
    /// Yaw, degrees.
    pub yaw_deg: f64,
    /// Elevation, degrees.
    pub elevation_deg: f64,
    /// Roll, degrees.
    pub roll_deg: f64,
    /// The robot origin in tracker coordinates, m.
    #[serde(serialize_with = "units::vec3")]
    pub translation_m: crate::math::Vec3,
    /// The frame.
    #[serde(skip)]
    pub frame: TrackerFrame,
    /// The file.
    #[serde(skip)]
    pub output: OutputFile,
}

impl TrackerFrameFile {
    fn new(file: String, frame: TrackerFrame) -> Self {
        let (yaw_deg, elevation_deg, roll_deg) = frame.angles_deg();
        Self {
            output: OutputFile {
                path: file.clone(),
                contents: frame.to_toml_string(),
            },
            file,
            yaw_deg,
            elevation_deg,
            roll_deg,
            translation_m: frame.translation,
            frame,
        }
    }
}

/// The Monte Carlo noise floor (`sigma_mm`, `trials`, `calibrated`, `truth` in mm,
/// `analytic_mean_mm`).
#[derive(Clone, Copy, Debug)]
pub struct NoiseFloorResult(pub NoiseFloor);

impl Serialize for NoiseFloorResult {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Mm {
            mean_mm: f64,
            median_mm: f64,
            p95_mm: f64,
            max_mm: f64,
        }
        #[derive(Serialize)]
        struct Floor {
            sigma_mm: f64,
            trials: usize,
            calibrated: Mm,
            truth: Mm,
            analytic_mean_mm: f64,
        }
        let mm = |f: &FloorStats| Mm {
            mean_mm: f.mean * 1e3,
            median_mm: f.median * 1e3,
            p95_mm: f.p95 * 1e3,
            max_mm: f.max * 1e3,
        };
        let f = &self.0;
        Floor {
            sigma_mm: f.options.sigma * 1e3,
            trials: f.options.trials,
            calibrated: mm(&f.calibrated),
            truth: mm(&f.truth),
            analytic_mean_mm: f.analytic_mean * 1e3,
        }
        .serialize(s)
    }
}
