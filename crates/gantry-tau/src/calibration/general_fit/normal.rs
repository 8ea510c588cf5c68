//! The measurement rows of a block of poses and their normal equations $J^TJ$, $J^Tr$, accumulated
//! block by block on the upper triangle.

use nalgebra::{DMatrix, DVector};

use crate::calibration::general_params::NUM_PARAMS;
use crate::math::{Mat3, Vec3};

/// The weighted measurement rows of a block of poses and their Jacobian by θ: the TCP rows
/// (3 per pose, in pose order) and the orientation rows (3 per pose with a used orientation).
pub(super) struct Rows {
    pub(super) r_tcp: DVector<f64>,
    pub(super) j_tcp: DMatrix<f64>,
    pub(super) r_rot: DVector<f64>,
    pub(super) j_rot: DMatrix<f64>,
    /// The orientation rows' columns of the probe's mounting rotation (3), when it is
    /// estimated; else no rows.
    pub(super) b_rot: DMatrix<f64>,
}

/// $V$, $J^TJ$ and $J^Tr$ of the measurement rows at one θ (without the prior or pin rows).
pub(super) struct DataNormal {
    /// $V$ of the TCP rows and of the orientation rows.
    pub(super) parts: [f64; 2],
    /// $J^TJ$ of the TCP rows.
    pub(super) jtj_tcp: DMatrix<f64>,
    /// $J^TJ$ of the orientation rows.
    pub(super) jtj_rot: DMatrix<f64>,
    /// $J^Tr$ of all rows.
    pub(super) jtr: DVector<f64>,
    /// The mounting columns' sums $B^TB$, $B^TJ$, $B^Tr$ over the orientation rows (zero when
    /// the mounting is known).
    pub(super) mount: (Mat3, DMatrix<f64>, Vec3),
    /// The mounting's step of [`DataNormal::eliminate_mount`], once eliminated.
    pub(super) mount_step: Option<Vec3>,
}

impl DataNormal {
    pub(super) fn zero() -> Self {
        Self {
            parts: [0.0; 2],
            jtj_tcp: DMatrix::zeros(NUM_PARAMS, NUM_PARAMS),
            jtj_rot: DMatrix::zeros(NUM_PARAMS, NUM_PARAMS),
            jtr: DVector::zeros(NUM_PARAMS),
            mount: (Mat3::zeros(), DMatrix::zeros(3, NUM_PARAMS), Vec3::zeros()),
            mount_step: None,
        }
    }
    /// Adds the rows' shares (dense products, matrixmultiply, not nalgebra's dot-product
    /// `tr_mul`; of $J^TJ$ only the blocks on and above the diagonal of [`BLOCKS`]).
    pub(super) fn add(&mut self, rows: &Rows) {
        self.parts[0] += rows.r_tcp.norm_squared();
        add_upper(&mut self.jtj_tcp, &mut self.jtr, &rows.j_tcp, &rows.r_tcp);
        if rows.r_rot.nrows() > 0 {
            self.parts[1] += rows.r_rot.norm_squared();
            add_upper(&mut self.jtj_rot, &mut self.jtr, &rows.j_rot, &rows.r_rot);
        }
        if rows.b_rot.nrows() > 0 {
            let bt = rows.b_rot.transpose();
            let (btb, btj, btr) = &mut self.mount;
            *btb += Mat3::from_iterator((&bt * &rows.b_rot).iter().copied());
            btj.gemm(1.0, &bt, &rows.j_rot, 1.0);
            *btr += Vec3::from_iterator((&bt * &rows.r_rot).iter().copied());
        }
    }
    pub(super) fn merge(mut self, other: Self) -> Self {
        self.parts[0] += other.parts[0];
        self.parts[1] += other.parts[1];
        self.jtj_tcp += other.jtj_tcp;
        self.jtj_rot += other.jtj_rot;
        self.jtr += other.jtr;
        self.mount.0 += other.mount.0;
        self.mount.1 += other.mount.1;
        self.mount.2 += other.mount.2;
        self
    }
    /// Eliminates the probe's mounting rotation (Schur complement of its three columns, after
    /// [`mirror_upper`]): $J^TJ \mathrel{-}= (B^TJ)^T(B^TB)^{-1}B^TJ$, the same for $J^Tr$ and
    /// the cost, so that the normal equations are those of the residuals minimised over the
    /// mounting (variable projection, Kaufman's form). Returns the mounting's step $\delta$
    /// ($M \to M\exp(\delta)$); `None` without mounting columns.
    pub(super) fn eliminate_mount(&mut self) -> Option<Vec3> {
        let (btb, btj, btr) = &self.mount;
        let inv = btb.try_inverse().filter(|_| btb.amax() > 0.0)?;
        let inv = DMatrix::from_iterator(3, 3, inv.iter().copied());
        let btr = DVector::from_iterator(3, btr.iter().copied());
        let x = &inv * btj;
        self.jtj_rot -= btj.transpose() * &x;
        self.jtr -= x.transpose() * &btr;
        let step = -(&inv * &btr);
        self.parts[1] = (self.parts[1] + btr.dot(&step)).max(0.0);
        Some(Vec3::new(step[0], step[1], step[2]))
    }
    /// $V$ of all measurement rows.
    pub(super) fn cost(&self) -> f64 {
        self.parts[0] + self.parts[1]
    }
    /// $J^TJ$ of all measurement rows.
    pub(super) fn jtj(&self) -> DMatrix<f64> {
        &self.jtj_tcp + &self.jtj_rot
    }
}

/// Boundaries of the blocks of parameters in which $J^TJ$ is accumulated: only the blocks on
/// and above the diagonal are formed (two thirds of the products), [`mirror_upper`] fills the
/// rest.
const BLOCKS: [usize; 4] = [0, 23, 46, NUM_PARAMS];

/// Adds $J^TJ$ (its blocks on and above the diagonal of [`BLOCKS`]) to `jtj` and $J^Tr$ to
/// `jtr`.
///
/// Every operand of nalgebra's products here has row stride 1: $J^T$ is an owned copy, not a
/// strided view of $J$'s storage. A view with row stride > 1 reaches nalgebra's `axcpy`
/// through `gemm`'s small-matrix path (fewer than 6 rows: a block of one pose) and writes past
/// its bounding box (nalgebra issue #1616; `free(): invalid next size` on 65–67 poses). The
/// workspace's `clippy.toml` forbids creating such views.
fn add_upper(jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>, j: &DMatrix<f64>, r: &DVector<f64>) {
    let jt = j.transpose();
    for w in BLOCKS.windows(2) {
        let (a, b) = (w[0], w[1]);
        jtj.view_mut((a, a), (b - a, NUM_PARAMS - a)).gemm(
            1.0,
            &jt.rows(a, b - a),
            &j.columns(a, NUM_PARAMS - a),
            1.0,
        );
    }
    jtr.gemv(1.0, &jt, r, 1.0);
}

/// Copies the blocks of `m` above the diagonal of [`BLOCKS`] to those below it.
pub(super) fn mirror_upper(m: &mut DMatrix<f64>) {
    for w in BLOCKS.windows(2) {
        for r in w[0]..w[1] {
            for c in 0..w[0] {
                m[(r, c)] = m[(c, r)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The normal-matrix accumulation on blocks of 1, 2 and 32 poses (3, 6 and 96 rows) equals
    /// the naive $J^TJ$, $J^Tr$. With a strided view of $J$ as $J^T$ (nalgebra issue #1616) the
    /// block of one pose wrote past its columns: wrong sums here, a heap corruption in use.
    #[test]
    fn normal_accumulation_of_small_blocks_is_exact() {
        for m in [3, 6, 9, 96] {
            let j = DMatrix::from_fn(m, NUM_PARAMS, |r, c| ((r * 31 + c * 7) % 13) as f64 - 6.0);
            let r = DVector::from_fn(m, |i, _| i as f64 * 0.5 - 1.0);
            let mut jtj = DMatrix::zeros(NUM_PARAMS, NUM_PARAMS);
            let mut jtr = DVector::zeros(NUM_PARAMS);
            add_upper(&mut jtj, &mut jtr, &j, &r);
            mirror_upper(&mut jtj);
            let mut expect = DMatrix::<f64>::zeros(NUM_PARAMS, NUM_PARAMS);
            for a in 0..NUM_PARAMS {
                for b in 0..NUM_PARAMS {
                    expect[(a, b)] = (0..m).map(|k| j[(k, a)] * j[(k, b)]).sum();
                }
            }
            let expect_r =
                DVector::from_fn(NUM_PARAMS, |a, _| (0..m).map(|k| j[(k, a)] * r[k]).sum());
            assert_eq!(jtj, expect, "J^TJ of {m} rows");
            assert_eq!(jtr, expect_r, "J^Tr of {m} rows");
        }
    }
}
