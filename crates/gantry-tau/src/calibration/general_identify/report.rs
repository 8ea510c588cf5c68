//! The identifiability report of the general model ([`GeneralIdentifiability`], [`Combination`],
//! [`Status`]).

use super::catalog::{catalog, structured};
use super::groups::{analyse_group, groups, scaled_unit};
use super::subspace::Subspace;
use crate::calibration::general_params::{GeneralParams, PriorSigmas};
use crate::robot::Robot;
use serde::Serialize;

/// The group of the structured combinations (gauges and splits).
pub const STRUCTURED: &str = "gauges and splits";

/// Whether a combination is identified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Determined by the data (estimable), with a σ.
    Identifiable,
    /// Invisible in the data: a gauge of the parameterisation or a split the data do not see.
    NotIdentifiable,
    /// Not determined by itself: it changes along an invisible combination that involves
    /// parameters of other groups (e.g. an encoder zero against the track origin).
    OnlyWithOthers,
}

/// One combination of parameters of a group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Combination {
    /// The group, e.g. `cluster 3 lengths`.
    pub group: String,
    /// Identified or not.
    pub status: Status,
    /// The combination in words and symbols, e.g. `mean of L4, L5, L6` or `e4_x + b4_x`.
    pub words: String,
    /// The parameters it combines (names as [`crate::calibration::general_params::name`]).
    pub params: Vec<String>,
    /// Their coefficients in the physical parameters (the combination is $\sum_j a_j\theta_j$).
    pub coefficients: Vec<f64>,
    /// Its standard deviation from the residual noise (identifiable ones), in `unit`.
    pub sigma: Option<f64>,
    /// Its standard deviation in units of the prior σ (over 0.5: practically not identified).
    pub sigma_prior: Option<f64>,
    /// Unit of the combination: `m`, `rad` or `1`.
    pub unit: &'static str,
}

/// The identifiability of a general-model campaign in words.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralIdentifiability {
    /// Number of parameters.
    pub num_params: usize,
    /// The numerical rank (number of identifiable combinations).
    pub rank: usize,
    /// Singular values of the σ-scaled Jacobian, descending (m per prior σ, residual units).
    pub singular_values: Vec<f64>,
    /// $s_1/s_r$.
    pub condition_number: f64,
    /// The residual σ the σ's are scaled with, m.
    pub residual_sigma_m: f64,
    /// Per group: identifiable combinations (principal axes of their covariance, smallest σ
    /// first) and the combinations the data do not see.
    pub combinations: Vec<Combination>,
}

impl GeneralIdentifiability {
    /// The identifiability of the subspace `sub` of the σ-scaled Jacobian, σ's from the
    /// residual σ `residual_sigma_m`, for `robot`'s cluster layout (and plate TCP) at the
    /// parameters `params` (for the directions of the gauges).
    #[must_use]
    pub fn new(
        sub: &Subspace,
        priors: &PriorSigmas,
        residual_sigma_m: f64,
        robot: &Robot,
        params: &GeneralParams,
    ) -> Self {
        let sigma = priors.per_param();
        let mut combinations = Vec::new();
        for (label, cols) in groups(robot) {
            combinations.extend(analyse_group(sub, &sigma, residual_sigma_m, &label, &cols));
        }
        for (words, c) in catalog(robot, params) {
            combinations.push(structured(sub, &sigma, residual_sigma_m, words, &c));
        }
        Self {
            num_params: sub.singular_values.len(),
            rank: sub.rank,
            singular_values: sub.singular_values.clone(),
            condition_number: sub.condition_number(),
            residual_sigma_m,
            combinations,
        }
    }

    /// The identifiable combinations, in order.
    pub fn identifiable(&self) -> impl Iterator<Item = &Combination> {
        self.combinations
            .iter()
            .filter(|c| c.status == Status::Identifiable)
    }

    /// The report as text: the rank, then per group what is identified (with σ) and what not.
    #[must_use]
    pub fn text(&self) -> String {
        let mut s = format!(
            "identifiable combinations: {} of {} parameters (condition number {:.3e})\n",
            self.rank, self.num_params, self.condition_number
        );
        let mut last = "";
        for c in &self.combinations {
            if c.group != last {
                s.push_str(&format!("  {}:\n", c.group));
                last = &c.group;
            }
            match c.status {
                Status::Identifiable if c.group == STRUCTURED => {
                    s.push_str(&format!(
                        "    identifiable      {}  σ = {:.3} prior σ\n",
                        c.words,
                        c.sigma_prior.unwrap_or(f64::NAN)
                    ));
                }
                Status::OnlyWithOthers if c.group == STRUCTURED => {
                    s.push_str(&format!("    partly            {}\n", c.words));
                }
                Status::Identifiable => {
                    let (v, u) = scaled_unit(c.sigma.unwrap_or(f64::NAN), c.unit);
                    let practically = if c.sigma_prior.is_some_and(|p| p > 0.5) {
                        "  (practically not: σ above half its prior σ)"
                    } else {
                        ""
                    };
                    s.push_str(&format!(
                        "    identifiable      {:<40} σ = {v:.3} {u}{practically}\n",
                        c.words
                    ));
                }
                Status::NotIdentifiable => {
                    s.push_str(&format!("    not identifiable  {}\n", c.words));
                }
                Status::OnlyWithOthers => {
                    s.push_str(&format!(
                        "    only with others  {}  (moves with parameters of other groups)\n",
                        c.words
                    ));
                }
            }
        }
        s
    }
}
