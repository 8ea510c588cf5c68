//! Validation of a robot against measurements: `gantry-tau validate`.
