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

use nalgebra::DMatrix;
use serde::Serialize;

use super::error::InstrumentError;
use super::fit::{InstrumentOptions, setup};
use super::gauges::{GaugeKind, named_gauges};
use super::problem::scaled_information;
use super::session::InstrumentData;
use crate::calibration::frame::TrackerFrame;
use crate::calibration::general_jacobian::{GeneralModel, predict};
use crate::calibration::general_params::{DirectionBasis, FRAME_BASE, GeneralParams};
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
    let (_, s) = problem.information(&p0)?;
    let n = s.ncols();
    let sigma = options.general.priors.per_param();
    let scaled = scaled_information(&s, &sigma);
    let determined = scaled
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .filter(|l| **l >= 1.0)
        .count();
    let (pj, m) = relative_field(nominal, &theta, q, &sigma)?;
    let variance = relative_variance(&pj, m, &(scaled + DMatrix::identity(n, n)))?;
    let gauges = named_gauges(
        &s,
        &p0,
        DirectionBasis::of(nominal),
        false,
        options.gauge_limit,
    );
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

/// $PJ_\sigma$ over the grid `q` (the rigid motion projected out of the σ-scaled TCP
/// Jacobian of the robot part, 3 rows per point with kinematics) and the number of points.
fn relative_field(
    nominal: &Robot,
    theta: &GeneralParams,
    q: &[Vec3],
    sigma: &[f64],
) -> Result<(DMatrix<f64>, usize), InstrumentError> {
    let n = FRAME_BASE;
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
    Ok((pj, m))
}

/// $\operatorname{tr}(PJ\,A^{-1}J^TP)/N$ for the information `a` (priors included).
fn relative_variance(
    pj: &DMatrix<f64>,
    m: usize,
    a: &DMatrix<f64>,
) -> Result<f64, InstrumentError> {
    let c = a
        .clone()
        .cholesky()
        .ok_or(InstrumentError::NonFinite)?
        .inverse();
    Ok((pj * &c).component_mul(pj).sum() / m as f64)
}

/// A ballbar session's pivots chosen from candidates ([`design_pivots`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PivotDesign {
    /// The chosen candidates (0-based), in the order chosen.
    pub chosen: Vec<usize>,
    /// The predicted RMS relative error after each greedy choice and, last, after the
    /// exchanges, m.
    pub relative_sigma_m: Vec<f64>,
    /// The prediction of the session on the chosen pivots.
    pub prediction: SessionPrediction,
}

/// Chooses `n` pivots among `candidates` (robot frame, m) for a ballbar session of `plan`
/// (its pivots replaced) on the nominal robot, greedily for the relative accuracy over the grid
/// `q`: each step adds the pivot that most reduces the predicted relative variance
/// $\operatorname{tr}(PJ(I + \sum_p S_p)^{-1}J^TP)/N$ (see the module documentation), with
/// $S_p$ the σ-scaled information of a pivot's own samples, its pivot eliminated. With the bar's
/// length known the pivots' nuisance parameters are their own, so the information of a set is
/// the sum. Exchanges (Fedorov) then replace a chosen pivot by an unchosen one while that
/// lowers the variance. (D-optimality, $\log\det$, weighs combinations that do not move the TCP relative to
/// itself as much as those that do: on the LTH prototype it picks pivots that predict 1.0 µm
/// where these predict 0.8 µm.)
///
/// # Errors
/// [`InstrumentError::InvalidOption`] for `n` of 0 or more than the candidates, or a
/// candidate with fewer than 30 reachable samples; the prediction's errors.
pub fn design_pivots(
    nominal: &Robot,
    candidates: &[Vec3],
    n: usize,
    plan: &super::synthetic::BallbarPlan,
    q: &[Vec3],
    options: &InstrumentOptions,
) -> Result<PivotDesign, InstrumentError> {
    use super::synthetic::ballbar_session;
    if n == 0 || n > candidates.len() {
        return Err(InstrumentError::InvalidOption {
            option: "n",
            reason: format!("must be in [1, {}] (the candidates)", candidates.len()),
        });
    }
    let chain = crate::robot::ChainModel::nonparallel(nominal);
    let theta = GeneralParams::from_robot(nominal, &TrackerFrame::default());
    let sigma = options.general.priors.per_param();
    let nr = FRAME_BASE;
    let mut known = plan.clone();
    known.length_known = true;
    let mut infos = Vec::with_capacity(candidates.len());
    for (i, c) in candidates.iter().enumerate() {
        let one = super::synthetic::BallbarPlan {
            pivots: vec![*c],
            ..known.clone()
        };
        let session =
            ballbar_session(nominal, &chain, &one).map_err(|e| InstrumentError::InvalidOption {
                option: "candidates",
                reason: format!("candidate {i}: {e}"),
            })?;
        let data = InstrumentData {
            ballbar: Some(session),
            ..InstrumentData::default()
        };
        let (problem, p0) = setup(&data, nominal, &theta, &theta, false, options).map_err(|e| {
            InstrumentError::InvalidOption {
                option: "candidates",
                reason: format!("candidate {i}: {e}"),
            }
        })?;
        let (_, s) = problem.information(&p0)?;
        infos.push(scaled_information(&s, &sigma));
    }
    let (pj, m) = relative_field(nominal, &theta, q, &sigma)?;
    let mut total = DMatrix::identity(nr, nr);
    let mut chosen = Vec::new();
    let mut relative_sigma_m = Vec::new();
    for _ in 0..n {
        let mut best: Option<(usize, f64)> = None;
        for (i, s) in infos.iter().enumerate() {
            if chosen.contains(&i) {
                continue;
            }
            let Ok(v) = relative_variance(&pj, m, &(&total + s)) else {
                continue;
            };
            if best.is_none_or(|(_, b)| v < b) {
                best = Some((i, v));
            }
        }
        let (i, v) = best.ok_or(InstrumentError::NonFinite)?;
        total += &infos[i];
        chosen.push(i);
        relative_sigma_m.push(v.max(0.0).sqrt());
    }
    // Exchanges (Fedorov): replace a chosen pivot by an unchosen one while that lowers the
    // variance (the greedy order is myopic).
    let mut current = relative_variance(&pj, m, &total)?;
    let mut improved = true;
    let mut rounds = 0;
    while improved && rounds < 10 {
        improved = false;
        rounds += 1;
        for slot in 0..chosen.len() {
            for i in 0..infos.len() {
                if chosen.contains(&i) {
                    continue;
                }
                let trial = &total - &infos[chosen[slot]] + &infos[i];
                if let Ok(v) = relative_variance(&pj, m, &trial)
                    && v < current * (1.0 - 1e-9)
                {
                    total = trial;
                    chosen[slot] = i;
                    current = v;
                    improved = true;
                }
            }
        }
    }
    relative_sigma_m.push(current.max(0.0).sqrt());
    let mut session_plan = plan.clone();
    session_plan.pivots = chosen.iter().map(|&i| candidates[i]).collect();
    let session = ballbar_session(nominal, &chain, &session_plan).map_err(|e| {
        InstrumentError::InvalidOption {
            option: "candidates",
            reason: e.to_string(),
        }
    })?;
    let prediction = predict_session(
        &InstrumentData {
            ballbar: Some(session),
            ..InstrumentData::default()
        },
        nominal,
        q,
        options,
    )?;
    Ok(PivotDesign {
        chosen,
        relative_sigma_m,
        prediction,
    })
}
