//! The result of an estimation ([`Identification`], [`SigmaSource`]).

use crate::identification::base::BaseParameters;
use crate::identification::error::IdentificationError;
use crate::identification::guard::Unidentifiable;
use crate::identification::parameters::{Parameter, PhysicalParameters};
use crate::identification::regressor::Regressor;
use crate::robot::Robot;

/// The result of an identification.
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// The parameters of the regressor.
    pub parameters: Vec<Parameter>,
    /// The base parameters the data determine.
    pub base: BaseParameters,
    /// $\hat\beta$: the estimate (the constrained one when consistency was asked for).
    pub estimate: Vec<f64>,
    /// The weighted least-squares estimate without constraints.
    pub unconstrained: Vec<f64>,
    /// σ of each base parameter (of the unconstrained estimate); never 0 merely because the
    /// residual is ([`SigmaSource::RoundOff`]).
    pub sigma: Vec<f64>,
    /// Where the σ's come from.
    pub sigma_source: SigmaSource,
    /// $\beta$ of the prior robot.
    pub prior: Vec<f64>,
    /// The parameters $\theta$ (dependent ones at the prior's values).
    pub theta: Vec<f64>,
    /// The physical parameters of $\theta$.
    pub physical: PhysicalParameters,
    /// Condition number of the column-normalised, weighted base regressor.
    pub condition_number: f64,
    /// Number of equations (3 per kept sample).
    pub equations: usize,
    /// RMS of the residual of the (filtered) equations per cart, N.
    pub residual_rms: [f64; 3],
    /// Every how many log samples an equation was kept (regressor stride × decimation; 1 for
    /// exact states).
    pub decimation: usize,
    /// Sample rate of the log, Hz (0 for exact states).
    pub rate: f64,
    /// The constraints active at the constrained estimate, in words.
    pub active_constraints: Vec<String>,
    /// The rank exciting motion through the data's positions gives
    /// ([`crate::identification::guard`]).
    pub structural_rank: usize,
    /// The identifiability guard's failure: what the data leave undetermined (`None`: the data
    /// reach the structural rank).
    pub unidentifiable: Option<Unidentifiable>,
}

/// Where the σ's of an [`Identification`] come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SigmaSource {
    /// The stated [`EstimationOptions::force_noise`](super::EstimationOptions::force_noise).
    ForceNoise,
    /// The residual of the (filtered) equations, which understates them.
    Residual,
    /// No force noise given and the residual at round-off (the equations fit exactly: exact
    /// synthetic data, or data too poor to leave a residual): the residual's variance is
    /// floored at [`ROUND_OFF`] of the equations' RMS, so the σ's are the round-off of the
    /// solution, not a measure of the noise. State the force noise.
    RoundOff,
}

/// The relative round-off floor of the residual of [`SigmaSource::RoundOff`]: 64 ε.
pub const ROUND_OFF: f64 = 64.0 * f64::EPSILON;

impl Identification {
    /// The identified robot: the prior's geometry with the identified masses, centre of mass,
    /// (plate inertia, if estimated) and `[friction]`, named `name`.
    ///
    /// # Errors
    /// [`IdentificationError::Robot`] when the values do not make a valid robot (e.g. a
    /// negative mass from an unconstrained fit).
    pub fn robot(&self, regressor: &Regressor, name: &str) -> Result<Robot, IdentificationError> {
        let params =
            self.physical
                .robot_params(regressor.prior(), name, regressor.set().plate_inertia);
        Ok(Robot::new(params)?)
    }
}
