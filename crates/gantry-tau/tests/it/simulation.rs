//! Tests of `gantry_tau::simulation`.
