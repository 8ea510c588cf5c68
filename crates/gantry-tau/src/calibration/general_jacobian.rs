//! The analytic parameter Jacobian of the general model's measured TCP (and plate orientation),
//! by implicit differentiation of the six closures [Dressler2007, Sec. II-D].
//!
//! The closures $\Phi_k = |\Delta_k|^2 - L_k^2 = 0$ with
//! $\Delta_k = x + R b_k - o_t - s_t u_t (q_t + z_t) - e_k$ ($t$ the track of link $k$) define
//! the plate pose $s = (x, \omega)$ (left perturbation $dR = S(d\omega) R$) as a function of the
//! parameters $\theta$ ([`super::general_params`]); $\partial\Phi/\partial s = 2A$ with $A$ the
//! closure matrix of [`crate::kinematics::closure`], so
//! $$\frac{\partial s}{\partial\theta} = -A^{-1} h, \qquad h = \tfrac12 \frac{\partial\Phi}{\partial\theta},$$
//! with, for link $k$: $h_{L_k} = -L_k$, $h_{e_k} = -\Delta_k$, $h_{b_k} = R^T\Delta_k$,
//! $h_{o_t} = -\Delta_k$, $h_{\psi_t} = -(q_t+z_t) s_t \Delta_k\cdot\partial_\psi u_t$ (likewise
//! $\varepsilon_t$), $h_{s_t} = -(q_t+z_t)\Delta_k\cdot u_t$, $h_{z_t} = -\Delta_k\cdot s_t u_t$.
//! The TCP $p = x + R\,t_{\mathrm{tcp}}$ moves by $dp = dx - S(R\,t_{\mathrm{tcp}})\,d\omega$ and is
//! measured at $y = R_f p + t_f$: $\partial y/\partial t_f = I$,
//! $\partial y/\partial\phi = -S(R_f p) J_l(\phi)$ ([`crate::math::left_jacobian_so3`]). The
//! measured orientation $R_m = R_f R R_f^T$ (as [`super::campaign`] records it) moves by
//! $dR_m = S(\delta) R_m$ with $\delta = R_f\,d\omega + (I - R_m) J_l(\phi)\,d\phi$.

use nalgebra::{Const, DMatrix, Matrix, SMatrix, StorageMut, U3};
use thiserror::Error;

use super::general_params::{
    DirectionBasis, FRAME_BASE, GeneralParams, NUM_PARAMS, PER_LINK, PER_TRACK, PriorSigmas,
    TRACK_BASE, direction,
};
use crate::error::{KinematicsError, ModelError};
use crate::kinematics::closure::CLOSURE_TOLERANCE;
use crate::kinematics::lu6::Lu6;
use crate::kinematics::{Workspace, general};
use crate::math::{Mat3, Rot3, Vec3, left_jacobian_so3, skew};
use crate::robot::Robot;

/// A 3×[`NUM_PARAMS`] block of the Jacobian (one pose).
pub type PoseBlock = SMatrix<f64, 3, NUM_PARAMS>;

/// The general model at one point $\theta$ of its parameter space: the parameters and the robot
/// they describe (built once, so the two cannot disagree).
#[derive(Clone, Debug, PartialEq)]
pub struct GeneralModel {
    params: GeneralParams,
    robot: Robot,
    /// Per track $(u, \partial u/\partial\psi, \partial u/\partial\varepsilon)$.
    directions: [(Vec3, Vec3, Vec3); 3],
}

impl GeneralModel {
    /// The model of `params`, with masses, strokes, plate (its TCP) and assembly from
    /// `template`.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] when the parameters do not form a valid robot.
    pub fn new(params: GeneralParams, template: &Robot) -> Result<Self, ModelError> {
        let robot = params.to_robot(template, &template.params().name)?;
        let v = params.values();
        let bases = DirectionBasis::of(template);
        let directions = std::array::from_fn(|t| {
            let b = TRACK_BASE + PER_TRACK * t;
            direction(bases[t], v[b + 3], v[b + 4])
        });
        Ok(Self {
            params,
            robot,
            directions,
        })
    }

    /// $\theta$.
    #[must_use]
    pub fn params(&self) -> &GeneralParams {
        &self.params
    }

    /// The robot (robot frame; encoder zeros folded into the track origins).
    #[must_use]
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
}

/// The model's prediction of one measurement and its derivatives.
#[derive(Clone, Debug, PartialEq)]
pub struct PosePrediction {
    /// The TCP $y = R_f p + t_f$, measurement frame, m.
    pub tcp: Vec3,
    /// The plate orientation in the measurement frame, $R_m = R_f R R_f^T$.
    pub rotation: Rot3,
    /// $\partial y/\partial\theta$, m per unit of each parameter.
    pub d_tcp: PoseBlock,
    /// $\partial\delta/\partial\theta$ with $dR_m = S(\delta) R_m$, rad per unit of each parameter.
    pub d_rotation: PoseBlock,
}

/// The parameter Jacobian of one pose in factored form: with $H$ the $6\times$[`NUM_PARAMS`]
/// matrix of $-h$ (one row per link, nonzero only at the link's own 7 parameters and its
/// track's 7) and $E$ the selection of the tracker frame's 6 columns,
/// $\partial y/\partial\theta = M_p H + F_p E$ and $\partial\delta/\partial\theta = M_r H + F_r E$
/// (see the module documentation; $M_p$, $M_r$ are $3\times6$, one column per link).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FactoredJacobian {
    /// Columns of $M_p = R_f[I, -S(\rho)]A^{-1}$, m per m².
    pub m_tcp: [Vec3; 6],
    /// Columns of $M_r = R_f[0, I]A^{-1}$, rad per m².
    pub m_rot: [Vec3; 6],
    /// Row $k$ of $H$: its entries at link $k$'s 7 parameters, then at its track's 7.
    pub h: [[f64; 2 * PER_LINK]; 6],
    /// First column of link $k$'s track's parameters.
    pub track_base: [usize; 6],
    /// $F_p = \partial y/\partial(t_f, \phi)$.
    pub frame_tcp: SMatrix<f64, 3, 6>,
    /// $F_r = \partial\delta/\partial(t_f, \phi)$.
    pub frame_rot: SMatrix<f64, 3, 6>,
}

impl FactoredJacobian {
    /// Column of $\theta$ of entry `c` of row `k` of [`FactoredJacobian::h`].
    #[inline(always)]
    pub(crate) fn column(&self, k: usize, c: usize) -> usize {
        if c < PER_LINK {
            PER_LINK * k + c
        } else {
            self.track_base[k] + c - PER_LINK
        }
    }
    /// $\partial y/\partial\theta$ as a dense block.
    fn d_tcp(&self) -> PoseBlock {
        let mut d = PoseBlock::zeros();
        self.write(&self.m_tcp, &self.frame_tcp, &mut d);
        d
    }
    /// $\partial\delta/\partial\theta$ as a dense block.
    fn d_rotation(&self) -> PoseBlock {
        let mut d = PoseBlock::zeros();
        self.write(&self.m_rot, &self.frame_rot, &mut d);
        d
    }
    /// Writes $T(M H + F E)$ to the rows `row..row + 3` of `out` (zero there before):
    /// $T$ (3×3) applied to the TCP (`orientation` false) or orientation derivatives.
    pub(crate) fn write_rows(
        &self,
        t: &Mat3,
        orientation: bool,
        out: &mut DMatrix<f64>,
        row: usize,
    ) {
        let (m, f) = if orientation {
            (&self.m_rot, &self.frame_rot)
        } else {
            (&self.m_tcp, &self.frame_tcp)
        };
        let m: [Vec3; 6] = std::array::from_fn(|k| t * m[k]);
        let mut view = out.fixed_view_mut::<3, NUM_PARAMS>(row, 0);
        self.write(&m, &(t * f), &mut view);
    }
    /// Writes $M H + F E$ of $M$ (`m`, columns per link) and $F$ (`f`) to `d` (zero before).
    fn write<S>(
        &self,
        m: &[Vec3; 6],
        f: &SMatrix<f64, 3, 6>,
        d: &mut Matrix<f64, U3, Const<NUM_PARAMS>, S>,
    ) where
        S: StorageMut<f64, U3, Const<NUM_PARAMS>>,
    {
        for k in 0..6 {
            for c in 0..2 * PER_LINK {
                let j = self.column(k, c);
                for i in 0..3 {
                    d[(i, j)] += m[k][i] * self.h[k][c];
                }
            }
        }
        d.fixed_columns_mut::<6>(FRAME_BASE).copy_from(f);
    }
}

/// The prediction of the measurement at cart positions `q` (m, as recorded) and its analytic
/// parameter Jacobian (see the module documentation). `ws` warm-starts the forward kinematics
/// (e.g. from the previous pose).
///
/// # Errors
/// The forward kinematics' errors; [`KinematicsError::ParallelSingularity`] when $A$ is
/// singular.
pub fn predict(
    model: &GeneralModel,
    q: &Vec3,
    ws: &mut Workspace,
) -> Result<PosePrediction, KinematicsError> {
    let (tcp, rotation, f) = predict_factored(model, q, ws)?;
    Ok(PosePrediction {
        tcp,
        rotation,
        d_tcp: f.d_tcp(),
        d_rotation: f.d_rotation(),
    })
}

/// [`predict`] with the Jacobian in factored form: the TCP $y$, the orientation $R_m$ and
/// their derivatives.
///
/// # Errors
/// As [`predict`].
pub(crate) fn predict_factored(
    model: &GeneralModel,
    q: &Vec3,
    ws: &mut Workspace,
) -> Result<(Vec3, Rot3, FactoredJacobian), KinematicsError> {
    let robot = &model.robot;
    let theta = model.params.values();
    let state = general::forward(robot, q, ws)?;
    let frame = model.params.frame();
    let rf = frame.rotation.matrix();
    let pose = state.pose();
    let r = pose.rotation.matrix();
    let p = pose.tcp(robot);
    let rho = r * robot.plate().tcp;
    // The rows m_i of M_p = R_f [I, -S(ρ)] A⁻¹ and M_r = R_f [0, I] A⁻¹ (one entry per link k)
    // solve Aᵀ m_i = [f_i; ρ × f_i] and Aᵀ m_i = [0; f_i] with f_i the i-th row of R_f: one
    // factorisation of Aᵀ, six right-hand sides.
    let rows = state.links().rows();
    let at: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|k| rows[k][i]));
    let lu = Lu6::new(at);
    // The singularity test of [`crate::kinematics::closure::Closure`]: the Hadamard ratio
    // |det A| / Π_k |A_k,:| (det Aᵀ = det A).
    let norms: f64 = rows
        .iter()
        .map(|row| row.iter().map(|v| v * v).sum::<f64>())
        .product::<f64>()
        .sqrt();
    let rcond = lu.determinant().abs() / norms;
    if !(rcond >= CLOSURE_TOLERANCE) {
        return Err(KinematicsError::ParallelSingularity {
            rcond: if rcond.is_nan() { 0.0 } else { rcond },
        });
    }
    let rhs: [[f64; 6]; 6] = std::array::from_fn(|c| {
        let f = Vec3::new(rf[(c % 3, 0)], rf[(c % 3, 1)], rf[(c % 3, 2)]);
        if c < 3 {
            let m = rho.cross(&f);
            [f.x, f.y, f.z, m.x, m.y, m.z]
        } else {
            [0.0, 0.0, 0.0, f.x, f.y, f.z]
        }
    });
    let sol = lu
        .solve_n(rhs)
        .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
    let m_tcp: [Vec3; 6] = std::array::from_fn(|k| Vec3::new(sol[0][k], sol[1][k], sol[2][k]));
    let m_rot: [Vec3; 6] = std::array::from_fn(|k| Vec3::new(sol[3][k], sol[4][k], sol[5][k]));
    // The derivatives are products of these with bounded geometry (a valid robot): finite
    // when they are.
    if !sol.iter().all(|c| c.iter().all(|v| v.is_finite())) {
        return Err(KinematicsError::NonFinite { what: "q" });
    }
    let delta = &state.links().delta;
    let mut h = [[0.0; 2 * PER_LINK]; 6];
    let mut track_base = [0; 6];
    for (k, l) in robot.links().iter().enumerate() {
        let d = delta[k];
        let hk = &mut h[k];
        hk[0] = l.length;
        let rtd = r.transpose() * d;
        for c in 0..3 {
            hk[1 + c] = d[c];
            hk[4 + c] = -rtd[c];
        }
        let t = l.chain;
        let tb = TRACK_BASE + PER_TRACK * t;
        track_base[k] = tb;
        let qt = q[t] + theta[tb + 6];
        let scale = theta[tb + 5];
        let (u, du_yaw, du_elev) = model.directions[t];
        for c in 0..3 {
            hk[PER_LINK + c] = d[c];
        }
        hk[PER_LINK + 3] = qt * scale * d.dot(&du_yaw);
        hk[PER_LINK + 4] = qt * scale * d.dot(&du_elev);
        hk[PER_LINK + 5] = qt * d.dot(&u);
        hk[PER_LINK + 6] = scale * d.dot(&u);
    }
    let phi = Vec3::new(
        theta[FRAME_BASE + 3],
        theta[FRAME_BASE + 4],
        theta[FRAME_BASE + 5],
    );
    let jl = left_jacobian_so3(&phi);
    let rfp = rf * p;
    let rm = frame.rotation * pose.rotation * frame.rotation.inverse();
    let dy_dphi = -skew(&rfp) * jl;
    let dd_dphi = (Mat3::identity() - rm.matrix()) * jl;
    let mut frame_tcp = SMatrix::<f64, 3, 6>::zeros();
    let mut frame_rot = SMatrix::<f64, 3, 6>::zeros();
    frame_tcp.fixed_columns_mut::<3>(0).fill_with_identity();
    frame_tcp.fixed_columns_mut::<3>(3).copy_from(&dy_dphi);
    frame_rot.fixed_columns_mut::<3>(3).copy_from(&dd_dphi);
    let jacobian = FactoredJacobian {
        m_tcp,
        m_rot,
        h,
        track_base,
        frame_tcp,
        frame_rot,
    };
    Ok((rfp + frame.translation, rm, jacobian))
}

/// The model's prediction of the measurement at cart positions `q` (m) without derivatives:
/// the TCP $y = R_f p + t_f$ (measurement frame, m) and the orientation $R_f R R_f^T$.
///
/// # Errors
/// The forward kinematics' errors.
pub fn measure(
    model: &GeneralModel,
    q: &Vec3,
    ws: &mut Workspace,
) -> Result<(Vec3, Rot3), KinematicsError> {
    let state = general::forward(&model.robot, q, ws)?;
    let frame = model.params.frame();
    let pose = state.pose();
    Ok((
        frame.point(&pose.tcp(&model.robot)),
        frame.rotation * pose.rotation * frame.rotation.inverse(),
    ))
}

/// Why an identification Jacobian could not be formed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum JacobianError {
    /// The robot or the priors are not valid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The forward kinematics failed at a pose.
    #[error("pose {}: {source}", .index + 1)]
    Pose {
        /// 0-based index of the pose (the message counts from 1).
        index: usize,
        /// Why.
        source: KinematicsError,
    },
}

/// The σ-scaled identification Jacobian of the general model's TCP positions at the cart
/// positions `q` (m) of a campaign: $3N\times$[`NUM_PARAMS`], rows $3k..3k+3$ the TCP
/// $(x, y, z)$ of pose $k$ (m), column $j$ the derivative by parameter $j$ of
/// [`super::general_params`] times its prior σ (`priors`), i.e. m per prior σ. The robot is
/// taken as measured in its own frame (tracker frame the identity; its six columns are exact
/// gauges of the robot's geometry either way), encoder zeros 0.
///
/// Its numerical rank is the number of identifiable combinations (30 for a 12-layer campaign
/// on the LTH prototype) (see `docs/calibration.md`).
///
/// # Errors
/// [`JacobianError::Model`] for invalid priors; [`JacobianError::Pose`] naming the first pose
/// where the forward kinematics fails.
pub fn identification_jacobian(
    robot: &Robot,
    q: &[Vec3],
    priors: &PriorSigmas,
) -> Result<DMatrix<f64>, JacobianError> {
    stacked_jacobian(robot, q, priors, false)
}

/// As [`identification_jacobian`], with the measured plate orientation: 6 rows per pose, rows
/// $6k..6k+3$ the TCP (m per prior σ) and $6k+3..6k+6$ the orientation $\delta$ (rad per prior
/// σ; divide by the orientation's measurement σ over the position's to weight them as a fit
/// does).
///
/// # Errors
/// As [`identification_jacobian`].
pub fn identification_jacobian_with_orientation(
    robot: &Robot,
    q: &[Vec3],
    priors: &PriorSigmas,
) -> Result<DMatrix<f64>, JacobianError> {
    stacked_jacobian(robot, q, priors, true)
}

fn stacked_jacobian(
    robot: &Robot,
    q: &[Vec3],
    priors: &PriorSigmas,
    orientation: bool,
) -> Result<DMatrix<f64>, JacobianError> {
    priors.validate()?;
    let sigma = priors.per_param();
    let model = GeneralModel::new(
        GeneralParams::from_robot(robot, &super::frame::TrackerFrame::default()),
        robot,
    )?;
    let rows = if orientation { 6 } else { 3 };
    let mut j = DMatrix::zeros(rows * q.len(), NUM_PARAMS);
    let mut ws = Workspace::default();
    for (index, qk) in q.iter().enumerate() {
        let p =
            predict(&model, qk, &mut ws).map_err(|source| JacobianError::Pose { index, source })?;
        for c in 0..NUM_PARAMS {
            for i in 0..3 {
                j[(rows * index + i, c)] = p.d_tcp[(i, c)] * sigma[c];
                if orientation {
                    j[(rows * index + 3 + i, c)] = p.d_rotation[(i, c)] * sigma[c];
                }
            }
        }
    }
    Ok(j)
}
