//! `gantry-tau identify design`: the excitation trajectory for the identification (a Fourier
//! series per axis, `docs/dynamics.md`, section 7) and its trajectory file.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::api::{OutputFile, units};
use crate::identification::{
    DesignOptions, IdentificationError, ParameterSet, design, trajectory_condition_number,
};
use crate::math::Vec3;
use crate::robot::{PAPER_HELIX_PITCH, PAPER_HELIX_RADIUS, Robot, WorkRegion};
use crate::simulation::Helix;

/// Lowest [`ExcitationOptions::rate`], Hz.
pub const MIN_RATE: f64 = 1.0;
/// Highest [`ExcitationOptions::rate`], Hz.
pub const MAX_RATE: f64 = 1e4;

/// The options of `identify design` (the CLI's names and defaults).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExcitationOptions {
    /// Centre of the motion, TCP in the robot frame, m; `None`: the robot's
    /// [`WorkRegion::centre`] (the paper's (0.75, 2.3, −0.7) on the Gantry-Tau, the home pose's
    /// TCP on the linear delta).
    pub centre: Option<[f64; 3]>,
    /// Duration, s. Default 20.
    pub duration: f64,
    /// Base frequency, Hz. Default 0.2.
    pub base_frequency: f64,
    /// Harmonics per axis. Default 5.
    pub harmonics: usize,
    /// Largest cart speed, m/s. Default 0.8.
    pub max_cart_speed: f64,
    /// Samples per second of the trajectory file, Hz, in [[`MIN_RATE`], [`MAX_RATE`]].
    /// Default 200.
    pub rate: f64,
    /// Seed of the search. Default 1.
    pub seed: u64,
}

impl Default for ExcitationOptions {
    fn default() -> Self {
        let d = DesignOptions::default();
        Self {
            centre: None,
            duration: d.duration,
            base_frequency: d.base_frequency,
            harmonics: d.harmonics,
            max_cart_speed: d.max_cart_speed,
            rate: 200.0,
            seed: d.seed,
        }
    }
}

/// Why an excitation design has no answer.
#[derive(Debug, Error)]
pub enum ExcitationError {
    /// An option out of its range.
    #[error("{option} must be in [{lo}, {hi}] (got {value})")]
    OutOfRange {
        /// The option (`rate`).
        option: &'static str,
        /// Its lowest value.
        lo: f64,
        /// Its highest value.
        hi: f64,
        /// The value given.
        value: f64,
    },
    /// An option that is not finite (`centre`).
    #[error("{option}: {message}")]
    Invalid {
        /// The option.
        option: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The search failed (an option beyond the design's caps, the centre unreachable, …).
    #[error("excitation design")]
    Design(#[source] IdentificationError),
    /// The designed trajectory could not be sampled at the rate.
    #[error("sampling the excitation")]
    Sampling(#[source] IdentificationError),
}

impl ExcitationOptions {
    /// Checks the options the design itself does not check: the rate, the centre.
    ///
    /// # Errors
    /// [`ExcitationError::OutOfRange`] for a rate outside [[`MIN_RATE`], [`MAX_RATE`]] (or not
    /// finite); [`ExcitationError::Invalid`] for a centre that is not finite.
    pub fn validate(&self) -> Result<(), ExcitationError> {
        let rate = self.rate;
        if !(rate.is_finite() && (MIN_RATE..=MAX_RATE).contains(&rate)) {
            return Err(ExcitationError::OutOfRange {
                option: "rate",
                lo: MIN_RATE,
                hi: MAX_RATE,
                value: rate,
            });
        }
        if let Some(centre) = self.centre
            && !centre.iter().all(|c| c.is_finite())
        {
            return Err(ExcitationError::Invalid {
                option: "centre",
                message: format!("not finite (got {centre:?})"),
            });
        }
        Ok(())
    }
}

/// The inputs of `identify design`.
#[derive(Clone, Debug)]
pub struct ExcitationRequest {
    /// The options.
    pub options: ExcitationOptions,
    /// The robot the trajectory is designed on.
    pub robot: Robot,
    /// The name of the trajectory file to produce (the CLI's `--out`); `None`: no file.
    pub out: Option<String>,
}

/// The designed excitation: `identify design --json` (`docs/json.md`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExcitationDesign {
    /// The robot's name.
    pub robot: String,
    /// Condition number of the design's base regressor.
    pub condition_number: f64,
    /// Condition number of the paper's helix on the same robot, for comparison (placed and
    /// scaled by the robot's [`WorkRegion`]: the paper's own on the Gantry-Tau; `None` when it
    /// cannot be evaluated).
    pub helix_condition_number: Option<f64>,
    /// Peak cart speed, m/s.
    #[serde(rename = "max_cart_speed_m_per_s")]
    pub max_cart_speed: f64,
    /// Peak cart acceleration, m/s².
    #[serde(rename = "max_cart_acceleration_m_per_s2")]
    pub max_cart_acceleration: f64,
    /// Peak drive force, N.
    #[serde(rename = "max_force_n")]
    pub max_force: f64,
    /// First-harmonic amplitudes per axis, m.
    #[serde(rename = "amplitude_m", serialize_with = "units::vec3")]
    pub amplitude: Vec3,
    /// Base frequency, Hz.
    #[serde(rename = "base_frequency_hz")]
    pub base_frequency: f64,
    /// Duration, s.
    #[serde(rename = "duration_s")]
    pub duration: f64,
    /// Trajectories evaluated by the search.
    pub evaluations: usize,
    /// The trajectory file's name ([`ExcitationRequest::out`]).
    pub out: Option<String>,
    /// The trajectory file (CSV `t,x,y,z,vx,vy,vz,ax,ay,az`, SI units, TCP in the robot frame,
    /// for `simulate --trajectory-file`) when [`ExcitationRequest::out`] names one.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// Designs the excitation (`identify design`): the search over the phases of a Fourier series
/// per axis for the least condition number of the base regressor within the speed limit, the
/// paper's helix's condition number for comparison (the helix placed on the robot by its
/// [`WorkRegion`]), and the sampled trajectory file.
///
/// # Errors
/// [`ExcitationError::OutOfRange`]/[`ExcitationError::Invalid`] for the options;
/// [`ExcitationError::Design`] when the search fails; [`ExcitationError::Sampling`] when the
/// file cannot be sampled.
pub fn design_excitation(request: &ExcitationRequest) -> Result<ExcitationDesign, ExcitationError> {
    let o = &request.options;
    o.validate()?;
    let robot = &request.robot;
    let region = WorkRegion::of(robot);
    let options = DesignOptions {
        centre: o.centre.map_or(region.centre, Vec3::from),
        duration: o.duration,
        base_frequency: o.base_frequency,
        harmonics: o.harmonics,
        max_cart_speed: o.max_cart_speed,
        seed: o.seed,
        ..DesignOptions::default()
    };
    let set = ParameterSet::default();
    let d = design(robot, set, &options).map_err(ExcitationError::Design)?;
    let helix = Helix {
        centre: region.centre,
        radius: region.length(PAPER_HELIX_RADIUS),
        pitch: region.length(PAPER_HELIX_PITCH),
        ..Helix::default()
    };
    let helix = trajectory_condition_number(robot, set, &helix, 2.0, 4.0, 250).ok();
    let mut files = Vec::new();
    if let Some(out) = &request.out {
        let s = d
            .trajectory
            .to_sampled(o.rate)
            .map_err(ExcitationError::Sampling)?;
        let mut text = format!(
            "# excitation for dynamic identification on {} (gantry-tau identify design): condition number {:.1}\nt,x,y,z,vx,vy,vz,ax,ay,az\n",
            robot.params().name,
            d.condition_number
        );
        let (v, a) = (
            s.velocity.unwrap_or_default(),
            s.acceleration.unwrap_or_default(),
        );
        for k in 0..s.t.len() {
            let (x, xd, xdd) = (s.position[k], v[k], a[k]);
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{}\n",
                s.t[k], x.x, x.y, x.z, xd.x, xd.y, xd.z, xdd.x, xdd.y, xdd.z
            ));
        }
        files.push(OutputFile {
            path: out.clone(),
            contents: text,
        });
    }
    Ok(ExcitationDesign {
        robot: robot.params().name.clone(),
        condition_number: d.condition_number,
        helix_condition_number: helix,
        max_cart_speed: d.peaks[0],
        max_cart_acceleration: d.peaks[1],
        max_force: d.peaks[2],
        amplitude: d.trajectory.amplitude,
        base_frequency: d.trajectory.base_frequency,
        duration: d.trajectory.duration,
        evaluations: d.evaluations,
        out: request.out.clone(),
        files,
    })
}
