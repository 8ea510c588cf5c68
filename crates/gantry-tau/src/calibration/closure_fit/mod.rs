//! The closure-residual problems of the per-chain calibration, as normal equations
//! ([`super::normal_lm`]).
//!
//! For chain $i$ and pose $k$: $r_{ik} = s_k\,(L_i^2 - |\Delta_{ik}|^2)$,
//! $\Delta_{ik} = x_k - a_i - c_i q_{ik}$ [Dressler2007, eq. (15)] with T5 fixed, $s_k$ the square
//! root of the pose's weight (normalised to mean 1 over the poses used). Its gradient row:
//! $\partial r/\partial L_i = 2 s L_i$, $\partial r/\partial a_i = 2 s \Delta$,
//! $\partial r/\partial w = 2 s q\, \Delta^T \partial c/\partial w$ for the track parameters $w$.
//!
//! - [`ChainFit`]: one chain, $(L_i, a_i, w_i)$ — the non-parallel model ($c_i$ free, or by two
//!   angles at a fixed scale) or the parallel model with a given $c$.
//! - [`JointParallelFit`]: the parallel model with its common $c$ fitted jointly with all three
//!   chains' $(L_i, a_i)$: 12 + 3 (or 12 + 2 at a fixed scale) parameters, each residual row
//!   touching only its chain's 4 and the shared ones, accumulated block-wise.

mod fits;
mod normal;
mod poses;
#[cfg(test)]
mod tests;
mod track;

pub(crate) use fits::{ChainFit, JointParallelFit, chain_point, joint_point};
pub(crate) use normal::{Reference, reference};
pub(crate) use poses::Poses;
pub(crate) use track::{Track, basis};
