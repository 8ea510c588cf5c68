//! Benchmarks of `gantry_tau::calibration` (criterion).

fn main() {}
