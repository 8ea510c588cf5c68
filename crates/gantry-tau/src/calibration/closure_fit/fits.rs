//! The least-squares problems: one chain ([`ChainFit`]) and the three chains with one common track
//! vector ([`JointParallelFit`]).

use super::normal::{Reference, chain_normal};
use super::poses::Poses;
use super::track::Track;
use crate::calibration::normal_lm::{Normal, NormalEquations};
use crate::math::Vec3;
use nalgebra::SVector;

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
