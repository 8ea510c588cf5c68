//! The control simulation: `gantry-tau simulate`.
