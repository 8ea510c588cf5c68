//! Plants (the simulated "true" robot) and their fixed-step RK4 integration under a
//! zero-order-held force.

use super::error::SimulationError;
use crate::dynamics::{self, Friction};
use crate::kinematics::general::{self, NewtonOptions, PlatePose};
use crate::kinematics::{GeneralState, TcpPose, Workspace, chain};
use crate::math::{Mat6x3, Rot3, Vec3, Vec6};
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

    /// The TCP position (m, world frame) and plate orientation for cart positions `q`, for
    /// the log.
    ///
    /// # Errors
    /// When the forward kinematics fails.
    fn pose(&mut self, q: &Vec3) -> Result<TcpPose, SimulationError>;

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

    fn pose(&mut self, q: &Vec3) -> Result<TcpPose, SimulationError> {
        Ok(TcpPose {
            tcp: *q,
            rotation: Rot3::identity(),
        })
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
/// kinematics (Newton, converged to the workspace's tolerance at every evaluation).
///
/// A thin owner of a robot, a [`Workspace`] and the last evaluation; nothing in it can go stale
/// because nothing of it is public to change. Warm start: at each evaluation (RK4 stage) the
/// plant keeps the cart state, the pose, the closure map $G = A^{-1}B$ (plate twist per cart
/// velocity) and the bias acceleration $b = A^{-1}\gamma(\dot q_0)$ (plate acceleration at
/// $\ddot q = 0$). The next evaluation starts Newton from the Taylor expansion of the pose along
/// the path $q_0 + s\dot q_0$: $[\delta x; \delta\theta] = G \Delta q + \tfrac12 s^2 b$,
/// $x \approx x_0 + \delta x$, $R \approx \exp([\delta\theta]_\times)R_0$, with
/// $\Delta q = q - q_0$ and $s = \Delta q\cdot\dot q_0/|\dot q_0|^2$. Between RK4 stages
/// $\Delta q$ is parallel to $\dot q_0$ up to $O(h^2)$, so the prediction's error is
/// $O(|\Delta q|^3)$ and usually within the Newton tolerance already; otherwise one iteration
/// reaches it. The prediction only chooses the starting point: the result is the converged FK.
/// The state of [`Plant::pose`] is kept for the next evaluation at the same cart positions (the
/// first RK4 stage of the control period), and the workspace reuses the pivot order of the last
/// factorisation of the closure matrix while it stays stable (see `kinematics::lu6`).
#[derive(Clone, Debug)]
pub struct GeneralPlant {
    robot: Robot,
    friction: Friction,
    workspace: Workspace,
    anchor: Option<Anchor>,
    at_pose: Option<GeneralState>,
}

/// The last evaluation of the dynamics, the base of the next pose prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Anchor {
    q: Vec3,
    qd: Vec3,
    /// $1/|\dot q_0|^2$, zero (no second-order term) below 1e-12 m/s.
    inv_speed2: f64,
    pose: PlatePose,
    /// $G = A^{-1}B$ at the anchor.
    velocity_map: Mat6x3,
    /// $A^{-1}\gamma(\dot q_0)$ at the anchor.
    bias: Vec6,
}

impl GeneralPlant {
    /// Largest cart displacement from the anchor (the last evaluation) for which the
    /// prediction is used as the Newton start, m (a control period moves the carts < 1 mm;
    /// farther away, e.g. when the plant is reused for another run, FK starts cold).
    pub const PREDICTION_RANGE: f64 = 0.01;

    /// The plant of `robot` with `friction`, cold-started, FK to the default
    /// [`NewtonOptions`].
    #[must_use]
    pub fn new(robot: Robot, friction: Friction) -> Self {
        Self::with_newton(robot, friction, NewtonOptions::default())
    }

    /// The plant of `robot` with `friction` and the FK stopping rule `newton`.
    #[must_use]
    pub fn with_newton(robot: Robot, friction: Friction, newton: NewtonOptions) -> Self {
        Self {
            robot,
            friction,
            workspace: Workspace::new(newton),
            anchor: None,
            at_pose: None,
        }
    }

    /// The simulated robot.
    #[must_use]
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The cart friction $f(\dot q)$.
    #[must_use]
    pub fn friction(&self) -> &Friction {
        &self.friction
    }

    /// The plate pose the workspace holds as the next warm start: the last converged pose (or,
    /// after a failed evaluation, the prediction it started from), if any.
    #[must_use]
    pub fn last_pose(&self) -> Option<&PlatePose> {
        self.workspace.start().map(|(_, p)| p)
    }

    /// Sets the workspace's Newton start for cart positions `q`: the prediction from the anchor
    /// when `q` is within [`GeneralPlant::PREDICTION_RANGE`] of it and the prediction is
    /// finite, else the last pose if that is as close, else none (a cold start).
    fn predict_start(&mut self, q: &Vec3) {
        let predicted = self
            .anchor
            .as_ref()
            .filter(|a| (q - a.q).amax() <= Self::PREDICTION_RANGE)
            .and_then(|a| {
                let dq = q - a.q;
                let s = dq.dot(&a.qd) * a.inv_speed2;
                let step = a.velocity_map * dq + a.bias * (0.5 * s * s);
                // Near a singularity G may be huge: then start from the last pose instead.
                crate::math::all_finite(&step).then(|| PlatePose {
                    position: a.pose.position + Vec3::new(step[0], step[1], step[2]),
                    rotation: crate::math::exp_so3(&Vec3::new(step[3], step[4], step[5]))
                        * a.pose.rotation,
                })
            });
        match predicted {
            Some(pose) => self.workspace.start_at(q, &pose),
            None => {
                let near = self
                    .workspace
                    .start()
                    .is_some_and(|(q1, _)| (q - q1).amax() <= Self::PREDICTION_RANGE);
                if !near {
                    self.workspace.forget_start();
                }
            }
        }
    }

    /// The converged FK state at `q`, warm-started from [`Self::predict_start`].
    fn forward_kinematics(&mut self, q: &Vec3) -> Result<GeneralState, SimulationError> {
        self.predict_start(q);
        Ok(general::forward(&self.robot, q, &mut self.workspace)?)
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
        let state = match self.at_pose.take() {
            Some(s) if s.q() == q => s,
            _ => self.forward_kinematics(q)?,
        };
        let motion = state.motion(&self.robot, qd)?;
        // Keep the pivot order the factorisation settled on for the next evaluation.
        self.workspace.closure_pivots = motion.pivots;
        let qdd = dynamics::general::forward(&self.robot, &motion, &net)?;
        // The dynamics computed G and b at this pose anyway: predict the next stage from here.
        let speed2 = qd.norm_squared();
        self.anchor = Some(Anchor {
            q: *q,
            qd: *qd,
            // Below 1e-12 m/s the second-order term is negligible (and 1/|q̇|² could overflow).
            inv_speed2: if speed2 > 1e-24 { 1.0 / speed2 } else { 0.0 },
            pose: *state.pose(),
            velocity_map: *motion.velocity_map(),
            bias: *motion.bias_acceleration(),
        });
        Ok(qdd)
    }

    fn pose(&mut self, q: &Vec3) -> Result<TcpPose, SimulationError> {
        let state = self.forward_kinematics(q)?;
        self.at_pose = Some(state);
        Ok(TcpPose {
            tcp: state.tcp(&self.robot),
            rotation: state.pose().rotation,
        })
    }

    fn strokes(&self) -> [[f64; 2]; 3] {
        self.robot.strokes()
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

    fn pose(&mut self, q: &Vec3) -> Result<TcpPose, SimulationError> {
        Ok(TcpPose {
            tcp: chain::forward(&self.model, q)?,
            rotation: Rot3::identity(),
        })
    }

    fn strokes(&self) -> [[f64; 2]; 3] {
        std::array::from_fn(|i| self.model.chains()[i].stroke)
    }
}
