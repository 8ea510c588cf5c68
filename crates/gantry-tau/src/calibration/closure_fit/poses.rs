//! The poses of a closure fit and their moment sums (lane-wise dot products).

use crate::calibration::data::Measurement;
use crate::calibration::robust::normalised_sqrt_weights;
use nalgebra::SMatrix;

/// The poses a fit uses: TCP (measurement frame, m), cart positions (m) and $s_k$, a column per
/// coordinate (the sums over poses run over contiguous slices).
#[derive(Clone, Debug, Default)]
pub(crate) struct Poses {
    /// $x_k$ by coordinate.
    pub(super) x: [Vec<f64>; 3],
    /// $q_{ik}$ by chain.
    pub(super) q: [Vec<f64>; 3],
    pub(super) s: Vec<f64>,
    /// Per chain, the moments $\sum_k s_k^2 \varphi_k \varphi_k^T$ of the features
    /// $\varphi = (1, x, q x, q, q^2)$ (see [`chain_normal`](super::normal::chain_normal)).
    pub(super) moments: [SMatrix<f64, 9, 9>; 3],
}

impl Poses {
    /// The measurements whose `use_it` flag is set, with $s_k = \sqrt{w_k/\bar w}$ ($\bar w$ the
    /// mean weight of those used). The weights must be finite and positive (checked by
    /// [`crate::calibration::per_chain::sqrt_weights`]).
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
