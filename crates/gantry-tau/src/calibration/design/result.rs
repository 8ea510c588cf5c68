//! What a design reports: the observability of a pose set ([`Observability`]) and the chosen
//! poses ([`Design`]).

use serde::Serialize;

/// Observability indices of a pose set (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Observability {
    /// Number of poses $N$.
    pub poses: usize,
    /// Dimension $r$ of the identifiable subspace the indices are computed in.
    pub rank: usize,
    /// $O_1 = (\prod s_i)^{1/r}/\sqrt N$, m (the scaled Jacobian's singular values are metres
    /// of measurement per prior σ).
    #[serde(rename = "o1_m")]
    pub o1: f64,
    /// $O_2 = s_1/s_r$, the condition number (`inf` when $s_r = 0$).
    pub o2_condition_number: f64,
    /// $O_3 = s_r$, m.
    #[serde(rename = "o3_min_singular_value_m")]
    pub o3_min_singular_value: f64,
    /// $O_4 = s_r^2/s_1$, m.
    #[serde(rename = "o4_noise_amplification_m")]
    pub o4_noise_amplification: f64,
    /// $\log\det$ of $J_s^TJ_s$ in the subspace, $2\sum\log s_i$ with $s_i$ in m (`-inf` when
    /// singular).
    pub log_det: f64,
}

/// A designed pose set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Design {
    /// Indices of the chosen candidates, in the order they were chosen (always as many as
    /// requested).
    pub selected: Vec<usize>,
    /// The indices of the chosen set.
    pub design: Observability,
    /// The indices of the whole candidate set.
    pub candidates: Observability,
}
