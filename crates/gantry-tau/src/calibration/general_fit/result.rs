//! The result of the general fit ([`GeneralCalibration`], [`GeneralReport`]), its text table, and
//! its errors ([`GeneralCalibrationError`], [`GeneralGuardFailure`]).

use serde::Serialize;
use thiserror::Error;

use crate::calibration::data::Measurement;
use crate::calibration::general_identify::{Combination, GeneralIdentifiability, Status};
use crate::calibration::general_params::{GeneralParams, ParamGroup, group};
use crate::calibration::guard::GuardCheck;
use crate::calibration::lm::Termination;
use crate::calibration::per_chain::{CalibrationError, ModelCalibration};
use crate::calibration::robust::OutlierReport;
use crate::error::ModelError;
use crate::robot::Robot;

use super::options::GeneralFitMode;

/// A failed check of the general model's guard.
#[derive(Clone, Debug, PartialEq, Error, Serialize)]
#[error(
    "the general model is not identifiable from these poses: {parameter}: {what} {value:.3e} exceeds the limit {limit:.3e}; {hint}",
    what = match check {
        GuardCheck::Conditioning => "condition number",
        GuardCheck::Precision => "σ",
        GuardCheck::Plausibility => "change from the start",
    }
)]
pub struct GeneralGuardFailure {
    /// The check.
    pub check: GuardCheck,
    /// The parameter (`L4`, `yaw2`, …), `TCP` for the precision or `subspace` for the
    /// conditioning.
    pub parameter: String,
    /// Its value (condition number; σ in m; change in m, degrees or relative scale).
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// What in the poses explains it.
    pub hint: String,
}

/// Why a general calibration could not be run or cannot be trusted.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeneralCalibrationError {
    /// The non-parallel calibration that starts it failed, or the result is not a valid robot.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// The general model cannot be evaluated at a pose of the start.
    #[error("the general model cannot be evaluated at the start: pose {}: {reason}", .index + 1)]
    Start {
        /// 0-based index into the poses used.
        index: usize,
        /// Why.
        reason: String,
    },
    /// The guard failed.
    #[error(transparent)]
    NotIdentifiable(Box<GeneralGuardFailure>),
    /// The measured orientations differ from the start model's by a constant rotation larger
    /// than [`super::MOUNT_LIMIT_RAD`] while the probe's mounting is taken as known.
    #[error(
        "the measured orientations differ from the model's by a constant rotation of {angle_deg:.2}° about ({:.3}, {:.3}, {:.3}): a 6-DOF probe mounted turned on the plate; estimate its mounting (orientation_mount = \"estimated\", CLI --orientation-mount estimated) or leave the orientations out (--no-orientation)",
        axis[0], axis[1], axis[2]
    )]
    MountedProbe {
        /// The offset's angle, degrees.
        angle_deg: f64,
        /// Its axis (unit, measurement frame).
        axis: [f64; 3],
    },
}

impl From<ModelError> for GeneralCalibrationError {
    fn from(e: ModelError) -> Self {
        Self::Calibration(CalibrationError::Model(e))
    }
}

/// The report of a general calibration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralReport {
    /// Poses used (after the blunders are left out).
    pub measurements: usize,
    /// Of them, poses whose orientation was used.
    pub orientation_measurements: usize,
    /// The mode.
    pub mode: GeneralFitMode,
    /// Cost of the measurement residuals at the start (the non-parallel calibration), m².
    pub initial_cost: f64,
    /// Cost of the measurement residuals at the solution, m² (prior rows not counted).
    pub cost: f64,
    /// RMS TCP residual per pose, $\sqrt{\sum_k w_k|y_k - x_k|^2/N}$, m.
    pub rms_tcp: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
    /// The identifiable combinations at the solution (with the measurements used).
    pub identifiability: GeneralIdentifiability,
    /// With orientations: the identifiability from the TCP positions alone.
    pub position_only: Option<GeneralIdentifiability>,
    /// With orientations: the structured combinations (gauges and splits) invisible to the
    /// positions that the orientations see (identified, or partly: together with others).
    pub gained_with_orientation: Vec<Combination>,
    /// Per parameter (order of [`crate::calibration::general_params::names`]): its σ when it is
    /// identifiable by itself, else `f64::INFINITY`.
    pub std_dev: Vec<f64>,
    /// Largest σ of the predicted TCP over the poses used, m.
    pub max_tcp_sigma_m: f64,
    /// The blunders, as the non-parallel calibration found them.
    pub outliers: OutlierReport,
    /// Failed checks of the guard (empty when it passed, or listed when it is not enforced).
    pub guard: Vec<GeneralGuardFailure>,
    /// The probe's mounting rotation, when it was estimated
    /// ([`super::OrientationMount::Estimated`] with orientations in the data).
    pub orientation_mount: Option<MountReport>,
}

/// The estimated mounting rotation $M$ of a 6-DOF probe on the plate ($R_{probe} = R_{plate}M$).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MountReport {
    /// $M$ as a rotation vector (axis × angle), rad.
    pub rotation_vector_rad: [f64; 3],
    /// Its angle, degrees.
    pub angle_deg: f64,
}

impl MountReport {
    /// The report of the rotation `m`.
    #[must_use]
    pub fn of(m: &crate::math::Rot3) -> Self {
        let v = crate::math::log_so3(m);
        Self {
            rotation_vector_rad: [v.x, v.y, v.z],
            angle_deg: v.norm().to_degrees(),
        }
    }
    /// $M$.
    #[must_use]
    pub fn rotation(&self) -> crate::math::Rot3 {
        crate::math::exp_so3(&crate::math::Vec3::from(self.rotation_vector_rad))
    }
}

impl GeneralReport {
    /// `true` when the solver converged.
    #[must_use]
    pub fn converged(&self) -> bool {
        self.termination.converged()
    }
}

/// A calibrated general model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralCalibration {
    /// The calibrated robot in the measurement frame (a robot file every command loads;
    /// encoder zeros folded into the track origins).
    #[serde(skip)]
    pub robot: Robot,
    /// $\theta$ at the solution: robot-frame geometry and the tracker frame.
    pub params: GeneralParams,
    /// $\theta_0$: the start (the non-parallel calibration in the robot frame).
    pub start_params: GeneralParams,
    /// The non-parallel calibration the fit started from.
    pub start: ModelCalibration,
    /// The report.
    pub report: GeneralReport,
}

impl GeneralCalibration {
    /// `data` with its orientations re-expressed as the plate's,
    /// $\log(R_{measured} M^T)$ with the estimated mounting $M$
    /// ([`GeneralReport::orientation_mount`]); `data` as it is when the mounting was known.
    /// The fits that follow this one (track maps, instruments) hold the mounting there.
    #[must_use]
    pub fn plate_orientations(&self, data: &[Measurement]) -> Vec<Measurement> {
        let Some(mount) = self.report.orientation_mount.map(|m| m.rotation()) else {
            return data.to_vec();
        };
        data.iter()
            .map(|m| Measurement {
                orientation: m
                    .orientation
                    .map(|o| crate::math::log_so3(&(crate::math::exp_so3(&o) * mount.inverse()))),
                ..*m
            })
            .collect()
    }
    /// The result as text: the fit, the identifiable combinations in words with their σ's, what
    /// orientations add, the σ of each parameter identifiable by itself, the guard's failures.
    #[must_use]
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let r = &self.report;
        let mut s = String::new();
        let fit = match r.mode {
            GeneralFitMode::Prior { factor } => {
                format!("all parameters, the prior σ's (× {factor}) as regularisation")
            }
            GeneralFitMode::Subspace => "in the identifiable subspace".to_owned(),
        };
        let _ = writeln!(
            s,
            "general model (69 parameters: per link L, e, b; per track origin, yaw, elevation, \
             scale, encoder zero; the tracker frame), fit {fit}; {} measurements ({} with \
             orientation)",
            r.measurements, r.orientation_measurements
        );
        let _ = writeln!(
            s,
            "rms TCP residual {:.4} mm (start {:.4} mm), {} iterations, {}; largest TCP σ {:.4} mm",
            r.rms_tcp * 1e3,
            (r.initial_cost / r.measurements.max(1) as f64).sqrt() * 1e3,
            r.iterations,
            r.termination,
            r.max_tcp_sigma_m * 1e3
        );
        if let Some(m) = &r.orientation_mount {
            let [x, y, z] = m.rotation_vector_rad;
            let axis = crate::math::Vec3::new(x, y, z)
                .try_normalize(0.0)
                .unwrap_or_else(crate::math::Vec3::z);
            let _ = writeln!(
                s,
                "6-DOF probe mounting estimated: {:.3}° about ({:.3}, {:.3}, {:.3}) (it includes \
                 the plate's own constant rotation, which the orientations cannot tell from it)",
                m.angle_deg, axis.x, axis.y, axis.z
            );
        }
        s.push_str(&r.identifiability.text());
        if let Some(p) = &r.position_only {
            let _ = writeln!(
                s,
                "with orientations: {} identifiable combinations, {} from the positions alone; \
                 the orientations also see:",
                r.identifiability.rank, p.rank
            );
            for c in &r.gained_with_orientation {
                let how = if c.status == Status::Identifiable {
                    "identified"
                } else {
                    "partly (together with other invisible ones)"
                };
                let _ = writeln!(s, "  {} — {how}", c.words);
            }
        }
        let _ = writeln!(s, "parameters identifiable by themselves (value, σ):");
        let names = crate::calibration::general_params::names();
        for (j, sd) in r.std_dev.iter().enumerate() {
            if sd.is_finite() {
                let v = self.params.values()[j];
                let (unit, scale) = match group(j) {
                    ParamGroup::TrackAngle | ParamGroup::FrameRotation => ("µrad", 1e6),
                    ParamGroup::TrackScale => ("ppm", 1e6),
                    _ => ("µm", 1e6),
                };
                let _ = writeln!(
                    s,
                    "  {:<8} {v:>14.9}  σ = {:.3} {unit}",
                    names[j],
                    sd * scale
                );
            }
        }
        for g in &r.guard {
            let _ = writeln!(s, "guard: {g}");
        }
        s
    }
}
