//! Tests of `gantry_tau::kinematics`.
