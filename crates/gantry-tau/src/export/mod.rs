//! The robot in other engines' formats, as text (no I/O): [`mjcf()`] writes a MuJoCo model whose
//! constrained dynamics is the general model's, [`urdf()`] the open tree with its loop closures
//! listed apart (`docs/export.md`).

pub mod mjcf;
mod text;
pub mod urdf;

pub use mjcf::{MjcfOptions, mjcf};
pub use urdf::{Urdf, urdf};
