//! The general model's state and the caller's workspace, after MuJoCo's `mjModel`/`mjData` and
//! Pinocchio's `Model`/`Data`: the [`Robot`] is the immutable model; a [`GeneralState`] is one
//! consistent configuration (cart positions, plate pose, link vectors, the pivot order of its
//! closure matrix), produced by the general forward or inverse kinematics or checked by
//! [`GeneralState::new`]; a [`Motion`] adds cart velocities (G and the bias acceleration, from
//! one factorisation of the closure matrix); a [`Workspace`] is the scratch data a caller owns and reuses between solves (Newton
//! options, the warm start, the pivot orders). Dynamics and velocity maps take a state or a
//! motion, so a $q$ and a pose that do not belong together cannot reach them.
//!
//! The closure matrix is factored when velocities are needed ([`GeneralState::motion`]), not by
//! the kinematics: forward kinematics alone (calibration, validation, workspace sweeps) does not
//! pay for a factorisation it does not use.

use super::closure::{Closure, LinkVectors};
use super::general::{NewtonOptions, PlatePose};
use super::lu6::PivotHint;
use super::{check_finite, check_result};
use crate::error::KinematicsError;
use crate::math::{Mat6x3, Vec3, Vec6};
use crate::robot::Robot;

/// One configuration of the general model whose six closures hold: cart positions $q$, the plate
/// pose and the link vectors there, with the report of the solver that produced it (and the
/// pivot order its closure matrix is factored with).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneralState {
    q: Vec3,
    pose: PlatePose,
    links: LinkVectors,
    pivots: PivotHint,
    iterations: usize,
    residual: f64,
}

impl GeneralState {
    /// The state at cart positions `q` (m) and plate pose `pose`, checked to be consistent: every
    /// closure residual $\big||\Delta_k|^2 - L_k^2\big|$ within `tolerance` (m²; e.g.
    /// [`NewtonOptions::tolerance`]).
    ///
    /// # Errors
    /// [`KinematicsError::NonFinite`] (also for a tolerance that is not a finite number ≥ 0);
    /// [`KinematicsError::InconsistentState`] when `q` and `pose` do not close the links.
    pub fn new(
        robot: &Robot,
        q: &Vec3,
        pose: &PlatePose,
        tolerance: f64,
    ) -> Result<Self, KinematicsError> {
        check_finite(q, "q")?;
        check_finite(&pose.position, "pose.position")?;
        check_result(pose.rotation.matrix(), "pose.rotation")?;
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(KinematicsError::NonFinite { what: "tolerance" });
        }
        let links = LinkVectors::new(robot, q, pose);
        let residual = max_abs(&links.residuals(robot));
        if !(residual <= tolerance) {
            return Err(KinematicsError::InconsistentState {
                residual: if residual.is_nan() {
                    f64::INFINITY
                } else {
                    residual
                },
                tolerance,
            });
        }
        Ok(Self::converged(
            *q,
            *pose,
            links,
            PivotHint::default(),
            0,
            residual,
        ))
    }

    /// A state whose closures the caller has checked (a converged Newton iterate).
    #[inline(always)]
    pub(crate) fn converged(
        q: Vec3,
        pose: PlatePose,
        links: LinkVectors,
        pivots: PivotHint,
        iterations: usize,
        residual: f64,
    ) -> Self {
        Self {
            q,
            pose,
            links,
            pivots,
            iterations,
            residual,
        }
    }

    /// The same state, counting `spent` more solver iterations (a failed warm start).
    #[inline(always)]
    pub(crate) fn after(mut self, spent: usize) -> Self {
        self.iterations += spent;
        self
    }

    /// Cart positions $q$, m.
    #[must_use]
    #[inline]
    pub fn q(&self) -> &Vec3 {
        &self.q
    }
    /// The plate pose.
    #[must_use]
    #[inline]
    pub fn pose(&self) -> &PlatePose {
        &self.pose
    }
    /// The TCP position, world frame, m.
    #[must_use]
    pub fn tcp(&self, robot: &Robot) -> Vec3 {
        self.pose.tcp(robot)
    }
    /// The link vectors $\Delta_k$ and lever arms $\rho_k$.
    #[must_use]
    #[inline]
    pub fn links(&self) -> &LinkVectors {
        &self.links
    }
    /// The factorised closure matrix $A$ at this state and its conditioning (factored on each
    /// call).
    #[must_use]
    pub fn closure(&self) -> Closure {
        Closure::factor(&self.links, &mut self.pivots.clone())
    }
    /// Newton iterations that produced this state (0 for [`GeneralState::new`]).
    #[must_use]
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// $\max_k \big||\Delta_k|^2 - L_k^2\big|$ at this state, m².
    #[must_use]
    pub fn residual(&self) -> f64 {
        self.residual
    }

    /// $G = A^{-1}B$: plate twist $[v;\omega]$ (m/s, rad/s) per cart velocity.
    ///
    /// # Errors
    /// [`KinematicsError::ParallelSingularity`] when the Hadamard ratio of $A$ is below
    /// [`super::closure::CLOSURE_TOLERANCE`]; [`KinematicsError::NonFinite`] on overflow.
    pub fn velocity_map(&self, robot: &Robot) -> Result<Mat6x3, KinematicsError> {
        self.closure().velocity_map(robot, &self.links)
    }

    /// The velocity-level quantities at cart velocities `qd` (m/s), from one factorisation of
    /// the closure matrix: $G$, the plate twist $G\dot q$ and the bias acceleration
    /// $A^{-1}\gamma$.
    ///
    /// # Errors
    /// As [`GeneralState::velocity_map`]; [`KinematicsError::NonFinite`] for a non-finite `qd`
    /// or one so large that the twist or the bias acceleration overflow.
    #[inline(always)]
    pub fn motion(&self, robot: &Robot, qd: &Vec3) -> Result<Motion<'_>, KinematicsError> {
        check_finite(qd, "qd")?;
        let mut pivots = self.pivots;
        let closure = Closure::factor(&self.links, &mut pivots);
        let velocity_map = closure.velocity_map(robot, &self.links)?;
        let twist = velocity_map * qd;
        let gamma = self.links.gamma(robot, qd, &twist);
        let bias = closure.solve(&gamma).unwrap_or_else(Vec6::zeros);
        // Velocities so large that the twist or γ overflow.
        check_result(&(twist + bias), "qd")?;
        Ok(Motion {
            state: self,
            pivots,
            qd: *qd,
            velocity_map,
            twist,
            bias,
        })
    }
}

/// A [`GeneralState`] with cart velocities: the plate twist and the bias acceleration
/// [Dressler2007, Sec. II-D; `docs/dynamics.md`]. $[v;\omega] = G\dot q$,
/// $[a;\alpha] = G\ddot q + A^{-1}\gamma$, world frame.
#[derive(Clone, Copy, Debug)]
pub struct Motion<'a> {
    state: &'a GeneralState,
    /// The pivot order the factorisation ended with (for the caller's next state).
    pub(crate) pivots: PivotHint,
    qd: Vec3,
    velocity_map: Mat6x3,
    twist: Vec6,
    bias: Vec6,
}

impl Motion<'_> {
    /// The configuration.
    #[must_use]
    #[inline]
    pub fn state(&self) -> &GeneralState {
        self.state
    }
    /// Cart velocities $\dot q$, m/s.
    #[must_use]
    #[inline]
    pub fn qd(&self) -> &Vec3 {
        &self.qd
    }
    /// $G = A^{-1}B$: plate twist per cart velocity.
    #[must_use]
    #[inline]
    pub fn velocity_map(&self) -> &Mat6x3 {
        &self.velocity_map
    }
    /// Plate twist $[v;\omega] = G\dot q$ (m/s, rad/s).
    #[must_use]
    #[inline]
    pub fn twist(&self) -> &Vec6 {
        &self.twist
    }
    /// $A^{-1}\gamma$: the plate acceleration $[a;\alpha]$ at $\ddot q = 0$ (m/s², rad/s²).
    #[must_use]
    #[inline]
    pub fn bias_acceleration(&self) -> &Vec6 {
        &self.bias
    }
    /// Plate acceleration $[a;\alpha] = G\ddot q + A^{-1}\gamma$ for cart accelerations `qdd`.
    #[must_use]
    #[inline]
    pub fn acceleration(&self, qdd: &Vec3) -> Vec6 {
        self.velocity_map * qdd + self.bias
    }
}

/// Scratch data of the general model's solvers, owned and reused by one caller (one simulated
/// plant, one calibration loop): the Newton options, the warm start and the pivot orders of the
/// last factorisations. It only chooses where Newton starts and how the closure matrix is
/// pivoted, never which solution is returned: a warm start that converges on another branch
/// falls back to the cold start (see [`super::general::forward`]). Every successful solve
/// becomes the next warm start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Workspace {
    /// The stopping rule of the solvers.
    pub options: NewtonOptions,
    start: Option<(Vec3, PlatePose)>,
    pub(crate) closure_pivots: PivotHint,
    pub(crate) step_pivots: PivotHint,
}

impl Workspace {
    /// A cold workspace with `options`.
    #[must_use]
    pub fn new(options: NewtonOptions) -> Self {
        Self {
            options,
            ..Self::default()
        }
    }

    /// A workspace that warm-starts from cart positions `q` and plate pose `pose` (forward
    /// kinematics uses the pose, inverse kinematics the cart positions and the orientation).
    #[must_use]
    pub fn starting_at(q: &Vec3, pose: &PlatePose) -> Self {
        let mut ws = Self::default();
        ws.start_at(q, pose);
        ws
    }

    /// Warm-starts the next solve from `q` and `pose`.
    pub fn start_at(&mut self, q: &Vec3, pose: &PlatePose) {
        self.start = Some((*q, *pose));
    }

    /// Warm-starts the next solve from `state`.
    pub fn start_from(&mut self, state: &GeneralState) {
        self.start_at(state.q(), state.pose());
    }

    /// Makes the next solve a cold start (the pivot orders are kept: they never change the
    /// result).
    pub fn forget_start(&mut self) {
        self.start = None;
    }

    /// The warm start of the next solve, if any.
    #[must_use]
    pub fn start(&self) -> Option<&(Vec3, PlatePose)> {
        self.start.as_ref()
    }
}

/// $\max_k |v_k|$, NaN if any component is NaN (`f64::max` would drop it and report a
/// diverged iteration as converged).
#[inline]
pub(crate) fn max_abs(v: &Vec6) -> f64 {
    v.iter().fold(0.0_f64, |m, x| {
        if x.is_nan() || x.abs() > m {
            x.abs()
        } else {
            m
        }
    })
}
