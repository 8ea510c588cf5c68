//! The paper's experiments as one call: `gantry-tau reproduce`.
//!
//! 1. the calibration experiment of Sec. III-A on the nominal robot (Table I, Fig. 5), the
//!    general model calibrated on the same poses ([`calibration`]);
//! 2. a campaign on the control experiment's plant, the non-parallel model calibrated on it, the
//!    helix experiment with the paper's, the non-parallel and the general-model feedforward
//!    (Figs. 7 and 8, [`control`]);
//! 3. beyond the paper: the general model calibrated on a robot whose link clusters are not
//!    parallelograms ([`general`]);
//! 4. the dynamic identification (the paper's future work, [`identification`]).
//!
//! The result holds the JSON summary (its serialisation, `docs/json.md`), the files of the
//! report directory as [`OutputFile`]s (robot files, data, logs) and what
//! `gantry-tau-report` needs to write the Markdown report and draw the figures (fields not
//! serialised).

pub mod calibration;
pub mod control;
pub mod general;
pub mod identification;
pub mod planning;

use std::num::NonZeroUsize;

use serde::{Deserialize, Serialize};

use super::OutputFile;
use crate::robot::Robot;

pub use calibration::CalibrationSection;
pub use control::{ControlRun, ControlSection, RunOutcome};
pub use general::GeneralSection;
pub use identification::{BaseParameterRow, IdentificationSection};
pub use planning::PlanningSection;

/// The Markdown report's file name (in the report directory).
pub const REPORT_MD: &str = "report.md";

/// The HTML report's file name (in the report directory).
pub const REPORT_HTML: &str = "report.html";

/// Shortest helix run (`duration`), s.
pub const MIN_DURATION: f64 = 1e-3;

/// Longest helix run (`duration`), s.
pub const MAX_DURATION: f64 = 3600.0;

/// Default of `log_every`: every 20th control sample goes into a time-series CSV (50 Hz at the
/// default 1 kHz control rate).
pub const DEFAULT_LOG_EVERY: NonZeroUsize =
    NonZeroUsize::new(super::simulate::DEFAULT_LOG_EVERY).expect("20 > 0");

/// The options of `gantry-tau reproduce` (the CLI's names; the figures' size and the progress
/// display are the front-end's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReproduceOptions {
    /// Report directory, as the user named it (the result names its files under it).
    pub out: String,
    /// Seed of the synthetic robot errors and measurement noise.
    pub seed: u64,
    /// Nominal robot of the calibration experiment, as the user named it (file or sample name;
    /// the report quotes it).
    pub robot: String,
    /// The "true" robot of the control experiment, as the user named it.
    pub plant: String,
    /// Duration of the helix experiment, s ([`MIN_DURATION`]–[`MAX_DURATION`]).
    pub duration: f64,
    /// Every N-th control sample goes into the time-series CSVs (1: every sample); the
    /// figures and the tables use every sample.
    pub log_every: NonZeroUsize,
}

impl Default for ReproduceOptions {
    fn default() -> Self {
        Self {
            out: "gantry-tau-report".to_owned(),
            seed: 1,
            robot: crate::robot::samples::DEFAULT.to_owned(),
            plant: "sec2d-test".to_owned(),
            duration: 20.0,
            log_every: DEFAULT_LOG_EVERY,
        }
    }
}

impl ReproduceOptions {
    /// Checks the options' ranges (what [`reproduce`] checks first, for a front-end that
    /// checks before it touches anything).
    ///
    /// # Errors
    /// [`ReproduceError::OutOfRange`] for a duration outside [`MIN_DURATION`]–[`MAX_DURATION`]
    /// (or not finite).
    pub fn check(&self) -> Result<(), ReproduceError> {
        if self.duration.is_finite() && (MIN_DURATION..=MAX_DURATION).contains(&self.duration) {
            Ok(())
        } else {
            Err(ReproduceError::OutOfRange {
                option: "--duration",
                value: self.duration,
                min: MIN_DURATION,
                max: MAX_DURATION,
            })
        }
    }
}

/// A progress event of [`reproduce`]: what runs now, or how many steps ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress<'a> {
    /// The step that starts now, in words.
    Step(&'a str),
    /// This many steps ended (of [`PROGRESS_STEPS`], roughly).
    Advance(u64),
}

/// The number of steps a progress display should expect.
pub const PROGRESS_STEPS: u64 = 8;

/// The request: the options and the two robots, already loaded.
pub struct ReproduceRequest<'a> {
    /// The options.
    pub options: ReproduceOptions,
    /// The nominal robot of the calibration experiment (`options.robot`).
    pub nominal: Robot,
    /// The control experiment's plant (`options.plant`).
    pub plant: Robot,
    /// Called with each step's progress (none: silent).
    pub progress: Option<&'a dyn Fn(Progress<'_>)>,
}

impl ReproduceRequest<'_> {
    /// The request for `options` with the robots named there as embedded samples.
    ///
    /// # Errors
    /// [`ReproduceError::Step`] when a name is not a sample.
    pub fn from_samples(options: ReproduceOptions) -> Result<Self, ReproduceError> {
        let nominal = step(crate::robot::samples::load(&options.robot), None)?;
        let plant = step(crate::robot::samples::load(&options.plant), None)?;
        Ok(Self {
            options,
            nominal,
            plant,
            progress: None,
        })
    }

    fn report(&self, p: Progress<'_>) {
        if let Some(f) = self.progress {
            f(p);
        }
    }
}

/// Everything `reproduce` found. Its serialisation is the `--json` summary; the other fields
/// feed the report (`gantry_tau_report::reproduce`).
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// The nominal robot's name.
    pub robot: String,
    /// The plant's name.
    pub plant: String,
    /// Step 1: the calibration experiment.
    pub calibration: CalibrationSection,
    /// Step 2: the control experiments.
    pub control: ControlSection,
    /// Step 3: the general model's calibration.
    pub general_calibration: GeneralSection,
    /// The dynamic identification.
    pub dynamic_identification: IdentificationSection,
    /// The helix as fast as the drives allow, planned with the nominal and the identified model.
    pub planning: PlanningSection,
    /// The Markdown report's path (`options.out`/[`REPORT_MD`]).
    pub report_md: String,
    /// The HTML report's path (`options.out`/[`REPORT_HTML`]).
    pub report_html: String,
    /// Wall-clock time of the run, s (a front-end may set it to its own, longer span).
    pub elapsed_s: f64,
    /// The options it ran with.
    #[serde(skip)]
    pub options: ReproduceOptions,
    /// The data files of the report directory (paths relative to it): robot files,
    /// measurements, calibration reports, time series. The report and the figures are
    /// `gantry_tau_report::reproduce`'s.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// What ran before every control run stopped: the calibration, the control runs (their logs
/// and the paper's run's for Figs. 7–8) and the files of both.
#[derive(Debug, Clone)]
pub struct Partial {
    /// Step 1: the calibration experiment.
    pub calibration: CalibrationSection,
    /// Step 2: the control experiments, every one stopped.
    pub control: ControlSection,
    /// The data files of both steps (paths relative to the report directory).
    pub files: Vec<OutputFile>,
}

/// Why `reproduce` has no result.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// An option out of its range.
    #[error("{option} must be in [{min}, {max}] (got {value})")]
    OutOfRange {
        /// The option, as the CLI spells it (`--duration`).
        option: &'static str,
        /// The value given.
        value: f64,
        /// The smallest value allowed.
        min: f64,
        /// The largest value allowed.
        max: f64,
    },
    /// Every control run stopped (diverged or failed): there is no report; what ran before
    /// is in `partial` (a front-end writes its files, which show why).
    #[error("every control run stopped (the first: {first})")]
    EveryRunStopped {
        /// Why the first run stopped.
        first: String,
        /// The sections that ran and their files.
        partial: Box<Partial>,
    },
    /// A step of the pipeline failed; `source` is the library's error.
    #[error("{}", step_message(*.context, .source.as_ref()))]
    Step {
        /// What was being done (none: the source's message says it).
        context: Option<&'static str>,
        /// The library's error.
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
}

/// The message of a [`ReproduceError::Step`]: its context, or its source's message.
fn step_message(context: Option<&str>, source: &dyn std::error::Error) -> String {
    context.map_or_else(|| source.to_string(), str::to_owned)
}

/// `r` with its error as a [`ReproduceError::Step`] in `context`.
pub(crate) fn step<T, E>(
    r: Result<T, E>,
    context: Option<&'static str>,
) -> Result<T, ReproduceError>
where
    E: std::error::Error + Send + Sync + 'static,
{
    r.map_err(|e| ReproduceError::Step {
        context,
        source: Box::new(e),
    })
}

/// Runs the paper's experiments (and the sections beyond it) with `request.options`.
///
/// # Errors
/// [`ReproduceError::OutOfRange`] for a duration outside
/// [`MIN_DURATION`]–[`MAX_DURATION`]; [`ReproduceError::EveryRunStopped`] when no control run
/// completed; [`ReproduceError::Step`] with the library's error of the step that failed.
pub fn reproduce(request: &ReproduceRequest<'_>) -> Result<Reproduction, ReproduceError> {
    let start = std::time::Instant::now();
    let options = &request.options;
    options.check()?;
    let mut files = Vec::new();
    request.report(Progress::Step("calibration campaign on the LTH prototype"));
    let cal = calibration::run(&request.nominal, options.seed, &mut files, |n| {
        request.report(Progress::Advance(n));
    })?;
    request.report(Progress::Step("calibration on the Sec. II-D test robot"));
    let ctl = control::run(request, &mut files)?;
    if ctl
        .runs
        .iter()
        .all(|r| matches!(r.outcome, RunOutcome::Stopped(_)))
    {
        return Err(every_run_stopped(cal, ctl, files));
    }
    request.report(Progress::Step(
        "general-model calibration (beyond the paper)",
    ));
    let general = general::run(&request.nominal, options.seed, &mut files)?;
    let (ident, identified, plant) = identification::run(request, &mut files)?;
    request.report(Progress::Step(
        "time-optimal helix: nominal and identified plans",
    ));
    let planning = planning::run(&request.plant, &identified, &plant)?;
    request.report(Progress::Step("writing the report"));
    let out = std::path::Path::new(&options.out);
    Ok(Reproduction {
        robot: request.nominal.params().name.clone(),
        plant: request.plant.params().name.clone(),
        calibration: cal,
        control: ctl,
        general_calibration: general,
        dynamic_identification: ident,
        planning,
        report_md: out.join(REPORT_MD).display().to_string(),
        report_html: out.join(REPORT_HTML).display().to_string(),
        elapsed_s: start.elapsed().as_secs_f64(),
        options: options.clone(),
        files,
    })
}

/// [`ReproduceError::EveryRunStopped`] with the first run's reason and what ran.
fn every_run_stopped(
    calibration: CalibrationSection,
    control: ControlSection,
    files: Vec<OutputFile>,
) -> ReproduceError {
    let first = control.runs.first().map_or_else(
        || "-".to_owned(),
        |r| match &r.outcome {
            RunOutcome::Stopped(why) => why.clone(),
            RunOutcome::Summary(_) => "-".to_owned(),
        },
    );
    ReproduceError::EveryRunStopped {
        first,
        partial: Box::new(Partial {
            calibration,
            control,
            files,
        }),
    }
}

/// `path` (relative to the report directory) with `contents`, appended to `files`.
fn push(files: &mut Vec<OutputFile>, path: impl Into<String>, contents: impl Into<String>) {
    files.push(OutputFile {
        path: path.into(),
        contents: contents.into(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_default_to_the_cli_and_refuse_unknown_names() {
        let o: ReproduceOptions = serde_json::from_str(r#"{"seed": 3}"#).expect("options");
        assert_eq!(
            o,
            ReproduceOptions {
                seed: 3,
                ..ReproduceOptions::default()
            }
        );
        assert_eq!(o.duration, 20.0);
        assert_eq!(o.log_every.get(), 20);
        let e = serde_json::from_str::<ReproduceOptions>(r#"{"sed": 3}"#).expect_err("misspelt");
        assert!(e.to_string().contains("sed"), "{e}");
    }

    #[test]
    fn a_duration_out_of_range_is_refused_before_anything_runs() {
        for duration in [0.0, -1.0, f64::NAN, MAX_DURATION * 2.0] {
            let options = ReproduceOptions {
                duration,
                ..ReproduceOptions::default()
            };
            let request = ReproduceRequest::from_samples(options).expect("samples");
            let e = reproduce(&request).expect_err("out of range");
            assert!(matches!(e, ReproduceError::OutOfRange { .. }), "{e}");
            assert!(e.to_string().contains("--duration"), "{e}");
        }
    }

    #[test]
    fn an_unknown_sample_is_a_step_error() {
        let options = ReproduceOptions {
            robot: "no-such-robot".to_owned(),
            ..ReproduceOptions::default()
        };
        let e = ReproduceRequest::from_samples(options)
            .err()
            .expect("no such sample");
        assert!(matches!(e, ReproduceError::Step { .. }), "{e}");
    }
}
