//! The options of the general fit ([`GeneralOptions`], [`GeneralFitMode`]), their defaults,
//! ranges and check.

use serde::{Deserialize, Serialize};

use crate::calibration::general_params::PriorSigmas;
use crate::calibration::lm::LmOptions;
use crate::calibration::per_chain::{CalibrationError, CalibrationOptions};

/// How the unidentifiable combinations are handled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum GeneralFitMode {
    /// Least squares in the identifiable subspace at the start.
    Subspace,
    /// All parameters, the prior σ's (widened by `factor`) as regularisation (default, factor
    /// 1: the maximum a-posteriori estimate with the tolerances as priors).
    Prior {
        /// Widening of the prior σ's (> 0): 1 takes them as they are, 10 is a weak prior,
        /// $10^3$ nearly none (an exact fit of noise-free data).
        factor: f64,
    },
}

/// How a measured orientation (a 6-DOF probe's) relates to the plate frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrientationMount {
    /// The probe's axes are the plate frame's (default): a measured orientation is the plate's.
    #[default]
    Known,
    /// The probe sits on the plate turned by an unknown constant rotation $M$
    /// ($R_{probe} = R_{plate} M$), estimated with the fit. The orientations then inform the
    /// fit only through how the plate turns from pose to pose; the plate frame's own rotation
    /// (which $M$ absorbs) is left to the priors, as with positions alone.
    Estimated,
}

/// Options of [`calibrate_general`](super::calibrate_general).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GeneralOptions {
    /// Options of the non-parallel calibration that starts the fit (registration, blunders,
    /// guard limits and whether they are enforced). Default [`CalibrationOptions::default`].
    pub per_chain: CalibrationOptions,
    /// Solver options of the general fit. Default [`LmOptions::default`] with an initial
    /// damping of $10^{-9}$, a cost tolerance of $10^{-7}$ and a step tolerance of $10^{-9}$.
    pub lm: LmOptions,
    /// Prior σ's of the parameter groups. Default [`PriorSigmas::default`].
    pub priors: PriorSigmas,
    /// Subspace or prior. Default [`GeneralFitMode::Prior`] with factor 1.
    pub mode: GeneralFitMode,
    /// Singular values of the σ-scaled Jacobian below this fraction of the largest count as
    /// zero. Default $10^{-6}$ (the LTH campaign's smallest identifiable one is $3\cdot10^{-5}$,
    /// the invisible ones round-off, $\sim10^{-8}$ through the normal equations).
    pub rank_tolerance: f64,
    /// Use the measured orientations (`rx,ry,rz`) where a pose has them. Default `true`.
    pub orientation: bool,
    /// σ of a TCP coordinate, m: weights the orientation residuals against the positions (and
    /// the prior). Default 25 µm.
    pub position_sigma_m: f64,
    /// σ of a measured orientation component, rad. Default $10^{-4}$ (0.006°).
    pub orientation_sigma_rad: f64,
    /// The probe's mounting on the plate. Default [`OrientationMount::Known`]; with it, a
    /// constant offset of more than [`MOUNT_LIMIT_RAD`] between the measured and the modelled
    /// orientations is refused ([`super::GeneralCalibrationError::MountedProbe`]).
    pub orientation_mount: OrientationMount,
}

/// The largest constant offset between the measured orientations and those of the start model
/// that [`OrientationMount::Known`] accepts, rad (20 mrad, 1.15°: a robot's geometric errors
/// turn its plate by ~1 mrad).
pub const MOUNT_LIMIT_RAD: f64 = 0.02;

impl Default for GeneralOptions {
    fn default() -> Self {
        Self {
            per_chain: CalibrationOptions::default(),
            // The start is within ~0.1 mm of the solution and the problem nearly linear: two
            // or three Gauss–Newton steps (damping 1e-9) land there. The residuals carry the
            // round-off of 390 Newton solves (relative cost changes ~1e-9 at a 10 nm misfit), so
            // the cost and step tolerances stop there instead of crawling through it.
            lm: LmOptions {
                initial_lambda: 1e-9,
                cost_tolerance: 1e-7,
                step_tolerance: 1e-9,
                ..LmOptions::default()
            },
            priors: PriorSigmas::default(),
            mode: GeneralFitMode::Prior { factor: 1.0 },
            rank_tolerance: 1e-6,
            orientation: true,
            position_sigma_m: 25e-6,
            orientation_sigma_rad: 1e-4,
            orientation_mount: OrientationMount::Known,
        }
    }
}

/// Range of [`GeneralOptions::position_sigma_m`] (m) and
/// [`GeneralOptions::orientation_sigma_rad`] (rad): their ratio weighs the orientation rows and
/// the prior against the positions, so both stay within nine decades of each other.
pub const SIGMA_RANGE: std::ops::RangeInclusive<f64> = 1e-9..=1.0;
/// Range of the prior's widening factor of [`GeneralFitMode::Prior`].
pub const PRIOR_FACTOR_RANGE: std::ops::RangeInclusive<f64> = 1e-6..=1e6;
/// Range of [`GeneralOptions::rank_tolerance`].
pub const RANK_TOLERANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-12..=0.5;

impl GeneralOptions {
    /// Checks every option: [`GeneralOptions::per_chain`] ([`CalibrationOptions::validate`]),
    /// [`GeneralOptions::lm`], the prior σ's ([`PriorSigmas::validate`]), the σ's in
    /// [`SIGMA_RANGE`], the prior factor in [`PRIOR_FACTOR_RANGE`], the rank tolerance in
    /// [`RANK_TOLERANCE_RANGE`]. Within these ranges every weight of the fit
    /// ($\sigma_p/\sigma_o$, $\sigma_p/(f\sigma_j)$ and its square, $\sigma_j^2 (J^TJ)_{jj}$)
    /// is a normal, finite number.
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the option (`position_sigma_m`,
    /// `orientation_sigma_rad`, `mode.factor`, `rank_tolerance`, `priors.length_m`, `lm.…`,
    /// `outliers.…`, `guard.…`).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        self.per_chain.validate()?;
        crate::calibration::per_chain::validate_lm(&self.lm, "lm")?;
        self.priors.validate().map_err(CalibrationError::option)?;
        CalibrationError::check_range("position_sigma_m", self.position_sigma_m, SIGMA_RANGE)?;
        CalibrationError::check_range(
            "orientation_sigma_rad",
            self.orientation_sigma_rad,
            SIGMA_RANGE,
        )?;
        CalibrationError::check_range("rank_tolerance", self.rank_tolerance, RANK_TOLERANCE_RANGE)?;
        if let GeneralFitMode::Prior { factor } = self.mode {
            CalibrationError::check_range("mode.factor", factor, PRIOR_FACTOR_RANGE)?;
        }
        Ok(())
    }
}
