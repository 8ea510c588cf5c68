//! The branch selectors of the closed-form kinematics: which root of a chain's inverse
//! kinematics ([`IkBranch`]) and which forward-kinematics solution ([`FkSolution`]).
//!
//! Base layer (beside `math` and `error`): the robot file's assembly
//! ([`crate::robot::AssemblyParams`]) and the kinematics errors
//! ([`crate::error::KinematicsError::OtherBranch`]) both name them. Public as
//! `gantry_tau::robot::{IkBranch, FkSolution}`.

use serde::{Deserialize, Serialize};

/// One of the two roots of a chain's inverse kinematics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum IkBranch {
    /// The plate is further along the track than the cart: $c_i \cdot \Delta_i > 0$.
    #[default]
    Ahead,
    /// The plate is behind the cart: $c_i \cdot \Delta_i < 0$.
    Behind,
}

impl IkBranch {
    /// `+1` for [`IkBranch::Ahead`], `-1` for [`IkBranch::Behind`].
    #[inline]
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            Self::Ahead => 1.0,
            Self::Behind => -1.0,
        }
    }
    /// The branch whose sign is that of `x` (ties count as ahead).
    #[must_use]
    pub fn from_sign(x: f64) -> Self {
        if x >= 0.0 { Self::Ahead } else { Self::Behind }
    }
    /// The name used in robot files and output: `ahead` or `behind`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Ahead => "ahead",
            Self::Behind => "behind",
        }
    }
}

/// One of the two forward-kinematics solutions, by the sign of $\det[\Delta_1;\Delta_2;\Delta_3]$.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FkSolution {
    /// $\det[\Delta_1;\Delta_2;\Delta_3] > 0$.
    #[default]
    Positive,
    /// $\det[\Delta_1;\Delta_2;\Delta_3] < 0$.
    Negative,
}

impl FkSolution {
    /// `+1` or `-1`.
    #[inline]
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            Self::Positive => 1.0,
            Self::Negative => -1.0,
        }
    }
    /// The solution whose sign is that of `x` (ties count as positive).
    #[must_use]
    pub fn from_sign(x: f64) -> Self {
        if x >= 0.0 {
            Self::Positive
        } else {
            Self::Negative
        }
    }
}
