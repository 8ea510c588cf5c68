//! The FK kernel of [`super::forward_batch`]: `chain::forward` on `L` cart positions at once.

use super::{Kernel, PoseStatus, code, finite, lanes, statuses, vectors, within, zero_failed};
use crate::robot::{ChainModel, FkSolution};

/// The per-model constants of the FK kernel.
pub(super) struct Forward {
    /// $a_i$, m.
    a: [[f64; 3]; 3],
    /// $c_i$.
    c: [[f64; 3]; 3],
    /// $L_i^2$, m².
    l2: [f64; 3],
    /// Strokes `[min, max]`, m.
    stroke: [[f64; 2]; 3],
    /// `+1` for the positive solution, `-1` for the negative one.
    sign: f64,
}

impl Forward {
    pub(super) fn new(model: &ChainModel) -> Self {
        let ch = model.chains();
        Self {
            a: std::array::from_fn(|i| ch[i].offset.into()),
            c: std::array::from_fn(|i| ch[i].c.into()),
            l2: std::array::from_fn(|i| ch[i].length * ch[i].length),
            stroke: std::array::from_fn(|i| ch[i].stroke),
            sign: match model.assembly().fk_solution {
                FkSolution::Positive => 1.0,
                FkSolution::Negative => -1.0,
            },
        }
    }
}

/// $u\cdot v$ per lane, as nalgebra's `dot` evaluates it.
#[inline(always)]
fn dot<const L: usize>(u: &[[f64; L]; 3], v: &[[f64; L]; 3]) -> [f64; L] {
    lanes(|l| u[0][l] * v[0][l] + u[1][l] * v[1][l] + u[2][l] * v[2][l])
}

impl Kernel for Forward {
    /// Trilateration as `chain::forward_both`, the same operations in the same order: the
    /// carts $s_i = a_i + c_i q_i$; $e_x = (s_2 - s_1)/d$, $d = |s_2 - s_1|$;
    /// $i = e_x\cdot(s_3 - s_1)$, $e_y = (s_3 - s_1 - i e_x)/j$; $e_z = e_x\times e_y$;
    /// $x = (L_1^2 - L_2^2 + d^2)/(2d)$, $y = (L_1^2 - L_3^2 + i^2 + j^2)/(2j) - (i/j)x$,
    /// $z = \pm\sqrt{L_1^2 - x^2 - y^2}$; TCP $= s_1 + x e_x + y e_y + z e_z$. The status is
    /// the scalar function's: a non-finite $q$, then a singular or non-closing geometry (the
    /// carts overflow, $d$ or $j$ below $10^{-9}$ of $d + |s_3 - s_1|$, $z^2 < 0$, a non-finite
    /// TCP), then the strokes.
    #[inline(always)]
    fn solve<const L: usize>(&self, q: &[[f64; L]; 3]) -> ([[f64; L]; 3], [PoseStatus; L]) {
        let (a, c, l2) = (&self.a, &self.c, &self.l2);
        let cart = |i: usize| vectors::<L>(|m, l| a[i][m] + c[i][m] * q[i][l]);
        let s = [cart(0), cart(1), cart(2)];
        let d12 = vectors::<L>(|m, l| s[1][m][l] - s[0][m][l]);
        let d13 = vectors::<L>(|m, l| s[2][m][l] - s[0][m][l]);
        let (d2, d13n2) = (dot(&d12, &d12), dot(&d13, &d13));
        let d = lanes::<L>(|l| d2[l].sqrt());
        let d13n = lanes::<L>(|l| d13n2[l].sqrt());
        let scale = lanes::<L>(|l| d[l] + d13n[l]);
        let ex = vectors::<L>(|m, l| d12[m][l] / d[l]);
        let i = dot(&ex, &d13);
        let ey_raw = vectors::<L>(|m, l| d13[m][l] - ex[m][l] * i[l]);
        let j2 = dot(&ey_raw, &ey_raw);
        let j = lanes::<L>(|l| j2[l].sqrt());
        let ey = vectors::<L>(|m, l| ey_raw[m][l] / j[l]);
        let ez = vectors::<L>(|m, l| {
            let (u, v) = ((m + 1) % 3, (m + 2) % 3);
            ex[u][l] * ey[v][l] - ex[v][l] * ey[u][l]
        });
        let xx = lanes::<L>(|l| (l2[0] - l2[1] + d[l] * d[l]) / (2.0 * d[l]));
        let yy = lanes::<L>(|l| {
            (l2[0] - l2[2] + i[l] * i[l] + j[l] * j[l]) / (2.0 * j[l]) - i[l] / j[l] * xx[l]
        });
        let zz = lanes::<L>(|l| l2[0] - xx[l] * xx[l] - yy[l] * yy[l]);
        // A select, not `max`: `zz` may be NaN (a failed lane).
        let z = lanes::<L>(|l| self.sign * if zz[l] >= 0.0 { zz[l] } else { 0.0 }.sqrt());
        let x =
            vectors::<L>(|m, l| s[0][m][l] + ex[m][l] * xx[l] + ey[m][l] * yy[l] + ez[m][l] * z[l]);
        let codes = lanes::<L>(|l| {
            let floor = if scale[l] > 1e-300 { scale[l] } else { 1e-300 };
            let closes = scale[l].is_finite()
                & (d[l] >= 1e-9 * floor)
                & (j[l] >= 1e-9 * scale[l])
                & (zz[l] >= 0.0)
                & finite(&x, l);
            if !finite(q, l) {
                code(PoseStatus::NonFinite)
            } else if !closes {
                code(PoseStatus::Singular)
            } else if !within(q, &self.stroke, l) {
                code(PoseStatus::OutOfStroke)
            } else {
                0.0
            }
        });
        (zero_failed(&x, &codes), statuses(&codes))
    }
}
