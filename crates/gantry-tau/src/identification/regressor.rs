//! The regressor of the general model's inverse dynamics: $\tau = Y(q,\dot q,\ddot q)\,\pi$.
//!
//! Every point mass of the general model enters $\tau = \sum m J_p^T(\ddot r_p - g)$ linearly
//! (`docs/dynamics.md`, (D1)), and so does the plate as a rigid body in its linear parameters
//! about the plate origin (mass $m_p$, first moment $s = m_p r_g$, inertia $J_O$): with
//! $S = Rs$, $J = RJ_OR^T$ and the plate acceleration $[a;\alpha] = G\ddot q + A^{-1}\gamma$, the
//! plate wrench about its origin is
//! $$[m_p(a - g) + \alpha\times S + \omega\times(\omega\times S);\ S\times(a - g) + J\alpha + \omega\times J\omega],$$
//! mapped to the carts by $G^T$. A link $k$ on track $t$ contributes
//! $m_k\,[\tfrac12 c_t\cdot f\,e_t + G^T[\tfrac12 f; \tfrac12\rho_k\times f]]$ with
//! $f = \tfrac12(c_t\ddot q_t + \ddot r_{B_k}) - g$; cart $t$ contributes
//! $m_{c,t}\,c_t\cdot(c_t\ddot q_t - g)\,e_t$; friction $b_t\dot q_t + F_{c,t}\tanh(\dot q_t/v_s)$
//! and an offset $f_{0,t}$ act on cart $t$ alone. The columns are the coefficients of the 28
//! parameters of [`super::parameters`]; a [`Regressor`] keeps those of its
//! [`ParameterSet`] and moves the others, at the prior robot's values, into a known term:
//! $\tau = Y\theta + \tau_{known}$.

use nalgebra::{DMatrix, SMatrix};

use super::error::IdentificationError;
use super::parameters::{
    CART, COULOMB, FIRST_MOMENT, FULL, INERTIA, LINK, LinkMasses, OFFSET, PLATE_MASS, Parameter,
    ParameterSet, PhysicalParameters, VISCOUS,
};
use crate::kinematics::Motion;
use crate::math::{Mat3, Vec3, Vec6};
use crate::robot::Robot;

/// The 3 × 28 matrix of all columns at one state.
pub type FullRows = SMatrix<f64, 3, FULL>;

#[inline(always)]
fn top(v: &Vec6) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}
#[inline(always)]
fn bottom(v: &Vec6) -> Vec3 {
    Vec3::new(v[3], v[4], v[5])
}

/// The Coulomb column's sign function: $\tanh(\dot q/v_s)$, or the sign for $v_s \le 0$.
/// Beyond $|\dot q/v_s| > 20$ the tanh rounds to ±1 in `f64`, which is returned without
/// evaluating it.
#[inline]
pub(crate) fn smooth_sign(v: f64, vs: f64) -> f64 {
    if vs.is_finite() && vs > 0.0 {
        let x = v / vs;
        if x.abs() > 20.0 { x.signum() } else { x.tanh() }
    } else if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// All 28 columns of the regressor of `robot`'s geometry at the state and velocities of
/// `motion` and cart accelerations `qdd` (m/s²), with the Coulomb sign smoothed by
/// `smoothing_velocity` (m/s): $\tau = Y_{full}\pi$ for the full parameter vector $\pi$
/// ([`PhysicalParameters::to_vector`]). The masses of `robot` are not used.
#[must_use]
pub fn full_rows(robot: &Robot, motion: &Motion, qdd: &Vec3, smoothing_velocity: f64) -> FullRows {
    let qd = motion.qd();
    let sign = Vec3::from_fn(|t, _| smooth_sign(qd[t], smoothing_velocity));
    full_rows_with_sign(robot, motion, qdd, &sign)
}

/// [`full_rows`] with the Coulomb columns' values `sign` given (per cart, e.g. the smoothed
/// sign low-passed along a log) instead of $\tanh(\dot q_t/v_s)$ at this state.
#[must_use]
pub(crate) fn full_rows_with_sign(
    robot: &Robot,
    motion: &Motion,
    qdd: &Vec3,
    sign: &Vec3,
) -> FullRows {
    let tracks = robot.tracks();
    let g = robot.gravity();
    let acc = motion.acceleration(qdd);
    let a = top(&acc);
    let alpha = bottom(&acc);
    let w = bottom(motion.twist());
    let gt = motion.velocity_map().transpose();
    let map = |f: &Vec3, n: &Vec3| -> Vec3 { gt * Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z) };
    let mut y = FullRows::zeros();
    let ag = a - g;
    for t in 0..3 {
        let c = &tracks[t].c;
        y[(t, CART + t)] = c.dot(&(c * qdd[t] - g));
    }
    for (k, l) in robot.links().iter().enumerate() {
        let rho = &motion.state().links().rho[k];
        let c = &tracks[l.chain].c;
        let pa = a + alpha.cross(rho) + w.cross(&w.cross(rho));
        let f = (c * qdd[l.chain] + pa) * 0.5 - g;
        let mut col = map(&(f * 0.5), &(rho.cross(&f) * 0.5));
        col[l.chain] += 0.5 * c.dot(&f);
        y.set_column(LINK + k, &col);
    }
    y.set_column(PLATE_MASS, &map(&ag, &Vec3::zeros()));
    let r = *motion.state().pose().rotation.matrix();
    for j in 0..3 {
        let rj: Vec3 = r.column(j).into_owned();
        let force = alpha.cross(&rj) + w.cross(&w.cross(&rj));
        y.set_column(FIRST_MOMENT + j, &map(&force, &rj.cross(&ag)));
    }
    let (ap, wp) = (r.transpose() * alpha, r.transpose() * w);
    // J α + ω × J ω in the plate frame for each basis tensor E of J_O (xx, yy, zz, xy, xz, yz).
    let e = |v: &Vec3, j: usize| match j {
        0 => Vec3::new(v.x, 0.0, 0.0),
        1 => Vec3::new(0.0, v.y, 0.0),
        2 => Vec3::new(0.0, 0.0, v.z),
        3 => Vec3::new(v.y, v.x, 0.0),
        4 => Vec3::new(v.z, 0.0, v.x),
        _ => Vec3::new(0.0, v.z, v.y),
    };
    for j in 0..6 {
        let moment = r * (e(&ap, j) + wp.cross(&e(&wp, j)));
        y.set_column(INERTIA + j, &map(&Vec3::zeros(), &moment));
    }
    let qd = motion.qd();
    for t in 0..3 {
        y[(t, VISCOUS + t)] = qd[t];
        y[(t, COULOMB + t)] = sign[t];
        y[(t, OFFSET + t)] = 1.0;
    }
    y
}

/// The regressor of a [`ParameterSet`] on a prior robot: $\tau = Y\theta + \tau_{known}$,
/// where $\theta$ are the estimated parameters ([`Regressor::parameters`]) and
/// $\tau_{known}$ is the contribution of the others at the prior's values.
#[derive(Clone, Debug, PartialEq)]
pub struct Regressor {
    prior: Robot,
    set: ParameterSet,
    parameters: Vec<Parameter>,
    /// Per estimated parameter: the full-vector entries it scales, with their weights.
    columns: Vec<Vec<(usize, f64)>>,
    /// The prior's values of the entries no estimated parameter covers (zero elsewhere).
    fixed: [f64; FULL],
    /// `columns` flattened: (parameter, full-vector entry, weight), by parameter.
    entries: Vec<(usize, usize, f64)>,
    /// The nonzero entries of `fixed`: (full-vector entry, value), ascending.
    known: Vec<(usize, f64)>,
    smoothing_velocity: f64,
}

impl Regressor {
    /// The regressor of `set` on `prior` (geometry, and the values of what is not estimated:
    /// its plate inertia unless [`ParameterSet::plate_inertia`], its `[friction]` unless
    /// [`ParameterSet::friction`]/[`ParameterSet::offset`]). Per-cluster link masses keep the
    /// prior's proportions within each cluster (equal shares for a massless prior cluster).
    /// The Coulomb sign is smoothed by the prior's `friction.smoothing_velocity` (1 mm/s
    /// without a `[friction]`), as [`crate::dynamics::Friction`] does.
    #[must_use]
    pub fn new(prior: &Robot, set: ParameterSet) -> Self {
        let mut parameters = Vec::new();
        let mut columns: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut push = |p: Parameter, c: Vec<(usize, f64)>| {
            parameters.push(p);
            columns.push(c);
        };
        for t in 0..3 {
            push(Parameter::CartMass(t), vec![(CART + t, 1.0)]);
        }
        match set.links {
            LinkMasses::PerLink => {
                for k in 0..6 {
                    push(Parameter::LinkMass(k), vec![(LINK + k, 1.0)]);
                }
            }
            LinkMasses::PerCluster => {
                for t in 0..3 {
                    let members: Vec<usize> =
                        (0..6).filter(|&k| prior.links()[k].chain == t).collect();
                    let total = prior.cluster_mass(t);
                    let share = |k: usize| {
                        if total > 0.0 {
                            prior.links()[k].mass / total
                        } else {
                            1.0 / members.len() as f64
                        }
                    };
                    let c = members.iter().map(|&k| (LINK + k, share(k))).collect();
                    push(Parameter::ClusterMass(t), c);
                }
            }
        }
        push(Parameter::PlateMass, vec![(PLATE_MASS, 1.0)]);
        for j in 0..3 {
            push(
                Parameter::PlateFirstMoment(j),
                vec![(FIRST_MOMENT + j, 1.0)],
            );
        }
        if set.plate_inertia {
            for j in 0..6 {
                push(Parameter::PlateInertia(j), vec![(INERTIA + j, 1.0)]);
            }
        }
        if set.friction {
            for t in 0..3 {
                push(Parameter::Viscous(t), vec![(VISCOUS + t, 1.0)]);
            }
            for t in 0..3 {
                push(Parameter::Coulomb(t), vec![(COULOMB + t, 1.0)]);
            }
        }
        if set.offset {
            for t in 0..3 {
                push(Parameter::Offset(t), vec![(OFFSET + t, 1.0)]);
            }
        }
        let mut fixed = PhysicalParameters::of(prior).to_vector();
        for c in &columns {
            for (i, _) in c {
                fixed[*i] = 0.0;
            }
        }
        let entries = columns
            .iter()
            .enumerate()
            .flat_map(|(j, c)| c.iter().map(move |&(i, w)| (j, i, w)))
            .collect();
        let known = (0..FULL)
            .filter(|&i| fixed[i] != 0.0)
            .map(|i| (i, fixed[i]))
            .collect();
        Self {
            prior: prior.clone(),
            set,
            parameters,
            columns,
            fixed,
            entries,
            known,
            smoothing_velocity: prior
                .params()
                .friction
                .map_or(1e-3, |f| f.smoothing_velocity),
        }
    }

    /// The prior robot.
    #[must_use]
    pub fn prior(&self) -> &Robot {
        &self.prior
    }
    /// The parameter set.
    #[must_use]
    pub fn set(&self) -> ParameterSet {
        self.set
    }
    /// The estimated parameters, in the order of the columns of $Y$.
    #[must_use]
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }
    /// The smoothing velocity of the Coulomb column, m/s.
    #[must_use]
    pub fn smoothing_velocity(&self) -> f64 {
        self.smoothing_velocity
    }

    /// $\theta$ of `physical`: each estimated parameter's value (a cluster's total link mass).
    #[must_use]
    pub fn parameters_of(&self, physical: &PhysicalParameters) -> Vec<f64> {
        let v = physical.to_vector();
        self.parameters
            .iter()
            .zip(&self.columns)
            .map(|(p, c)| match p {
                Parameter::ClusterMass(_) => c.iter().map(|(i, _)| v[*i]).sum(),
                _ => v[c[0].0],
            })
            .collect()
    }

    /// The physical parameters for estimated values `theta` (the others at the prior's).
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] when `theta` has the wrong length.
    pub fn physical(&self, theta: &[f64]) -> Result<PhysicalParameters, IdentificationError> {
        if theta.len() != self.parameters.len() {
            return Err(IdentificationError::invalid(
                "theta",
                format!(
                    "needs {} values (got {})",
                    self.parameters.len(),
                    theta.len()
                ),
            ));
        }
        let mut v = self.fixed;
        for (value, c) in theta.iter().zip(&self.columns) {
            for (i, w) in c {
                v[*i] += value * w;
            }
        }
        Ok(PhysicalParameters::from_vector(&v))
    }

    /// Writes the three rows of $Y$ (row-major, `3 × p` values) into `out` and returns
    /// $\tau_{known}$ (N).
    #[inline]
    pub(crate) fn fill(&self, motion: &Motion, qdd: &Vec3, out: &mut [f64]) -> Vec3 {
        let qd = motion.qd();
        let sign = Vec3::from_fn(|t, _| self.coulomb_sign(qd[t]));
        self.fill_with_sign(motion, qdd, &sign, out)
    }

    /// The Coulomb column's value at cart velocity `qd` (m/s): $\tanh(\dot q/v_s)$.
    #[inline]
    pub(crate) fn coulomb_sign(&self, qd: f64) -> f64 {
        smooth_sign(qd, self.smoothing_velocity)
    }

    /// [`Regressor::fill`] with the Coulomb columns' values `sign` given (also in
    /// $\tau_{known}$ when the friction is not estimated).
    #[inline]
    pub(crate) fn fill_with_sign(
        &self,
        motion: &Motion,
        qdd: &Vec3,
        sign: &Vec3,
        out: &mut [f64],
    ) -> Vec3 {
        let full = full_rows_with_sign(&self.prior, motion, qdd, sign);
        let p = self.parameters.len();
        for row in 0..3 {
            let out = &mut out[row * p..(row + 1) * p];
            out.fill(0.0);
            for &(j, i, w) in &self.entries {
                out[j] += full[(row, i)] * w;
            }
        }
        let mut known = Vec3::zeros();
        for &(i, value) in &self.known {
            known += full.column(i) * value;
        }
        known
    }

    /// $Y$ (3 × p) and $\tau_{known}$ (N) at the state and velocities of `motion` and cart
    /// accelerations `qdd` (m/s²).
    ///
    /// ```
    /// use gantry_tau::dynamics::general;
    /// use gantry_tau::identification::{ParameterSet, PhysicalParameters, Regressor};
    /// use gantry_tau::kinematics::{Workspace, general as kin};
    /// use gantry_tau::math::Vec3;
    /// use gantry_tau::robot::samples;
    ///
    /// let robot = samples::sec2d_test();
    /// let regressor = Regressor::new(&robot, ParameterSet::default());
    /// let state = kin::inverse(&robot, &Vec3::new(0.8, 2.3, -0.7), &mut Workspace::default())?;
    /// let motion = state.motion(&robot, &Vec3::new(0.3, -0.2, 0.1))?;
    /// let qdd = Vec3::new(2.0, 0.0, -1.0);
    /// let rows = regressor.evaluate(&motion, &qdd)?;
    /// let theta = regressor.parameters_of(&PhysicalParameters::of(&robot));
    /// let tau = &rows.y * nalgebra::DVector::from_vec(theta) + nalgebra::DVector::from_column_slice(rows.known.as_slice());
    /// let exact = general::inverse(&robot, &motion, &qdd)?;
    /// assert!((tau - nalgebra::DVector::from_column_slice(exact.as_slice())).norm() < 1e-9 * exact.norm());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] for a non-finite `qdd` or result.
    pub fn evaluate(
        &self,
        motion: &Motion,
        qdd: &Vec3,
    ) -> Result<RegressorRows, IdentificationError> {
        if !qdd.iter().all(|v| v.is_finite()) {
            return Err(IdentificationError::invalid("qdd", "must be finite"));
        }
        let p = self.parameters.len();
        let mut out = vec![0.0; 3 * p];
        let known = self.fill(motion, qdd, &mut out);
        if !(out.iter().all(|v| v.is_finite()) && known.iter().all(|v| v.is_finite())) {
            return Err(IdentificationError::invalid("regressor", "is not finite"));
        }
        Ok(RegressorRows {
            y: DMatrix::from_row_slice(3, p, &out),
            known,
        })
    }
}

/// The regressor at one state: $\tau = Y\theta + \tau_{known}$.
#[derive(Clone, Debug, PartialEq)]
pub struct RegressorRows {
    /// $Y$, 3 × p (one row per cart; columns in the order of [`Regressor::parameters`]).
    pub y: DMatrix<f64>,
    /// $\tau_{known}$, N: the parameters not estimated, at the prior's values.
    pub known: Vec3,
}

/// The plate's inertia about its origin from its inertia `about_com` about the centre of mass
/// `com` (plate frame) and mass `mass`: $J_O = I + m(|r|^2 1 - rr^T)$, kg m².
#[must_use]
pub fn inertia_about_origin(about_com: &Mat3, mass: f64, com: &Vec3) -> Mat3 {
    about_com + (Mat3::identity() * com.norm_squared() - com * com.transpose()) * mass
}
