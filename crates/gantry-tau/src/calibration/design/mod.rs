//! Calibration-pose design: observability indices of a pose set, and the greedy D-optimal choice
//! of $N$ poses from a candidate set, so that a lab measures fewer poses for the same accuracy.
//!
//! Everything is computed on the σ-scaled identification Jacobian $J_s$ (rows: the measured
//! coordinates of each pose; columns: the parameters times their prior σ, e.g.
//! [`super::general_jacobian::identification_jacobian`]) restricted to its identifiable
//! subspace: with $V_r$ the $r$ right singular vectors of the *candidate set's* $J_s$ above the
//! rank tolerance, a pose set is judged by the singular values $s_1 \ge \dots \ge s_r$ of
//! $J_s V_r$ (the gauges and the splits no pose can see are left out, so they do not make every
//! set look singular).
//!
//! Observability indices [Borm & Menq 1991; Nahvi & Hollerbach 1996], for $N$ poses:
//! - $O_1 = (s_1 s_2 \cdots s_r)^{1/r} / \sqrt N$ — the D-optimality criterion (volume of the
//!   confidence ellipsoid), per pose;
//! - $O_2 = s_1/s_r$ — the condition number (the O2; Borm–Menq use its inverse);
//! - $O_3 = s_r$ — the minimum singular value (the worst-determined combination);
//! - $O_4 = s_r^2/s_1$ — the noise amplification index.
//!
//! The design maximises $\log\det(J_s^TJ_s)$ in the subspace greedily: starting from a small
//! ridge $\varepsilon I$, each step adds the candidate $k$ with the largest gain
//! $\log\det(I_m + B_k M^{-1} B_k^T)$ ($B_k$ the candidate's $m$ rows of $J_s V_r$, $M$ the
//! information so far), and every candidate's $B_k M^{-1} B_k^T$ is updated by the rank-$m$
//! Woodbury identity — $9r$ multiply-adds per candidate and step for $m = 3$.

mod error;
mod greedy;
mod observability;
mod options;
mod result;
#[cfg(test)]
mod tests;

pub use error::DesignError;
pub use greedy::{design_d_optimal, design_general, pose_rows, random_subset};
pub use observability::{general_observability, observability};
pub use options::{DesignOptions, RANK_TOLERANCE_RANGE, RIDGE_RANGE};
pub use result::{Design, Observability};
