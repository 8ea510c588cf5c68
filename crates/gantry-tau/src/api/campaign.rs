//! Synthetic campaigns and pose design: `gantry-tau campaign`.
