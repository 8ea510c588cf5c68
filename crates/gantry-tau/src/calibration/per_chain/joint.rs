//! The joint fit of the three chains with one common track vector (parallel model).

use super::chains::{Fitted, chain_names, chain_report, refined};
use crate::calibration::closure_fit::{
    self, JointParallelFit, Poses, Reference, Track, joint_point,
};
use crate::calibration::identify::analyse_normal;
use crate::calibration::lm::LmOptions;
use crate::calibration::normal_lm::minimize_normal;
use crate::math::{Mat3, Vec3};
use crate::robot::Chain;
use nalgebra::{DMatrix, SMatrix, SVector};

/// The start of the joint parallel fit from the separate (non-parallel, free track vector) fits:
/// with each chain's cost near its minimum $p_i^*$ modelled by $J_i^TJ_i$,
/// $V_i \approx V_i^* + (p_i - p_i^*)^T J_i^TJ_i (p_i - p_i^*)$, $p_i = (u_i, c_i)$ with
/// $u_i = (L_i, a_i)$, the common $c$ that minimises $\sum_i V_i$ is
/// $c = (\sum_i S_i)^{-1} \sum_i S_i c_i^*$ with the Schur complements
/// $S_i = H_{cc} - H_{cu} H_{uu}^{-1} H_{uc}$, and $u_i = u_i^* - H_{uu}^{-1} H_{uc} (c - c_i^*)$.
/// The fit then starts within the quadratic model's error of its minimum (one step instead of
/// three from the mean direction). `None` when a block is not positive definite.
pub(super) fn combined_start(np: &Fitted) -> Option<([Chain; 3], Vec3)> {
    if np.normal.len() != 3 || np.normal.iter().any(|h| h.nrows() != 7) {
        return None;
    }
    let mut blocks = Vec::with_capacity(3);
    let (mut s_sum, mut b_sum) = (Mat3::zeros(), Vec3::zeros());
    for (h, ch) in np.normal.iter().zip(&np.chains) {
        let h = SMatrix::<f64, 7, 7>::from_column_slice(h.as_slice());
        let huu: SMatrix<f64, 4, 4> = h.fixed_view::<4, 4>(0, 0).into_owned();
        let huc: SMatrix<f64, 4, 3> = h.fixed_view::<4, 3>(0, 4).into_owned();
        let hcc: Mat3 = h.fixed_view::<3, 3>(4, 4).into_owned();
        let k = huu.cholesky()?.solve(&huc);
        let s = hcc - huc.transpose() * k;
        s_sum += s;
        b_sum += s * ch.c;
        blocks.push(k);
    }
    let c = s_sum.cholesky()?.solve(&b_sum);
    let chains = std::array::from_fn(|i| {
        let ch = &np.chains[i];
        let du = blocks[i] * (c - ch.c);
        Chain {
            length: ch.length - du[0],
            offset: ch.offset - Vec3::new(du[1], du[2], du[3]),
            c,
            stroke: ch.stroke,
        }
    });
    Some((chains, c))
}

/// The joint parallel fit from `start` and `c0`; `near` are exact sums near them (the
/// non-parallel solution's).
pub(super) fn fit_joint_n<const N: usize>(
    poses: &Poses,
    start: &[Chain; 3],
    c0: Vec3,
    near: &[Reference; 3],
    track: Track,
    lm: &LmOptions,
) -> Fitted {
    let problem = |references| JointParallelFit {
        poses,
        track,
        references,
    };
    let mut p0 = SVector::<f64, N>::zeros();
    for (i, ch) in start.iter().enumerate() {
        p0[4 * i] = ch.length;
        for m in 0..3 {
            p0[4 * i + 1 + m] = ch.offset[m];
        }
    }
    let w = track.start(&c0);
    for m in 12..N {
        p0[m] = w[m - 12];
    }
    let unpack = |p: &SVector<f64, N>| joint_point(&track, p.as_slice());
    let at = |p: &SVector<f64, N>| {
        let (la, c) = unpack(p);
        std::array::from_fn(|i| closure_fit::reference(poses, i, (la[i].0, la[i].1, c)))
    };
    let (rep, references) = refined(p0, *near, at, |p, r| minimize_normal(&problem(r), p, lm));
    let (la, c) = unpack(&rep.params);
    let chains: [Chain; 3] = std::array::from_fn(|i| Chain {
        length: la[i].0.abs(),
        offset: la[i].1,
        c,
        stroke: start[i].stroke,
    });
    let mut names: Vec<String> = (1..=3)
        .flat_map(|i| chain_names(i, &Track::Given(c)))
        .collect();
    names.extend(track.names().iter().map(|n| (*n).to_owned()));
    let jtj = DMatrix::from_column_slice(N, N, rep.jtj.as_slice());
    let joint = analyse_normal(&jtj, 3 * poses.len(), rep.cost, names);
    let shared: Vec<usize> = (12..N).collect();
    let reports = (0..3)
        .map(|i| {
            let mut idx: Vec<usize> = (4 * i..4 * i + 4).collect();
            idx.extend(&shared);
            chain_report(
                i,
                &chains[i],
                rep.parts[i],
                poses.len(),
                rep.iterations,
                rep.termination,
                joint.subset(&idx),
            )
        })
        .collect();
    Fitted {
        chains,
        reports,
        joint: Some(joint),
        normal: Vec::new(),
        references,
    }
}
