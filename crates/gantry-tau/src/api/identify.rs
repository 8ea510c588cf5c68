//! Dynamic identification and excitation design: `gantry-tau identify`.
