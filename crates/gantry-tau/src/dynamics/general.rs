//! Exact dynamics of the general robot [Dressler2007, Sec. II-D]: three arbitrary tracks, six
//! independent links, a plate whose orientation changes.
//!
//! Point masses: cart $t$ ($m_{c,t}$) at $p_t = o_t + c_t q_t$; link $k$ ($m_k$) at its midpoint
//! $(A_k + B_k)/2$, $A_k = p_{t(k)} + e_k$, $B_k = x + \rho_k$, $\rho_k = R b_k$; the plate ($m_p$)
//! at $x + \rho_g$, $\rho_g = R r_g$, plus an optional inertia tensor $I$ (plate frame, about the
//! centre of mass), $I_w = R I R^T$. The closure system of
//! [`crate::kinematics::closure`] gives the plate twist $[v;\omega] = G\dot q$
//! ($G = A^{-1}B$) and acceleration $[a;\alpha] = G\ddot q + A^{-1}\gamma$, so every point moves
//! with velocity $J_p\dot q$ and acceleration $J_p\ddot q + \beta_p$. Kane's equations give
//! $$M(q)\ddot q + h(q,\dot q) = \tau + Q_g(q),$$
//! $M = \sum m J_p^TJ_p + J_\omega^T I_w J_\omega$, $h = \sum m J_p^T\beta_p + J_\omega^T(I_w\alpha_\beta + \omega\times I_w\omega)$,
//! $Q_g = \sum m J_p^T g$. Exact (no finite differences), fixed-size, no allocation; $A$ is
//! factored once per call. Plate-side sums are done as a plate wrench mapped by $G^T$
//! (a point on the plate has $J_p = [I, -S(\rho)]G$, so $J_p^T f = G^T[f; \rho\times f]$).
//! Derivation and checks: `docs/dynamics.md`.

use super::error::{DynamicsError, check_finite};
use crate::kinematics::Motion;
use crate::math::{Mat3, Mat6x3, Vec3, Vec6, solve_spd3};
use crate::robot::{MassDistribution, Robot};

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
    /// $V = -\sum m g\cdot r_p$ (zero at the world origin), J.
    pub potential: f64,
}

impl Energy {
    /// $T + V$, J.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// The plate's centre of mass relative to the plate origin, $\rho_g = R r_g$ (m), and its
/// inertia about the centre of mass, $I_w = R I R^T$ (kg m²), in the world frame.
#[inline(always)]
fn plate_in_world(plate: &crate::robot::Plate, r: &Mat3) -> (Vec3, Mat3) {
    (r * plate.com, r * plate.inertia * r.transpose())
}

/// $R$ of the motion's plate pose, `world_from_plate`.
#[inline(always)]
fn rotation(mo: &Motion) -> Mat3 {
    *mo.state().pose().rotation.matrix()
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

/// The plate-side rigid body of [`MassDistribution`] in the world frame at one pose.
struct PlateBody {
    /// $m$ (plate plus quarter links), kg.
    mass: f64,
    /// $F = R f$: first moment about the plate origin, kg m.
    first: Vec3,
    /// $J = R J_0 R^T$: rotational inertia about the plate origin, kg m².
    inertia: Mat3,
    /// Per chain $\sigma_t = R s_t$: first moment of the coupling quarters, kg m.
    coupling_first: [Vec3; 3],
}

/// `[f(0), f(1), f(2)]`, always inlined (`std::array::from_fn`'s closure is not always inlined
/// into the large evaluation of the plant, which measured ~4 % of its time).
#[inline(always)]
fn three<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

#[inline(always)]
fn plate_body(d: &MassDistribution, r: &Mat3) -> PlateBody {
    PlateBody {
        mass: d.plate_mass,
        first: r * d.plate_first_moment,
        inertia: r * d.plate_inertia * r.transpose(),
        coupling_first: three(|t| r * d.coupling_first_moment[t]),
    }
}

/// $M = D + \sum_t (e_t u_t^T + u_t e_t^T) + G^T\mathbb{M}G$ with the plate body's 6×6 spatial
/// inertia $\mathbb{M} = [m1, -S(F); S(F), J]$ about the plate origin, the couplings
/// $u_t = G^T[\mu_t c_t; \sigma_t\times c_t]$ of the link midpoints and
/// $D_{tt} = (m_{c,t} + \mu_t)|c_t|^2$ (see [`MassDistribution`]). With the columns
/// $[G^v_s; G^\omega_s]$ of $G = A^{-1}B$ (`velocity_map`):
/// $(\mathbb{M}G)_s = [m G^v_s - F\times G^\omega_s;\ F\times G^v_s + J G^\omega_s]$.
#[inline(always)]
fn mass_matrix(robot: &Robot, body: &PlateBody, velocity_map: &Mat6x3) -> Mat3 {
    let d = robot.mass_distribution();
    let tracks = robot.tracks();
    let columns: [Vec6; 3] = three(|s| velocity_map.column(s).into_owned());
    let gv = three(|s| top(&columns[s]));
    let gw = three(|s| bottom(&columns[s]));
    let mg: [(Vec3, Vec3); 3] = three(|s| {
        (
            gv[s] * body.mass - body.first.cross(&gw[s]),
            body.first.cross(&gv[s]) + body.inertia * gw[s],
        )
    });
    // Coupling of cart t with the plate: [μ_t c_t; σ_t × c_t].
    let w: [(Vec3, Vec3); 3] = three(|t| {
        let c = &tracks[t].c;
        (c * d.coupling_mass[t], body.coupling_first[t].cross(c))
    });
    let mut m = Mat3::zeros();
    for t in 0..3 {
        for s in t..3 {
            let plate = gv[t].dot(&mg[s].0) + gw[t].dot(&mg[s].1);
            // u_t[s] + u_s[t]: the coupling of cart t with the plate motion of cart s and back.
            let coupling =
                gv[s].dot(&w[t].0) + gw[s].dot(&w[t].1) + gv[t].dot(&w[s].0) + gw[t].dot(&w[s].1);
            m[(t, s)] = plate + coupling;
            m[(s, t)] = m[(t, s)];
        }
        m[(t, t)] += d.cart_inertia[t];
    }
    m
}

/// $h$ and $Q_g$ from the plate body: the plate-side wrench of the bias accelerations
/// $[m a_b + \alpha\times F + \omega\times(\omega\times F);\ F\times a_b + J\alpha + \omega\times J\omega]$
/// (exact for the point masses and the plate inertia together), mapped by $G^T$, plus the carts'
/// share $c_t\cdot(\mu_t a_b + \alpha\times\sigma_t + \omega\times(\omega\times\sigma_t))$ of the link
/// midpoints; $Q_g = G^T[m_g g; F_g\times g] + $ the constant cart part.
#[inline(always)]
fn velocity_and_gravity(robot: &Robot, body: &PlateBody, mo: &Motion) -> (Vec3, Vec3) {
    let d = robot.mass_distribution();
    let tracks = robot.tracks();
    let gravity = robot.gravity();
    let w = bottom(mo.twist());
    let ab = top(mo.bias_acceleration());
    let alpha = bottom(mo.bias_acceleration());
    let force = ab * body.mass + alpha.cross(&body.first) + w.cross(&w.cross(&body.first));
    let moment = body.first.cross(&ab) + body.inertia * alpha + w.cross(&(body.inertia * w));
    let h_cart = Vec3::from_fn(|t, _| {
        let sigma = &body.coupling_first[t];
        let f = ab * d.coupling_mass[t] + alpha.cross(sigma) + w.cross(&w.cross(sigma));
        tracks[t].c.dot(&f)
    });
    let gmap_t = mo.velocity_map().transpose();
    let h = h_cart + gmap_t * stack(&force, &moment);
    let first_moment = rotation(mo) * d.gravity_plate_first_moment;
    let qg = d.cart_gravity
        + gmap_t
            * stack(
                &(gravity * d.gravity_plate_mass),
                &first_moment.cross(&gravity),
            );
    (h, qg)
}

/// $M(q)$, $h(q,\dot q)$ and $Q_g(q)$ at the state and cart velocities of `motion` (see
/// [`crate::kinematics::GeneralState::motion`]).
///
/// ```
/// use gantry_tau::dynamics::general;
/// use gantry_tau::kinematics::{Workspace, general as kin};
/// use gantry_tau::math::Vec3;
/// use gantry_tau::robot::samples;
///
/// let robot = samples::sec2d_test();
/// let mut ws = Workspace::default();
/// // A configuration (q and the plate pose that closes the links), then its velocities.
/// let state = kin::inverse(&robot, &Vec3::new(0.75, 2.3, -0.7), &mut ws)?;
/// let motion = state.motion(&robot, &Vec3::new(0.3, -0.2, 0.1))?; // q̇, m/s
/// let terms = general::terms(&robot, &motion)?;
/// let m = terms.mass_matrix;
/// assert!((m - m.transpose()).norm() < 1e-9 * m.norm());
/// assert!(m.symmetric_eigenvalues().min() > 0.0);
/// // Inverse dynamics (from the point accelerations) agrees with M q̈ + h − Q_g ...
/// let qdd = Vec3::new(2.0, 0.0, -1.0); // m/s²
/// let tau = general::inverse(&robot, &motion, &qdd)?;
/// assert!((tau - terms.force(&qdd)).norm() < 1e-9 * tau.norm());
/// // ... and forward dynamics inverts it.
/// let back = general::forward(&robot, &motion, &tau)?;
/// assert!((back - qdd).norm() < 1e-9);
/// println!("tau = ({:.2}, {:.2}, {:.2}) N", tau.x, tau.y, tau.z);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`DynamicsError::NonFinite`] when a term overflows.
#[inline(always)]
pub fn terms(robot: &Robot, motion: &Motion) -> Result<Terms, DynamicsError> {
    let body = plate_body(robot.mass_distribution(), &rotation(motion));
    let mass_matrix = mass_matrix(robot, &body, motion.velocity_map());
    let (h, gravity) = velocity_and_gravity(robot, &body, motion);
    let t = Terms {
        mass_matrix,
        h,
        gravity,
    };
    if !(crate::math::finite_values(t.mass_matrix.as_slice())
        && crate::math::all_finite(&t.h)
        && crate::math::all_finite(&t.gravity))
    {
        return Err(DynamicsError::NonFinite { what: "terms" });
    }
    Ok(t)
}

/// Inverse dynamics $\tau = M\ddot q + h - Q_g$ (N) for cart accelerations `qdd` (m/s²) at the
/// state and velocities of `motion`, computed directly from the point accelerations (no mass
/// matrix): $\tau = \sum m J_p^T(\ddot r_p - g) + J_\omega^T(I_w\alpha + \omega\times I_w\omega)$.
///
/// # Errors
/// [`DynamicsError::NonFinite`] for a non-finite `qdd` or an overflowing result.
pub fn inverse(robot: &Robot, motion: &Motion, qdd: &Vec3) -> Result<Vec3, DynamicsError> {
    check_finite(qdd, "qdd")?;
    let plate = robot.plate();
    let tracks = robot.tracks();
    let gravity = robot.gravity();
    let r = rotation(motion);
    let acc = motion.acceleration(qdd);
    let w = bottom(motion.twist());
    let a = top(&acc);
    let alpha = bottom(&acc);
    let point_acc = |rho: &Vec3| a + alpha.cross(rho) + w.cross(&w.cross(rho));
    let mut tau = Vec3::from_fn(|t, _| {
        let c = &tracks[t].c;
        tracks[t].cart_mass * c.dot(&(c * qdd[t] - gravity))
    });
    let (rho_g, inertia) = plate_in_world(plate, &r);
    let fp = (point_acc(&rho_g) - gravity) * plate.mass;
    let mut force = fp;
    let mut moment = rho_g.cross(&fp) + inertia * alpha + w.cross(&(inertia * w));
    for (k, l) in robot.links().iter().enumerate() {
        let rho = &motion.state().links().rho[k];
        let c = &tracks[l.chain].c;
        let mid = (c * qdd[l.chain] + point_acc(rho)) * 0.5;
        let f = (mid - gravity) * l.mass;
        tau[l.chain] += 0.5 * c.dot(&f);
        force += f * 0.5;
        moment += rho.cross(&f) * 0.5;
    }
    let tau = tau + motion.velocity_map().transpose() * stack(&force, &moment);
    check_finite(&tau, "tau")?;
    Ok(tau)
}

/// Forward dynamics $\ddot q = M^{-1}(\tau + Q_g - h)$ (m/s²) for actuator forces `tau` (N) at
/// the state and velocities of `motion` ($M$ checked positive definite, see
/// [`crate::math::solve_spd3`]).
///
/// # Errors
/// As [`terms`], plus [`DynamicsError::SingularMassMatrix`] and a non-finite `tau`.
#[inline(always)]
pub fn forward(robot: &Robot, motion: &Motion, tau: &Vec3) -> Result<Vec3, DynamicsError> {
    check_finite(tau, "tau")?;
    terms(robot, motion)?.acceleration(tau)
}

/// Kinetic and potential energy at the state and velocities of `motion`, from the point
/// velocities and positions directly (independent of [`terms`]).
///
/// # Errors
/// [`DynamicsError::NonFinite`] when the energy overflows.
pub fn energy(robot: &Robot, motion: &Motion) -> Result<Energy, DynamicsError> {
    let state = motion.state();
    let (q, qd) = (state.q(), motion.qd());
    let plate = robot.plate();
    let tracks = robot.tracks();
    let gravity = robot.gravity();
    let r = rotation(motion);
    let v = top(motion.twist());
    let w = bottom(motion.twist());
    let x = state.pose().position;
    let mut kinetic = 0.0;
    let mut potential = 0.0;
    let links = state.links();
    let tangent = links.tangents(robot);
    for (t, tr) in tracks.iter().enumerate() {
        kinetic += 0.5 * tr.cart_mass * (tangent[t] * qd[t]).norm_squared();
        potential -= tr.cart_mass * gravity.dot(&robot.cart_point(t, q[t]));
    }
    for (k, l) in robot.links().iter().enumerate() {
        let t = l.chain;
        let rho = &links.rho[k];
        let vel = (tangent[t] * qd[t] + v + w.cross(rho)) * 0.5;
        let pos = (robot.cart_point(t, q[t]) + l.cart_joint + x + rho) * 0.5;
        kinetic += 0.5 * l.mass * vel.norm_squared();
        potential -= l.mass * gravity.dot(&pos);
    }
    let (rho_g, inertia) = plate_in_world(plate, &r);
    let vg = v + w.cross(&rho_g);
    kinetic += 0.5 * plate.mass * vg.norm_squared() + 0.5 * w.dot(&(inertia * w));
    potential -= plate.mass * gravity.dot(&(x + rho_g));
    if !(kinetic.is_finite() && potential.is_finite()) {
        return Err(DynamicsError::NonFinite { what: "energy" });
    }
    Ok(Energy { kinetic, potential })
}
