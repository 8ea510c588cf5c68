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

/// A 3-vector from an array.
#[must_use]
pub fn v3(a: [Real; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_is_cross_product() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.7, 0.4, 1.1);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
