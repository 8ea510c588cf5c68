//! The targets of the newer entry points: the general-model calibration, the calibration-pose
//! design, the dynamic identification (regressor, base parameters, estimation, excitation
//! design, condition number) and the export (MJCF, URDF and its companion JSON).
//!
//! Each checks a contract, not only "no panic": an `Ok` result holds finite numbers (a
//! condition number may be `+inf`, and a singular [`Observability`] its documented `inf`/`-inf`)
//! and is of the requested size (a design returns exactly the poses asked for, distinct and in
//! range; an estimate one value and one σ per base parameter); an `Ok` of an input that holds a
//! non-finite number is a contract failure; exported XML is well-formed, names the robot as it
//! is named and writes finite numbers; the URDF's companion JSON parses and names the robot.
//!
//! The inputs are small (30–70 poses, logs of ≤ 1000 samples, matrices of ≤ 120 × 12), so that
//! a target runs thousands of executions a minute. The base data (one campaign with
//! orientations and one excitation log per sample robot) are made once, in [`Data::new`].

use gantry_tau::calibration::design::{
    DesignOptions as PoseDesignOptions, Observability, design_d_optimal, design_general,
    general_observability, observability, pose_rows,
};
use gantry_tau::calibration::{
    CalibrationOptions, CampaignOptions, GeneralFitMode, GeneralOptions, GuardCheck, LmOptions,
    Measurement, OutlierOptions, OutlierPolicy, PriorSigmas, TrackerFrame, TrueRobotErrors,
    calibrate_general, generate, perturb,
};
use gantry_tau::export::{MjcfOptions, mjcf, urdf};
use gantry_tau::identification::{
    BaseOptions, Consistency, DesignOptions as ExcitationOptions, EstimationOptions, FilterOptions,
    LinkMasses, MotionLog, ParameterSet, Regressor, StateSamples, base_parameters,
    condition_number, design as excitation_design, estimate, estimate_from_states,
};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau::{Model, ModelKind};
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::mutate::{extreme, near, spoil};
use crate::targets::{Ctx, Problem, finite, mid_stroke, random_q};
use crate::xml;

/// Poses of each robot's base campaign.
const CAMPAIGN_POSES: usize = 120;
/// Rate and length of each robot's base excitation log.
const LOG_RATE: f64 = 500.0;
const LOG_SAMPLES: usize = 1000;

/// The base data of the new targets, per sample robot.
pub struct Data {
    /// A campaign with orientations on a perturbed robot (empty when it could not be made).
    campaigns: Vec<Vec<Measurement>>,
    /// An excitation log (exact states and the general model's forces).
    logs: Vec<Log>,
}

/// Exact states and forces of a multi-sine cart motion, at [`LOG_RATE`].
struct Log {
    time: Vec<f64>,
    q: Vec<Vec3>,
    qd: Vec<Vec3>,
    qdd: Vec<Vec3>,
    tau: Vec<Vec3>,
}

impl Data {
    /// The campaigns and logs of `robots`.
    pub fn new(robots: &[Robot]) -> Self {
        let campaigns = robots
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let options = CampaignOptions {
                    poses: CAMPAIGN_POSES,
                    layers: 3,
                    seed: 1 + k as u64,
                    record_orientation: true,
                    ..CampaignOptions::default()
                };
                perturb(r, &TrueRobotErrors::default(), 7)
                    .ok()
                    .and_then(|truth| {
                        generate(
                            &truth,
                            &ChainModel::nonparallel(r),
                            &TrackerFrame::default(),
                            &options,
                        )
                        .ok()
                    })
                    .map(|c| c.measurements.measurements)
                    .unwrap_or_default()
            })
            .collect();
        let logs = robots.iter().map(make_log).collect();
        Self { campaigns, logs }
    }
}

/// Three sines per cart (0.7–3.1 Hz, a few cm) around mid-stroke, forces of the general model.
fn make_log(robot: &Robot) -> Log {
    let model = Model::new(robot, ModelKind::General).expect("a sample has a general model");
    let centre = mid_stroke(robot);
    let (f, a) = ([0.7, 1.9, 3.1], [0.04, 0.02, 0.01]);
    let w = |j: usize| 2.0 * std::f64::consts::PI * f[j];
    let mut log = Log {
        time: Vec::new(),
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
        tau: Vec::new(),
    };
    for k in 0..LOG_SAMPLES {
        let t = k as f64 / LOG_RATE;
        let (mut q, mut qd, mut qdd) = (centre, Vec3::zeros(), Vec3::zeros());
        for i in 0..3 {
            for j in 0..3 {
                let phase = (i * 3 + j) as f64;
                let arg = w(j) * t + phase;
                q[i] += a[j] * arg.sin();
                qd[i] += a[j] * w(j) * arg.cos();
                qdd[i] -= a[j] * w(j) * w(j) * arg.sin();
            }
        }
        let Ok(tau) = model.inverse_dynamics(&q, &qd, &qdd) else {
            break;
        };
        log.time.push(t);
        log.q.push(q);
        log.qd.push(qd);
        log.qdd.push(qdd);
        log.tau.push(tau);
    }
    log
}

/// `v`, or an [`extreme`] value with probability `p`.
fn maybe(rng: &mut StdRng, v: f64, p: f64) -> f64 {
    if rng.random_bool(p) { extreme(rng) } else { v }
}

/// An `Ok` result of an input with a non-finite number, or a broken size contract.
fn contract(what: impl Into<String>) -> Problem {
    Problem::Contract(what.into())
}

// ---------------------------------------------------------------------------------------------
// General calibration.

/// A general calibration on a subset of a robot's campaign, possibly corrupted.
#[derive(Clone, Debug)]
pub struct GenCalInput {
    robot: usize,
    /// Campaign rows, in order (duplicates possible).
    rows: Vec<usize>,
    /// Drop the orientation of every row (0: keep all; 1: drop all; 2: drop every other).
    drop_orientation: u8,
    /// `(row, field, value)`: 0–2 q, 3–5 TCP, 6 weight, 7–9 orientation.
    cells: Vec<(usize, u8, f64)>,
    /// A row whose orientation is set to zero.
    zero_orientation: Option<usize>,
    options: GeneralOptions,
}

/// `mode`: 0 clean, 1 extreme options, 2 extreme priors, 3 extreme outlier options, 4 extreme
/// cells, 5 degenerate poses.
pub fn gen_cal_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> GenCalInput {
    let candidates: Vec<usize> = (0..ctx.more.campaigns.len())
        .filter(|&k| ctx.more.campaigns[k].len() >= 30)
        .collect();
    let robot = candidates[rng.random_range(0..candidates.len())];
    let available = ctx.more.campaigns[robot].len();
    let n = rng.random_range(30..=70.min(available));
    let rows: Vec<usize> = if mode == 5 {
        // Few distinct poses, repeated.
        let distinct = rng.random_range(1..=6);
        let base: Vec<usize> = (0..distinct)
            .map(|_| rng.random_range(0..available))
            .collect();
        (0..n).map(|k| base[k % distinct]).collect()
    } else {
        let start = rng.random_range(0..=available - n);
        (start..start + n).collect()
    };
    let mut cells = Vec::new();
    if mode == 4 {
        for _ in 0..rng.random_range(1..=3) {
            cells.push((
                rng.random_range(0..n),
                rng.random_range(0..10u8),
                extreme(rng),
            ));
        }
    }
    let zero_orientation = (mode == 4 && rng.random_bool(0.3)).then(|| rng.random_range(0..n));
    let d = GeneralOptions::default();
    let p = match mode {
        1..=3 => 0.3,
        _ => 0.0,
    };
    let mut options = GeneralOptions {
        lm: LmOptions {
            max_iterations: rng.random_range(1..=12),
            ..d.lm
        },
        per_chain: CalibrationOptions {
            lm: LmOptions {
                max_iterations: rng.random_range(3..=20),
                ..d.per_chain.lm
            },
            enforce_guard: rng.random_bool(0.3),
            ..d.per_chain
        },
        orientation: rng.random_bool(0.7),
        mode: if rng.random_bool(0.3) {
            GeneralFitMode::Subspace
        } else {
            GeneralFitMode::Prior {
                factor: 10f64.powi(rng.random_range(0..=3)),
            }
        },
        ..d
    };
    if mode == 1 {
        options.rank_tolerance = maybe(rng, options.rank_tolerance, p);
        options.position_sigma_m = maybe(rng, options.position_sigma_m, p);
        options.orientation_sigma_rad = maybe(rng, options.orientation_sigma_rad, p);
        if let GeneralFitMode::Prior { factor } = &mut options.mode {
            *factor = maybe(rng, *factor, p);
        }
    }
    if mode == 2 {
        let s = &mut options.priors;
        for v in [
            &mut s.length_m,
            &mut s.cart_joint_m,
            &mut s.plate_joint_m,
            &mut s.track_origin_m,
            &mut s.track_angle_rad,
            &mut s.track_scale,
            &mut s.encoder_zero_m,
            &mut s.frame_translation_m,
            &mut s.frame_rotation_rad,
        ] {
            *v = maybe(rng, *v, p);
        }
        if rng.random_bool(0.2) {
            // Every σ tiny: nothing identifiable at the start.
            let tiny = f64::from_bits(rng.random_range(1..1u64 << 52));
            options.priors = PriorSigmas {
                length_m: tiny,
                cart_joint_m: tiny,
                plate_joint_m: tiny,
                track_origin_m: tiny,
                track_angle_rad: tiny,
                track_scale: tiny,
                encoder_zero_m: tiny,
                frame_translation_m: tiny,
                frame_rotation_rad: tiny,
            };
        }
    }
    if mode == 3 {
        let o = &mut options.per_chain.outliers;
        *o = OutlierOptions {
            policy: [
                OutlierPolicy::Reject,
                OutlierPolicy::Report,
                OutlierPolicy::Keep,
            ][rng.random_range(0..3)],
            threshold: maybe(rng, o.threshold, p),
            min_sigma: maybe(rng, o.min_sigma, p),
            max_rounds: if rng.random_bool(p) {
                [0, 1, usize::MAX][rng.random_range(0..3)]
            } else {
                o.max_rounds
            },
            max_fraction: maybe(rng, o.max_fraction, p),
        };
    }
    GenCalInput {
        robot,
        rows,
        drop_orientation: rng.random_range(0..3),
        cells,
        zero_orientation,
        options,
    }
}

fn gen_cal_data(ctx: &Ctx, c: &GenCalInput) -> Vec<Measurement> {
    let campaign = &ctx.more.campaigns[c.robot];
    let mut data: Vec<Measurement> = c.rows.iter().map(|&k| campaign[k]).collect();
    for (k, m) in data.iter_mut().enumerate() {
        if c.drop_orientation == 1 || (c.drop_orientation == 2 && k % 2 == 1) {
            m.orientation = None;
        }
    }
    if let Some(m) = c.zero_orientation.and_then(|k| data.get_mut(k)) {
        m.orientation = Some(Vec3::zeros());
    }
    for &(row, field, value) in &c.cells {
        if let Some(m) = data.get_mut(row) {
            match field {
                0..=2 => m.q[field as usize] = value,
                3..=5 => m.tcp[field as usize - 3] = value,
                6 => m.weight = value,
                _ => {
                    let mut o = m.orientation.unwrap_or_else(Vec3::zeros);
                    o[field as usize - 7] = value;
                    m.orientation = Some(o);
                }
            }
        }
    }
    data
}

/// Whether every number of the options is finite (a non-finite option must be refused).
fn options_finite(o: &GeneralOptions) -> bool {
    let s = &o.priors;
    let factor = match o.mode {
        GeneralFitMode::Prior { factor } => factor,
        GeneralFitMode::Subspace => 1.0,
    };
    [
        o.rank_tolerance,
        o.position_sigma_m,
        o.orientation_sigma_rad,
        factor,
        s.length_m,
        s.cart_joint_m,
        s.plate_joint_m,
        s.track_origin_m,
        s.track_angle_rad,
        s.track_scale,
        s.encoder_zero_m,
        s.frame_translation_m,
        s.frame_rotation_rad,
        o.per_chain.outliers.threshold,
        o.per_chain.outliers.min_sigma,
        o.per_chain.outliers.max_fraction,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// Runs a general calibration.
///
/// # Errors
/// A non-finite number in the result, an `Ok` on non-finite data or options, or a calibrated
/// robot that does not reload.
pub fn run_gen_cal(ctx: &Ctx, c: &GenCalInput) -> Result<(), Problem> {
    let data = gen_cal_data(ctx, c);
    let Ok(cal) = calibrate_general(&data, &ctx.robots[c.robot], &c.options) else {
        return Ok(());
    };
    // A failed check of the guard (not enforced) reports its value: a condition number or a σ,
    // +inf when singular or unidentifiable.
    let mut checked = cal.clone();
    let inf = |check: GuardCheck, v: &mut f64| {
        if check != GuardCheck::Plausibility && *v == f64::INFINITY {
            *v = f64::MAX;
        }
    };
    for g in &mut checked.report.guard {
        inf(g.check, &mut g.value);
    }
    for g in &mut checked.start.report.guard {
        inf(g.check, &mut g.value);
    }
    finite("calibrate_general", &checked)?;
    let bad_row = data.iter().position(|m| {
        !(m.q.iter().chain(m.tcp.iter()).all(|v| v.is_finite())
            && m.weight.is_finite()
            && (!c.options.orientation
                || m.orientation
                    .is_none_or(|o| o.iter().all(|v| v.is_finite()))))
    });
    if let Some(k) = bad_row
        && !cal.report.outliers.outliers.iter().any(|o| o.index == k)
    {
        return Err(contract(format!(
            "calibrate_general: Ok although row {k} holds a non-finite number and is not reported as an outlier"
        )));
    }
    if !options_finite(&c.options) {
        return Err(contract(
            "calibrate_general: Ok with a non-finite option".to_owned(),
        ));
    }
    if let Err(e) = Robot::from_toml_str(&cal.robot.to_toml_string()) {
        return Err(Problem::RoundTrip(format!(
            "the calibrated robot's TOML does not reload: {e}"
        )));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Pose design.

/// A pose-design query.
#[derive(Clone, Debug)]
pub struct PoseDesignInput {
    /// 0 `design_d_optimal`, 1 `observability`, 2 `pose_rows`, 3 `design_general`,
    /// 4 `general_observability`.
    op: u8,
    matrix: MatrixSpec,
    rows_per_pose: usize,
    requested: usize,
    options: PoseDesignOptions,
    /// Basis shape (rows, columns) for `observability` (`None`: the candidates' own).
    basis: Option<(usize, usize)>,
    indices: Vec<usize>,
    robot: usize,
    q: Vec<Vec3>,
    priors: PriorSigmas,
}

/// A seeded random matrix: `rows × cols` uniform in [−0.5, 0.5], `dependent` of the columns
/// copies of others, columns scaled by `scales`, then `cells` set.
#[derive(Clone, Debug)]
pub struct MatrixSpec {
    rows: usize,
    cols: usize,
    seed: u64,
    dependent: usize,
    scales: Vec<f64>,
    cells: Vec<(usize, usize, f64)>,
    /// Scale each row by a random power of ten in ±`row_decades` (ill-conditioning).
    row_decades: i32,
}

impl MatrixSpec {
    fn generate(rng: &mut StdRng, rows: usize, cols: usize, extreme_values: bool) -> Self {
        let p = if extreme_values { 0.15 } else { 0.0 };
        let scales = (0..cols)
            .map(|_| {
                let v = 10f64.powi(rng.random_range(-3..=3));
                maybe(rng, v, p)
            })
            .collect();
        let mut cells = Vec::new();
        if extreme_values {
            for _ in 0..rng.random_range(0..=3) {
                cells.push((
                    rng.random_range(0..rows.max(1)),
                    rng.random_range(0..cols.max(1)),
                    extreme(rng),
                ));
            }
        }
        Self {
            rows,
            cols,
            seed: rng.random(),
            dependent: rng.random_range(0..=cols),
            scales,
            cells,
            row_decades: rng.random_range(0..=if extreme_values { 12 } else { 2 }),
        }
    }

    fn build(&self) -> DMatrix<f64> {
        let mut rng = StdRng::seed_from_u64(self.seed);
        let mut m = DMatrix::from_fn(self.rows, self.cols, |_, _| rng.random_range(-0.5..0.5));
        for d in 0..self.dependent.min(self.cols.saturating_sub(1)) {
            let c = self.cols - 1 - d;
            let src = rng.random_range(0..c);
            let factor = rng.random_range(-2.0..2.0);
            for r in 0..self.rows {
                m[(r, c)] = factor * m[(r, src)];
            }
        }
        for r in 0..self.rows {
            let s = 10f64.powi(rng.random_range(-self.row_decades..=self.row_decades));
            for c in 0..self.cols {
                // Finite scales keep the entries finite (non-finite ones come from `cells`).
                let v = m[(r, c)] * s * self.scales.get(c).copied().unwrap_or(1.0);
                if v.is_finite() || self.scales.get(c).is_some_and(|x| !x.is_finite()) {
                    m[(r, c)] = v;
                }
            }
        }
        for &(r, c, v) in &self.cells {
            if r < self.rows && c < self.cols {
                m[(r, c)] = v;
            }
        }
        m
    }
}

/// `mode`: 0 plausible, 1 extreme values and options, 2 wrong shapes and indices.
pub fn pose_design_input(ctx: &Ctx, rng: &mut StdRng, op: u8, mode: u8) -> PoseDesignInput {
    let m = if mode == 2 {
        rng.random_range(0..=4)
    } else {
        [3, 3, 3, 6, 1, 2][rng.random_range(0..6)]
    };
    let count = rng.random_range(if mode == 2 { 0 } else { 1 }..=40);
    let cols = rng.random_range(if mode == 2 { 0 } else { 1 }..=12);
    let mut rows = count * m;
    if mode == 2 && rng.random_bool(0.3) {
        rows += rng.random_range(1..=2);
    }
    let matrix = MatrixSpec::generate(rng, rows, cols, mode == 1);
    let requested = if mode == 2 {
        rng.random_range(0..=count + 2)
    } else {
        rng.random_range(1..=count.max(1))
    };
    let d = PoseDesignOptions::default();
    let pe = if mode == 1 { 0.3 } else { 0.0 };
    let options = PoseDesignOptions {
        rank_tolerance: maybe(rng, d.rank_tolerance, pe),
        ridge: maybe(rng, d.ridge, pe),
    };
    let basis = (mode == 2 && rng.random_bool(0.7))
        .then(|| (rng.random_range(0..=14), rng.random_range(0..=14)));
    let max_index = if mode == 2 { count + 3 } else { count.max(1) };
    let indices = (0..rng.random_range(0..=12))
        .map(|_| rng.random_range(0..max_index))
        .collect();
    let robot = rng.random_range(0..ctx.robots.len());
    let poses = rng.random_range(if mode == 2 { 0 } else { 8 }..=30);
    let q = (0..poses)
        .map(|_| {
            let v = random_q(rng, &ctx.robots[robot]);
            spoil(rng, v, if mode == 1 { 0.05 } else { 0.0 })
        })
        .collect();
    let mut priors = PriorSigmas::default();
    if mode == 1 {
        priors.length_m = maybe(rng, priors.length_m, 0.3);
        priors.track_scale = maybe(rng, priors.track_scale, 0.3);
        priors.frame_rotation_rad = maybe(rng, priors.frame_rotation_rad, 0.3);
    }
    PoseDesignInput {
        op,
        matrix,
        rows_per_pose: m,
        requested,
        options,
        basis,
        indices,
        robot,
        q,
        priors,
    }
}

/// The documented values of [`Observability`]: o1, o3, o4 finite and ≥ 0; o2 finite, or `inf`
/// with o3 = 0; log det finite, or `-inf` with o3 = 0; no NaN.
fn check_observability(what: &str, o: &Observability, poses: usize) -> Result<(), Problem> {
    let singular = o.o3_min_singular_value == 0.0;
    let ok = [o.o1, o.o3_min_singular_value, o.o4_noise_amplification]
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0)
        && (o.o2_condition_number.is_finite()
            || (o.o2_condition_number == f64::INFINITY && singular))
        && (o.log_det.is_finite() || (o.log_det == f64::NEG_INFINITY && singular));
    if !ok {
        return Err(Problem::NonFinite(format!("{what}: {o:?}")));
    }
    if o.poses != poses {
        return Err(contract(format!(
            "{what}: reports {} poses for {poses}",
            o.poses
        )));
    }
    Ok(())
}

/// Runs a pose-design query.
///
/// # Errors
/// A broken contract of the result.
pub fn run_pose_design(ctx: &Ctx, d: &PoseDesignInput) -> Result<(), Problem> {
    let j = d.matrix.build();
    let check_design = |what: &str,
                        design: &gantry_tau::calibration::design::Design,
                        count: usize|
     -> Result<(), Problem> {
        let mut sorted = design.selected.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if design.selected.len() != d.requested
            || sorted.len() != d.requested
            || sorted.last().is_some_and(|&k| k >= count)
        {
            return Err(contract(format!(
                "{what}: Ok with {} poses {:?} when {} of {count} were asked for",
                design.selected.len(),
                design.selected,
                d.requested
            )));
        }
        check_observability(&format!("{what} (design)"), &design.design, d.requested)?;
        check_observability(&format!("{what} (candidates)"), &design.candidates, count)
    };
    match d.op {
        0 => {
            if let Ok(design) = design_d_optimal(&j, d.rows_per_pose, d.requested, &d.options) {
                let count = j.nrows() / d.rows_per_pose.max(1);
                check_design("design_d_optimal", &design, count)?;
            }
        }
        1 => {
            let basis = match d.basis {
                Some((r, c)) => MatrixSpec {
                    rows: r,
                    cols: c,
                    ..d.matrix.clone()
                }
                .build(),
                None => DMatrix::identity(j.ncols(), j.ncols()),
            };
            let poses = j.nrows() / d.rows_per_pose.max(1);
            if let Ok(o) = observability(&j, &basis, poses) {
                check_observability("observability", &o, poses)?;
            }
        }
        2 => {
            let in_range = d.rows_per_pose > 0
                && j.nrows().is_multiple_of(d.rows_per_pose)
                && d.indices.iter().all(|&k| k < j.nrows() / d.rows_per_pose);
            let rows = match pose_rows(&j, d.rows_per_pose, &d.indices) {
                Ok(rows) => rows,
                Err(_) if !in_range => return Ok(()),
                Err(e) => return Err(contract(format!("pose_rows of indices in range: {e}"))),
            };
            if !in_range {
                return Err(contract("pose_rows: Ok with an index out of range"));
            }
            if rows.nrows() != d.rows_per_pose * d.indices.len() || rows.ncols() != j.ncols() {
                return Err(contract(format!(
                    "pose_rows: a {}×{} matrix for {} poses of {} rows",
                    rows.nrows(),
                    rows.ncols(),
                    d.indices.len(),
                    d.rows_per_pose
                )));
            }
        }
        3 => {
            let robot = &ctx.robots[d.robot];
            if let Ok(design) = design_general(robot, &d.q, d.requested, &d.priors, &d.options) {
                check_design("design_general", &design, d.q.len())?;
            }
        }
        _ => {
            let robot = &ctx.robots[d.robot];
            let half = d.q.len() / 2;
            if let Ok(o) = general_observability(robot, &d.q[..half], &d.q, &d.priors, &d.options) {
                check_observability("general_observability", &o, half)?;
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Identification.

/// An identification query.
#[derive(Clone, Debug)]
pub struct IdentInput {
    /// 0 regressor, 1 base parameters, 2 estimate, 3 estimate from states, 4 excitation design,
    /// 5 condition number, 6 physical parameters of θ.
    op: u8,
    robot: usize,
    set: ParameterSet,
    /// The state of the regressor query.
    q: Vec3,
    qd: Vec3,
    qdd: Vec3,
    matrix: MatrixSpec,
    base: BaseOptions,
    /// Log rows `[start, start + len)`, every `step`-th.
    start: usize,
    len: usize,
    step: usize,
    /// Time axis scaled by this (the sample period becomes `scale / 500` s).
    time_scale: f64,
    /// `(row, field, value)`: 0–2 q, 3–5 τ (or q̇ for states), 6–8 q̈ (states), 9 t.
    cells: Vec<(usize, u8, f64)>,
    /// Forces scaled by this.
    force_scale: f64,
    options: EstimationOptions,
    excitation: ExcitationOptions,
    theta: Vec<f64>,
}

/// `mode`: 0 plausible, 1 extreme values, 2 extreme options, 3 (condition number, excitation)
/// non-finite input or unbounded work — the issue's known hangs and aborts, a case of its own
/// so that it can be skipped.
pub fn ident_input(ctx: &Ctx, rng: &mut StdRng, op: u8, mode: u8) -> IdentInput {
    let robot = rng.random_range(0..ctx.robots.len());
    let r = &ctx.robots[robot];
    let x = mode == 1;
    let o = mode == 2;
    let set = ParameterSet {
        links: if rng.random_bool(0.3) {
            LinkMasses::PerLink
        } else {
            LinkMasses::PerCluster
        },
        plate_inertia: rng.random_bool(0.3),
        friction: rng.random_bool(0.7),
        offset: rng.random_bool(0.7),
    };
    let q = {
        let v = random_q(rng, r);
        spoil(rng, v, if x { 0.3 } else { 0.0 })
    };
    let qd = {
        let v = near(rng, &Vec3::zeros(), 1.0);
        spoil(rng, v, if x { 0.3 } else { 0.0 })
    };
    let qdd = {
        let v = near(rng, &Vec3::zeros(), 10.0);
        spoil(rng, v, if x { 0.3 } else { 0.0 })
    };
    let (rows, cols) = (rng.random_range(0..=120), rng.random_range(0..=12));
    let mut matrix = MatrixSpec::generate(rng, rows, cols, x || mode == 3);
    if mode == 3 && op == 5 {
        // One non-finite entry.
        let v = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN][rng.random_range(0..3)];
        matrix.rows = matrix.rows.max(1);
        matrix.cols = matrix.cols.max(1);
        matrix.cells = vec![(
            rng.random_range(0..matrix.rows),
            rng.random_range(0..matrix.cols),
            v,
        )];
    } else if mode != 3 {
        matrix.cells.retain(|c| c.2.is_finite());
        matrix.scales.iter_mut().for_each(|s| {
            if !s.is_finite() {
                *s = 1.0;
            }
        });
    }
    let base = BaseOptions {
        rank_tolerance: if x || o {
            maybe(rng, 1e-3, 0.5)
        } else {
            10f64.powi(rng.random_range(-8..=-1))
        },
    };
    let len = if op == 3 {
        rng.random_range(0..=80)
    } else {
        rng.random_range(0..=LOG_SAMPLES)
    };
    let start = rng.random_range(0..=LOG_SAMPLES - len);
    let step = if op == 3 { rng.random_range(1..=10) } else { 1 };
    let mut cells = Vec::new();
    if x {
        for _ in 0..rng.random_range(1..=3) {
            cells.push((
                rng.random_range(0..len.max(1)),
                rng.random_range(0..10u8),
                extreme(rng),
            ));
        }
    }
    let time_scale = if x && rng.random_bool(0.3) {
        extreme(rng)
    } else {
        1.0
    };
    let force_scale = if x && rng.random_bool(0.3) {
        extreme(rng)
    } else {
        1.0
    };
    let pick = |rng: &mut StdRng, v: f64| if o { maybe(rng, v, 0.25) } else { v };
    let filter = FilterOptions {
        position_cutoff: {
            let v = rng.random_range(20.0..120.0);
            pick(rng, v)
        },
        parallel_cutoff: {
            let v = rng.random_range(2.0..15.0);
            pick(rng, v)
        },
        order: if o && rng.random_bool(0.25) {
            [0, 1, 3, 17, 1000, usize::MAX][rng.random_range(0..6)]
        } else {
            [2, 4, 6][rng.random_range(0..3)]
        },
        trim: {
            let v = rng.random_range(0.0..0.3);
            pick(rng, v)
        },
        decimation: if o && rng.random_bool(0.25) {
            [usize::MAX, usize::MAX / 2, 1 << 40][rng.random_range(0..3)]
        } else {
            rng.random_range(0..=4)
        },
        regressor_stride: if o && rng.random_bool(0.25) {
            [usize::MAX, usize::MAX / 3, 1 << 40][rng.random_range(0..3)]
        } else {
            rng.random_range(0..=3)
        },
    };
    let options = EstimationOptions {
        filter,
        zoh_correction: rng.random_bool(0.5),
        force_noise: rng.random_bool(0.4).then(|| {
            std::array::from_fn(|_| {
                let v = rng.random_range(0.1..10.0);
                pick(rng, v)
            })
        }),
        base,
        consistency: rng.random_bool(0.3).then(|| Consistency {
            min_mass: {
                let v = rng.random_range(0.0..0.5);
                pick(rng, v)
            },
            max_com: {
                let v = rng.random_range(0.05..0.5);
                pick(rng, v)
            },
            nonnegative_friction: rng.random_bool(0.7),
        }),
    };
    let de = ExcitationOptions::default();
    let base_frequency = if o {
        maybe(rng, 0.5, 0.2)
    } else {
        rng.random_range(0.2..2.0)
    };
    let periods = if mode == 3 {
        10f64.powf(rng.random_range(8.0..300.0))
    } else {
        rng.random_range(0.5..3.0)
    };
    let duration = if mode == 3 && rng.random_bool(0.3) {
        extreme(rng).abs()
    } else if base_frequency.is_finite() && base_frequency > 0.0 {
        periods / base_frequency
    } else {
        periods
    };
    let excitation = ExcitationOptions {
        centre: ctx.centres[robot] + near(rng, &Vec3::zeros(), 0.05),
        base_frequency,
        harmonics: if o && rng.random_bool(0.2) {
            [0, 51, usize::MAX][rng.random_range(0..3)]
        } else {
            rng.random_range(1..=4)
        },
        max_amplitude: {
            let v = Vec3::from_fn(|_, _| rng.random_range(0.01..0.1));
            spoil(rng, v, if o { 0.1 } else { 0.0 })
        },
        duration,
        ramp: {
            let v = rng.random_range(0.0..0.5) * duration.min(1e3);
            pick(rng, v)
        },
        max_cart_speed: pick(rng, de.max_cart_speed),
        max_cart_acceleration: pick(rng, de.max_cart_acceleration),
        max_force: pick(rng, de.max_force),
        samples_per_period: if o && rng.random_bool(0.2) {
            [0, 9, 10][rng.random_range(0..3)]
        } else {
            rng.random_range(10..=30)
        },
        candidates: rng.random_range(0..=2),
        iterations: rng.random_range(0..=3),
        seed: rng.random(),
        ..de
    };
    let p = Regressor::new(r, set).parameters().len();
    let theta_len = if rng.random_bool(0.8) {
        p
    } else {
        rng.random_range(0..=40)
    };
    let theta = (0..theta_len)
        .map(|_| {
            let v = rng.random_range(-5.0..20.0);
            maybe(rng, v, if x { 0.2 } else { 0.0 })
        })
        .collect();
    IdentInput {
        op,
        robot,
        set,
        q,
        qd,
        qdd,
        matrix,
        base,
        start,
        len,
        step,
        time_scale,
        cells,
        force_scale,
        options,
        excitation,
        theta,
    }
}

/// Whether every number of the estimation options is finite (the filters' only when `log`:
/// exact states are not filtered).
fn estimation_options_finite(o: &EstimationOptions, log: bool) -> bool {
    let f = &o.filter;
    let mut v = vec![o.base.rank_tolerance];
    if log {
        v.extend([f.position_cutoff, f.parallel_cutoff, f.trim]);
    }
    v.extend(o.force_noise.iter().flatten());
    if let Some(c) = &o.consistency {
        v.extend([c.min_mass, c.max_com]);
    }
    v.iter().all(|x| x.is_finite())
}

/// The contract of an identification: finite, one estimate and σ per base parameter, σ > 0,
/// the base parameters a partition of the parameters, and the robot of it valid or refused.
fn check_identification(
    what: &str,
    id: &gantry_tau::identification::Identification,
    regressor: &Regressor,
) -> Result<(), Problem> {
    finite(what, id)?;
    let p = regressor.parameters().len();
    let r = id.base.rank();
    let mut all: Vec<usize> = id
        .base
        .independent
        .iter()
        .chain(&id.base.dependent)
        .copied()
        .collect();
    all.sort_unstable();
    if all != (0..p).collect::<Vec<_>>()
        || r == 0
        || id.estimate.len() != r
        || id.unconstrained.len() != r
        || id.sigma.len() != r
        || id.theta.len() != p
        || id.equations == 0
    {
        return Err(contract(format!(
            "{what}: rank {r} of {p} parameters, {} estimates, {} σ's, {} θ's, {} equations, base {:?} + {:?}",
            id.estimate.len(),
            id.sigma.len(),
            id.theta.len(),
            id.equations,
            id.base.independent,
            id.base.dependent
        )));
    }
    if let Ok(robot) = id.robot(regressor, "identified") {
        finite(&format!("{what}: identified robot"), &robot)?;
    }
    Ok(())
}

/// The log rows of `i` with its mutations.
fn ident_log(ctx: &Ctx, i: &IdentInput) -> MotionLog {
    let l = &ctx.more.logs[i.robot];
    let end = (i.start + i.len).min(l.time.len());
    let start = i.start.min(end);
    let mut log = MotionLog {
        time: l.time[start..end]
            .iter()
            .map(|t| t * i.time_scale)
            .collect(),
        q: l.q[start..end].to_vec(),
        tau: l.tau[start..end]
            .iter()
            .map(|t| t * i.force_scale)
            .collect(),
    };
    for &(row, field, value) in &i.cells {
        if row < log.time.len() {
            match field {
                0..=2 => log.q[row][field as usize] = value,
                3..=5 => log.tau[row][field as usize - 3] = value,
                9 => log.time[row] = value,
                _ => {}
            }
        }
    }
    log
}

fn ident_states(ctx: &Ctx, i: &IdentInput) -> StateSamples {
    let l = &ctx.more.logs[i.robot];
    let end = (i.start + i.len).min(l.time.len());
    let start = i.start.min(end);
    let pick =
        |v: &[Vec3]| -> Vec<Vec3> { v[start..end].iter().step_by(i.step).copied().collect() };
    let mut s = StateSamples {
        q: pick(&l.q),
        qd: pick(&l.qd),
        qdd: pick(&l.qdd),
        tau: pick(&l.tau).iter().map(|t| t * i.force_scale).collect(),
    };
    for &(row, field, value) in &i.cells {
        if row < s.q.len() {
            match field {
                0..=2 => s.q[row][field as usize] = value,
                3..=5 => s.qd[row][field as usize - 3] = value,
                6..=8 => s.qdd[row][field as usize - 6] = value,
                _ => s.tau[row][0] = value,
            }
        }
    }
    s
}

/// Runs an identification query.
///
/// # Errors
/// A broken contract of the result.
pub fn run_ident(ctx: &Ctx, i: &IdentInput) -> Result<(), Problem> {
    let robot = &ctx.robots[i.robot];
    let regressor = Regressor::new(robot, i.set);
    let p = regressor.parameters().len();
    match i.op {
        0 => {
            let mut ws = Workspace::default();
            if let Ok(state) = general::forward(robot, &i.q, &mut ws)
                && let Ok(motion) = state.motion(robot, &i.qd)
                && let Ok(rows) = regressor.evaluate(&motion, &i.qdd)
            {
                finite("Regressor::evaluate", &rows)?;
                if rows.y.nrows() != 3 || rows.y.ncols() != p {
                    return Err(contract(format!(
                        "Regressor::evaluate: Y is {}×{}, not 3×{p}",
                        rows.y.nrows(),
                        rows.y.ncols()
                    )));
                }
            }
        }
        1 => {
            let w = i.matrix.build();
            let Ok(b) = base_parameters(&w, &i.base) else {
                return Ok(());
            };
            let (n, cols) = (w.nrows(), w.ncols());
            let r = b.rank();
            let mut all: Vec<usize> = b.independent.iter().chain(&b.dependent).copied().collect();
            all.sort_unstable();
            if all != (0..cols).collect::<Vec<_>>()
                || r > n.min(cols)
                || b.coefficients.shape() != (r, cols - r)
                || b.pivot_ratios.len() != cols
            {
                return Err(contract(format!(
                    "base_parameters of a {n}×{cols} matrix: rank {r}, {:?} + {:?}, K {:?}, {} pivot ratios",
                    b.independent,
                    b.dependent,
                    b.coefficients.shape(),
                    b.pivot_ratios.len()
                )));
            }
            if w.iter().all(|v| v.is_finite()) {
                finite("base_parameters of a finite matrix", &b)?;
            }
        }
        2 => {
            let log = ident_log(ctx, i);
            if let Ok(id) = estimate(&regressor, &log, &i.options) {
                check_identification("estimate", &id, &regressor)?;
                if !estimation_options_finite(&i.options, true) {
                    return Err(contract("estimate: Ok with a non-finite option"));
                }
            }
        }
        3 => {
            let s = ident_states(ctx, i);
            if let Ok(id) = estimate_from_states(&regressor, &s, &i.options) {
                check_identification("estimate_from_states", &id, &regressor)?;
                let all_finite = [&s.q, &s.qd, &s.qdd, &s.tau]
                    .iter()
                    .all(|v| v.iter().all(|x| x.iter().all(|c| c.is_finite())));
                if !all_finite {
                    return Err(contract(
                        "estimate_from_states: Ok on samples with a non-finite value",
                    ));
                }
                if !estimation_options_finite(&i.options, false) {
                    return Err(contract(
                        "estimate_from_states: Ok with a non-finite option",
                    ));
                }
            }
        }
        4 => {
            if let Ok(d) = excitation_design(robot, i.set, &i.excitation) {
                finite("identification::design", &d)?;
                let o = &i.excitation;
                let [speed, acceleration, force] = d.peaks;
                if !(speed <= o.max_cart_speed
                    && acceleration <= o.max_cart_acceleration
                    && force <= o.max_force)
                    || d.trajectory.duration != o.duration
                {
                    return Err(contract(format!(
                        "identification::design: peaks {:?} over the limits ({}, {}, {}) or duration {} ≠ {}",
                        d.peaks,
                        o.max_cart_speed,
                        o.max_cart_acceleration,
                        o.max_force,
                        d.trajectory.duration,
                        o.duration
                    )));
                }
            }
        }
        5 => {
            let w = i.matrix.build();
            let Ok(c) = condition_number(&w) else {
                return Ok(());
            };
            if c.is_nan() || c < 1.0 && w.iter().any(|v| *v != 0.0) {
                return Err(Problem::NonFinite(format!(
                    "condition_number of a {}×{} matrix is {c}",
                    w.nrows(),
                    w.ncols()
                )));
            }
        }
        _ => {
            if let Ok(phys) = regressor.physical(&i.theta) {
                if i.theta.iter().all(|v| v.is_finite() && v.abs() < 1e150) {
                    finite("Regressor::physical", &phys)?;
                }
                let back = regressor.parameters_of(&phys);
                if back.len() != p {
                    return Err(contract(format!(
                        "parameters_of: {} values for {p} parameters",
                        back.len()
                    )));
                }
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Export.

/// An export of a robot with a mutated name and values.
#[derive(Clone, Debug)]
pub struct ExportInput {
    robot: usize,
    name: String,
    /// `(field, value)`: 0–2 cart masses, 3–8 link masses, 9 plate mass, 10–12 plate centre of
    /// mass, 13 plate inertia (diagonal), 14–16 gravity, 17 friction smoothing velocity.
    values: Vec<(u8, f64)>,
    q: Vec3,
    options: MjcfOptions,
    urdf_radius: f64,
}

/// Pieces of hostile names: XML's special characters, controls, non-characters, bidi marks,
/// JSON's escapes.
const NAME_PIECES: [&str; 34] = [
    "robot",
    "lth",
    "-",
    "_",
    " ",
    "é",
    "😀",
    "<",
    ">",
    "&",
    "\"",
    "'",
    "]]>",
    "--",
    "&amp;",
    "&#0;",
    "\n",
    "\r",
    "\t",
    "\u{0}",
    "\u{1}",
    "\u{1b}",
    "\u{7f}",
    "\u{85}",
    "\u{2028}",
    "\u{202e}",
    "\u{feff}",
    "\u{fffe}",
    "\u{ffff}",
    "\u{d7ff}",
    "\u{e000}",
    "\u{10ffff}",
    "\\",
    "<!--",
];

/// `mode`: 0 hostile names, 1 extreme values, 2 extreme options.
pub fn export_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> ExportInput {
    let robot = rng.random_range(0..ctx.robots.len());
    let name = if mode == 0 {
        let mut s = String::new();
        for _ in 0..rng.random_range(0..=6) {
            s.push_str(NAME_PIECES[rng.random_range(0..NAME_PIECES.len())]);
        }
        if rng.random_bool(0.05) {
            s = s.repeat(200);
        }
        s
    } else {
        ctx.robots[robot].params().name.clone()
    };
    let mut values = Vec::new();
    if mode == 1 {
        for _ in 0..rng.random_range(1..=3) {
            let field = rng.random_range(0..18u8);
            let v = if rng.random_bool(0.5) {
                extreme(rng)
            } else {
                10f64.powi(rng.random_range(-12..=12))
            };
            values.push((field, v));
        }
    }
    let q = {
        let v = random_q(rng, &ctx.robots[robot]);
        spoil(rng, v, if mode == 1 { 0.1 } else { 0.0 })
    };
    let d = MjcfOptions::default();
    let pe = if mode == 2 { 0.4 } else { 0.0 };
    let options = MjcfOptions {
        point_radius: maybe(rng, d.point_radius, pe),
        timestep: maybe(rng, d.timestep, pe),
        solver_tolerance: maybe(rng, d.solver_tolerance, pe),
        solver_iterations: if rng.random_bool(pe) {
            [0, 1, u32::MAX][rng.random_range(0..3)]
        } else {
            d.solver_iterations
        },
        impedance: maybe(rng, d.impedance, pe),
    };
    ExportInput {
        robot,
        name,
        values,
        q,
        options,
        urdf_radius: maybe(rng, d.point_radius, pe),
    }
}

fn export_robot(ctx: &Ctx, e: &ExportInput) -> Option<Robot> {
    let mut p = ctx.robots[e.robot].params().clone();
    p.name = e.name.clone();
    for &(field, v) in &e.values {
        match field {
            0..=2 => p.tracks[field as usize].cart_mass = v,
            3..=8 => p.links[field as usize - 3].mass = v,
            9 => p.plate.mass = v,
            10..=12 => p.plate.com[field as usize - 10] = v,
            13 => {
                let mut i = [[0.0; 3]; 3];
                for (k, row) in i.iter_mut().enumerate() {
                    row[k] = v;
                }
                p.plate.inertia = Some(i);
            }
            14..=16 => p.gravity[field as usize - 14] = v,
            _ => {
                if let Some(f) = &mut p.friction {
                    f.smoothing_velocity = v;
                }
            }
        }
    }
    Robot::new(p).ok()
}

/// Every attribute of every element but the root whose value is a list of numbers holds
/// finite numbers.
fn numbers_finite(what: &str, elements: &[xml::Element]) -> Result<(), Problem> {
    for e in elements.iter().skip(1) {
        for (a, v) in &e.attributes {
            let tokens: Vec<&str> = v.split_whitespace().collect();
            let numbers: Vec<f64> = tokens.iter().filter_map(|t| t.parse().ok()).collect();
            if !tokens.is_empty()
                && numbers.len() == tokens.len()
                && numbers.iter().any(|x| !x.is_finite())
            {
                return Err(Problem::NonFinite(format!(
                    "{what}: <{} {a}=\"{v}\">",
                    e.name
                )));
            }
        }
    }
    Ok(())
}

/// The XML check of an exported document: well-formed, root `root` whose `attribute` is the
/// robot's name, finite numbers.
fn check_xml(
    what: &str,
    text: &str,
    root: &str,
    attribute: &str,
    name: &str,
) -> Result<(), Problem> {
    let elements = xml::parse(text).map_err(|e| contract(format!("{what}: {e}")))?;
    let r = &elements[0];
    let value = r
        .attributes
        .iter()
        .find(|(a, _)| a == attribute)
        .map(|(_, v)| v.as_str());
    if r.name != root || value != Some(name) {
        return Err(contract(format!(
            "{what}: root <{} {attribute}={value:?}>, expected <{root} {attribute}={name:?}>",
            r.name
        )));
    }
    numbers_finite(what, &elements)
}

/// Runs an export.
///
/// # Errors
/// Not well-formed XML, a wrong name, a non-finite number, or a companion JSON that does not
/// parse or names another robot.
pub fn run_export(ctx: &Ctx, e: &ExportInput) -> Result<(), Problem> {
    let Some(robot) = export_robot(ctx, e) else {
        return Ok(());
    };
    let name = robot.params().name.clone();
    let Ok(state) = general::forward(&robot, &e.q, &mut Workspace::default()) else {
        return Ok(());
    };
    if let Ok(text) = mjcf(&robot, &state, &e.options) {
        check_xml("mjcf", &text, "mujoco", "model", &name)?;
    }
    if let Ok(u) = urdf(&robot, &state, e.urdf_radius) {
        check_xml("urdf", &u.urdf, "robot", "name", &name)?;
        let json: serde_json::Value = serde_json::from_str(&u.closures)
            .map_err(|err| contract(format!("urdf closures: not JSON: {err}")))?;
        if json.get("robot").and_then(|v| v.as_str()) != Some(name.as_str()) {
            return Err(contract(format!(
                "urdf closures: `robot` is {:?}, expected {name:?}",
                json.get("robot")
            )));
        }
    }
    Ok(())
}
