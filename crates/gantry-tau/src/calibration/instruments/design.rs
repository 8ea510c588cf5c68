//! Planning a session before it is measured: the relative accuracy a ballbar or probe session
//! is predicted to reach on the nominal robot, from its information and the priors.
//!
//! With $S_\sigma$ the σ-scaled information about the robot's parameters (nuisance eliminated,
//! [`super::gauges`]) at the nominal robot and the priors' own information $I$, the posterior
//! covariance is $C = (S_\sigma + I)^{-1}$. The TCP displacements over the workspace grid
//! $\delta x = J_\sigma z$ ($J_\sigma$ the σ-scaled TCP Jacobian, $3N$ rows) less their best
//! rigid motion ($P$ the projection off the six rigid fields $a$, $\omega\times x_k$) have the
//! mean variance $\operatorname{tr}(PJ_\sigma C J_\sigma^TP)/N$: its root is the predicted RMS
//! relative error. The priors count as the truth's spread, so the number is conservative when
//! the robot is built better than its tolerances; it ranks sessions, and says which gauge a
//! session leaves to the priors.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::error::InstrumentError;
use super::fit::{InstrumentOptions, setup};
use super::gauges::{GaugeKind, named_gauges, robot_information};
use super::session::InstrumentData;
use crate::calibration::frame::TrackerFrame;
use crate::calibration::general_jacobian::{GeneralModel, predict};
use crate::calibration::general_params::{FRAME_BASE, GeneralParams, NUM_PARAMS};
use crate::kinematics::Workspace;
use crate::math::{Vec3, skew};
use crate::robot::Robot;

/// What a session is predicted to determine.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SessionPrediction {
    /// Predicted RMS relative error over the grid (after the best rigid alignment), m.
    pub relative_sigma_m: f64,
    /// Combinations the session determines better than the priors.
    pub determined: usize,
    /// The scale's σ from the data alone (relative), `f64::MAX` when unseen.
    pub scale_sigma: f64,
    /// Grid points with forward kinematics.
    pub points: usize,
}

/// The prediction for the ballbar and/or probe session `data` (no tracker poses; samples at
/// the nominal robot, e.g. from [`super::synthetic`] on `nominal`) over the cart positions
/// `q`.
///
/// # Errors
/// [`InstrumentError::InvalidOption`] with tracker poses or fewer than 3 grid points with
/// kinematics; the errors of [`super::calibrate_instruments`]'s setup.
pub fn predict_session(
    data: &InstrumentData,
    nominal: &Robot,
    q: &[Vec3],
    options: &InstrumentOptions,
) -> Result<SessionPrediction, InstrumentError> {
    if !data.tracker.is_empty() {
        return Err(InstrumentError::InvalidOption {
            option: "data",
            reason: "the prediction takes ballbar and probe sessions only".into(),
        });
    }
    super::validate::validate(data, options)?;
    let theta = GeneralParams::from_robot(nominal, &TrackerFrame::default());
    let (problem, p0) = setup(data, nominal, &theta, &theta, false, options)?;
    let rows = problem.measurement_rows();
    let mut r = DVector::zeros(rows + NUM_PARAMS);
    let mut j = DMatrix::zeros(rows + NUM_PARAMS, problem.layout.total);
    problem
        .evaluate(&p0, &mut r, Some(&mut j))
        .map_err(|(instrument, index, reason)| InstrumentError::Kinematics {
            instrument,
            index,
            reason,
        })?;
    let n = FRAME_BASE;
    let mut cols: Vec<usize> = (0..n).collect();
    cols.extend(NUM_PARAMS..problem.layout.total);
    let js = j.rows(0, rows).select_columns(&cols);
    let s = robot_information(&(js.transpose() * &js), n);
    let sigma = options.general.priors.per_param();
    let scaled = DMatrix::from_fn(n, n, |a, b| sigma[a] * s[(a, b)] * sigma[b]);
    let determined = scaled
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .filter(|l| **l >= 1.0)
        .count();
    let c = (scaled + DMatrix::identity(n, n))
        .cholesky()
        .ok_or(InstrumentError::NonFinite)?
        .inverse();
    let model = GeneralModel::new(theta.clone(), nominal)?;
    let mut ws = Workspace::default();
    let mut blocks = Vec::new();
    let mut points = Vec::new();
    for q in q {
        if let Ok(pred) = predict(&model, q, &mut ws) {
            blocks.push(DMatrix::from_fn(3, n, |a, b| pred.d_tcp[(a, b)] * sigma[b]));
            points.push(pred.tcp);
        }
    }
    if points.len() < 3 {
        return Err(InstrumentError::InvalidOption {
            option: "q",
            reason: "fewer than 3 grid points have forward kinematics".into(),
        });
    }
    let m = points.len();
    let mut jt = DMatrix::zeros(3 * m, n);
    let mut rigid = DMatrix::zeros(3 * m, 6);
    let centre = points.iter().sum::<Vec3>() / m as f64;
    for (k, (b, x)) in blocks.iter().zip(&points).enumerate() {
        jt.view_mut((3 * k, 0), (3, n)).copy_from(b);
        rigid.view_mut((3 * k, 0), (3, 3)).fill_with_identity();
        rigid
            .view_mut((3 * k, 3), (3, 3))
            .copy_from(&(-skew(&(x - centre))));
    }
    // P J with P = I − R (RᵀR)⁻¹ Rᵀ.
    let rtr = (rigid.transpose() * &rigid)
        .cholesky()
        .ok_or(InstrumentError::NonFinite)?;
    let pj = &jt - &rigid * rtr.solve(&(rigid.transpose() * &jt));
    let pjc = &pj * &c;
    let variance = pjc.component_mul(&pj).sum() / m as f64;
    let gauges = named_gauges(&s, &p0, false, options.gauge_limit);
    let scale_sigma = gauges
        .iter()
        .find(|g| g.kind == GaugeKind::Scale)
        .map_or(f64::MAX, |g| g.data_sigma);
    Ok(SessionPrediction {
        relative_sigma_m: variance.max(0.0).sqrt(),
        determined,
        scale_sigma,
        points: m,
    })
}
