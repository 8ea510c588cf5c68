//! Both builds of the kernels (AVX2 where the CPU has it, and the portable one, which
//! [`super::run`] does not take on such a CPU) against the scalar functions, bit for bit.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::{Kernel, PoseStatus, SoaVec3, SoaVec3Mut, drive, forward, inverse};
use crate::kinematics::chain;
use crate::math::Vec3;
use crate::robot::{AssemblyParams, ChainModel, FkSolution, IkBranch, samples};

fn models() -> Vec<ChainModel> {
    let mixed = samples::lth_prototype().with_assembly(AssemblyParams {
        ik_branch: [IkBranch::Ahead, IkBranch::Behind, IkBranch::Ahead],
        fk_solution: FkSolution::Negative,
    });
    vec![
        ChainModel::nonparallel(&samples::lth_prototype()),
        ChainModel::nonparallel(&samples::sec2d_test()),
        ChainModel::parallel(&samples::ideal(), None).unwrap(),
        ChainModel::nonparallel(&mixed),
    ]
}

/// TCPs around the workspace (some out of reach or stroke) and a few non-finite ones; an odd
/// count, so the vectorised loop's scalar remainder runs too.
fn tcps(rng: &mut StdRng) -> Vec<Vec3> {
    (0..1001)
        .map(|k| {
            let mut x = Vec3::new(
                rng.random_range(-1.0..2.5),
                rng.random_range(1.0..3.6),
                rng.random_range(-2.5..0.5),
            );
            if k % 97 == 0 {
                x[k % 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][k % 3];
            }
            x
        })
        .collect()
}

/// Both builds of `kernel` on `input`, as slices of vectors and as columns.
/// One build of a kernel: inputs, outputs, statuses.
type Build<'a> = &'a dyn Fn(&[Vec3], &mut super::Aos<'_>, &mut [PoseStatus]);

fn builds<K: Kernel>(kernel: &K, input: &[Vec3]) -> Vec<(Vec<Vec3>, Vec<PoseStatus>)> {
    let n = input.len();
    let mut results = Vec::new();
    let mut aos = |f: Build<'_>| {
        let mut out = vec![Vec3::repeat(7.0); n];
        let mut status = vec![PoseStatus::Singular; n];
        f(input, &mut super::Aos(&mut out), &mut status);
        results.push((out, status));
    };
    aos(&|i, o, s| drive(kernel, &i, o, s));
    #[cfg(target_arch = "x86_64")]
    if super::has_avx2() {
        // SAFETY: the CPU has AVX2, detected just above.
        aos(&|i, o, s| unsafe { super::drive_avx2(kernel, &i, o, s) });
    }
    // Columns, through the dispatching `run`.
    let cols: [Vec<f64>; 3] = std::array::from_fn(|m| input.iter().map(|v| v[m]).collect());
    let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![7.0; n]);
    let mut status = vec![PoseStatus::Singular; n];
    let [ox, oy, oz] = &mut out;
    super::run(
        kernel,
        &SoaVec3 {
            x: &cols[0],
            y: &cols[1],
            z: &cols[2],
        },
        &mut SoaVec3Mut {
            x: ox,
            y: oy,
            z: oz,
        },
        &mut status,
    );
    let out = (0..n)
        .map(|k| Vec3::new(out[0][k], out[1][k], out[2][k]))
        .collect();
    results.push((out, status));
    results
}

fn assert_matches(
    name: &str,
    input: &[Vec3],
    results: &[(Vec<Vec3>, Vec<PoseStatus>)],
    scalar: impl Fn(&Vec3) -> Result<Vec3, crate::KinematicsError>,
) {
    for (out, status) in results {
        for (k, x) in input.iter().enumerate() {
            let want = scalar(x);
            assert_eq!(Some(status[k]), PoseStatus::of(&want), "{name} {k}: {x:?}");
            let want = want.unwrap_or_else(|_| Vec3::zeros());
            let bits = |v: &Vec3| v.map(f64::to_bits);
            assert_eq!(bits(&out[k]), bits(&want), "{name} {k}: {x:?}");
        }
    }
}

#[test]
fn inverse_kernel_is_the_scalar_inverse_bit_for_bit() {
    let mut rng = StdRng::seed_from_u64(11);
    for model in models() {
        let x = tcps(&mut rng);
        let results = builds(&inverse::Inverse::new(&model), &x);
        assert!(results.len() >= 2);
        assert_matches("ik", &x, &results, |x| chain::inverse(&model, x));
    }
}

#[test]
fn forward_kernel_is_the_scalar_forward_bit_for_bit() {
    let mut rng = StdRng::seed_from_u64(12);
    for model in models() {
        let mut q: Vec<Vec3> = tcps(&mut rng)
            .iter()
            .filter_map(|x| chain::inverse_all(&model, x).ok())
            .flat_map(|all| [all[0].q, all[5].q])
            .collect();
        q.extend((0..301).map(|_| Vec3::from_fn(|_, _| rng.random_range(-1.5..2.5))));
        q.push(Vec3::new(f64::NAN, 0.0, 0.0));
        q.push(Vec3::new(1e300, -1e300, 0.0));
        let results = builds(&forward::Forward::new(&model), &q);
        assert_matches("fk", &q, &results, |q| chain::forward(&model, q));
    }
}
