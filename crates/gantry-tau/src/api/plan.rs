//! `gantry-tau plan`: the time-optimal motion along a path within the drives' limits
//! ([`crate::motion`]).
//!
//! [`PlanRequest`] (the robot, the path, the limits, the options) in, [`Planned`] out: the
//! duration, the worst sample of every limit, the refinement rounds, and the files of `--out`:
//! `trajectory.csv` (`t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3` at the control rate, what
//! `simulate --trajectory-file` runs), `forces.csv` (the forces and speeds of every sample) and
//! `phase.csv` (the phase plane: $\dot s$ of the plan and of the maximum-velocity curve, and the
//! active limit, per grid node). Robot frame, SI units.

mod csv;
mod spec;

use serde::{Deserialize, Serialize};

pub use spec::{PathSpec, describe, read_points};

use super::OutputFile;
use super::failure::{Failure, OrFail};
use super::simulate::PerCart;
use crate::dynamics::Friction;
use crate::motion::plan::{NodeOut, Sample, Worst};
use crate::motion::{Limits, PlanOptions};
use crate::robot::Robot;

/// What the drives allow (`--velocity`, `--acceleration`, `--force`, `--tcp-speed`), per cart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitOptions {
    /// Cart velocity, m/s: one value or three. Default 1.5.
    pub velocity: PerCart,
    /// Cart acceleration, m/s². Default 15.
    pub acceleration: PerCart,
    /// Actuator force, N. Default 500.
    pub force: PerCart,
    /// TCP speed, m/s (default none).
    pub tcp_speed: Option<f64>,
    /// Plan to this fraction of `force` (0 < margin ≤ 1; default 1), so that a feedback
    /// controller keeps the rest.
    pub force_margin: f64,
    /// Include the robot file's `[friction]` (viscous and Coulomb) in the forces.
    pub friction: bool,
}

impl Default for LimitOptions {
    fn default() -> Self {
        Self {
            velocity: PerCart::One(1.5),
            acceleration: PerCart::One(15.0),
            force: PerCart::One(500.0),
            tcp_speed: None,
            force_margin: 1.0,
            friction: false,
        }
    }
}

/// `plan`: the robot, the path, the limits and the options.
#[derive(Debug, Clone)]
pub struct PlanRequest {
    /// The robot (its general model: the calibrated geometry, masses, friction).
    pub robot: Robot,
    /// The path.
    pub path: PathSpec,
    /// The limits.
    pub limits: LimitOptions,
    /// Grid, control rate, rounds.
    pub options: PlanOptions,
}

/// The result of `plan` (its serialisation is `plan --json`, `docs/json.md`).
#[derive(Debug, Clone, Serialize)]
pub struct Planned {
    /// The robot's name.
    pub robot: String,
    /// The path in a few words.
    pub path: String,
    /// Path length, m.
    pub length_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Control rate of the samples, Hz.
    pub rate_hz: f64,
    /// Samples written.
    pub samples: usize,
    /// Arc lengths where the motion stops (unblended corners), m.
    pub stops_m: Vec<f64>,
    /// Rounds of solve and check, and the duration after each (s).
    pub rounds: usize,
    /// Duration after each round, s.
    pub round_durations_s: Vec<f64>,
    /// The limits planned to (the force after the margin).
    #[serde(serialize_with = "limits_json")]
    pub limits: Limits,
    /// The friction included in the forces (`null`: none).
    #[serde(serialize_with = "friction_json")]
    pub friction: Option<Friction>,
    /// The worst sample of every limit, as value / limit.
    pub worst: Worst,
    /// Peak |q̇| per cart, m/s.
    pub peak_velocity_m_s: [f64; 3],
    /// Peak |q̈| per cart, m/s².
    pub peak_acceleration_m_s2: [f64; 3],
    /// Peak |τ| per cart, N.
    pub peak_force_n: [f64; 3],
    /// Peak |Δq̈/Δt| between consecutive samples per cart, m/s³ (the jerk the drives see at the
    /// control rate; the plan's acceleration switches between samples).
    pub peak_jerk_m_s3: [f64; 3],
    /// Notes on the input (ignored G-code words, …).
    pub notes: Vec<String>,
    /// The samples.
    #[serde(skip)]
    pub trajectory: Vec<Sample>,
    /// The phase plane.
    #[serde(skip)]
    pub nodes: Vec<NodeOut>,
    /// `trajectory.csv`, `forces.csv`, `phase.csv`.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// [`Limits`] under the keys of `docs/json.md` (its friction is [`Planned::friction`]).
fn limits_json<S: serde::Serializer>(l: &Limits, s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Json {
        velocity_m_s: [f64; 3],
        acceleration_m_s2: [f64; 3],
        force_n: [f64; 3],
        tcp_speed_m_s: Option<f64>,
    }
    Json {
        velocity_m_s: l.velocity,
        acceleration_m_s2: l.acceleration,
        force_n: l.force,
        tcp_speed_m_s: l.tcp_speed,
    }
    .serialize(s)
}

/// [`Friction`] under the keys of `docs/json.md`.
fn friction_json<S: serde::Serializer>(f: &Option<Friction>, s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Json {
        viscous_n_s_per_m: [f64; 3],
        coulomb_n: [f64; 3],
        smoothing_velocity_m_s: f64,
    }
    f.map(|f| Json {
        viscous_n_s_per_m: f.viscous,
        coulomb_n: f.coulomb,
        smoothing_velocity_m_s: f.smoothing_velocity,
    })
    .serialize(s)
}

/// The trajectory's columns, for Python.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectoryColumns {
    /// Time, s.
    pub t: Vec<f64>,
    /// Arc length, m.
    pub s: Vec<f64>,
    /// $\dot s$, m/s.
    pub sd: Vec<f64>,
    /// Cart positions, m.
    pub q: Vec<[f64; 3]>,
    /// Cart velocities, m/s.
    pub qd: Vec<[f64; 3]>,
    /// Cart accelerations, m/s².
    pub qdd: Vec<[f64; 3]>,
    /// Actuator forces, N.
    pub tau: Vec<[f64; 3]>,
    /// TCP speed, m/s.
    pub tcp_speed: Vec<f64>,
}

/// The phase plane as columns, for Python: per grid node `s` (m), `sd` and `sd_max` (m/s) and
/// the `active` limit's name.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseColumns {
    /// Arc length, m.
    pub s: Vec<f64>,
    /// $\dot s$ of the plan, m/s.
    pub sd: Vec<f64>,
    /// $\dot s$ of the maximum-velocity curve, m/s.
    pub sd_max: Vec<f64>,
    /// The limit that bounds the motion at the node ([`crate::motion::topp::Limit::name`]).
    pub active: Vec<String>,
}

/// A [`Planned`] as Python shows it: the keys of `plan --json`, the trajectory's columns and
/// the phase plane's.
#[derive(Debug, Clone, Serialize)]
pub struct PlannedWithTrajectory<'a> {
    /// The `--json` object.
    #[serde(flatten)]
    pub planned: &'a Planned,
    /// The samples, as columns.
    pub trajectory: TrajectoryColumns,
    /// The grid nodes, as columns.
    pub phase: PhaseColumns,
}

impl Planned {
    /// The result with its trajectory and phase plane, as Python shows it.
    #[must_use]
    pub fn with_trajectory(&self) -> PlannedWithTrajectory<'_> {
        let s = &self.trajectory;
        let col = |f: fn(&Sample) -> [f64; 3]| s.iter().map(f).collect();
        PlannedWithTrajectory {
            planned: self,
            trajectory: TrajectoryColumns {
                t: s.iter().map(|x| x.t).collect(),
                s: s.iter().map(|x| x.s).collect(),
                sd: s.iter().map(|x| x.sd).collect(),
                q: col(|x| x.q.into()),
                qd: col(|x| x.qd.into()),
                qdd: col(|x| x.qdd.into()),
                tau: col(|x| x.tau.into()),
                tcp_speed: s.iter().map(|x| x.tcp_speed).collect(),
            },
            phase: PhaseColumns {
                s: self.nodes.iter().map(|n| n.s).collect(),
                sd: self.nodes.iter().map(|n| n.sd).collect(),
                sd_max: self.nodes.iter().map(|n| n.sd_max).collect(),
                active: self.nodes.iter().map(|n| n.active.name()).collect(),
            },
        }
    }
}

fn limits_of(request: &PlanRequest) -> Result<Limits, Failure> {
    let l = &request.limits;
    if !(l.force_margin.is_finite() && l.force_margin > 0.0 && l.force_margin <= 1.0) {
        return Err(Failure::Usage(format!(
            "force_margin must be in (0, 1] (got {})",
            l.force_margin
        )));
    }
    let friction = if l.friction {
        let f = request.robot.params().friction.as_ref().ok_or_else(|| {
            Failure::Usage(format!(
                "friction: the robot `{}` has no [friction] section",
                request.robot.params().name
            ))
        })?;
        Some(Friction::from(f))
    } else {
        None
    };
    Ok(Limits {
        velocity: l.velocity.values(),
        acceleration: l.acceleration.values(),
        force: l.force.values().map(|f| f * l.force_margin),
        tcp_speed: l.tcp_speed,
        friction,
    })
}

/// Runs `gantry-tau plan`.
///
/// # Errors
/// [`Failure::Usage`] for options out of range; the planner's [`crate::motion::PlanError`]
/// (a malformed path or limit, the kinematics failing along the path, no feasible motion).
pub fn plan(request: &PlanRequest) -> Result<Planned, Failure> {
    let limits = limits_of(request)?;
    let (pieces, notes) = spec::pieces(&request.path)?;
    let p = crate::motion::plan(&request.robot, &pieces, &limits, &request.options).or_fail()?;
    let peak = |f: fn(&Sample) -> crate::math::Vec3| {
        p.samples.iter().fold([0.0_f64; 3], |m, s| {
            let v = f(s);
            std::array::from_fn(|j| m[j].max(v[j].abs()))
        })
    };
    let dt = 1.0 / request.options.rate;
    let jerk = p.samples.windows(2).fold([0.0_f64; 3], |m, w| {
        let h = (w[1].t - w[0].t).max(dt * 1e-9);
        std::array::from_fn(|j| m[j].max(((w[1].qdd[j] - w[0].qdd[j]) / h).abs()))
    });
    let files = vec![
        OutputFile {
            path: "trajectory.csv".into(),
            contents: csv::trajectory(&p.samples),
        },
        OutputFile {
            path: "forces.csv".into(),
            contents: csv::forces(&p.samples),
        },
        OutputFile {
            path: "phase.csv".into(),
            contents: csv::phase(&p.nodes),
        },
    ];
    Ok(Planned {
        robot: request.robot.params().name.clone(),
        path: describe(&request.path),
        length_m: pieces
            .iter()
            .map(crate::motion::joint_path::Geometry::length)
            .sum(),
        duration_s: p.duration,
        rate_hz: request.options.rate,
        samples: p.samples.len(),
        stops_m: p.stops.clone(),
        rounds: p.rounds,
        round_durations_s: p.round_durations.clone(),
        limits,
        friction: limits.friction,
        worst: p.worst,
        peak_velocity_m_s: peak(|s| s.qd),
        peak_acceleration_m_s2: peak(|s| s.qdd),
        peak_force_n: peak(|s| s.tau),
        peak_jerk_m_s3: jerk,
        notes,
        trajectory: p.samples,
        nodes: p.nodes,
        files,
    })
}
