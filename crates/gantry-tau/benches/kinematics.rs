//! Benchmarks of `gantry_tau::kinematics` (criterion).

fn main() {}
