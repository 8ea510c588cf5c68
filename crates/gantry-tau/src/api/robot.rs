//! Robot files and samples: `gantry-tau robot`.
