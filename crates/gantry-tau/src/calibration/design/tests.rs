//! Tests of the pose design.

use super::error::DesignError;
use super::greedy::{design_d_optimal, pose_rows, random_subset};
use super::observability::{observability, subspace};
use super::options::DesignOptions;
use nalgebra::DMatrix;

/// A random Jacobian whose last two columns are combinations of the others (rank p − 2).
fn jacobian(count: usize, m: usize, p: usize, seed: u64) -> DMatrix<f64> {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut j = DMatrix::from_fn(count * m, p, |_, _| next());
    for row in 0..count * m {
        j[(row, p - 1)] = j[(row, 0)] + j[(row, 1)];
        j[(row, p - 2)] = 2.0 * j[(row, 2)];
    }
    j
}

/// The greedy Woodbury updates give the same choice as recomputing log det from scratch.
#[test]
fn greedy_updates_equal_a_brute_force_greedy_search() {
    let (count, m, p, n) = (40, 3, 9, 6);
    let j = jacobian(count, m, p, 3);
    let d = design_d_optimal(&j, m, n, &DesignOptions::default()).unwrap();
    let basis = subspace(&j, m, 1e-6).unwrap();
    assert_eq!(basis.ncols(), p - 2);
    let b = &j * &basis;
    let r = basis.ncols();
    let trace: f64 = b.iter().map(|v| v * v).sum();
    let eps = 1e-6 * trace / (count * r) as f64;
    let mut info = DMatrix::<f64>::identity(r, r) * eps;
    let mut chosen: Vec<usize> = Vec::new();
    for _ in 0..n {
        let best = (0..count)
            .filter(|k| !chosen.contains(k))
            .map(|k| {
                let bk = b.rows(m * k, m);
                ((&info + bk.transpose() * bk).determinant().ln(), k)
            })
            .fold((f64::NEG_INFINITY, 0), |a, x| if x.0 > a.0 { x } else { a });
        let bk = b.rows(m * best.1, m).into_owned();
        info += bk.transpose() * bk;
        chosen.push(best.1);
    }
    assert_eq!(d.selected, chosen);
    assert_eq!(d.design.rank, p - 2);
    assert!(d.design.o3_min_singular_value > 0.0);
}

#[test]
fn indices_follow_their_definitions() {
    let j = jacobian(30, 3, 6, 9);
    let basis = subspace(&j, 3, 1e-6).unwrap();
    let o = observability(&j, &basis, 30).unwrap();
    let s = (&j * &basis).singular_values();
    let mut s: Vec<f64> = s.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let r = s.len();
    let geo = s.iter().product::<f64>().powf(1.0 / r as f64) / 30f64.sqrt();
    assert!((o.o1 - geo).abs() < 1e-12 * geo);
    assert!((o.o2_condition_number - s[0] / s[r - 1]).abs() < 1e-9 * o.o2_condition_number);
    assert!((o.o3_min_singular_value - s[r - 1]).abs() < 1e-12);
    assert!((o.o4_noise_amplification - s[r - 1] * s[r - 1] / s[0]).abs() < 1e-12);
}

#[test]
fn bad_requests_are_refused() {
    let j = jacobian(10, 3, 9, 1);
    let o = DesignOptions::default();
    assert!(matches!(
        design_d_optimal(&j, 3, 11, &o),
        Err(DesignError::TooFewCandidates { .. })
    ));
    assert!(matches!(
        design_d_optimal(&j, 3, 2, &o),
        Err(DesignError::TooFewPoses { minimum: 3, .. })
    ));
    assert!(matches!(
        design_d_optimal(&j, 4, 2, &o),
        Err(DesignError::InvalidJacobian { .. })
    ));
    let mut nan = j.clone();
    nan[(0, 0)] = f64::NAN;
    assert!(matches!(
        design_d_optimal(&nan, 3, 5, &o),
        Err(DesignError::InvalidJacobian { .. })
    ));
    let zero = DMatrix::zeros(30, 4);
    assert_eq!(
        design_d_optimal(&zero, 3, 5, &o),
        Err(DesignError::NothingIdentifiable)
    );
}

#[test]
fn random_subsets_are_distinct_indices() {
    let s = random_subset(100, 60, 4);
    let mut t = s.clone();
    t.sort_unstable();
    t.dedup();
    assert_eq!(t.len(), 60);
    assert!(t.iter().all(|&k| k < 100));
    assert_eq!(random_subset(100, 60, 4), s);
}

#[test]
fn observability_of_a_rank_deficient_set_is_singular() {
    let j = jacobian(30, 3, 6, 2);
    let basis = subspace(&j, 3, 1e-6).unwrap();
    let few = pose_rows(&j, 3, &[0]).unwrap();
    let o = observability(&few, &basis, 1).unwrap();
    assert_eq!(o.rank, 4);
    assert!(o.o2_condition_number > 1e6, "{}", o.o2_condition_number);
}
