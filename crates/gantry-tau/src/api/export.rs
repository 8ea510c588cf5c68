//! MJCF and URDF export: `gantry-tau export`.
