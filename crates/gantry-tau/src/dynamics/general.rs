//! Exact dynamics of the general robot [Dressler2007, Sec. II-D]: three arbitrary tracks, six
//! independent links, a plate whose orientation changes.
//!
//! Point masses: cart $t$ ($m_{c,t}$) at $p_t = o_t + c_t q_t$; link $k$ ($m_k$) at its midpoint
//! $(A_k + B_k)/2$, $A_k = p_{t(k)} + e_k$, $B_k = x + \rho_k$, $\rho_k = R b_k$; the plate ($m_p$)
//! at $x + \rho_g$, $\rho_g = R r_g$, plus an optional inertia tensor $I$ (plate frame, about the
//! centre of mass), $I_w = R I R^T$. The closure system of
//! [`crate::kinematics::general_diff`] gives the plate twist $[v;\omega] = G\dot q$
//! ($G = A^{-1}B$) and acceleration $[a;\alpha] = G\ddot q + A^{-1}\gamma$, so every point moves
//! with velocity $J_p\dot q$ and acceleration $J_p\ddot q + \beta_p$. Kane's equations give
//! $$M(q)\ddot q + h(q,\dot q) = \tau + Q_g(q),$$
//! $M = \sum m J_p^TJ_p + J_\omega^T I_w J_\omega$, $h = \sum m J_p^T\beta_p + J_\omega^T(I_w\alpha_\beta + \omega\times I_w\omega)$,
//! $Q_g = \sum m J_p^T g$. Exact (no finite differences), fixed-size, no allocation; $A$ is
//! factored once per call. Plate-side sums are done as a plate wrench mapped by $G^T$
//! (a point on the plate has $J_p = [I, -S(\rho)]G$, so $J_p^T f = G^T[f; \rho\times f]$).
//! Derivation and checks: `docs/dynamics.md`.

use super::error::{DynamicsError, check_finite};
use crate::kinematics::general::{self as kin, GeneralSolution, NewtonOptions, PlatePose};
use crate::kinematics::general_diff::closure_motion;
use crate::kinematics::lu6::PivotHint;
use crate::math::{Mat3, Mat6, Mat6x3, Vec3, Vec6, skew, solve_spd3};
use crate::robot::Robot;

/// The terms of $M(q)\ddot q + h(q,\dot q) = \tau + Q_g(q)$ at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    /// $M(q)$, symmetric positive definite, kg (per unit $q$: times the track scales squared).
    pub mass_matrix: Mat3,
    /// $h(q,\dot q)$: centrifugal and Coriolis forces, N.
    pub h: Vec3,
    /// $Q_g(q) = -\partial V/\partial q$: generalised gravity forces, N.
    pub gravity: Vec3,
}

impl Terms {
    /// Cart accelerations $\ddot q = M^{-1}(\tau + Q_g - h)$, m/s², for actuator forces `tau` (N).
    ///
    /// # Errors
    /// [`DynamicsError::NonFinite`] for a non-finite `tau`; [`DynamicsError::SingularMassMatrix`]
    /// when $M$ is not positive definite.
    pub fn acceleration(&self, tau: &Vec3) -> Result<Vec3, DynamicsError> {
        check_finite(tau, "tau")?;
        let m = &self.mass_matrix;
        let sym = (m + m.transpose()) * 0.5;
        let qdd = solve_spd3(&sym, &(tau + self.gravity - self.h)).ok_or_else(|| {
            DynamicsError::SingularMassMatrix {
                determinant: m.determinant(),
            }
        })?;
        check_finite(&qdd, "qdd")?;
        Ok(qdd)
    }

    /// Actuator forces $\tau = M\ddot q + h - Q_g$, N, for cart accelerations `qdd` (m/s²).
    #[must_use]
    pub fn force(&self, qdd: &Vec3) -> Vec3 {
        self.mass_matrix * qdd + self.h - self.gravity
    }
}

/// Kinetic and potential energy, J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy {
    /// $T = \tfrac12\sum m|v_p|^2 + \tfrac12\omega^T I_w\omega = \tfrac12\dot q^TM\dot q$, J.
    pub kinetic: f64,
    /// $V = -\sum m\, g\cdot r_p$ (zero at the world origin), J.
    pub potential: f64,
}

impl Energy {
    /// $T + V$, J.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// The velocity-level state shared by the functions of this module.
struct Motion<'a> {
    /// $\rho_k = R b_k$, world frame, m.
    rho: &'a [Vec3; 6],
    /// $G = A^{-1}B$.
    g: Mat6x3,
    /// Plate twist $[v;\omega]$.
    twist: Vec6,
    /// Bias acceleration $A^{-1}\gamma$ (plate acceleration at $\ddot q = 0$).
    bias: Vec6,
    /// $\rho_g = R r_g$.
    rho_g: Vec3,
    /// $I_w = R I R^T$.
    inertia: Mat3,
}

/// The checked inputs' link vectors $(\Delta_k, \rho_k)$ at `pose`.
#[inline(always)]
fn checked_links(
    robot: &Robot,
    q: &Vec3,
    qd: &Vec3,
    pose: &PlatePose,
) -> Result<([Vec3; 6], [Vec3; 6]), DynamicsError> {
    check_finite(q, "q")?;
    check_finite(qd, "qd")?;
    check_finite(&pose.position, "pose.position")?;
    if !pose.rotation.matrix().iter().all(|v| v.is_finite()) {
        return Err(DynamicsError::NonFinite {
            what: "pose.rotation",
        });
    }
    Ok(kin::link_vectors(robot, q, pose))
}

/// The [`Motion`] from the link vectors at `pose` (inputs already checked).
#[inline(always)]
fn motion_at<'a>(
    robot: &Robot,
    qd: &Vec3,
    pose: &PlatePose,
    delta: &[Vec3; 6],
    rho: &'a [Vec3; 6],
    pivots: &mut PivotHint,
) -> Result<Motion<'a>, DynamicsError> {
    let (g, twist, bias) = closure_motion(robot, delta, rho, qd, pivots)?;
    let r = pose.rotation.matrix();
    let plate = robot.plate();
    Ok(Motion {
        rho,
        g,
        twist,
        bias,
        rho_g: r * plate.com,
        inertia: r * plate.inertia * r.transpose(),
    })
}

#[inline(always)]
fn top(v: &Vec6) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}
#[inline(always)]
fn bottom(v: &Vec6) -> Vec3 {
    Vec3::new(v[3], v[4], v[5])
}
#[inline(always)]
fn stack(f: &Vec3, n: &Vec3) -> Vec6 {
    Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

/// $\sum m(|\rho|^2 I - \rho\rho^T)$ contribution of a point mass `m` at `rho`.
#[inline(always)]
fn point_inertia(m: f64, rho: &Vec3) -> Mat3 {
    (Mat3::identity() * rho.norm_squared() - rho * rho.transpose()) * m
}

/// $M = D + \sum_t (e_t u_t^T + u_t e_t^T) + G^T\mathbb{M}G$: $\mathbb{M}$ the 6×6 spatial inertia
/// about the plate origin of the plate (with $I_w$) and of a quarter of each link's mass at its
/// plate joint; $u_t = G^T\sum_{k\in t}(m_k/4)[c_t; \rho_k\times c_t]$ the cart–plate coupling of
/// the link midpoints; $D_{tt} = (m_{c,t} + \sum_{k\in t} m_k/4)|c_t|^2$.
#[inline(always)]
fn mass_matrix(robot: &Robot, mo: &Motion) -> Mat3 {
    let plate = robot.plate();
    let tracks = robot.tracks();
    let g = &mo.g;
    let mut mass = plate.mass;
    let mut first = mo.rho_g * plate.mass;
    let mut rot = point_inertia(plate.mass, &mo.rho_g) + mo.inertia;
    let mut w = [Vec6::zeros(); 3];
    let mut diag = Vec3::from_fn(|t, _| tracks[t].cart_mass);
    for (k, l) in robot.links().iter().enumerate() {
        let quarter = l.mass / 4.0;
        let rho = &mo.rho[k];
        let c = &tracks[l.chain].c;
        mass += quarter;
        first += rho * quarter;
        rot += point_inertia(quarter, rho);
        w[l.chain] += stack(c, &rho.cross(c)) * quarter;
        diag[l.chain] += quarter;
    }
    let sk = skew(&first);
    let mut spatial = Mat6::zeros();
    spatial
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Mat3::identity() * mass));
    spatial.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sk));
    spatial.fixed_view_mut::<3, 3>(3, 0).copy_from(&sk);
    spatial.fixed_view_mut::<3, 3>(3, 3).copy_from(&rot);
    let gt = g.transpose();
    let mut m = gt * spatial * g;
    for t in 0..3 {
        let u = gt * w[t];
        for j in 0..3 {
            m[(t, j)] += u[j];
            m[(j, t)] += u[j];
        }
        m[(t, t)] += diag[t] * tracks[t].c.norm_squared();
    }
    (m + m.transpose()) * 0.5
}

/// $h$ and $Q_g$ by one pass over the point masses (plate-side forces gathered as a wrench).
#[inline(always)]
fn velocity_and_gravity(robot: &Robot, mo: &Motion) -> (Vec3, Vec3) {
    let plate = robot.plate();
    let tracks = robot.tracks();
    let g = robot.gravity();
    let w = bottom(&mo.twist);
    let ab = top(&mo.bias);
    let alpha = bottom(&mo.bias);
    let point_bias = |rho: &Vec3| ab + alpha.cross(rho) + w.cross(&w.cross(rho));
    // h: carts have no bias acceleration.
    let mut h_cart = Vec3::zeros();
    let fg = point_bias(&mo.rho_g) * plate.mass;
    let mut force = fg;
    let mut moment = mo.rho_g.cross(&fg) + mo.inertia * alpha + w.cross(&(mo.inertia * w));
    // Q_g.
    let mut qg_cart = Vec3::from_fn(|t, _| tracks[t].cart_mass * tracks[t].c.dot(&g));
    let mut mass_g = plate.mass;
    let mut first_g = mo.rho_g * plate.mass;
    for (k, l) in robot.links().iter().enumerate() {
        let rho = &mo.rho[k];
        let c = &tracks[l.chain].c;
        // Midpoint bias acceleration is half the plate joint's; J_mid^T f = (e_t c·f + G^T[f; ρ×f])/2.
        let f = point_bias(rho) * (l.mass / 2.0);
        h_cart[l.chain] += 0.5 * c.dot(&f);
        force += f * 0.5;
        moment += rho.cross(&f) * 0.5;
        let half = l.mass / 2.0;
        qg_cart[l.chain] += half * c.dot(&g);
        mass_g += half;
        first_g += rho * half;
    }
    let gt = mo.g.transpose();
    let h = h_cart + gt * stack(&force, &moment);
    let qg = qg_cart + gt * stack(&(g * mass_g), &first_g.cross(&g));
    (h, qg)
}

/// $M(q)$, $h(q,\dot q)$ and $Q_g(q)$ at cart positions `q` (m), velocities `qd` (m/s) and the
/// plate pose `pose` (the FK solution at `q`, see [`kin::forward`]).
///
/// # Errors
/// [`DynamicsError::NonFinite`]; a singular closure matrix as [`DynamicsError::Kinematics`].
pub fn terms(robot: &Robot, q: &Vec3, qd: &Vec3, pose: &PlatePose) -> Result<Terms, DynamicsError> {
    let (delta, rho) = checked_links(robot, q, qd, pose)?;
    terms_of(
        robot,
        &motion_at(robot, qd, pose, &delta, &rho, &mut PivotHint::default())?,
    )
}

#[inline(always)]
fn terms_of(robot: &Robot, mo: &Motion) -> Result<Terms, DynamicsError> {
    let mass_matrix = mass_matrix(robot, mo);
    let (h, gravity) = velocity_and_gravity(robot, mo);
    let t = Terms {
        mass_matrix,
        h,
        gravity,
    };
    if !(t.mass_matrix.iter().all(|v| v.is_finite())
        && crate::math::all_finite(&t.h)
        && crate::math::all_finite(&t.gravity))
    {
        return Err(DynamicsError::NonFinite { what: "terms" });
    }
    Ok(t)
}

/// Inverse dynamics $\tau = M\ddot q + h - Q_g$ (N) for cart motion `q`, `qd`, `qdd` at the FK
/// pose `pose`, computed directly from the point accelerations (no mass matrix):
/// $\tau = \sum m J_p^T(\ddot r_p - g) + J_\omega^T(I_w\alpha + \omega\times I_w\omega)$.
///
/// # Errors
/// As [`terms`].
pub fn inverse(
    robot: &Robot,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
    pose: &PlatePose,
) -> Result<Vec3, DynamicsError> {
    check_finite(qdd, "qdd")?;
    let (delta, rho) = checked_links(robot, q, qd, pose)?;
    let mo = motion_at(robot, qd, pose, &delta, &rho, &mut PivotHint::default())?;
    let plate = robot.plate();
    let tracks = robot.tracks();
    let g = robot.gravity();
    let acc = mo.g * qdd + mo.bias;
    let w = bottom(&mo.twist);
    let a = top(&acc);
    let alpha = bottom(&acc);
    let point_acc = |rho: &Vec3| a + alpha.cross(rho) + w.cross(&w.cross(rho));
    let mut tau = Vec3::from_fn(|t, _| {
        let c = &tracks[t].c;
        tracks[t].cart_mass * c.dot(&(c * qdd[t] - g))
    });
    let fp = (point_acc(&mo.rho_g) - g) * plate.mass;
    let mut force = fp;
    let mut moment = mo.rho_g.cross(&fp) + mo.inertia * alpha + w.cross(&(mo.inertia * w));
    for (k, l) in robot.links().iter().enumerate() {
        let rho = &mo.rho[k];
        let c = &tracks[l.chain].c;
        let mid = (c * qdd[l.chain] + point_acc(rho)) * 0.5;
        let f = (mid - g) * l.mass;
        tau[l.chain] += 0.5 * c.dot(&f);
        force += f * 0.5;
        moment += rho.cross(&f) * 0.5;
    }
    let tau = tau + mo.g.transpose() * stack(&force, &moment);
    check_finite(&tau, "tau")?;
    Ok(tau)
}

/// Forward dynamics $\ddot q = M^{-1}(\tau + Q_g - h)$ (m/s²) for actuator forces `tau` (N) at
/// `q`, `qd` and the FK pose `pose` (Cholesky of $M$).
///
/// # Errors
/// As [`terms`], plus [`DynamicsError::SingularMassMatrix`].
pub fn forward(
    robot: &Robot,
    q: &Vec3,
    qd: &Vec3,
    tau: &Vec3,
    pose: &PlatePose,
) -> Result<Vec3, DynamicsError> {
    check_finite(tau, "tau")?;
    terms(robot, q, qd, pose)?.acceleration(tau)
}

/// Forward kinematics (Newton, warm-started from `guess`, e.g. the previous integration stage)
/// followed by [`forward`]: returns $\ddot q$ (m/s²) and the FK solution at `q`.
///
/// # Errors
/// FK failures as [`DynamicsError::Kinematics`], and those of [`forward`].
pub fn forward_with_fk(
    robot: &Robot,
    q: &Vec3,
    qd: &Vec3,
    tau: &Vec3,
    guess: Option<&PlatePose>,
    options: &NewtonOptions,
) -> Result<(Vec3, GeneralSolution), DynamicsError> {
    let mut pivots = PivotHint::default();
    let (sol, links) = kin::forward_with_links(robot, q, guess, options, &mut pivots)?;
    forward_at_links(robot, qd, tau, &sol.pose, &links, &mut pivots).map(|(qdd, _)| (qdd, sol))
}

/// The plate's motion at one evaluation of [`forward_at_links`]: what a caller needs to
/// predict the pose at nearby cart positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlateMotion {
    /// $G = A^{-1}B$: plate twist $[v;\omega]$ per cart velocity.
    pub(crate) g: Mat6x3,
    /// $A^{-1}\gamma(\dot q)$: the plate acceleration $[a;\alpha]$ at $\ddot q = 0$, m/s², rad/s².
    pub(crate) bias: Vec6,
}

/// [`forward`] at a converged FK pose `pose` whose link vectors `links` are known (those the
/// FK's final residual evaluation computed), also returning the [`PlateMotion`] there. The
/// closure matrix is factored with the caller's pivot order `pivots` (see [`PivotHint`]).
///
/// # Errors
/// As [`forward`].
#[inline(always)]
pub(crate) fn forward_at_links(
    robot: &Robot,
    qd: &Vec3,
    tau: &Vec3,
    pose: &PlatePose,
    links: &kin::Links,
    pivots: &mut PivotHint,
) -> Result<(Vec3, PlateMotion), DynamicsError> {
    check_finite(tau, "tau")?;
    check_finite(qd, "qd")?;
    let mo = motion_at(robot, qd, pose, &links.0, &links.1, pivots)?;
    let qdd = terms_of(robot, &mo)?.acceleration(tau)?;
    Ok((
        qdd,
        PlateMotion {
            g: mo.g,
            bias: mo.bias,
        },
    ))
}

/// Kinetic and potential energy at `q`, `qd` and the FK pose `pose`, from the point velocities
/// and positions directly (independent of [`terms`]).
///
/// # Errors
/// As [`terms`].
pub fn energy(
    robot: &Robot,
    q: &Vec3,
    qd: &Vec3,
    pose: &PlatePose,
) -> Result<Energy, DynamicsError> {
    let (delta, rho) = checked_links(robot, q, qd, pose)?;
    let mo = motion_at(robot, qd, pose, &delta, &rho, &mut PivotHint::default())?;
    let plate = robot.plate();
    let tracks = robot.tracks();
    let g = robot.gravity();
    let v = top(&mo.twist);
    let w = bottom(&mo.twist);
    let x = pose.position;
    let mut kinetic = 0.0;
    let mut potential = 0.0;
    for (t, tr) in tracks.iter().enumerate() {
        kinetic += 0.5 * tr.cart_mass * (tr.c * qd[t]).norm_squared();
        potential -= tr.cart_mass * g.dot(&tr.point(q[t]));
    }
    for (k, l) in robot.links().iter().enumerate() {
        let t = l.chain;
        let rho = &mo.rho[k];
        let tr = &tracks[t];
        let vel = (tr.c * qd[t] + v + w.cross(rho)) * 0.5;
        let pos = (tr.point(q[t]) + l.cart_joint + x + rho) * 0.5;
        kinetic += 0.5 * l.mass * vel.norm_squared();
        potential -= l.mass * g.dot(&pos);
    }
    let vg = v + w.cross(&mo.rho_g);
    kinetic += 0.5 * plate.mass * vg.norm_squared() + 0.5 * w.dot(&(mo.inertia * w));
    potential -= plate.mass * g.dot(&(x + mo.rho_g));
    if !(kinetic.is_finite() && potential.is_finite()) {
        return Err(DynamicsError::NonFinite { what: "energy" });
    }
    Ok(Energy { kinetic, potential })
}
