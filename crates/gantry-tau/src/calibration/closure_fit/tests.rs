//! Tests of the closure-residual problems.

use super::fits::{ChainFit, JointParallelFit, chain_point, joint_point};
use super::normal::{chain_normal, reference};
use super::poses::Poses;
use super::track::{Track, basis};
use crate::calibration::data::Measurement;
use crate::calibration::lm::LeastSquaresProblem;
use crate::calibration::normal_lm::{Normal, NormalEquations};
use crate::math::Vec3;
use nalgebra::SVector;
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
