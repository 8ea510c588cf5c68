//! Scalar and fixed-size linear-algebra types used throughout the crate.
//!
//! Everything is concrete `f64` in SI units (metres, kilograms, seconds, radians).

use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, SVector, Vector3, Vector6};

/// The scalar type: `f64`.
pub type Real = f64;
/// A 3-vector (position, velocity, force), metres / m s⁻¹ / N depending on use.
pub type Vec3 = Vector3<Real>;
/// A 6-vector, e.g. a plate twist `[v; ω]`.
pub type Vec6 = Vector6<Real>;
/// A 3×3 matrix.
pub type Mat3 = Matrix3<Real>;
/// A 6×6 matrix.
pub type Mat6 = Matrix6<Real>;
/// A 6×3 matrix, e.g. the general model's map from cart velocities to plate twist.
pub type Mat6x3 = SMatrix<Real, 6, 3>;
/// A 3×6 matrix.
pub type Mat3x6 = SMatrix<Real, 3, 6>;
/// A rotation matrix.
pub type Rot3 = Rotation3<Real>;
/// A fixed-size vector of any dimension.
pub type VecN<const N: usize> = SVector<Real, N>;

/// The cross-product matrix $S(v)$ with $S(v)\,w = v \times w$.
#[must_use]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation $\exp(S(\theta))$ (Rodrigues), `theta` in radians about its own axis.
#[must_use]
pub fn exp_so3(theta: &Vec3) -> Rot3 {
    Rot3::new(*theta)
}

/// `true` when every component is finite.
#[must_use]
pub fn all_finite<const N: usize>(v: &VecN<N>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// $x = M^{-1}b$ for a symmetric positive definite 3×3 `m` by Cholesky, $M = LL^T$ (only the
/// lower triangle of `m` is read). `None` when a pivot is not positive (or NaN): `m` is not
/// positive definite. Written out for the 3×3 mass matrices of the dynamics, where it is a
/// few times faster than the generic factorisation.
#[must_use]
#[inline]
pub fn solve_spd3(m: &Mat3, b: &Vec3) -> Option<Vec3> {
    let d0 = m[(0, 0)];
    if !(d0 > 0.0) {
        return None;
    }
    let l00 = d0.sqrt();
    let l10 = m[(1, 0)] / l00;
    let l20 = m[(2, 0)] / l00;
    let d1 = m[(1, 1)] - l10 * l10;
    if !(d1 > 0.0) {
        return None;
    }
    let l11 = d1.sqrt();
    let l21 = (m[(2, 1)] - l20 * l10) / l11;
    let d2 = m[(2, 2)] - l20 * l20 - l21 * l21;
    if !(d2 > 0.0) {
        return None;
    }
    let l22 = d2.sqrt();
    let y0 = b.x / l00;
    let y1 = (b.y - l10 * y0) / l11;
    let y2 = (b.z - l20 * y0 - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    Some(Vec3::new(x0, x1, x2))
}

/// A 3-vector from an array.
#[must_use]
pub fn v3(a: [Real; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spd_solve_matches_the_generic_cholesky() {
        let a = Mat3::new(2.0, 0.3, -0.7, 0.1, 1.5, 0.4, 0.9, -0.2, 3.0);
        let m = a * a.transpose() + Mat3::identity() * 0.1;
        let b = Vec3::new(1.0, -2.0, 0.5);
        let x = solve_spd3(&m, &b).expect("positive definite");
        let reference = m.cholesky().expect("positive definite").solve(&b);
        assert!((x - reference).norm() < 1e-13 * reference.norm());
        assert!((m * x - b).norm() < 1e-13);
        let indefinite = Mat3::from_diagonal(&Vec3::new(1.0, -1.0, 1.0));
        assert_eq!(solve_spd3(&indefinite, &b), None);
        assert_eq!(solve_spd3(&(m * f64::NAN), &b), None);
    }

    #[test]
    fn skew_is_cross_product() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.7, 0.4, 1.1);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
