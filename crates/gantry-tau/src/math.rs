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

/// The cross-product matrix $S(v)$ with $S(v) w = v \times w$.
#[must_use]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation vector of `r` (axis times angle, rad), the inverse of
/// [`exp_so3`], accurate to round-off for small angles.
#[must_use]
pub fn log_so3(r: &Rot3) -> Vec3 {
    let m = r.matrix();
    let v = 0.5
        * Vec3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let s = v.norm();
    let c = 0.5 * (m.trace() - 1.0);
    if c < -0.9 {
        // Near π the skew part vanishes; nalgebra's axis extraction is accurate there.
        return r.scaled_axis();
    }
    let theta = s.atan2(c);
    if s < 1e-300 { v } else { v * (theta / s) }
}

/// The rotation $\exp(S(\theta))$, `theta` in radians about its own axis, by Rodrigues'
/// formula $I + a S + b S^2$, $a = \sin t/t$, $b = (1-\cos t)/t^2$, $t = |\theta|$, with the
/// Taylor series of $a$ and $b$ (to $t^4$, truncation below $10^{-18}$) for $t < 10^{-3}$: no
/// trigonometric calls and no division for the small Newton updates and warm-start
/// predictions.
#[inline]
#[must_use]
pub fn exp_so3(theta: &Vec3) -> Rot3 {
    let t2 = theta.norm_squared();
    let (a, b) = if t2 < 1e-6 {
        // Multiplications by the coefficients' reciprocals: no division on this path.
        (
            1.0 - t2 * (1.0 / 6.0) * (1.0 - t2 * (1.0 / 20.0)),
            0.5 - t2 * (1.0 / 24.0) * (1.0 - t2 * (1.0 / 30.0)),
        )
    } else {
        let t = t2.sqrt();
        let (sin, cos) = t.sin_cos();
        (sin / t, (1.0 - cos) / t2)
    };
    let (x, y, z) = (theta.x, theta.y, theta.z);
    Rot3::from_matrix_unchecked(Mat3::new(
        1.0 + b * (x * x - t2),
        b * x * y - a * z,
        b * x * z + a * y,
        b * x * y + a * z,
        1.0 + b * (y * y - t2),
        b * y * z - a * x,
        b * x * z - a * y,
        b * y * z + a * x,
        1.0 + b * (z * z - t2),
    ))
}

/// The left Jacobian of SO(3), $J_l(\phi) = I + \frac{1-\cos t}{t^2} S(\phi) +
/// \frac{t-\sin t}{t^3} S(\phi)^2$, $t = |\phi|$: $\exp(S(\phi + d\phi)) =
/// \exp(S(J_l(\phi)\,d\phi))\exp(S(\phi))$ to first order (Taylor series for $t < 10^{-3}$).
#[must_use]
pub fn left_jacobian_so3(phi: &Vec3) -> Mat3 {
    let t2 = phi.norm_squared();
    let (a, b) = if t2 < 1e-6 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t = t2.sqrt();
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let s = skew(phi);
    Mat3::identity() + s * a + s * s * b
}

/// The inverse of [`left_jacobian_so3`],
/// $J_l^{-1}(\phi) = I - \tfrac12 S(\phi) + \big(\frac{1}{t^2} - \frac{1+\cos t}{2t\sin t}\big) S(\phi)^2$
/// (Taylor series for $t < 10^{-3}$): $\log(\exp(S(\delta))\exp(S(\phi))) \approx \phi + J_l^{-1}(\phi)\,\delta$.
#[must_use]
pub fn left_jacobian_inv_so3(phi: &Vec3) -> Mat3 {
    let t2 = phi.norm_squared();
    let c = if t2 < 1e-6 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let s = skew(phi);
    Mat3::identity() - s * 0.5 + s * s * c
}

/// `true` when every component is finite.
#[must_use]
#[inline]
pub fn all_finite<const N: usize>(v: &VecN<N>) -> bool {
    finite_values(v.as_slice())
}

/// `true` when every value is finite, without a branch per value: $x \cdot 0$ is $0$ for a
/// finite $x$ and NaN for $\pm\infty$ or NaN, so the sum of the products is $0$ exactly when all
/// values are finite.
#[must_use]
#[inline]
pub fn finite_values(values: &[f64]) -> bool {
    values.iter().fold(0.0, |sum, x| sum + x * 0.0) == 0.0
}

/// $x = M^{-1}b$ for a symmetric positive definite 3×3 `m` (only the lower triangle is read),
/// by the adjugate: $x = \operatorname{adj}(M) b/\det M$, as nalgebra inverts 3×3 matrices.
/// `None` unless $M$ is positive definite by Sylvester's criterion ($m_{00} > 0$, the leading
/// 2×2 minor $> 0$, $\det M > 0$; NaN fails). All cofactors are independent products, so the
/// solve has one division on its dependency chain (a Cholesky factorisation has three square
/// roots and several divisions in sequence), which matters inside an integrator where each
/// evaluation waits for the previous one. The forward error is $O(\kappa(M) \varepsilon)$ as
/// for Cholesky.
#[must_use]
#[inline]
pub fn solve_spd3(m: &Mat3, b: &Vec3) -> Option<Vec3> {
    let (m00, m10, m20) = (m[(0, 0)], m[(1, 0)], m[(2, 0)]);
    let (m11, m21, m22) = (m[(1, 1)], m[(2, 1)], m[(2, 2)]);
    let c00 = m11 * m22 - m21 * m21;
    let c10 = m20 * m21 - m10 * m22;
    let c20 = m10 * m21 - m11 * m20;
    let c11 = m00 * m22 - m20 * m20;
    let c21 = m10 * m20 - m00 * m21;
    let c22 = m00 * m11 - m10 * m10;
    let det = m00 * c00 + m10 * c10 + m20 * c20;
    if !(m00 > 0.0 && c22 > 0.0 && det > 0.0) {
        return None;
    }
    let inv = 1.0 / det;
    Some(Vec3::new(
        (c00 * b.x + c10 * b.y + c20 * b.z) * inv,
        (c10 * b.x + c11 * b.y + c21 * b.z) * inv,
        (c20 * b.x + c21 * b.y + c22 * b.z) * inv,
    ))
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
    fn finite_values_finds_every_non_finite_value() {
        assert!(finite_values(&[
            1.0,
            -2.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            0.0
        ]));
        assert!(finite_values(&[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..4 {
                let mut v = [1.0, f64::MAX, -3.0, 0.0];
                v[i] = bad;
                assert!(!finite_values(&v), "{v:?}");
            }
        }
        assert!(!finite_values(&[f64::INFINITY, f64::NEG_INFINITY]));
    }

    #[test]
    fn left_jacobian_matches_finite_differences_and_its_inverse() {
        for phi in [Vec3::new(0.3, -0.5, 0.2), Vec3::new(1e-4, 2e-4, -1e-4)] {
            let jl = left_jacobian_so3(&phi);
            assert!((jl * left_jacobian_inv_so3(&phi) - Mat3::identity()).norm() < 1e-14);
            let r0 = exp_so3(&phi);
            for i in 0..3 {
                let h = 1e-6;
                let mut d = Vec3::zeros();
                d[i] = h;
                let (rp, rm) = (exp_so3(&(phi + d)), exp_so3(&(phi - d)));
                // exp(S(phi + d)) exp(S(phi))^T = exp(S(J_l d)).
                let fd =
                    (log_so3(&(rp * r0.inverse())) - log_so3(&(rm * r0.inverse()))) / (2.0 * h);
                assert!(
                    (fd - jl.column(i)).norm() < 1e-9,
                    "{fd} vs {}",
                    jl.column(i)
                );
            }
        }
    }

    #[test]
    fn skew_is_cross_product() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.7, 0.4, 1.1);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
