//! The options of a design ([`DesignOptions`]) and their ranges.

use super::error::DesignError;
use serde::Serialize;

/// Options of [`design_d_optimal`](super::design_d_optimal).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignOptions {
    /// Singular values of the candidates' $J_s$ below this fraction of the largest are not
    /// identifiable. Default $10^{-6}$ (as the general calibration's rank tolerance); in
    /// [`RANK_TOLERANCE_RANGE`].
    pub rank_tolerance: f64,
    /// The ridge $\varepsilon$ that starts the greedy search, relative to the mean information
    /// per pose and direction ($\operatorname{tr}(J_s^TJ_s)/(N_c r)$). Default $10^{-6}$; in
    /// [`RIDGE_RANGE`].
    pub ridge: f64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-6,
            ridge: 1e-6,
        }
    }
}

/// Range of [`DesignOptions::rank_tolerance`].
pub const RANK_TOLERANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-12..=0.5;

/// Range of [`DesignOptions::ridge`]: the greedy search starts from $M^{-1} = I/\varepsilon$,
/// at most $10^{15}$ times the mean information.
pub const RIDGE_RANGE: std::ops::RangeInclusive<f64> = 1e-15..=1e3;

impl DesignOptions {
    /// Checks the options against [`RANK_TOLERANCE_RANGE`] and [`RIDGE_RANGE`].
    ///
    /// # Errors
    /// [`DesignError::InvalidOption`] naming the option.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (option, v, range) in [
            ("rank_tolerance", self.rank_tolerance, RANK_TOLERANCE_RANGE),
            ("ridge", self.ridge, RIDGE_RANGE),
        ] {
            if !range.contains(&v) {
                return Err(DesignError::InvalidOption {
                    option,
                    reason: format!(
                        "must be in [{:e}, {:e}] (got {v:e})",
                        range.start(),
                        range.end()
                    ),
                });
            }
        }
        Ok(())
    }
}
