//! Tests of `gantry_tau::kinematics::batch`: the batched IK and FK against the scalar
//! `chain::inverse` / `chain::forward` pose by pose (status class and result), on thousands of
//! random poses of the sample robots, including unreachable, out-of-stroke and non-finite ones
//! and batch lengths that are not a multiple of the lane width; FK(IK(x)) = x; typed length
//! errors.

use gantry_tau::error::BatchError;
use gantry_tau::kinematics::batch::{self, PoseStatus, SoaVec3, SoaVec3Mut};
use gantry_tau::kinematics::chain;
use gantry_tau::math::Vec3;
use gantry_tau::robot::{
    AssemblyParams, Chain, ChainMasses, ChainModel, FkSolution, IkBranch, TrackLayout, samples,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Agreement with the scalar functions where both succeed, m. The kernels perform the same
/// operations in the same order (the unit tests check bit-for-bit equality); this is the
/// documented contract.
const SAME: f64 = 1e-12;

/// The models under test: the paper's non-parallel (LTH prototype, Sec. II-D robot) and parallel
/// (ideal, LTH) models, and the LTH prototype on another IK branch and FK solution.
fn models() -> Vec<(&'static str, ChainModel)> {
    let other = samples::lth_prototype().with_assembly(AssemblyParams {
        ik_branch: [IkBranch::Behind, IkBranch::Ahead, IkBranch::Behind],
        fk_solution: FkSolution::Negative,
    });
    vec![
        (
            "lth nonparallel",
            ChainModel::nonparallel(&samples::lth_prototype()),
        ),
        (
            "sec2d nonparallel",
            ChainModel::nonparallel(&samples::sec2d_test()),
        ),
        (
            "ideal parallel",
            ChainModel::parallel(&samples::ideal(), None).unwrap(),
        ),
        (
            "lth parallel",
            ChainModel::parallel(&samples::lth_prototype(), None).unwrap(),
        ),
        ("lth other branch", ChainModel::nonparallel(&other)),
    ]
}

/// A non-finite or extreme value.
fn special(rng: &mut StdRng) -> f64 {
    let values = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        -f64::MAX,
        1e300,
        -1e155,
        0.0,
        -0.0,
    ];
    values[rng.random_range(0..values.len())]
}

/// `n` TCPs in a box around the workspace (X∈[−1, 2.5], Y∈[1, 3.6], Z∈[−2.5, 0.5] m: many out
/// of reach or stroke), one in 50 with a non-finite or extreme component, and some on the
/// track lines far away (the roots overflow or leave the stroke).
fn tcps(model: &ChainModel, rng: &mut StdRng, n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|k| {
            let mut x = Vec3::new(
                rng.random_range(-1.0..2.5),
                rng.random_range(1.0..3.6),
                rng.random_range(-2.5..0.5),
            );
            if k % 50 == 7 {
                x[rng.random_range(0..3)] = special(rng);
            }
            if k % 300 == 11 {
                let ch = &model.chains()[k % 3];
                x = ch.offset + ch.c * [1e308, -1e200, 1e3][k % 3];
            }
            x
        })
        .collect()
}

/// Counts of each status.
fn census(status: &[PoseStatus]) -> [usize; 5] {
    let mut n = [0; 5];
    for s in status {
        n[*s as usize] += 1;
    }
    n
}

/// `got` against the scalar result: the same class, the same value to [`SAME`] where Ok,
/// zero elsewhere.
fn check(
    what: &str,
    input: &Vec3,
    got: (&Vec3, PoseStatus),
    want: &Result<Vec3, gantry_tau::KinematicsError>,
) {
    assert_eq!(
        Some(got.1),
        PoseStatus::of(want),
        "{what}: input {input:?}, scalar {want:?}"
    );
    match want {
        Ok(want) => assert!((got.0 - want).norm() <= SAME, "{what}: {input:?}"),
        Err(_) => assert_eq!(got.0, &Vec3::zeros(), "{what}: {input:?}"),
    }
}

/// `v` as three columns.
fn columns(v: &[Vec3]) -> [Vec<f64>; 3] {
    std::array::from_fn(|m| v.iter().map(|x| x[m]).collect())
}

#[test]
fn inverse_batch_is_the_scalar_inverse_pose_by_pose() {
    let mut rng = StdRng::seed_from_u64(1);
    let mut total = [0; 5];
    for (name, model) in models() {
        // 4099 = 512 chunks of 8 + 3 (and 1024 chunks of 4 + 3).
        let x = tcps(&model, &mut rng, 4099);
        let mut q = vec![Vec3::repeat(5.0); x.len()];
        let mut status = vec![PoseStatus::Singular; x.len()];
        batch::inverse_batch(&model, &x, &mut q, &mut status).unwrap();
        for k in 0..x.len() {
            check(
                name,
                &x[k],
                (&q[k], status[k]),
                &chain::inverse(&model, &x[k]),
            );
        }
        // The columns give the same.
        let cols = columns(&x);
        let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![5.0; x.len()]);
        let mut status_soa = vec![PoseStatus::Singular; x.len()];
        let [ox, oy, oz] = &mut out;
        let input = SoaVec3 {
            x: &cols[0],
            y: &cols[1],
            z: &cols[2],
        };
        let output = SoaVec3Mut {
            x: ox,
            y: oy,
            z: oz,
        };
        batch::inverse_batch_soa(&model, input, output, &mut status_soa).unwrap();
        assert_eq!(status_soa, status, "{name}");
        for k in 0..x.len() {
            assert_eq!(
                Vec3::new(out[0][k], out[1][k], out[2][k]),
                q[k],
                "{name} {k}"
            );
        }
        let n = census(&status);
        assert!(n[0] > 300, "{name}: {n:?}");
        for (t, n) in total.iter_mut().zip(n) {
            *t += n;
        }
    }
    // Every IK outcome occurs (Singular is FK's).
    assert!(total[..4].iter().all(|&n| n > 20), "{total:?}");
    assert_eq!(total[4], 0);
}

#[test]
fn forward_batch_is_the_scalar_forward_pose_by_pose() {
    let mut rng = StdRng::seed_from_u64(2);
    let mut total = [0; 5];
    for (name, model) in models() {
        // The IK solutions of every branch (FK gives back the TCP or its mirror image), carts
        // anywhere in and around their strokes, and non-finite or extreme values.
        let mut q: Vec<Vec3> = tcps(&model, &mut rng, 700)
            .iter()
            .filter_map(|x| chain::inverse_all(&model, x).ok())
            .flat_map(|all| all.map(|s| s.q))
            .collect();
        let strokes = model.chains().map(|c| c.stroke);
        for k in 0..1500 {
            let mut qk = Vec3::from_fn(|i, _| {
                let [lo, hi] = strokes[i];
                rng.random_range(lo - 0.5..hi + 0.5)
            });
            if k % 40 == 3 {
                qk[rng.random_range(0..3)] = special(&mut rng);
            }
            q.push(qk);
        }
        q.push(Vec3::new(1e300, -1e300, 0.0));
        let mut x = vec![Vec3::repeat(5.0); q.len()];
        let mut status = vec![PoseStatus::Ok; q.len()];
        batch::forward_batch(&model, &q, &mut x, &mut status).unwrap();
        assert_ne!(q.len() % 8, 0, "{name}: a partial last chunk");
        for k in 0..q.len() {
            check(
                name,
                &q[k],
                (&x[k], status[k]),
                &chain::forward(&model, &q[k]),
            );
        }
        let cols = columns(&q);
        let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![5.0; q.len()]);
        let mut status_soa = vec![PoseStatus::Ok; q.len()];
        let [ox, oy, oz] = &mut out;
        batch::forward_batch_soa(
            &model,
            SoaVec3 {
                x: &cols[0],
                y: &cols[1],
                z: &cols[2],
            },
            SoaVec3Mut {
                x: ox,
                y: oy,
                z: oz,
            },
            &mut status_soa,
        )
        .unwrap();
        assert_eq!(status_soa, status, "{name}");
        for k in 0..q.len() {
            assert_eq!(
                Vec3::new(out[0][k], out[1][k], out[2][k]),
                x[k],
                "{name} {k}"
            );
        }
        for (t, n) in total.iter_mut().zip(census(&status)) {
            *t += n;
        }
    }
    // Every FK outcome occurs except Unreachable (IK's).
    assert_eq!(total[1], 0);
    for s in [0, 2, 3, 4] {
        assert!(total[s] > 20, "{total:?}");
    }
}

#[test]
fn collinear_carts_are_singular() {
    // Three carts on one line (x-axis tracks with offsets along y) at q = 0, and the same carts
    // apart in x: singular, then solved.
    let chain = |y: f64| Chain {
        length: 1.0,
        offset: Vec3::new(0.0, y, 0.0),
        c: Vec3::x(),
        stroke: [-1.0, 1.0],
    };
    let model = ChainModel::new(
        TrackLayout::Parallel,
        [chain(0.0), chain(0.5), chain(1.0)],
        ChainMasses {
            cart: [1.0; 3],
            cluster: [1.0; 3],
            plate: 1.0,
        },
        Vec3::new(0.0, 0.0, -9.81),
        AssemblyParams::default(),
    )
    .unwrap();
    let q = [Vec3::zeros(), Vec3::new(0.0, 0.5, 0.0)];
    let mut x = [Vec3::repeat(1.0); 2];
    let mut status = [PoseStatus::Ok; 2];
    batch::forward_batch(&model, &q, &mut x, &mut status).unwrap();
    assert_eq!(status, [PoseStatus::Singular, PoseStatus::Ok]);
    assert_eq!(x[0], Vec3::zeros());
    assert!((x[1] - chain::forward(&model, &q[1]).unwrap()).norm() <= SAME);
    assert!(matches!(
        chain::forward(&model, &q[0]),
        Err(gantry_tau::KinematicsError::ParallelSingularity { .. })
    ));
}

#[test]
fn forward_of_inverse_is_the_tcp() {
    // The well-conditioned workspace box X∈[0,1.5], Y∈[2.0,2.6], Z∈[−1.0,−0.4] m, on the
    // models' configured (default) assembly: FK(IK(x)) = x to 1e-12 m.
    let mut rng = StdRng::seed_from_u64(3);
    for (name, model) in models().into_iter().take(4) {
        let x: Vec<Vec3> = (0..2051)
            .map(|_| {
                Vec3::new(
                    rng.random_range(0.0..1.5),
                    rng.random_range(2.0..2.6),
                    rng.random_range(-1.0..-0.4),
                )
            })
            .collect();
        let mut q = vec![Vec3::zeros(); x.len()];
        let mut ik = vec![PoseStatus::Ok; x.len()];
        batch::inverse_batch(&model, &x, &mut q, &mut ik).unwrap();
        let mut back = vec![Vec3::zeros(); x.len()];
        let mut fk = vec![PoseStatus::Ok; x.len()];
        batch::forward_batch(&model, &q, &mut back, &mut fk).unwrap();
        let mut solved = 0;
        for k in 0..x.len() {
            if ik[k].is_ok() {
                assert_eq!(fk[k], PoseStatus::Ok, "{name}: {:?}", x[k]);
                let err = (back[k] - x[k]).norm();
                assert!(err <= 1e-12, "{name}: {:?} back {err:e} m", x[k]);
                solved += 1;
            }
        }
        assert!(
            solved > x.len() / 2,
            "{name}: {solved} of {} solved",
            x.len()
        );
    }
}

#[test]
fn mismatched_lengths_are_typed_errors_and_touch_nothing() {
    let model = ChainModel::nonparallel(&samples::lth_prototype());
    let x = [Vec3::new(0.75, 2.3, -0.7); 3];
    let mut q = [Vec3::repeat(9.0); 2];
    let mut status = [PoseStatus::Singular; 3];
    assert_eq!(
        batch::inverse_batch(&model, &x, &mut q, &mut status),
        Err(BatchError::LengthMismatch {
            what: "q_out",
            len: 2,
            expected: 3
        })
    );
    assert_eq!(q, [Vec3::repeat(9.0); 2]);
    assert_eq!(status, [PoseStatus::Singular; 3]);
    let mut tcp = [Vec3::repeat(9.0); 3];
    let mut short = [PoseStatus::Singular; 1];
    let err = batch::forward_batch(&model, &x, &mut tcp, &mut short).unwrap_err();
    assert_eq!(
        err.to_string(),
        "batch length mismatch: `status` has 1 entries, the input has 3 poses"
    );
    assert_eq!(tcp, [Vec3::repeat(9.0); 3]);
    let (a, b) = ([0.0; 3], [0.0; 2]);
    let (mut o1, mut o2, mut o3) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let err = batch::inverse_batch_soa(
        &model,
        SoaVec3 {
            x: &a,
            y: &a,
            z: &b,
        },
        SoaVec3Mut {
            x: &mut o1,
            y: &mut o2,
            z: &mut o3,
        },
        &mut status,
    );
    assert!(matches!(
        err,
        Err(BatchError::LengthMismatch {
            what: "tcp.z",
            len: 2,
            expected: 3
        })
    ));
    assert_eq!(status, [PoseStatus::Singular; 3]);
    // An empty batch is fine.
    batch::forward_batch(&model, &[], &mut [], &mut []).unwrap();
}

#[test]
fn statuses_serialise_by_name() {
    let s = serde_json::to_string(&[
        PoseStatus::Ok,
        PoseStatus::OutOfStroke,
        PoseStatus::NonFinite,
    ])
    .unwrap();
    assert_eq!(s, r#"["ok","out_of_stroke","non_finite"]"#);
    assert!(["avx2", "portable"].contains(&batch::code_path()));
}
