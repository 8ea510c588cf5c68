//! The σ-scaled identifiable subspace of a fit: its restriction, the σ's of the parameters and of
//! the predicted TCP, the combinations orientations add, and the guard's checks.

use nalgebra::DMatrix;

use crate::calibration::data::Measurement;
use crate::calibration::general_identify::{
    Combination, GeneralIdentifiability, STRUCTURED, Status, Subspace, subspace_of_normal,
};
use crate::calibration::general_params::{GeneralParams, NUM_PARAMS, ParamGroup, group, name};
use crate::calibration::guard::{GuardCheck, GuardLimits, pose_hint};
use crate::math::Vec3;
use crate::robot::Robot;

use super::result::{GeneralGuardFailure, GeneralReport};

/// $D N D$ with $D = \operatorname{diag}(\sigma)$: the normal matrix of $J D$ from that of $J$.
pub(super) fn scaled_normal(n: &DMatrix<f64>, sigma: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(NUM_PARAMS, NUM_PARAMS, |i, c| {
        sigma[i] * n[(i, c)] * sigma[c]
    })
}

/// $J D$.
pub(super) fn scaled(j: &DMatrix<f64>, sigma: &[f64]) -> DMatrix<f64> {
    let mut js = j.clone();
    for (c, s) in sigma.iter().enumerate() {
        js.column_mut(c).scale_mut(*s);
    }
    js
}

/// The subspace spanned by `basis` with the singular values of $J_s$ within it ($J_s^TJ_s$ =
/// `n_scaled`).
pub(super) fn restrict(n_scaled: &DMatrix<f64>, basis: &DMatrix<f64>) -> Subspace {
    let inner = subspace_of_normal(&(basis.transpose() * n_scaled * basis), 0.0);
    let rank = inner.rank.min(basis.ncols());
    let mut singular_values = inner.singular_values;
    singular_values.resize(n_scaled.ncols(), 0.0);
    Subspace {
        singular_values,
        rank,
        basis: basis * inner.basis.columns(0, rank),
    }
}

/// σ of each parameter identifiable by itself, else infinity.
pub(super) fn std_devs(sub: &Subspace, sigma: &[f64], residual_sigma: f64) -> Vec<f64> {
    (0..NUM_PARAMS)
        .map(|j| {
            let row = sub.basis.row(j);
            if (row.norm_squared() - 1.0).abs() > 1e-6 {
                return f64::INFINITY;
            }
            let var: f64 = (0..sub.rank)
                .map(|c| (row[c] / sub.singular_values[c]).powi(2))
                .sum();
            sigma[j] * residual_sigma * var.sqrt()
        })
        .collect()
}

/// The largest σ of a predicted TCP over the poses: $\hat\sigma\,|J_k V_r \Lambda^{-1/2}|_F$
/// (`js` the σ-scaled, weighted TCP rows, three per pose).
pub(super) fn max_tcp_sigma(js: &DMatrix<f64>, sub: &Subspace, residual_sigma: f64) -> f64 {
    let jz = js * &sub.basis;
    (0..js.nrows())
        .step_by(3)
        .map(|i| {
            let mut v = 0.0;
            for a in 0..3 {
                for c in 0..sub.rank {
                    v += (jz[(i + a, c)] / sub.singular_values[c]).powi(2);
                }
            }
            residual_sigma * v.sqrt()
        })
        .fold(0.0, f64::max)
}

/// The structured combinations (gauges and splits) that are invisible to the positions and
/// seen (identified, or partly: together with other invisible ones) with orientations.
pub(super) fn gained_combinations(
    positions: &GeneralIdentifiability,
    with: &GeneralIdentifiability,
) -> Vec<Combination> {
    with.combinations
        .iter()
        .filter(|c| c.group == STRUCTURED && c.status != Status::NotIdentifiable)
        .filter(|c| {
            positions
                .combinations
                .iter()
                .any(|p| p.words == c.words && p.status == Status::NotIdentifiable)
        })
        .cloned()
        .collect()
}

/// The guard's checks of a general fit.
pub(super) fn guard(
    report: &GeneralReport,
    theta: &GeneralParams,
    theta0: &GeneralParams,
    used: &[Measurement],
    nominal: &Robot,
    limits: &GuardLimits,
) -> Vec<GeneralGuardFailure> {
    let x: Vec<Vec3> = used.iter().map(|m| m.tcp).collect();
    let q: Vec<Vec3> = used.iter().map(|m| m.q).collect();
    let strokes = nominal.strokes().map(|s| s[1] - s[0]);
    let hint = || pose_hint(&x, &q, strokes);
    let mut out = Vec::new();
    let cond = report.identifiability.condition_number;
    if !(cond <= limits.max_condition_number) {
        out.push(GeneralGuardFailure {
            check: GuardCheck::Conditioning,
            parameter: "subspace".into(),
            value: cond,
            limit: limits.max_condition_number,
            hint: hint(),
        });
    }
    if !(report.max_tcp_sigma_m <= limits.max_sigma_length_m) {
        out.push(GeneralGuardFailure {
            check: GuardCheck::Precision,
            parameter: "TCP".into(),
            value: report.max_tcp_sigma_m,
            limit: limits.max_sigma_length_m,
            hint: hint(),
        });
    }
    for j in 0..NUM_PARAMS {
        let (a, b) = (theta.values()[j], theta0.values()[j]);
        let (value, limit) = match group(j) {
            ParamGroup::Length => ((a - b).abs(), limits.max_length_change_m),
            ParamGroup::TrackAngle => ((a - b).abs().to_degrees(), limits.max_direction_change_deg),
            ParamGroup::TrackScale => ((a / b - 1.0).abs(), limits.max_scale_change),
            ParamGroup::FrameTranslation | ParamGroup::FrameRotation => continue,
            _ => ((a - b).abs(), limits.max_offset_change_m),
        };
        if !(value <= limit) {
            out.push(GeneralGuardFailure {
                check: GuardCheck::Plausibility,
                parameter: name(j),
                value,
                limit,
                hint: hint(),
            });
        }
    }
    out
}
