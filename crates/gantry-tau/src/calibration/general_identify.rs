//! Which combinations of the general model's parameters a campaign identifies, in words.
//!
//! The identification Jacobian scaled by the prior σ's, $J_s = J D$ ($D = \operatorname{diag}\sigma$),
//! has singular values $s_1 \ge \dots$ and right singular vectors $v_i$ (from the eigenvalues of
//! $J_s^TJ_s$); its numerical rank $r$ (singular values above `tolerance`$\cdot s_1$) is the
//! number of identifiable combinations, $V_r = [v_1 \dots v_r]$ spans them. A combination
//! $g = c^T\theta_s$ of the scaled parameters $\theta_s = D^{-1}\theta$ is identifiable
//! (estimable) exactly when $c \in \operatorname{span} V_r$; its standard deviation is then
//! $\hat\sigma \sqrt{c^T V_r \Lambda_r^{-1} V_r^T c}$ with $\Lambda_r = \operatorname{diag}(s_i^2)$.
//!
//! The report goes through natural groups of parameters (the lengths of a cluster, one axis of
//! a cluster's joints with its track origin, a track's direction, scale and zero, the tracker
//! frame): for group $G$ the singular vectors of $E_G^T V_r$ ($E_G$ the group's columns of the
//! identity) with singular value 1 are the group's identifiable combinations, those with 0 the
//! combinations the data cannot see at all (gauges, and the joint splits visible only through a
//! plate rotation); the identifiable ones are then rotated to the principal axes of their
//! covariance, so that "the mean of L4 and L5" (small σ) and "L4 − L5" (large σ) appear as such.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::general_params::{
    FRAME_BASE, GeneralParams, NUM_PARAMS, PER_LINK, PER_TRACK, PriorSigmas, TRACK_BASE, group,
    name,
};
use crate::math::Vec3;
use crate::robot::Robot;

/// The group of the structured combinations (gauges and splits).
pub const STRUCTURED: &str = "gauges and splits";

/// A singular value of $E_G^TV_r$ within this of 1 (or of 0) counts as 1 (or 0).
const ANGLE_TOLERANCE: f64 = 1e-6;

/// The identifiable subspace of a σ-scaled identification Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct Subspace {
    /// Singular values of $J_s$, descending ([`NUM_PARAMS`] or the number of columns).
    pub singular_values: Vec<f64>,
    /// The numerical rank $r$.
    pub rank: usize,
    /// $V_r$: orthonormal basis of the identifiable combinations (columns, scaled parameters).
    pub basis: DMatrix<f64>,
}

impl Subspace {
    /// $s_1/s_r$, the condition number within the identifiable subspace.
    #[must_use]
    pub fn condition_number(&self) -> f64 {
        if self.rank == 0 {
            f64::INFINITY
        } else {
            self.singular_values[0] / self.singular_values[self.rank - 1]
        }
    }
}

/// The singular values (descending) and all right singular vectors (columns, same order) of a
/// Jacobian $J$ from its normal matrix `jtj` $= J^TJ$ (eigenvalues clipped at 0).
///
/// A matrix that is empty, not square or has a non-finite entry identifies nothing: its
/// singular values are all 0 and its basis the identity (nalgebra's eigen-decomposition is not
/// asked to work on it: it panics on an empty matrix and may not return on NaN).
#[must_use]
pub fn eigen_basis(jtj: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = jtj.ncols();
    if n == 0 || jtj.nrows() != n || !crate::math::finite_values(jtj.as_slice()) {
        return (vec![0.0; n], DMatrix::identity(n, n));
    }
    let eig = jtj.clone().symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let singular_values = order
        .iter()
        .map(|&i| eig.eigenvalues[i].max(0.0).sqrt())
        .collect();
    let basis = DMatrix::from_fn(n, n, |i, c| eig.eigenvectors[(i, order[c])]);
    (singular_values, basis)
}

/// The identifiable subspace of a Jacobian given by its normal matrix `jtj` $= J_s^TJ_s$:
/// singular values above `tolerance` times the largest.
#[must_use]
pub fn subspace_of_normal(jtj: &DMatrix<f64>, tolerance: f64) -> Subspace {
    let (singular_values, all) = eigen_basis(jtj);
    subspace_of(singular_values, &all, tolerance)
}

/// The identifiable subspace from the singular values and right singular vectors of
/// [`eigen_basis`]: singular values above `tolerance` times the largest.
#[must_use]
pub fn subspace_of(singular_values: Vec<f64>, all: &DMatrix<f64>, tolerance: f64) -> Subspace {
    let top = singular_values.first().copied().unwrap_or(0.0);
    let rank = singular_values
        .iter()
        .filter(|s| top > 0.0 && **s > tolerance * top)
        .count();
    Subspace {
        singular_values,
        rank,
        basis: all.columns(0, rank).into_owned(),
    }
}

/// Whether a combination is identified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Determined by the data (estimable), with a σ.
    Identifiable,
    /// Invisible in the data: a gauge of the parameterisation or a split the data do not see.
    NotIdentifiable,
    /// Not determined by itself: it changes along an invisible combination that involves
    /// parameters of other groups (e.g. an encoder zero against the track origin).
    OnlyWithOthers,
}

/// One combination of parameters of a group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Combination {
    /// The group, e.g. `cluster 3 lengths`.
    pub group: String,
    /// Identified or not.
    pub status: Status,
    /// The combination in words and symbols, e.g. `mean of L4, L5, L6` or `e4_x + b4_x`.
    pub words: String,
    /// The parameters it combines (names as [`super::general_params::name`]).
    pub params: Vec<String>,
    /// Their coefficients in the physical parameters (the combination is $\sum_j a_j\theta_j$).
    pub coefficients: Vec<f64>,
    /// Its standard deviation from the residual noise (identifiable ones), in `unit`.
    pub sigma: Option<f64>,
    /// Its standard deviation in units of the prior σ (over 0.5: practically not identified).
    pub sigma_prior: Option<f64>,
    /// Unit of the combination: `m`, `rad` or `1`.
    pub unit: &'static str,
}

/// The identifiability of a general-model campaign in words.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralIdentifiability {
    /// Number of parameters.
    pub num_params: usize,
    /// The numerical rank (number of identifiable combinations).
    pub rank: usize,
    /// Singular values of the σ-scaled Jacobian, descending (m per prior σ, residual units).
    pub singular_values: Vec<f64>,
    /// $s_1/s_r$.
    pub condition_number: f64,
    /// The residual σ the σ's are scaled with, m.
    pub residual_sigma_m: f64,
    /// Per group: identifiable combinations (principal axes of their covariance, smallest σ
    /// first) and the combinations the data do not see.
    pub combinations: Vec<Combination>,
}

impl GeneralIdentifiability {
    /// The identifiability of the subspace `sub` of the σ-scaled Jacobian, σ's from the
    /// residual σ `residual_sigma_m`, for `robot`'s cluster layout (and plate TCP) at the
    /// parameters `params` (for the directions of the gauges).
    #[must_use]
    pub fn new(
        sub: &Subspace,
        priors: &PriorSigmas,
        residual_sigma_m: f64,
        robot: &Robot,
        params: &GeneralParams,
    ) -> Self {
        let sigma = priors.per_param();
        let mut combinations = Vec::new();
        for (label, cols) in groups(robot) {
            combinations.extend(analyse_group(sub, &sigma, residual_sigma_m, &label, &cols));
        }
        for (words, c) in catalog(robot, params) {
            combinations.push(structured(sub, &sigma, residual_sigma_m, words, &c));
        }
        Self {
            num_params: sub.singular_values.len(),
            rank: sub.rank,
            singular_values: sub.singular_values.clone(),
            condition_number: sub.condition_number(),
            residual_sigma_m,
            combinations,
        }
    }

    /// The identifiable combinations, in order.
    pub fn identifiable(&self) -> impl Iterator<Item = &Combination> {
        self.combinations
            .iter()
            .filter(|c| c.status == Status::Identifiable)
    }

    /// The report as text: the rank, then per group what is identified (with σ) and what not.
    #[must_use]
    pub fn text(&self) -> String {
        let mut s = format!(
            "identifiable combinations: {} of {} parameters (condition number {:.3e})\n",
            self.rank, self.num_params, self.condition_number
        );
        let mut last = "";
        for c in &self.combinations {
            if c.group != last {
                s.push_str(&format!("  {}:\n", c.group));
                last = &c.group;
            }
            match c.status {
                Status::Identifiable if c.group == STRUCTURED => {
                    s.push_str(&format!(
                        "    identifiable      {}  σ = {:.3} prior σ\n",
                        c.words,
                        c.sigma_prior.unwrap_or(f64::NAN)
                    ));
                }
                Status::OnlyWithOthers if c.group == STRUCTURED => {
                    s.push_str(&format!("    partly            {}\n", c.words));
                }
                Status::Identifiable => {
                    let (v, u) = scaled_unit(c.sigma.unwrap_or(f64::NAN), c.unit);
                    let practically = if c.sigma_prior.is_some_and(|p| p > 0.5) {
                        "  (practically not: σ above half its prior σ)"
                    } else {
                        ""
                    };
                    s.push_str(&format!(
                        "    identifiable      {:<40} σ = {v:.3} {u}{practically}\n",
                        c.words
                    ));
                }
                Status::NotIdentifiable => {
                    s.push_str(&format!("    not identifiable  {}\n", c.words));
                }
                Status::OnlyWithOthers => {
                    s.push_str(&format!(
                        "    only with others  {}  (moves with parameters of other groups)\n",
                        c.words
                    ));
                }
            }
        }
        s
    }
}

/// A value in `unit` as µm, µrad or ppm for the text.
fn scaled_unit(v: f64, unit: &str) -> (f64, &'static str) {
    match unit {
        "m" => (v * 1e6, "µm"),
        "rad" => (v * 1e6, "µrad"),
        _ => (v * 1e6, "ppm"),
    }
}

/// The natural groups of parameters: (label, columns).
fn groups(robot: &Robot) -> Vec<(String, Vec<usize>)> {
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

fn unit_of(j: usize) -> &'static str {
    use super::general_params::ParamGroup as G;
    match group(j) {
        G::TrackAngle | G::FrameRotation => "rad",
        G::TrackScale => "1",
        _ => "m",
    }
}

fn analyse_group(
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

/// The structured combinations whose identifiability is reported in words: (words, the change
/// of θ per unit of the combination, physical units).
fn catalog(robot: &Robot, params: &GeneralParams) -> Vec<(String, DVector<f64>)> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    let v = params.values();
    let links = robot.links();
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
        let (u, _, _) = super::general_params::direction(v[tb + 3], v[tb + 4]);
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
            let (u, du_yaw, du_elev) = super::general_params::direction(v[tb + 3], v[tb + 4]);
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
fn structured(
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
fn combination(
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
