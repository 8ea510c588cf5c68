//! `gantry-tau campaign`: a synthetic laser-tracker measurement campaign
//! ([`gantry_tau::api::campaign`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::api::campaign::{CampaignOptions, CampaignRequest, campaign};
use gantry_tau::calibration::design::Design;
use gantry_tau::math::Vec3;

use crate::common::{RobotArg, load_robot, parse_vec3};
use crate::output::write_text;

/// Options of `gantry-tau campaign`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The nominal robot (commands the poses; perturbed into the true robot).
    #[command(flatten)]
    pub robot: RobotArg,
    /// Use this true robot (robot frame, file or sample) instead of perturbing the nominal one.
    #[arg(long)]
    pub true_robot: Option<String>,
    /// Number of poses.
    #[arg(long, default_value_t = 779)]
    pub poses: usize,
    /// Number of layers (constant Z), same pattern on each.
    #[arg(long, default_value_t = 12)]
    pub layers: usize,
    /// Lower corner of the TCP box, robot frame, m [default: the Gantry-Tau's 0,2.0,-1.0; for
    /// a robot of another layout than the Gantry-Tau's 3-2-1 (the linear delta), that box
    /// moved to the robot's home pose and scaled by its link length].
    #[arg(long, allow_hyphen_values = true)]
    pub min: Option<String>,
    /// Upper corner of the TCP box, robot frame, m [default: the Gantry-Tau's 1.5,2.6,-0.4,
    /// or the robot's as for `--min`].
    #[arg(long, allow_hyphen_values = true)]
    pub max: Option<String>,
    /// Tracker noise σ (isotropic Gaussian), m.
    #[arg(long, default_value_t = 25e-6)]
    pub sigma: f64,
    /// Distance-dependent noise: σ = sigma + sigma_per_metre · distance to the tracker.
    #[arg(long, default_value_t = 0.0)]
    pub sigma_per_metre: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seed of the robot errors.
    #[arg(long, default_value_t = 7)]
    pub error_seed: u64,
    /// Track misalignment σ, degrees.
    #[arg(long, default_value_t = 0.1)]
    pub track_misalignment_deg: f64,
    /// Track scale error σ (relative).
    #[arg(long, default_value_t = 2e-4)]
    pub scale_error: f64,
    /// Link-length error σ per cluster, m.
    #[arg(long, default_value_t = 0.3e-3)]
    pub length_error: f64,
    /// Extra length error σ per individual link, m (breaks the parallelograms).
    #[arg(long, default_value_t = 0.0)]
    pub length_spread: f64,
    /// Cart-joint position error σ per cluster and component, m.
    #[arg(long, default_value_t = 0.3e-3)]
    pub cart_joint_error: f64,
    /// Encoder zero offset σ per track, m.
    #[arg(long, default_value_t = 0.3e-3)]
    pub joint_offset: f64,
    /// Tracker frame yaw relative to the robot, degrees.
    #[arg(long, default_value_t = 1.6, allow_hyphen_values = true)]
    pub tracker_yaw_deg: f64,
    /// Tracker frame elevation, degrees.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub tracker_elevation_deg: f64,
    /// Tracker frame roll, degrees.
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    pub tracker_roll_deg: f64,
    /// Robot-frame origin in tracker coordinates, m.
    #[arg(long, default_value = "2.0,-0.5,0.3", allow_hyphen_values = true)]
    pub tracker_offset: String,
    /// Record the plate orientation (rx,ry,rz columns).
    #[arg(long)]
    pub orientation: bool,
    /// Measure only N poses, chosen from the `--poses` candidates by greedy D-optimal design
    /// for the general model's calibration (the nominal robot's identification Jacobian with
    /// the default prior σ's); the observability indices O1–O4 of the design and of all
    /// candidates are printed and written to campaign.json.
    #[arg(long, value_name = "N")]
    pub design: Option<usize>,
    /// With --design: include per-track error maps of KNOTS knots in the design's Jacobian
    /// (their gauge-free coordinates, prior σ 50 µm), for `calibrate --track-maps`.
    #[arg(long, value_name = "KNOTS")]
    pub design_track_maps: Option<usize>,
    /// Bend the true robot's tracks: `SAG,WAVINESS,PITCH` in m (a half-sine sag between the
    /// stroke's ends, a 3-period lateral waviness and a pitch error along each track, sizes
    /// drawn per track within ±20 %; seeded by --error-seed), e.g. `80e-6,100e-6,200e-6`.
    #[arg(long, value_name = "SAG,WAVINESS,PITCH")]
    pub track_bends: Option<String>,
    /// The instrument: a laser tracker (measurements.csv), a ballbar on spheres around three
    /// pivots (ballbar.csv) or a touch probe on three plate orientations (probe.csv); the true
    /// robot of a ballbar or probe session is written in the robot frame.
    #[arg(long, value_enum, default_value = "tracker")]
    pub instrument: InstrumentArg,
    /// Ballbar or probe: samples per pivot or contacts per plate placement (default 150 for a
    /// ballbar, 100 for a probe).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Ballbar or probe: σ of a reading or a contact, m.
    #[arg(long, default_value_t = 1e-6)]
    pub instrument_sigma: f64,
    /// Ballbar: the session does not know the bar's length (it states it 40 µm off).
    #[arg(long)]
    pub length_unknown: bool,
    /// Probe: placements per plate orientation, spread over the workspace along its normal.
    #[arg(long, default_value_t = 3)]
    pub placements: usize,
    /// Probe: the session does not state the placements' offsets.
    #[arg(long)]
    pub offsets_unknown: bool,
    /// Ballbar: choose N pivots from a 3 × 2 × 2 grid over the workspace for the predicted
    /// relative accuracy (greedy, then exchanges) instead of the default three.
    #[arg(long, value_name = "N")]
    pub design_pivots: Option<usize>,
    /// Cart- and plate-joint error σ per link and component, m (e.g. 2e-4: a typical assembly).
    #[arg(long, default_value_t = 0.0)]
    pub joint_spread: f64,
    /// Output directory (measurements.csv, true_robot.toml, campaign.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Print a JSON summary (the files written, the pose counts, σ in m) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `--instrument`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InstrumentArg {
    /// A laser tracker.
    Tracker,
    /// A telescopic ballbar.
    Ballbar,
    /// A touch probe on flat plates.
    Probe,
}

/// Runs `gantry-tau campaign`.
pub fn run(args: &Args) -> Result<()> {
    if args.instrument != InstrumentArg::Tracker {
        return run_instrument(args);
    }
    let mut options = options(args);
    options.check()?;
    let corner = |v: &Option<String>, option: &str| {
        v.as_deref()
            .map(|v| parse_vec3(v).context(option.to_owned()).map(|v| arr(&v)))
            .transpose()
    };
    (options.min, options.max) = (corner(&args.min, "--min")?, corner(&args.max, "--max")?);
    if let (Some(min), Some(max)) = (&options.min, &options.max)
        && (0..3).any(|i| min[i] > max[i])
    {
        bail!(
            "--min must not exceed --max on any axis (min {}, max {})",
            args.min.as_deref().unwrap_or_default(),
            args.max.as_deref().unwrap_or_default()
        );
    }
    let robot = args.robot.load()?;
    let true_robot = args.true_robot.as_deref().map(load_robot).transpose()?;
    options.tracker_offset = arr(&parse_vec3(&args.tracker_offset).context("--tracker-offset")?);
    options.track_bends = args
        .track_bends
        .as_deref()
        .map(|b| parse_vec3(b).context("--track-bends").map(|v| arr(&v)))
        .transpose()?;
    options.check()?;
    let result = campaign(&CampaignRequest {
        robot,
        true_robot,
        options,
    })?;
    // Each file is written atomically (the directory is created by the first write).
    for f in &result.files {
        write_text(std::path::Path::new(&f.path), &f.contents)?;
    }
    if args.json {
        return crate::json::print(&result);
    }
    if let Some(d) = &result.design {
        print_design(d);
    }
    println!(
        "wrote {} poses ({} skipped) to {}, the true robot (tracker frame) to {}",
        result.poses, result.skipped, result.measurements, result.true_robot_file
    );
    Ok(())
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The options of the command line (the box and the tracker offset parsed apart).
fn options(args: &Args) -> CampaignOptions {
    CampaignOptions {
        true_robot: args.true_robot.clone(),
        poses: args.poses,
        layers: args.layers,
        sigma: args.sigma,
        sigma_per_metre: args.sigma_per_metre,
        seed: args.seed,
        error_seed: args.error_seed,
        track_misalignment_deg: args.track_misalignment_deg,
        scale_error: args.scale_error,
        length_error: args.length_error,
        length_spread: args.length_spread,
        cart_joint_error: args.cart_joint_error,
        joint_offset: args.joint_offset,
        tracker_yaw_deg: args.tracker_yaw_deg,
        tracker_elevation_deg: args.tracker_elevation_deg,
        tracker_roll_deg: args.tracker_roll_deg,
        orientation: args.orientation,
        design: args.design,
        design_track_maps: args.design_track_maps,
        out: args.out.display().to_string(),
        ..CampaignOptions::default()
    }
}

fn print_design(d: &Design) {
    println!(
        "design: {} of {} candidate poses (greedy D-optimal, general model, {} identifiable \
         combinations)",
        d.design.poses, d.candidates.poses, d.design.rank
    );
    println!("  index                          designed    all candidates");
    let rows = [
        ("O1 (D-optimal, per pose)", d.design.o1, d.candidates.o1),
        (
            "O2 (condition number)",
            d.design.o2_condition_number,
            d.candidates.o2_condition_number,
        ),
        (
            "O3 (smallest singular value)",
            d.design.o3_min_singular_value,
            d.candidates.o3_min_singular_value,
        ),
        (
            "O4 (noise amplification)",
            d.design.o4_noise_amplification,
            d.candidates.o4_noise_amplification,
        ),
    ];
    for (name, a, b) in rows {
        println!("  {name:<30} {a:>10.4e}    {b:>10.4e}");
    }
}

/// `campaign --instrument ballbar|probe`.
fn run_instrument(args: &Args) -> Result<()> {
    use gantry_tau::api::instruments::{
        Instrument, InstrumentCampaignOptions, InstrumentCampaignRequest, instrument_campaign,
    };
    let instrument = if args.instrument == InstrumentArg::Ballbar {
        Instrument::Ballbar
    } else {
        Instrument::Probe
    };
    let options = InstrumentCampaignOptions {
        instrument,
        seed: args.seed,
        error_seed: args.error_seed,
        track_misalignment_deg: args.track_misalignment_deg,
        scale_error: args.scale_error,
        length_error: args.length_error,
        length_spread: args.length_spread,
        cart_joint_error: args.cart_joint_error,
        joint_offset: args.joint_offset,
        joint_spread: args.joint_spread,
        samples: args
            .samples
            .unwrap_or(if instrument == Instrument::Ballbar {
                150
            } else {
                100
            }),
        instrument_sigma: args.instrument_sigma,
        length_unknown: args.length_unknown,
        placements: args.placements,
        offsets_unknown: args.offsets_unknown,
        design_pivots: args.design_pivots,
        out: args.out.display().to_string(),
    };
    let robot = args.robot.load()?;
    let true_robot = args.true_robot.as_deref().map(load_robot).transpose()?;
    let result = instrument_campaign(&InstrumentCampaignRequest {
        robot,
        true_robot,
        options,
    })?;
    for f in &result.files {
        write_text(std::path::Path::new(&f.path), &f.contents)?;
    }
    if args.json {
        return crate::json::print(&result);
    }
    println!(
        "wrote {} samples at {} placements to {}, the true robot (robot frame) to {}",
        result.samples, result.placements, result.measurements, result.true_robot_file
    );
    for (k, p) in result.pivots_m.iter().enumerate() {
        println!("pivot {}: ({:.3}, {:.3}, {:.3}) m", k + 1, p.x, p.y, p.z);
    }
    println!(
        "planned on the nominal robot: {} combinations determined, predicted relative accuracy \
         {:.4} mm RMS over the workspace (the priors as the robot's spread)",
        result.predicted_determined,
        result.predicted_relative_sigma_m * 1e3
    );
    println!(
        "calibrate with: gantry-tau calibrate-instruments {}",
        result.calibrate_arguments
    );
    Ok(())
}
