//! Embedded sample robots, selectable by name.
//!
//! ```
//! use gantry_tau::robot::samples;
//!
//! for (name, _) in samples::SAMPLES {
//!     let robot = samples::load(name)?;
//!     assert_eq!(robot.params().name, name);
//! }
//! // An unknown name lists the available ones.
//! let err = samples::load("lth").unwrap_err().to_string();
//! assert!(err.contains("lth-prototype, ideal, sec2d-test"), "{err}");
//! # Ok::<(), gantry_tau::ModelError>(())
//! ```

use super::model::Robot;
use crate::error::ModelError;

/// `(name, robot file)` of every embedded sample; the first is the default.
pub const SAMPLES: [(&str, &str); 4] = [
    ("lth-prototype", include_str!("samples/lth-prototype.toml")),
    ("ideal", include_str!("samples/ideal.toml")),
    ("sec2d-test", include_str!("samples/sec2d-test.toml")),
    ("linear-delta", include_str!("samples/linear-delta.toml")),
];

/// Name of the default robot: the LTH prototype consistent with Table I
/// ([`crate::calibration::TABLE_I`]).
pub const DEFAULT: &str = "lth-prototype";

/// The robot file (TOML text, with its comments) of the sample called `name`.
///
/// # Errors
/// [`ModelError::UnknownSample`] listing the available names.
pub fn text(name: &str) -> Result<&'static str, ModelError> {
    SAMPLES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| ModelError::UnknownSample {
            name: name.to_owned(),
            available: SAMPLES.map(|(n, _)| n).join(", "),
        })
}

/// The sample called `name`, validated.
///
/// # Errors
/// [`ModelError::UnknownSample`]; never fails for the names in [`SAMPLES`] (tested).
pub fn load(name: &str) -> Result<Robot, ModelError> {
    Robot::from_toml_str(text(name)?)
}

/// The LTH prototype: its non-parallel model is the non-parallel column of
/// [`crate::calibration::TABLE_I`] (assumptions in its file).
#[must_use]
pub fn lth_prototype() -> Robot {
    load("lth-prototype").expect("embedded sample is valid (tested)")
}

/// The ideal robot: its parallel model is the parallel column of
/// [`crate::calibration::TABLE_I`] (tracks parallel to x).
#[must_use]
pub fn ideal() -> Robot {
    load("ideal").expect("embedded sample is valid (tested)")
}

/// The paper's Sec. II-D test robot (tracks turned ±1°, two links ±5 mm): its plate tilts.
#[must_use]
pub fn sec2d_test() -> Robot {
    load("sec2d-test").expect("embedded sample is valid (tested)")
}

/// A printer-sized linear delta (2-2-2 layout): three vertical towers with a parallelogram pair
/// of rods per carriage (geometry in its file).
#[must_use]
pub fn linear_delta() -> Robot {
    load("linear-delta").expect("embedded sample is valid (tested)")
}
