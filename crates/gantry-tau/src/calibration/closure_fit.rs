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

use nalgebra::{SMatrix, SVector};

use super::data::Measurement;
use super::normal_lm::{Normal, NormalEquations};
use super::robust::normalised_sqrt_weights;
use crate::math::Vec3;

/// The poses a fit uses: TCP (measurement frame, m), cart positions (m) and $s_k$, a column per
/// coordinate (the sums over poses run over contiguous slices).
#[derive(Clone, Debug, Default)]
pub(crate) struct Poses {
    /// $x_k$ by coordinate.
    x: [Vec<f64>; 3],
    /// $q_{ik}$ by chain.
    q: [Vec<f64>; 3],
    s: Vec<f64>,
    /// Per chain, the moments $\sum_k s_k^2 \varphi_k \varphi_k^T$ of the features
    /// $\varphi = (1, x, q x, q, q^2)$ (see [`chain_normal`]).
    moments: [SMatrix<f64, 9, 9>; 3],
}

impl Poses {
    /// The measurements whose `use_it` flag is set, with $s_k = \sqrt{w_k/\bar w}$ ($\bar w$ the
    /// mean weight of those used). The weights must be finite and positive (checked by
    /// [`super::per_chain::sqrt_weights`]).
    pub(crate) fn new(data: &[Measurement], use_it: &[bool]) -> Self {
        let used: Vec<&Measurement> = data
            .iter()
            .zip(use_it)
            .filter(|(_, u)| **u)
            .map(|(m, _)| m)
            .collect();
        let x = std::array::from_fn(|i| used.iter().map(|m| m.tcp[i]).collect());
        let q = std::array::from_fn(|i| used.iter().map(|m| m.q[i]).collect());
        let s = normalised_sqrt_weights(used.iter().copied());
        let sums = MomentSums::of(&x, &q, &s);
        Self {
            x,
            q,
            s,
            moments: std::array::from_fn(|i| sums.moments(i)),
        }
    }

    /// Number of poses.
    pub(crate) fn len(&self) -> usize {
        self.s.len()
    }
}

/// The distinct monomials of the moments $\sum_k w_k \varphi_k \varphi_k^T$,
/// $\varphi = (1, x, q x, q, q^2)$: every entry is $\sum_k w_k q_k^d\, \beta_k$ with $\beta$ one of
/// $(1, x_a, x_a x_b)$ (10 values, shared by the chains) and $d \le 4$ — 10 sums shared by the
/// chains and 25 per chain instead of 45 per chain.
#[derive(Default)]
struct MomentSums {
    /// $\sum w \beta$ ($\beta = 1, x, y, z, xx, xy, xz, yy, yz, zz$).
    base: [f64; 10],
    /// Per chain $\sum w q \beta$, $\sum w q^2 \beta$.
    q1: [[f64; 10]; 3],
    q2: [[f64; 10]; 3],
    /// Per chain $\sum w q^3 (1, x)$ and $\sum w q^4$.
    q3: [[f64; 4]; 3],
    q4: [f64; 3],
}

/// Independent partial sums of [`dot`] and [`lane_sum`]: enough to hide the latency of the
/// additions (the order of the additions is fixed, so the result is deterministic).
const LANES: usize = 8;

/// The lanes' total.
fn total(lanes: &[f64; LANES], tail: f64) -> f64 {
    let half: [f64; 4] = std::array::from_fn(|j| lanes[j] + lanes[j + 4]);
    ((half[0] + half[1]) + (half[2] + half[3])) + tail
}

/// $\sum_k a_k b_k$ in [`LANES`] lanes (vectorised).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(a, b)| a * b)
        .sum();
    let mut lanes = [0.0; LANES];
    for (a, b) in ca.zip(cb) {
        for j in 0..LANES {
            lanes[j] += a[j] * b[j];
        }
    }
    total(&lanes, tail)
}

/// $\sum_k a_k$ in [`LANES`] lanes.
fn lane_sum(a: &[f64]) -> f64 {
    let chunks = a.chunks_exact(LANES);
    let tail: f64 = chunks.remainder().iter().sum();
    let mut lanes = [0.0; LANES];
    for c in chunks {
        for j in 0..LANES {
            lanes[j] += c[j];
        }
    }
    total(&lanes, tail)
}

/// The index in $\beta$ of $x_a x_b$.
const fn product(a: usize, b: usize) -> usize {
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    [[4, 5, 6], [5, 7, 8], [6, 8, 9]][a][b]
}

impl MomentSums {
    /// The sums over the poses (`x`, `q` by coordinate, $s_k = \sqrt{w_k}$) as dot products of
    /// the columns $w q^d$ ($d \le 4$) with the columns $\beta$ (85 vectorised dot products
    /// instead of 85 running sums per pose).
    fn of(x: &[Vec<f64>; 3], q: &[Vec<f64>; 3], s: &[f64]) -> Self {
        let w: Vec<f64> = s.iter().map(|s| s * s).collect();
        let products: [Vec<f64>; 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
            .map(|(a, c)| x[a].iter().zip(&x[c]).map(|(a, c)| a * c).collect());
        // $\beta_1 … \beta_9$ ($\beta_0 = 1$: its sums are sums of the weights).
        let beta: [&[f64]; 9] = [
            &x[0],
            &x[1],
            &x[2],
            &products[0],
            &products[1],
            &products[2],
            &products[3],
            &products[4],
            &products[5],
        ];
        let sums = |weights: &[f64], count: usize| -> [f64; 10] {
            let mut out = [0.0; 10];
            out[0] = lane_sum(weights);
            for k in 1..count {
                out[k] = dot(weights, beta[k - 1]);
            }
            out
        };
        let mut out = Self {
            base: sums(&w, 10),
            ..Self::default()
        };
        let times =
            |v: &[f64], q: &[f64]| -> Vec<f64> { v.iter().zip(q).map(|(v, q)| v * q).collect() };
        for i in 0..3 {
            let wq = times(&w, &q[i]);
            let wq2 = times(&wq, &q[i]);
            let wq3 = times(&wq2, &q[i]);
            out.q1[i] = sums(&wq, 10);
            out.q2[i] = sums(&wq2, 10);
            let q3 = sums(&wq3, 4);
            out.q3[i] = [q3[0], q3[1], q3[2], q3[3]];
            out.q4[i] = dot(&wq3, &q[i]);
        }
        out
    }

    /// Chain `i`'s 9×9 moment matrix.
    fn moments(&self, i: usize) -> SMatrix<f64, 9, 9> {
        let (q1, q2, q3) = (&self.q1[i], &self.q2[i], &self.q3[i]);
        let mut h = SMatrix::<f64, 9, 9>::zeros();
        h[(0, 0)] = self.base[0];
        h[(0, 7)] = q1[0];
        h[(0, 8)] = q2[0];
        h[(7, 7)] = q2[0];
        h[(7, 8)] = q3[0];
        h[(8, 8)] = self.q4[i];
        for a in 0..3 {
            h[(0, 1 + a)] = self.base[1 + a];
            h[(0, 4 + a)] = q1[1 + a];
            h[(1 + a, 7)] = q1[1 + a];
            h[(1 + a, 8)] = q2[1 + a];
            h[(4 + a, 7)] = q2[1 + a];
            h[(4 + a, 8)] = q3[1 + a];
            for b in 0..3 {
                let ab = product(a, b);
                h[(1 + a, 1 + b)] = self.base[ab];
                h[(1 + a, 4 + b)] = q1[ab];
                h[(4 + a, 4 + b)] = q2[ab];
            }
        }
        SMatrix::from_fn(|r, c| if r <= c { h[(r, c)] } else { h[(c, r)] })
    }
}

/// How a track vector $c$ depends on its parameters $w$.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Track {
    /// $c$ fixed (no parameters).
    Given(Vec3),
    /// $c = w$ (three parameters: direction and scale).
    Free,
    /// $c = s\,(\cos\phi\cos\theta\, e_1 + \cos\phi\sin\theta\, e_2 + \sin\phi\, e_3)$,
    /// $w = (\theta, \phi)$, the scale $s$ fixed, $e_1$ along the initial direction.
    Angles {
        /// $e_1, e_2, e_3$.
        basis: [Vec3; 3],
        /// $s$.
        scale: f64,
    },
}

impl Track {
    /// Number of parameters.
    pub(crate) fn dims(&self) -> usize {
        match self {
            Self::Given(_) => 0,
            Self::Free => 3,
            Self::Angles { .. } => 2,
        }
    }

    /// The initial parameters for an initial vector `c0` (the one `Angles` was built around).
    pub(crate) fn start(&self, c0: &Vec3) -> [f64; 3] {
        match self {
            Self::Free => [c0.x, c0.y, c0.z],
            Self::Given(_) | Self::Angles { .. } => [0.0; 3],
        }
    }

    /// $c(w)$ and the columns $\partial c/\partial w_j$.
    pub(crate) fn eval(&self, w: &[f64]) -> (Vec3, [Vec3; 3]) {
        match *self {
            Self::Given(c) => (c, [Vec3::zeros(); 3]),
            Self::Free => (
                Vec3::new(w[0], w[1], w[2]),
                [Vec3::x(), Vec3::y(), Vec3::z()],
            ),
            Self::Angles { basis: e, scale } => {
                let (st, ct) = w[0].sin_cos();
                let (sp, cp) = w[1].sin_cos();
                let u = e[0] * (cp * ct) + e[1] * (cp * st) + e[2] * sp;
                let du_th = (e[1] * ct - e[0] * st) * cp;
                let du_ph = -(e[0] * ct + e[1] * st) * sp + e[2] * cp;
                (u * scale, [du_th * scale, du_ph * scale, Vec3::zeros()])
            }
        }
    }

    /// The parameter names (`c_x`, … or `theta`, `phi`).
    pub(crate) fn names(&self) -> &'static [&'static str] {
        match self {
            Self::Given(_) => &[],
            Self::Free => &["c_x", "c_y", "c_z"],
            Self::Angles { .. } => &["theta", "phi"],
        }
    }
}

/// Orthonormal basis with `e[0]` along `u`.
pub(crate) fn basis(u: &Vec3) -> [Vec3; 3] {
    let e0 = u.normalize();
    let helper = if e0.z.abs() < 0.9 {
        Vec3::z()
    } else {
        Vec3::x()
    };
    let e2 = e0.cross(&helper).cross(&e0).normalize();
    let e1 = e2.cross(&e0);
    [e0, e1, e2]
}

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
fn chain_normal<const M: usize>(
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

/// One chain's problem, parameters $(L, a_x, a_y, a_z, w)$ with $N = 4 + $ `track.dims()`.
pub(crate) struct ChainFit<'a> {
    pub poses: &'a Poses,
    pub chain: usize,
    pub track: Track,
    /// The exact sums at a point near the solution (see [`Reference`]).
    pub reference: Reference,
}

/// $(L, a, c)$ of one chain's parameters `p` $= (L, a, w)$.
pub(crate) fn chain_point(track: &Track, p: &[f64]) -> (f64, Vec3, Vec3) {
    (p[0], Vec3::new(p[1], p[2], p[3]), track.eval(&p[4..]).0)
}

impl<const N: usize> NormalEquations<N> for ChainFit<'_> {
    fn normal(&self, p: &SVector<f64, N>) -> Option<Normal<N>> {
        debug_assert_eq!(N, 4 + self.track.dims());
        let (c, dc) = self.track.eval(&p.as_slice()[4..]);
        let a = Vec3::new(p[1], p[2], p[3]);
        Some(chain_normal::<N>(
            self.poses,
            self.chain,
            &self.reference,
            (p[0], a, c),
            &dc,
        ))
    }
    fn num_residuals(&self) -> usize {
        self.poses.len()
    }
}

/// The parallel model with the common track vector fitted: parameters
/// $(L_1, a_1, L_2, a_2, L_3, a_3, w)$, $N = 12 + $ `track.dims()`.
pub(crate) struct JointParallelFit<'a> {
    pub poses: &'a Poses,
    pub track: Track,
    /// Per chain, the exact sums at a point near the solution (see [`Reference`]).
    pub references: [Reference; 3],
}

/// $(L_i, a_i)$ per chain and the common $c$ of the joint parameters `p` $= (L_1, a_1, …, w)$.
pub(crate) fn joint_point(track: &Track, p: &[f64]) -> ([(f64, Vec3); 3], Vec3) {
    let chains = std::array::from_fn(|i| {
        let b = 4 * i;
        (p[b], Vec3::new(p[b + 1], p[b + 2], p[b + 3]))
    });
    (chains, track.eval(&p[12..]).0)
}

impl JointParallelFit<'_> {
    /// The chains' local normal equations ($M = 4 + K$ parameters each) scattered into the
    /// joint ones: chain $i$'s $(L_i, a_i)$ at $4i..4i+4$, the shared $w$ at $12..N$.
    fn scatter<const N: usize, const M: usize>(&self, p: &SVector<f64, N>) -> Normal<N> {
        let (c, dc) = self.track.eval(&p.as_slice()[12..]);
        let mut out = Normal::<N>::zero();
        for i in 0..3 {
            let b = 4 * i;
            let a = Vec3::new(p[b + 1], p[b + 2], p[b + 3]);
            let local = chain_normal::<M>(self.poses, i, &self.references[i], (p[b], a, c), &dc);
            let index = |u: usize| if u < 4 { b + u } else { 8 + u };
            out.cost += local.cost;
            out.parts[i] = local.cost;
            for u in 0..M {
                out.jtr[index(u)] += local.jtr[u];
                for w in 0..M {
                    out.jtj[(index(u), index(w))] += local.jtj[(u, w)];
                }
            }
        }
        out
    }
}

impl<const N: usize> NormalEquations<N> for JointParallelFit<'_> {
    fn normal(&self, p: &SVector<f64, N>) -> Option<Normal<N>> {
        debug_assert_eq!(N, 12 + self.track.dims());
        Some(match N - 12 {
            3 => self.scatter::<N, 7>(p),
            2 => self.scatter::<N, 6>(p),
            _ => self.scatter::<N, 4>(p),
        })
    }
    fn num_residuals(&self) -> usize {
        3 * self.poses.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::lm::LeastSquaresProblem;
    use nalgebra::{DMatrix, DVector};

    fn poses() -> Poses {
        let x = [
            Vec3::new(0.2, 2.1, -0.5),
            Vec3::new(1.3, 2.5, -0.9),
            Vec3::new(0.7, 2.3, -0.6),
            Vec3::new(1.0, 2.0, -0.8),
            Vec3::new(0.4, 2.6, -0.7),
        ];
        let data: Vec<Measurement> = x
            .iter()
            .enumerate()
            .map(|(k, x)| {
                let f = k as f64;
                let mut m = Measurement::new(Vec3::new(0.3 + f, 1.1 - 0.2 * f, 0.5 * f), *x);
                m.weight = 1.0 + 0.3 * f;
                m
            })
            .collect();
        Poses::new(&data, &[true; 5])
    }

    /// The residual vector of `problem` at `p` via a dense problem, for finite differences.
    struct Dense<'a, F: Fn(&[f64]) -> Vec<f64>> {
        f: F,
        n: usize,
        m: usize,
        _p: std::marker::PhantomData<&'a ()>,
    }

    impl<F: Fn(&[f64]) -> Vec<f64>> LeastSquaresProblem for Dense<'_, F> {
        fn num_params(&self) -> usize {
            self.n
        }
        fn num_residuals(&self) -> usize {
            self.m
        }
        fn residuals(&self, p: &DVector<f64>, r: &mut DVector<f64>) -> bool {
            r.copy_from_slice(&(self.f)(p.as_slice()));
            true
        }
        fn jacobian(&self, p: &DVector<f64>, j: &mut DMatrix<f64>) -> bool {
            for c in 0..self.n {
                let h = 1e-6;
                let mut pp = p.clone();
                pp[c] += h;
                let rp = (self.f)(pp.as_slice());
                pp[c] -= 2.0 * h;
                let rm = (self.f)(pp.as_slice());
                for k in 0..self.m {
                    j[(k, c)] = (rp[k] - rm[k]) / (2.0 * h);
                }
            }
            true
        }
    }

    fn residuals(poses: &Poses, chain: usize, l: f64, a: Vec3, c: Vec3) -> Vec<f64> {
        (0..poses.len())
            .map(|k| {
                let x = Vec3::new(poses.x[0][k], poses.x[1][k], poses.x[2][k]);
                let d = x - a - c * poses.q[chain][k];
                poses.s[k] * (l * l - d.norm_squared())
            })
            .collect()
    }

    /// A point near $(L, a, c)$ (centimetres and a degree away).
    fn elsewhere((l, a): (f64, Vec3), c: Vec3) -> (f64, Vec3, Vec3) {
        (
            l + 0.013,
            a + Vec3::new(-0.021, 0.008, 0.017),
            c + Vec3::new(0.004, -0.015, 0.011),
        )
    }

    /// $J^TJ$, $J^Tr$ and $V$ from the normal equations against central differences.
    fn check<const N: usize>(ne: &Normal<N>, dense: &impl LeastSquaresProblem, p: &[f64]) {
        let p = DVector::from_column_slice(p);
        let (m, n) = (dense.num_residuals(), dense.num_params());
        let (mut j, mut r) = (DMatrix::zeros(m, n), DVector::zeros(m));
        dense.jacobian(&p, &mut j);
        dense.residuals(&p, &mut r);
        let jtj = j.tr_mul(&j);
        let jtr = j.tr_mul(&r);
        assert!((ne.cost - r.norm_squared()).abs() < 1e-12 * (1.0 + ne.cost));
        for a in 0..n {
            assert!(
                (jtr[a] - ne.jtr[a]).abs() < 1e-7 * (1.0 + jtr[a].abs()),
                "g {a}"
            );
            for b in 0..n {
                let (fd, an) = (jtj[(a, b)], ne.jtj[(a, b)]);
                assert!(
                    (fd - an).abs() < 1e-7 * (1.0 + fd.abs()),
                    "H {a},{b}: {fd} vs {an}"
                );
            }
        }
    }

    #[test]
    fn chain_normal_equations_match_finite_differences() {
        let poses = poses();
        let c0 = Vec3::new(0.99, -0.03, 0.01);
        let p7 = [2.06, -1.8, 3.7, 0.1, 0.98, -0.02, 0.015];
        // The reference away from the evaluated point: the identities of `Reference` hold
        // anywhere.
        let fit = ChainFit {
            poses: &poses,
            chain: 1,
            track: Track::Free,
            reference: reference(&poses, 1, elsewhere((2.06, Vec3::new(-1.8, 3.7, 0.1)), c0)),
        };
        let f = |p: &[f64]| {
            let (l, a, c) = chain_point(&fit.track, p);
            residuals(&poses, 1, l, a, c)
        };
        let ne = NormalEquations::<7>::normal(&fit, &SVector::from_column_slice(&p7)).unwrap();
        let dense = Dense {
            f,
            n: 7,
            m: 5,
            _p: Default::default(),
        };
        check(&ne, &dense, &p7);

        let angles = ChainFit {
            poses: &poses,
            chain: 2,
            track: Track::Angles {
                basis: basis(&c0),
                scale: 1.0002,
            },
            reference: reference(&poses, 2, elsewhere((2.06, Vec3::new(-1.8, 3.7, 0.1)), c0)),
        };
        let p6 = [2.06, -1.8, 3.7, 0.1, 0.02, -0.01];
        let f = |p: &[f64]| {
            let (l, a, c) = chain_point(&angles.track, p);
            residuals(&poses, 2, l, a, c)
        };
        let ne = NormalEquations::<6>::normal(&angles, &SVector::from_column_slice(&p6)).unwrap();
        check(
            &ne,
            &Dense {
                f,
                n: 6,
                m: 5,
                _p: Default::default(),
            },
            &p6,
        );
    }

    /// On poses of a robot's size (metres, 400 poses) with a reference a millimetre from the
    /// evaluated point, $V$ and $J^Tr$ from the identities equal a pass over the poses to the
    /// identities' round-off.
    #[test]
    fn identities_equal_a_pass_over_the_poses() {
        let (l, a, c) = (
            1.06,
            Vec3::new(-0.4, 1.2, 0.3),
            Vec3::new(0.998, 0.03, -0.02),
        );
        let data: Vec<Measurement> = (0..400)
            .map(|k| {
                let f = k as f64;
                let q = Vec3::new(
                    0.1 + (f * 0.37) % 1.5,
                    0.2 + (f * 0.53) % 1.4,
                    (f * 0.71) % 1.6,
                );
                let dir = Vec3::new((f * 0.9).sin(), 0.8, (f * 1.3).cos()).normalize();
                // On the chain's sphere, then 30 µm of "noise".
                let x = a + c * q[0] + dir * l + Vec3::new(3e-5 * (f * 2.1).sin(), 0.0, 0.0);
                Measurement::new(q, x)
            })
            .collect();
        let poses = Poses::new(&data, &vec![true; data.len()]);
        let near = reference(
            &poses,
            0,
            (l + 1e-3, a + Vec3::new(8e-4, -6e-4, 1e-3), c * 1.001),
        );
        let dc = [Vec3::x(), Vec3::y(), Vec3::z()];
        let from_identities = chain_normal::<7>(&poses, 0, &near, (l, a, c), &dc);
        let exact = reference(&poses, 0, (l, a, c));
        let at_point = chain_normal::<7>(&poses, 0, &exact, (l, a, c), &dc);
        assert!(near.cost > 100.0 * exact.cost, "the reference is elsewhere");
        assert!((from_identities.cost - exact.cost).abs() < 1e-9 * exact.cost);
        let scale = at_point.jtr.abs().max();
        for k in 0..7 {
            let (got, want) = (from_identities.jtr[k], at_point.jtr[k]);
            assert!((got - want).abs() < 1e-9 * scale, "g {k}: {got} vs {want}");
        }
    }

    #[test]
    fn joint_normal_equations_match_finite_differences() {
        let poses = poses();
        let p15 = [
            2.06, -1.8, 3.7, 0.1, 2.1, -1.7, 3.6, 0.2, 1.9, -1.9, 3.5, 0.0, 0.99, -0.02, 0.015,
        ];
        let c0 = Vec3::new(0.99, -0.02, 0.015);
        let fit = JointParallelFit {
            poses: &poses,
            track: Track::Free,
            references: std::array::from_fn(|i| {
                let b = 4 * i;
                let la = (p15[b], Vec3::new(p15[b + 1], p15[b + 2], p15[b + 3]));
                reference(&poses, i, elsewhere(la, c0))
            }),
        };
        let f = |p: &[f64]| {
            let (chains, c) = joint_point(&fit.track, p);
            (0..3)
                .flat_map(|i| residuals(&poses, i, chains[i].0, chains[i].1, c))
                .collect()
        };
        let ne = NormalEquations::<15>::normal(&fit, &SVector::from_column_slice(&p15)).unwrap();
        check(
            &ne,
            &Dense {
                f,
                n: 15,
                m: 15,
                _p: Default::default(),
            },
            &p15,
        );
    }
}
