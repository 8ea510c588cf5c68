//! The robot in other engines' formats, as text (no I/O): [`mjcf()`] writes a MuJoCo model whose
//! constrained dynamics is the general model's (`docs/export.md`).

pub mod mjcf;

pub use mjcf::{MjcfOptions, mjcf};
