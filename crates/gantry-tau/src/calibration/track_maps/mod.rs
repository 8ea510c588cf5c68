//! Calibration beyond straight tracks: the adequacy test of a calibrated model against the
//! tracker's stated σ ([`adequacy`]), and per-track error maps ([`crate::robot::track_map`])
//! identified jointly with the general model's 69 parameters ([`calibrate_general_with_maps`]).
//!
//! **The maps.** Per track three uniform cubic B-splines over the range of $q_t$ the data
//! cover (`knots` knots, ends included: `knots + 2` coefficients), for the positioning error
//! along the track and the two straightness errors across it.
//!
//! **The gauges.** A map's constant and linear parts duplicate parameters the model has: the
//! encoder zero and scale (along), the track origin and direction (across). Each map is
//! constrained orthogonal to $\{1, q\}$ over the data, $\sum_k e(q_k) = \sum_k q_k e(q_k) = 0$:
//! its coefficients are $\beta = N z$ with $N$ an orthonormal basis of the null space of those
//! two rows ([`gauge`]), so the normal matrix stays regular without them.
//!
//! **Smoothness.** A P-spline penalty (Eilers & Marx 1996) on the second differences of the
//! coefficients, as a prior: $D_2\beta \sim N(0, \tau^2)$ with the stated roughness $\tau$
//! ([`TrackMapOptions::roughness_m`]); its rows $(\sigma_p/\tau) D_2\beta$ join the residuals.
//!
//! **Whether to map.** [`MapSelection::Auto`] fits the maps only when the straight model fails
//! the adequacy test (its χ² against the stated σ is improbable at
//! [`TrackMapOptions::significance`]): a straight-track campaign keeps the straight fit
//! exactly.
//!
//! **Units and frames**: m, rad; maps in the robot frame (the directions of
//! [`crate::robot::track_map`]); residuals in the measurement frame.

mod adequacy_test;
mod design;
mod fit;
pub mod gauge;
mod options;
mod roughness;

pub use adequacy_test::{
    Adequacy, ResidualBin, TrackPattern, adequacy, general_adequacy, residuals,
};
pub use design::identification_jacobian_with_maps;
pub use fit::{MapBand, MappedCalibration, TrackMapFit, calibrate_general_with_maps};
pub use options::{MapSelection, TrackMapOptions};
