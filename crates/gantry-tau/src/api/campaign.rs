//! `gantry-tau campaign`: a synthetic laser-tracker measurement campaign, optionally reduced
//! to a D-optimal pose design (`--design N`).
//!
//! Poses are commanded by the nominal robot's non-parallel model and measured on the true
//! robot (a given one, or the nominal one perturbed) through the tracker frame. The files
//! (`measurements.csv`, tracker frame; `true_robot.toml`, the true robot in the tracker frame;
//! `campaign.json`) are [`OutputFile`]s under [`CampaignOptions::out`].

use serde::{Deserialize, Serialize};

use super::OutputFile;
use super::failure::{Failure, OrFail, check_range};
use crate::calibration::design::{Design, DesignOptions, design_d_optimal, design_general};
use crate::calibration::track_maps::identification_jacobian_with_maps;
use crate::calibration::validation::noise_floor_mean;
use crate::calibration::{
    Campaign, CampaignOptions as GenerateOptions, MAX_POSES, MAX_SIGMA, Noise, PriorSigmas,
    TrackBends, TrackerFrame, TrueRobotErrors, bend_tracks, generate, perturb, to_csv,
};
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot, WorkRegion};

/// Options of `campaign` (the CLI's names and defaults; lengths in m, angles in degrees,
/// robot frame).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CampaignOptions {
    /// The true robot as the user named it (file or sample; the front-end loads it into
    /// [`CampaignRequest::true_robot`]); `None`: the nominal robot perturbed.
    pub true_robot: Option<String>,
    /// Number of poses.
    pub poses: usize,
    /// Number of layers (constant Z), same pattern on each.
    pub layers: usize,
    /// Lower corner of the TCP box, m; `None`: the robot's ([`WorkRegion::campaign_box`]:
    /// the Gantry-Tau's (0, 2.0, −1.0), or that box moved to the robot's home pose and
    /// scaled to its size).
    pub min: Option<[f64; 3]>,
    /// Upper corner of the TCP box, m; `None`: the robot's (the Gantry-Tau's
    /// (1.5, 2.6, −0.4)).
    pub max: Option<[f64; 3]>,
    /// Tracker noise σ (isotropic Gaussian), m.
    pub sigma: f64,
    /// Distance-dependent noise: σ = sigma + sigma_per_metre · distance to the tracker.
    pub sigma_per_metre: f64,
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
    /// Extra length error σ per individual link, m (breaks the parallelograms).
    pub length_spread: f64,
    /// Cart-joint position error σ per cluster and component, m.
    pub cart_joint_error: f64,
    /// Encoder zero offset σ per track, m.
    pub joint_offset: f64,
    /// Tracker frame yaw relative to the robot, degrees.
    pub tracker_yaw_deg: f64,
    /// Tracker frame elevation, degrees.
    pub tracker_elevation_deg: f64,
    /// Tracker frame roll, degrees.
    pub tracker_roll_deg: f64,
    /// Robot-frame origin in tracker coordinates, m.
    pub tracker_offset: [f64; 3],
    /// Record the plate orientation (rx,ry,rz columns).
    pub orientation: bool,
    /// Keep only N of the candidate poses, chosen by greedy D-optimal design for the general
    /// model's calibration (the nominal robot's identification Jacobian, default prior σ's).
    pub design: Option<usize>,
    /// With `design`: include the gauge-free coordinates of per-track error maps with this
    /// many knots (prior σ 50 µm each) in the design's Jacobian, so that the poses determine
    /// the maps of `calibrate --track-maps` too.
    pub design_track_maps: Option<usize>,
    /// Bend the true robot's tracks ([`crate::calibration::bend_tracks`], seeded by
    /// `error_seed`): sag, lateral waviness and pitch error, m each (`None`: straight tracks).
    pub track_bends: Option<[f64; 3]>,
    /// Output directory of the files.
    pub out: String,
}

impl Default for CampaignOptions {
    fn default() -> Self {
        Self {
            true_robot: None,
            poses: 779,
            layers: 12,
            min: None,
            max: None,
            sigma: 25e-6,
            sigma_per_metre: 0.0,
            seed: 1,
            error_seed: 7,
            track_misalignment_deg: 0.1,
            scale_error: 2e-4,
            length_error: 0.3e-3,
            length_spread: 0.0,
            cart_joint_error: 0.3e-3,
            joint_offset: 0.3e-3,
            tracker_yaw_deg: 1.6,
            tracker_elevation_deg: 0.05,
            tracker_roll_deg: 0.02,
            tracker_offset: [2.0, -0.5, 0.3],
            orientation: false,
            design: None,
            design_track_maps: None,
            track_bends: None,
            out: String::new(),
        }
    }
}

impl CampaignOptions {
    /// The ranges of the counts, σ's and angles (the robot errors are standard deviations;
    /// beyond these bounds a perturbed robot is noise).
    ///
    /// # Errors
    /// The first option out of its range (usage for the σ's and angles, invalid for the
    /// counts).
    pub fn check(&self) -> Result<(), Failure> {
        if self.poses == 0 || self.poses > MAX_POSES {
            return Err(Failure::Invalid(format!(
                "--poses must be in [1, {MAX_POSES}] (got {})",
                self.poses
            )));
        }
        if self.layers == 0 || self.layers > MAX_POSES {
            return Err(Failure::Invalid(format!(
                "--layers must be in [1, {MAX_POSES}] (got {})",
                self.layers
            )));
        }
        check_range("--sigma", self.sigma, 0.0, MAX_SIGMA)?;
        check_range("--sigma-per-metre", self.sigma_per_metre, 0.0, MAX_SIGMA)?;
        let deg = self.track_misalignment_deg;
        check_range("--track-misalignment-deg", deg, 0.0, 90.0)?;
        check_range("--scale-error", self.scale_error, 0.0, 0.5)?;
        for (option, v) in [
            ("--length-error", self.length_error),
            ("--length-spread", self.length_spread),
            ("--cart-joint-error", self.cart_joint_error),
            ("--joint-offset", self.joint_offset),
        ] {
            check_range(option, v, 0.0, 1.0)?;
        }
        for (option, v) in [
            ("--tracker-yaw-deg", self.tracker_yaw_deg),
            ("--tracker-elevation-deg", self.tracker_elevation_deg),
            ("--tracker-roll-deg", self.tracker_roll_deg),
        ] {
            check_range(option, v, -360.0, 360.0)?;
        }
        if let Some(k) = self.design_track_maps {
            if self.design.is_none() {
                return Err(Failure::Invalid(
                    "--design-track-maps needs --design".into(),
                ));
            }
            if !(2..=200).contains(&k) {
                return Err(Failure::Invalid(format!(
                    "--design-track-maps must be in [2, 200] knots (got {k})"
                )));
            }
        }
        if let Some(b) = self.track_bends {
            for (option, v) in ["sag", "waviness", "pitch"].iter().zip(b) {
                check_range(&format!("--track-bends ({option})"), v, 0.0, 0.05)?;
            }
        }
        Ok(())
    }

    fn errors(&self) -> TrueRobotErrors {
        TrueRobotErrors {
            track_misalignment_deg: self.track_misalignment_deg,
            scale: self.scale_error,
            link_length: self.length_error,
            link_length_spread: self.length_spread,
            cart_joint: self.cart_joint_error,
            joint_offset: self.joint_offset,
        }
    }

    /// The box of the poses: the options' corners, the robot's where not given.
    fn pose_box(&self, robot: &Robot) -> [Vec3; 2] {
        let [lo, hi] = WorkRegion::of(robot).campaign_box();
        [
            self.min.map_or(lo, Vec3::from),
            self.max.map_or(hi, Vec3::from),
        ]
    }

    fn generate_options(&self, [min, max]: [Vec3; 2]) -> GenerateOptions {
        GenerateOptions {
            poses: self.poses,
            layers: self.layers,
            min,
            max,
            noise: Noise {
                sigma: self.sigma,
                per_metre: self.sigma_per_metre,
            },
            seed: self.seed,
            record_orientation: self.orientation,
        }
    }
}

/// `campaign`: the nominal robot, the true robot (when given) and the options.
#[derive(Debug, Clone)]
pub struct CampaignRequest {
    /// The nominal robot (commands the poses; perturbed into the true robot).
    pub robot: Robot,
    /// The true robot, robot frame (`None`: the nominal one perturbed).
    pub true_robot: Option<Robot>,
    /// Options.
    pub options: CampaignOptions,
}

/// The result of `campaign`.
#[derive(Debug, Clone, Serialize)]
pub struct CampaignResult {
    /// `campaign.json`'s path.
    pub campaign_file: String,
    /// The design (`--design`), else `null`.
    pub design: Option<Design>,
    /// `measurements.csv`'s path.
    pub measurements: String,
    /// The mean TCP error of a perfect model under the noise, mm.
    #[serde(rename = "noise_floor_mean_mm", serialize_with = "super::units::mm")]
    pub noise_floor_mean: f64,
    /// Poses measured.
    pub poses: usize,
    /// The nominal robot's name.
    pub robot: String,
    /// σ, m.
    pub sigma_m: f64,
    /// σ per metre of distance (m/m).
    pub sigma_per_metre: f64,
    /// Grid points skipped (no nominal IK or no true FK).
    pub skipped: usize,
    /// The true robot as the user named it, else `null`.
    pub true_robot: Option<String>,
    /// `true_robot.toml`'s path.
    pub true_robot_file: String,
    /// The campaign (measurements in the tracker frame).
    #[serde(skip)]
    pub campaign: Campaign,
    /// The three files.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// `campaign`.
///
/// # Errors
/// An option out of range, a box with `min > max`, a robot that cannot be perturbed, no pose
/// reachable, a design size outside the candidates.
pub fn campaign(request: &CampaignRequest) -> Result<CampaignResult, Failure> {
    let (nominal, o) = (&request.robot, &request.options);
    o.check()?;
    let pose_box = o.pose_box(nominal);
    let [min, max] = pose_box;
    if (0..3).any(|i| min[i] > max[i]) {
        return Err(Failure::Invalid(format!(
            "--min must not exceed --max on any axis (min {:?}, max {:?})",
            <[f64; 3]>::from(min),
            <[f64; 3]>::from(max)
        )));
    }
    let errors = o.errors();
    let truth = match &request.true_robot {
        Some(r) => r.clone(),
        None => perturb(nominal, &errors, o.error_seed).or_fail_with(|| "perturbing the robot")?,
    };
    let truth = match o.track_bends {
        Some([sag, waviness, pitch]) => {
            let bends = TrackBends {
                sag_m: sag,
                waviness_m: waviness,
                pitch_m: pitch,
                ..TrackBends::default()
            };
            bend_tracks(&truth, &bends, o.error_seed).or_fail_with(|| "bending the tracks")?
        }
        None => truth,
    };
    let [x, y, z] = o.tracker_offset;
    let tracker = TrackerFrame::from_angles_deg(
        o.tracker_yaw_deg,
        o.tracker_elevation_deg,
        o.tracker_roll_deg,
        Vec3::new(x, y, z),
    );
    let options = o.generate_options(pose_box);
    let mut campaign = generate(
        &truth,
        &ChainModel::nonparallel(nominal),
        &tracker,
        &options,
    )
    .or_fail()?;
    let design = match o.design {
        Some(n) => Some(design_campaign(
            nominal,
            &mut campaign,
            n,
            o.design_track_maps,
        )?),
        None => None,
    };
    let toml = tracker
        .transform_robot(&truth)
        .or_fail_with(|| "expressing the true robot in the tracker frame")?
        .to_toml_string();
    Robot::from_toml_str(&toml).or_fail_with(|| "the true robot file does not reload")?;
    let path = |name: &str| {
        std::path::Path::new(&o.out)
            .join(name)
            .display()
            .to_string()
    };
    let info = serde_json::json!({
        "nominal": nominal.params().name,
        "true_robot_file": "true_robot.toml (the true robot expressed in the tracker frame)",
        "errors": errors,
        "error_seed": o.error_seed,
        "tracker_frame": tracker,
        "options": options,
        "poses": campaign.measurements.len(),
        "skipped": campaign.skipped,
        "noise_floor_mean_mm": noise_floor_mean(o.sigma) * 1e3,
        "design": design,
    });
    let files = vec![
        OutputFile {
            path: path("measurements.csv"),
            contents: to_csv(&campaign.measurements),
        },
        OutputFile {
            path: path("true_robot.toml"),
            contents: toml,
        },
        OutputFile {
            path: path("campaign.json"),
            contents: serde_json::to_string_pretty(&info).or_fail()? + "\n",
        },
    ];
    Ok(CampaignResult {
        campaign_file: path("campaign.json"),
        design,
        measurements: path("measurements.csv"),
        noise_floor_mean: noise_floor_mean(o.sigma),
        poses: campaign.measurements.len(),
        robot: nominal.params().name.clone(),
        sigma_m: o.sigma,
        sigma_per_metre: o.sigma_per_metre,
        skipped: campaign.skipped,
        true_robot: o.true_robot.clone(),
        true_robot_file: path("true_robot.toml"),
        campaign,
        files,
    })
}

/// Keeps the `n` poses of `campaign` chosen by D-optimal design for the general model of
/// `nominal` (the candidates' measurement noise stays as drawn: the same as measuring them).
/// Prior σ of a map coordinate in a design with maps, m.
const DESIGN_MAP_SIGMA: f64 = 50e-6;

fn design_campaign(
    nominal: &Robot,
    campaign: &mut Campaign,
    n: usize,
    maps: Option<usize>,
) -> Result<Design, Failure> {
    let candidates = campaign.measurements.len();
    if n == 0 || n > candidates {
        return Err(Failure::Invalid(format!(
            "--design must be in [1, {candidates}] (the candidates from --poses; got {n})"
        )));
    }
    let q: Vec<_> = campaign
        .measurements
        .measurements
        .iter()
        .map(|m| m.q)
        .collect();
    let design = match maps {
        None => design_general(
            nominal,
            &q,
            n,
            &PriorSigmas::default(),
            &DesignOptions::default(),
        ),
        Some(knots) => identification_jacobian_with_maps(
            nominal,
            &q,
            &PriorSigmas::default(),
            knots,
            DESIGN_MAP_SIGMA,
        )
        .map_err(Into::into)
        .and_then(|j| design_d_optimal(&j, 3, n, &DesignOptions::default())),
    }
    .or_fail_with(|| "designing the calibration poses")?;
    campaign.measurements.measurements = keep(&campaign.measurements.measurements, &design);
    campaign.true_tcp = keep(&campaign.true_tcp, &design);
    campaign.sigma = keep(&campaign.sigma, &design);
    Ok(design)
}

fn keep<T: Copy>(v: &[T], design: &Design) -> Vec<T> {
    design.selected.iter().map(|&k| v[k]).collect()
}
