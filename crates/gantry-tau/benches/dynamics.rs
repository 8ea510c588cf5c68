//! Benchmarks of `gantry_tau::dynamics` (criterion).

fn main() {}
