//! `gantry-tau campaign`: a synthetic laser-tracker measurement campaign.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::calibration::design::{Design, DesignOptions, design_general};
use gantry_tau::calibration::validation::noise_floor_mean;
use gantry_tau::calibration::{
    Campaign, CampaignOptions, MAX_POSES, MAX_SIGMA, Noise, PriorSigmas, TrackerFrame,
    TrueRobotErrors, generate, perturb, to_csv,
};
use gantry_tau::robot::{ChainModel, Robot};

use crate::common::{RobotArg, check_range, load_robot, parse_vec3};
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
    /// Lower corner of the TCP box, robot frame, m.
    #[arg(long, default_value = "0,2.0,-1.0", allow_hyphen_values = true)]
    pub min: String,
    /// Upper corner of the TCP box, robot frame, m.
    #[arg(long, default_value = "1.5,2.6,-0.4", allow_hyphen_values = true)]
    pub max: String,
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
    /// Output directory (measurements.csv, true_robot.toml, campaign.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Print a JSON summary (the files written, the pose counts, σ in m) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau campaign`.
pub fn run(args: &Args) -> Result<()> {
    if args.poses == 0 || args.poses > MAX_POSES {
        bail!("--poses must be in [1, {MAX_POSES}] (got {})", args.poses);
    }
    if args.layers == 0 || args.layers > MAX_POSES {
        bail!("--layers must be in [1, {MAX_POSES}] (got {})", args.layers);
    }
    check_range("--sigma", args.sigma, 0.0, MAX_SIGMA)?;
    check_range("--sigma-per-metre", args.sigma_per_metre, 0.0, MAX_SIGMA)?;
    // The robot errors are standard deviations; beyond these bounds a perturbed robot is noise.
    check_range(
        "--track-misalignment-deg",
        args.track_misalignment_deg,
        0.0,
        90.0,
    )?;
    check_range("--scale-error", args.scale_error, 0.0, 0.5)?;
    for (option, v) in [
        ("--length-error", args.length_error),
        ("--length-spread", args.length_spread),
        ("--cart-joint-error", args.cart_joint_error),
        ("--joint-offset", args.joint_offset),
    ] {
        check_range(option, v, 0.0, 1.0)?;
    }
    for (option, v) in [
        ("--tracker-yaw-deg", args.tracker_yaw_deg),
        ("--tracker-elevation-deg", args.tracker_elevation_deg),
        ("--tracker-roll-deg", args.tracker_roll_deg),
    ] {
        check_range(option, v, -360.0, 360.0)?;
    }
    let min = parse_vec3(&args.min).context("--min")?;
    let max = parse_vec3(&args.max).context("--max")?;
    if (0..3).any(|i| min[i] > max[i]) {
        bail!(
            "--min must not exceed --max on any axis (min {}, max {})",
            args.min,
            args.max
        );
    }
    let nominal = args.robot.load()?;
    let errors = TrueRobotErrors {
        track_misalignment_deg: args.track_misalignment_deg,
        scale: args.scale_error,
        link_length: args.length_error,
        link_length_spread: args.length_spread,
        cart_joint: args.cart_joint_error,
        joint_offset: args.joint_offset,
    };
    let truth = match &args.true_robot {
        Some(spec) => load_robot(spec)?,
        None => perturb(&nominal, &errors, args.error_seed).context("perturbing the robot")?,
    };
    let tracker = TrackerFrame::from_angles_deg(
        args.tracker_yaw_deg,
        args.tracker_elevation_deg,
        args.tracker_roll_deg,
        parse_vec3(&args.tracker_offset).context("--tracker-offset")?,
    );
    let options = CampaignOptions {
        poses: args.poses,
        layers: args.layers,
        min,
        max,
        noise: Noise {
            sigma: args.sigma,
            per_metre: args.sigma_per_metre,
        },
        seed: args.seed,
        record_orientation: args.orientation,
    };
    let mut campaign = generate(
        &truth,
        &ChainModel::nonparallel(&nominal),
        &tracker,
        &options,
    )?;
    let design = match args.design {
        Some(n) => Some(design_campaign(&nominal, &mut campaign, n)?),
        None => None,
    };
    let truth_tracker = tracker
        .transform_robot(&truth)
        .context("expressing the true robot in the tracker frame")?;
    let toml = truth_tracker.to_toml_string();
    Robot::from_toml_str(&toml).context("the true robot file does not reload")?;
    let csv_path = args.out.join("measurements.csv");
    let robot_path = args.out.join("true_robot.toml");
    let json_path = args.out.join("campaign.json");
    // Each file is written atomically (the directory is created by the first write).
    write_text(&csv_path, &to_csv(&campaign.measurements))?;
    write_text(&robot_path, &toml)?;
    let info = serde_json::json!({
        "nominal": nominal.params().name,
        "true_robot_file": "true_robot.toml (the true robot expressed in the tracker frame)",
        "errors": errors,
        "error_seed": args.error_seed,
        "tracker_frame": tracker,
        "options": options,
        "poses": campaign.measurements.len(),
        "skipped": campaign.skipped,
        "noise_floor_mean_mm": noise_floor_mean(args.sigma) * 1e3,
        "design": design,
    });
    gantry_tau_report::write_json(&json_path, &info)?;
    if args.json {
        return crate::json::print(&serde_json::json!({
            "robot": nominal.params().name,
            "true_robot": args.true_robot,
            "poses": campaign.measurements.len(),
            "skipped": campaign.skipped,
            "sigma_m": args.sigma,
            "sigma_per_metre": args.sigma_per_metre,
            "noise_floor_mean_mm": noise_floor_mean(args.sigma) * 1e3,
            "design": design,
            "measurements": csv_path.display().to_string(),
            "true_robot_file": robot_path.display().to_string(),
            "campaign_file": json_path.display().to_string(),
        }));
    }
    if let Some(d) = &design {
        print_design(d);
    }
    println!(
        "wrote {} poses ({} skipped) to {}, the true robot (tracker frame) to {}",
        campaign.measurements.len(),
        campaign.skipped,
        csv_path.display(),
        robot_path.display()
    );
    Ok(())
}

/// Keeps the `n` poses of `campaign` chosen by D-optimal design for the general model of
/// `nominal` (the candidates' measurement noise stays as drawn: the same as measuring them).
fn design_campaign(nominal: &Robot, campaign: &mut Campaign, n: usize) -> Result<Design> {
    let candidates = campaign.measurements.len();
    if n == 0 || n > candidates {
        bail!("--design must be in [1, {candidates}] (the candidates from --poses; got {n})");
    }
    let q: Vec<_> = campaign
        .measurements
        .measurements
        .iter()
        .map(|m| m.q)
        .collect();
    let design = design_general(
        nominal,
        &q,
        n,
        &PriorSigmas::default(),
        &DesignOptions::default(),
    )
    .context("designing the calibration poses")?;
    campaign.measurements.measurements = keep(&campaign.measurements.measurements, &design);
    campaign.true_tcp = keep(&campaign.true_tcp, &design);
    campaign.sigma = keep(&campaign.sigma, &design);
    Ok(design)
}

fn keep<T: Copy>(v: &[T], design: &Design) -> Vec<T> {
    design.selected.iter().map(|&k| v[k]).collect()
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
