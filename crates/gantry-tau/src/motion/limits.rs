//! The drives' limits a plan respects, per cart, and the TCP speed.

use super::error::PlanError;
use crate::dynamics::friction::Friction;

/// Limits of a plan: every one holds on every sample of the control rate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// $|\dot q_i| \le$ this, m/s.
    pub velocity: [f64; 3],
    /// $|\ddot q_i| \le$ this, m/s².
    pub acceleration: [f64; 3],
    /// $|\tau_i| \le$ this, N: the actuator force of the exact inverse dynamics, friction
    /// included when `friction` is given.
    pub force: [f64; 3],
    /// The TCP's speed $|\dot p| \le$ this, m/s (none: no limit).
    #[serde(default)]
    pub tcp_speed: Option<f64>,
    /// Cart friction the drives must overcome (viscous and Coulomb; none: rigid body only).
    #[serde(default)]
    pub friction: Option<Friction>,
}

impl Limits {
    /// Checks every limit is positive and finite, and friction coefficients are finite and
    /// not negative.
    ///
    /// # Errors
    /// [`PlanError::Option`] naming the field.
    pub fn validate(&self) -> Result<(), PlanError> {
        let positive = |field: &'static str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite() && *x > 0.0) {
                Ok(())
            } else {
                Err(PlanError::Option {
                    field,
                    reason: format!("every value must be positive and finite, got {v:?}"),
                })
            }
        };
        positive("velocity", &self.velocity)?;
        positive("acceleration", &self.acceleration)?;
        positive("force", &self.force)?;
        if let Some(v) = self.tcp_speed {
            positive("tcp_speed", &[v])?;
        }
        if let Some(f) = &self.friction {
            let ok = f
                .viscous
                .iter()
                .chain(&f.coulomb)
                .all(|c| c.is_finite() && *c >= 0.0);
            if !ok {
                return Err(PlanError::Option {
                    field: "friction",
                    reason: "viscous and Coulomb coefficients must be finite and not negative"
                        .into(),
                });
            }
        }
        Ok(())
    }
}
