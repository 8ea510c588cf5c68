//! Feedback controllers: the trait and the paper's independent PID per cart
//! [Dressler2007, Sec. III-B, Fig. 6].

use serde::{Deserialize, Serialize};

use super::error::SimulationError;
use super::reference::JointReference;
use crate::math::Vec3;

/// A discrete feedback controller called once per control period with the measured cart state;
/// its output is held (zero-order hold) until the next call.
pub trait Controller {
    /// Clears the internal state (integrator, filters) before a new run.
    fn reset(&mut self);
    /// The feedback force on each cart (N, along its track) at time `t` (s) for measured cart
    /// positions `q` (m) and velocities `qd` (m/s) and the reference of this sample.
    fn command(&mut self, t: f64, q: &Vec3, qd: &Vec3, reference: &JointReference) -> Vec3;
}

/// Gains of the per-cart PID, equal for the three carts.
///
/// The defaults place the three closed-loop poles of one cart of effective mass
/// $m = 30$ kg (20 kg cart plus its share of the 10 kg plate and the links) at $s = -\omega_c$
/// with $\omega_c = 30$ rad/s: $k_p = 3m\omega_c^2$, $k_i = m\omega_c^3$, $k_d = 3m\omega_c$
/// (characteristic polynomial $m s^3 + k_d s^2 + k_p s + k_i = m(s+\omega_c)^3$). For another
/// effective mass $m'$ the loop stays stable while $k_d k_p > m' k_i$ (Routh–Hurwitz), i.e. for
/// $m' < 9m = 270$ kg, and well damped near 30 kg; $\omega_c$ is far below the 1 kHz control
/// rate and the derivative filter's corner.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidGains {
    /// Proportional gain $k_p$, N/m. Default 81 000.
    pub kp: f64,
    /// Integral gain $k_i$, N/(m s). Default 810 000.
    pub ki: f64,
    /// Derivative gain $k_d$, N s/m. Default 2 700.
    pub kd: f64,
    /// Time constant $T_f$ of the first-order filter on the error before differentiation, s.
    /// Default 0.002 (an 80 Hz corner, about 17 times the 4.8 Hz loop bandwidth; must be ≥ 0).
    pub derivative_filter: f64,
    /// Output limit of the PID (and the anti-windup clamp), N per cart. Default 2 000.
    pub output_limit: f64,
}

impl Default for PidGains {
    fn default() -> Self {
        Self::for_mass(crate::robot::GANTRY_TAU_CART_MASS)
    }
}

impl PidGains {
    /// The default gains for a cart of effective mass `m` (kg) instead of 30 kg: the three
    /// poles at $-\omega_c = -30$ rad/s, $k_p = 3m\omega_c^2$, $k_i = m\omega_c^3$,
    /// $k_d = 3m\omega_c$ (the filter and the output limit as the default's). A 30 kg loop
    /// on a 0.3 kg delta carriage would put its poles near 300 rad/s and diverge at 1 kHz.
    #[must_use]
    pub fn for_mass(m: f64) -> Self {
        let w = 30.0;
        Self {
            kp: 3.0 * m * w * w,
            ki: m * w * w * w,
            kd: 3.0 * m * w,
            derivative_filter: 0.002,
            output_limit: 2000.0,
        }
    }

    /// Checks that the gains are finite and non-negative and the limit positive.
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`] naming the gain.
    pub fn validate(&self) -> Result<(), SimulationError> {
        for (field, v) in [
            ("gains.kp", self.kp),
            ("gains.ki", self.ki),
            ("gains.kd", self.kd),
            ("gains.derivative_filter", self.derivative_filter),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimulationError::config(
                    field,
                    format!("must be >= 0 (got {v})"),
                ));
            }
        }
        if !(self.output_limit > 0.0) {
            return Err(SimulationError::config(
                "gains.output_limit",
                format!("must be > 0 (got {})", self.output_limit),
            ));
        }
        Ok(())
    }
}

/// A discrete PID per cart at a fixed period $\Delta t$:
///
/// $e_k = q_{ref,k} - q_k$,
/// $e_{f,k} = e_{f,k-1} + \frac{\Delta t}{T_f + \Delta t}(e_k - e_{f,k-1})$ (first-order filter,
/// backward Euler),
/// $u_k = k_p e_k + k_i I_k + k_d (e_{f,k} - e_{f,k-1})/\Delta t$, clamped to $\pm u_{max}$,
/// $I_{k+1} = I_k + e_k\Delta t$ unless the output is saturated and $e_k$ pushes it further
/// (conditional integration: anti-windup by clamping).
///
/// The filter starts at the first error (no derivative kick).
#[derive(Clone, Debug, PartialEq)]
pub struct Pid {
    gains: PidGains,
    dt: f64,
    integral: Vec3,
    filtered: Vec3,
    started: bool,
}

impl Pid {
    /// A PID with `gains` called every `dt` seconds.
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`] for invalid gains or a non-positive period.
    pub fn new(gains: PidGains, dt: f64) -> Result<Self, SimulationError> {
        gains.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimulationError::config(
                "control_rate",
                format!("period must be > 0 (got {dt})"),
            ));
        }
        Ok(Self {
            gains,
            dt,
            integral: Vec3::zeros(),
            filtered: Vec3::zeros(),
            started: false,
        })
    }

    /// The gains.
    #[must_use]
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// The integrator state $I$, m s.
    #[must_use]
    pub fn integral(&self) -> Vec3 {
        self.integral
    }
}

impl Controller for Pid {
    fn reset(&mut self) {
        self.integral = Vec3::zeros();
        self.filtered = Vec3::zeros();
        self.started = false;
    }

    fn command(&mut self, _t: f64, q: &Vec3, _qd: &Vec3, reference: &JointReference) -> Vec3 {
        let g = &self.gains;
        let e = reference.q - q;
        if !self.started {
            self.filtered = e;
            self.started = true;
        }
        let alpha = self.dt / (g.derivative_filter + self.dt);
        let filtered = self.filtered + (e - self.filtered) * alpha;
        let de = (filtered - self.filtered) / self.dt;
        self.filtered = filtered;
        let limit = g.output_limit;
        let mut u = Vec3::zeros();
        for i in 0..3 {
            let raw = g.kp * e[i] + g.ki * self.integral[i] + g.kd * de[i];
            u[i] = raw.clamp(-limit, limit);
            let winding_up = raw.abs() > limit && raw.signum() == e[i].signum();
            if !winding_up {
                self.integral[i] += e[i] * self.dt;
            }
        }
        u
    }
}
