//! Per-chain calibration by closure residuals [Dressler2007, Sec. III-A, eq. (15)].
//!
//! For chain $i$ and pose $k$ the closure residual is
//! $r_{ik} = L_i^2 - |x_k - a_i - c_i q_{ik}|^2$ and the cost is the sum of squares
//! $V_i = \sum_k w_k r_{ik}^2$ (eq. (15) with T5 fixed). Each chain is an independent small
//! problem, solved by Levenberg–Marquardt ([`super::lm`]) with analytic Jacobians:
//! $\partial r/\partial L = 2L$, $\partial r/\partial a = 2\Delta$, $\partial r/\partial c = 2q\Delta$.
//!
//! - Parallel model: parameters $L_i, a_i$ (4 per chain) with one common, given $c$.
//! - Non-parallel model: additionally the direction by two angles $(\theta, \phi)$ relative to the
//!   initial direction and, by default, an explicit scale $s = |c_i|$:
//!   $c_i = s\,(\cos\phi\cos\theta\, e_1 + \cos\phi\sin\theta\, e_2 + \sin\phi\, e_3)$ with
//!   $e_1$ the initial unit direction (7 parameters per chain; 6 with a fixed scale).
//!
//! The initial guess is the nominal model carried into the measurement frame by a rigid
//! registration ([`super::registration`]), so a tracker frame rotated by degrees and offset by
//! metres converges as fast as the identity.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

use super::campaign::CampaignError;
use super::data::Measurement;
use super::identify::analyse;
use super::lm::{LeastSquaresProblem, LmOptions, LmReport, minimize};
use super::registration::{Registration, register, transform_chains};
use super::report::{CalibrationReport, ChainReport, frame_report, yaw_elevation_deg};
use crate::error::ModelError;
use crate::math::Vec3;
use crate::robot::{Chain, ChainModel, TrackLayout};

/// Whether the non-parallel fit estimates the track scale $|c_i|$.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScaleMode {
    /// Direction by two angles plus an explicit scale $s_i = |c_i|$ (default; absorbs encoder
    /// scale errors as Table I's non-unit $c_i$ do).
    #[default]
    Free,
    /// Direction by two angles; the scale stays at the initial (nominal) $|c_i|$.
    Fixed,
}

/// The common direction of the parallel model, resolved by [`parallel_direction`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub enum ParallelDirection {
    /// The mean of the non-parallel fit's $c_i$ (keeps the mean scale), as the paper used the mean
    /// of earlier measured directions (default). Without a non-parallel fit: the mean $c_i$ of
    /// the nominal model carried into the measurement frame by a rigid registration.
    #[default]
    NonparallelMean,
    /// A given $c$ (measurement frame; its norm is the scale).
    Given(Vec3),
}

/// Options of the per-chain calibration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationOptions {
    /// Solver options. Default [`LmOptions::default`].
    pub lm: LmOptions,
    /// Scale of the non-parallel model. Default [`ScaleMode::Free`].
    pub scale: ScaleMode,
    /// Register the nominal model rigidly to the data for the initial guess. Default `true`
    /// (needed when the measurement frame differs from the nominal model's frame).
    pub register: bool,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            lm: LmOptions::default(),
            scale: ScaleMode::Free,
            register: true,
        }
    }
}

/// A calibrated per-chain model with its report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelCalibration {
    /// The calibrated model (measurement frame; strokes and assembly from the nominal; cart and
    /// plate masses from the nominal, link-cluster masses scaled with the calibrated lengths).
    pub model: ChainModel,
    /// The report.
    pub report: CalibrationReport,
}

/// Why a calibration could not be run.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// Not enough measurements for the number of parameters.
    #[error("{got} measurements, at least {needed} needed")]
    TooFewMeasurements {
        /// Minimum.
        needed: usize,
        /// Given.
        got: usize,
    },
    /// A measurement has a non-finite value or a non-positive weight.
    #[error("measurement {} is not finite or has a weight <= 0", .index + 1)]
    InvalidMeasurement {
        /// 0-based index into the measurements (the message counts from 1).
        index: usize,
    },
    /// The fitted parameters do not form a valid model (e.g. a negative length after a
    /// diverged fit).
    #[error("the fitted parameters are not a valid model: {0}")]
    Model(#[from] ModelError),
    /// The nominal model cannot be registered to the data (fewer than 3 poses where its forward
    /// kinematics has a solution).
    #[error("cannot register the nominal model to the data")]
    Registration,
    /// The synthetic campaign of an experiment could not be generated.
    #[error("the campaign could not be generated: {0}")]
    Campaign(#[from] CampaignError),
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Parallel {
        c: Vec3,
    },
    Nonparallel {
        basis: [Vec3; 3],
        scale: Option<f64>,
    },
}

/// One chain's closure-residual problem.
struct ChainProblem {
    q: Vec<f64>,
    x: Vec<Vec3>,
    sw: Vec<f64>,
    kind: Kind,
}

impl ChainProblem {
    /// $(L, a, c, \partial c/\partial p_{4..})$.
    fn unpack(&self, p: &DVector<f64>) -> (f64, Vec3, Vec3, [Vec3; 3]) {
        let l = p[0];
        let a = Vec3::new(p[1], p[2], p[3]);
        match self.kind {
            Kind::Parallel { c } => (l, a, c, [Vec3::zeros(); 3]),
            Kind::Nonparallel { basis: e, scale } => {
                let (th, ph) = (p[4], p[5]);
                let s = scale.unwrap_or_else(|| p[6]);
                let (st, ct, sp, cp) = (th.sin(), th.cos(), ph.sin(), ph.cos());
                let u = e[0] * (cp * ct) + e[1] * (cp * st) + e[2] * sp;
                let du_th = (e[1] * ct - e[0] * st) * cp;
                let du_ph = -(e[0] * ct + e[1] * st) * sp + e[2] * cp;
                (l, a, u * s, [du_th * s, du_ph * s, u])
            }
        }
    }
}

impl LeastSquaresProblem for ChainProblem {
    fn num_params(&self) -> usize {
        match self.kind {
            Kind::Parallel { .. } => 4,
            Kind::Nonparallel { scale: Some(_), .. } => 6,
            Kind::Nonparallel { scale: None, .. } => 7,
        }
    }
    fn num_residuals(&self) -> usize {
        self.q.len()
    }
    fn residuals(&self, p: &DVector<f64>, r: &mut DVector<f64>) -> bool {
        let (l, a, c, _) = self.unpack(p);
        for k in 0..self.q.len() {
            let d = self.x[k] - a - c * self.q[k];
            r[k] = self.sw[k] * (l * l - d.norm_squared());
        }
        true
    }
    fn jacobian(&self, p: &DVector<f64>, j: &mut DMatrix<f64>) -> bool {
        let (l, a, c, dc) = self.unpack(p);
        let n = self.num_params();
        for k in 0..self.q.len() {
            let w = self.sw[k];
            let d = self.x[k] - a - c * self.q[k];
            j[(k, 0)] = w * 2.0 * l;
            for m in 0..3 {
                j[(k, 1 + m)] = w * 2.0 * d[m];
            }
            for m in 4..n {
                j[(k, m)] = w * 2.0 * self.q[k] * d.dot(&dc[m - 4]);
            }
        }
        true
    }
}

fn param_names(n: usize) -> Vec<String> {
    ["L", "a_x", "a_y", "a_z", "theta", "phi", "scale"][..n]
        .iter()
        .map(|s| (*s).to_owned())
        .collect()
}

/// Orthonormal basis with `e[0]` along `u`.
fn basis(u: &Vec3) -> [Vec3; 3] {
    let e0 = u.normalize();
    let helper = if e0.z.abs() < 0.9 {
        Vec3::z()
    } else {
        Vec3::x()
    };
    let e2 = e0.cross(&helper).cross(&e0).normalize();
    let e1 = e2.cross(&e0);
    [e0, e1, e2]
}

/// Checks the measurements and returns the square roots of the weights normalised to mean 1.
pub(crate) fn sqrt_weights(
    data: &[Measurement],
    needed: usize,
) -> Result<Vec<f64>, CalibrationError> {
    if data.len() < needed {
        return Err(CalibrationError::TooFewMeasurements {
            needed,
            got: data.len(),
        });
    }
    for (index, m) in data.iter().enumerate() {
        let finite = m.q.iter().chain(m.tcp.iter()).all(|v| v.is_finite());
        if !(finite && m.weight.is_finite() && m.weight > 0.0) {
            return Err(CalibrationError::InvalidMeasurement { index });
        }
    }
    let mean = data.iter().map(|m| m.weight).sum::<f64>() / data.len() as f64;
    Ok(data.iter().map(|m| (m.weight / mean).sqrt()).collect())
}

struct Fitted {
    chains: [Chain; 3],
    reports: Vec<ChainReport>,
}

fn fit(
    data: &[Measurement],
    start: &[Chain; 3],
    kind_of: impl Fn(&Chain) -> Kind,
    lm: &LmOptions,
) -> Result<Fitted, CalibrationError> {
    let sw = sqrt_weights(data, 8)?;
    let mut chains = *start;
    let mut reports = Vec::with_capacity(3);
    for i in 0..3 {
        let ch = &start[i];
        let problem = ChainProblem {
            q: data.iter().map(|m| m.q[i]).collect(),
            x: data.iter().map(|m| m.tcp).collect(),
            sw: sw.clone(),
            kind: kind_of(ch),
        };
        let n = problem.num_params();
        let mut p0 = vec![ch.length, ch.offset.x, ch.offset.y, ch.offset.z];
        if n > 4 {
            p0.extend([0.0, 0.0]);
        }
        if n > 6 {
            p0.push(ch.c.norm());
        }
        let rep: LmReport = minimize(&problem, &p0, lm);
        let p = DVector::from_vec(rep.params.clone());
        let (l, a, c, _) = problem.unpack(&p);
        let mut j = DMatrix::zeros(problem.num_residuals(), n);
        problem.jacobian(&p, &mut j);
        let identifiability = analyse(&j, rep.cost, param_names(n));
        let nres = problem.num_residuals() as f64;
        let rms = (rep.cost / nres).sqrt();
        let (yaw, el) = yaw_elevation_deg(&c);
        chains[i] = Chain {
            length: l,
            offset: a,
            c,
            stroke: ch.stroke,
        };
        reports.push(ChainReport {
            chain: i + 1,
            length: l,
            offset: a.into(),
            c: c.into(),
            unit: c.normalize().into(),
            scale: c.norm(),
            yaw_deg: yaw,
            elevation_deg: el,
            cost: rep.cost,
            rms_closure: rms,
            rms_length: rms / (2.0 * l.abs().max(f64::MIN_POSITIVE)),
            iterations: rep.iterations,
            termination: rep.termination,
            identifiability,
        });
    }
    Ok(Fitted { chains, reports })
}

fn start_chains(
    data: &[Measurement],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> (Option<Registration>, [Chain; 3]) {
    let reg = if options.register {
        register(data, nominal)
    } else {
        None
    };
    let chains = reg
        .as_ref()
        .map_or(*nominal.chains(), |r| transform_chains(nominal, r));
    (reg, chains)
}

fn finish(
    layout: TrackLayout,
    parameterisation: String,
    data: &[Measurement],
    nominal: &ChainModel,
    registration: Option<Registration>,
    fitted: Fitted,
) -> Result<ModelCalibration, CalibrationError> {
    // Link masses follow the calibrated lengths at the nominal mass per metre, as in
    // [Dressler2007, Sec. III-B] ("the same density and diameter ... different link lengths").
    let mut masses = *nominal.masses();
    for i in 0..3 {
        masses.cluster[i] *= fitted.chains[i].length / nominal.chains()[i].length;
    }
    let model = ChainModel::new(
        layout,
        fitted.chains,
        masses,
        nominal.gravity(),
        nominal.assembly(),
    )?;
    let frame = frame_report(&model, nominal);
    Ok(ModelCalibration {
        report: CalibrationReport {
            layout,
            parameterisation,
            measurements: data.len(),
            registration,
            chains: fitted.reports,
            frame,
        },
        model,
    })
}

/// Calibrates the non-parallel model [Dressler2007, eq. (3)] per chain by closure residuals.
///
/// `nominal` (e.g. [`ChainModel::nonparallel`] of the nominal robot, robot frame) supplies the
/// initial guess, strokes, masses and assembly mode. The result is in the measurement frame.
/// A fit that does not converge is reported in [`ChainReport::termination`].
///
/// # Errors
/// [`CalibrationError::TooFewMeasurements`] (fewer than 8),
/// [`CalibrationError::InvalidMeasurement`], [`CalibrationError::Model`] when the fitted values
/// are not a valid model.
pub fn calibrate_nonparallel(
    data: &[Measurement],
    nominal: &ChainModel,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    let (reg, start) = start_chains(data, nominal, options);
    let fitted = fit(
        data,
        &start,
        |ch| Kind::Nonparallel {
            basis: basis(&ch.c),
            scale: match options.scale {
                ScaleMode::Free => None,
                ScaleMode::Fixed => Some(ch.c.norm()),
            },
        },
        &options.lm,
    )?;
    let words = match options.scale {
        ScaleMode::Free => {
            "per chain L, a, direction by two angles, explicit scale |c|; c = scale·unit"
        }
        ScaleMode::Fixed => {
            "per chain L, a, direction by two angles, scale fixed at the nominal |c|"
        }
    };
    finish(
        TrackLayout::Nonparallel,
        words.to_owned(),
        data,
        nominal,
        reg,
        fitted,
    )
}

/// Calibrates the parallel model [Dressler2007, eqs. (1)–(2)]: per chain $L_i, a_i$ with the
/// common track vector `c` (measurement frame; its norm is the track scale).
///
/// # Errors
/// As [`calibrate_nonparallel`].
pub fn calibrate_parallel(
    data: &[Measurement],
    nominal: &ChainModel,
    c: Vec3,
    options: &CalibrationOptions,
) -> Result<ModelCalibration, CalibrationError> {
    if !(c.iter().all(|v| v.is_finite()) && c.norm() > 1e-9) {
        return Err(ModelError::Invalid {
            field: "parallel direction".into(),
            reason: "must be finite and non-zero".into(),
        }
        .into());
    }
    let (reg, mut start) = start_chains(data, nominal, options);
    for ch in &mut start {
        ch.c = c;
    }
    let fitted = fit(data, &start, |_| Kind::Parallel { c }, &options.lm)?;
    let words = format!(
        "per chain L, a; common c = ({:.6}, {:.6}, {:.6}) given",
        c.x, c.y, c.z
    );
    finish(TrackLayout::Parallel, words, data, nominal, reg, fitted)
}

/// The common track vector $c$ of the parallel model (measurement frame) chosen by `direction`:
/// the given $c$, or the mean $\frac13 \sum_i c_i$ of `nonparallel` (the non-parallel fit on
/// `data`), or — without one — of `nominal` carried into the frame of `data` by a rigid
/// registration ([`register`]).
///
/// # Errors
/// [`CalibrationError::Registration`] when the registration is needed and fails.
pub fn parallel_direction(
    direction: ParallelDirection,
    data: &[Measurement],
    nominal: &ChainModel,
    nonparallel: Option<&ChainModel>,
) -> Result<Vec3, CalibrationError> {
    let mean = |chains: &[Chain; 3]| chains.iter().map(|c| c.c).sum::<Vec3>() / 3.0;
    match (direction, nonparallel) {
        (ParallelDirection::Given(c), _) => Ok(c),
        (ParallelDirection::NonparallelMean, Some(np)) => Ok(mean(np.chains())),
        (ParallelDirection::NonparallelMean, None) => {
            let reg = register(data, nominal).ok_or(CalibrationError::Registration)?;
            Ok(mean(&transform_chains(nominal, &reg)))
        }
    }
}

/// Calibrates both models: first the non-parallel, then the parallel with the common direction
/// [`parallel_direction`] of `direction` and the non-parallel fit. Returns
/// `(nonparallel, parallel)`.
///
/// # Errors
/// As [`calibrate_nonparallel`].
pub fn calibrate_both(
    data: &[Measurement],
    nominal: &ChainModel,
    direction: ParallelDirection,
    options: &CalibrationOptions,
) -> Result<(ModelCalibration, ModelCalibration), CalibrationError> {
    let np = calibrate_nonparallel(data, nominal, options)?;
    let c = parallel_direction(direction, data, nominal, Some(&np.model))?;
    let p = calibrate_parallel(data, nominal, c, options)?;
    Ok((np, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of the residuals against the analytic Jacobian.
    fn check(problem: &ChainProblem, p: &[f64]) {
        let p = DVector::from_column_slice(p);
        let (m, n) = (problem.num_residuals(), problem.num_params());
        let mut j = DMatrix::zeros(m, n);
        assert!(problem.jacobian(&p, &mut j));
        let (mut rp, mut rm) = (DVector::zeros(m), DVector::zeros(m));
        for c in 0..n {
            let h = 1e-6;
            let mut pp = p.clone();
            pp[c] += h;
            problem.residuals(&pp, &mut rp);
            pp[c] -= 2.0 * h;
            problem.residuals(&pp, &mut rm);
            for k in 0..m {
                let fd = (rp[k] - rm[k]) / (2.0 * h);
                // Central differences: O(h²) ≈ 1e-12 relative, plus round-off ~1e-16/h.
                assert!(
                    (fd - j[(k, c)]).abs() < 1e-7 * (1.0 + fd.abs()),
                    "col {c}: {fd} vs {}",
                    j[(k, c)]
                );
            }
        }
    }

    fn problem(kind: Kind) -> ChainProblem {
        ChainProblem {
            q: vec![0.3, 1.1, -0.4, 2.0],
            x: vec![
                Vec3::new(0.2, 2.1, -0.5),
                Vec3::new(1.3, 2.5, -0.9),
                Vec3::new(0.7, 2.3, -0.6),
                Vec3::new(1.0, 2.0, -0.8),
            ],
            sw: vec![1.0, 0.7, 1.3, 0.9],
            kind,
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let e = basis(&Vec3::new(0.99, -0.03, 0.01));
        check(
            &problem(Kind::Nonparallel {
                basis: e,
                scale: None,
            }),
            &[2.06, -1.8, 3.7, 0.1, 0.02, -0.01, 1.0002],
        );
        check(
            &problem(Kind::Nonparallel {
                basis: e,
                scale: Some(0.9998),
            }),
            &[2.06, -1.8, 3.7, 0.1, -0.03, 0.02],
        );
        check(
            &problem(Kind::Parallel {
                c: Vec3::new(1.0, 0.01, 0.0),
            }),
            &[2.06, -1.8, 3.7, 0.1],
        );
    }
}
