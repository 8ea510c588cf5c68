//! The paper's figures built from gantry-tau result types: Fig. 5 ([`fig5`]: validation errors)
//! and Figs. 7–8 ([`control`]: the time series of a simulation log), and the workspace slice
//! ([`workspace`]: conditioning over one layer of a reachability sweep).

pub mod control;
pub mod fig5;
pub mod workspace;
