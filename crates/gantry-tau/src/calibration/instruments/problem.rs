//! The least-squares problem of an instrument calibration: whitened residuals of every
//! measurement equation (tracker points and orientations, ballbar distances, probe contacts),
//! the prior rows of the robot's parameters, and their analytic Jacobian.

use std::sync::{Mutex, PoisonError};

use nalgebra::{DMatrix, DVector};

use super::error::InstrumentError;
use super::gauges::robot_information;
use super::nuisance::Layout;
use super::session::InstrumentData;
use crate::calibration::general_jacobian::{FactoredJacobian, GeneralModel, predict_factored};
use crate::calibration::general_params::{FRAME_BASE, GeneralParams, NUM_PARAMS};
use crate::calibration::lm::LeastSquaresProblem;
use crate::kinematics::Workspace;
use crate::math::{Mat3, Vec3, exp_so3, left_jacobian_inv_so3, log_so3};
use crate::robot::Robot;

/// Which session a failing sample belongs to, and its index there.
pub(super) type SampleFailure = (&'static str, usize, String);

/// The problem.
pub(super) struct Problem<'a> {
    pub data: &'a InstrumentData,
    pub template: &'a Robot,
    /// The prior's centre $\theta_0$.
    pub theta0: Vec<f64>,
    /// $1/\sigma_j$ of the prior rows.
    pub prior_w: Vec<f64>,
    /// `false`: the tracker frame's columns are held (no tracker data).
    pub frame_free: bool,
    /// Per tracker pose the weights of its three position rows, 1/m.
    pub tracker_w: Vec<Vec3>,
    /// Per tracker pose the weight of its orientation rows (1/rad), 0 without.
    pub orientation_w: Vec<f64>,
    pub layout: Layout,
    /// Per sample (tracker, then ballbar, then probe) the forward kinematics' warm start.
    pub workspaces: Vec<Mutex<Workspace>>,
}

impl Problem<'_> {
    /// Rows of the measurement equations (without the prior rows).
    pub(super) fn measurement_rows(&self) -> usize {
        3 * self.tracker_w.len()
            + 3 * self.orientation_w.iter().filter(|w| **w > 0.0).count()
            + self.data.ballbar.as_ref().map_or(0, |b| b.samples.len())
            + self.data.probe.as_ref().map_or(0, |p| p.contacts.len())
    }

    /// The model of the robot part of `p`.
    pub(super) fn model(&self, p: &[f64]) -> Option<GeneralModel> {
        let params = GeneralParams::from_values(p[..NUM_PARAMS].to_vec())?;
        GeneralModel::new(params, self.template).ok()
    }

    fn workspace(&self, i: usize) -> std::sync::MutexGuard<'_, Workspace> {
        self.workspaces[i]
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// Fills the residuals `r` and, with `jac`, the Jacobian (zeroed here) at `p`.
    ///
    /// # Errors
    /// The sample at which the model cannot be evaluated.
    pub(super) fn evaluate(
        &self,
        p: &[f64],
        r: &mut DVector<f64>,
        mut jac: Option<&mut DMatrix<f64>>,
    ) -> Result<(), SampleFailure> {
        let model = self.model(p).ok_or((
            "robot",
            0,
            "the parameters do not form a valid robot".to_owned(),
        ))?;
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        let mut scratch = DMatrix::zeros(3, NUM_PARAMS);
        let mut row = 0;
        let mut sample = 0;
        let predict = |sample: usize, q: &Vec3, what: &'static str, index: usize| {
            let mut ws = self.workspace(sample);
            predict_factored(&model, q, &mut ws).map_err(|e| (what, index, e.to_string()))
        };
        for (k, m) in self.data.tracker.iter().enumerate() {
            let (y, rotation, f) = predict(sample, &m.q, "tracker", k)?;
            sample += 1;
            let w = self.tracker_w[k];
            let e = (y - m.tcp).component_mul(&w);
            r.fixed_rows_mut::<3>(row).copy_from(&e);
            if let Some(j) = jac.as_deref_mut() {
                f.write_rows(&Mat3::from_diagonal(&w), false, j, row);
            }
            row += 3;
            let wo = self.orientation_w[k];
            if let (true, Some(or)) = (wo > 0.0, m.orientation) {
                let e = log_so3(&(rotation * exp_so3(&or).inverse()));
                r.fixed_rows_mut::<3>(row).copy_from(&(e * wo));
                if let Some(j) = jac.as_deref_mut() {
                    f.write_rows(&(left_jacobian_inv_so3(&e) * wo), true, j, row);
                }
                row += 3;
            }
        }
        if let Some(b) = &self.data.ballbar {
            let rho = self.layout.rho.map_or(b.length_m, |i| p[i]);
            let w = 1.0 / b.sigma_m;
            for (i, s) in b.samples.iter().enumerate() {
                let (y, _, f) = predict(sample, &s.q, "ballbar", i)?;
                sample += 1;
                let ci = self.layout.pivots + 3 * s.placement;
                let c = Vec3::new(p[ci], p[ci + 1], p[ci + 2]);
                let d = y - c;
                let dist = d.norm();
                let n = d / dist;
                r[row] = w * (dist - rho - s.deviation_m);
                if let Some(j) = jac.as_deref_mut() {
                    write_scalar_row(&f, &n, w, &mut scratch, j, row);
                    for a in 0..3 {
                        j[(row, ci + a)] = -w * n[a];
                    }
                    if let Some(ri) = self.layout.rho {
                        j[(row, ri)] = -w;
                    }
                }
                row += 1;
            }
        }
        if let Some(s) = &self.data.probe {
            let w = 1.0 / s.sigma_m;
            for (i, c) in s.contacts.iter().enumerate() {
                let (y, _, f) = predict(sample, &c.q, "probe", i)?;
                sample += 1;
                let plate = &self.layout.plates[c.plate];
                let (n, dn_a, dn_b) = plate.normal(p[plate.tilt], p[plate.tilt + 1]);
                let (di, h) = plate.delta[c.placement];
                r[row] = w * (n.dot(&y) - p[di] - h);
                if let Some(j) = jac.as_deref_mut() {
                    write_scalar_row(&f, &n, w, &mut scratch, j, row);
                    j[(row, plate.tilt)] = w * dn_a.dot(&y);
                    j[(row, plate.tilt + 1)] = w * dn_b.dot(&y);
                    j[(row, di)] = -w;
                }
                row += 1;
            }
        }
        if let Some(j) = jac.as_deref_mut()
            && !self.frame_free
        {
            j.view_mut((0, FRAME_BASE), (row, 6)).fill(0.0);
        }
        for c in 0..NUM_PARAMS {
            r[row + c] = self.prior_w[c] * (p[c] - self.theta0[c]);
            if let Some(j) = jac.as_deref_mut() {
                j[(row + c, c)] = self.prior_w[c];
            }
        }
        Ok(())
    }
}

impl Problem<'_> {
    /// The robot parameters the identifiability analyses: all 69 with a tracker frame in the
    /// fit, else the 63 without the frame.
    pub(super) fn robot_columns(&self) -> usize {
        if self.frame_free {
            NUM_PARAMS
        } else {
            FRAME_BASE
        }
    }

    /// The whitened residuals at `p` and the information about the robot's parameters
    /// ([`Problem::robot_columns`]) of the measurement rows there, the nuisance eliminated
    /// ([`super::gauges::robot_information`]; raw units).
    ///
    /// # Errors
    /// [`InstrumentError::Kinematics`] at a sample without kinematics,
    /// [`InstrumentError::NonFinite`] for a non-finite Jacobian.
    pub(super) fn information(
        &self,
        p: &[f64],
    ) -> Result<(DVector<f64>, DMatrix<f64>), InstrumentError> {
        let rows = self.measurement_rows();
        let mut r = DVector::zeros(rows + NUM_PARAMS);
        let mut j = DMatrix::zeros(rows + NUM_PARAMS, self.layout.total);
        self.evaluate(p, &mut r, Some(&mut j))
            .map_err(|(instrument, index, reason)| InstrumentError::Kinematics {
                instrument,
                index,
                reason,
            })?;
        if !crate::math::finite_values(j.as_slice()) {
            return Err(InstrumentError::NonFinite);
        }
        let robot = self.robot_columns();
        let mut cols: Vec<usize> = (0..robot).collect();
        cols.extend(NUM_PARAMS..self.layout.total);
        let js = j.rows(0, rows).select_columns(&cols);
        Ok((r, robot_information(&(js.transpose() * &js), robot)))
    }
}

/// $D S D$ with $D = \operatorname{diag}(\sigma)$: the information `s` about the first
/// `s.ncols()` parameters in units of their prior σ's.
pub(super) fn scaled_information(s: &DMatrix<f64>, sigma: &[f64]) -> DMatrix<f64> {
    let n = s.ncols();
    DMatrix::from_fn(n, n, |a, b| sigma[a] * s[(a, b)] * sigma[b])
}

/// Writes row `row` of `j`: the robot columns of the scalar equation $w\,n\cdot y$, from the
/// factored Jacobian `f` of $y$ (`scratch` a 3×[`NUM_PARAMS`] work matrix).
fn write_scalar_row(
    f: &FactoredJacobian,
    n: &Vec3,
    w: f64,
    scratch: &mut DMatrix<f64>,
    j: &mut DMatrix<f64>,
    row: usize,
) {
    let mut t = Mat3::zeros();
    t.row_mut(0).copy_from(&(n.transpose() * w));
    scratch.fill(0.0);
    f.write_rows(&t, false, scratch, 0);
    j.view_mut((row, 0), (1, NUM_PARAMS))
        .copy_from(&scratch.row(0));
}

impl LeastSquaresProblem for Problem<'_> {
    fn num_params(&self) -> usize {
        self.layout.total
    }
    fn num_residuals(&self) -> usize {
        self.measurement_rows() + NUM_PARAMS
    }
    fn residuals(&self, p: &DVector<f64>, r: &mut DVector<f64>) -> bool {
        self.evaluate(p.as_slice(), r, None).is_ok() && r.iter().all(|v| v.is_finite())
    }
    fn jacobian(&self, p: &DVector<f64>, j: &mut DMatrix<f64>) -> bool {
        let mut r = DVector::zeros(self.num_residuals());
        self.evaluate(p.as_slice(), &mut r, Some(j)).is_ok() && j.iter().all(|v| v.is_finite())
    }
}
