//! The workspace sweep: `gantry-tau workspace`.
