//! The parameterisations of a chain's track vector ([`Track`]) and the basis of a direction.

use crate::math::Vec3;

/// How a track vector $c$ depends on its parameters $w$.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Track {
    /// $c$ fixed (no parameters).
    Given(Vec3),
    /// $c = w$ (three parameters: direction and scale).
    Free,
    /// $c = s\,(\cos\phi\cos\theta\, e_1 + \cos\phi\sin\theta\, e_2 + \sin\phi\, e_3)$,
    /// $w = (\theta, \phi)$, the scale $s$ fixed, $e_1$ along the initial direction.
    Angles {
        /// $e_1, e_2, e_3$.
        basis: [Vec3; 3],
        /// $s$.
        scale: f64,
    },
}

impl Track {
    /// Number of parameters.
    pub(crate) fn dims(&self) -> usize {
        match self {
            Self::Given(_) => 0,
            Self::Free => 3,
            Self::Angles { .. } => 2,
        }
    }

    /// The initial parameters for an initial vector `c0` (the one `Angles` was built around).
    pub(crate) fn start(&self, c0: &Vec3) -> [f64; 3] {
        match self {
            Self::Free => [c0.x, c0.y, c0.z],
            Self::Given(_) | Self::Angles { .. } => [0.0; 3],
        }
    }

    /// $c(w)$ and the columns $\partial c/\partial w_j$.
    pub(crate) fn eval(&self, w: &[f64]) -> (Vec3, [Vec3; 3]) {
        match *self {
            Self::Given(c) => (c, [Vec3::zeros(); 3]),
            Self::Free => (
                Vec3::new(w[0], w[1], w[2]),
                [Vec3::x(), Vec3::y(), Vec3::z()],
            ),
            Self::Angles { basis: e, scale } => {
                let (st, ct) = w[0].sin_cos();
                let (sp, cp) = w[1].sin_cos();
                let u = e[0] * (cp * ct) + e[1] * (cp * st) + e[2] * sp;
                let du_th = (e[1] * ct - e[0] * st) * cp;
                let du_ph = -(e[0] * ct + e[1] * st) * sp + e[2] * cp;
                (u * scale, [du_th * scale, du_ph * scale, Vec3::zeros()])
            }
        }
    }

    /// The parameter names (`c_x`, … or `theta`, `phi`).
    pub(crate) fn names(&self) -> &'static [&'static str] {
        match self {
            Self::Given(_) => &[],
            Self::Free => &["c_x", "c_y", "c_z"],
            Self::Angles { .. } => &["theta", "phi"],
        }
    }
}

/// Orthonormal basis with `e[0]` along `u`.
pub(crate) fn basis(u: &Vec3) -> [Vec3; 3] {
    let e0 = u.normalize();
    let helper = if e0.z.abs() < 0.9 {
        Vec3::z()
    } else {
        Vec3::x()
    };
    let e2 = e0.cross(&helper).cross(&e0).normalize();
    let e1 = e2.cross(&e0);
    [e0, e1, e2]
}
