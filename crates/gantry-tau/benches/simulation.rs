//! Benchmarks of `gantry_tau::simulation` (criterion).

fn main() {}
