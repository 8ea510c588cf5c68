//! The base data of the newer targets ([`Data`]): one campaign and one excitation log per
//! sample robot.

use crate::targets::mid_stroke;
use gantry_tau::calibration::{
    CampaignOptions, Measurement, TrackerFrame, TrueRobotErrors, generate, perturb,
};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot};
use gantry_tau::{Model, ModelKind};

/// Poses of each robot's base campaign.
const CAMPAIGN_POSES: usize = 120;

/// Rate and length of each robot's base excitation log.
const LOG_RATE: f64 = 500.0;

pub(super) const LOG_SAMPLES: usize = 1000;

/// The base data of the new targets, per sample robot.
pub struct Data {
    /// A campaign with orientations on a perturbed robot (empty when it could not be made).
    pub(super) campaigns: Vec<Vec<Measurement>>,
    /// An excitation log (exact states and the general model's forces).
    pub(super) logs: Vec<Log>,
}

/// Exact states and forces of a multi-sine cart motion, at [`LOG_RATE`].
pub(super) struct Log {
    pub(super) time: Vec<f64>,
    pub(super) q: Vec<Vec3>,
    pub(super) qd: Vec<Vec3>,
    pub(super) qdd: Vec<Vec3>,
    pub(super) tau: Vec<Vec3>,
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
