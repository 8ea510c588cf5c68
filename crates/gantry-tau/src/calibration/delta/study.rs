//! The bed-probe study of a linear delta: a synthetic printer with the errors firmware does not
//! model (tower lean, per-rod lengths) besides those it does (endstops, tower positions), a probe
//! session of bed heights and gauge-block heights, and the calibrations compared by the
//! effector's position error over the build volume against the truth.
//!
//! Klipper's `DELTA_CALIBRATE` is not part of the library: `tools/klipper_delta.py` runs it, from
//! a local copy of Klipper, on [`StudyData::klipper`] and its results come back as
//! [`KlipperResults`].

use rand::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::DeltaError;
use super::firmware::{DeltaConvention, FirmwareDelta};
use super::project::{FirmwareFit, fit_firmware};
use crate::calibration::instruments::synthetic::touch;
use crate::calibration::instruments::{
    InstrumentData, InstrumentOptions, Plate, ProbeContact, ProbeSession, accuracy,
    calibrate_instruments,
};
use crate::kinematics::{Workspace, chain, general};
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot};

/// The errors of the synthetic printer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeltaErrors {
    /// Tower lean: each track tilted by this angle from $+z$ about its base, towards a random
    /// azimuth, degrees. Default 0.2.
    pub lean_deg: f64,
    /// Each rod's length error, uniform in ±this, m. Default 0.1 mm.
    pub rod_m: f64,
    /// Each endstop's trigger error (the track origin moved along the track), uniform in ±this,
    /// m. Default 0.5 mm.
    pub endstop_m: f64,
    /// Each tower's position error (horizontal components of the track origin), uniform in
    /// ±this, m. Default 0.3 mm.
    pub tower_m: f64,
    /// Seed of the errors.
    pub seed: u64,
}

impl Default for DeltaErrors {
    fn default() -> Self {
        Self {
            lean_deg: 0.2,
            rod_m: 1e-4,
            endstop_m: 5e-4,
            tower_m: 3e-4,
            seed: 26,
        }
    }
}

/// A gauge block set on the bed at several places; its top, parallel to the bed, is probed
/// once per place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaugeBlock {
    /// The block's height (known, as gauge blocks are), m.
    pub height_m: f64,
    /// Where its top is probed, robot frame `[x, y]`, m.
    pub places_m: Vec<[f64; 2]>,
}

/// The probe session to simulate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BedPlan {
    /// Bed points: a hexagonal grid of `rings` rings within this radius, m. Default 85 mm.
    pub bed_radius_m: f64,
    /// Rings of the hexagonal grid around the centre (1 + 3 r (r + 1) points). Default 3 (37).
    pub rings: usize,
    /// The gauge blocks. Default: 50 mm and 100 mm, each at the centre and 6 places 60 mm out.
    pub blocks: Vec<GaugeBlock>,
    /// Probe trigger repeatability σ, m. Default 10 µm.
    pub sigma_m: f64,
    /// Seed of the trigger noise.
    pub seed: u64,
}

impl Default for BedPlan {
    fn default() -> Self {
        let ring = |r: f64, phase: f64| -> Vec<[f64; 2]> {
            let mut v = vec![[0.0, 0.0]];
            v.extend((0..6).map(|k| {
                let a = (phase + 60.0 * f64::from(k)).to_radians();
                [r * a.cos(), r * a.sin()]
            }));
            v
        };
        Self {
            bed_radius_m: 0.085,
            rings: 3,
            blocks: vec![
                GaugeBlock {
                    height_m: 0.05,
                    places_m: ring(0.06, 0.0),
                },
                GaugeBlock {
                    height_m: 0.1,
                    places_m: ring(0.06, 30.0),
                },
            ],
            sigma_m: 10e-6,
            seed: 2026,
        }
    }
}

/// The firmware's delta parameters as Klipper writes them (mm, degrees).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KlipperParams {
    /// `delta_radius`, mm.
    pub delta_radius: f64,
    /// `angle` of stepper a, b, c, degrees.
    pub angles: [f64; 3],
    /// `arm_length` of stepper a, b, c, mm.
    pub arm_lengths: [f64; 3],
    /// `position_endstop` of stepper a, b, c, mm.
    pub position_endstops: [f64; 3],
}

impl From<&FirmwareDelta> for KlipperParams {
    fn from(f: &FirmwareDelta) -> Self {
        Self {
            delta_radius: f.radius_m * 1e3,
            angles: f.angles_deg,
            arm_lengths: f.arms_m.map(|v| v * 1e3),
            position_endstops: f.endstops_m.map(|v| v * 1e3),
        }
    }
}

impl From<&KlipperParams> for FirmwareDelta {
    fn from(k: &KlipperParams) -> Self {
        Self {
            radius_m: k.delta_radius * 1e-3,
            angles_deg: k.angles,
            arms_m: k.arm_lengths.map(|v| v * 1e-3),
            endstops_m: k.position_endstops.map(|v| v * 1e-3),
        }
    }
}

/// Klipper's step distance assumed by the study (80 steps/mm), mm.
pub const STEP_DISTANCE_MM: f64 = 0.0125;

/// What `tools/klipper_delta.py` needs: Klipper's starting configuration, its probe heights as
/// `(z, stable position)` pairs (stable positions in steps below the endstops, as
/// `DELTA_CALIBRATE` stores them), and a check of an exported configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KlipperInputs {
    /// Step distance of every stepper, mm.
    pub step_distance_mm: f64,
    /// The configuration before calibration (the nominal robot's).
    pub start: KlipperParams,
    /// Bed heights: `(z_offset, [steps a, b, c])`, mm and steps (`DELTA_CALIBRATE`'s probes).
    pub heights: Vec<(f64, [f64; 3])>,
    /// Gauge-block heights as Klipper's manual heights (`DELTA_ANALYZE MANUAL_HEIGHT=`).
    pub block_heights: Vec<(f64, [f64; 3])>,
    /// An exported configuration (ours, fitted to the calibrated robot) and stable positions
    /// where Klipper's kinematics is to evaluate it.
    pub export_check: ExportCheck,
}

/// Stable positions (steps) where a configuration's effector positions are compared, with the
/// positions our per-chain model of the same parameters gives, mm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportCheck {
    /// The configuration, as exported (mm, degrees; 9 decimals).
    pub config: KlipperParams,
    /// Stable positions, steps.
    pub stable_positions: Vec<[f64; 3]>,
    /// Our positions of the configuration at them, mm.
    pub positions_mm: Vec<[f64; 3]>,
}

/// What `tools/klipper_delta.py` writes back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KlipperResults {
    /// Klipper's version (`git describe` of the copy it ran from).
    pub klipper_version: String,
    /// `DELTA_CALIBRATE` on the bed heights (the values `SAVE_CONFIG` would write).
    pub bed_heights: KlipperParams,
    /// The same with the block heights as manual heights.
    pub with_block_heights: KlipperParams,
    /// Klipper's `get_position_from_stable` of [`ExportCheck::config`] at its stable positions,
    /// mm.
    pub export_positions_mm: Vec<[f64; 3]>,
}

/// Everything the study generates.
#[derive(Clone, Debug)]
pub struct StudyData {
    /// The nominal robot (what the firmware and the calibrations start from).
    pub nominal: Robot,
    /// The true robot.
    pub truth: Robot,
    /// Bed heights only (placement 0).
    pub bed: ProbeSession,
    /// Bed and gauge-block heights (placements 1, 2, … at the blocks' heights).
    pub whole: ProbeSession,
    /// The evaluation grid: cart positions that put the true effector on a grid over the build
    /// volume, m.
    pub grid_q: Vec<Vec3>,
    /// Klipper's inputs.
    pub klipper: KlipperInputs,
}

fn hex_grid(radius: f64, rings: usize) -> Vec<[f64; 2]> {
    let mut v = vec![[0.0, 0.0]];
    for r in 1..=rings {
        let rr = radius * r as f64 / rings as f64;
        let n = 6 * r;
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            v.push([rr * a.cos(), rr * a.sin()]);
        }
    }
    v
}

fn check(option: &'static str, v: f64, max: f64, unit: &str) -> Result<(), DeltaError> {
    if (0.0..=max).contains(&v) {
        Ok(())
    } else {
        Err(DeltaError::InvalidOption {
            option,
            reason: format!("must be in [0, {max}] {unit} (got {v})"),
        })
    }
}

impl DeltaErrors {
    /// Checks the ranges: lean in [0, 10]°, rod, endstop and tower errors in [0, 10 mm].
    ///
    /// # Errors
    /// [`DeltaError::InvalidOption`] naming the field.
    pub fn validate(&self) -> Result<(), DeltaError> {
        check("errors.lean_deg", self.lean_deg, 10.0, "deg")?;
        check("errors.rod_m", self.rod_m, 1e-2, "m")?;
        check("errors.endstop_m", self.endstop_m, 1e-2, "m")?;
        check("errors.tower_m", self.tower_m, 1e-2, "m")
    }
}

/// Largest number of rings of the bed grid (1 + 3 r (r + 1) points: 1261).
pub const MAX_RINGS: usize = 20;
/// Largest number of gauge blocks, and of places per block.
pub const MAX_BLOCKS: usize = 10;
/// Largest number of places of one gauge block.
pub const MAX_PLACES: usize = 100;

impl BedPlan {
    /// Checks the ranges: bed radius in (0, 1] m, at most [`MAX_RINGS`] rings, σ in
    /// [0, 1 mm], at most [`MAX_BLOCKS`] blocks of heights in [0, 1] m with at most
    /// [`MAX_PLACES`] finite places each.
    ///
    /// # Errors
    /// [`DeltaError::InvalidOption`] naming the field.
    pub fn validate(&self) -> Result<(), DeltaError> {
        if !(self.bed_radius_m > 0.0 && self.bed_radius_m <= 1.0) {
            return Err(DeltaError::InvalidOption {
                option: "plan.bed_radius_m",
                reason: format!("must be in (0, 1] m (got {})", self.bed_radius_m),
            });
        }
        if self.rings > MAX_RINGS {
            return Err(DeltaError::InvalidOption {
                option: "plan.rings",
                reason: format!("must be at most {MAX_RINGS} (got {})", self.rings),
            });
        }
        check("plan.sigma_m", self.sigma_m, 1e-3, "m")?;
        if self.blocks.len() > MAX_BLOCKS {
            return Err(DeltaError::InvalidOption {
                option: "plan.blocks",
                reason: format!("at most {MAX_BLOCKS} blocks (got {})", self.blocks.len()),
            });
        }
        for b in &self.blocks {
            check("plan.blocks[].height_m", b.height_m, 1.0, "m")?;
            if b.places_m.len() > MAX_PLACES
                || b.places_m.iter().flatten().any(|v| !(v.abs() <= 1.0))
            {
                return Err(DeltaError::InvalidOption {
                    option: "plan.blocks[].places_m",
                    reason: format!("at most {MAX_PLACES} places, each coordinate in [-1, 1] m"),
                });
            }
        }
        Ok(())
    }
}

/// The true printer: `nominal` with `errors`.
///
/// # Errors
/// [`DeltaError::InvalidOption`] for errors out of range ([`DeltaErrors::validate`]);
/// [`DeltaError::Step`] when the perturbed robot is not valid.
pub fn perturbed(nominal: &Robot, errors: &DeltaErrors) -> Result<Robot, DeltaError> {
    errors.validate()?;
    let mut rng = StdRng::seed_from_u64(errors.seed);
    let mut p = nominal.params().clone();
    let lean = errors.lean_deg.to_radians();
    for t in &mut p.tracks {
        let u = Vec3::from(t.direction).normalize();
        // Tilt about a horizontal axis at a random azimuth.
        let az = rng.random_range(0.0..std::f64::consts::TAU);
        let axis = Vec3::new(az.cos(), az.sin(), 0.0);
        let tilted =
            nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), lean) * u;
        t.direction = tilted.into();
        let shift = rng.random_range(-errors.endstop_m..=errors.endstop_m);
        let dx = rng.random_range(-errors.tower_m..=errors.tower_m);
        let dy = rng.random_range(-errors.tower_m..=errors.tower_m);
        let o = Vec3::from(t.origin) + tilted * shift + Vec3::new(dx, dy, 0.0);
        t.origin = o.into();
    }
    for l in &mut p.links {
        l.length += rng.random_range(-errors.rod_m..=errors.rod_m);
    }
    p.name = format!("{}-perturbed", nominal.params().name);
    Robot::new(p).map_err(|e| DeltaError::Step {
        step: "the true robot",
        reason: e.to_string(),
    })
}

/// The evaluation grid: nominal effector positions on 5 levels $z = 0, 50, …, 200$ mm, each the
/// centre and two hexagonal rings out to 80 mm (95 points), and the cart positions that put
/// `truth`'s effector there.
fn evaluation_grid(truth: &Robot) -> Vec<Vec3> {
    let mut ws = Workspace::default();
    let mut q = Vec::new();
    for level in 0..5 {
        let z = 0.05 * f64::from(level);
        for [x, y] in hex_grid(0.08, 2) {
            if let Ok(s) = general::inverse(truth, &Vec3::new(x, y, z), &mut ws) {
                q.push(*s.q());
            }
        }
    }
    q
}

/// Generates the study: the true robot, the sessions, the evaluation grid and Klipper's inputs.
///
/// # Errors
/// [`DeltaError::InvalidOption`] for errors or a plan out of range ([`DeltaErrors::validate`],
/// [`BedPlan::validate`]); [`DeltaError::Step`] when a probe point cannot be reached.
pub fn generate(
    nominal: &Robot,
    errors: &DeltaErrors,
    plan: &BedPlan,
) -> Result<StudyData, DeltaError> {
    plan.validate()?;
    let truth = perturbed(nominal, errors)?;
    let commanded = ChainModel::parallel(nominal, None).map_err(|e| DeltaError::Step {
        step: "the nominal per-chain model",
        reason: e.to_string(),
    })?;
    let convention = DeltaConvention::of(nominal);
    let mut rng = StdRng::seed_from_u64(plan.seed);
    let mut ws = Workspace::default();
    let n = Vec3::z();
    let mut probe = |xy: [f64; 2], h: f64, rng: &mut StdRng| -> Result<Vec3, DeltaError> {
        let noise: f64 = rng.sample(rand_distr::StandardNormal);
        let base = Vec3::new(xy[0], xy[1], h + 0.002);
        touch(
            &truth,
            &commanded,
            &base,
            &n,
            h + plan.sigma_m * noise,
            &mut ws,
        )
        .ok_or_else(|| DeltaError::Step {
            step: "the probe session",
            reason: format!(
                "the probe cannot reach ({:.1}, {:.1}) mm at height {:.1} mm",
                xy[0] * 1e3,
                xy[1] * 1e3,
                h * 1e3
            ),
        })
    };
    let mut contacts = Vec::new();
    for xy in hex_grid(plan.bed_radius_m, plan.rings) {
        contacts.push(ProbeContact {
            plate: 0,
            placement: 0,
            q: probe(xy, 0.0, &mut rng)?,
        });
    }
    let bed = ProbeSession {
        contacts: contacts.clone(),
        plates: vec![Plate {
            offsets_m: vec![Some(0.0)],
        }],
        sigma_m: plan.sigma_m.max(1e-9),
    };
    let mut block_contacts = Vec::new();
    for (b, block) in plan.blocks.iter().enumerate() {
        for xy in &block.places_m {
            block_contacts.push((
                block.height_m,
                ProbeContact {
                    plate: 0,
                    placement: b + 1,
                    q: probe(*xy, block.height_m, &mut rng)?,
                },
            ));
        }
    }
    let mut whole = bed.clone();
    whole
        .contacts
        .extend(block_contacts.iter().map(|(_, c)| *c));
    whole.plates[0]
        .offsets_m
        .extend(plan.blocks.iter().map(|b| Some(b.height_m)));
    let steps = |q: &Vec3| -> [f64; 3] {
        let s = convention.travel(q);
        std::array::from_fn(|i| s[i] * 1e3 / STEP_DISTANCE_MM)
    };
    let start = FirmwareDelta::from_chain_model(&commanded, &convention);
    let grid_q = evaluation_grid(&truth);
    let export_check = export_check(nominal, &truth, &grid_q)?;
    let klipper = KlipperInputs {
        step_distance_mm: STEP_DISTANCE_MM,
        start: KlipperParams::from(&start),
        heights: contacts.iter().map(|c| (0.0, steps(&c.q))).collect(),
        block_heights: block_contacts
            .iter()
            .map(|(h, c)| (h * 1e3, steps(&c.q)))
            .collect(),
        export_check,
    };
    Ok(StudyData {
        nominal: nominal.clone(),
        truth,
        bed,
        whole,
        grid_q,
        klipper,
    })
}

/// The export check: the firmware fit of the true robot (a configuration with every value
/// non-trivial), exported at 9 decimals, and our per-chain model of those values at the grid.
fn export_check(
    nominal: &Robot,
    truth: &Robot,
    grid_q: &[Vec3],
) -> Result<ExportCheck, DeltaError> {
    let fit = fit_firmware(truth, grid_q)?;
    let written = KlipperParams::from(&fit.firmware);
    let round = |v: f64| (v * 1e9).round() / 1e9;
    let config = KlipperParams {
        delta_radius: round(written.delta_radius),
        angles: written.angles.map(round),
        arm_lengths: written.arm_lengths.map(round),
        position_endstops: written.position_endstops.map(round),
    };
    let convention = DeltaConvention::of(nominal);
    let model = FirmwareDelta::from(&config)
        .chain_model(nominal, &convention)
        .map_err(|e| DeltaError::Step {
            step: "the export check",
            reason: e.to_string(),
        })?;
    let mut stable_positions = Vec::new();
    let mut positions_mm = Vec::new();
    for q in grid_q {
        let Ok(x) = chain::forward(&model, q) else {
            continue;
        };
        let s = convention.travel(q);
        stable_positions.push(std::array::from_fn(|i| s[i] * 1e3 / STEP_DISTANCE_MM));
        positions_mm.push([x.x * 1e3, x.y * 1e3, x.z * 1e3]);
    }
    Ok(ExportCheck {
        config,
        stable_positions,
        positions_mm,
    })
}

/// The calibration options of the study: the general fit's priors set to a printer's
/// tolerances (tower angles 0.5°; moulded or machined carriages and effector, joints 0.1 mm;
/// rods made in a jig, 0.2 mm; origins and endstops 1 mm as by default), and a scale
/// counted as determined at 100 ppm (a gauge limit of 100 µm at 1 m, 20 µm over a 0.2 m build
/// volume; blocks 50 mm apart in height, probed to 10 µm, see it to ~50 ppm).
#[must_use]
pub fn study_options(force: bool) -> InstrumentOptions {
    let mut o = InstrumentOptions {
        force,
        gauge_limit: 100e-6,
        ..InstrumentOptions::default()
    };
    let pr = &mut o.general.priors;
    pr.track_angle_rad = 0.3_f64.to_radians();
    pr.cart_joint_m = 0.05e-3;
    pr.plate_joint_m = 0.05e-3;
    pr.length_m = 0.1e-3;
    pr.track_origin_m = 0.5e-3;
    pr.track_scale = 1e-4;
    o
}

/// The method of Klipper's row on the bed heights.
pub const KLIPPER_BED: &str = "Klipper DELTA_CALIBRATE, bed heights";
/// The method of our row on the bed heights alone.
pub const OURS_BED: &str = "ours (general model), bed heights alone";
/// The method of our row on the whole session.
pub const OURS_WHOLE: &str = "ours (general model), whole session";

/// One row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyRow {
    /// The method.
    pub method: String,
    /// RMS effector error over the grid after the best rigid alignment (relative accuracy), m.
    pub relative_rms_m: f64,
    /// RMS effector error over the grid in the robot frame, m.
    pub absolute_rms_m: f64,
}

/// The comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyReport {
    /// Rows: nominal, Klipper (bed) and Klipper (bed + blocks as manual heights) when its
    /// results were given, ours (bed), ours (whole session), ours exported to the firmware's
    /// parameters.
    pub rows: Vec<StudyRow>,
    /// Grid points evaluated.
    pub grid_points: usize,
    /// Bed and block contacts.
    pub contacts: [usize; 2],
    /// The firmware fit of our whole-session calibration (the exported configuration).
    pub export: FirmwareFit,
}

impl StudyReport {
    /// The relative RMS error of the row called `method`, m.
    #[must_use]
    pub fn relative(&self, method: &str) -> Option<f64> {
        self.rows
            .iter()
            .find(|r| r.method == method)
            .map(|r| r.relative_rms_m)
    }
}

fn row(method: &str, model: &Robot, data: &StudyData) -> Result<StudyRow, DeltaError> {
    let fail = || DeltaError::Step {
        step: "the evaluation",
        reason: format!("{method}: no forward kinematics on the grid"),
    };
    Ok(StudyRow {
        method: method.to_owned(),
        relative_rms_m: accuracy::relative_error(model, &data.truth, &data.grid_q)
            .ok_or_else(fail)?,
        absolute_rms_m: accuracy::absolute_error(model, &data.truth, &data.grid_q)
            .ok_or_else(fail)?,
    })
}

fn firmware_robot(
    data: &StudyData,
    params: &KlipperParams,
    name: &str,
) -> Result<Robot, DeltaError> {
    FirmwareDelta::from(params)
        .chain_model(&data.nominal, &DeltaConvention::of(&data.nominal))
        .and_then(|m| m.to_robot(&data.nominal, name))
        .map_err(|e| DeltaError::Step {
            step: "Klipper's result",
            reason: e.to_string(),
        })
}

/// Whether two sets of Klipper inputs are the same study (heights to 1e-6 steps, parameters to
/// 1e-9 mm or degree): Klipper's results of one hold for the other.
#[must_use]
pub fn same_inputs(a: &KlipperInputs, b: &KlipperInputs) -> bool {
    let heights = |x: &[(f64, [f64; 3])], y: &[(f64, [f64; 3])]| {
        x.len() == y.len()
            && x.iter().zip(y).all(|((h, p), (g, q))| {
                (h - g).abs() < 1e-9 && p.iter().zip(q).all(|(u, v)| (u - v).abs() < 1e-6)
            })
    };
    let params = |k: &KlipperParams| {
        let mut v = vec![k.delta_radius];
        v.extend(k.angles);
        v.extend(k.arm_lengths);
        v.extend(k.position_endstops);
        v
    };
    let close = |x: &KlipperParams, y: &KlipperParams| {
        params(x)
            .iter()
            .zip(params(y))
            .all(|(u, v)| (u - v).abs() < 1e-9)
    };
    (a.step_distance_mm - b.step_distance_mm).abs() < 1e-15
        && heights(&a.heights, &b.heights)
        && heights(&a.block_heights, &b.block_heights)
        && close(&a.start, &b.start)
        && close(&a.export_check.config, &b.export_check.config)
}

/// Runs the comparison on `data`, with Klipper's rows when its results are given.
///
/// # Errors
/// [`DeltaError::Step`] when a calibration fails or a model does not assemble on the grid.
pub fn compare(
    data: &StudyData,
    klipper: Option<&KlipperResults>,
) -> Result<StudyReport, DeltaError> {
    let calibrate = |session: &ProbeSession, force: bool| {
        calibrate_instruments(
            &InstrumentData {
                probe: Some(session.clone()),
                ..InstrumentData::default()
            },
            &data.nominal,
            &study_options(force),
        )
        .map_err(|e| DeltaError::Step {
            step: "our calibration",
            reason: e.to_string(),
        })
    };
    let ours_bed = calibrate(&data.bed, true)?;
    let ours_whole = calibrate(&data.whole, false)?;
    let export = fit_firmware(&ours_whole.robot, &data.grid_q)?;
    let exported = export
        .robot_frame_model(&data.nominal)
        .and_then(|m| m.to_robot(&data.nominal, "exported"))
        .map_err(|e| DeltaError::Step {
            step: "the export",
            reason: e.to_string(),
        })?;
    let mut rows = vec![row("nominal model", &data.nominal, data)?];
    if let Some(k) = klipper {
        rows.push(row(
            KLIPPER_BED,
            &firmware_robot(data, &k.bed_heights, "klipper-bed")?,
            data,
        )?);
        rows.push(row(
            "Klipper DELTA_CALIBRATE, bed + block heights (manual heights)",
            &firmware_robot(data, &k.with_block_heights, "klipper-blocks")?,
            data,
        )?);
    }
    rows.push(row(OURS_BED, &ours_bed.robot, data)?);
    rows.push(row(OURS_WHOLE, &ours_whole.robot, data)?);
    rows.push(row(
        "ours, whole session, exported to the firmware's parameters",
        &exported,
        data,
    )?);
    Ok(StudyReport {
        rows,
        grid_points: data.grid_q.len(),
        contacts: [
            data.bed.contacts.len(),
            data.whole.contacts.len() - data.bed.contacts.len(),
        ],
        export,
    })
}

/// How well a session determines the towers' lean, split into the three combinations of the
/// six direction angles that heights on horizontal planes cannot see, because they move the
/// effector without changing its height: the common lean along $x$ and $y$ (every tower tilted
/// alike, a shear of the machine) and the common tangential lean (a twist about $z$ growing
/// with height); and the three others (the radial lean common to the towers, which changes the
/// delta radius with height, and two differential combinations).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LeanModes {
    /// Posterior σ of the shear and twist, RMS of the three, degrees.
    pub unseen_deg: f64,
    /// Largest posterior σ of a combination orthogonal to them, degrees.
    pub seen_deg: f64,
    /// Besides the lean: combinations of the robot's parameters the session determines better
    /// than the priors.
    pub determined: usize,
    /// And the data's σ of the scale, ppm (`null` when the data do not see it at all).
    pub scale_ppm: Option<f64>,
}

/// [`LeanModes`] of the study's two sessions, from the σ-scaled information $S$ of each
/// calibration: a unit combination $c$ of the direction angles (all with the prior σ $\sigma_0$)
/// has the posterior σ $\sigma_0\sqrt{c^T (I + S)^{-1} c}$.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LeanSigmas {
    /// The prior σ of a direction angle, degrees.
    pub prior_deg: f64,
    /// With the bed heights alone (scale held at the nominal).
    pub bed: LeanModes,
    /// With the whole session.
    pub whole: LeanModes,
}

/// [`LeanSigmas`] of the study's two sessions.
///
/// # Errors
/// [`DeltaError::Step`] when a calibration fails.
pub fn lean_sigmas(data: &StudyData, nominal: &Robot) -> Result<LeanSigmas, DeltaError> {
    use crate::calibration::general_params::{
        DirectionBasis, GeneralParams, PER_TRACK, TRACK_BASE, direction,
    };
    use nalgebra::{DMatrix, DVector, Matrix3x2};
    let options = study_options(true);
    let prior = options.general.priors.track_angle_rad;
    let theta = GeneralParams::from_robot(nominal, &crate::calibration::TrackerFrame::default());
    let bases = DirectionBasis::of(nominal);
    let index = |t: usize, a: usize| TRACK_BASE + PER_TRACK * t + 3 + a;
    // Per track the angle steps that tilt it along e_x, e_y, and tangentially (e_z × radial).
    let mut common = DMatrix::zeros(6, 3);
    for t in 0..3 {
        let v = theta.values();
        let (_, dy, de) = direction(bases[t], v[index(t, 0)], v[index(t, 1)]);
        let m = Matrix3x2::from_columns(&[dy, de]);
        let pinv = (m.transpose() * m).try_inverse().unwrap_or_default() * m.transpose();
        let o = nominal.tracks()[t].origin;
        let tangent = Vec3::new(-o.y, o.x, 0.0) / o.xy().norm().max(f64::MIN_POSITIVE);
        for (k, axis) in [Vec3::x(), Vec3::y(), tangent].iter().enumerate() {
            let step = pinv * axis;
            common[(2 * t, k)] = step[0];
            common[(2 * t + 1, k)] = step[1];
        }
    }
    let common = common.qr().q();
    let projector = DMatrix::identity(6, 6) - &common * common.transpose();
    let modes = |session: &ProbeSession| -> Result<LeanModes, DeltaError> {
        let c = calibrate_instruments(
            &InstrumentData {
                probe: Some(session.clone()),
                ..InstrumentData::default()
            },
            nominal,
            &options,
        )
        .map_err(|e| DeltaError::Step {
            step: "our calibration",
            reason: e.to_string(),
        })?;
        let s = &c.report.identifiability.information;
        let n = s.nrows();
        let cov = (DMatrix::identity(n, n) + s)
            .try_inverse()
            .ok_or_else(|| DeltaError::Step {
                step: "the lean's σ",
                reason: "singular information".into(),
            })?;
        let lean = DMatrix::from_fn(6, 6, |a, b| cov[(index(a / 2, a % 2), index(b / 2, b % 2))]);
        let common_var = (common.transpose() * &lean * &common).trace() / 3.0;
        let differential = (&projector * &lean * &projector).symmetric_eigen();
        let worst = differential
            .eigenvalues
            .iter()
            .fold(0.0_f64, |m, v| m.max(*v));
        let _: DVector<f64> = differential.eigenvalues;
        let id = &c.report.identifiability;
        let scale = id
            .gauges
            .iter()
            .find(|g| g.kind == crate::calibration::instruments::gauges::GaugeKind::Scale)
            .map(|g| g.data_sigma)
            .filter(|v| *v < f64::MAX);
        Ok(LeanModes {
            unseen_deg: (prior * common_var.sqrt()).to_degrees(),
            seen_deg: (prior * worst.sqrt()).to_degrees(),
            determined: id.determined,
            scale_ppm: scale.map(|v| v * 1e6),
        })
    };
    Ok(LeanSigmas {
        prior_deg: prior.to_degrees(),
        bed: modes(&data.bed)?,
        whole: modes(&data.whole)?,
    })
}
