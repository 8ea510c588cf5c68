//! The path in cart space: $q(s)$, $q'(s)$, $q''(s)$ and the coefficients of the force along it.
//!
//! For a TCP path, $q(s)$ is the general model's inverse kinematics of $p(s)$ (the calibrated
//! robot's exact geometry, warm-started from the previous point, on the robot's IK branches),
//! and the derivatives come from the velocity and acceleration maps, not from differences:
//! $q' = J^{-1}p'$, $q'' = J^{-1}(p'' - \ddot p|_{\dot q = q', \ddot q = 0})$, with $J = J_{TCP}$
//! of [`crate::kinematics::general_diff`]. For a cart-space path, $q(s)$ is a quintic Hermite
//! spline through the waypoints ([`crate::simulation::sampled::Sampled`] with $s$ as its time:
//! C², the natural cubic spline's derivatives at the knots) and the state is its forward
//! kinematics.
//!
//! Along the path the exact inverse dynamics is $\tau = M\ddot q + h(q,\dot q) - Q_g$ with $h$
//! quadratic in $\dot q$, so with $\dot q = q'\dot s$, $\ddot q = q'u + q''x$:
//! $\tau = a u + b x + c$, $a = Mq'$, $b = Mq'' + h(q, q')$, $c = -Q_g$ (eq. (17)'s terms of the
//! general model, [`crate::dynamics::general::terms`]). At any $s$ this *is* the inverse
//! dynamics, up to round-off.

use super::error::PlanError;
use super::path::TcpPath;
use crate::dynamics::general;
use crate::kinematics::{GeneralState, Workspace, general as gk, general_diff};
use crate::math::Vec3;
use crate::robot::Robot;
use crate::simulation::sampled::{Sampled, quintic_hermite};

/// The geometric path, in the robot's world frame.
#[derive(Debug, Clone)]
pub enum Geometry {
    /// A TCP path, $s$ its arc length (m), with a TCP speed limit per segment (m/s; `None`:
    /// none beyond [`super::Limits::tcp_speed`]), e.g. a G-code feed.
    Tcp {
        /// The path.
        path: TcpPath,
        /// Speed limit per segment of `path`.
        speed: Vec<Option<f64>>,
    },
    /// A cart-space spline, $s$ its chord length in cart space (m).
    Joint(JointSpline),
}

impl Geometry {
    /// Arc length at each segment's start, then $S$ (m): the joints where the grid puts a
    /// node on each side (one segment for a cart-space path).
    #[must_use]
    pub fn segment_starts(&self) -> Vec<f64> {
        match self {
            Self::Tcp { path, .. } => path.segment_starts().to_vec(),
            Self::Joint(j) => vec![0.0, j.length()],
        }
    }

    /// $S$, m.
    #[must_use]
    pub fn length(&self) -> f64 {
        match self {
            Self::Tcp { path, .. } => path.length(),
            Self::Joint(j) => j.length(),
        }
    }
}

/// A C² spline through cart-space waypoints, parameterised by chord length.
#[derive(Debug, Clone)]
pub struct JointSpline {
    spline: Sampled,
    length: f64,
}

impl JointSpline {
    /// The spline through `waypoints` (cart positions, m; at least 2, consecutive ones
    /// distinct).
    ///
    /// # Errors
    /// [`PlanError::Option`] for fewer than 2 waypoints, a non-finite one or two equal
    /// consecutive ones.
    pub fn new(waypoints: &[Vec3]) -> Result<Self, PlanError> {
        let bad = |reason: String| PlanError::Option {
            field: "waypoints",
            reason,
        };
        if waypoints.len() < 2 {
            return Err(bad("a cart-space path needs at least 2 waypoints".into()));
        }
        let mut s = vec![0.0];
        for (k, w) in waypoints.windows(2).enumerate() {
            if !w[1].iter().all(|c| c.is_finite()) || !w[0].iter().all(|c| c.is_finite()) {
                return Err(bad(format!("waypoint {k} or {} is not finite", k + 1)));
            }
            let d = (w[1] - w[0]).norm();
            if !(d > 1e-12) {
                return Err(bad(format!("waypoints {k} and {} are equal", k + 1)));
            }
            s.push(s[k] + d);
        }
        let length = s[s.len() - 1];
        let spline = Sampled::new(crate::simulation::sampled::SampledData {
            t: s,
            position: waypoints.to_vec(),
            velocity: None,
            acceleration: None,
        })
        .map_err(|e| bad(e.to_string()))?;
        Ok(Self { spline, length })
    }

    /// $S$, m.
    #[must_use]
    pub fn length(&self) -> f64 {
        self.length
    }
}

/// The path's quantities at one arc length.
#[derive(Debug, Clone, Copy)]
pub struct PathPoint {
    /// Arc length, m.
    pub s: f64,
    /// The general model's state (cart positions and plate pose).
    pub state: GeneralState,
    /// $q'$, m/m.
    pub dq: Vec3,
    /// $q''$, 1/m.
    pub ddq: Vec3,
    /// $a = Mq'$, N s²/m.
    pub a: Vec3,
    /// $b = Mq'' + h(q, q')$, N s²/m².
    pub b: Vec3,
    /// $c = -Q_g$, N.
    pub c: Vec3,
    /// $|p'|$: TCP speed per unit $\dot s$ (1 on a TCP path).
    pub tcp_rate: f64,
    /// The path's own TCP speed limit here (the lowest of the segments at a joint), m/s.
    pub speed_cap: Option<f64>,
}

impl PathPoint {
    /// Cart positions, m.
    #[must_use]
    pub fn q(&self) -> &Vec3 {
        self.state.q()
    }

    /// The rigid-body force $\tau = au + bx + c$ (N) at $\ddot s = u$, $\dot s^2 = x$.
    #[must_use]
    pub fn force(&self, u: f64, x: f64) -> Vec3 {
        self.a * u + self.b * x + self.c
    }
}

/// Evaluates a [`Geometry`] on one robot, warm-starting each solve from the last.
#[derive(Debug)]
pub struct PathEvaluator<'a> {
    robot: &'a Robot,
    geometry: &'a Geometry,
    ws: Workspace,
}

impl<'a> PathEvaluator<'a> {
    /// A cold evaluator.
    #[must_use]
    pub fn new(robot: &'a Robot, geometry: &'a Geometry) -> Self {
        Self {
            robot,
            geometry,
            ws: Workspace::default(),
        }
    }

    /// The path's quantities at arc length `s` (m, clamped to the path).
    ///
    /// # Errors
    /// [`PlanError::Kinematics`] or [`PlanError::Dynamics`] at `s`.
    pub fn at(&mut self, s: f64) -> Result<PathPoint, PlanError> {
        self.at_on(None, s)
    }

    /// [`PathEvaluator::at`] on segment `segment` (the one-sided values at a joint; `None`:
    /// the later segment at a joint).
    ///
    /// # Errors
    /// As [`PathEvaluator::at`].
    pub fn at_on(&mut self, segment: Option<usize>, s: f64) -> Result<PathPoint, PlanError> {
        let kin = |source| PlanError::Kinematics { s_m: s, source };
        let robot = self.robot;
        let (state, jt, dp, ddp, given, speed_cap) = match self.geometry {
            Geometry::Tcp { path, speed } => {
                let [p, dp, ddp] = segment.map_or_else(|| path.at(s), |k| path.at_in(k, s));
                let state = gk::inverse(robot, &p, &mut self.ws).map_err(kin)?;
                let jt = general_diff::tcp_jacobian(robot, &state).map_err(kin)?;
                let cap = match segment {
                    Some(k) => speed.get(k).copied().flatten(),
                    None => path
                        .segments_at(s)
                        .filter_map(|k| speed.get(k).copied().flatten())
                        .reduce(f64::min),
                };
                (state, jt, dp, ddp, None, cap)
            }
            Geometry::Joint(j) => {
                let [q, dq, ddq] = j.spline.evaluate(s.clamp(0.0, j.length));
                let state = gk::forward(robot, &q, &mut self.ws).map_err(kin)?;
                let jt = general_diff::tcp_jacobian(robot, &state).map_err(kin)?;
                let dp = jt * dq;
                (state, jt, dp, Vec3::zeros(), Some((dq, ddq)), None)
            }
        };
        let singular = || kin(crate::KinematicsError::ParallelSingularity { rcond: 0.0 });
        let lu = jt.lu();
        let dq = match given {
            Some((dq, _)) => dq,
            None => lu.solve(&dp).ok_or_else(singular)?,
        };
        // One factorisation of the closure matrix for q' (in J) and one for the motion at
        // q̇ = q', which gives both the TCP's bias acceleration (for q'') and the dynamics.
        let motion = state.motion(robot, &dq).map_err(kin)?;
        let ddq = match given {
            Some((_, ddq)) => ddq,
            None => lu
                .solve(&(ddp - tcp_bias(robot, &motion)))
                .ok_or_else(singular)?,
        };
        let terms = general::terms(robot, &motion)
            .map_err(|source| PlanError::Dynamics { s_m: s, source })?;
        let a = terms.mass_matrix * dq;
        Ok(PathPoint {
            s,
            state,
            dq,
            ddq,
            a,
            b: terms.mass_matrix * ddq + terms.h,
            c: -terms.gravity,
            tcp_rate: dp.norm(),
            speed_cap,
        })
    }
}

/// The TCP's acceleration at $\ddot q = 0$ for the motion's $\dot q$ (world frame, m/s²):
/// $a_0 + \alpha_0\times Rt + \omega\times(\omega\times Rt)$, $[a_0;\alpha_0] = A^{-1}\gamma$
/// (as [`crate::kinematics::general_diff::tcp_motion`]).
fn tcp_bias(robot: &Robot, motion: &crate::kinematics::Motion<'_>) -> Vec3 {
    let arm = motion.state().pose().rotation * robot.plate().tcp;
    let twist = motion.twist();
    let bias = motion.bias_acceleration();
    let w = Vec3::new(twist[3], twist[4], twist[5]);
    let a0 = Vec3::new(bias[0], bias[1], bias[2]);
    let alpha0 = Vec3::new(bias[3], bias[4], bias[5]);
    a0 + alpha0.cross(&arm) + w.cross(&w.cross(&arm))
}

/// The path between the grid's nodes, as the samples see it: on each interval $q(s)$ is the
/// quintic Hermite polynomial through $q, q', q''$ of its two nodes
/// ([`crate::simulation::sampled::quintic_hermite`]; C² inside a segment, with the one-sided
/// $q''$ of each segment at a joint; its distance from the general model's IK of the TCP path
/// is $O(\Delta^6)$, below 1e-11 m on the default grids, tested). The state is the forward
/// kinematics of that $q$, warm-started from the previous sample. The trajectory's $q$ columns
/// are these positions, and its forces are the exact inverse dynamics at them.
#[derive(Debug)]
pub struct Interpolant<'a> {
    robot: &'a Robot,
    geometry: &'a Geometry,
    /// $s$ and $[q, q', q'']$ per node.
    knots: Vec<(f64, [Vec3; 3])>,
    ws: Workspace,
}

/// The spline at one arc length.
#[derive(Debug, Clone, Copy)]
pub struct SplinePoint {
    /// $q$, m.
    pub q: Vec3,
    /// $q'$, m/m.
    pub dq: Vec3,
    /// $q''$, 1/m.
    pub ddq: Vec3,
    /// The path's TCP speed limit here, m/s.
    pub speed_cap: Option<f64>,
}

impl<'a> Interpolant<'a> {
    /// The interpolant through `nodes` (non-decreasing $s$; a joint is two nodes at one $s$)
    /// of `geometry`.
    #[must_use]
    pub fn new(robot: &'a Robot, geometry: &'a Geometry, nodes: &[PathPoint]) -> Self {
        let mut ws = Workspace::default();
        ws.start_from(&nodes[0].state);
        Self {
            robot,
            geometry,
            knots: nodes.iter().map(|n| (n.s, [*n.q(), n.dq, n.ddq])).collect(),
            ws,
        }
    }

    /// Warm-starts the next [`Interpolant::state`] from the first node again.
    pub fn restart(&mut self, first: &PathPoint) {
        self.ws.start_from(&first.state);
    }

    /// $q, q', q''$ and the path's TCP speed limit at arc length `s` (m) on the grid's
    /// interval `i` ($s_i \le s \le s_{i+1}$, $s_i < s_{i+1}$); `speed_cap` is the interval's
    /// segment's.
    #[must_use]
    pub fn at(&self, i: usize, s: f64) -> SplinePoint {
        let (s0, start) = self.knots[i];
        let (s1, end) = self.knots[i + 1];
        let h = s1 - s0;
        let [q, dq, ddq] = quintic_hermite(start, end, h, ((s - s0) / h).clamp(0.0, 1.0));
        let speed_cap = match self.geometry {
            Geometry::Tcp { path, speed } => {
                let k = path.segments_at(0.5 * (s0 + s1));
                speed.get(*k.start()).copied().flatten()
            }
            Geometry::Joint(_) => None,
        };
        SplinePoint {
            q,
            dq,
            ddq,
            speed_cap,
        }
    }

    /// The general model's state at the spline's $q$ (forward kinematics, warm-started from
    /// the last call).
    ///
    /// # Errors
    /// [`PlanError::Kinematics`] when the forward kinematics fails.
    pub fn state(&mut self, point: &SplinePoint, s: f64) -> Result<GeneralState, PlanError> {
        gk::forward(self.robot, &point.q, &mut self.ws)
            .map_err(|source| PlanError::Kinematics { s_m: s, source })
    }

    /// $|p'|$ at a sample point: 1 on a TCP path (its $s$ is arc length), $|J q'|$ on a
    /// cart-space path.
    ///
    /// # Errors
    /// [`PlanError::Kinematics`] for a singular $J$.
    pub fn tcp_rate(
        &self,
        point: &SplinePoint,
        state: &GeneralState,
        s: f64,
    ) -> Result<f64, PlanError> {
        match self.geometry {
            Geometry::Tcp { .. } => Ok(1.0),
            Geometry::Joint(_) => {
                let jt = general_diff::tcp_jacobian(self.robot, state)
                    .map_err(|source| PlanError::Kinematics { s_m: s, source })?;
                Ok((jt * point.dq).norm())
            }
        }
    }
}
