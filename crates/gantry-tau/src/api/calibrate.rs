//! The calibration study: `gantry-tau calibrate`.
