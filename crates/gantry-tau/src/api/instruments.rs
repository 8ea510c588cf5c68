//! `gantry-tau calibrate-instruments` and `gantry-tau campaign --instrument ballbar|probe`:
//! the general model calibrated from a ballbar, a touch probe and/or tracker poses
//! ([`crate::calibration::instruments`]), and synthetic sessions of a true robot.
//!
//! Files: the ballbar and probe CSVs of [`crate::calibration::instruments::files`]; the
//! calibrated robot file (robot frame) at [`InstrumentsRequest::out`]; a campaign's
//! `ballbar.csv` or `probe.csv` and `true_robot.toml` (robot frame) under
//! [`InstrumentCampaignOptions::out`].

use serde::{Deserialize, Serialize};

use super::OutputFile;
use super::failure::{Failure, OrFail, check_range};
use crate::calibration::general_params::names;
use crate::calibration::instruments::design::{design_pivots, predict_session};
use crate::calibration::instruments::gauges::GaugeKind;
use crate::calibration::instruments::synthetic::{
    BallbarPlan, ProbePlan, ballbar_session, probe_session,
};
use crate::calibration::instruments::{
    InstrumentCalibration, InstrumentData, InstrumentOptions, InstrumentResiduals, ballbar_csv,
    parse_ballbar, parse_probe, probe_csv,
};
use crate::calibration::lm::Termination;
use crate::calibration::{
    GeneralOptions, LengthUnit, MeasurementSet, OrientationMount, PriorSigmas, TrueRobotErrors,
    perturb, perturb_joints,
};
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot, WorkRegion};

/// Options of `calibrate-instruments` (the CLI's names and defaults; m, rad).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InstrumentsOptions {
    /// Unit of every length in the ballbar and probe files.
    pub units: LengthUnit,
    /// The ballbar's stated length, m (needed with a ballbar file).
    pub ballbar_length: Option<f64>,
    /// The ballbar's length is known (set in a calibrator); else it is fitted and the scale is
    /// not determined by the bar.
    pub ballbar_length_known: bool,
    /// σ of a ballbar reading, m.
    pub ballbar_sigma: f64,
    /// σ of a probe contact along the plate's normal, m.
    pub probe_sigma: f64,
    /// σ of a tracker TCP coordinate, m.
    pub tcp_sigma: f64,
    /// σ of a tracker orientation component, rad.
    pub orientation_sigma: f64,
    /// Ignore the tracker's `rx,ry,rz` columns.
    pub no_orientation: bool,
    /// The 6-DOF probe's mounting on the plate, `known` (default) or `estimated`.
    pub orientation_mount: OrientationMount,
    /// Hold a gauge the data do not determine (the scale) at the nominal instead of refusing.
    pub force: bool,
    /// A gauge is determined when its σ moves a point 1 m away by at most this, m.
    pub gauge_limit: f64,
    /// Prior σ's of the general model's parameter groups.
    pub priors: Option<PriorSigmas>,
}

impl Default for InstrumentsOptions {
    fn default() -> Self {
        let i = InstrumentOptions::default();
        Self {
            units: LengthUnit::M,
            ballbar_length: None,
            ballbar_length_known: false,
            ballbar_sigma: 1e-6,
            probe_sigma: 1e-6,
            tcp_sigma: i.general.position_sigma_m,
            orientation_sigma: i.general.orientation_sigma_rad,
            no_orientation: false,
            orientation_mount: OrientationMount::Known,
            force: false,
            gauge_limit: i.gauge_limit,
            priors: None,
        }
    }
}

/// `calibrate-instruments`: the options, the nominal robot, the data and where the robot file
/// goes.
#[derive(Debug, Clone)]
pub struct InstrumentsRequest {
    /// The options.
    pub options: InstrumentsOptions,
    /// The nominal robot (start, prior centre, template of the robot file).
    pub nominal: Robot,
    /// The measurements.
    pub data: InstrumentData,
    /// The robot file to write (`None`: none).
    pub out: Option<String>,
}

/// The measurements of `calibrate-instruments` from the files' texts: a ballbar CSV and/or a
/// probe CSV in `options.units`, and tracker poses already read (m).
///
/// # Errors
/// [`Failure::Usage`] for a ballbar without `ballbar_length`; a file's error (line, column)
/// with `ballbar` or `probe` in front.
pub fn instrument_data(
    options: &InstrumentsOptions,
    ballbar: Option<&str>,
    probe: Option<&str>,
    tracker: Option<MeasurementSet>,
) -> Result<InstrumentData, Failure> {
    let unit = options.units;
    let ballbar = match ballbar {
        Some(text) => {
            let length = options.ballbar_length.ok_or_else(|| {
                Failure::Usage(
                    "a ballbar file needs --ballbar-length (the bar's stated length)".into(),
                )
            })?;
            Some(
                parse_ballbar(
                    text,
                    unit,
                    length * unit.metres(),
                    options.ballbar_length_known,
                    options.ballbar_sigma,
                )
                .or_fail_with(|| "ballbar file")?,
            )
        }
        None => None,
    };
    let probe = match probe {
        Some(text) => {
            Some(parse_probe(text, unit, options.probe_sigma).or_fail_with(|| "probe file")?)
        }
        None => None,
    };
    Ok(InstrumentData {
        tracker: tracker.map_or_else(Vec::new, |t| t.measurements),
        ballbar,
        probe,
    })
}

/// The residuals of one instrument (`docs/json.md`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ResidualsJson {
    /// Equations.
    pub equations: usize,
    /// RMS residual, m.
    pub rms_m: f64,
    /// RMS whitened residual: σ̂/σ.
    pub ratio: f64,
}

impl From<&InstrumentResiduals> for ResidualsJson {
    fn from(r: &InstrumentResiduals) -> Self {
        Self {
            equations: r.equations,
            rms_m: r.rms_m,
            ratio: r.rms_whitened,
        }
    }
}

/// A fitted plate (`docs/json.md`).
#[derive(Debug, Clone, Serialize)]
pub struct PlateJson {
    /// Unit normal, measurement frame.
    pub normal: Vec3,
    /// Per placement its δ, m.
    pub delta_m: Vec<f64>,
}

/// A named gauge (`docs/json.md`).
#[derive(Debug, Clone, Serialize)]
pub struct GaugeJson {
    /// `translation x`, …, `scale`.
    pub name: String,
    /// `placement` or `scale`.
    pub kind: GaugeKind,
    /// Its σ from the data alone, in `unit` (`null` when unseen: σ beyond 1 at a lever of 1 m).
    pub sigma: Option<f64>,
    /// `m`, `rad` or `1`.
    pub unit: &'static str,
    /// Whether the data determine it.
    pub determined: bool,
}

/// What the data determine (`docs/json.md`).
#[derive(Debug, Clone, Serialize)]
pub struct IdentifiabilityJson {
    /// Robot parameters analysed.
    pub parameters: usize,
    /// Nuisance parameters, eliminated.
    pub nuisance_parameters: usize,
    /// Combinations determined better than the priors.
    pub determined: usize,
    /// Eigenvalues of the σ-scaled information (1: the priors' own).
    pub eigenvalues: Vec<f64>,
    /// The named gauges.
    pub gauges: Vec<GaugeJson>,
    /// In words.
    pub words: Vec<String>,
}

/// The result of `calibrate-instruments`.
#[derive(Debug, Clone, Serialize)]
pub struct Instruments {
    /// The nominal robot's name.
    pub nominal: String,
    /// The calibrated robot's name.
    pub robot: String,
    /// The robot file written, or `null`.
    pub out: Option<String>,
    /// Tracker poses used.
    pub tracker_poses: usize,
    /// Ballbar samples.
    pub ballbar_samples: usize,
    /// Probe contacts.
    pub probe_contacts: usize,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Its iterations.
    pub iterations: usize,
    /// Residuals per instrument (`null` for an instrument not used).
    pub tracker: Option<ResidualsJson>,
    /// Ballbar residuals.
    pub ballbar: Option<ResidualsJson>,
    /// Probe residuals.
    pub probe: Option<ResidualsJson>,
    /// The parameters' names.
    pub names: Vec<String>,
    /// Their values (m, rad or 1).
    pub values: Vec<f64>,
    /// The prior's centre.
    pub start_values: Vec<f64>,
    /// The ballbar pivots, measurement frame.
    pub pivots_m: Vec<Vec3>,
    /// The bar's length (fitted or known), or `null`.
    pub ballbar_length_m: Option<f64>,
    /// The plates.
    pub plates: Vec<PlateJson>,
    /// What the data determine.
    pub identifiability: IdentifiabilityJson,
    /// Gauges held at the nominal: `placement`, `scale`.
    pub held: Vec<String>,
    /// The calibration itself.
    #[serde(skip)]
    pub calibration: InstrumentCalibration,
    /// The robot file.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

impl Instruments {
    fn new(request: &InstrumentsRequest, c: InstrumentCalibration, files: Vec<OutputFile>) -> Self {
        let d = &request.data;
        let r = &c.report;
        let id = &r.identifiability;
        let gauges = id
            .gauges
            .iter()
            .map(|g| GaugeJson {
                name: g.name.clone(),
                kind: g.kind,
                sigma: (g.data_sigma <= 1.0).then_some(g.data_sigma),
                unit: match (g.kind, g.name.starts_with("rotation")) {
                    (GaugeKind::Scale, _) => "1",
                    (_, true) => "rad",
                    _ => "m",
                },
                determined: g.determined,
            })
            .collect();
        Self {
            nominal: request.nominal.params().name.clone(),
            robot: c.robot.params().name.clone(),
            out: request.out.clone(),
            tracker_poses: d.tracker.len(),
            ballbar_samples: d.ballbar.as_ref().map_or(0, |b| b.samples.len()),
            probe_contacts: d.probe.as_ref().map_or(0, |p| p.contacts.len()),
            termination: r.termination,
            iterations: r.iterations,
            tracker: r.tracker.as_ref().map(Into::into),
            ballbar: r.ballbar.as_ref().map(Into::into),
            probe: r.probe.as_ref().map(Into::into),
            names: names(),
            values: c.params.values().to_vec(),
            start_values: c.start_params.values().to_vec(),
            pivots_m: c.nuisance.pivots.clone(),
            ballbar_length_m: c.nuisance.ballbar_length_m,
            plates: c
                .nuisance
                .plates
                .iter()
                .map(|p| PlateJson {
                    normal: p.normal,
                    delta_m: p.delta_m.clone(),
                })
                .collect(),
            identifiability: IdentifiabilityJson {
                parameters: id.parameters,
                nuisance_parameters: id.nuisance,
                determined: id.determined,
                eigenvalues: id.eigenvalues.clone(),
                gauges,
                words: id.words.clone(),
            },
            held: r.held.clone(),
            calibration: c,
            files,
        }
    }
}

/// `calibrate-instruments`.
///
/// # Errors
/// An option out of range; the calibration's refusals ([`crate::calibration::instruments::InstrumentError`]
/// as the source: a gauge not determined is [`Failure::NoAnswer`]'s kind of exit); a robot
/// file that does not reload.
pub fn calibrate_instruments(request: &InstrumentsRequest) -> Result<Instruments, Failure> {
    let o = &request.options;
    check_range("--ballbar-sigma", o.ballbar_sigma, 1e-9, 1e-2)?;
    check_range("--probe-sigma", o.probe_sigma, 1e-9, 1e-2)?;
    check_range("--tcp-sigma", o.tcp_sigma, 1e-9, 1.0)?;
    check_range("--orientation-sigma", o.orientation_sigma, 1e-9, 1.0)?;
    check_range("--gauge-limit", o.gauge_limit, 1e-12, 1.0)?;
    let options = InstrumentOptions {
        general: GeneralOptions {
            priors: o.priors.unwrap_or_default(),
            position_sigma_m: o.tcp_sigma,
            orientation_sigma_rad: o.orientation_sigma,
            orientation: !o.no_orientation,
            orientation_mount: o.orientation_mount,
            ..GeneralOptions::default()
        },
        force: o.force,
        gauge_limit: o.gauge_limit,
        ..InstrumentOptions::default()
    };
    let c = match crate::calibration::instruments::calibrate_instruments(
        &request.data,
        &request.nominal,
        &options,
    ) {
        Ok(c) => c,
        Err(e @ crate::calibration::instruments::InstrumentError::NotDetermined { .. }) => {
            return Err(Failure::NoAnswer(format!("{e}; nothing written")));
        }
        Err(e) => return Err(Failure::library(e)),
    };
    let mut files = Vec::new();
    if let Some(out) = &request.out {
        let toml = c.robot.to_toml_string();
        Robot::from_toml_str(&toml).or_fail_with(|| "the calibrated robot file does not reload")?;
        files.push(OutputFile {
            path: out.clone(),
            contents: toml,
        });
    }
    Ok(Instruments::new(request, c, files))
}

/// The instrument of a synthetic session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Instrument {
    /// A ballbar on spheres around pivots.
    #[default]
    Ballbar,
    /// A touch probe on plates.
    Probe,
}

/// Options of `campaign --instrument ballbar|probe` (lengths m, angles degrees).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InstrumentCampaignOptions {
    /// The instrument.
    pub instrument: Instrument,
    /// Seed of the noise.
    pub seed: u64,
    /// Seed of the robot errors.
    pub error_seed: u64,
    /// Track misalignment σ, degrees.
    pub track_misalignment_deg: f64,
    /// Track scale error σ (relative).
    pub scale_error: f64,
    /// Link-length error σ per cluster, m.
    pub length_error: f64,
    /// Extra length error σ per individual link, m.
    pub length_spread: f64,
    /// Cart-joint position error σ per cluster and component, m.
    pub cart_joint_error: f64,
    /// Encoder zero offset σ per track, m.
    pub joint_offset: f64,
    /// Cart- and plate-joint error σ per link and component, m (a typical assembly: 0.2 mm).
    pub joint_spread: f64,
    /// Samples per pivot (ballbar) or contacts per placement (probe).
    pub samples: usize,
    /// σ of a reading or a contact, m.
    pub instrument_sigma: f64,
    /// Ballbar: the bar's length is not known (the session states it 40 µm off).
    pub length_unknown: bool,
    /// Probe: placements per plate orientation.
    pub placements: usize,
    /// Probe: the placements' offsets are not stated.
    pub offsets_unknown: bool,
    /// Ballbar: choose this many pivots from a 3 × 2 × 2 grid of candidates over the
    /// workspace (x 0.3/0.75/1.2, y 2.2/2.4, z −0.8/−0.6 m) for the relative accuracy
    /// ([`crate::calibration::instruments::design::design_pivots`]) instead of the default three.
    pub design_pivots: Option<usize>,
    /// Output directory.
    pub out: String,
}

impl Default for InstrumentCampaignOptions {
    fn default() -> Self {
        let e = TrueRobotErrors::default();
        Self {
            instrument: Instrument::Ballbar,
            seed: 1,
            error_seed: 7,
            track_misalignment_deg: e.track_misalignment_deg,
            scale_error: e.scale,
            length_error: e.link_length,
            length_spread: e.link_length_spread,
            cart_joint_error: e.cart_joint,
            joint_offset: e.joint_offset,
            joint_spread: 0.0,
            samples: 150,
            instrument_sigma: 1e-6,
            length_unknown: false,
            placements: 3,
            offsets_unknown: false,
            design_pivots: None,
            out: String::new(),
        }
    }
}

/// `campaign --instrument`: the nominal robot, a true robot (robot frame; `None`: the nominal
/// one perturbed) and the options.
#[derive(Debug, Clone)]
pub struct InstrumentCampaignRequest {
    /// The nominal robot.
    pub robot: Robot,
    /// The true robot.
    pub true_robot: Option<Robot>,
    /// The options.
    pub options: InstrumentCampaignOptions,
}

/// The result of `campaign --instrument`.
#[derive(Debug, Clone, Serialize)]
pub struct InstrumentCampaign {
    /// The nominal robot's name.
    pub robot: String,
    /// `ballbar` or `probe`.
    pub instrument: Instrument,
    /// The session file's path.
    pub measurements: String,
    /// Samples or contacts.
    pub samples: usize,
    /// Pivots or plate placements.
    pub placements: usize,
    /// σ, m.
    pub sigma_m: f64,
    /// The ballbar's stated length, m (`null` for a probe).
    pub ballbar_length_m: Option<f64>,
    /// The ballbar's pivots, robot frame (empty for a probe).
    pub pivots_m: Vec<Vec3>,
    /// Whether the session states its gauge (the bar's length, the plates' offsets).
    pub gauge_known: bool,
    /// `true_robot.toml`'s path (robot frame).
    pub true_robot_file: String,
    /// The `calibrate-instruments` arguments that read this session.
    pub calibrate_arguments: String,
    /// The session planned on the nominal robot: the RMS relative error over the workspace
    /// that its calibration is predicted to reach, m
    /// ([`crate::calibration::instruments::design::predict_session`], the priors as the
    /// robot's spread).
    pub predicted_relative_sigma_m: f64,
    /// The combinations it is predicted to determine better than the priors.
    pub predicted_determined: usize,
    /// The files.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// `campaign --instrument`.
///
/// # Errors
/// An option out of range, a robot that cannot be perturbed, a session whose plan the robot
/// cannot reach.
pub fn instrument_campaign(
    request: &InstrumentCampaignRequest,
) -> Result<InstrumentCampaign, Failure> {
    let o = &request.options;
    check_range("--instrument-sigma", o.instrument_sigma, 0.0, 1e-2)?;
    check_range(
        "--track-misalignment-deg",
        o.track_misalignment_deg,
        0.0,
        90.0,
    )?;
    check_range("--scale-error", o.scale_error, 0.0, 0.5)?;
    for (option, v) in [
        ("--length-error", o.length_error),
        ("--length-spread", o.length_spread),
        ("--cart-joint-error", o.cart_joint_error),
        ("--joint-offset", o.joint_offset),
        ("--joint-spread", o.joint_spread),
    ] {
        check_range(option, v, 0.0, 1.0)?;
    }
    if !(4..=100_000).contains(&o.samples) || !(1..=100).contains(&o.placements) {
        return Err(Failure::Invalid(
            "--samples must be in [4, 100000] and --placements in [1, 100]".into(),
        ));
    }
    let nominal = &request.robot;
    let truth = match &request.true_robot {
        Some(r) => r.clone(),
        None => {
            let errors = TrueRobotErrors {
                track_misalignment_deg: o.track_misalignment_deg,
                scale: o.scale_error,
                link_length: o.length_error,
                link_length_spread: o.length_spread,
                cart_joint: o.cart_joint_error,
                joint_offset: o.joint_offset,
            };
            let base =
                perturb(nominal, &errors, o.error_seed).or_fail_with(|| "perturbing the robot")?;
            perturb_joints(&base, o.joint_spread, o.error_seed + 500)
                .or_fail_with(|| "perturbing the joints")?
        }
    };
    let chain = ChainModel::nonparallel(nominal);
    // The plans and the grid are written for the Gantry-Tau; another layout (the linear
    // delta) gets them moved into its own work region.
    let region = WorkRegion::of(nominal);
    let [min, max] = region.campaign_box();
    let grid: Vec<_> = crate::calibration::campaign::grid(&crate::calibration::CampaignOptions {
        poses: 200,
        layers: 5,
        min,
        max,
        ..Default::default()
    })
    .iter()
    .filter_map(|x| crate::kinematics::chain::inverse(&chain, x).ok())
    .collect();
    let predict = |data: InstrumentData| {
        predict_session(&data, nominal, &grid, &InstrumentOptions::default())
            .or_fail_with(|| "predicting the session on the nominal robot")
    };
    let path = |name: &str| {
        std::path::Path::new(&o.out)
            .join(name)
            .display()
            .to_string()
    };
    let mut pivots = Vec::new();
    let (name, contents, samples, placements, length, known, planned) = match o.instrument {
        Instrument::Ballbar => {
            let mut plan = BallbarPlan::lth_default(o.seed).placed(&region);
            plan.samples_per_pivot = o.samples;
            plan.sigma_m = o.instrument_sigma;
            if let Some(n) = o.design_pivots {
                let mut candidates = Vec::new();
                for x in [0.3, 0.75, 1.2] {
                    for y in [2.2, 2.4] {
                        for z in [-0.8, -0.6] {
                            candidates.push(region.place([x, y, z]));
                        }
                    }
                }
                let d = design_pivots(
                    nominal,
                    &candidates,
                    n,
                    &plan,
                    &grid,
                    &InstrumentOptions::default(),
                )
                .or_fail_with(|| "designing the pivots")?;
                plan.pivots = d.chosen.iter().map(|&i| candidates[i]).collect();
            }
            pivots = plan.pivots.clone();
            if o.length_unknown {
                plan.length_known = false;
                plan.stated_length_m = plan.length_m + 40e-6;
            }
            let s =
                ballbar_session(&truth, &chain, &plan).or_fail_with(|| "the ballbar session")?;
            let planned = predict(InstrumentData {
                ballbar: Some(
                    ballbar_session(nominal, &chain, &plan)
                        .or_fail_with(|| "the ballbar session on the nominal robot")?,
                ),
                ..InstrumentData::default()
            })?;
            (
                "ballbar.csv",
                ballbar_csv(&s),
                s.samples.len(),
                s.placements,
                Some(s.length_m),
                s.length_known,
                planned,
            )
        }
        Instrument::Probe => {
            let plan = ProbePlan::lth_default(o.placements, !o.offsets_unknown, o.samples, o.seed)
                .placed(&region);
            let plan = ProbePlan {
                sigma_m: o.instrument_sigma,
                ..plan
            };
            let s = probe_session(&truth, &chain, &plan).or_fail_with(|| "the probe session")?;
            let planned = predict(InstrumentData {
                probe: Some(
                    probe_session(nominal, &chain, &plan)
                        .or_fail_with(|| "the probe session on the nominal robot")?,
                ),
                ..InstrumentData::default()
            })?;
            let placements = s.plates.iter().map(|p| p.offsets_m.len()).sum();
            (
                "probe.csv",
                probe_csv(&s),
                s.contacts.len(),
                placements,
                None,
                !o.offsets_unknown,
                planned,
            )
        }
    };
    let toml = truth.to_toml_string();
    Robot::from_toml_str(&toml).or_fail_with(|| "the true robot file does not reload")?;
    let sigma = o.instrument_sigma.max(1e-9);
    let calibrate_arguments = match o.instrument {
        Instrument::Ballbar => format!(
            "--ballbar {} --ballbar-length {} {}--ballbar-sigma {sigma:e}",
            path(name),
            length.unwrap_or(0.0),
            if known { "--ballbar-length-known " } else { "" }
        ),
        Instrument::Probe => format!("--probe {} --probe-sigma {sigma:e}", path(name)),
    };
    Ok(InstrumentCampaign {
        robot: nominal.params().name.clone(),
        instrument: o.instrument,
        measurements: path(name),
        samples,
        placements,
        sigma_m: o.instrument_sigma,
        ballbar_length_m: length,
        pivots_m: pivots,
        gauge_known: known,
        true_robot_file: path("true_robot.toml"),
        calibrate_arguments,
        predicted_relative_sigma_m: planned.relative_sigma_m,
        predicted_determined: planned.determined,
        files: vec![
            OutputFile {
                path: path(name),
                contents,
            },
            OutputFile {
                path: path("true_robot.toml"),
                contents: toml,
            },
        ],
    })
}
