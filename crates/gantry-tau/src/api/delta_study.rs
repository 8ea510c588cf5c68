//! `gantry-tau delta-study`: the bed-probe calibration of a linear delta against printer
//! firmware (`docs/delta.md`): a synthetic printer with tower lean, per-rod lengths, endstop and
//! tower errors; bed heights and gauge-block heights; the effector's error over the build volume
//! of the nominal model, of Klipper's `DELTA_CALIBRATE`, of ours on the bed heights alone and on
//! the whole session, and of ours exported to the firmware's parameters; what the bed and the
//! blocks determine; the exported Klipper and RRF configuration.

use serde::{Deserialize, Serialize};

use super::OutputFile;
use super::failure::{Failure, OrFail};
use crate::calibration::delta::study::{
    self, BedPlan, DeltaErrors, KlipperInputs, KlipperResults, LeanSigmas, StudyRow,
};
use crate::calibration::delta::{DeltaError, FirmwareFit, klipper_config, rrf_config};
use crate::calibration::instruments::probe_csv;
use crate::robot::Robot;

/// Klipper's inputs of the default study (written by `examples/delta_klipper_inputs.rs`).
pub const DEFAULT_KLIPPER_INPUTS: &str = include_str!("../../tests/data/delta_klipper_inputs.json");
/// Klipper's results on them (written by `tools/klipper_delta.py`).
pub const DEFAULT_KLIPPER_RESULTS: &str =
    include_str!("../../tests/data/delta_klipper_results.json");

/// Options of `delta-study`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeltaStudyOptions {
    /// The true printer's errors.
    pub errors: DeltaErrors,
    /// The probe session.
    pub plan: BedPlan,
    /// Write Klipper's inputs (for `tools/klipper_delta.py`) to this file.
    pub klipper_inputs_out: Option<String>,
    /// Write the whole probe session (bed and blocks) as a probe file (m, as
    /// `calibrate-instruments --probe` reads it) to this file.
    pub probe_out: Option<String>,
    /// Write the true printer's robot file to this file.
    pub true_robot_out: Option<String>,
}

/// `delta-study`: the nominal robot, the options, and Klipper's results if the front-end read
/// a file of them (`None`: the embedded results when the study is the default one).
#[derive(Debug, Clone)]
pub struct DeltaStudyRequest {
    /// The nominal delta.
    pub robot: Robot,
    /// Options.
    pub options: DeltaStudyOptions,
    /// Klipper's results on this study's inputs.
    pub klipper: Option<KlipperResults>,
}

/// The result of `delta-study`.
#[derive(Debug, Clone, Serialize)]
pub struct DeltaStudy {
    /// The nominal robot's name.
    pub robot: String,
    /// The comparison, one row per method.
    pub rows: Vec<StudyRow>,
    /// Our whole-session error over Klipper's (bed heights), when Klipper's rows are there.
    pub ours_over_klipper: Option<f64>,
    /// The Klipper version that produced its rows (`null`: no Klipper rows).
    pub klipper_version: Option<String>,
    /// Why there are no Klipper rows (`null`: there are).
    pub klipper_note: Option<String>,
    /// Grid points of the evaluation.
    pub grid_points: usize,
    /// Bed and block contacts.
    pub contacts: [usize; 2],
    /// What the bed alone and the whole session determine of the towers' lean.
    pub lean: LeanSigmas,
    /// Our whole-session calibration projected onto the firmware's parameters.
    pub export: FirmwareFit,
    /// That projection as Klipper configuration.
    #[serde(skip)]
    pub klipper_config: String,
    /// And as RepRapFirmware M665/M666 lines.
    #[serde(skip)]
    pub rrf_config: String,
    /// The files asked for: Klipper's inputs, the probe session, the true robot.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// `delta-study`.
///
/// # Errors
/// Invalid options, a robot that is not a delta, a calibration or fit that fails.
pub fn delta_study(request: &DeltaStudyRequest) -> Result<DeltaStudy, Failure> {
    let o = &request.options;
    let data = study::generate(&request.robot, &o.errors, &o.plan).map_err(|e| match e {
        DeltaError::InvalidOption { .. } => Failure::Usage(e.to_string()),
        e => Failure::library(e),
    })?;
    let (klipper, klipper_note) = match &request.klipper {
        Some(k) => (Some(k.clone()), None),
        None => {
            let inputs: KlipperInputs =
                serde_json::from_str(DEFAULT_KLIPPER_INPUTS).or_fail_with(|| "embedded inputs")?;
            if study::same_inputs(&inputs, &data.klipper) {
                let results: KlipperResults = serde_json::from_str(DEFAULT_KLIPPER_RESULTS)
                    .or_fail_with(|| "embedded results")?;
                (Some(results), None)
            } else {
                (
                    None,
                    Some(
                        "this study is not the default one, so the embedded Klipper results do \
                         not apply: write Klipper's inputs (--klipper-inputs-out), run \
                         tools/klipper_delta.py on them and pass its output (--klipper-results)"
                            .to_owned(),
                    ),
                )
            }
        }
    };
    let report = study::compare(&data, klipper.as_ref()).or_fail()?;
    let lean = study::lean_sigmas(&data, &request.robot).or_fail()?;
    let ours_over_klipper = report
        .relative(study::KLIPPER_BED)
        .zip(report.relative(study::OURS_WHOLE))
        .map(|(k, ours)| ours / k);
    let name = format!("{}-calibrated", request.robot.params().name);
    let mut files = Vec::new();
    if let Some(path) = &o.probe_out {
        files.push(OutputFile {
            path: path.clone(),
            contents: probe_csv(&data.whole),
        });
    }
    if let Some(path) = &o.true_robot_out {
        files.push(OutputFile {
            path: path.clone(),
            contents: data.truth.to_toml_string(),
        });
    }
    if let Some(path) = &o.klipper_inputs_out {
        files.push(OutputFile {
            path: path.clone(),
            contents: serde_json::to_string_pretty(&data.klipper).or_fail()? + "\n",
        });
    }
    Ok(DeltaStudy {
        robot: request.robot.params().name.clone(),
        rows: report.rows,
        ours_over_klipper,
        klipper_version: klipper.map(|k| k.klipper_version),
        klipper_note,
        grid_points: report.grid_points,
        contacts: report.contacts,
        lean,
        klipper_config: klipper_config(&report.export, &name),
        rrf_config: rrf_config(&report.export, &name),
        export: report.export,
        files,
    })
}
