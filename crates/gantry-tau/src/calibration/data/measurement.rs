//! One measured pose ([`Measurement`]), a campaign of them ([`MeasurementSet`]) and the ranges of
//! their values.

use crate::math::Vec3;
use serde::Serialize;

/// One measured pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measurement {
    /// Cart positions $q$ (as recorded: commanded or measured), m.
    pub q: Vec3,
    /// The measured TCP, measurement (tracker) frame, m.
    pub tcp: Vec3,
    /// Relative weight of this pose in the fits (> 0; $1/\sigma^2$ when a `sigma` column is given,
    /// else 1). The fits normalise the weights to mean 1.
    pub weight: f64,
    /// The measured plate orientation as a rotation vector (rad), if recorded.
    pub orientation: Option<Vec3>,
    /// The TCP's σ per axis of the measurement frame (m), when the export states a per-point,
    /// per-axis uncertainty (`U(95) X, Y, Z`): the general model's fits then weigh each
    /// coordinate by $1/\sigma_a^2$ (and [`Measurement::weight`] is $1/\overline{\sigma_a^2}$
    /// for the per-chain fits, which weigh a pose as a whole).
    pub axis_sigma: Option<Vec3>,
}

impl Measurement {
    /// A measurement with weight 1 and no orientation.
    #[must_use]
    pub fn new(q: Vec3, tcp: Vec3) -> Self {
        Self {
            q,
            tcp,
            weight: 1.0,
            orientation: None,
            axis_sigma: None,
        }
    }
}

/// An ordered set of measurements (the row order of the file is kept: splits depend on it).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MeasurementSet {
    /// The measurements, in file order.
    pub measurements: Vec<Measurement>,
}

impl MeasurementSet {
    /// Number of measurements.
    #[must_use]
    pub fn len(&self) -> usize {
        self.measurements.len()
    }
    /// `true` when there are no measurements.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.measurements.is_empty()
    }
}

/// Largest |coordinate| of a measurement file: m for `q1..q3` and `x,y,z`, rad for `rx,ry,rz`.
pub const MAX_COORDINATE: f64 = 1e6;

/// Smallest weight of a measurement (given, or $1/\sigma^2$).
pub const MIN_WEIGHT: f64 = 1e-100;

/// Largest weight of a measurement (given, or $1/\sigma^2$).
pub const MAX_WEIGHT: f64 = 1e100;
