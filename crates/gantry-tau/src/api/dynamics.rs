//! Inverse dynamics along a trajectory: `gantry-tau dynamics`.
