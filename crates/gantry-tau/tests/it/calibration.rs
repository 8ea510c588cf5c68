//! Tests of `gantry_tau::calibration`.
