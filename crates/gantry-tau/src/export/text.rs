//! Number and element formatting shared by the exporters, and the point-mass conventions
//! (`docs/export.md`).

use nalgebra::UnitQuaternion;

use crate::math::{Mat3, Vec3};

/// The mass written for a massless body, kg (MuJoCo rejects moving bodies without mass).
pub const MIN_MASS: f64 = 1e-9;

/// The smallest principal inertia written, kg m².
pub const MIN_INERTIA: f64 = 1e-12;

/// A mass as written: at least [`MIN_MASS`].
pub(super) fn mass(m: f64) -> f64 {
    m.max(MIN_MASS)
}

/// $\tfrac25 m r^2$, at least [`MIN_INERTIA`].
pub(super) fn sphere(m: f64, r: f64) -> f64 {
    (0.4 * mass(m) * r * r).max(MIN_INERTIA)
}

/// The plate's inertia about its centre of mass: the file's when it is positive definite, else
/// the file's plus the sphere's.
pub(super) fn plate_inertia(inertia: &Mat3, m: f64, r: f64) -> Mat3 {
    let definite = inertia
        .cholesky()
        .is_some_and(|c| c.l().diagonal().iter().all(|d| d * d >= MIN_INERTIA));
    if definite {
        *inertia
    } else {
        inertia + Mat3::identity() * sphere(m, r)
    }
}

/// A number as MuJoCo reads it back exactly (Rust's shortest round-trip form; exponent notation
/// for very small and very large magnitudes).
pub(super) fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-4..1e7).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `x y z`.
pub(super) fn vec(v: &Vec3) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// `v v v`.
pub(super) fn triple(v: f64) -> String {
    let s = num(v);
    format!("{s} {s} {s}")
}

/// `w x y z` (MuJoCo's order).
pub(super) fn quaternion(q: &UnitQuaternion<f64>) -> String {
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// `ixx iyy izz ixy ixz iyz` (MuJoCo's `fullinertia`).
pub(super) fn full_inertia(i: &Mat3) -> String {
    format!(
        "{} {} {} {} {} {}",
        num(i[(0, 0)]),
        num(i[(1, 1)]),
        num(i[(2, 2)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 2)])
    )
}

/// XML attribute text.
pub(super) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
