//! Which combinations of the general model's parameters a campaign identifies, in words.
//!
//! The identification Jacobian scaled by the prior σ's, $J_s = J D$ ($D =
//! \operatorname{diag}\sigma$), has singular values $s_1 \ge \dots$ and right singular vectors
//! $v_i$ (from the eigenvalues of $J_s^TJ_s$); its numerical rank $r$ (singular values above
//! `tolerance`$\cdot s_1$) is the number of identifiable combinations, $V_r = [v_1 \dots v_r]$
//! spans them. A combination $g = c^T\theta_s$ of the scaled parameters $\theta_s = D^{-1}\theta$
//! is identifiable (estimable) exactly when $c \in \operatorname{span} V_r$; its standard deviation
//! is then $\hat\sigma \sqrt{c^T V_r \Lambda_r^{-1} V_r^T c}$ with $\Lambda_r =
//! \operatorname{diag}(s_i^2)$.
//!
//! The report goes through natural groups of parameters (the lengths of a cluster, one axis of
//! a cluster's joints with its track origin, a track's direction, scale and zero, the tracker
//! frame): for group $G$ the singular vectors of $E_G^T V_r$ ($E_G$ the group's columns of the
//! identity) with singular value 1 are the group's identifiable combinations, those with 0 the
//! combinations the data cannot see at all (gauges, and the joint splits visible only through a
//! plate rotation); the identifiable ones are then rotated to the principal axes of their
//! covariance, so that "the mean of L4 and L5" (small σ) and "L4 − L5" (large σ) appear as such.

mod catalog;
mod groups;
mod report;
mod subspace;

pub use report::{Combination, GeneralIdentifiability, STRUCTURED, Status};
pub use subspace::{Subspace, eigen_basis, subspace_of, subspace_of_normal};
