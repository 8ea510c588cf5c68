//! Time-optimal motion along a path (`gantry-tau plan`): TCP paths ([`path`]; from G-code,
//! [`gcode`], with corners blended, [`blend`]), their cart-space image through the general
//! model's inverse kinematics ([`joint_path`]), and the time-optimal parameterisation by
//! reachability analysis ([`topp`]) whose every limit is checked on the samples of the control
//! rate ([`mod@plan`]).
//!
//! The path is $q(s)$, $s\in[0, S]$ (TCP arc length, m, for TCP paths). Along it
//! $\dot q = q'\dot s$ and $\ddot q = q'\ddot s + q''\dot s^2$; with $x = \dot s^2$,
//! $u = \ddot s$ (TOPP-RA's variables, $x' = 2u$) every limit is linear in $(u, x)$ except viscous
//! friction, which is $b_v q'\sqrt{x}$ (see [`topp`]). Derivation and numbers: `docs/motion.md`.

pub mod blend;
mod check;
pub mod error;
pub mod gcode;
pub mod joint_path;
pub mod limits;
pub mod lp2;
pub mod path;
pub mod plan;
pub mod topp;

pub use error::PlanError;
pub use limits::Limits;
pub use plan::{Plan, PlanOptions, plan};
