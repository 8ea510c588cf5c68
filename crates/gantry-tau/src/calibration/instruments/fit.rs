//! The entry point of an instrument calibration ([`calibrate_instruments`]): the start, the
//! Levenberg–Marquardt fit over the robot's 69 parameters and the nuisance, the identifiability
//! of the result and its guard.

use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::error::InstrumentError;
use super::gauges::{Gauge, GaugeKind, named_gauges};
use super::nuisance::{self, Layout};
use super::problem::{Problem, scaled_information};
use super::session::InstrumentData;
use crate::calibration::frame::TrackerFrame;
use crate::calibration::general_fit::{GeneralOptions, calibrate_general};
use crate::calibration::general_jacobian::{GeneralModel, measure};
use crate::calibration::general_params::{DirectionBasis, GeneralParams, NUM_PARAMS};
use crate::calibration::lm::{LmOptions, Termination, minimize};
use crate::calibration::robust::normalised_sqrt_axis_weights;
use crate::kinematics::Workspace;
use crate::math::{Vec3, finite_values};
use crate::robot::Robot;

/// Options of [`calibrate_instruments`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InstrumentOptions {
    /// The general model's options: the priors, the tracker's σ's and orientation use, and for
    /// tracker poses the general calibration that starts a mixed fit. Default
    /// [`GeneralOptions::default`].
    pub general: GeneralOptions,
    /// Solver options. Default: damping $10^{-6}$, cost tolerance $10^{-10}$, step tolerance
    /// $10^{-12}$.
    pub lm: LmOptions,
    /// Hold a gauge the data do not determine (the scale, for a ballbar of unknown length or
    /// plates at unknown offsets) at the nominal by the priors, instead of refusing. Default
    /// `false`.
    pub force: bool,
    /// A named gauge counts as determined when the data's σ of it moves a point 1 m away by at
    /// most this, m (for the scale: its relative σ times 1 m). Default 10 µm (10 ppm of scale).
    pub gauge_limit: f64,
}

impl Default for InstrumentOptions {
    fn default() -> Self {
        Self {
            general: GeneralOptions::default(),
            lm: LmOptions {
                initial_lambda: 1e-6,
                cost_tolerance: 1e-10,
                step_tolerance: 1e-12,
                ..LmOptions::default()
            },
            force: false,
            gauge_limit: 10e-6,
        }
    }
}

/// A fitted plate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedPlate {
    /// Its unit normal, measurement frame (the side the offsets point to).
    pub normal: Vec3,
    /// Per placement $\delta_p$ (offset included), m.
    pub delta_m: Vec<f64>,
}

/// The fitted nuisance parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Nuisance {
    /// Ballbar pivots, measurement frame, m.
    pub pivots: Vec<Vec3>,
    /// The bar's length (fitted, or the known one), m; `None` without a ballbar.
    pub ballbar_length_m: Option<f64>,
    /// The plates.
    pub plates: Vec<FittedPlate>,
}

/// Residuals of one instrument.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InstrumentResiduals {
    /// Number of equations.
    pub equations: usize,
    /// RMS residual, m (for the tracker per coordinate).
    pub rms_m: f64,
    /// RMS whitened residual (≈ 1 when the model and the stated σ are right).
    pub rms_whitened: f64,
}

/// What the data determine.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InstrumentIdentifiability {
    /// Robot parameters analysed (63 without tracker poses: the tracker frame is held; else 69).
    pub parameters: usize,
    /// Nuisance parameters (eliminated).
    pub nuisance: usize,
    /// Eigenvalues of the σ-scaled information about the robot's parameters (nuisance
    /// eliminated), descending: 1 is the prior's own information.
    pub eigenvalues: Vec<f64>,
    /// Combinations the data determine better than the priors (eigenvalue ≥ 1).
    pub determined: usize,
    /// The named gauges and how well the data see them.
    pub gauges: Vec<Gauge>,
    /// In words: what the instruments see and what they do not.
    pub words: Vec<String>,
    /// The σ-scaled information itself (`parameters`², row-major by parameter index); not
    /// serialised.
    #[serde(skip)]
    pub information: DMatrix<f64>,
}

/// The report of an instrument calibration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InstrumentReport {
    /// Why the solver stopped.
    pub termination: Termination,
    /// Its iterations.
    pub iterations: usize,
    /// Initial and final cost (whitened, with the prior rows).
    pub initial_cost: f64,
    /// Final cost.
    pub cost: f64,
    /// Tracker residuals, if any.
    pub tracker: Option<InstrumentResiduals>,
    /// Ballbar residuals, if any.
    pub ballbar: Option<InstrumentResiduals>,
    /// Probe residuals, if any.
    pub probe: Option<InstrumentResiduals>,
    /// Identifiability.
    pub identifiability: InstrumentIdentifiability,
    /// Gauges the data do not determine and that were held at the nominal by the priors.
    pub held: Vec<String>,
}

/// The result of [`calibrate_instruments`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InstrumentCalibration {
    /// The calibrated robot, robot frame (a robot file every command loads).
    #[serde(skip)]
    pub robot: Robot,
    /// Its parameters (the tracker frame the identity without tracker poses).
    pub params: GeneralParams,
    /// The prior's centre.
    pub start_params: GeneralParams,
    /// The nuisance parameters.
    pub nuisance: Nuisance,
    /// The report.
    pub report: InstrumentReport,
}

/// Fewest ballbar samples or probe contacts without tracker poses.
const MIN_EQUATIONS: usize = 30;

/// Calibrates the general model of `nominal` on any mix of tracker poses, a ballbar session
/// and a probe session (see the module documentation): whitened residuals of every equation
/// and the priors of the 69 parameters, minimised jointly over the robot and the nuisance.
///
/// Start: without tracker poses the nominal robot (tracker frame held at the identity: the
/// pivots and plates are in the robot frame); with them the general calibration of the tracker
/// poses ([`calibrate_general`]), whose start is the prior's centre, as in that calibration.
///
/// # Errors
/// [`InstrumentError`]: invalid sessions or options, too few equations, nuisance without a
/// start, a sample without kinematics, the tracker calibration's errors, a gauge the data do
/// not determine ([`InstrumentError::NotDetermined`], unless [`InstrumentOptions::force`]), a
/// non-finite fit.
pub fn calibrate_instruments(
    data: &InstrumentData,
    nominal: &Robot,
    options: &InstrumentOptions,
) -> Result<InstrumentCalibration, InstrumentError> {
    super::validate::validate(data, options)?;
    let (tracker, theta0, start) = if data.tracker.is_empty() {
        let t = GeneralParams::from_robot(nominal, &TrackerFrame::default());
        (Vec::new(), t.clone(), t)
    } else {
        let g = calibrate_general(&data.tracker, nominal, &options.general)
            .map_err(|e| InstrumentError::Tracker(Box::new(e)))?;
        let used = g.plate_orientations(
            &g.start
                .report
                .outliers
                .kept(&data.tracker, &g.start.report.outliers.outliers),
        );
        (used, g.start_params, g.params)
    };
    let frame_free = !tracker.is_empty();
    let data = InstrumentData {
        tracker,
        ballbar: data.ballbar.clone(),
        probe: data.probe.clone(),
    };
    let (problem, p0) = setup(&data, nominal, &theta0, &start, frame_free, options)?;
    let rep = minimize(&problem, &p0, &options.lm);
    if !finite_values(&rep.params) || !rep.cost.is_finite() {
        return Err(InstrumentError::NonFinite);
    }
    let p = rep.params.clone();
    let (r, s) = problem.information(&p)?;
    let identifiability = identifiability(&problem, &s, &p, options);
    let residuals = residuals_of(&problem, &r);
    let mut held = Vec::new();
    for gauge in &identifiability.gauges {
        if gauge.kind == GaugeKind::Scale && !gauge.determined {
            if !options.force {
                return Err(InstrumentError::NotDetermined {
                    gauge: "the scale".into(),
                    explanation: scale_explanation(&data, &identifiability, options.gauge_limit),
                });
            }
            held.push("scale".to_owned());
        }
    }
    if identifiability
        .gauges
        .iter()
        .any(|g| g.kind == GaugeKind::Placement && !g.determined)
    {
        held.push("placement".to_owned());
    }
    let params =
        GeneralParams::from_values(p[..NUM_PARAMS].to_vec()).ok_or(InstrumentError::NonFinite)?;
    let robot = params.to_robot(nominal, &format!("{}-instruments", nominal.params().name))?;
    let nuisance = nuisance_of(&problem.layout, &data, &p);
    Ok(InstrumentCalibration {
        robot,
        params,
        start_params: theta0,
        nuisance,
        report: InstrumentReport {
            termination: rep.termination,
            iterations: rep.iterations,
            initial_cost: rep.initial_cost,
            cost: rep.cost,
            tracker: residuals[0],
            ballbar: residuals[1],
            probe: residuals[2],
            identifiability,
            held,
        },
    })
}

/// The problem of `data` (tracker poses already the kept ones) with the prior centred on
/// `theta0`, and its start vector: `start` and the nuisance parameters' start from its
/// predictions.
pub(super) fn setup<'a>(
    data: &'a InstrumentData,
    nominal: &'a Robot,
    theta0: &GeneralParams,
    start: &GeneralParams,
    frame_free: bool,
    options: &InstrumentOptions,
) -> Result<(Problem<'a>, Vec<f64>), InstrumentError> {
    if data.tracker.is_empty() && data.equations() < MIN_EQUATIONS {
        return Err(InstrumentError::TooFewEquations {
            got: data.equations(),
            needed: MIN_EQUATIONS,
        });
    }
    let model0 = GeneralModel::new(start.clone(), nominal)?;
    let predict_all = |q: &mut dyn Iterator<Item = (usize, Vec3)>, what: &'static str| {
        let mut ws = Workspace::default();
        q.map(|(i, q)| {
            measure(&model0, &q, &mut ws)
                .map(|(y, _)| y)
                .map_err(|e| InstrumentError::Kinematics {
                    instrument: what,
                    index: i,
                    reason: e.to_string(),
                })
        })
        .collect::<Result<Vec<_>, _>>()
    };
    let ballbar_y = match &data.ballbar {
        Some(b) => predict_all(&mut b.samples.iter().map(|s| s.q).enumerate(), "ballbar")?,
        None => Vec::new(),
    };
    let probe_y = match &data.probe {
        Some(p) => predict_all(&mut p.contacts.iter().map(|c| c.q).enumerate(), "probe")?,
        None => Vec::new(),
    };
    let (layout, nuisance0) = nuisance::start(
        data.ballbar.as_ref(),
        &ballbar_y,
        data.probe.as_ref(),
        &probe_y,
    )?;
    if data.equations() < layout.count() + 1 {
        return Err(InstrumentError::TooFewEquations {
            got: data.equations(),
            needed: layout.count(),
        });
    }
    let g = &options.general;
    let sigma = g.priors.per_param();
    let sw = normalised_sqrt_axis_weights(&data.tracker);
    let samples = data.tracker.len()
        + data.ballbar.as_ref().map_or(0, |b| b.samples.len())
        + data.probe.as_ref().map_or(0, |p| p.contacts.len());
    let problem = Problem {
        data,
        template: nominal,
        theta0: theta0.values().to_vec(),
        prior_w: sigma.iter().map(|s| 1.0 / s).collect(),
        frame_free,
        tracker_w: sw.iter().map(|s| s / g.position_sigma_m).collect(),
        orientation_w: data
            .tracker
            .iter()
            .zip(&sw)
            .map(|(m, s)| {
                if g.orientation && m.orientation.is_some() {
                    (s.norm_squared() / 3.0).sqrt() / g.orientation_sigma_rad
                } else {
                    0.0
                }
            })
            .collect(),
        layout,
        workspaces: (0..samples).map(|_| Mutex::default()).collect(),
    };
    let mut p0 = start.values().to_vec();
    p0.extend(nuisance0);
    Ok((problem, p0))
}

/// The identifiability of the measurement rows `j` at `p`.
fn identifiability(
    problem: &Problem<'_>,
    s: &DMatrix<f64>,
    p: &[f64],
    options: &InstrumentOptions,
) -> InstrumentIdentifiability {
    let robot = problem.robot_columns();
    let scaled = scaled_information(s, &options.general.priors.per_param());
    let mut eigenvalues: Vec<f64> = scaled
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    eigenvalues.sort_by(|a, b| b.total_cmp(a));
    let determined = eigenvalues.iter().filter(|l| **l >= 1.0).count();
    let gauges = named_gauges(
        s,
        p,
        DirectionBasis::of(problem.template),
        problem.frame_free,
        options.gauge_limit,
    );
    let words = words_of(problem.data, &gauges, determined, robot);
    InstrumentIdentifiability {
        parameters: robot,
        nuisance: problem.layout.count(),
        eigenvalues,
        determined,
        gauges,
        words,
        information: scaled,
    }
}

/// What the instruments see, in words.
fn words_of(
    data: &InstrumentData,
    gauges: &[Gauge],
    determined: usize,
    robot: usize,
) -> Vec<String> {
    let mut w = vec![format!(
        "the data determine {determined} combinations of the robot's {robot} parameters better than the priors; the others stay at the priors"
    )];
    let placement_seen = gauges
        .iter()
        .filter(|g| g.kind == GaugeKind::Placement)
        .all(|g| g.determined);
    if !placement_seen {
        w.push(if data.tracker.is_empty() {
            "the robot's placement in the world (3 translations, 3 rotations) is a gauge: distances and plate contacts do not change when the robot and the instruments move together; it is held at the nominal (the robot frame by convention), and the calibration is judged by its relative accuracy".to_owned()
        } else {
            "the robot's placement relative to the tracker is a gauge (the robot frame and the tracker frame move together); it is held at the start by the priors".to_owned()
        });
    }
    if let Some(g) = gauges.iter().find(|g| g.kind == GaugeKind::Scale) {
        if g.determined {
            let by = if !data.tracker.is_empty() {
                "the tracker"
            } else if data.ballbar.as_ref().is_some_and(|b| b.length_known) {
                "the bar's known length"
            } else {
                "the plates' known offsets"
            };
            w.push(format!(
                "the scale is determined by {by} to {:.2} ppm",
                g.data_sigma * 1e6
            ));
        } else {
            w.push("the scale is not determined by the data: every length of the robot and of the instruments can grow together".to_owned());
        }
    }
    w
}

fn scale_explanation(data: &InstrumentData, id: &InstrumentIdentifiability, limit: f64) -> String {
    let mut why = Vec::new();
    if data.ballbar.as_ref().is_some_and(|b| !b.length_known) {
        why.push("a ballbar of unknown length sees the robot only up to a common scale");
    }
    if data
        .probe
        .as_ref()
        .is_some_and(|p| p.plates.iter().any(|pl| !pl.offsets_known()))
    {
        why.push(
            "plates at unknown offsets see only the directions they face, not distances along them",
        );
    }
    let weak;
    if why.is_empty() {
        let sigma = id
            .gauges
            .iter()
            .find(|g| g.kind == GaugeKind::Scale)
            .map_or(f64::MAX, |g| g.data_sigma);
        weak = format!(
            "the data see it, but only to σ = {:.1} ppm, above the limit of {:.1} ppm \
             (gauge_limit {:e} m at 1 m): longer lengths along the measured directions (a longer \
             bar, blocks of more different heights), more samples, or a larger gauge_limit",
            sigma * 1e6,
            limit * 1e6,
            limit
        );
        why.push(&weak);
    }
    format!(
        "{}; {} combinations of its shape are determined. Fix the scale with the bar's calibrated length, the plates' offsets or tracker poses, or force it to the nominal",
        why.join("; "),
        id.determined
    )
}

/// The residuals per instrument from the whitened residuals `r`.
fn residuals_of(problem: &Problem<'_>, r: &DVector<f64>) -> [Option<InstrumentResiduals>; 3] {
    let data = problem.data;
    let mut row = 0;
    let mut tracker = None;
    if !data.tracker.is_empty() {
        let (mut m2, mut w2) = (0.0, 0.0);
        for (k, _) in data.tracker.iter().enumerate() {
            let w = problem.tracker_w[k];
            for a in 0..3 {
                let v = r[row + a];
                w2 += v * v;
                m2 += (v / w[a]).powi(2);
            }
            row += 3;
            if problem.orientation_w[k] > 0.0 && data.tracker[k].orientation.is_some() {
                row += 3;
            }
        }
        let n = 3 * data.tracker.len();
        tracker = Some(InstrumentResiduals {
            equations: n,
            rms_m: (m2 / n as f64).sqrt(),
            rms_whitened: (w2 / n as f64).sqrt(),
        });
    }
    let scalar = |n: usize, sigma: f64, row: &mut usize| {
        let w2: f64 = (0..n).map(|i| r[*row + i].powi(2)).sum();
        *row += n;
        InstrumentResiduals {
            equations: n,
            rms_m: sigma * (w2 / n as f64).sqrt(),
            rms_whitened: (w2 / n as f64).sqrt(),
        }
    };
    let ballbar = data
        .ballbar
        .as_ref()
        .map(|b| scalar(b.samples.len(), b.sigma_m, &mut row));
    let probe = data
        .probe
        .as_ref()
        .map(|p| scalar(p.contacts.len(), p.sigma_m, &mut row));
    [tracker, ballbar, probe]
}

fn nuisance_of(layout: &Layout, data: &InstrumentData, p: &[f64]) -> Nuisance {
    let pivots = (0..layout.placements)
        .map(|c| {
            let i = layout.pivots + 3 * c;
            Vec3::new(p[i], p[i + 1], p[i + 2])
        })
        .collect();
    let ballbar_length_m = data
        .ballbar
        .as_ref()
        .map(|b| layout.rho.map_or(b.length_m, |i| p[i]));
    let plates = layout
        .plates
        .iter()
        .map(|pl| FittedPlate {
            normal: pl.normal(p[pl.tilt], p[pl.tilt + 1]).0,
            delta_m: pl.delta.iter().map(|(i, h)| p[*i] + h).collect(),
        })
        .collect();
    Nuisance {
        pivots,
        ballbar_length_m,
        plates,
    }
}
