//! The IK kernel of [`super::inverse_batch`]: `chain::inverse_branch` on `L` TCPs at once.

use super::{Kernel, PoseStatus, code, finite, lanes, statuses, vectors, within, zero_failed};
use crate::robot::ChainModel;

/// The per-model constants of the IK kernel, computed as `chain::root_parts` computes them.
pub(super) struct Inverse {
    /// $a_i$, m.
    a: [[f64; 3]; 3],
    /// $c_i$.
    c: [[f64; 3]; 3],
    /// $|c_i|^2 L_i^2$ (as `cc * length * length`), m².
    cc_l2: [f64; 3],
    /// $1/|c_i|^2$.
    inv_cc: [f64; 3],
    /// $\sigma_i$: `+1` ahead, `-1` behind (the configured branch).
    sign: [f64; 3],
    /// Strokes `[min, max]`, m.
    stroke: [[f64; 2]; 3],
}

impl Inverse {
    pub(super) fn new(model: &ChainModel) -> Self {
        let ch = model.chains();
        let branch = model.assembly().ik_branch;
        let cc: [f64; 3] = std::array::from_fn(|i| ch[i].c.norm_squared());
        Self {
            a: std::array::from_fn(|i| ch[i].offset.into()),
            c: std::array::from_fn(|i| ch[i].c.into()),
            cc_l2: std::array::from_fn(|i| cc[i] * ch[i].length * ch[i].length),
            inv_cc: cc.map(|cc| 1.0 / cc),
            sign: branch.map(crate::robot::IkBranch::sign),
            stroke: std::array::from_fn(|i| ch[i].stroke),
        }
    }
}

impl Kernel for Inverse {
    /// Per chain $i$: $w = x - a_i$, $\text{disc} = |c_i|^2L_i^2 - |c_i\times w|^2$ (Lagrange's
    /// identity), $q_i = (c_i\cdot w - \sigma_i\sqrt{\text{disc}})/|c_i|^2$ — the operations of
    /// `chain::root_parts` and `inverse_branch` in their order. The status is the first failure
    /// of the scalar function: a non-finite TCP, then per chain in order a negative (or NaN)
    /// discriminant (unreachable) or an overflowed root (out of stroke), then the strokes.
    #[inline(always)]
    fn solve<const L: usize>(&self, x: &[[f64; L]; 3]) -> ([[f64; L]; 3], [PoseStatus; L]) {
        // The first failure wins: chain 1 before 2 before 3, and within a chain the
        // discriminant before the root; then the strokes; a non-finite TCP above all.
        let mut failure = [0.0; L];
        let mut q = [[0.0; L]; 3];
        for i in 0..3 {
            let (a, c) = (&self.a[i], &self.c[i]);
            let w = vectors::<L>(|m, l| x[m][l] - a[m]);
            // c·w and c × w as nalgebra's `dot` and `cross` evaluate them.
            let cw = lanes::<L>(|l| c[0] * w[0][l] + c[1] * w[1][l] + c[2] * w[2][l]);
            let cross = vectors::<L>(|m, l| {
                let (u, v) = ((m + 1) % 3, (m + 2) % 3);
                c[u] * w[v][l] - c[v] * w[u][l]
            });
            let disc = lanes::<L>(|l| {
                let n2 = cross[0][l] * cross[0][l]
                    + cross[1][l] * cross[1][l]
                    + cross[2][l] * cross[2][l];
                self.cc_l2[i] - n2
            });
            // A select, not `max`: `disc` may be NaN (a failed lane) and `max` costs more.
            let r = lanes::<L>(|l| if disc[l] >= 0.0 { disc[l] } else { 0.0 }.sqrt());
            q[i] = lanes(|l| (cw[l] - self.sign[i] * r[l]) * self.inv_cc[i]);
            failure = lanes(|l| {
                if failure[l] != 0.0 {
                    failure[l]
                } else if !(disc[l] >= 0.0) {
                    code(PoseStatus::Unreachable)
                } else if !q[i][l].is_finite() {
                    code(PoseStatus::OutOfStroke)
                } else {
                    0.0
                }
            });
        }
        let codes = lanes::<L>(|l| {
            if !finite(x, l) {
                code(PoseStatus::NonFinite)
            } else if failure[l] != 0.0 {
                failure[l]
            } else if !within(&q, &self.stroke, l) {
                code(PoseStatus::OutOfStroke)
            } else {
                0.0
            }
        });
        (zero_failed(&q, &codes), statuses(&codes))
    }
}
