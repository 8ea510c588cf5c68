//! The FK kernel of [`super::forward_batch`]: `chain::forward`, one pose at a time in a vectorised loop.

use super::{Kernel, PoseStatus, code, finite, select, within};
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

/// $u\cdot v$, as nalgebra's `dot` evaluates it.
#[inline(always)]
fn dot(u: &[f64; 3], v: &[f64; 3]) -> f64 {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

/// $u - v$.
#[inline(always)]
fn sub(u: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    [u[0] - v[0], u[1] - v[1], u[2] - v[2]]
}

impl Kernel for Forward {
    /// Trilateration as `chain::forward_both`, the same operations in the same order: the
    /// carts $s_i = a_i + c_i q_i$; $e_x = (s_2 - s_1)/d$, $d = |s_2 - s_1|$ (each division
    /// by $d$ or $j$ a product with its reciprocal, as there);
    /// $i = e_x\cdot(s_3 - s_1)$, $e_y = (s_3 - s_1 - i e_x)/j$; $e_z = e_x\times e_y$;
    /// $x = (L_1^2 - L_2^2 + d^2)/(2d)$, $y = (L_1^2 - L_3^2 + i^2 + j^2)/(2j) - (i/j)x$,
    /// $z = \pm\sqrt{L_1^2 - x^2 - y^2}$; TCP $= s_1 + x e_x + y e_y + z e_z$. The status is
    /// the scalar function's: a non-finite $q$, then a singular or non-closing geometry (the
    /// carts overflow, $d$ or $j$ below $10^{-9}$ of $d + |s_3 - s_1|$, $z^2 < 0$, a non-finite
    /// TCP), then the strokes.
    #[inline(always)]
    fn solve(&self, q: &[f64; 3]) -> ([f64; 3], f64) {
        let (a, c, l2) = (&self.a, &self.c, &self.l2);
        let cart = |i: usize| {
            [
                a[i][0] + c[i][0] * q[i],
                a[i][1] + c[i][1] * q[i],
                a[i][2] + c[i][2] * q[i],
            ]
        };
        let s = [cart(0), cart(1), cart(2)];
        let d12 = sub(&s[1], &s[0]);
        let d13 = sub(&s[2], &s[0]);
        let d = dot(&d12, &d12).sqrt();
        let d13n = dot(&d13, &d13).sqrt();
        let scale = d + d13n;
        let inv_d = 1.0 / d;
        let ex = d12.map(|v| v * inv_d);
        let i = dot(&ex, &d13);
        let ey_raw = [d13[0] - ex[0] * i, d13[1] - ex[1] * i, d13[2] - ex[2] * i];
        let j = dot(&ey_raw, &ey_raw).sqrt();
        let inv_j = 1.0 / j;
        let ey = ey_raw.map(|v| v * inv_j);
        let ez = [
            ex[1] * ey[2] - ex[2] * ey[1],
            ex[2] * ey[0] - ex[0] * ey[2],
            ex[0] * ey[1] - ex[1] * ey[0],
        ];
        let xx = (l2[0] - l2[1] + d * d) * (0.5 * inv_d);
        let yy = (l2[0] - l2[2] + i * i + j * j) * (0.5 * inv_j) - i * inv_j * xx;
        let zz = l2[0] - xx * xx - yy * yy;
        // A select, not `max`: `zz` may be NaN (a failed pose).
        let z = self.sign * select(zz >= 0.0, zz, 0.0).sqrt();
        let x: [f64; 3] = std::array::from_fn(|m| s[0][m] + ex[m] * xx + ey[m] * yy + ez[m] * z);
        let floor = select(scale > 1e-300, scale, 1e-300);
        // Each test a 0/1 factor (a chain of `&` becomes branches).
        let pass = |t: bool| select(t, 1.0, 0.0);
        let closes = pass(scale.is_finite())
            * pass(d >= 1e-9 * floor)
            * pass(j >= 1e-9 * scale)
            * pass(zz >= 0.0)
            * pass(finite(&x));
        let strokes = select(within(q, &self.stroke), 0.0, code(PoseStatus::OutOfStroke));
        let solved = select(closes == 1.0, strokes, code(PoseStatus::Singular));
        (x, select(finite(q), solved, code(PoseStatus::NonFinite)))
    }
}
