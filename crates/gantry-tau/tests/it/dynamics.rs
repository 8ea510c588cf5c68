//! Tests of `gantry_tau::dynamics`.
