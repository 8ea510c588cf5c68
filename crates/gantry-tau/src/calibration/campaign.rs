//! Synthetic laser-tracker measurement campaigns, generated the way [Dressler2007, Sec. III-A]
//! measured the prototype: a pattern of TCP positions repeated on several layers, commanded through
//! the nominal model, executed by the "true" robot (general model), measured in the tracker frame
//! with noise; the *commanded* cart positions are recorded.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde::Serialize;
use thiserror::Error;

use super::data::{Measurement, MeasurementSet};
use super::frame::TrackerFrame;
use crate::error::ModelError;
use crate::kinematics::{Workspace, chain, general};
use crate::math::{Rot3, Vec3};
use crate::robot::{ChainModel, Robot};

/// The manufacturing and assembly errors of a synthetic "true" robot: standard deviations of
/// independent Gaussian errors, drawn per track or per link cluster.
///
/// With `link_length_spread = 0` (the default) every cluster stays an exact parallelogram, so
/// the true robot lies inside the non-parallel model's family (in any tracker frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrueRobotErrors {
    /// Track misalignment: each track direction is turned by $N(0, \sigma^2)$ degrees about a
    /// random axis perpendicular to it. Default 0.1°.
    pub track_misalignment_deg: f64,
    /// Track scale (encoder) error, relative: $s_i \leftarrow s_i (1 + N(0,\sigma^2))$.
    /// Default 2e-4.
    pub scale: f64,
    /// Link-length error, m, common to the links of a cluster. Default 0.3 mm.
    pub link_length: f64,
    /// Additional length error of each individual link, m (breaks the parallelograms; the plate
    /// then tilts and the per-chain models no longer fit exactly). Default 0.
    pub link_length_spread: f64,
    /// Cart-side joint position error, m, per component, common to a cluster. Default 0.3 mm.
    pub cart_joint: f64,
    /// Encoder zero offset of each track, m (the track origin moves along the track).
    /// Default 0.3 mm.
    pub joint_offset: f64,
}

impl Default for TrueRobotErrors {
    fn default() -> Self {
        Self {
            track_misalignment_deg: 0.1,
            scale: 2e-4,
            link_length: 0.3e-3,
            link_length_spread: 0.0,
            cart_joint: 0.3e-3,
            joint_offset: 0.3e-3,
        }
    }
}

fn normal(rng: &mut StdRng) -> f64 {
    rng.sample(StandardNormal)
}

/// A "true" robot: `nominal` with random errors of the sizes in `errors` (seeded, reproducible).
///
/// # Errors
/// [`ModelError`] if the perturbed description fails validation (only for absurd error sizes).
pub fn perturb(nominal: &Robot, errors: &TrueRobotErrors, seed: u64) -> Result<Robot, ModelError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut p = nominal.params().clone();
    for t in &mut p.tracks {
        let u = Vec3::from(t.direction).normalize();
        let helper = if u.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let e1 = u.cross(&helper).normalize();
        let e2 = u.cross(&e1);
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let axis = e1 * phi.cos() + e2 * phi.sin();
        let angle = (errors.track_misalignment_deg * normal(&mut rng)).to_radians();
        t.direction = (Rot3::new(axis * angle) * u).into();
        t.scale *= 1.0 + errors.scale * normal(&mut rng);
        let shift = u * (errors.joint_offset * normal(&mut rng));
        t.origin = (Vec3::from(t.origin) + shift).into();
    }
    for chain in 1..=3 {
        let dl = errors.link_length * normal(&mut rng);
        let de = Vec3::from_fn(|_, _| errors.cart_joint * normal(&mut rng));
        for l in p.links.iter_mut().filter(|l| l.chain == chain) {
            l.length += dl + errors.link_length_spread * normal(&mut rng);
            l.cart_joint = (Vec3::from(l.cart_joint) + de).into();
        }
    }
    p.name = format!("{}-true", p.name);
    p.description = format!(
        "synthetic true robot: `{}` perturbed with seed {seed} ({errors:?})",
        nominal.params().name
    );
    Robot::new(p)
}

/// `robot` with every link's cart- and plate-side joint moved by a normal error of σ `sigma`
/// (m) per component, independently per link (seeded by `seed`): its link clusters are no
/// longer parallelograms, so the plate tilts (the general model's calibration experiment;
/// [`perturb`] moves the joints of a cluster together).
///
/// # Errors
/// [`ModelError`] if the result fails validation.
pub fn perturb_joints(robot: &Robot, sigma: f64, seed: u64) -> Result<Robot, ModelError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut p = robot.params().clone();
    for l in &mut p.links {
        for a in 0..3 {
            l.cart_joint[a] += sigma * normal(&mut rng);
            l.plate_joint[a] += sigma * normal(&mut rng);
        }
    }
    Robot::new(p)
}

/// The tracker noise: isotropic Gaussian with standard deviation
/// $\sigma = \sigma_0 + \sigma_d\,|x_T|$ (distance from the tracker, at the tracker-frame origin),
/// as a tracker's maximum permissible error grows with distance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Noise {
    /// $\sigma_0$, m. Default 25 µm.
    pub sigma: f64,
    /// $\sigma_d$, m per m of distance. Default 0.
    pub per_metre: f64,
}

impl Default for Noise {
    fn default() -> Self {
        Self {
            sigma: 25e-6,
            per_metre: 0.0,
        }
    }
}

/// How to generate a campaign.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CampaignOptions {
    /// Number of poses. Default 779 (the paper).
    pub poses: usize,
    /// Number of layers (constant $Z$) with the same pattern each. Default 12 (the paper).
    pub layers: usize,
    /// Lower corner of the TCP box, robot frame, m. Default (0, 2.0, −1.0).
    pub min: Vec3,
    /// Upper corner of the TCP box, robot frame, m. Default (1.5, 2.6, −0.4).
    pub max: Vec3,
    /// Measurement noise. Default: 25 µm isotropic.
    pub noise: Noise,
    /// Random seed of the noise. Default 1.
    pub seed: u64,
    /// Record the plate orientation (`rx,ry,rz`), tracker frame. Default `false`.
    pub record_orientation: bool,
}

impl Default for CampaignOptions {
    fn default() -> Self {
        Self {
            poses: 779,
            layers: 12,
            min: Vec3::new(0.0, 2.0, -1.0),
            max: Vec3::new(1.5, 2.6, -0.4),
            noise: Noise::default(),
            seed: 1,
            record_orientation: false,
        }
    }
}

/// A generated campaign.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Campaign {
    /// The measurements (commanded $q$, noisy TCP in the tracker frame).
    pub measurements: MeasurementSet,
    /// The noise-free TCP of each measurement, tracker frame, m.
    pub true_tcp: Vec<Vec3>,
    /// The noise standard deviation of each measurement, m.
    pub sigma: Vec<f64>,
    /// Grid points skipped because the nominal IK or the true FK has no solution there.
    pub skipped: usize,
}

/// Most poses of one campaign ([`CampaignOptions::poses`]).
pub const MAX_POSES: usize = 1_000_000;
/// Largest noise σ (and σ per metre of distance) of a campaign, m (m/m).
pub const MAX_SIGMA: f64 = 1.0;

/// Why a campaign could not be generated.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// An option is invalid.
    #[error("campaign option `{option}` {reason}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// No grid point could be reached.
    #[error("no pose of the grid is reachable ({skipped} skipped)")]
    NoPoses {
        /// Points tried.
        skipped: usize,
    },
}

fn halton(mut i: usize, base: usize) -> f64 {
    let mut f = 1.0;
    let mut r = 0.0;
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r
}

/// The TCP grid, robot frame: `layers` planes of constant $Z$ evenly spaced in `[min.z, max.z]`,
/// each with the same pattern of $\lceil$`poses`/`layers`$\rceil$ points (a Halton sequence in
/// bases 2 and 3 over the $XY$ rectangle); the last layer is cut so that there are `poses` points.
#[must_use]
pub fn grid(options: &CampaignOptions) -> Vec<Vec3> {
    let layers = options.layers.max(1);
    let per_layer = options.poses.div_ceil(layers);
    let (lo, hi) = (options.min, options.max);
    let mut pts = Vec::with_capacity(options.poses.min(MAX_POSES));
    for l in 0..layers {
        let z = if layers == 1 {
            0.5 * (lo.z + hi.z)
        } else {
            lo.z + (hi.z - lo.z) * l as f64 / (layers - 1) as f64
        };
        for k in 0..per_layer {
            if pts.len() == options.poses {
                return pts;
            }
            let x = lo.x + (hi.x - lo.x) * halton(k + 1, 2);
            let y = lo.y + (hi.y - lo.y) * halton(k + 1, 3);
            pts.push(Vec3::new(x, y, z));
        }
    }
    pts
}

/// Generates a campaign: for each grid point (robot frame) the commanded $q$ by the closed-form
/// IK of `commanded` (the nominal model), the actual plate pose by the general model's forward
/// kinematics of `true_robot` ([`general::forward`]), the TCP mapped into the tracker frame by
/// `tracker`, plus noise. Seeded by `options.seed`: the same inputs give the same campaign.
///
/// # Errors
/// [`CampaignError::InvalidOption`] for zero or more than [`MAX_POSES`] poses, a noise outside
/// `[0, MAX_SIGMA]`, a non-finite box or one with `min > max` on an axis;
/// [`CampaignError::NoPoses`] when no grid point is reachable.
pub fn generate(
    true_robot: &Robot,
    commanded: &ChainModel,
    tracker: &TrackerFrame,
    options: &CampaignOptions,
) -> Result<Campaign, CampaignError> {
    if options.poses == 0 || options.layers == 0 {
        return Err(CampaignError::InvalidOption {
            option: "poses/layers",
            reason: "must be > 0",
        });
    }
    if options.poses > MAX_POSES {
        return Err(CampaignError::InvalidOption {
            option: "poses",
            reason: "must be <= 1000000 (MAX_POSES)",
        });
    }
    let n = options.noise;
    let bounded = |s: f64| (0.0..=MAX_SIGMA).contains(&s);
    if !(bounded(n.sigma) && bounded(n.per_metre)) {
        return Err(CampaignError::InvalidOption {
            option: "noise",
            reason: "must be in [0, 1] m (MAX_SIGMA)",
        });
    }
    if !(options.min.iter().chain(options.max.iter())).all(|v| v.is_finite()) {
        return Err(CampaignError::InvalidOption {
            option: "workspace",
            reason: "must be finite",
        });
    }
    if (0..3).any(|i| options.min[i] > options.max[i]) {
        return Err(CampaignError::InvalidOption {
            option: "workspace",
            reason: "min must not exceed max on any axis",
        });
    }
    let mut rng = StdRng::seed_from_u64(options.seed);
    let mut out = Campaign {
        measurements: MeasurementSet::default(),
        true_tcp: Vec::new(),
        sigma: Vec::new(),
        skipped: 0,
    };
    let mut workspace = Workspace::default();
    for x in grid(options) {
        let Ok(q) = chain::inverse(commanded, &x) else {
            out.skipped += 1;
            continue;
        };
        let Ok(state) = general::forward(true_robot, &q, &mut workspace) else {
            out.skipped += 1;
            continue;
        };
        let tcp = tracker.point(&state.tcp(true_robot));
        let sigma = n.sigma + n.per_metre * tcp.norm();
        let noise = Vec3::from_fn(|_, _| normal(&mut rng)) * sigma;
        let weight = if sigma > 0.0 && n.per_metre > 0.0 && n.sigma > 0.0 {
            (n.sigma / sigma).powi(2)
        } else {
            1.0
        };
        let orientation = options.record_orientation.then(|| {
            let r = tracker.rotation * state.pose().rotation * tracker.rotation.inverse();
            r.scaled_axis()
        });
        out.measurements.measurements.push(Measurement {
            q,
            tcp: tcp + noise,
            weight,
            orientation,
            axis_sigma: None,
        });
        out.true_tcp.push(tcp);
        out.sigma.push(sigma);
    }
    if out.true_tcp.is_empty() {
        return Err(CampaignError::NoPoses {
            skipped: out.skipped,
        });
    }
    Ok(out)
}

/// Bent tracks for a synthetic "true" robot ([`bend_tracks`]): the sizes of three smooth
/// errors per track over its stroke $[q_0, q_1]$, $\xi = (q - q_0)/(q_1 - q_0)$; each size is
/// drawn per track in $[0.8, 1.2]$ times the value given, each phase uniformly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrackBends {
    /// Sag between supports at the stroke's ends, $e_w = -a\sin(\pi\xi)$, m. Default 80 µm.
    pub sag_m: f64,
    /// Lateral waviness $e_v = a\sin(2\pi k\xi + \varphi)$, m. Default 100 µm.
    pub waviness_m: f64,
    /// Periods $k$ of the waviness over the stroke. Default 3.
    pub waviness_periods: f64,
    /// Pitch (positioning) error $e_\parallel = a(0.6\sin(3\pi\xi + \varphi) + 0.4(2\xi - 1)^2)$,
    /// m. Default 200 µm.
    pub pitch_m: f64,
}

impl Default for TrackBends {
    fn default() -> Self {
        Self {
            sag_m: 80e-6,
            waviness_m: 100e-6,
            waviness_periods: 3.0,
            pitch_m: 200e-6,
        }
    }
}

/// Coefficients of the truth maps of [`bend_tracks`] (many: the truth is not in the fit's
/// spline space).
const TRUTH_MAP_COEFFICIENTS: usize = 67;

/// `robot` with bent tracks ([`TrackBends`], seeded by `seed`): each track gets an error map
/// ([`crate::robot::track_map`]) over its stroke whose coefficients are the shapes at the
/// Greville abscissae (the shapes smoothed by the cubic B-spline, at 64 intervals by less than
/// 0.2 % of their size).
///
/// # Errors
/// [`ModelError`] if the result fails validation (bends over 0.1 m).
pub fn bend_tracks(robot: &Robot, bends: &TrackBends, seed: u64) -> Result<Robot, ModelError> {
    use crate::robot::track_map::{TrackMapParams, UniformBasis};
    use std::f64::consts::PI;
    let mut rng = StdRng::seed_from_u64(seed);
    let mut p = robot.params().clone();
    for t in &mut p.tracks {
        let [q0, q1] = t.stroke;
        let basis = UniformBasis::new(q0, q1, TRUTH_MAP_COEFFICIENTS);
        let mut size = || rng.random_range(0.8..1.2);
        let (sag, wave, pitch) = (
            bends.sag_m * size(),
            bends.waviness_m * size(),
            bends.pitch_m * size(),
        );
        let (phase_w, phase_p) = (
            rng.random_range(0.0..2.0 * PI),
            rng.random_range(0.0..2.0 * PI),
        );
        let xi = |j: usize| (basis.greville(j) - q0) / (q1 - q0);
        let shape = |f: &dyn Fn(f64) -> f64| (0..basis.len()).map(|j| f(xi(j))).collect();
        t.error_map = Some(TrackMapParams {
            q_range: t.stroke,
            along_m: shape(&|x| {
                pitch * (0.6 * (3.0 * PI * x + phase_p).sin() + 0.4 * (2.0 * x - 1.0).powi(2))
            }),
            across_v_m: shape(&|x| wave * (2.0 * PI * bends.waviness_periods * x + phase_w).sin()),
            across_w_m: shape(&|x| -sag * (PI * x).sin()),
        });
    }
    p.description = format!("{} + bent tracks (seed {seed}, {bends:?})", p.description);
    Robot::new(p)
}
