//! Kinematics of the general model [Dressler2007, Sec. II-D]: six independent links, a plate
//! whose orientation changes.
//!
//! Link $k$ on track $t$: cart joint $A_k = o_t + c_t q_t + e_k$, plate joint
//! $B_k = x + R b_k$, closure $|\Delta_k|^2 = L_k^2$ with $\Delta_k = B_k - A_k$. Newton's method
//! updates $x \leftarrow x + \delta x$, $R \leftarrow \exp(S(\delta\theta)) R$; the closure
//! Jacobian has rows $2[\Delta_k^T, (\rho_k\times\Delta_k)^T]$, $\rho_k = R b_k$.

use super::general_diff::closure_rows;
use super::lu6::{Lu6, PivotHint};
use super::{chain, check_finite, check_result, check_stroke};
use crate::error::KinematicsError;
use crate::math::{Mat6, Rot3, Vec3, Vec6, exp_so3};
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
    /// The TCP $x + R\,t$ in the world frame, m.
    #[must_use]
    pub fn tcp(&self, robot: &Robot) -> Vec3 {
        self.position + self.rotation * robot.plate().tcp
    }
    /// The plate's rotation vector (axis times angle, rad) relative to the world frame.
    ///
    /// $\theta = \operatorname{atan2}(|v|, (\operatorname{tr}R - 1)/2)$ with
    /// $v = \operatorname{vee}(R - R^T)/2 = \sin\theta\,\hat n$, accurate to round-off for
    /// small angles (where `acos` of the trace loses half the digits).
    #[must_use]
    pub fn rotation_vector(&self) -> Vec3 {
        log_so3(&self.rotation)
    }
}

/// The rotation vector of `r` (axis times angle, rad), the inverse of
/// [`crate::math::exp_so3`], accurate to round-off for small angles.
#[must_use]
pub fn log_so3(r: &Rot3) -> Vec3 {
    let m = r.matrix();
    let v = 0.5
        * Vec3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let s = v.norm();
    let c = 0.5 * (m.trace() - 1.0);
    if c < -0.9 {
        // Near π the skew part vanishes; nalgebra's axis extraction is accurate there.
        return r.scaled_axis();
    }
    let theta = s.atan2(c);
    if s < 1e-300 { v } else { v * (theta / s) }
}

/// $\exp(S(\theta))$ by Rodrigues' formula $I + a S + b S^2$, $a = \sin t/t$,
/// $b = (1-\cos t)/t^2$, $t = |\theta|$ (rad), with the Taylor series of $a$ and $b$ (to
/// $t^4$, truncation below $10^{-18}$) for $t < 10^{-3}$: the same rotation as
/// [`crate::math::exp_so3`] to round-off, without trigonometric calls for the small Newton
/// updates and warm-start predictions.
#[inline]
#[must_use]
pub(crate) fn exp_rotation(theta: &Vec3) -> Rot3 {
    let t2 = theta.norm_squared();
    let (a, b) = if t2 < 1e-6 {
        // Multiplications by the coefficients' reciprocals: no division on this path.
        (
            1.0 - t2 * (1.0 / 6.0) * (1.0 - t2 * (1.0 / 20.0)),
            0.5 - t2 * (1.0 / 24.0) * (1.0 - t2 * (1.0 / 30.0)),
        )
    } else {
        let t = t2.sqrt();
        let (sin, cos) = t.sin_cos();
        (sin / t, (1.0 - cos) / t2)
    };
    let (x, y, z) = (theta.x, theta.y, theta.z);
    Rot3::from_matrix_unchecked(crate::math::Mat3::new(
        1.0 + b * (x * x - t2),
        b * x * y - a * z,
        b * x * z + a * y,
        b * x * y + a * z,
        1.0 + b * (y * y - t2),
        b * y * z - a * x,
        b * x * z - a * y,
        b * y * z + a * x,
        1.0 + b * (z * z - t2),
    ))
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

/// A converged solution of the general model with its convergence report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneralSolution {
    /// Cart positions, m.
    pub q: Vec3,
    /// Plate pose.
    pub pose: PlatePose,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final $\max_k \big||\Delta_k|^2 - L_k^2\big|$, m².
    pub residual: f64,
}

/// The link vectors $\Delta_k = x + R b_k - (o_t + c_t q_t + e_k)$ and the lever arms
/// $\rho_k = R b_k$, world frame, m.
#[must_use]
#[inline]
pub fn link_vectors(robot: &Robot, q: &Vec3, pose: &PlatePose) -> ([Vec3; 6], [Vec3; 6]) {
    let tracks = robot.tracks();
    let links = robot.links();
    let rho: [Vec3; 6] = std::array::from_fn(|k| pose.rotation * links[k].plate_joint);
    let delta = std::array::from_fn(|k| {
        let l = &links[k];
        pose.position + rho[k] - tracks[l.chain].point(q[l.chain]) - l.cart_joint
    });
    (delta, rho)
}

#[inline]
fn residuals(robot: &Robot, delta: &[Vec3; 6]) -> Vec6 {
    let links = robot.links();
    Vec6::from_fn(|k, _| delta[k].norm_squared() - links[k].length * links[k].length)
}

/// The closure matrix $A$ with rows $[\Delta_k^T, (\rho_k\times\Delta_k)^T]$.
#[must_use]
pub fn closure_matrix(delta: &[Vec3; 6], rho: &[Vec3; 6]) -> Mat6 {
    let mut a = Mat6::zeros();
    for k in 0..6 {
        let m = rho[k].cross(&delta[k]);
        for j in 0..3 {
            a[(k, j)] = delta[k][j];
            a[(k, j + 3)] = m[j];
        }
    }
    a
}

/// $\max_k |v_k|$, NaN if any component is NaN (`f64::max` would drop it and report a
/// diverged iteration as converged).
#[inline]
fn max_abs(v: &Vec6) -> f64 {
    v.iter().fold(0.0_f64, |m, x| {
        if x.is_nan() || x.abs() > m {
            x.abs()
        } else {
            m
        }
    })
}

/// Forward kinematics of the general model: the plate pose for cart positions `q` (m).
///
/// Starts from `guess` (warm start, e.g. the previous control step) or, without one, from the
/// closed-form FK of the robot's non-parallel chain model with $R = I$ (cold start), then
/// iterates Newton's method on the six closures. A warm start that does not converge, or
/// converges on the other assembly (sign of $\det[\Delta_{r_1};\Delta_{r_2};\Delta_{r_3}]$ of
/// the representative links) than the robot's, or with the plate turned by more than
/// [`MAX_WARM_START_TILT`], falls back to the cold start; `iterations` counts both.
///
/// # Errors
/// [`KinematicsError::NonFinite`], [`KinematicsError::OutOfStroke`], the cold start's errors,
/// [`KinematicsError::ParallelSingularity`] (singular closure Jacobian),
/// [`KinematicsError::NotConverged`] with the final residual.
pub fn forward(
    robot: &Robot,
    q: &Vec3,
    guess: Option<&PlatePose>,
    options: &NewtonOptions,
) -> Result<GeneralSolution, KinematicsError> {
    forward_with_links(robot, q, guess, options, &mut PivotHint::default()).map(|(sol, _)| sol)
}

/// The link vectors $\Delta_k$ and lever arms $\rho_k$ at a converged pose (world frame, m),
/// as [`link_vectors`] returns them.
pub(crate) type Links = ([Vec3; 6], [Vec3; 6]);

/// [`forward`], also returning the link vectors at the solution (those of the final residual
/// evaluation, so that callers need not recompute them); the Newton steps factor the closure
/// matrix with the pivot order `pivots` of the caller's previous factorisation (see
/// [`Lu6::with_hint`]).
///
/// # Errors
/// As [`forward`].
#[inline(always)]
pub(crate) fn forward_with_links(
    robot: &Robot,
    q: &Vec3,
    guess: Option<&PlatePose>,
    options: &NewtonOptions,
    pivots: &mut PivotHint,
) -> Result<(GeneralSolution, Links), KinematicsError> {
    check_finite(q, "q")?;
    check_stroke(q, std::array::from_fn(|i| robot.tracks()[i].stroke))?;
    let mut spent = 0;
    if let Some(p) = guess {
        check_finite(&p.position, "guess.position")?;
        check_result(p.rotation.matrix(), "guess.rotation")?;
        match forward_newton(robot, q, *p, options, pivots) {
            Ok((sol, links)) if on_fk_branch(robot, &sol, &links.0) => return Ok((sol, links)),
            // Another assembly or no convergence from this guess: fall back to the cold start.
            Ok((sol, _)) => spent = sol.iterations,
            Err(KinematicsError::NotConverged { iterations, .. }) => spent = iterations,
            Err(KinematicsError::ParallelSingularity { .. }) => {}
            Err(e) => return Err(e),
        }
    }
    let tcp = chain::forward(&ChainModel::nonparallel(robot), q)?;
    let start = PlatePose {
        position: tcp - robot.plate().tcp,
        rotation: Rot3::identity(),
    };
    let (mut sol, links) = forward_newton(robot, q, start, options, pivots)?;
    sol.iterations += spent;
    Ok((sol, links))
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

/// Whether a forward solution is on the robot's configured FK branch: the sign of
/// $\det[\Delta_{r_1};\Delta_{r_2};\Delta_{r_3}]$ of the representative links, and a plate
/// tilt below [`MAX_WARM_START_TILT`].
fn on_fk_branch(robot: &Robot, sol: &GeneralSolution, delta: &[Vec3; 6]) -> bool {
    if !within_tilt(&sol.pose.rotation) {
        return false;
    }
    let d: [Vec3; 3] = std::array::from_fn(|i| delta[robot.representative_link(i)]);
    let det = d[0].dot(&d[1].cross(&d[2]));
    FkSolution::from_sign(det) == robot.assembly().fk_solution
}

/// Whether an inverse solution is on the robot's configured IK branches: the sign of
/// $c_i\cdot\Delta_{r_i}$ per chain, and a plate tilt below [`MAX_WARM_START_TILT`].
fn on_ik_branch(robot: &Robot, sol: &GeneralSolution) -> bool {
    if !within_tilt(&sol.pose.rotation) {
        return false;
    }
    let (delta, _) = link_vectors(robot, &sol.q, &sol.pose);
    let branch = robot.assembly().ik_branch;
    (0..3).all(|i| {
        let d = delta[robot.representative_link(i)];
        IkBranch::from_sign(robot.tracks()[i].c.dot(&d)) == branch[i]
    })
}

/// Newton's method on the six closures for fixed `q`, from `pose`; returns the solution with
/// its link vectors.
#[inline(always)]
fn forward_newton(
    robot: &Robot,
    q: &Vec3,
    mut pose: PlatePose,
    options: &NewtonOptions,
    pivots: &mut PivotHint,
) -> Result<(GeneralSolution, Links), KinematicsError> {
    let mut iterations = 0;
    loop {
        let (delta, rho) = link_vectors(robot, q, &pose);
        let r = residuals(robot, &delta);
        let res = max_abs(&r);
        if res <= options.tolerance {
            let sol = GeneralSolution {
                q: *q,
                pose,
                iterations,
                residual: res,
            };
            return Ok((sol, (delta, rho)));
        }
        if iterations >= options.max_iterations || !res.is_finite() {
            return Err(KinematicsError::NotConverged {
                iterations,
                // A diverged iteration (NaN) is reported as an infinite residual.
                residual: if res.is_nan() { f64::INFINITY } else { res },
            });
        }
        let step = Lu6::with_hint(closure_rows(&delta, &rho), pivots)
            .solve(&(-0.5 * r))
            .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
        pose.position += step.fixed_rows::<3>(0);
        pose.rotation = exp_rotation(&step.fixed_rows::<3>(3).into_owned()) * pose.rotation;
        iterations += 1;
    }
}

/// Inverse kinematics of the general model: cart positions and plate pose that put the TCP at
/// `tcp` (m, world frame).
///
/// Unknowns $q$ and $R$ (the plate position follows, $x = p_{TCP} - R t$); Newton on the six
/// closures, whose Jacobian has rows $2[-\Delta_k\cdot c_t\,e_t^T,\ (\rho'_k\times\Delta_k)^T]$
/// with $\rho'_k = R(b_k - t)$. Starts from `guess` or from the closed-form IK of the
/// non-parallel chain model (configured branches) with $R = I$. A warm start that does not
/// converge, or converges on other IK branches (signs of $c_i\cdot\Delta_{r_i}$ of the
/// representative links) than the robot's assembly mode, or with the plate turned by more than
/// [`MAX_WARM_START_TILT`], falls back to the cold start.
///
/// # Errors
/// As [`forward`], plus [`KinematicsError::Unreachable`] from the cold start and
/// [`KinematicsError::OutOfStroke`] for the solution.
pub fn inverse(
    robot: &Robot,
    tcp: &Vec3,
    guess: Option<&GeneralSolution>,
    options: &NewtonOptions,
) -> Result<GeneralSolution, KinematicsError> {
    check_finite(tcp, "tcp")?;
    let mut spent = 0;
    if let Some(g) = guess {
        check_finite(&g.q, "guess.q")?;
        check_result(g.pose.rotation.matrix(), "guess.rotation")?;
        match inverse_newton(robot, tcp, g.q, g.pose.rotation, options) {
            Ok(sol) if on_ik_branch(robot, &sol) => return checked_stroke(robot, sol),
            Ok(sol) => spent = sol.iterations,
            Err(KinematicsError::NotConverged { iterations, .. }) => spent = iterations,
            Err(KinematicsError::ParallelSingularity { .. }) => {}
            Err(e) => return Err(e),
        }
    }
    let model = ChainModel::nonparallel(robot);
    let branch = robot.assembly().ik_branch;
    let mut q = Vec3::zeros();
    for (i, ch) in model.chains().iter().enumerate() {
        let roots = chain::chain_roots(ch, i, tcp)?;
        q[i] = roots[usize::from(branch[i] == IkBranch::Behind)];
    }
    let mut sol = inverse_newton(robot, tcp, q, Rot3::identity(), options)?;
    sol.iterations += spent;
    checked_stroke(robot, sol)
}

fn checked_stroke(robot: &Robot, sol: GeneralSolution) -> Result<GeneralSolution, KinematicsError> {
    check_stroke(&sol.q, std::array::from_fn(|i| robot.tracks()[i].stroke))?;
    Ok(sol)
}

/// Newton's method on the six closures for fixed TCP, unknowns $q$ and $R$.
fn inverse_newton(
    robot: &Robot,
    tcp: &Vec3,
    mut q: Vec3,
    mut rotation: Rot3,
    options: &NewtonOptions,
) -> Result<GeneralSolution, KinematicsError> {
    let t = robot.plate().tcp;
    let tracks = robot.tracks();
    let links = robot.links();
    let mut iterations = 0;
    loop {
        let pose = PlatePose {
            position: tcp - rotation * t,
            rotation,
        };
        let (delta, rho) = link_vectors(robot, &q, &pose);
        let r = residuals(robot, &delta);
        let res = max_abs(&r);
        if res <= options.tolerance {
            return Ok(GeneralSolution {
                q,
                pose,
                iterations,
                residual: res,
            });
        }
        if iterations >= options.max_iterations || !res.is_finite() {
            return Err(KinematicsError::NotConverged {
                iterations,
                // A diverged iteration (NaN) is reported as an infinite residual.
                residual: if res.is_nan() { f64::INFINITY } else { res },
            });
        }
        let mut jac = Mat6::zeros();
        let arm = rotation * t;
        for k in 0..6 {
            let ch = links[k].chain;
            jac[(k, ch)] = -delta[k].dot(&tracks[ch].c);
            let m = (rho[k] - arm).cross(&delta[k]);
            for j in 0..3 {
                jac[(k, 3 + j)] = m[j];
            }
        }
        let step = jac
            .lu()
            .solve(&(-0.5 * r))
            .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
        q += step.fixed_rows::<3>(0);
        rotation = exp_so3(&step.fixed_rows::<3>(3).into_owned()) * rotation;
        iterations += 1;
    }
}
