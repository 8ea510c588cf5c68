//! The analysis of each group of parameters against the identifiable subspace.

use super::catalog::combination;
use super::report::{Combination, Status};
use super::subspace::{ANGLE_TOLERANCE, Subspace};
use crate::calibration::general_params::{
    FRAME_BASE, NUM_PARAMS, PER_LINK, PER_TRACK, TRACK_BASE, group, name,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};

/// A value in `unit` as µm, µrad or ppm for the text.
pub(super) fn scaled_unit(v: f64, unit: &str) -> (f64, &'static str) {
    match unit {
        "m" => (v * 1e6, "µm"),
        "rad" => (v * 1e6, "µrad"),
        _ => (v * 1e6, "ppm"),
    }
}

/// The natural groups of parameters: (label, columns).
pub(super) fn groups(robot: &Robot) -> Vec<(String, Vec<usize>)> {
    let mut out = Vec::new();
    let links = robot.links();
    for t in 0..3 {
        let ks: Vec<usize> = (0..6).filter(|&k| links[k].chain == t).collect();
        out.push((
            format!("cluster {} lengths", t + 1),
            ks.iter().map(|k| PER_LINK * k).collect(),
        ));
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            let mut cols: Vec<usize> = ks
                .iter()
                .flat_map(|k| [PER_LINK * k + 1 + a, PER_LINK * k + 4 + a])
                .collect();
            cols.push(TRACK_BASE + PER_TRACK * t + a);
            out.push((
                format!("cluster {} joints and track origin, {axis}", t + 1),
                cols,
            ));
        }
    }
    for t in 0..3 {
        let tb = TRACK_BASE + PER_TRACK * t;
        out.push((format!("track {} direction", t + 1), vec![tb + 3, tb + 4]));
        out.push((format!("track {} scale", t + 1), vec![tb + 5]));
        out.push((format!("track {} encoder zero", t + 1), vec![tb + 6]));
    }
    out.push((
        "tracker translation".to_owned(),
        (FRAME_BASE..FRAME_BASE + 3).collect(),
    ));
    out.push((
        "tracker rotation".to_owned(),
        (FRAME_BASE + 3..NUM_PARAMS).collect(),
    ));
    out
}

pub(super) fn unit_of(j: usize) -> &'static str {
    use crate::calibration::general_params::ParamGroup as G;
    match group(j) {
        G::TrackAngle | G::FrameRotation => "rad",
        G::TrackScale => "1",
        _ => "m",
    }
}

pub(super) fn analyse_group(
    sub: &Subspace,
    sigma: &[f64],
    residual_sigma: f64,
    label: &str,
    cols: &[usize],
) -> Vec<Combination> {
    let g = cols.len();
    let r = sub.rank;
    // M = E_Gᵀ V_r (g × r).
    let m = DMatrix::from_fn(g, r, |i, c| sub.basis[(cols[i], c)]);
    let (u, s) = if r == 0 {
        (DMatrix::identity(g, g), vec![0.0; g])
    } else {
        let svd = (&m * m.transpose()).symmetric_eigen();
        let s: Vec<f64> = svd.eigenvalues.iter().map(|e| e.max(0.0).sqrt()).collect();
        (svd.eigenvectors, s)
    };
    let mut out = Vec::new();
    let estimable: Vec<usize> = (0..g).filter(|&i| s[i] > 1.0 - ANGLE_TOLERANCE).collect();
    // Covariance of the group's scaled parameters projected on V_r: C = M Λ⁻¹ Mᵀ (σ̂² apart).
    let inv_l = DVector::from_fn(r, |c, _| {
        let sv = sub.singular_values[c];
        1.0 / (sv * sv)
    });
    let c_group = DMatrix::from_fn(g, g, |a, b| {
        (0..r)
            .map(|c| m[(a, c)] * m[(b, c)] * inv_l[c])
            .sum::<f64>()
    });
    if !estimable.is_empty() {
        let ue = DMatrix::from_fn(g, estimable.len(), |i, c| u[(i, estimable[c])]);
        let ce = ue.transpose() * &c_group * &ue;
        let eig = ce.symmetric_eigen();
        let mut order: Vec<usize> = (0..estimable.len()).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        for &o in &order {
            let w = &ue * eig.eigenvectors.column(o);
            let var_scaled = eig.eigenvalues[o].max(0.0);
            out.push(combination(
                label,
                Status::Identifiable,
                cols,
                sigma,
                w.as_slice(),
                Some(residual_sigma * var_scaled.sqrt()),
            ));
        }
    }
    let hidden = (0..g).filter(|&i| s[i] <= 1.0 - ANGLE_TOLERANCE).count();
    if hidden > 0 {
        let names: Vec<String> = cols.iter().map(|&j| name(j)).collect();
        out.push(Combination {
            group: label.to_owned(),
            status: Status::NotIdentifiable,
            words: format!(
                "{hidden} of the {g} combinations of {} (gauges and splits below)",
                names.join(", ")
            ),
            params: names,
            coefficients: Vec::new(),
            sigma: None,
            sigma_prior: None,
            unit: unit_of(cols[0]),
        });
    }
    out
}
