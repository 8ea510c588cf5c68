//! [`SimulateOptions`]: the options of `gantry-tau simulate`, with the CLI's names and defaults.

use serde::{Deserialize, Serialize};

use crate::ModelKind;
use crate::simulation::RunOptions;

/// The name of the model robot calibrated on the plant (`--model-robot calibrated`).
pub const CALIBRATED_NAME: &str = "calibrated";

/// Which inverse dynamic model the feedforward uses (`--feedforward`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", try_from = "String")]
pub enum FeedforwardKind {
    /// The paper's model, eqs. (11)–(14) (parallel tracks along the mean direction).
    #[default]
    Paper,
    /// The paper's model with the gravity vector G as printed in eq. (11) (errata T1/T2).
    PaperPrinted,
    /// The non-parallel point-mass model.
    Nonparallel,
    /// The exact general model of the feedforward robot (default the model robot).
    General,
    /// No feedforward (PID only).
    None,
}

impl FeedforwardKind {
    /// Every kind, as the CLI lists them.
    pub const ALL: [Self; 5] = [
        Self::Paper,
        Self::PaperPrinted,
        Self::Nonparallel,
        Self::General,
        Self::None,
    ];

    /// The name as `--feedforward` takes it (`paper-printed`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::PaperPrinted => "paper-printed",
            Self::Nonparallel => "nonparallel",
            Self::General => "general",
            Self::None => "none",
        }
    }

    /// One line on the kind, as `--help` lists it.
    #[must_use]
    pub fn help(self) -> &'static str {
        match self {
            Self::Paper => {
                "The paper's model, eqs. (11)–(14) (parallel tracks along the mean direction)"
            }
            Self::PaperPrinted => {
                "The paper's model with the gravity vector G as printed in eq. (11) (errata T1/T2)"
            }
            Self::Nonparallel => "The non-parallel point-mass model",
            Self::General => "The exact general model of `--model-robot`",
            Self::None => "No feedforward (PID only)",
        }
    }
}

impl std::fmt::Display for FeedforwardKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl TryFrom<String> for FeedforwardKind {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown variant `{s}` of feedforward, expected one of {}",
                    names(Self::ALL.map(Self::name))
                )
            })
    }
}

/// The built-in trajectories (`--trajectory`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", try_from = "String")]
pub enum TrajectoryKind {
    /// The paper's helix (`centre`, `radius`, `pitch`, `period`, `ramp`, `duration`).
    #[default]
    Helix,
    /// A rest-to-rest quintic move from `start` to `end` in `move_time`, then `hold`.
    PointToPoint,
    /// A straight line from `start` to `end` at `speed`, ramped over `ramp` at each end.
    Line,
    /// The excitation for dynamic identification designed on the model robot (as `identify
    /// design` with its defaults: Fourier series of 0.2 Hz per axis around `centre`,
    /// `duration`, default 20 s).
    Excitation,
}

impl TrajectoryKind {
    /// Every kind.
    pub const ALL: [Self; 4] = [
        Self::Helix,
        Self::PointToPoint,
        Self::Line,
        Self::Excitation,
    ];

    /// The name as `--trajectory` takes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Helix => "helix",
            Self::PointToPoint => "point-to-point",
            Self::Line => "line",
            Self::Excitation => "excitation",
        }
    }

    /// One line on the kind, as `--help` lists it.
    #[must_use]
    pub fn help(self) -> &'static str {
        match self {
            Self::Helix => {
                "The paper's helix (`--centre`, `--radius`, `--pitch`, `--period`, `--ramp`, \
                 `--duration`)"
            }
            Self::PointToPoint => {
                "A rest-to-rest quintic move from `--start` to `--end` in `--move-time`, then \
                 `--hold`"
            }
            Self::Line => {
                "A straight line from `--start` to `--end` at `--speed`, ramped over `--ramp` at \
                 each end"
            }
            Self::Excitation => {
                "The excitation for dynamic identification designed on `--model-robot` (as \
                 `identify design` with its defaults: Fourier series of 0.2 Hz per axis around \
                 `--centre`, `--duration`, default 20 s)"
            }
        }
    }
}

impl TryFrom<String> for TrajectoryKind {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown variant `{s}` of trajectory, expected one of {}",
                    names(Self::ALL.map(Self::name))
                )
            })
    }
}

fn names<const N: usize>(names: [&str; N]) -> String {
    names.map(|n| format!("`{n}`")).join(", ")
}

/// One value for all three carts, or three (the CLI's `0.001` or `1,2,3`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerCart {
    /// The same for each cart.
    One(f64),
    /// Cart by cart.
    Three([f64; 3]),
}

impl PerCart {
    /// The three values.
    #[must_use]
    pub fn values(self) -> [f64; 3] {
        match self {
            Self::One(v) => [v; 3],
            Self::Three(v) => v,
        }
    }
}

/// Why an option value is not one number or three comma-separated ones.
#[derive(Debug, thiserror::Error)]
pub enum PerCartError {
    /// Three values, not a vector.
    #[error(transparent)]
    Three(#[from] crate::api::failure::Vec3Error),
    /// One value, not a number.
    #[error("`{text}` is not a number")]
    NotANumber {
        /// The value.
        text: String,
        /// The parser's error.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// One value, not finite.
    #[error("`{0}` is not finite")]
    NotFinite(String),
}

impl std::str::FromStr for PerCart {
    type Err = PerCartError;

    /// `0.5` (for each cart) or `1,2,3` (cart by cart); every value finite.
    fn from_str(s: &str) -> Result<Self, PerCartError> {
        if s.contains(',') {
            return Ok(Self::Three(crate::api::failure::parse_vec3(s)?.into()));
        }
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|source| PerCartError::NotANumber {
                text: s.to_owned(),
                source,
            })?;
        if !v.is_finite() {
            return Err(PerCartError::NotFinite(s.to_owned()));
        }
        Ok(Self::One(v))
    }
}

impl Default for PerCart {
    fn default() -> Self {
        Self::One(0.0)
    }
}

impl std::fmt::Display for PerCart {
    /// As the CLI takes it: `0.5` or `1,2,3`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::One(v) => write!(f, "{v}"),
            Self::Three([a, b, c]) => write!(f, "{a},{b},{c}"),
        }
    }
}

/// The options of `gantry-tau simulate` (every option but the robots, the trajectory file,
/// `--out` and `--json`), with the CLI's names and defaults. Positions are in the robot
/// (world) frame, m.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulateOptions {
    /// Feedforward model. Default `paper`.
    pub feedforward: FeedforwardKind,
    /// Kinematic model for the reference (IK); the chain feedforwards use the same chain model
    /// (the non-parallel one when this is `general`). Default `nonparallel`.
    #[serde(deserialize_with = "crate::api::dynamics::model_kind")]
    pub reference_model: ModelKind,
    /// The built-in trajectory (when the request has no samples). Default `helix`.
    pub trajectory: TrajectoryKind,
    /// Point-to-point and line: start (m); `None`: (0.75, 2.3, −0.7) placed on the model
    /// robot by [`WorkRegion::place`](crate::robot::WorkRegion::place) (unchanged on the
    /// Gantry-Tau).
    pub start: Option<[f64; 3]>,
    /// Point-to-point and line: end (m); `None`: (0.95, 2.4, −0.6) placed as `start`.
    pub end: Option<[f64; 3]>,
    /// Point-to-point: duration of the move (s). Default 2.
    pub move_time: f64,
    /// Point-to-point: time at rest at the end (s). Default 1.
    pub hold: f64,
    /// Line: cruise speed (m/s). Default 0.2.
    pub speed: f64,
    /// Helix (and excitation) centre (m); `None`: the model robot's
    /// [`WorkRegion::centre`](crate::robot::WorkRegion::centre) (the paper's (0.75, 2.3, −0.7)
    /// on the Gantry-Tau).
    pub centre: Option<[f64; 3]>,
    /// Helix radius (m); `None`: 0.2 scaled by
    /// [`WorkRegion::length`](crate::robot::WorkRegion::length) (0.2 on the Gantry-Tau).
    pub radius: Option<f64>,
    /// Helix rise per turn along z (m); `None`: 0.1, scaled as the radius.
    pub pitch: Option<f64>,
    /// Helix period of one turn at full speed (s). Default 4.
    pub period: f64,
    /// Helix: smooth start from rest; line: ramp at each end (s); `None`: 2 for the helix,
    /// 0.5 for the line.
    pub ramp: Option<f64>,
    /// Helix and excitation: duration (s); `None`: 20. The other trajectories last as long as
    /// they take.
    pub duration: Option<f64>,
    /// Control rate (Hz). Default 1000.
    pub control_rate: f64,
    /// RK4 sub-steps per control period. Default 4.
    pub substeps: usize,
    /// PID proportional gain (N/m); `None`: poles at −30 rad/s for the model robot's
    /// [`WorkRegion::cart_mass`](crate::robot::WorkRegion::cart_mass) (30 kg on the
    /// Gantry-Tau; [`PidGains::for_mass`](crate::simulation::PidGains::for_mass)).
    pub kp: Option<f64>,
    /// PID integral gain (N/(m s)).
    pub ki: Option<f64>,
    /// PID derivative gain (N s/m).
    pub kd: Option<f64>,
    /// Time constant of the derivative filter (s).
    pub derivative_filter: Option<f64>,
    /// Output limit of the PID and its anti-windup (N).
    pub pid_limit: Option<f64>,
    /// Plant cart friction, viscous (N s/m); `None`: the plant's `[friction]`, or none.
    pub friction_viscous: Option<PerCart>,
    /// Plant cart friction, Coulomb (N); `None`: as `friction_viscous`.
    pub friction_coulomb: Option<PerCart>,
    /// Measurement noise on the cart positions the controller sees and the log records
    /// (standard deviation, m). Default 0.
    pub position_noise: f64,
    /// Measurement noise on the logged drive forces (standard deviation, N; not applied).
    pub force_noise: f64,
    /// Encoder resolution of the measured positions (m; 0: none).
    pub encoder_resolution: f64,
    /// Control delay in whole samples.
    pub delay: usize,
    /// Seed of the measurement noise.
    pub noise_seed: u64,
    /// Limit of the total force per cart (N). Default 3000.
    pub force_limit: f64,
    /// Initial cart offset from the reference (m). Default 0.
    pub initial_offset: PerCart,
    /// Start of the summary window (s), in [0, duration); `None`: 5, or half the duration when
    /// the run is not longer than 5 s.
    pub settling_time: Option<f64>,
    /// Stop when a cart's tracking error exceeds this (m). Default 0.05.
    pub max_tracking_error: f64,
    /// Every N-th control sample goes into `simulation.csv` (1: every sample); `None`: 20.
    pub log_every: Option<usize>,
}

impl Default for SimulateOptions {
    fn default() -> Self {
        let run = RunOptions::default();
        Self {
            feedforward: FeedforwardKind::Paper,
            reference_model: ModelKind::Nonparallel,
            trajectory: TrajectoryKind::Helix,
            start: None,
            end: None,
            move_time: 2.0,
            hold: 1.0,
            speed: 0.2,
            centre: None,
            radius: None,
            pitch: None,
            period: 4.0,
            ramp: None,
            duration: None,
            control_rate: 1000.0,
            substeps: 4,
            kp: None,
            ki: None,
            kd: None,
            derivative_filter: None,
            pid_limit: None,
            friction_viscous: None,
            friction_coulomb: None,
            position_noise: 0.0,
            force_noise: 0.0,
            encoder_resolution: 0.0,
            delay: 0,
            noise_seed: 0,
            force_limit: run.force_limit,
            initial_offset: PerCart::default(),
            settling_time: None,
            max_tracking_error: run.divergence.max_tracking_error,
            log_every: None,
        }
    }
}
