//! The joint fit of the general model's 69 parameters and the track maps.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::adequacy_test::{Adequacy, adequacy, general_adequacy};
use super::gauge::{GaugeFree, track_bases};
use super::options::{MapSelection, TrackMapOptions};
use super::roughness::RoughnessProblem;
use crate::calibration::data::Measurement;
use crate::calibration::general_fit::{
    GeneralCalibration, GeneralCalibrationError, GeneralFitMode, GeneralOptions, calibrate_general,
};
use crate::calibration::general_jacobian::{GeneralModel, PoseBlock, predict};
use crate::calibration::general_params::{GeneralParams, NUM_PARAMS, PER_TRACK, TRACK_BASE};
use crate::calibration::per_chain::CalibrationError;
use crate::calibration::robust::normalised_sqrt_axis_weights;
use crate::kinematics::Workspace;
use crate::math::{Mat3, Vec3, exp_so3, left_jacobian_inv_so3, log_so3};
use crate::robot::track_map::{TrackMapParams, UniformBasis, track_normals};
use crate::robot::{Robot, RobotParams};

/// Maps per track: along, across v, across w.
const COMPONENTS: usize = 3;
/// Maps: per track its components (index `COMPONENTS * t + c`).
const MAPS: usize = 3 * COMPONENTS;
/// Prior σ of a gauge-free map coordinate, m: a weak ridge that keeps the normal matrix
/// regular where a map has no data (it is 10–100× the maps' size).
const RIDGE_SIGMA: f64 = 1e-3;
/// Most Levenberg–Marquardt evaluations of the joint fit.
const MAX_EVALUATIONS: usize = 12;
/// Relative cost decrease below which the joint fit stops: 1e-6 of the cost is 5e-7 of σ̂
/// (the second Gauss–Newton step of a bent-track campaign decreases it by ~1e-7, moving the
/// parameters by ~2 µm, the third by ~1e-10).
const COST_TOLERANCE: f64 = 1e-6;
/// Points of a map's σ band along the data's range.
const BAND_POINTS: usize = 101;

/// One map along its data range with its σ band (robot frame).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapBand {
    /// Track, 1-based.
    pub track: usize,
    /// `along`, `across_v` or `across_w`.
    pub component: &'static str,
    /// What the data determine of the map: its free coordinates less the smoothness prior's
    /// share, $m - \operatorname{tr}(\Sigma_{zz} R_{zz})$ (near `parameters`: the data;
    /// near 0: the prior).
    pub effective_parameters: f64,
    /// Its free coordinates $m$.
    pub parameters: usize,
    /// Cart positions, m.
    #[serde(rename = "q_m")]
    pub q: Vec<f64>,
    /// The map there, m.
    #[serde(rename = "value_m")]
    pub value: Vec<f64>,
    /// Its posterior σ, m.
    #[serde(rename = "sigma_m")]
    pub sigma: Vec<f64>,
}

/// The fitted maps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackMapFit {
    /// Knots per map.
    pub knots: usize,
    /// The roughness prior τ of each map (track by track: along, across v, across w), m.
    pub roughness_m: [f64; MAPS],
    /// Whether τ was chosen by the marginal likelihood (else stated).
    pub roughness_chosen: bool,
    /// The 69 parameters fitted with the maps (in the JSON as the general model's `values`).
    #[serde(skip)]
    pub params: GeneralParams,
    /// The maps, robot frame, as written into the robot file (not in the JSON: the file has
    /// them).
    #[serde(skip)]
    pub maps: Vec<TrackMapParams>,
    /// Free map coordinates (after the gauges).
    pub map_parameters: usize,
    /// Effective number of parameters of the joint fit, $\operatorname{tr}(A^{-1}A_{data})$.
    pub effective_parameters: f64,
    /// Function evaluations of the joint fit.
    pub evaluations: usize,
    /// RMS of the weighted TCP residual norm, m.
    pub rms_tcp_m: f64,
    /// The adequacy test with the maps.
    pub adequacy: Adequacy,
    /// The maps with their σ bands.
    pub bands: Vec<MapBand>,
}

/// The result of [`calibrate_general_with_maps`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MappedCalibration {
    /// The straight-track general calibration (always run first).
    pub straight: GeneralCalibration,
    /// Its adequacy test.
    pub adequacy: Adequacy,
    /// The maps, when they were fitted.
    pub maps: Option<TrackMapFit>,
    /// Why the maps were or were not fitted, in words.
    pub decision: String,
    /// The final robot in the measurement frame (with the maps when fitted).
    #[serde(skip)]
    pub robot: Robot,
}

/// The general calibration with track maps (see the [module documentation](super)): the
/// straight fit, its adequacy test, and, when selected, the joint fit of the 69 parameters and
/// the maps, in prior mode (the straight fit's priors; a subspace mode is fitted with a prior
/// factor of 1 for the joint fit).
///
/// # Errors
/// As [`calibrate_general`]; [`CalibrationError::InvalidOption`] for invalid map options;
/// [`GeneralCalibrationError::Start`] when the model with maps cannot be evaluated at a pose;
/// [`CalibrationError::NonFinite`] when the joint fit diverges.
pub fn calibrate_general_with_maps(
    data: &[Measurement],
    nominal: &Robot,
    options: &GeneralOptions,
    maps: &TrackMapOptions,
) -> Result<MappedCalibration, GeneralCalibrationError> {
    maps.validate()?;
    let straight = calibrate_general(data, nominal, options)?;
    let outliers = &straight.start.report.outliers;
    let used = straight.plate_orientations(&outliers.kept(data, &outliers.outliers));
    let test = general_adequacy(&straight, data, options.position_sigma_m, maps.significance);
    if maps.selection == MapSelection::Auto && test.adequate {
        let decision = format!(
            "no maps: the straight model passes the adequacy test (σ̂/σ = {:.3}, p = {:.3} ≥ {})",
            test.ratio, test.p_value, maps.significance
        );
        return Ok(MappedCalibration {
            robot: straight.robot.clone(),
            straight,
            adequacy: test,
            maps: None,
            decision,
        });
    }
    let decision = if test.adequate {
        "maps fitted as asked (the straight model passes the adequacy test)".to_owned()
    } else {
        format!(
            "maps fitted: the straight model fails the adequacy test (σ̂/σ = {:.2}, p = {:.1e} < {})",
            test.ratio, test.p_value, maps.significance
        )
    };
    let joint = JointProblem::new(&used, nominal, &straight, options, maps);
    let fit = joint.solve()?;
    let name = format!("{}-general-mapped", nominal.params().name);
    let robot = fit.params.frame().transform_robot(
        &fit.params
            .to_robot(&joint.template_with(&fit.maps)?, &name)?,
    )?;
    let after = adequacy(
        &robot,
        &used,
        options.position_sigma_m,
        fit.effective_parameters,
        maps.significance,
    );
    Ok(MappedCalibration {
        robot,
        adequacy: test,
        maps: Some(TrackMapFit {
            knots: maps.knots,
            roughness_m: fit.roughness,
            roughness_chosen: maps.roughness_m.is_none(),
            params: fit.params,
            maps: fit.maps,
            map_parameters: joint.map_parameters(),
            effective_parameters: fit.effective_parameters,
            evaluations: fit.evaluations,
            rms_tcp_m: fit.rms_tcp,
            adequacy: after,
            bands: fit.bands,
        }),
        decision,
        straight,
    })
}

/// The solution of the joint problem.
struct JointSolution {
    roughness: [f64; MAPS],
    params: GeneralParams,
    maps: Vec<TrackMapParams>,
    effective_parameters: f64,
    evaluations: usize,
    rms_tcp: f64,
    bands: Vec<MapBand>,
}

/// The joint least-squares problem in the coordinates $p = (\theta, z)$.
struct JointProblem<'a> {
    data: &'a [Measurement],
    sw: Vec<Vec3>,
    nominal: &'a Robot,
    /// σ_p/σ_o, or 0 without orientation rows.
    orient_w: f64,
    theta_start: Vec<f64>,
    /// Prior centre and weights of θ.
    theta0: Vec<f64>,
    prior_w: Vec<f64>,
    bases: [UniformBasis; 3],
    gauges: [GaugeFree; 3],
    /// The stated σ of a TCP coordinate, m.
    sigma_p: f64,
    /// The stated roughness τ (m), or `None` to choose it.
    roughness: Option<f64>,
    /// Ridge weight $(\sigma_p/\sigma_z)^2$.
    ridge_w: f64,
    /// Per track the eigenvalues of the gauge-free penalty (for its log-determinant).
    penalty_eigen: [Vec<f64>; 3],
}

/// The sums of one chunk of poses: costs, the 69-column normal equations, and the map
/// columns' blocks in B-spline coordinates (θ–β, β–β, $J_\beta^T r$).
struct Part {
    /// Measurement rows (3 per pose, 3 more with an orientation).
    rows: usize,
    cost: f64,
    tcp_cost: f64,
    jtj: DMatrix<f64>,
    jtr: DVector<f64>,
    tb: DMatrix<f64>,
    bb: DMatrix<f64>,
    br: DVector<f64>,
}

impl Part {
    fn clone_empty(&self) -> Self {
        Self {
            rows: 0,
            cost: 0.0,
            tcp_cost: 0.0,
            jtj: DMatrix::zeros(self.jtj.nrows(), self.jtj.ncols()),
            jtr: DVector::zeros(self.jtr.len()),
            tb: DMatrix::zeros(self.tb.nrows(), self.tb.ncols()),
            bb: DMatrix::zeros(self.bb.nrows(), self.bb.ncols()),
            br: DVector::zeros(self.br.len()),
        }
    }
    fn add(&mut self, o: Self) {
        self.rows += o.rows;
        self.cost += o.cost;
        self.tcp_cost += o.tcp_cost;
        self.jtj += o.jtj;
        self.jtr += o.jtr;
        self.tb += o.tb;
        self.bb += o.bb;
        self.br += o.br;
    }
}

/// The normal equations of the measurement rows at one point.
struct Evaluated {
    /// Data rows.
    rows: usize,
    cost: f64,
    tcp_cost: f64,
    /// $J^TJ$ and $J^Tr$ in $(\theta, z)$.
    jtj: DMatrix<f64>,
    jtr: DVector<f64>,
}

impl<'a> JointProblem<'a> {
    fn new(
        data: &'a [Measurement],
        nominal: &'a Robot,
        straight: &GeneralCalibration,
        options: &GeneralOptions,
        maps: &TrackMapOptions,
    ) -> Self {
        let sigma = options.priors.per_param();
        let factor = match options.mode {
            GeneralFitMode::Prior { factor } => factor,
            GeneralFitMode::Subspace => 1.0,
        };
        let q: Vec<Vec3> = data.iter().map(|m| m.q).collect();
        let [b0, b1, b2] = track_bases(&q, maps.knots);
        let bases = [b0.0, b1.0, b2.0];
        let gauges = [b0.1, b1.1, b2.1];
        let penalty_eigen = std::array::from_fn(|t| {
            gauges[t]
                .penalty
                .symmetric_eigenvalues()
                .iter()
                .map(|v| v.max(0.0))
                .collect()
        });
        let sp = options.position_sigma_m;
        Self {
            data,
            sw: normalised_sqrt_axis_weights(data),
            nominal,
            orient_w: if options.orientation {
                sp / options.orientation_sigma_rad
            } else {
                0.0
            },
            theta_start: straight.params.values().to_vec(),
            theta0: straight.start_params.values().to_vec(),
            prior_w: sigma.iter().map(|s| sp / (factor * s)).collect(),
            bases,
            gauges,
            penalty_eigen,
            sigma_p: sp,
            roughness: maps.roughness_m,
            ridge_w: (sp / RIDGE_SIGMA).powi(2),
        }
    }
    /// Free coordinates per map of track `t`.
    fn per_map(&self, t: usize) -> usize {
        self.gauges[t].len()
    }
    fn map_parameters(&self) -> usize {
        (0..3).map(|t| COMPONENTS * self.per_map(t)).sum()
    }
    fn dim(&self) -> usize {
        NUM_PARAMS + self.map_parameters()
    }
    /// Index of the first coordinate of map (`t`, `c`).
    fn offset(&self, t: usize, c: usize) -> usize {
        NUM_PARAMS
            + (0..t).map(|s| COMPONENTS * self.per_map(s)).sum::<usize>()
            + c * self.per_map(t)
    }
    /// The maps' coefficients $\beta = N z$ of the coordinates `p`.
    fn maps_of(&self, p: &DVector<f64>) -> Vec<TrackMapParams> {
        (0..3)
            .map(|t| {
                let coefficients = |c: usize| -> Vec<f64> {
                    let o = self.offset(t, c);
                    let z = p.rows(o, self.per_map(t));
                    (&self.gauges[t].null * z).iter().copied().collect()
                };
                TrackMapParams {
                    q_range: self.bases[t].range(),
                    along_m: coefficients(0),
                    across_v_m: coefficients(1),
                    across_w_m: coefficients(2),
                }
            })
            .collect()
    }
    /// The nominal robot with `maps` on its tracks (the template of the model); a map whose
    /// coefficients left the valid range (a diverged fit) is [`CalibrationError::NonFinite`].
    fn template_with(&self, maps: &[TrackMapParams]) -> Result<Robot, CalibrationError> {
        let mut p: RobotParams = self.nominal.params().clone();
        for (t, m) in p.tracks.iter_mut().zip(maps) {
            t.error_map = Some(m.clone());
        }
        Robot::new(p).map_err(|_| CalibrationError::NonFinite)
    }
    /// The model at `p`.
    fn model(&self, p: &DVector<f64>) -> Result<GeneralModel, GeneralCalibrationError> {
        let theta = GeneralParams::from_values(p.rows(0, NUM_PARAMS).iter().copied().collect())
            .ok_or(CalibrationError::NonFinite)?;
        let template = self.template_with(&self.maps_of(p))?;
        Ok(GeneralModel::new(theta, &template)?)
    }
    /// Index of the first B-spline coefficient of map (`t`, `c`) among all maps'
    /// coefficients.
    fn beta_offset(&self, t: usize, c: usize) -> usize {
        (0..t)
            .map(|s| COMPONENTS * self.bases[s].len())
            .sum::<usize>()
            + c * self.bases[t].len()
    }
    /// The measurement rows' normal equations at `p`. The 69 columns of the rows are stacked
    /// (one matrix product for their normal matrix); the map columns are accumulated in
    /// B-spline coordinates, where a pose touches four coefficients per map, and mapped
    /// through the gauges' $N$ at the end. Chunks of poses run in parallel (rayon).
    fn evaluate(
        &self,
        p: &DVector<f64>,
        ws: &mut [Workspace],
    ) -> Result<Evaluated, GeneralCalibrationError> {
        use rayon::prelude::*;
        let model = self.model(p)?;
        let n_poses = self.data.len();
        let chunks = rayon::current_num_threads().clamp(1, 8).min(n_poses.max(1));
        let size = n_poses.div_ceil(chunks);
        let parts: Vec<Part> = ws
            .par_chunks_mut(size)
            .enumerate()
            .map(|(c, w)| self.evaluate_poses(&model, c * size, w))
            .collect::<Result<_, _>>()?;
        let mut total = parts[0].clone_empty();
        for part in parts {
            total.add(part);
        }
        let n = self.dim();
        let mut jtj = DMatrix::zeros(n, n);
        let mut jtr = DVector::zeros(n);
        jtj.view_mut((0, 0), (NUM_PARAMS, NUM_PARAMS))
            .copy_from(&total.jtj);
        jtr.rows_mut(0, NUM_PARAMS).copy_from(&total.jtr);
        let (tb, bb, br) = (&total.tb, &total.bb, &total.br);
        for t in 0..3 {
            let (nt, mt) = (self.bases[t].len(), self.per_map(t));
            let null = &self.gauges[t].null;
            for c in 0..COMPONENTS {
                let (bo, zo) = (self.beta_offset(t, c), self.offset(t, c));
                let cross = tb.columns(bo, nt) * null;
                jtj.view_mut((0, zo), (NUM_PARAMS, mt)).copy_from(&cross);
                jtj.view_mut((zo, 0), (mt, NUM_PARAMS))
                    .copy_from(&cross.transpose());
                jtr.rows_mut(zo, mt)
                    .copy_from(&(null.transpose() * br.rows(bo, nt)));
                for t2 in 0..3 {
                    let (n2, m2) = (self.bases[t2].len(), self.per_map(t2));
                    let null2 = &self.gauges[t2].null;
                    for c2 in 0..COMPONENTS {
                        let (bo2, zo2) = (self.beta_offset(t2, c2), self.offset(t2, c2));
                        let block = null.transpose() * bb.view((bo, bo2), (nt, n2)) * null2;
                        jtj.view_mut((zo, zo2), (mt, m2)).copy_from(&block);
                    }
                }
            }
        }
        if !(total.cost.is_finite() && crate::math::finite_values(jtj.as_slice())) {
            return Err(CalibrationError::NonFinite.into());
        }
        Ok(Evaluated {
            rows: total.rows,
            cost: total.cost,
            tcp_cost: total.tcp_cost,
            jtj,
            jtr,
        })
    }
    /// The sums of the poses `start..start + ws.len()` (one workspace each).
    fn evaluate_poses(
        &self,
        model: &GeneralModel,
        start: usize,
        ws: &mut [Workspace],
    ) -> Result<Part, GeneralCalibrationError> {
        let robot = model.robot();
        let nbeta: usize = self.bases.iter().map(|b| COMPONENTS * b.len()).sum();
        let data = &self.data[start..start + ws.len()];
        let rows: usize = data
            .iter()
            .map(|m| {
                if self.orient_w > 0.0 && m.orientation.is_some() {
                    6
                } else {
                    3
                }
            })
            .sum();
        let mut j69 = DMatrix::<f64>::zeros(rows, NUM_PARAMS);
        let mut r_all = DVector::<f64>::zeros(rows);
        let mut part = Part {
            rows,
            cost: 0.0,
            tcp_cost: 0.0,
            jtj: DMatrix::zeros(0, 0),
            jtr: DVector::zeros(0),
            tb: DMatrix::zeros(NUM_PARAMS, nbeta),
            bb: DMatrix::zeros(nbeta, nbeta),
            br: DVector::zeros(nbeta),
        };
        // Per track and component the direction of the map's displacement (robot frame).
        let dirs: [[Vec3; 3]; 3] = std::array::from_fn(|t| {
            let u = robot.tracks()[t].unit;
            let (v, w) = track_normals(&u);
            [u, v, w]
        });
        let mut row = 0;
        for (i, (m, w)) in data.iter().zip(ws.iter_mut()).enumerate() {
            let pred = predict(model, &m.q, w).map_err(|e| GeneralCalibrationError::Start {
                index: start + i,
                reason: e.to_string(),
            })?;
            let spans: [(usize, [f64; 4]); 3] =
                std::array::from_fn(|t| self.bases[t].weights(m.q[t]));
            let s = self.sw[start + i];
            let mut blocks: Vec<(Vec3, PoseBlock)> = vec![(
                (pred.tcp - m.tcp).component_mul(&s),
                Mat3::from_diagonal(&s) * pred.d_tcp,
            )];
            if let (true, Some(or)) = (self.orient_w > 0.0, m.orientation) {
                let w = (s.norm_squared() / 3.0).sqrt() * self.orient_w;
                let e = log_so3(&(pred.rotation * exp_so3(&or).inverse()));
                blocks.push((e * w, left_jacobian_inv_so3(&e) * w * pred.d_rotation));
            }
            for (bi, (r, j)) in blocks.iter().enumerate() {
                let c = r.norm_squared();
                part.cost += c;
                if bi == 0 {
                    part.tcp_cost += c;
                }
                j69.view_mut((row, 0), (3, NUM_PARAMS)).copy_from(j);
                r_all.rows_mut(row, 3).copy_from(r);
                row += 3;
                self.accumulate_maps(
                    j,
                    r,
                    &dirs,
                    &spans,
                    &mut part.tb,
                    &mut part.bb,
                    &mut part.br,
                );
            }
        }
        let jt = j69.transpose();
        part.jtj = &jt * &j69;
        part.jtr = &jt * &r_all;
        Ok(part)
    }
    /// Adds the map columns of one 3-row block (the 69 columns `j`, residual `r`) to the
    /// θ–β block `tb`, the β–β block `bb` and $J_\beta^T r$ `br`: the column of coefficient
    /// $j$ of map (t, c) is $(\partial y/\partial o_t\, d_{t,c})\, w_j(q_t)$.
    #[allow(clippy::too_many_arguments)]
    fn accumulate_maps(
        &self,
        j: &PoseBlock,
        r: &Vec3,
        dirs: &[[Vec3; 3]; 3],
        spans: &[(usize, [f64; 4]); 3],
        tb: &mut DMatrix<f64>,
        bb: &mut DMatrix<f64>,
        br: &mut DVector<f64>,
    ) {
        // Per map (t, c): g = ∂y/∂o_t d_{t,c}, f = Jᵀ g (69), its first coefficient and weights.
        let js = j.as_slice();
        let mut g = [Vec3::zeros(); MAPS];
        let mut f = [[0.0; NUM_PARAMS]; MAPS];
        let mut first = [0usize; MAPS];
        let mut weights = [[0.0; 4]; MAPS];
        for t in 0..3 {
            let jo = j.fixed_columns::<3>(TRACK_BASE + PER_TRACK * t);
            for (c, d) in dirs[t].iter().enumerate() {
                let x = COMPONENTS * t + c;
                g[x] = jo * d;
                for (a, o) in f[x].iter_mut().enumerate() {
                    *o = js[3 * a] * g[x].x + js[3 * a + 1] * g[x].y + js[3 * a + 2] * g[x].z;
                }
                first[x] = self.beta_offset(t, c) + spans[t].0;
                weights[x] = spans[t].1;
            }
        }
        let tbs = tb.as_mut_slice();
        for x in 0..MAPS {
            let gr = g[x].dot(r);
            for (i, w) in weights[x].iter().enumerate() {
                let col = first[x] + i;
                br[col] += gr * w;
                let out = &mut tbs[col * NUM_PARAMS..(col + 1) * NUM_PARAMS];
                for (o, fa) in out.iter_mut().zip(&f[x]) {
                    *o += fa * w;
                }
            }
        }
        let nbeta = bb.nrows();
        let bbs = bb.as_mut_slice();
        for x in 0..MAPS {
            for y in 0..MAPS {
                let gg = g[x].dot(&g[y]);
                for (i, wx) in weights[x].iter().enumerate() {
                    let column = &mut bbs[(first[x] + i) * nbeta..];
                    let s = gg * wx;
                    for (k, wy) in weights[y].iter().enumerate() {
                        column[first[y] + k] += s * wy;
                    }
                }
            }
        }
    }
    /// The regularisation (θ prior, map penalty and ridge) as a matrix and the cost and
    /// gradient at `p`.
    fn regularisation(
        &self,
        p: &DVector<f64>,
        penalty_w: &[f64; MAPS],
    ) -> (DMatrix<f64>, DVector<f64>, f64) {
        let n = self.dim();
        let mut a = DMatrix::zeros(n, n);
        let mut g = DVector::zeros(n);
        let mut cost = 0.0;
        for c in 0..NUM_PARAMS {
            let w2 = self.prior_w[c] * self.prior_w[c];
            let d = p[c] - self.theta0[c];
            a[(c, c)] = w2;
            g[c] = w2 * d;
            cost += w2 * d * d;
        }
        for t in 0..3 {
            let m = self.per_map(t);
            for c in 0..COMPONENTS {
                let pw = penalty_w[COMPONENTS * t + c];
                let pen = &self.gauges[t].penalty * pw + DMatrix::identity(m, m) * self.ridge_w;
                let o = self.offset(t, c);
                let z = p.rows(o, m).into_owned();
                let pz = &pen * &z;
                a.view_mut((o, o), (m, m)).copy_from(&pen);
                g.rows_mut(o, m).copy_from(&pz);
                cost += z.dot(&pz);
            }
        }
        (a, g, cost)
    }
    /// The roughness τ of each map by the marginal likelihood on the linearisation at `p`
    /// (the straight solution with flat maps; the problem is nearly linear in the maps):
    /// [`super::roughness`].
    fn choose_roughness(
        &self,
        p: &DVector<f64>,
        ev: &Evaluated,
    ) -> Result<[f64; MAPS], GeneralCalibrationError> {
        // The θ block does not depend on τ: it is eliminated once (Schur complement onto the
        // map coordinates).
        let (reg0, g0, reg_cost0) = self.regularisation(p, &[0.0; MAPS]);
        let a = &ev.jtj + &reg0;
        let g = &ev.jtr + &g0;
        let nz = self.dim() - NUM_PARAMS;
        let a_tt = a.view((0, 0), (NUM_PARAMS, NUM_PARAMS)).into_owned();
        let a_tz = a.view((0, NUM_PARAMS), (NUM_PARAMS, nz)).into_owned();
        let chol_tt = a_tt.cholesky().ok_or(CalibrationError::NonFinite)?;
        let y = chol_tt.solve(&a_tz);
        let s0 = a.view((NUM_PARAMS, NUM_PARAMS), (nz, nz)) - a_tz.transpose() * &y;
        let g_t = g.rows(0, NUM_PARAMS).into_owned();
        let gt_sol = chol_tt.solve(&g_t);
        let problem = RoughnessProblem {
            s0,
            g_z: g.rows(NUM_PARAMS, nz) - a_tz.transpose() * &gt_sol,
            quad_t: g_t.dot(&gt_sol),
            log_det_tt: 2.0
                * chol_tt
                    .l_dirty()
                    .diagonal()
                    .iter()
                    .map(|v| v.ln())
                    .sum::<f64>(),
            cost0: ev.cost + reg_cost0,
            rows: ev.rows as f64,
            sigma_p: self.sigma_p,
            ridge_w: self.ridge_w,
            maps: (0..MAPS)
                .map(|x| {
                    let t = x / COMPONENTS;
                    (self.offset(t, x % COMPONENTS) - NUM_PARAMS, t)
                })
                .collect(),
            // One τ per kind of error, shared by the three tracks (see the module
            // documentation of `roughness`).
            groups: (0..COMPONENTS)
                .map(|c| (0..3).map(|t| COMPONENTS * t + c).collect())
                .collect(),
            penalties: std::array::from_fn(|t| &self.gauges[t].penalty),
            penalty_eigen: &self.penalty_eigen,
        };
        let tau = problem.choose().ok_or(CalibrationError::NonFinite)?;
        Ok(std::array::from_fn(|x| tau[x]))
    }
    /// Levenberg–Marquardt from the straight solution with flat maps. A last step whose
    /// predicted decrease is below the tolerance is taken unevaluated: the residual statistics
    /// and the σ bands are those of the point before it (they differ by ~1e-7 relative).
    fn solve(&self) -> Result<JointSolution, GeneralCalibrationError> {
        let n = self.dim();
        let mut p = DVector::zeros(n);
        p.rows_mut(0, NUM_PARAMS)
            .copy_from(&DVector::from_column_slice(&self.theta_start));
        let mut ws: Vec<Workspace> = vec![Workspace::default(); self.data.len()];
        let mut ev = self.evaluate(&p, &mut ws)?;
        let roughness = match self.roughness {
            Some(tau) => [tau; MAPS],
            None => self.choose_roughness(&p, &ev)?,
        };
        let penalty_w = roughness.map(|tau| (self.sigma_p / tau).powi(2));
        let (mut reg, mut g_reg, reg_cost) = self.regularisation(&p, &penalty_w);
        let mut total = ev.cost + reg_cost;
        let mut lambda = 1e-9;
        let mut evaluations = 1;
        while evaluations < MAX_EVALUATIONS {
            let a = &ev.jtj + &reg;
            let g = &ev.jtr + &g_reg;
            let mut damped = a.clone();
            for i in 0..n {
                damped[(i, i)] += lambda * a[(i, i)];
            }
            let Some(chol) = damped.cholesky() else {
                lambda *= 10.0;
                evaluations += 1;
                continue;
            };
            let step = -chol.solve(&g);
            // The decrease the Gauss–Newton model predicts (cost Σr², g half its gradient).
            // Below the tolerance the step is taken without evaluating it: the problem is
            // nearly linear there (a bent-track campaign's third step moves the parameters by
            // ~2 µm and decreases the cost by ~1e-7, as predicted), and the robot it gives is
            // evaluated on every pose by the adequacy test after the fit.
            let predicted = -(2.0 * g.dot(&step) + step.dot(&(&a * &step)));
            if lambda <= 1e-9 && predicted < COST_TOLERANCE * total {
                p += &step;
                break;
            }
            let trial = &p + &step;
            evaluations += 1;
            let mut trial_ws = ws.clone();
            let accepted = match self.evaluate(&trial, &mut trial_ws) {
                Ok(tev) => {
                    let (treg, tg, tcost) = self.regularisation(&trial, &penalty_w);
                    let t_total = tev.cost + tcost;
                    if t_total <= total {
                        let decrease = (total - t_total) / total.max(f64::MIN_POSITIVE);
                        (ev, reg, g_reg, total) = (tev, treg, tg, t_total);
                        p = trial;
                        ws = trial_ws;
                        lambda = (lambda * 0.1).max(1e-12);
                        Some(decrease)
                    } else {
                        None
                    }
                }
                Err(_) => None,
            };
            match accepted {
                Some(decrease) if decrease < COST_TOLERANCE || step.amax() < 1e-12 => break,
                Some(_) => {}
                None => lambda *= 10.0,
            }
        }
        // The diagonal blocks of A⁻¹ = XᵀX with X = L⁻¹ (A = LLᵀ): the σ bands, and the
        // effective number of parameters tr(A⁻¹ J) = n − tr(A⁻¹ R) (R block diagonal).
        let chol = (&ev.jtj + &reg)
            .cholesky()
            .ok_or(CalibrationError::NonFinite)?;
        let x = lower_inverse(&chol.l());
        let block = |o: usize, m: usize| -> DMatrix<f64> {
            let cols = x.view((o, o), (n - o, m));
            cols.transpose() * cols
        };
        let mut reg_trace = 0.0;
        for c in 0..NUM_PARAMS {
            reg_trace += reg[(c, c)] * x.view((c, c), (n - c, 1)).norm_squared();
        }
        let mut covariances = Vec::with_capacity(MAPS);
        let mut map_dof = Vec::with_capacity(MAPS);
        for t in 0..3 {
            let m = self.per_map(t);
            for c in 0..COMPONENTS {
                let o = self.offset(t, c);
                let cov = block(o, m);
                let prior = (reg.view((o, o), (m, m)) * &cov).trace();
                reg_trace += prior;
                map_dof.push(m as f64 - prior);
                covariances.push(cov);
            }
        }
        let effective_parameters = n as f64 - reg_trace;
        let rows = ev.rows;
        // The posterior covariance σ̂² A⁻¹ with the residual variance of the fit.
        let scale2 = ev.tcp_cost / (rows as f64 - effective_parameters).max(1.0);
        let params = GeneralParams::from_values(p.rows(0, NUM_PARAMS).iter().copied().collect())
            .ok_or(CalibrationError::NonFinite)?;
        let maps = self.maps_of(&p);
        let bands = self.bands(&maps, &covariances, &map_dof, scale2);
        Ok(JointSolution {
            roughness,
            params,
            maps,
            effective_parameters,
            evaluations,
            rms_tcp: (ev.tcp_cost / self.data.len().max(1) as f64).sqrt(),
            bands,
        })
    }
    /// The maps with their σ: $\sigma(q)^2 = s^2\, b^T \Sigma_{zz} b$ with $b = N^T w(q)$ and
    /// $\Sigma_{zz}$ the map's diagonal block of $A^{-1}$ (`covariances`, one per map) scaled by
    /// the residual variance `scale2`.
    fn bands(
        &self,
        maps: &[TrackMapParams],
        covariances: &[DMatrix<f64>],
        map_dof: &[f64],
        scale2: f64,
    ) -> Vec<MapBand> {
        let names = ["along", "across_v", "across_w"];
        let mut out = Vec::new();
        for t in 0..3 {
            let basis = &self.bases[t];
            let [a, b] = basis.range();
            let m = self.per_map(t);
            for (c, name) in names.iter().enumerate() {
                let cov = &covariances[COMPONENTS * t + c];
                let beta = match c {
                    0 => &maps[t].along_m,
                    1 => &maps[t].across_v_m,
                    _ => &maps[t].across_w_m,
                };
                let mut band = MapBand {
                    track: t + 1,
                    component: name,
                    effective_parameters: map_dof[COMPONENTS * t + c],
                    parameters: m,
                    q: Vec::with_capacity(BAND_POINTS),
                    value: Vec::with_capacity(BAND_POINTS),
                    sigma: Vec::with_capacity(BAND_POINTS),
                };
                for i in 0..BAND_POINTS {
                    let q = a + (b - a) * i as f64 / (BAND_POINTS - 1) as f64;
                    let (first, w) = basis.weights(q);
                    let bz = self.gauges[t].null.rows(first, 4).transpose()
                        * DVector::from_column_slice(&w);
                    band.q.push(q);
                    band.value.push(basis.evaluate(beta, q)[0]);
                    band.sigma
                        .push((scale2 * bz.dot(&(cov * &bz))).max(0.0).sqrt());
                    debug_assert_eq!(bz.len(), m);
                }
                out.push(band);
            }
        }
        out
    }
}

/// $L^{-1}$ of a lower-triangular `l` with a positive diagonal (column by column, forward
/// substitution on the nonzero part only: $n^3/6$ multiply-adds).
pub(super) fn lower_inverse(l: &DMatrix<f64>) -> DMatrix<f64> {
    let n = l.nrows();
    let mut x = DMatrix::zeros(n, n);
    let ls = l.as_slice();
    let xs = x.as_mut_slice();
    for j in 0..n {
        // Column j of X solves L x = e_j; x_i = 0 for i < j.
        let col = &mut xs[j * n..(j + 1) * n];
        col[j] = 1.0 / ls[j * n + j];
        for k in j..n {
            let v = col[k];
            if k > j {
                col[k] = v / ls[k * n + k];
            }
            let v = col[k];
            let lk = &ls[k * n..(k + 1) * n];
            for i in k + 1..n {
                col[i] -= lk[i] * v;
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_inverse_inverts() {
        let a = DMatrix::from_fn(7, 7, |i, j| 1.0 / (1.0 + i as f64 + j as f64))
            + DMatrix::identity(7, 7);
        let l = a.cholesky().unwrap().l();
        let x = lower_inverse(&l);
        assert!((&x * &l - DMatrix::identity(7, 7)).amax() < 1e-13);
        assert!((0..7).all(|j| (0..j).all(|i| x[(i, j)] == 0.0)));
    }
}
