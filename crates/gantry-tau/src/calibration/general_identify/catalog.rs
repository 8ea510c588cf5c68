//! The catalogue of structured combinations (gauges and splits) and their status.

use super::groups::unit_of;
use super::report::{Combination, STRUCTURED, Status};
use super::subspace::{ANGLE_TOLERANCE, Subspace};
use crate::calibration::general_params::{
    FRAME_BASE, GeneralParams, NUM_PARAMS, PER_LINK, PER_TRACK, TRACK_BASE, name,
};
use crate::math::Vec3;
use crate::robot::Robot;
use nalgebra::DVector;

/// The structured combinations whose identifiability is reported in words: (words, the change
/// of θ per unit of the combination, physical units).
pub(super) fn catalog(robot: &Robot, params: &GeneralParams) -> Vec<(String, DVector<f64>)> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    let v = params.values();
    let links = robot.links();
    let bases = crate::calibration::general_params::DirectionBasis::of(robot);
    let tcp = robot.plate().tcp;
    let mut out = Vec::new();
    let unit = |a: usize| {
        let mut e = Vec3::zeros();
        e[a] = 1.0;
        e
    };
    let b_of = |k: usize| {
        Vec3::new(
            v[PER_LINK * k + 4],
            v[PER_LINK * k + 5],
            v[PER_LINK * k + 6],
        )
    };
    for k in 0..6 {
        for (a, axis) in AXES.iter().enumerate() {
            let mut c = DVector::zeros(NUM_PARAMS);
            c[PER_LINK * k + 1 + a] = 1.0;
            c[PER_LINK * k + 4 + a] = 1.0;
            out.push((
                format!(
                    "link {} cart and plate joints moved together along {axis} (e{}_{axis} + b{}_{axis}: \
                     a split seen only through a plate rotation)",
                    k + 1,
                    k + 1,
                    k + 1
                ),
                c,
            ));
        }
    }
    for t in 0..3 {
        let tb = TRACK_BASE + PER_TRACK * t;
        for (a, axis) in AXES.iter().enumerate() {
            let mut c = DVector::zeros(NUM_PARAMS);
            c[tb + a] = 1.0;
            for k in (0..6).filter(|&k| links[k].chain == t) {
                c[PER_LINK * k + 1 + a] = -1.0;
            }
            out.push((
                format!(
                    "track {} origin against its cluster's cart joints along {axis} (a gauge)",
                    t + 1
                ),
                c,
            ));
        }
        let (u, _, _) =
            crate::calibration::general_params::direction(bases[t], v[tb + 3], v[tb + 4]);
        let mut c = DVector::zeros(NUM_PARAMS);
        c[tb + 6] = 1.0;
        for a in 0..3 {
            c[tb + a] = -v[tb + 5] * u[a];
        }
        out.push((
            format!(
                "encoder zero z{} against the track {} origin along the track (a gauge)",
                t + 1,
                t + 1
            ),
            c,
        ));
    }
    let plate_rotation_index = out.len();
    for (a, axis) in AXES.iter().enumerate() {
        let w = unit(a);
        let mut c = DVector::zeros(NUM_PARAMS);
        for k in 0..6 {
            let d = w.cross(&(b_of(k) - tcp));
            for i in 0..3 {
                c[PER_LINK * k + 4 + i] = d[i];
            }
        }
        out.push((
            format!(
                "the plate frame's rotation about {axis}: all plate joints turned about the TCP \
                 (a gauge of TCP positions; orientations see it)"
            ),
            c,
        ));
    }
    let frame = params.frame();
    let rf = frame.rotation;
    let phi = Vec3::new(v[FRAME_BASE + 3], v[FRAME_BASE + 4], v[FRAME_BASE + 5]);
    let jl_inv = crate::math::left_jacobian_inv_so3(&phi);
    for (a, axis) in AXES.iter().enumerate() {
        // Translation: every track origin by e_a, the tracker translation by -R_f e_a.
        let mut c = DVector::zeros(NUM_PARAMS);
        for t in 0..3 {
            c[TRACK_BASE + PER_TRACK * t + a] = 1.0;
        }
        let dt = -(rf * unit(a));
        for i in 0..3 {
            c[FRAME_BASE + i] = dt[i];
        }
        out.push((
            format!("the robot frame moved along {axis} against the tracker frame (a gauge)"),
            c,
        ));
        // Rotation by ω = e_a: o, e, u turned by ω (the plate's orientation takes the turn,
        // b stays), R_f by exp(-S(ω)) on the right.
        let w = unit(a);
        let mut c = DVector::zeros(NUM_PARAMS);
        for k in 0..6 {
            let b = PER_LINK * k;
            let de = w.cross(&Vec3::new(v[b + 1], v[b + 2], v[b + 3]));
            for i in 0..3 {
                c[b + 1 + i] = de[i];
            }
        }
        for t in 0..3 {
            let tb = TRACK_BASE + PER_TRACK * t;
            let o = Vec3::new(v[tb], v[tb + 1], v[tb + 2]);
            let d = w.cross(&o);
            for i in 0..3 {
                c[tb + i] = d[i];
            }
            let (u, du_yaw, du_elev) =
                crate::calibration::general_params::direction(bases[t], v[tb + 3], v[tb + 4]);
            let du = w.cross(&u);
            c[tb + 3] = du.dot(&du_yaw) / du_yaw.norm_squared();
            c[tb + 4] = du.dot(&du_elev) / du_elev.norm_squared();
        }
        let dphi = -(jl_inv * (rf * w));
        for i in 0..3 {
            c[FRAME_BASE + 3 + i] = dphi[i];
        }
        out.push((
            format!(
                "the robot frame turned about {axis} against the tracker frame (a gauge of TCP \
                 positions)"
            ),
            c.clone(),
        ));
        // With the plate frame turned along (about the TCP): the gauge of orientations too.
        let plate = &out[plate_rotation_index + a].1;
        let together = &c + plate;
        out.push((
            format!(
                "the robot frame and the plate frame turned together about {axis} (a gauge, also \
                 of orientations)"
            ),
            together,
        ));
    }
    out
}

/// The identifiability of the structured combination `c` (physical units): its scaled unit
/// vector's projection on the identifiable subspace.
pub(super) fn structured(
    sub: &Subspace,
    sigma: &[f64],
    residual_sigma: f64,
    words: String,
    c: &DVector<f64>,
) -> Combination {
    let scaled = DVector::from_fn(NUM_PARAMS, |j, _| c[j] / sigma[j]);
    let norm = scaled.norm();
    let unit_c = &scaled / norm;
    let proj = sub.basis.transpose() * &unit_c;
    let s = proj.norm();
    let status = if s < ANGLE_TOLERANCE {
        Status::NotIdentifiable
    } else if s > 1.0 - ANGLE_TOLERANCE {
        Status::Identifiable
    } else {
        Status::OnlyWithOthers
    };
    let terms: Vec<usize> = (0..NUM_PARAMS).filter(|&j| c[j] != 0.0).collect();
    let var: f64 = (0..sub.rank)
        .map(|i| (proj[i] / sub.singular_values[i]).powi(2))
        .sum();
    let sigma_scaled = residual_sigma * var.sqrt();
    Combination {
        group: STRUCTURED.to_owned(),
        status,
        words,
        params: terms.iter().map(|&j| name(j)).collect(),
        coefficients: terms.iter().map(|&j| c[j]).collect(),
        // The combination per unit of its scaled norm: σ in those units over the norm.
        sigma: (status == Status::Identifiable).then_some(sigma_scaled / norm),
        sigma_prior: (status == Status::Identifiable).then_some(sigma_scaled),
        unit: "1",
    }
}

/// A combination $w^T\theta_{s,G}$ of scaled parameters, written in physical parameters with
/// `sigma_scaled` its σ in scaled units (residual units per prior σ times σ̂).
pub(super) fn combination(
    label: &str,
    status: Status,
    cols: &[usize],
    sigma: &[f64],
    w: &[f64],
    sigma_scaled: Option<f64>,
) -> Combination {
    // Physical coefficients a_j = w_j/σ_j; drop round-off and normalise.
    let mut terms: Vec<(usize, f64)> = cols
        .iter()
        .zip(w)
        .map(|(&j, &wj)| (j, wj / sigma[j]))
        .collect();
    let big = terms.iter().map(|t| t.1.abs()).fold(0.0, f64::max);
    terms.retain(|t| t.1.abs() > 1e-6 * big);
    // Sign: the first term positive.
    let sign = if terms.first().is_some_and(|t| t.1 < 0.0) {
        -1.0
    } else {
        1.0
    };
    let equal = terms.len() > 1
        && terms
            .iter()
            .all(|t| ((t.1 * sign).abs() - big).abs() < 1e-3 * big && t.1 * sign > 0.0);
    // A mean has coefficients 1/n; otherwise the largest coefficient is ±1.
    let kappa = if equal { big * terms.len() as f64 } else { big };
    let coefficients: Vec<f64> = terms.iter().map(|t| t.1 * sign / kappa).collect();
    let params: Vec<String> = terms.iter().map(|t| name(t.0)).collect();
    let words = if params.len() == 1 {
        params[0].clone()
    } else if equal {
        format!("mean of {}", params.join(", "))
    } else {
        let mut s = String::new();
        for (i, (p, a)) in params.iter().zip(&coefficients).enumerate() {
            let unit = (a.abs() - 1.0).abs() < 1e-3;
            let sgn = if *a < 0.0 { "−" } else { "+" };
            if i == 0 {
                if *a < 0.0 {
                    s.push('−');
                }
            } else {
                s.push_str(&format!(" {sgn} "));
            }
            if unit {
                s.push_str(p);
            } else {
                s.push_str(&format!("{:.2}·{p}", a.abs()));
            }
        }
        s
    };
    // σ of Σ a_j θ_j: the scaled combination has σ `sigma_scaled` and equals κ·Σ a_j θ_j (for
    // a unit w). The prior σ of the combination: |a|-weighted prior σ's.
    let unit = terms.first().map_or("m", |t| unit_of(t.0));
    let prior: f64 = terms
        .iter()
        .zip(&coefficients)
        .map(|(t, a)| (a * sigma[t.0]).powi(2))
        .sum::<f64>()
        .sqrt();
    let sigma_phys = sigma_scaled.map(|s| s / kappa);
    Combination {
        group: label.to_owned(),
        status,
        words,
        params,
        coefficients,
        sigma: sigma_phys,
        sigma_prior: sigma_phys.map(|s| s / prior),
        unit,
    }
}
