//! The options of an estimation ([`EstimationOptions`], [`FilterOptions`], [`Consistency`]) and
//! their limits.

use super::checks::weights;
use crate::identification::base::BaseOptions;
use crate::identification::error::IdentificationError;

/// The smallest regressor rate $f_r$ of the automatic [`FilterOptions::regressor_stride`], in
/// multiples of the position cutoff $f_q$: subsampling at $f_r$ folds the content near $f_r$
/// into the parallel filter's band, and at $2.5 f_q$ the position filter has attenuated it to
/// $1/(1 + 2.4^8) \approx 10^{-3}$ in amplitude (order 4; the $\ddot q$ noise of the position
/// noise, which grows as $f^4$, included: coverage unchanged up to $f_r = 2 f_q$ in the tests,
/// degraded at $1.7 f_q$).
pub const ROW_RATE_PER_POSITION_CUTOFF: f64 = 2.5;

/// Largest [`FilterOptions::trim`], s (a day).
pub const MAX_TRIM: f64 = 86_400.0;

/// Largest [`FilterOptions::decimation`] and [`FilterOptions::regressor_stride`].
pub const MAX_STEP: usize = 1_000_000;

/// The filters of [`estimate`](super::estimate).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterOptions {
    /// Cutoff $f_q$ of the low-pass on the positions before differentiation, Hz. Default 100;
    /// must be below half the sample rate.
    pub position_cutoff: f64,
    /// Cutoff $f_p$ of the parallel low-pass on the regressor and the forces, Hz. Default 10.
    pub parallel_cutoff: f64,
    /// Order of each Butterworth pass (even, 2–16). Default 4.
    pub order: usize,
    /// Time dropped at each end of the log, s. Default 0.5.
    pub trim: f64,
    /// Keep every `decimation`-th filtered sample (of the regressor's samples); 0 (default)
    /// chooses $\max(1, \lfloor f_r/(10 f_p)\rfloor)$ at the regressor's rate $f_r$.
    pub decimation: usize,
    /// Evaluate the regressor (and run the parallel filter) at every `regressor_stride`-th
    /// sample only, at $f_r = f_s/$stride. 0 (default) chooses the largest stride with
    /// $f_r \ge$ [`ROW_RATE_PER_POSITION_CUTOFF`] $f_q$ (4 at 1 kHz and 100 Hz); 1: every
    /// sample. The held forces and the Coulomb columns are low-passed at the full rate by the
    /// position filter first, so that both sides of $\tau = Y\theta$ are band-limited to about
    /// $f_q$ before they are subsampled (see the module documentation, step 2).
    pub regressor_stride: usize,
}

impl Default for FilterOptions {
    fn default() -> Self {
        Self {
            position_cutoff: 100.0,
            parallel_cutoff: 10.0,
            order: 4,
            trim: 0.5,
            decimation: 0,
            regressor_stride: 0,
        }
    }
}

/// Physical consistency imposed by [`EstimationOptions::consistency`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Consistency {
    /// Smallest mass of a cart, link, cluster or the plate, kg. Default 0.
    pub min_mass: f64,
    /// Largest $|r_{g,j}|$, each component of the plate's centre of mass, m. Default 0.2.
    pub max_com: f64,
    /// Viscous and Coulomb friction ≥ 0. Default `true`.
    pub nonnegative_friction: bool,
}

impl Consistency {
    /// Checks the options.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming `consistency.min_mass` (finite, ≥ 0 kg) or
    /// `consistency.max_com` (finite, > 0 m).
    pub fn validate(&self) -> Result<(), IdentificationError> {
        if !(self.min_mass.is_finite() && self.min_mass >= 0.0) {
            return Err(IdentificationError::invalid(
                "consistency.min_mass",
                format!("must be finite and >= 0 kg (got {})", self.min_mass),
            ));
        }
        if !(self.max_com.is_finite() && self.max_com > 0.0) {
            return Err(IdentificationError::invalid(
                "consistency.max_com",
                format!("must be finite and > 0 m (got {})", self.max_com),
            ));
        }
        Ok(())
    }
}

impl Default for Consistency {
    fn default() -> Self {
        Self {
            min_mass: 0.0,
            max_com: 0.2,
            nonnegative_friction: true,
        }
    }
}

/// Options of [`estimate`](super::estimate) and
/// [`estimate_from_states`](super::estimate_from_states).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimationOptions {
    /// The filters (log path only).
    pub filter: FilterOptions,
    /// Regress $\tfrac12(\tau_{k-1} + \tau_k)$ instead of $\tau_k$ (log path only). Default
    /// `true`.
    pub zoh_correction: bool,
    /// Standard deviation of the force noise per cart, N (white, at the log's rate): the row
    /// weights and the σ's. `None` (default): unit weights, σ's from the residual.
    pub force_noise: Option<[f64; 3]>,
    /// The rank decision.
    pub base: BaseOptions,
    /// Physical consistency as inequality constraints; `None` (default): plain least squares.
    pub consistency: Option<Consistency>,
}

impl EstimationOptions {
    /// Checks the options every estimation uses (the filters are checked against the log's
    /// rate by [`estimate`](super::estimate)).
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming the option.
    pub fn validate(&self) -> Result<(), IdentificationError> {
        weights(self)?;
        self.base.validate()?;
        if let Some(c) = &self.consistency {
            c.validate()?;
        }
        Ok(())
    }
}

impl Default for EstimationOptions {
    fn default() -> Self {
        Self {
            filter: FilterOptions::default(),
            zoh_correction: true,
            force_noise: None,
            base: BaseOptions::default(),
            consistency: None,
        }
    }
}

/// Smallest [`EstimationOptions::force_noise`], N (a µN; below it $1/\sigma$ scales the
/// equations towards overflow: a subnormal σ made the weight infinite).
pub const MIN_FORCE_NOISE: f64 = 1e-6;
