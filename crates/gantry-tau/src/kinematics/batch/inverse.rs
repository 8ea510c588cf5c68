//! The IK kernel of [`super::inverse_batch`]: `chain::inverse_branch`, one TCP at a time in a vectorised loop.

use super::{Kernel, PoseStatus, code, finite, select, within};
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

impl Inverse {
    /// Chain `i` of the kernel: its root $q_i$ and its failure code (`0` solved, else
    /// unreachable before an overflowed root), computed without a branch.
    #[inline(always)]
    fn chain(&self, i: usize, x: &[f64; 3]) -> (f64, f64) {
        let (a, c) = (&self.a[i], &self.c[i]);
        let w = [x[0] - a[0], x[1] - a[1], x[2] - a[2]];
        // c·w and c × w as nalgebra's `dot` and `cross` evaluate them.
        let cw = c[0] * w[0] + c[1] * w[1] + c[2] * w[2];
        let cross = [
            c[1] * w[2] - c[2] * w[1],
            c[2] * w[0] - c[0] * w[2],
            c[0] * w[1] - c[1] * w[0],
        ];
        let n2 = cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2];
        let disc = self.cc_l2[i] - n2;
        // A select, not `max`: `disc` may be NaN (a failed pose) and `max` costs more.
        let r = select(disc >= 0.0, disc, 0.0).sqrt();
        let q = (cw - self.sign[i] * r) * self.inv_cc[i];
        let overflow = select(q.is_finite(), 0.0, code(PoseStatus::OutOfStroke));
        (
            q,
            select(disc >= 0.0, overflow, code(PoseStatus::Unreachable)),
        )
    }
}

impl Kernel for Inverse {
    /// Per chain $i$: $w = x - a_i$, $\text{disc} = |c_i|^2L_i^2 - |c_i\times w|^2$ (Lagrange's
    /// identity), $q_i = (c_i\cdot w - \sigma_i\sqrt{\text{disc}})/|c_i|^2$ — the operations of
    /// `chain::root_parts` and `inverse_branch` in their order. The status is the first failure
    /// of the scalar function: a non-finite TCP, then per chain in order a negative (or NaN)
    /// discriminant (unreachable) or an overflowed root (out of stroke), then the strokes.
    #[inline(always)]
    fn solve(&self, x: &[f64; 3]) -> ([f64; 3], f64) {
        let (q0, f0) = self.chain(0, x);
        let (q1, f1) = self.chain(1, x);
        let (q2, f2) = self.chain(2, x);
        let q = [q0, q1, q2];
        let chains = select(f0 != 0.0, f0, select(f1 != 0.0, f1, f2));
        let strokes = select(within(&q, &self.stroke), 0.0, code(PoseStatus::OutOfStroke));
        let solved = select(chains != 0.0, chains, strokes);
        (q, select(finite(x), solved, code(PoseStatus::NonFinite)))
    }
}
