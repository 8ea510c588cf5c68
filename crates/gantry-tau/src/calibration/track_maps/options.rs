//! Options of the track-map calibration.

use serde::{Deserialize, Serialize};

use crate::calibration::per_chain::CalibrationError;

/// Whether the maps are fitted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapSelection {
    /// Only when the straight model fails the adequacy test (default).
    #[default]
    Auto,
    /// Always.
    Always,
}

/// Options of [`calibrate_general_with_maps`](super::calibrate_general_with_maps).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrackMapOptions {
    /// Knots per map over the data's range, ends included (`knots + 2` B-spline coefficients,
    /// `knots` of them free after the two gauge constraints). Default 16.
    pub knots: usize,
    /// Whether to map. Default [`MapSelection::Auto`].
    pub selection: MapSelection,
    /// $\tau$: the prior σ of a second difference of a map's coefficients, m (the smoothness:
    /// a 3-period waviness of 0.1 mm over 16 knots has second differences of ~0.14 mm, a sag
    /// of 0.1 mm ~4 µm); `None` (default) chooses it by the marginal likelihood of the data.
    pub roughness_m: Option<f64>,
    /// Level of the adequacy test: the straight model is rejected when its χ² is above the
    /// $1 - $ `significance` quantile. Default $10^{-3}$.
    pub significance: f64,
}

impl Default for TrackMapOptions {
    fn default() -> Self {
        Self {
            knots: 16,
            selection: MapSelection::Auto,
            roughness_m: None,
            significance: 1e-3,
        }
    }
}

/// Range of [`TrackMapOptions::knots`].
pub const KNOTS_RANGE: std::ops::RangeInclusive<usize> = 2..=200;

impl TrackMapOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the option.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        if !KNOTS_RANGE.contains(&self.knots) {
            return Err(CalibrationError::InvalidOption {
                option: "track_maps.knots".into(),
                reason: format!("must be 2 to 200 (got {})", self.knots),
            });
        }
        if let Some(tau) = self.roughness_m
            && !(1e-9..=1.0).contains(&tau)
        {
            return Err(CalibrationError::InvalidOption {
                option: "track_maps.roughness_m".into(),
                reason: format!("must be in [1e-9, 1] m (got {tau:e})"),
            });
        }
        if !(self.significance > 0.0 && self.significance < 0.5) {
            return Err(CalibrationError::InvalidOption {
                option: "track_maps.significance".into(),
                reason: format!("must be in (0, 0.5) (got {})", self.significance),
            });
        }
        Ok(())
    }
}
