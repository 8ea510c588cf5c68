//! The entry points of the general fit ([`calibrate_general`], [`calibrate_general_from`]): the
//! non-parallel start, the Levenberg–Marquardt fit and the checks of its report.

use std::sync::Mutex;

use nalgebra::DMatrix;

use crate::calibration::data::Measurement;
use crate::calibration::general_identify::{
    GeneralIdentifiability, eigen_basis, subspace_of, subspace_of_normal,
};
use crate::calibration::general_jacobian::{GeneralModel, measure};
use crate::calibration::general_params::{GeneralParams, NUM_PARAMS};
use crate::calibration::guard::{GuardCheck, GuardLimits, pose_hint};
use crate::calibration::normal_lm::minimize_normal_from;
use crate::calibration::per_chain::{
    CalibrationError, ModelCalibration, calibrate_nonparallel, to_robot_frame,
};
use crate::calibration::robust::normalised_sqrt_axis_weights;
use crate::kinematics::Workspace;
use crate::math::{Rot3, Vec3, exp_so3, finite_values, log_so3};
use crate::robot::{ChainModel, Robot};

use super::options::{GeneralFitMode, GeneralOptions, MOUNT_LIMIT_RAD, OrientationMount};
use super::problem::{Map, P69, Problem};
use super::result::{
    GeneralCalibration, GeneralCalibrationError, GeneralGuardFailure, GeneralReport, MountReport,
};
use super::subspace::{
    gained_combinations, guard, max_tcp_sigma, restrict, scaled, scaled_normal, std_devs,
};

/// Fewest poses of a general calibration.
const MIN_POSES: usize = 30;

/// Calibrates the general model (all 69 parameters of [`crate::calibration::general_params`]) on
/// the measurements `data` (measurement frame), starting from the non-parallel calibration of
/// `nominal` (robot frame; it supplies strokes, masses, plate, TCP and assembly). See the
/// module documentation.
///
/// # Errors
/// [`GeneralCalibrationError::Calibration`] when the non-parallel calibration fails (too few
/// measurements — at least 30 —, invalid ones, its guard, the registration) or the priors or the
/// result are not valid; [`GeneralCalibrationError::Start`] when the start cannot be
/// evaluated; [`GeneralCalibrationError::NotIdentifiable`] when the guard fails and
/// [`CalibrationOptions::enforce_guard`](crate::calibration::CalibrationOptions::enforce_guard)
/// is set.
pub fn calibrate_general(
    data: &[Measurement],
    nominal: &Robot,
    options: &GeneralOptions,
) -> Result<GeneralCalibration, GeneralCalibrationError> {
    let (used, start, theta0) = start_of(data, nominal, options)?;
    fit(&used, nominal, theta0, start, options)
}

/// [`calibrate_general`] from the parameters `start` instead of the non-parallel calibration
/// (e.g. the previous general calibration of the same robot; frames as in
/// [`GeneralCalibration::params`]). The non-parallel calibration still runs: its blunder rule
/// chooses the poses, and it is the report's [`GeneralCalibration::start`]. In
/// [`GeneralFitMode::Subspace`] the subspace is that of the Jacobian at `start`, in
/// [`GeneralFitMode::Prior`] the prior is centred on `start`.
///
/// # Errors
/// As [`calibrate_general`].
pub fn calibrate_general_from(
    data: &[Measurement],
    nominal: &Robot,
    start: &GeneralParams,
    options: &GeneralOptions,
) -> Result<GeneralCalibration, GeneralCalibrationError> {
    let (used, nonparallel, _) = start_of(data, nominal, options)?;
    fit(&used, nominal, start.clone(), nonparallel, options)
}

/// The checks, the non-parallel calibration, the poses it keeps and its parameters in the
/// robot frame ($\theta_0$ of [`calibrate_general`]).
fn start_of(
    data: &[Measurement],
    nominal: &Robot,
    options: &GeneralOptions,
) -> Result<(Vec<Measurement>, ModelCalibration, GeneralParams), GeneralCalibrationError> {
    options.validate()?;
    if data.len() < MIN_POSES {
        return Err(CalibrationError::TooFewMeasurements {
            needed: MIN_POSES,
            got: data.len(),
        }
        .into());
    }
    let nominal_chain = ChainModel::nonparallel(nominal);
    let start = calibrate_nonparallel(data, &nominal_chain, &options.per_chain)?;
    let used = start
        .report
        .outliers
        .kept(data, &start.report.outliers.outliers);
    let (robot_frame_chain, frame) =
        to_robot_frame(&start.model, &start.report.outliers, data, &nominal_chain)?;
    let start_robot = robot_frame_chain.to_robot(nominal, &nominal.params().name)?;
    let theta0 = GeneralParams::from_robot(&start_robot, &frame);
    Ok((used, start, theta0))
}

/// The fit from `theta0` on the poses `used`.
pub(super) fn fit(
    used: &[Measurement],
    nominal: &Robot,
    theta0: GeneralParams,
    start: ModelCalibration,
    options: &GeneralOptions,
) -> Result<GeneralCalibration, GeneralCalibrationError> {
    let sigma = options.priors.per_param();
    let orient_w = if options.orientation {
        options.position_sigma_m / options.orientation_sigma_rad
    } else {
        0.0
    };
    let mut rows = 0;
    let mut with_orientation = 0;
    for m in used {
        rows += 3;
        if orient_w > 0.0 && m.orientation.is_some() {
            rows += 3;
            with_orientation += 1;
        }
    }
    let model0 = GeneralModel::new(theta0.clone(), nominal)?;
    let start_error = |(index, reason)| GeneralCalibrationError::Start { index, reason };
    let estimate_mount =
        with_orientation > 0 && options.orientation_mount == OrientationMount::Estimated;
    let mount = if with_orientation > 0 {
        let offset = mean_orientation_offset(used, &model0).map_err(start_error)?;
        let v = log_so3(&offset);
        if !estimate_mount && v.norm() > MOUNT_LIMIT_RAD {
            let axis = v.normalize();
            return Err(GeneralCalibrationError::MountedProbe {
                angle_deg: v.norm().to_degrees(),
                axis: [axis.x, axis.y, axis.z],
            });
        }
        if estimate_mount {
            offset
        } else {
            Rot3::identity()
        }
    } else {
        Rot3::identity()
    };
    let mut problem = Problem {
        data: used,
        sw: normalised_sqrt_axis_weights(used),
        orient_w,
        mount,
        estimate_mount,
        rows,
        template: nominal,
        theta0: theta0.values().to_vec(),
        map: Map::Prior { w: Vec::new() },
        workspaces: used.iter().map(|_| Mutex::default()).collect(),
    };
    // One pass at the start gives its identifiable subspace, the TCP rows' Jacobian (for the
    // σ of the predicted TCP) and the solver's first normal equations.
    let (data0, j0) = problem.data_normal(&model0, true).map_err(start_error)?;
    let j0 = scaled(&j0.ok_or(CalibrationError::NonFinite)?, &sigma);
    let initial_cost = data0.cost();
    if !(initial_cost.is_finite()
        && finite_values(data0.jtj().as_slice())
        && finite_values(data0.jtr.as_slice())
        && finite_values(j0.as_slice()))
    {
        return Err(CalibrationError::NonFinite.into());
    }
    let start_subspace = || {
        let (singular_values0, full_basis) = eigen_basis(&scaled_normal(&data0.jtj(), &sigma));
        let sub0 = subspace_of(singular_values0, &full_basis, options.rank_tolerance);
        (full_basis, sub0)
    };
    let ((full_basis, sub0), rep) = match options.mode {
        GeneralFitMode::Subspace => {
            let (full_basis, sub0) = start_subspace();
            let v = DMatrix::from_fn(NUM_PARAMS, NUM_PARAMS, |i, c| sigma[i] * full_basis[(i, c)]);
            problem.map = Map::Subspace {
                t: v,
                rank: sub0.rank,
            };
            let p0 = P69::zeros();
            let ne0 = problem.normal_of(&p0, &data0);
            let rep = minimize_normal_from(&problem, p0, ne0, &options.lm);
            ((full_basis, sub0), rep)
        }
        GeneralFitMode::Prior { factor } => {
            problem.map = Map::Prior {
                w: sigma
                    .iter()
                    .map(|s| options.position_sigma_m / (factor * s))
                    .collect(),
            };
            let p0 = P69::from_column_slice(theta0.values());
            let ne0 = problem.normal_of(&p0, &data0);
            // The start's subspace is needed only after the fit: it is formed while the fit
            // runs (a thread of its own when one is free).
            rayon::join(start_subspace, || {
                minimize_normal_from(&problem, p0, ne0, &options.lm)
            })
        }
    };
    if sub0.rank == 0 {
        return Err(nothing_identifiable(
            used,
            nominal,
            &options.per_chain.guard,
        ));
    }
    let theta = GeneralParams::from_values(problem.theta(&rep.params))
        .filter(|t| t.values().iter().all(|v| v.is_finite()))
        .ok_or(CalibrationError::NonFinite)?;
    // The measurement cost (the solver's cost without the prior or pin residuals) and its TCP
    // part.
    let tcp_cost = rep.parts[0];
    let cost = rep.parts[0] + rep.parts[1];
    if !cost.is_finite() {
        return Err(CalibrationError::NonFinite.into());
    }
    // The σ-scaled normal matrix of the measurements at the solution, from the solver's last
    // normal equations (without the prior or the pins).
    let mut n = DMatrix::from_fn(NUM_PARAMS, NUM_PARAMS, |i, c| rep.jtj[(i, c)]);
    let n_scaled = match &problem.map {
        Map::Prior { w } => {
            for c in 0..NUM_PARAMS {
                n[(c, c)] -= w[c] * w[c];
            }
            scaled_normal(&n, &sigma)
        }
        Map::Subspace { rank, .. } => {
            for c in *rank..NUM_PARAMS {
                n[(c, c)] -= 1.0;
            }
            &full_basis * n * full_basis.transpose()
        }
    };
    if !finite_values(n_scaled.as_slice()) {
        return Err(CalibrationError::NonFinite.into());
    }
    // The identifiability at the solution, in the identifiable subspace of the start (the
    // joint splits that a twisted solution makes visible, weakly, are not counted).
    let sub = restrict(&n_scaled, &sub0.basis);
    let dof = rows.saturating_sub(sub.rank).max(1);
    let residual_sigma = (cost / dof as f64).sqrt();
    let identifiability =
        GeneralIdentifiability::new(&sub, &options.priors, residual_sigma, nominal, &theta0);
    let (position_only, gained) = if with_orientation > 0 {
        // The positions alone, at the start.
        let sp = subspace_of_normal(
            &scaled_normal(&data0.jtj_tcp, &sigma),
            options.rank_tolerance,
        );
        let dofp = (3 * used.len()).saturating_sub(sp.rank).max(1);
        let ip = GeneralIdentifiability::new(
            &sp,
            &options.priors,
            (tcp_cost / dofp as f64).sqrt(),
            nominal,
            &theta0,
        );
        let gained = gained_combinations(&ip, &identifiability);
        (Some(ip), gained)
    } else {
        (None, Vec::new())
    };
    // The mounting at the solution: the start's, turned by the step its elimination implies
    // there.
    let orientation_mount = if estimate_mount {
        let model = GeneralModel::new(theta.clone(), nominal)?;
        let (at_solution, _) = problem.data_normal(&model, false).map_err(start_error)?;
        let step = at_solution.mount_step.ok_or(CalibrationError::NonFinite)?;
        Some(MountReport::of(&(problem.mount * exp_so3(&step))))
    } else {
        None
    };
    let std_dev = std_devs(&sub, &sigma, residual_sigma);
    let max_tcp_sigma_m = max_tcp_sigma(&j0, &sub, residual_sigma);
    let robot_meas = theta.frame().transform_robot(
        &theta.to_robot(nominal, &format!("{}-general", nominal.params().name))?,
    )?;
    let mut report = GeneralReport {
        measurements: used.len(),
        orientation_measurements: with_orientation,
        mode: options.mode,
        initial_cost,
        cost,
        rms_tcp: (tcp_cost / used.len() as f64).sqrt(),
        iterations: rep.iterations,
        termination: rep.termination,
        identifiability,
        position_only,
        gained_with_orientation: gained,
        std_dev,
        max_tcp_sigma_m,
        outliers: start.report.outliers.clone(),
        guard: Vec::new(),
        orientation_mount,
    };
    if !finite_report(&report) {
        return Err(CalibrationError::NonFinite.into());
    }
    report.guard = guard(
        &report,
        &theta,
        &theta0,
        used,
        nominal,
        &options.per_chain.guard,
    );
    if options.per_chain.enforce_guard
        && let Some(f) = report.guard.first()
    {
        return Err(GeneralCalibrationError::NotIdentifiable(Box::new(
            f.clone(),
        )));
    }
    Ok(GeneralCalibration {
        robot: robot_meas,
        params: theta,
        start_params: theta0,
        start,
        report,
    })
}

/// The mean rotation $\bar M$ (Karcher mean, three Gauss–Newton steps from the first pose's)
/// of $R_{model,k}^T R_{measured,k}$ over the poses with an orientation: the constant offset
/// between the measured orientations and those of `model`.
fn mean_orientation_offset(
    used: &[Measurement],
    model: &GeneralModel,
) -> Result<Rot3, (usize, String)> {
    let mut ws = Workspace::default();
    let mut relative = Vec::new();
    for (k, m) in used.iter().enumerate() {
        if let Some(or) = m.orientation {
            let (_, rotation) = measure(model, &m.q, &mut ws).map_err(|e| (k, e.to_string()))?;
            relative.push(rotation.inverse() * exp_so3(&or));
        }
    }
    let mut mean = relative.first().copied().unwrap_or_else(Rot3::identity);
    for _ in 0..3 {
        let step = relative
            .iter()
            .map(|r| log_so3(&(mean.inverse() * r)))
            .sum::<Vec3>()
            / relative.len().max(1) as f64;
        mean *= exp_so3(&step);
    }
    Ok(mean)
}

/// The error of a start whose σ-scaled Jacobian has rank 0 (nothing identifiable, e.g. all
/// of it round-off): the conditioning check of the guard with an infinite condition number,
/// whether the guard is enforced or not (there is no fit to report).
fn nothing_identifiable(
    used: &[Measurement],
    nominal: &Robot,
    limits: &GuardLimits,
) -> GeneralCalibrationError {
    let x: Vec<Vec3> = used.iter().map(|m| m.tcp).collect();
    let q: Vec<Vec3> = used.iter().map(|m| m.q).collect();
    let strokes = nominal.strokes().map(|s| s[1] - s[0]);
    GeneralCalibrationError::NotIdentifiable(Box::new(GeneralGuardFailure {
        check: GuardCheck::Conditioning,
        parameter: "subspace".into(),
        value: f64::INFINITY,
        limit: limits.max_condition_number,
        hint: pose_hint(&x, &q, strokes),
    }))
}

/// `true` when every number of the report is finite, except the σ's documented as infinite
/// (a parameter not identifiable by itself) — never NaN.
fn finite_report(r: &GeneralReport) -> bool {
    let identifiability = |i: &GeneralIdentifiability| {
        i.residual_sigma_m.is_finite()
            && !i.condition_number.is_nan()
            && finite_values(&i.singular_values)
            && i.combinations
                .iter()
                .all(|c| c.sigma.is_none_or(f64::is_finite) && finite_values(&c.coefficients))
    };
    [r.initial_cost, r.cost, r.rms_tcp, r.max_tcp_sigma_m]
        .iter()
        .all(|v| v.is_finite())
        && r.std_dev.iter().all(|v| !v.is_nan())
        && identifiability(&r.identifiability)
        && r.position_only.as_ref().is_none_or(identifiability)
}
