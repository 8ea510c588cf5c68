//! Kinematics of the general model [Dressler2007, Sec. II-D]: six independent links, a plate
//! whose orientation changes.
//!
//! Link $k$ on track $t$: cart joint $A_k = o_t + c_t q_t + e_k$, plate joint
//! $B_k = x + R b_k$, closure $|\Delta_k|^2 = L_k^2$ with $\Delta_k = B_k - A_k$. Newton's method
//! updates $x \leftarrow x + \delta x$, $R \leftarrow \exp(S(\delta\theta)) R$; the closure
//! Jacobian has rows $2[\Delta_k^T, (\rho_k\times\Delta_k)^T]$, $\rho_k = R b_k$.

use super::closure::LinkVectors;
use super::lu6::Lu6;
use super::state::{GeneralState, Workspace, max_abs};
use super::{chain, check_finite, check_result, check_stroke};
use crate::error::KinematicsError;
use crate::math::{Rot3, Vec3, Vec6, exp_so3, log_so3};
use crate::robot::{ChainModel, FkSolution, IkBranch, Robot};

/// The plate pose: `world_from_plate`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlatePose {
    /// $x$: plate-frame origin, world frame, m.
    pub position: Vec3,
    /// $R$: plate orientation, `world_from_plate`.
    pub rotation: Rot3,
}

impl PlatePose {
    /// The TCP $x + R t$ in the world frame, m.
    #[must_use]
    pub fn tcp(&self, robot: &Robot) -> Vec3 {
        self.position + self.rotation * robot.plate().tcp
    }
    /// The plate's rotation vector (axis times angle, rad) relative to the world frame.
    ///
    /// $\theta = \operatorname{atan2}(|v|, (\operatorname{tr}R - 1)/2)$ with
    /// $v = \operatorname{vee}(R - R^T)/2 = \sin\theta \hat n$, accurate to round-off for
    /// small angles (where `acos` of the trace loses half the digits).
    #[must_use]
    pub fn rotation_vector(&self) -> Vec3 {
        log_so3(&self.rotation)
    }
}

/// Stopping rule of the Newton solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Maximum iterations. Default 30 (cold starts need 4–6, warm starts 1–3).
    pub max_iterations: usize,
    /// Stop when $\max_k \big||\Delta_k|^2 - L_k^2\big|$ falls below this, m². Default `1e-13`
    /// (a length error of ~2.5e-14 m on 2 m links, i.e. round-off).
    pub tolerance: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            tolerance: 1e-13,
        }
    }
}

/// Forward kinematics of the general model: the state at cart positions `q` (m).
///
/// Starts from the workspace's warm start (e.g. the previous control step) or, without one,
/// from the closed-form FK of the robot's non-parallel chain model with $R = I$ (cold start),
/// then iterates Newton's method on the six closures ([`super::closure`]). A warm start that
/// does not converge, or converges on the other assembly (sign of
/// $\det[\Delta_{r_1};\Delta_{r_2};\Delta_{r_3}]$ of the representative links) than the
/// robot's, or with the plate turned by more than [`MAX_WARM_START_TILT`], falls back to the
/// cold start; `iterations` counts both. The solution becomes the workspace's next warm start.
///
/// # Errors
/// [`KinematicsError::NonFinite`] (`q` or the warm start), [`KinematicsError::OutOfStroke`],
/// the cold start's errors, [`KinematicsError::ParallelSingularity`] (singular closure
/// Jacobian), [`KinematicsError::NotConverged`] with the final residual.
#[inline(always)]
pub fn forward(
    robot: &Robot,
    q: &Vec3,
    ws: &mut Workspace,
) -> Result<GeneralState, KinematicsError> {
    check_finite(q, "q")?;
    check_stroke(q, robot.strokes())?;
    let mut spent = 0;
    if let Some((_, p)) = ws.start().copied() {
        check_finite(&p.position, "start.position")?;
        check_result(p.rotation.matrix(), "start.rotation")?;
        let attempt = newton(robot, PoseUnknowns { q: *q, pose: p }, ws);
        match warm_attempt(attempt, |s| on_fk_branch(robot, s))? {
            Ok(s) => {
                ws.start_from(&s);
                return Ok(s);
            }
            Err(iterations) => spent = iterations,
        }
    }
    let tcp = chain::forward(&ChainModel::nonparallel(robot), q)?;
    let start = PlatePose {
        position: tcp - robot.plate().tcp,
        rotation: Rot3::identity(),
    };
    let s = newton(robot, PoseUnknowns { q: *q, pose: start }, ws)?.after(spent);
    ws.start_from(&s);
    Ok(s)
}

/// Largest plate rotation (rad) from the plate frame's nominal orientation that a warm-started
/// solution may have: beyond it the solution is taken to be another assembly mode (e.g. the
/// plate turned by 90°, which also closes all six links) and the cold start, which begins at
/// $R = I$, is used instead. 0.5 rad ≈ 29°; the Sec. II-D test robot tilts by ~4°.
pub const MAX_WARM_START_TILT: f64 = 0.5;

/// $\cos$ of [`MAX_WARM_START_TILT`].
const COS_MAX_WARM_START_TILT: f64 = 0.877_582_561_890_372_8;

/// Whether the rotation angle of `r` is below [`MAX_WARM_START_TILT`]:
/// $(\operatorname{tr}R - 1)/2 > \cos(\text{tilt})$, without an `acos` (which is NaN when
/// round-off puts the trace of a near-identity rotation above 3). `false` for NaN.
#[inline]
fn within_tilt(r: &Rot3) -> bool {
    0.5 * (r.matrix().trace() - 1.0) > COS_MAX_WARM_START_TILT
}

/// The FK solution a state is on: the sign of $\det[\Delta_{r_1};\Delta_{r_2};\Delta_{r_3}]$
/// of the representative links.
#[must_use]
pub fn fk_solution_of(robot: &Robot, state: &GeneralState) -> FkSolution {
    let delta = &state.links().delta;
    let d: [Vec3; 3] = std::array::from_fn(|i| delta[robot.representative_link(i)]);
    FkSolution::from_sign(d[0].dot(&d[1].cross(&d[2])))
}

/// The IK branch per chain a state is on: the sign of $c_i\cdot\Delta_{r_i}$ of the
/// representative links.
#[must_use]
pub fn ik_branch_of(robot: &Robot, state: &GeneralState) -> [IkBranch; 3] {
    let delta = &state.links().delta;
    std::array::from_fn(|i| {
        IkBranch::from_sign(
            robot.tracks()[i]
                .c
                .dot(&delta[robot.representative_link(i)]),
        )
    })
}

/// The outcome of a warm-started solve: `Ok(Ok(state))` when it converged and `accept`s the
/// state, `Ok(Err(iterations))` when the caller should fall back to the cold start (another
/// branch, no convergence or a singular step from this guess; `iterations` spent), `Err` for
/// the errors a cold start cannot mend.
#[inline(always)]
fn warm_attempt(
    attempt: Result<GeneralState, KinematicsError>,
    accept: impl Fn(&GeneralState) -> bool,
) -> Result<Result<GeneralState, usize>, KinematicsError> {
    match attempt {
        Ok(s) if accept(&s) => Ok(Ok(s)),
        Ok(s) => Ok(Err(s.iterations())),
        Err(KinematicsError::NotConverged { iterations, .. }) => Ok(Err(iterations)),
        Err(KinematicsError::ParallelSingularity { .. }) => Ok(Err(0)),
        Err(e) => Err(e),
    }
}

/// Whether a forward solution is on the robot's configured FK solution with a plate tilt below
/// [`MAX_WARM_START_TILT`].
fn on_fk_branch(robot: &Robot, s: &GeneralState) -> bool {
    within_tilt(&s.pose().rotation) && fk_solution_of(robot, s) == robot.assembly().fk_solution
}

/// Whether an inverse solution is on the robot's configured IK branches with a plate tilt
/// below [`MAX_WARM_START_TILT`].
fn on_ik_branch(robot: &Robot, s: &GeneralState) -> bool {
    within_tilt(&s.pose().rotation) && ik_branch_of(robot, s) == robot.assembly().ik_branch
}

/// The unknowns of one of the two Newton problems on the six closures.
trait Unknowns {
    /// Whether the Newton step solves with the closure matrix $A$ itself (forward kinematics)
    /// rather than with [`Unknowns::step_rows`].
    const STEPS_WITH_CLOSURE: bool;
    /// The configuration at the current iterate.
    fn configuration(&self) -> (Vec3, PlatePose);
    /// The rows of the closure Jacobian with respect to these unknowns (unless
    /// [`Unknowns::STEPS_WITH_CLOSURE`]).
    fn step_rows(&self, robot: &Robot, links: &LinkVectors) -> [[f64; 6]; 6];
    /// Applies a Newton step.
    fn update(&mut self, step: &Vec6);
}

/// Forward kinematics: unknowns $x$ and $R$ for fixed $q$; the Jacobian of $\tfrac12$ the
/// closures is $A$. Update $x \leftarrow x + \delta x$, $R \leftarrow \exp(S(\delta\theta))R$.
struct PoseUnknowns {
    q: Vec3,
    pose: PlatePose,
}

impl Unknowns for PoseUnknowns {
    const STEPS_WITH_CLOSURE: bool = true;
    #[inline(always)]
    fn configuration(&self) -> (Vec3, PlatePose) {
        (self.q, self.pose)
    }
    fn step_rows(&self, _: &Robot, links: &LinkVectors) -> [[f64; 6]; 6] {
        links.rows()
    }
    #[inline(always)]
    fn update(&mut self, step: &Vec6) {
        self.pose.position += step.fixed_rows::<3>(0);
        self.pose.rotation = exp_so3(&step.fixed_rows::<3>(3).into_owned()) * self.pose.rotation;
    }
}

/// Inverse kinematics: unknowns $q$ and $R$ for a fixed TCP $p$ (the plate position follows,
/// $x = p - R t$); the Jacobian of $\tfrac12$ the closures has rows
/// $[-\Delta_k\cdot c_t e_t^T,\ (\rho'_k\times\Delta_k)^T]$ with $\rho'_k = R(b_k - t)$.
struct TcpUnknowns {
    tcp: Vec3,
    tool: Vec3,
    q: Vec3,
    rotation: Rot3,
}

impl Unknowns for TcpUnknowns {
    const STEPS_WITH_CLOSURE: bool = false;
    fn configuration(&self) -> (Vec3, PlatePose) {
        let pose = PlatePose {
            position: self.tcp - self.rotation * self.tool,
            rotation: self.rotation,
        };
        (self.q, pose)
    }
    fn step_rows(&self, robot: &Robot, links: &LinkVectors) -> [[f64; 6]; 6] {
        let arm = self.rotation * self.tool;
        let tangent = links.tangents(robot);
        std::array::from_fn(|k| {
            let ch = robot.links()[k].chain;
            let d = &links.delta[k];
            let m = (links.rho[k] - arm).cross(d);
            let mut row = [0.0, 0.0, 0.0, m.x, m.y, m.z];
            row[ch] = -d.dot(&tangent[ch]);
            row
        })
    }
    fn update(&mut self, step: &Vec6) {
        self.q += step.fixed_rows::<3>(0);
        self.rotation = exp_so3(&step.fixed_rows::<3>(3).into_owned()) * self.rotation;
    }
}

/// Newton's method on the six closures $\tfrac12(|\Delta_k|^2 - L_k^2) = 0$ from the unknowns'
/// start: the one solver of the general model. The converged state keeps the workspace's pivot
/// order for the factorisation of its closure matrix ([`GeneralState::motion`]).
#[inline(always)]
fn newton<U: Unknowns>(
    robot: &Robot,
    mut unknowns: U,
    ws: &mut Workspace,
) -> Result<GeneralState, KinematicsError> {
    let options = ws.options;
    let mut iterations = 0;
    loop {
        let (q, pose) = unknowns.configuration();
        let links = LinkVectors::new(robot, &q, &pose);
        let r = links.residuals(robot);
        let res = max_abs(&r);
        if res <= options.tolerance {
            return Ok(GeneralState::converged(
                q,
                pose,
                links,
                ws.closure_pivots,
                iterations,
                res,
            ));
        }
        if iterations >= options.max_iterations || !res.is_finite() {
            return Err(KinematicsError::NotConverged {
                iterations,
                // A diverged iteration (NaN) is reported as an infinite residual.
                residual: if res.is_nan() { f64::INFINITY } else { res },
            });
        }
        let lu = if U::STEPS_WITH_CLOSURE {
            Lu6::with_hint(links.rows(), &mut ws.closure_pivots)
        } else {
            Lu6::with_hint(unknowns.step_rows(robot, &links), &mut ws.step_pivots)
        };
        let step = lu
            .solve(&(-0.5 * r))
            .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
        unknowns.update(&step);
        iterations += 1;
    }
}

/// Inverse kinematics of the general model on the robot's configured IK branches: the state
/// whose TCP is at `tcp` (m, world frame).
///
/// Starts from the workspace's warm start ($q$ and $R$) when it has one; a warm start that does
/// not converge, or converges on other IK branches (signs of $c_i\cdot\Delta_{r_i}$ of the
/// representative links) than the robot's assembly mode, or with the plate turned by more than
/// [`MAX_WARM_START_TILT`], falls back to [`inverse_branch`] of the configured branches. The
/// solution becomes the workspace's next warm start.
///
/// ```
/// use gantry_tau::kinematics::{Workspace, general};
/// use gantry_tau::math::Vec3;
/// use gantry_tau::robot::samples;
///
/// let robot = samples::sec2d_test(); // tracks turned by ±1°: the plate tilts
/// // The caller's scratch data: the warm start and pivot orders, reused between solves.
/// let mut ws = Workspace::default();
/// let tcp = Vec3::new(0.75, 2.3, -0.7);
/// let ik = general::inverse(&robot, &tcp, &mut ws)?;
/// let fk = general::forward(&robot, ik.q(), &mut ws)?;
/// assert!((fk.tcp(&robot) - tcp).norm() < 1e-12);
/// let tilt = ik.pose().rotation.angle().to_degrees();
/// println!("q = ({:.4}, {:.4}, {:.4}) m, plate tilt {tilt:.3}°", ik.q().x, ik.q().y, ik.q().z);
/// assert!(tilt > 0.1);
/// // A nearby pose, warm-started from the last solution: fewer Newton iterations.
/// let next = general::inverse(&robot, &(tcp + Vec3::new(1e-3, 0.0, 0.0)), &mut ws)?;
/// assert!(next.iterations() <= ik.iterations());
/// # Ok::<(), gantry_tau::KinematicsError>(())
/// ```
///
/// # Errors
/// As [`inverse_branch`].
pub fn inverse(
    robot: &Robot,
    tcp: &Vec3,
    ws: &mut Workspace,
) -> Result<GeneralState, KinematicsError> {
    check_finite(tcp, "tcp")?;
    let mut spent = 0;
    if let Some((q, p)) = ws.start().copied() {
        check_finite(&q, "start.q")?;
        check_result(p.rotation.matrix(), "start.rotation")?;
        let start = TcpUnknowns {
            tcp: *tcp,
            tool: robot.plate().tcp,
            q,
            rotation: p.rotation,
        };
        match warm_attempt(newton(robot, start, ws), |s| on_ik_branch(robot, s))? {
            Ok(s) => {
                check_stroke(s.q(), robot.strokes())?;
                ws.start_from(&s);
                return Ok(s);
            }
            Err(iterations) => spent = iterations,
        }
    }
    inverse_branch(robot, tcp, robot.assembly().ik_branch, ws).map(|s| s.after(spent))
}

/// Inverse kinematics of the general model on the IK branches `branch` (one of the 8
/// assembly branches, a sign of $c_i\cdot\Delta_{r_i}$ per chain): Newton on the six closures
/// (unknowns $q$ and $R$, the plate position following from $x = p_{TCP} - R t$), seeded from
/// the closed-form IK of the non-parallel chain model on the same branches with $R = I$.
/// The solution becomes the workspace's next warm start.
///
/// # Errors
/// [`KinematicsError::NonFinite`]; [`KinematicsError::Unreachable`] from the seed;
/// [`KinematicsError::OtherBranch`] when Newton converges on other branches than `branch`;
/// [`KinematicsError::OutOfStroke`] for the solution; the solver's
/// [`KinematicsError::ParallelSingularity`] and [`KinematicsError::NotConverged`].
pub fn inverse_branch(
    robot: &Robot,
    tcp: &Vec3,
    branch: [IkBranch; 3],
    ws: &mut Workspace,
) -> Result<GeneralState, KinematicsError> {
    check_finite(tcp, "tcp")?;
    let model = ChainModel::nonparallel(robot);
    let mut q = Vec3::zeros();
    for (i, ch) in model.chains().iter().enumerate() {
        let roots = chain::chain_roots(ch, i, tcp)?;
        q[i] = roots[usize::from(branch[i] == IkBranch::Behind)];
    }
    let start = TcpUnknowns {
        tcp: *tcp,
        tool: robot.plate().tcp,
        q,
        rotation: Rot3::identity(),
    };
    let s = newton(robot, start, ws)?;
    let found = ik_branch_of(robot, &s);
    if found != branch {
        return Err(KinematicsError::OtherBranch {
            requested: branch,
            found,
        });
    }
    check_stroke(s.q(), robot.strokes())?;
    ws.start_from(&s);
    Ok(s)
}
