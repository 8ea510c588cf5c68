//! The paper's figures built from gantry-tau result types: Fig. 5 ([`fig5`]: validation errors)
//! and Figs. 7–8 ([`control`]: the time series of a simulation log), the workspace views
//! ([`workspace`]: conditioning over three slices of a reachability sweep) and a drawing of the
//! robot at one configuration ([`robot`]), the last two in the views of [`view`].

pub mod control;
pub mod fig5;
pub mod plan;
pub mod robot;
pub mod track_maps;
pub mod view;
pub mod workspace;
