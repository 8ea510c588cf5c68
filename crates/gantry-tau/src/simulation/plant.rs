//! Plants (the simulated "true" robot) and their fixed-step RK4 integration under a
//! zero-order-held force.

use super::error::SimulationError;
use crate::dynamics::{self, Friction};
use crate::kinematics::general::{self, NewtonOptions, PlatePose};
use crate::kinematics::{chain, general_diff};
use crate::math::{Mat6x3, Vec3};
use crate::robot::{ChainModel, Robot};

/// The cart state: positions and velocities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartState {
    /// Cart positions $q$, m.
    pub q: Vec3,
    /// Cart velocities $\dot q$, m/s.
    pub qd: Vec3,
}

/// A simulated robot seen from its carts: $\ddot q = f(t, q, \dot q, \tau)$.
pub trait Plant {
    /// Cart accelerations $\ddot q$ (m/s²) for cart state (`q`, `qd`) and actuator forces `tau`
    /// (N, along the tracks) at time `t` (s).
    ///
    /// # Errors
    /// When the plant cannot be evaluated (e.g. no assembly, singular).
    fn acceleration(
        &mut self,
        t: f64,
        q: &Vec3,
        qd: &Vec3,
        tau: &Vec3,
    ) -> Result<Vec3, SimulationError>;

    /// The TCP position (m, world frame) for cart positions `q`, for the log.
    ///
    /// # Errors
    /// When the forward kinematics fails.
    fn tcp(&mut self, q: &Vec3) -> Result<Vec3, SimulationError>;

    /// The stroke `[min, max]` of each cart, m (for divergence detection).
    fn strokes(&self) -> [[f64; 2]; 3];
}

/// Independent carts with mass, spring, damper and a constant external force:
/// $m_i\ddot q_i = \tau_i + f_i - k_i q_i - c_i\dot q_i$.
///
/// A test plant: its closed-loop behaviour under a PID and the exact solution of its free motion
/// are known analytically. Its "TCP" is $q$ itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPlant {
    /// Masses $m_i$, kg (must be > 0).
    pub mass: Vec3,
    /// Spring stiffnesses $k_i$, N/m.
    pub stiffness: Vec3,
    /// Viscous dampings $c_i$, N s/m.
    pub damping: Vec3,
    /// Constant external force $f_i$, N.
    pub bias: Vec3,
    /// Strokes, m.
    pub strokes: [[f64; 2]; 3],
}

impl CartPlant {
    /// Free carts of mass `mass` (kg each) with strokes $[-10, 10]$ m.
    #[must_use]
    pub fn free(mass: f64) -> Self {
        Self {
            mass: Vec3::repeat(mass),
            stiffness: Vec3::zeros(),
            damping: Vec3::zeros(),
            bias: Vec3::zeros(),
            strokes: [[-10.0, 10.0]; 3],
        }
    }
}

impl Plant for CartPlant {
    fn acceleration(
        &mut self,
        _t: f64,
        q: &Vec3,
        qd: &Vec3,
        tau: &Vec3,
    ) -> Result<Vec3, SimulationError> {
        let f = tau + self.bias - self.stiffness.component_mul(q) - self.damping.component_mul(qd);
        Ok(f.component_div(&self.mass))
    }

    fn tcp(&mut self, q: &Vec3) -> Result<Vec3, SimulationError> {
        Ok(*q)
    }

    fn strokes(&self) -> [[f64; 2]; 3] {
        self.strokes
    }
}

/// One classical RK4 step of length `h` (s) from `state` at time `t` with the force `tau` held
/// constant:
/// $k_1 = f(t, y)$, $k_2 = f(t + h/2, y + h k_1/2)$, $k_3 = f(t + h/2, y + h k_2/2)$,
/// $k_4 = f(t + h, y + h k_3)$, $y^+ = y + h(k_1 + 2k_2 + 2k_3 + k_4)/6$ with
/// $y = (q, \dot q)$, $f = (\dot q, \ddot q)$. Local error $O(h^5)$, global $O(h^4)$.
///
/// # Errors
/// The plant's errors.
pub fn rk4_step(
    plant: &mut dyn Plant,
    t: f64,
    state: &CartState,
    tau: &Vec3,
    h: f64,
) -> Result<CartState, SimulationError> {
    let (q, v) = (state.q, state.qd);
    let a1 = plant.acceleration(t, &q, &v, tau)?;
    let (q2, v2) = (q + v * (0.5 * h), v + a1 * (0.5 * h));
    let a2 = plant.acceleration(t + 0.5 * h, &q2, &v2, tau)?;
    let (q3, v3) = (q + v2 * (0.5 * h), v + a2 * (0.5 * h));
    let a3 = plant.acceleration(t + 0.5 * h, &q3, &v3, tau)?;
    let (q4, v4) = (q + v3 * h, v + a3 * h);
    let a4 = plant.acceleration(t + h, &q4, &v4, tau)?;
    Ok(CartState {
        q: q + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0),
        qd: v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
    })
}

/// Integrates one control period `dt` (s) from `t` in `substeps` equal RK4 steps with `tau`
/// held (zero-order hold).
///
/// # Errors
/// The plant's errors; [`SimulationError::InvalidConfig`] for zero sub-steps.
pub fn integrate(
    plant: &mut dyn Plant,
    t: f64,
    state: &CartState,
    tau: &Vec3,
    dt: f64,
    substeps: usize,
) -> Result<CartState, SimulationError> {
    if substeps == 0 {
        return Err(SimulationError::config("substeps", "must be >= 1"));
    }
    let h = dt / substeps as f64;
    let mut s = *state;
    for j in 0..substeps {
        s = rk4_step(plant, t + j as f64 * h, &s, tau, h)?;
    }
    Ok(s)
}

/// The general model of a "true" robot as the plant [Dressler2007, Sec. II-D]:
/// $M(q)\ddot q + h(q,\dot q) + f(\dot q) = \tau + Q_g(q)$ with the plate pose from the forward
/// kinematics (Newton, converged to [`GeneralPlant::newton`]'s tolerance at every evaluation).
///
/// Warm start: at each evaluation (RK4 stage or control sample, [`Plant::tcp`]) the plant
/// stores the pose and the closure map $G = A^{-1}B$ (plate twist per cart velocity); the next
/// evaluation then starts Newton from the first-order prediction
/// $x \approx x_0 + G_v\,\Delta q$, $R \approx \exp([G_\omega\Delta q]_\times)R_0$,
/// $\Delta q = q - q_0$, whose error is $O(|\Delta q|^2)$, so one Newton iteration reaches the
/// tolerance. The prediction only chooses the starting point: the result is the converged FK.
#[derive(Clone, Debug, PartialEq)]
pub struct GeneralPlant {
    /// The simulated robot.
    pub robot: Robot,
    /// Cart friction $f(\dot q)$ (default off).
    pub friction: Friction,
    /// Stopping rule of the forward kinematics.
    pub newton: NewtonOptions,
    last: Option<(Vec3, PlatePose)>,
    anchor: Option<(Vec3, PlatePose, Mat6x3)>,
}

impl GeneralPlant {
    /// Largest cart displacement from the anchor (the last evaluation) for which the first-order
    /// prediction is used as the Newton start, m (a control period moves the carts < 1 mm;
    /// farther away, e.g. when the plant is reused for another run, FK starts cold).
    pub const PREDICTION_RANGE: f64 = 0.01;

    /// The plant of `robot` with `friction`, cold-started.
    #[must_use]
    pub fn new(robot: Robot, friction: Friction) -> Self {
        Self {
            robot,
            friction,
            newton: NewtonOptions::default(),
            last: None,
            anchor: None,
        }
    }

    /// The plate pose of the last evaluation, if any.
    #[must_use]
    pub fn last_pose(&self) -> Option<&PlatePose> {
        self.last.as_ref().map(|(_, p)| p)
    }

    /// The Newton starting point for cart positions `q`: the prediction from the anchor when
    /// `q` is within [`GeneralPlant::PREDICTION_RANGE`] of it, else the last pose if that is
    /// as close, else `None` (a cold start).
    fn guess(&self, q: &Vec3) -> Option<PlatePose> {
        match &self.anchor {
            Some((q0, pose, g)) if (q - q0).amax() <= Self::PREDICTION_RANGE => {
                let twist = g * (q - q0);
                let w = Vec3::new(twist[3], twist[4], twist[5]);
                Some(PlatePose {
                    position: pose.position + Vec3::new(twist[0], twist[1], twist[2]),
                    rotation: general::exp_rotation(&w) * pose.rotation,
                })
            }
            _ => self
                .last
                .filter(|(q1, _)| (q - q1).amax() <= Self::PREDICTION_RANGE)
                .map(|(_, p)| p),
        }
    }
}

impl Plant for GeneralPlant {
    fn acceleration(
        &mut self,
        _t: f64,
        q: &Vec3,
        qd: &Vec3,
        tau: &Vec3,
    ) -> Result<Vec3, SimulationError> {
        let net = if self.friction.is_off() {
            *tau
        } else {
            self.friction.apply(tau, qd)
        };
        let guess = self.guess(q);
        let (qdd, sol, g) = dynamics::general::forward_with_fk_map(
            &self.robot,
            q,
            qd,
            &net,
            guess.as_ref(),
            &self.newton,
        )?;
        self.last = Some((*q, sol.pose));
        // The dynamics computed G at this pose anyway: predict the next stage from here.
        self.anchor = Some((*q, sol.pose, g));
        Ok(qdd)
    }

    fn tcp(&mut self, q: &Vec3) -> Result<Vec3, SimulationError> {
        let guess = self.guess(q);
        let (sol, (delta, rho)) =
            general::forward_with_links(&self.robot, q, guess.as_ref(), &self.newton)?;
        self.last = Some((*q, sol.pose));
        self.anchor = general_diff::closure_motion(&self.robot, &delta, &rho, &Vec3::zeros())
            .ok()
            .map(|(g, _, _)| (*q, sol.pose, g));
        Ok(sol.pose.tcp(&self.robot))
    }

    fn strokes(&self) -> [[f64; 2]; 3] {
        std::array::from_fn(|i| self.robot.tracks()[i].stroke)
    }
}

/// A per-chain model as the plant: the non-parallel point-mass dynamics
/// $J^T(M_1 + M_2J)\ddot q = \tau - f(\dot q) - J^T(M_2\beta + G)$ of a [`ChainModel`] (for a
/// parallel model this is the paper's eq. (11)), with closed-form FK. Fast; exact only for robots
/// whose clusters are parallelograms (constant plate orientation).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainPlant {
    /// The simulated chain model.
    pub model: ChainModel,
    /// Cart friction $f(\dot q)$ (default off).
    pub friction: Friction,
}

impl Plant for ChainPlant {
    fn acceleration(
        &mut self,
        _t: f64,
        q: &Vec3,
        qd: &Vec3,
        tau: &Vec3,
    ) -> Result<Vec3, SimulationError> {
        let net = self.friction.apply(tau, qd);
        Ok(dynamics::nonparallel::forward(&self.model, q, qd, &net)?)
    }

    fn tcp(&mut self, q: &Vec3) -> Result<Vec3, SimulationError> {
        Ok(chain::forward(&self.model, q)?)
    }

    fn strokes(&self) -> [[f64; 2]; 3] {
        std::array::from_fn(|i| self.model.chains()[i].stroke)
    }
}
