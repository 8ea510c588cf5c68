//! The exact sums at a solution ([`Reference`]) and the normal equations of one chain from the
//! moment sums.

use super::poses::Poses;
use crate::calibration::normal_lm::Normal;
use crate::math::Vec3;
use nalgebra::{SMatrix, SVector};

/// The residuals of one chain at one point $(L_0, a_0, c_0)$, summed pose by pose: the exact
/// reference from which [`chain_normal`] gets $V$ and $J^Tr$ at any other point.
///
/// The residual is linear in the features, $r = s\,(\vartheta^T\varphi - |x|^2)$ with
/// $\varphi = (1, x, q x, q, q^2)$ and
/// $\vartheta = (L^2 - |a|^2,\ 2a,\ 2c,\ -2a^Tc,\ -|c|^2)$, so with
/// $\delta\vartheta = \vartheta - \vartheta_0$, $r = r_0 + s\,\varphi^T\delta\vartheta$ and
/// $V = V_0 + 2\,\delta\vartheta^T g_0 + \delta\vartheta^T H \delta\vartheta$,
/// $\sum_k s_k r_k \varphi_k = g_0 + H\,\delta\vartheta$, where $g_0 = \sum s r_0 \varphi$ and
/// $H = \sum s^2 \varphi\varphi^T$ (the moments of [`Poses`]). These are identities, not a
/// model: only $V_0$ and $g_0$ need the poses, and the terms in $\delta\vartheta$ are small
/// where the fit moves (the residuals, small differences of large numbers, are never formed
/// from the moments alone).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reference {
    /// $(L_0, a_0, c_0)$.
    at: (f64, Vec3, Vec3),
    /// $V_0 = \sum r_0^2$.
    pub cost: f64,
    /// $g_0 = \sum_k s_k r_{0k} \varphi_k$.
    g: SVector<f64, 9>,
}

/// The [`Reference`] of chain `chain` at $(L, a, c)$: one pass over the poses.
pub(crate) fn reference(poses: &Poses, chain: usize, (l, a, c): (f64, Vec3, Vec3)) -> Reference {
    // The ten sums $(V, \sum t, \sum t x, \sum t q x, \sum t q, \sum t q^2)$ in
    // [`SUM_LANES`] lanes of poses side by side (vectorised), added in a fixed order.
    let mut acc = [[0.0; SUM_LANES]; 10];
    let [xs, ys, zs] = &poses.x;
    let (qs, ss) = (&poses.q[chain], &poses.s);
    let n = poses.len();
    let whole = n - n % SUM_LANES;
    for k in (0..whole).step_by(SUM_LANES) {
        let lane = |v: &[f64]| -> [f64; SUM_LANES] { std::array::from_fn(|j| v[k + j]) };
        add_terms(
            &mut acc,
            [lane(xs), lane(ys), lane(zs)],
            lane(qs),
            lane(ss),
            (l, a, c),
        );
    }
    for k in whole..n {
        let mut one = [[0.0; 1]; 10];
        add_terms(
            &mut one,
            [[xs[k]], [ys[k]], [zs[k]]],
            [qs[k]],
            [ss[k]],
            (l, a, c),
        );
        for (acc, one) in acc.iter_mut().zip(one) {
            acc[0] += one[0];
        }
    }
    let sums: [f64; 10] = std::array::from_fn(|k| acc[k].iter().sum());
    Reference {
        at: (l, a, c),
        cost: sums[0],
        g: SVector::<f64, 9>::from_column_slice(&sums[1..]),
    }
}

/// Adds the terms of [`reference`]'s sums of `L` poses (TCP `x` by coordinate, carts `q`,
/// $s$) to the lanes `acc`.
#[inline(always)]
fn add_terms<const L: usize>(
    acc: &mut [[f64; L]; 10],
    x: [[f64; L]; 3],
    q: [f64; L],
    s: [f64; L],
    (l, a, c): (f64, Vec3, Vec3),
) {
    let d: [[f64; L]; 3] =
        std::array::from_fn(|m| std::array::from_fn(|j| x[m][j] - a[m] - c[m] * q[j]));
    let r: [f64; L] = std::array::from_fn(|j| {
        s[j] * (l * l - (d[0][j] * d[0][j] + d[1][j] * d[1][j] + d[2][j] * d[2][j]))
    });
    let t: [f64; L] = std::array::from_fn(|j| s[j] * r[j]);
    let tq: [f64; L] = std::array::from_fn(|j| t[j] * q[j]);
    for j in 0..L {
        let terms = [
            r[j] * r[j],
            t[j],
            x[0][j] * t[j],
            x[1][j] * t[j],
            x[2][j] * t[j],
            x[0][j] * tq[j],
            x[1][j] * tq[j],
            x[2][j] * tq[j],
            tq[j],
            tq[j] * q[j],
        ];
        for (acc, term) in acc.iter_mut().zip(terms) {
            acc[j] += term;
        }
    }
}

/// Lanes of the pose sums in [`reference`].
const SUM_LANES: usize = 2;

/// $\vartheta(L, a, c) - \vartheta(L_0, a_0, c_0)$ from the parameter differences (no
/// cancellation of the large $\vartheta$ themselves).
fn theta_change((l, a, c): (f64, Vec3, Vec3), (l0, a0, c0): (f64, Vec3, Vec3)) -> SVector<f64, 9> {
    let (dl, da, dc) = (l - l0, a - a0, c - c0);
    let mut d = SVector::<f64, 9>::zeros();
    d[0] = (l + l0) * dl - (a + a0).dot(&da);
    for m in 0..3 {
        d[1 + m] = 2.0 * da[m];
        d[4 + m] = 2.0 * dc[m];
    }
    d[7] = -2.0 * (da.dot(&c) + a0.dot(&dc));
    d[8] = -(c + c0).dot(&dc);
    d
}

/// Chain `chain`'s residuals at $(L, a, c)$ with the track parameters' columns `dc`
/// ($M = 4 + K$ local parameters $(L, a_x, a_y, a_z, w_1..w_K)$): $V$, $J^TJ$ and $J^Tr$, from
/// the exact sums at `reference` (see [`Reference`]) — no pass over the poses.
///
/// With $D = \partial\vartheta/\partial p$ (9×M) the rows of $J$ are $s\,\varphi^T D$, so
/// $J^TJ = D^T H D$ and $J^Tr = D^T (g_0 + H\,\delta\vartheta)$ — exact, and independent of
/// the number of poses.
pub(super) fn chain_normal<const M: usize>(
    poses: &Poses,
    chain: usize,
    reference: &Reference,
    (l, a, c): (f64, Vec3, Vec3),
    dc: &[Vec3; 3],
) -> Normal<M> {
    let h = &poses.moments[chain];
    let delta = theta_change((l, a, c), reference.at);
    let h_delta = h * delta;
    let cost = reference.cost + 2.0 * delta.dot(&reference.g) + delta.dot(&h_delta);
    let g = reference.g + h_delta;
    let mut dm = SMatrix::<f64, 9, M>::zeros();
    dm[(0, 0)] = 2.0 * l;
    for m in 0..3 {
        dm[(0, 1 + m)] = -2.0 * a[m];
        dm[(1 + m, 1 + m)] = 2.0;
        dm[(7, 1 + m)] = -2.0 * c[m];
    }
    for j in 4..M {
        let col = dc[j - 4];
        for m in 0..3 {
            dm[(4 + m, j)] = 2.0 * col[m];
        }
        dm[(7, j)] = -2.0 * a.dot(&col);
        dm[(8, j)] = -2.0 * c.dot(&col);
    }
    Normal {
        cost,
        parts: [0.0; 3],
        jtj: dm.transpose() * h * dm,
        jtr: dm.transpose() * g,
    }
}
