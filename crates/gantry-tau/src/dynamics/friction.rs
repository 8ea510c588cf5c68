//! Optional cart friction: viscous plus Coulomb with a smooth sign. Off by default.

use crate::math::Vec3;

/// Cart friction $f_i(\dot q_i) = b_i\dot q_i + F_{c,i}\tanh(\dot q_i / v_s)$, per track.
///
/// [`Friction::force`] is the force the friction *resists* with: the equation of motion becomes
/// $M\ddot q + h + f(\dot q) = \tau + Q_g$ (the force the friction exerts on cart $i$ is $-f_i$).
/// Units: $\dot q$ in m s⁻¹ (articular), forces in N.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Friction {
    /// Viscous coefficients $b_i$, N s m⁻¹. Default 0.
    pub viscous: [f64; 3],
    /// Coulomb levels $F_{c,i}$, N. Default 0.
    pub coulomb: [f64; 3],
    /// Smoothing velocity $v_s$ of the sign, m s⁻¹. Default `1e-3`: the Coulomb force reaches
    /// 76 % of its level at 1 mm/s. Smaller is closer to a true sign but stiffer to integrate;
    /// a value `<= 0` or non-finite selects the discontinuous sign (0 at rest).
    pub smoothing_velocity: f64,
}

impl Default for Friction {
    /// No friction (all coefficients zero), $v_s = 10^{-3}$ m/s.
    fn default() -> Self {
        Self {
            viscous: [0.0; 3],
            coulomb: [0.0; 3],
            smoothing_velocity: 1e-3,
        }
    }
}

impl Friction {
    /// `true` when every coefficient is zero (the default).
    #[must_use]
    pub fn is_off(&self) -> bool {
        self.viscous.iter().chain(&self.coulomb).all(|c| *c == 0.0)
    }

    /// The friction force $f_i = b_i\dot q_i + F_{c,i}\tanh(\dot q_i/v_s)$, N, for cart velocities
    /// `qd` (m/s). Odd in $\dot q$, $|f_i| \le b_i|\dot q_i| + F_{c,i}$, smooth for $v_s > 0$.
    #[must_use]
    pub fn force(&self, qd: &Vec3) -> Vec3 {
        let vs = self.smoothing_velocity;
        let smooth = vs.is_finite() && vs > 0.0;
        Vec3::from_fn(|i, _| {
            let v = qd[i];
            let sign = if smooth {
                (v / vs).tanh()
            } else if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            };
            self.viscous[i] * v + self.coulomb[i] * sign
        })
    }

    /// The net actuation $\tau - f(\dot q)$ that drives the frictionless model.
    #[must_use]
    pub fn apply(&self, tau: &Vec3, qd: &Vec3) -> Vec3 {
        tau - self.force(qd)
    }
}

impl From<&crate::robot::FrictionParams> for Friction {
    /// The viscous and Coulomb parts of a robot file's `[friction]` (its offsets are not
    /// friction: see [`crate::robot::FrictionParams::offset`]).
    fn from(f: &crate::robot::FrictionParams) -> Self {
        Self {
            viscous: f.viscous,
            coulomb: f.coulomb,
            smoothing_velocity: f.smoothing_velocity,
        }
    }
}
