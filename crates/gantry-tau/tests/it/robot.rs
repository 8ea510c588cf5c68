//! Tests of `gantry_tau::robot`.
