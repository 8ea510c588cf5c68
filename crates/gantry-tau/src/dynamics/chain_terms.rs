//! The per-chain point-mass model in the matrix form of [Dressler2007, eq. (11)], for any
//! track vectors $c_i$ (shared by [`super::paper`] and [`super::nonparallel`]).
//!
//! Point masses: cart $i$ ($m_{c,i}$) at $p_i = o_i + c_i q_i$, the link cluster's mass
//! $m_{a,i}$ at the link midpoint (velocity $(\dot x + c_i\dot q_i)/2$), the plate $m_p$ moving
//! with the TCP $x$ (constant orientation). Virtual work gives $\tau = J^T F_x + F_q$ with
//! $$F_x = \mu\ddot x + \textstyle\sum_i \tfrac{m_{a,i}}{4} c_i\ddot q_i - (m_p + \sum_i \tfrac{m_{a,i}}{2}) g,\quad \mu = m_p + \sum_i \tfrac{m_{a,i}}{4},$$
//! $$F_{q,i} = (m_{c,i} + \tfrac{m_{a,i}}{4})|c_i|^2\ddot q_i + \tfrac{m_{a,i}}{4} c_i\cdot\ddot x - (m_{c,i} + \tfrac{m_{a,i}}{2}) c_i\cdot g,$$
//! and multiplying by $J^{-T}$ (columns $r_i = \Delta_i / (c_i\cdot\Delta_i)$, eq. (12)) the form
//! $J^{-T}\tau = M_1\ddot q + M_2\ddot x + G$ of eq. (11) with
//! $M_1(:,i) = (m_{c,i} + \tfrac{m_{a,i}}{4})|c_i|^2 r_i + \tfrac{m_{a,i}}{4} c_i$,
//! $M_2 = \mu I + \sum_i \tfrac{m_{a,i}}{4} r_i c_i^T$,
//! $G = -(m_p + \sum_i \tfrac{m_{a,i}}{2}) g - \sum_i (m_{c,i} + \tfrac{m_{a,i}}{2})(c_i\cdot g) r_i$.
//! For $c_i = e_x$, $g = (0, 0, -g)$ these are literally $M_1$, $M_2$ (T3 fixed) and $G$ (T2
//! fixed) of eq. (11). Derivation: `docs/dynamics.md`.

use super::error::{DynamicsError, check_finite};
use crate::error::KinematicsError;
use crate::kinematics::{chain, chain_diff};
use crate::math::{Mat3, Vec3};
use crate::robot::ChainModel;

/// Which gravity vector $G$ of [Dressler2007, eq. (11)] to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GravityTerm {
    /// $G$ corrected (T2): $g (0, 0, m_p + \sum_i m_{a,i}/2)^T$ for $c = e_x$, in general
    /// $-(m_p + \sum_i m_{a,i}/2) g - \sum_i (m_{c,i} + m_{a,i}/2)(c_i\cdot g) r_i$.
    #[default]
    Corrected,
    /// $G$ as printed in eq. (11): $|g| (0,\ m_p + \sum_i m_{a,i}/2,\ 0)^T$, gravity in the
    /// $Y$ row (wrong, T1/T2). Only to show by how much the printed equations are off.
    Printed,
}

/// The matrices of [Dressler2007, eq. (11)] $J^{-T}\tau = M_1\ddot q + M_2\ddot x + G$ at one
/// configuration, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainMatrices {
    /// $M_1$, kg: column $i$ is $(m_{c,i} + m_{a,i}/4)|c_i|^2 r_i + (m_{a,i}/4) c_i$.
    pub m1: Mat3,
    /// $M_2$, kg: $\mu I + \sum_i (m_{a,i}/4) r_i c_i^T$.
    pub m2: Mat3,
    /// $G$, the gravity vector of eq. (11) (as chosen by [`GravityTerm`]), N.
    pub gravity_vector: Vec3,
    /// $J^{-T}$ of eq. (12) (T4 fixed): columns $r_i = \Delta_i/(c_i\cdot\Delta_i)$.
    pub inverse_jacobian_t: Mat3,
    /// $J = A^{-1}\mathrm{diag}(c_i\cdot\Delta_i)$ of eq. (14): TCP velocity per cart velocity.
    pub jacobian: Mat3,
    /// $A^{-1}$, the inverse of the link matrix (rows $\Delta_i^T$), m⁻¹.
    pub link_matrix_inverse: Mat3,
}

/// The link geometry at one configuration: $\Delta_i$ (rows of $A$), $b_i = c_i\cdot\Delta_i$ and
/// $A^{-1} = [\Delta_2\times\Delta_3,\ \Delta_3\times\Delta_1,\ \Delta_1\times\Delta_2] / \det A$.
struct Geometry {
    d: [Vec3; 3],
    b: Vec3,
    /// Columns of $A^{-1}$ (the cofactor vectors divided by $\det A$).
    inv_cols: [Vec3; 3],
}

impl Geometry {
    /// $A^{-T} v$.
    fn solve_t(&self, v: &Vec3) -> Vec3 {
        Vec3::new(
            self.inv_cols[0].dot(v),
            self.inv_cols[1].dot(v),
            self.inv_cols[2].dot(v),
        )
    }
    /// $A^{-1} v$.
    fn solve(&self, v: &Vec3) -> Vec3 {
        self.inv_cols[0] * v[0] + self.inv_cols[1] * v[1] + self.inv_cols[2] * v[2]
    }
    fn ainv(&self) -> Mat3 {
        Mat3::from_columns(&self.inv_cols)
    }
}

/// Link vectors, $B$ and $A^{-1}$ with the singularity tests of
/// [`chain_diff::link_matrices`] (same tolerances and errors), without square roots.
#[inline(always)]
fn geometry(model: &ChainModel, x: &Vec3, q: &Vec3) -> Result<Geometry, DynamicsError> {
    let ch = model.chains();
    let d = chain::link_vectors(model, x, q);
    let mut b = Vec3::zeros();
    for i in 0..3 {
        let c = &ch[i].c;
        b[i] = c.dot(&d[i]);
        let scale = c.norm_squared() * d[i].norm_squared();
        let tol = chain_diff::SERIAL_TOLERANCE;
        if !(b[i] * b[i] >= tol * tol * scale) {
            let cos = b[i] / scale.sqrt();
            return Err(KinematicsError::SerialSingularity {
                chain: i + 1,
                angle_deg: cos.clamp(-1.0, 1.0).asin().to_degrees(),
            }
            .into());
        }
    }
    let cof = [d[1].cross(&d[2]), d[2].cross(&d[0]), d[0].cross(&d[1])];
    let det = d[0].dot(&cof[0]);
    let scale = d[0].norm_squared() * d[1].norm_squared() * d[2].norm_squared();
    let tol = chain_diff::PARALLEL_TOLERANCE;
    if !(det * det >= tol * tol * scale) {
        return Err(KinematicsError::ParallelSingularity {
            rcond: (det.abs() / scale.sqrt()).min(f64::MAX),
        }
        .into());
    }
    let inv = 1.0 / det;
    Ok(Geometry {
        d,
        b,
        inv_cols: [cof[0] * inv, cof[1] * inv, cof[2] * inv],
    })
}

/// $|\dot\Delta_i|^2 = |\dot x - c_i\dot q_i|^2$, the velocity-product term of eq. (13).
#[inline(always)]
fn link_rate_sq(model: &ChainModel, xd: &Vec3, qd: &Vec3) -> Vec3 {
    let ch = model.chains();
    Vec3::from_fn(|i, _| (xd - ch[i].c * qd[i]).norm_squared())
}

/// The matrices of eq. (11) from the geometry.
fn build(model: &ChainModel, geo: &Geometry, term: GravityTerm) -> ChainMatrices {
    let ch = model.chains();
    let ms = model.masses();
    let gravity = model.gravity();
    let cluster_sum: f64 = ms.cluster.iter().sum();
    let mu = ms.plate + cluster_sum / 4.0;
    let mut m1 = Mat3::zeros();
    let mut m2 = Mat3::identity() * mu;
    let mut jit = Mat3::zeros();
    let mut gravity_vector = -(ms.plate + cluster_sum / 2.0) * gravity;
    for i in 0..3 {
        let c = ch[i].c;
        let r: Vec3 = geo.d[i] / geo.b[i];
        let quarter = ms.cluster[i] / 4.0;
        m1.set_column(
            i,
            &(r * ((ms.cart[i] + quarter) * c.norm_squared()) + c * quarter),
        );
        m2 += r * c.transpose() * quarter;
        gravity_vector -= r * ((ms.cart[i] + ms.cluster[i] / 2.0) * c.dot(&gravity));
        jit.set_column(i, &r);
    }
    if term == GravityTerm::Printed {
        gravity_vector = Vec3::new(0.0, gravity.norm() * (ms.plate + cluster_sum / 2.0), 0.0);
    }
    let ainv = geo.ainv();
    ChainMatrices {
        m1,
        m2,
        gravity_vector,
        inverse_jacobian_t: jit,
        jacobian: ainv * Mat3::from_diagonal(&geo.b),
        link_matrix_inverse: ainv,
    }
}

/// The matrices of eq. (11) at TCP `x` and cart positions `q` (a consistent configuration).
pub(crate) fn matrices(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
    term: GravityTerm,
) -> Result<ChainMatrices, DynamicsError> {
    check_finite(x, "x")?;
    check_finite(q, "q")?;
    let geo = geometry(model, x, q)?;
    Ok(build(model, &geo, term))
}

/// A consistent state of a chain model with its geometry.
struct ChainState {
    xdd: Vec3,
    qdd: Vec3,
    geo: Geometry,
}

/// From cart motion: $x$ by FK, $\dot x = J\dot q$ (eq. (14)),
/// $\ddot x = J\ddot q - A^{-1}(|\dot\Delta_i|^2)_i$ (eq. (13)).
#[inline(always)]
fn from_joint(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
) -> Result<(ChainState, Vec3), DynamicsError> {
    check_finite(q, "q")?;
    check_finite(qd, "qd")?;
    check_finite(qdd, "qdd")?;
    let x = chain::forward(model, q)?;
    let geo = geometry(model, &x, q)?;
    let xd = geo.solve(&geo.b.component_mul(qd));
    let xdd = geo.solve(&(geo.b.component_mul(qdd) - link_rate_sq(model, &xd, qd)));
    Ok((
        ChainState {
            xdd,
            qdd: *qdd,
            geo,
        },
        x,
    ))
}

/// From TCP motion: $q$ by IK, $\dot q = J^{-1}\dot x$ (eq. (12)),
/// $\ddot q = B^{-1}(A\ddot x + (|\dot\Delta_i|^2)_i)$ (eq. (13)).
#[inline(always)]
fn from_tcp(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
) -> Result<(ChainState, Vec3), DynamicsError> {
    check_finite(x, "x")?;
    check_finite(xd, "xd")?;
    check_finite(xdd, "xdd")?;
    let q = chain::inverse(model, x)?;
    let geo = geometry(model, x, &q)?;
    let dot = |v: &Vec3| Vec3::new(geo.d[0].dot(v), geo.d[1].dot(v), geo.d[2].dot(v));
    let qd = dot(xd).component_div(&geo.b);
    let qdd = (dot(xdd) + link_rate_sq(model, xd, &qd)).component_div(&geo.b);
    Ok((
        ChainState {
            xdd: *xdd,
            qdd,
            geo,
        },
        q,
    ))
}

/// Mass constants of the model: $\mu = m_p + \sum m_{a,i}/4$, $m_g = m_p + \sum m_{a,i}/2$.
#[inline(always)]
fn mass_sums(model: &ChainModel) -> (f64, f64) {
    let ms = model.masses();
    let sa: f64 = ms.cluster.iter().sum();
    (ms.plate + sa / 4.0, ms.plate + sa / 2.0)
}

/// $\tau = J^T F_x + F_q$ (virtual work; equal to $J^T(M_1\ddot q + M_2\ddot x + G)$).
#[inline(always)]
fn tau_direct(model: &ChainModel, st: &ChainState) -> Result<Vec3, DynamicsError> {
    let ch = model.chains();
    let ms = model.masses();
    let gravity = model.gravity();
    let (mu, mg) = mass_sums(model);
    let mut fx = st.xdd * mu - gravity * mg;
    let mut fq = Vec3::zeros();
    for i in 0..3 {
        let c = &ch[i].c;
        let quarter = ms.cluster[i] / 4.0;
        fx += c * (quarter * st.qdd[i]);
        fq[i] = (ms.cart[i] + quarter) * c.norm_squared() * st.qdd[i] + quarter * c.dot(&st.xdd)
            - (ms.cart[i] + ms.cluster[i] / 2.0) * c.dot(&gravity);
    }
    let t = st.geo.b.component_mul(&st.geo.solve_t(&fx)) + fq;
    check_finite(&t, "tau")?;
    Ok(t)
}

/// $\tau$ by the literal eq. (11): $J^T(M_1\ddot q + M_2\ddot x + G)$, with the chosen $G$.
fn tau_eq11(model: &ChainModel, st: &ChainState, term: GravityTerm) -> Result<Vec3, DynamicsError> {
    let m = build(model, &st.geo, term);
    let t = m.jacobian.transpose() * (m.m1 * st.qdd + m.m2 * st.xdd + m.gravity_vector);
    check_finite(&t, "tau")?;
    Ok(t)
}

/// $\tau$ for cart motion; the corrected model by virtual work, the printed one by eq. (11).
pub(crate) fn inverse_joint(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    qdd: &Vec3,
    term: GravityTerm,
) -> Result<Vec3, DynamicsError> {
    let (st, _) = from_joint(model, q, qd, qdd)?;
    match term {
        GravityTerm::Corrected => tau_direct(model, &st),
        GravityTerm::Printed => tau_eq11(model, &st, term),
    }
}

/// $\tau$ for TCP motion.
pub(crate) fn inverse_tcp(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
    term: GravityTerm,
) -> Result<Vec3, DynamicsError> {
    let (st, _) = from_tcp(model, x, xd, xdd)?;
    match term {
        GravityTerm::Corrected => tau_direct(model, &st),
        GravityTerm::Printed => tau_eq11(model, &st, term),
    }
}

/// $\tau$ for TCP motion by the literal matrix form of eq. (11) (for tests and documentation).
pub(crate) fn inverse_tcp_eq11(
    model: &ChainModel,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
) -> Result<Vec3, DynamicsError> {
    let (st, _) = from_tcp(model, x, xd, xdd)?;
    tau_eq11(model, &st, GravityTerm::Corrected)
}

/// Forward dynamics. With $\ddot x = J\ddot q + \beta$, $\beta = -A^{-1}(|\dot\Delta_i|^2)_i$:
/// $M = \mu J^TJ + J^TC + C^TJ + D$ ($C$ columns $m_{a,i}c_i/4$, $D = \mathrm{diag}((m_{c,i} +
/// m_{a,i}/4)|c_i|^2)$), equal to $J^T(M_1 + M_2J)$; $\tau_0 = \tau(\ddot q = 0)$.
pub(crate) fn forward(
    model: &ChainModel,
    q: &Vec3,
    qd: &Vec3,
    tau: &Vec3,
) -> Result<Vec3, DynamicsError> {
    check_finite(tau, "tau")?;
    let (st, _) = from_joint(model, q, qd, &Vec3::zeros())?;
    let tau0 = tau_direct(model, &st)?;
    let ch = model.chains();
    let ms = model.masses();
    let (mu, _) = mass_sums(model);
    let geo = &st.geo;
    // Columns of J: A^{-1} e_i b_i.
    let jc: [Vec3; 3] = std::array::from_fn(|i| geo.inv_cols[i] * geo.b[i]);
    let cc: [Vec3; 3] = std::array::from_fn(|i| ch[i].c * (ms.cluster[i] / 4.0));
    let mut mass = Mat3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            mass[(i, j)] = mu * jc[i].dot(&jc[j]) + jc[i].dot(&cc[j]) + cc[i].dot(&jc[j]);
        }
        mass[(i, i)] += (ms.cart[i] + ms.cluster[i] / 4.0) * ch[i].c.norm_squared();
    }
    let qdd =
        crate::math::solve_spd3(&mass, &(tau - tau0)).ok_or(DynamicsError::SingularMassMatrix {
            determinant: mass.determinant(),
        })?;
    check_finite(&qdd, "qdd")?;
    Ok(qdd)
}
