//! The options of the calibration study, their checks and their parsers.

use serde::Deserialize;

use super::{CalibrateError, PriorsError};
use crate::calibration::import::LengthUnit;
use crate::calibration::lm::LmOptions;
use crate::calibration::track_maps::{MapSelection, TrackMapOptions};
use crate::calibration::{
    CalibrationOptions, GeneralFitMode, GeneralOptions, OrientationMount, OutlierOptions,
    OutlierPolicy, ParallelDirection, PriorSigmas, ScaleMode, Split,
};
use crate::math::Vec3;

/// `model`: which model(s) to calibrate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Which {
    /// Parallel tracks (one common direction).
    Parallel,
    /// Non-parallel tracks.
    Nonparallel,
    /// Both per-chain models, on the same poses (default).
    #[default]
    Both,
    /// The general model (69 parameters; from the non-parallel calibration).
    General,
    /// Parallel, non-parallel and general side by side, on the same poses.
    All,
}

/// `general_fit`: how the general model treats what the poses do not identify.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeneralFit {
    /// All 69 parameters with the prior σ's (× `prior_factor`) as regularisation (default).
    #[default]
    Prior,
    /// Least squares in the identifiable subspace of the start.
    Subspace,
}

/// `outliers`: what to do with blunders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outliers {
    /// Find blunders (5 robust σ), fit without them, list them (default).
    #[default]
    Reject,
    /// Find and list them, fit on every pose.
    Report,
    /// No detection.
    Keep,
}

/// `frame`: the frame of the written robot files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// The robot frame: the registered tracker transform removed and written to
    /// `<stem>-tracker.toml` (default).
    #[default]
    Robot,
    /// The tracker (measurement) frame.
    Tracker,
}

/// The options of `gantry-tau calibrate` (the CLI's names and defaults).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrateOptions {
    /// Unit of every length of the data files (used by
    /// [`crate::calibration::import::parse_measurements`]; the request's measurements are in m).
    pub units: LengthUnit,
    /// The cart columns of the joint log, `q1=…,q2=…,q3=…` (used by the parser, like `units`).
    pub columns: Option<String>,
    /// Which model(s).
    pub model: Which,
    /// Calibration/validation split: `alternate`, `first:F`, `every:N` or `all`.
    pub split: String,
    /// Non-parallel scale: `free` or `fixed`.
    pub scale: String,
    /// Parallel model's common track direction: `fit`, `mean` or a unit direction `X,Y,Z`
    /// (measurement frame).
    pub parallel_direction: String,
    /// Blunders: `reject`, `report` or `keep`.
    pub outliers: Outliers,
    /// Accept a calibration whose identifiability guard fails (its warnings kept).
    pub force: bool,
    /// Frame of the robot files.
    pub frame: Frame,
    /// Also refine each per-chain model by the explicit TCP-residual fit (the refit is what
    /// the robot file holds).
    pub explicit: bool,
    /// Maximum Levenberg–Marquardt iterations.
    pub max_iterations: usize,
    /// Tracker noise σ of the Monte Carlo noise floor, m (`None`: no floor).
    pub floor_sigma: Option<f64>,
    /// Trials of the noise floor.
    pub floor_trials: usize,
    /// General model: the prior σ's of the parameter groups (`None`: the defaults).
    pub priors: Option<PriorSigmas>,
    /// General model: how unidentified combinations are handled.
    pub general_fit: GeneralFit,
    /// General model, `general_fit = prior`: widening of the prior σ's.
    pub prior_factor: f64,
    /// General model: σ of a measured TCP coordinate, m.
    pub tcp_sigma: f64,
    /// General model: σ of a measured orientation component, rad.
    pub orientation_sigma: f64,
    /// General model: ignore the measured orientations.
    pub no_orientation: bool,
    /// General model: the 6-DOF probe's mounting on the plate, `known` (default) or
    /// `estimated`.
    pub orientation_mount: OrientationMount,
    /// General model: fit per-track error maps with this many knots per map
    /// ([`crate::calibration::track_maps`]; `None`: straight tracks only).
    pub track_maps: Option<usize>,
    /// General model with `track_maps`: fit them only when the straight model fails the
    /// adequacy test (`auto`, default) or always.
    pub track_map_selection: MapSelection,
    /// General model with `track_maps`: the roughness prior τ of the maps, m (`None`: chosen
    /// by the marginal likelihood).
    pub track_map_roughness: Option<f64>,
    /// General model: level of the adequacy test.
    pub adequacy_level: f64,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        Self {
            units: LengthUnit::M,
            columns: None,
            model: Which::Both,
            split: "alternate".into(),
            scale: "free".into(),
            parallel_direction: "fit".into(),
            outliers: Outliers::Reject,
            force: false,
            frame: Frame::Robot,
            explicit: false,
            max_iterations: 100,
            floor_sigma: None,
            floor_trials: 20,
            priors: None,
            general_fit: GeneralFit::Prior,
            prior_factor: 1.0,
            tcp_sigma: 25e-6,
            orientation_sigma: 1e-4,
            no_orientation: false,
            orientation_mount: OrientationMount::Known,
            track_maps: None,
            track_map_selection: MapSelection::Auto,
            track_map_roughness: None,
            adequacy_level: TrackMapOptions::default().significance,
        }
    }
}

/// Most noise-floor trials (`floor_trials`).
pub const MAX_FLOOR_TRIALS: usize = 10_000;

fn usage(option: &str, v: f64, lo: f64, hi: f64) -> Result<(), CalibrateError> {
    let num = |v: f64| {
        if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
            format!("{v}")
        } else {
            format!("{v:e}")
        }
    };
    if v.is_finite() && v >= lo && v <= hi {
        return Ok(());
    }
    Err(CalibrateError::Usage(format!(
        "{option} must be in [{}, {}] (got {})",
        num(lo),
        num(hi),
        num(v)
    )))
}

/// Parses a split rule: `alternate`, `first:F` (0 < F < 1), `every:N` (N ≥ 2) or `all`
/// (`None`: every row calibrates and validates).
///
/// # Errors
/// The reason, as text.
pub fn parse_split(s: &str) -> Result<Option<Split>, String> {
    Ok(match s {
        "all" => None,
        "alternate" => Some(Split::Alternate),
        _ => {
            if let Some(f) = s.strip_prefix("first:") {
                let f: f64 = f
                    .parse()
                    .map_err(|e| format!("first:F needs a number: {e}"))?;
                if !(f > 0.0 && f < 1.0) {
                    return Err("first:F needs 0 < F < 1".into());
                }
                Some(Split::FirstFraction(f))
            } else if let Some(n) = s.strip_prefix("every:") {
                let n: usize = n
                    .parse()
                    .map_err(|e| format!("every:N needs an integer: {e}"))?;
                if n < 2 {
                    return Err("every:N needs N >= 2".into());
                }
                Some(Split::EveryNth(n))
            } else {
                return Err(format!(
                    "unknown split `{s}` (all, alternate, first:F, every:N)"
                ));
            }
        }
    })
}

/// `X,Y,Z` as a unit vector; any non-zero finite vector (scaled by its largest component first,
/// so that neither `1e308,1e308,0` nor `1e-300,0,0` over- or underflows).
fn parse_direction(s: &str) -> Result<Vec3, String> {
    let v = crate::api::failure::parse_vec3(s).map_err(|e| {
        use std::error::Error as _;
        e.source()
            .map_or_else(|| e.to_string(), |c| format!("{e}: {c}"))
    })?;
    let m = v.amax();
    if m == 0.0 {
        return Err(format!("`{s}` is the zero vector, which has no direction"));
    }
    let u = (v / m).normalize();
    if !u.iter().all(|c| c.is_finite()) {
        return Err(format!("`{s}` cannot be normalised"));
    }
    Ok(u)
}

/// The checked options as the library's option types.
pub(super) struct Plan {
    pub(super) direction: ParallelDirection,
    pub(super) split: Option<Split>,
    pub(super) per_chain: CalibrationOptions,
    pub(super) general: GeneralOptions,
    /// The track maps' options (`knots` 0 when none are asked for).
    pub(super) maps: TrackMapOptions,
    pub(super) with_maps: bool,
}

impl CalibrateOptions {
    /// Checks every option (before any file is read or anything computed).
    ///
    /// # Errors
    /// [`CalibrateError::Usage`] for a number out of its range, [`CalibrateError::Invalid`] for
    /// a malformed value.
    pub fn check(&self) -> Result<(), CalibrateError> {
        self.plan().map(|_| ())
    }

    pub(super) fn plan(&self) -> Result<Plan, CalibrateError> {
        if let Some(sigma) = self.floor_sigma {
            usage("--floor-sigma", sigma, f64::MIN_POSITIVE, 1.0)?;
            if matches!(self.model, Which::Parallel | Which::General) {
                return Err(CalibrateError::Invalid(
                    "--floor-sigma needs the non-parallel model".into(),
                ));
            }
        }
        if !(2..=MAX_FLOOR_TRIALS).contains(&self.floor_trials) {
            return Err(CalibrateError::Invalid(format!(
                "--floor-trials must be in [2, {MAX_FLOOR_TRIALS}] (got {})",
                self.floor_trials
            )));
        }
        let direction = match self.parallel_direction.as_str() {
            "fit" => ParallelDirection::Fit,
            "mean" => ParallelDirection::NonparallelMean,
            s => ParallelDirection::Given(parse_direction(s).map_err(|e| {
                CalibrateError::Invalid(format!(
                    "--parallel-direction must be `fit`, `mean` or a direction X,Y,Z: {e}"
                ))
            })?),
        };
        let split = parse_split(&self.split).map_err(CalibrateError::Invalid)?;
        let per_chain = CalibrationOptions {
            lm: LmOptions {
                max_iterations: self.max_iterations,
                ..CalibrationOptions::default().lm
            },
            scale: match self.scale.as_str() {
                "free" => ScaleMode::Free,
                "fixed" => ScaleMode::Fixed,
                s => {
                    return Err(CalibrateError::Invalid(format!(
                        "--scale must be `free` or `fixed`, got `{s}`"
                    )));
                }
            },
            register: true,
            outliers: OutlierOptions {
                policy: self.policy(),
                ..OutlierOptions::default()
            },
            enforce_guard: !self.force,
            ..CalibrationOptions::default()
        };
        usage("--prior-factor", self.prior_factor, 1e-6, 1e6)?;
        usage("--tcp-sigma", self.tcp_sigma, 1e-9, 1.0)?;
        usage("--orientation-sigma", self.orientation_sigma, 1e-9, 1.0)?;
        let priors = self.priors.unwrap_or_default();
        priors
            .validate()
            .map_err(|e| CalibrateError::Invalid(format!("priors: {e}")))?;
        let general = GeneralOptions {
            per_chain,
            lm: LmOptions {
                max_iterations: self.max_iterations,
                ..GeneralOptions::default().lm
            },
            priors,
            mode: match self.general_fit {
                GeneralFit::Prior => GeneralFitMode::Prior {
                    factor: self.prior_factor,
                },
                GeneralFit::Subspace => GeneralFitMode::Subspace,
            },
            orientation: !self.no_orientation,
            position_sigma_m: self.tcp_sigma,
            orientation_sigma_rad: self.orientation_sigma,
            orientation_mount: self.orientation_mount,
            ..GeneralOptions::default()
        };
        let maps = TrackMapOptions {
            knots: self.track_maps.unwrap_or(TrackMapOptions::default().knots),
            selection: self.track_map_selection,
            roughness_m: self.track_map_roughness,
            significance: self.adequacy_level,
        };
        maps.validate().map_err(|e| {
            CalibrateError::Invalid(
                e.to_string()
                    .replace("track_maps.knots", "--track-maps")
                    .replace("track_maps.roughness_m", "--track-map-roughness")
                    .replace("track_maps.significance", "--adequacy-level"),
            )
        })?;
        if self.track_maps.is_some() && !matches!(self.model, Which::General | Which::All) {
            return Err(CalibrateError::Invalid(
                "--track-maps needs the general model (--model general or all): the per-chain models fit tracker points chain by chain on straight tracks".into(),
            ));
        }
        Ok(Plan {
            direction,
            split,
            per_chain,
            general,
            maps,
            with_maps: self.track_maps.is_some(),
        })
    }

    /// The outlier policy of `outliers`.
    #[must_use]
    pub fn policy(&self) -> OutlierPolicy {
        match self.outliers {
            Outliers::Reject => OutlierPolicy::Reject,
            Outliers::Report => OutlierPolicy::Report,
            Outliers::Keep => OutlierPolicy::Keep,
        }
    }
}

/// The prior σ's of the general model from the text of a TOML file (any of the keys of
/// [`PriorSigmas`]; the others keep their defaults), checked.
///
/// # Errors
/// [`PriorsError::Toml`] for malformed TOML or an unknown key, [`PriorsError::Invalid`] for a
/// σ out of its range.
pub fn parse_priors(text: &str) -> Result<PriorSigmas, PriorsError> {
    let p: PriorSigmas = toml::from_str(text).map_err(PriorsError::Toml)?;
    p.validate().map_err(PriorsError::Invalid)?;
    Ok(p)
}
