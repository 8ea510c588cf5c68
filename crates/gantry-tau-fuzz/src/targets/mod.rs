//! The fuzz targets: how each class of input is generated from a seeded RNG and what an
//! execution runs and checks.
//!
//! Every execution of a target picks one class (a named case such as
//! `kinematics.general_forward_extreme`), generates its input from the RNG, runs the library and
//! returns a [`Problem`] when an `Ok` result holds a non-finite number or a round trip fails.
//! Errors (`Err`) are the expected answer to hostile input and are not findings.

mod calibration;
mod cases;
mod corpus;
mod ctx;
mod generate;
mod input;
mod kinematics;
mod run;
mod simulation;

pub use cases::{Case, TARGETS, cases};
pub use ctx::Ctx;
pub(crate) use ctx::{mid_stroke, random_q};
pub use generate::generate;
pub use run::execute;

use crate::mutate::non_finite_in;
use std::fmt::Debug;

/// What an execution found wrong in a successful (`Ok`) result.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Problem {
    /// A non-finite number in an `Ok` result.
    NonFinite(String),
    /// A successful result that does not survive its round trip (written, then rejected).
    RoundTrip(String),
    /// A successful result that breaks its contract: of the wrong size (fewer poses than asked
    /// for), of an input or an option that holds a non-finite number (which must be refused),
    /// or exported text that is not well-formed.
    Contract(String),
}

/// Whether `value`'s `{:?}` holds a non-finite number.
pub(crate) fn finite<T: Debug>(what: &str, value: &T) -> Result<(), Problem> {
    match non_finite_in(&format!("{value:?}")) {
        None => Ok(()),
        Some(at) => Err(Problem::NonFinite(format!("{what}: {at}"))),
    }
}
