//! The plan: grid, passes, the check at the control rate and the refinement rounds.
//!
//! Each round solves [`super::topp`] on every piece of the path (the path is cut at its
//! corners, where the motion stops), samples the result at the control rate and evaluates at
//! every sample the exact quantities: $\dot q = q'\dot s$, $\ddot q = q'u + q''x$ and
//! $\tau = au + bx + c + f(\dot q)$ (the exact inverse dynamics of the general model with the
//! smooth friction of [`crate::dynamics::Friction`]). Between nodes $u$ is constant, so every
//! sample is exact; a sample over a limit tightens that limit at the two nodes of its interval
//! by the excess, and the next round solves again. The viscous friction's tangent points move
//! to the last solution each round. The plan ends when no sample exceeds a limit and the
//! duration has settled.

use super::check::{Check, Checked, sample_all, tighten};
use super::error::PlanError;
use super::joint_path::{Geometry, Interpolant, PathEvaluator, PathPoint};
use super::limits::Limits;
use super::topp::{self, Limit, Node, Tightening};
use crate::math::Vec3;
use crate::robot::Robot;

/// A sample over its limit by less than this fraction counts as within.
pub const CHECK_TOLERANCE: f64 = 1e-9;

/// How much further than its excess a limit is tightened after the exact pass found it
/// exceeded (the screening's interpolation missed it there: on short segments, a blend's few
/// nodes).
pub const EXACT_EXTRA: f64 = 1e-3;

/// Most samples a plan writes.
pub const MAX_SAMPLES: usize = 3_600_000;

/// Most grid points.
pub const MAX_GRID: usize = 1_000_000;

/// Options of [`plan`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanOptions {
    /// Grid intervals over the whole path (each piece gets its share by length, at least 8).
    pub grid: usize,
    /// Control rate, Hz: the samples of the trajectory and of the check.
    pub rate: f64,
    /// Most rounds of solve and check.
    pub max_rounds: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            grid: 400,
            rate: 1000.0,
            max_rounds: 20,
        }
    }
}

/// One sample of the planned trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Arc length along the whole path, m.
    pub s: f64,
    /// $\dot s$, m/s.
    pub sd: f64,
    /// Cart positions, m.
    pub q: Vec3,
    /// Cart velocities, m/s.
    pub qd: Vec3,
    /// Cart accelerations, m/s².
    pub qdd: Vec3,
    /// Actuator forces (friction included when the limits have it), N.
    pub tau: Vec3,
    /// TCP speed, m/s.
    pub tcp_speed: f64,
}

/// One node of the final grid.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NodeOut {
    /// Arc length along the whole path, m.
    #[serde(rename = "s_m")]
    pub s: f64,
    /// $\dot s$ of the plan, m/s.
    #[serde(rename = "sd_m_s")]
    pub sd: f64,
    /// $\dot s$ of the maximum-velocity curve, m/s.
    #[serde(rename = "sd_max_m_s")]
    pub sd_max: f64,
    /// The limit that bounds the motion here.
    pub active: Limit,
}

/// The largest value over its limit, over all samples.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Worst {
    /// $\max|\dot q_i|/\bar v_i$ per cart.
    #[serde(rename = "velocity_ratio")]
    pub velocity: [f64; 3],
    /// $\max|\ddot q_i|/\bar a_i$.
    #[serde(rename = "acceleration_ratio")]
    pub acceleration: [f64; 3],
    /// $\max|\tau_i|/\bar\tau_i$.
    #[serde(rename = "force_ratio")]
    pub force: [f64; 3],
    /// $\max|\dot p|/\bar v$ (0 without a TCP limit).
    #[serde(rename = "tcp_speed_ratio")]
    pub tcp_speed: f64,
}

/// A planned motion.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Duration, s.
    pub duration: f64,
    /// Samples at the control rate, from $t = 0$ to the duration (the last at the duration).
    pub samples: Vec<Sample>,
    /// The final grid.
    pub nodes: Vec<NodeOut>,
    /// Arc lengths where the path was cut (corners: the motion stops), m.
    pub stops: Vec<f64>,
    /// Rounds of solve and check done.
    pub rounds: usize,
    /// The worst ratios over the samples.
    pub worst: Worst,
    /// Duration of each round, s (how the refinement and the friction settled).
    pub round_durations: Vec<f64>,
}

/// One piece of the path between stops, as the rounds see it.
pub(super) struct Piece<'a> {
    pub(super) geometry: &'a Geometry,
    /// The spline through the nodes, for the samples.
    pub(super) interp: Interpolant<'a>,
    pub(super) offset: f64,
    pub(super) nodes: Vec<Node>,
    /// The nodes' path points (as `nodes[i].point`).
    pub(super) points: Vec<PathPoint>,
    /// $a$, $b$, $c$ per node (for [`Check::Screen`]).
    pub(super) coef: [Vec<Vec3>; 3],
    /// $|p'|$ per node.
    pub(super) rate: Vec<f64>,
    /// The nodes of each node's segment (a joint is the last node of one segment and the
    /// first of the next, at one $s$).
    pub(super) run_of: Vec<std::ops::Range<usize>>,
    pub(super) x: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) active: Vec<Limit>,
    /// Time at each node from the piece's start, s.
    pub(super) t: Vec<f64>,
}

impl Piece<'_> {
    pub(super) fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }
}

fn build_piece<'a>(
    robot: &'a Robot,
    geometry: &'a Geometry,
    offset: f64,
    grid: usize,
    total: f64,
) -> Result<Piece<'a>, PlanError> {
    let starts = geometry.segment_starts();
    let mut eval = PathEvaluator::new(robot, geometry);
    let mut points: Vec<PathPoint> = Vec::new();
    let mut runs = Vec::new();
    let single = starts.len() == 2;
    let mut count = 0usize;
    for w in starts.windows(2) {
        let share = (grid as f64 * ((w[1] - w[0]) / total)).ceil();
        let intervals = if share.is_finite() && share < MAX_GRID as f64 {
            (share as usize).max(if single { 8 } else { 2 })
        } else {
            MAX_GRID
        };
        count = count.saturating_add(intervals + 1);
    }
    if count > MAX_GRID {
        return Err(PlanError::TooLarge {
            what: "grid nodes",
            count,
            max: MAX_GRID,
        });
    }
    for (k, w) in starts.windows(2).enumerate() {
        let share = (grid as f64 * ((w[1] - w[0]) / total)).ceil() as usize;
        let intervals = share.max(if single { 8 } else { 2 });
        let first = points.len();
        for m in 0..=intervals {
            let s = w[0] + (w[1] - w[0]) * m as f64 / intervals as f64;
            let segment = (!single).then_some(k);
            points.push(eval.at_on(segment, s)?);
        }
        runs.push(first..points.len());
    }
    if points.len() > MAX_GRID {
        return Err(PlanError::TooLarge {
            what: "grid nodes",
            count: points.len(),
            max: MAX_GRID,
        });
    }
    let run_of: Vec<std::ops::Range<usize>> = runs
        .iter()
        .flat_map(|r| std::iter::repeat_n(r.clone(), r.len()))
        .collect();
    let nodes = (0..points.len())
        .map(|i| {
            let r = &run_of[i];
            let lo = i.saturating_sub(1).max(r.start);
            let hi = (i + 1).min(r.end - 1);
            Node {
                point: points[i],
                coulomb_sign: topp::coulomb_signs(&points[lo..=hi]),
                tightening: Tightening::default(),
                tangent_at: 0.0,
            }
        })
        .collect();
    let coef = [
        points.iter().map(|p| p.a).collect(),
        points.iter().map(|p| p.b).collect(),
        points.iter().map(|p| p.c).collect(),
    ];
    let rate = points.iter().map(|p| p.tcp_rate).collect();
    Ok(Piece {
        geometry,
        interp: Interpolant::new(robot, geometry, &points),
        offset,
        nodes,
        points,
        coef,
        rate,
        run_of,
        x: Vec::new(),
        u: Vec::new(),
        active: Vec::new(),
        t: Vec::new(),
    })
}

fn solve_piece(piece: &mut Piece<'_>, limits: &Limits, first: bool) -> Result<(), PlanError> {
    for (i, node) in piece.nodes.iter_mut().enumerate() {
        let (xcap, _) = topp::cap(node, limits);
        let floor = if xcap.is_finite() { xcap * 1e-4 } else { 1e-4 };
        node.tangent_at = if first || piece.x.is_empty() {
            if xcap.is_finite() { xcap } else { 1.0 }
        } else {
            piece.x[i].max(floor)
        };
    }
    let table = topp::RowTable::new(&piece.nodes, limits);
    let sets = topp::controllable_sets(&piece.nodes, &table)?;
    let (x, u, active) = topp::forward_pass(&piece.nodes, &table, &sets);
    let mut t = vec![0.0; x.len()];
    for i in 0..x.len() - 1 {
        let ds = piece.nodes[i + 1].point.s - piece.nodes[i].point.s;
        let v = x[i].max(0.0).sqrt() + x[i + 1].max(0.0).sqrt();
        if ds == 0.0 {
            t[i + 1] = t[i];
            continue;
        }
        if !(v > 0.0) {
            return Err(PlanError::Infeasible {
                s_m: piece.offset + piece.nodes[i].point.s,
                reason: "the path speed is zero inside the path".into(),
            });
        }
        t[i + 1] = t[i] + 2.0 * ds / v;
    }
    piece.x = x;
    piece.u = u;
    piece.active = active;
    piece.t = t;
    Ok(())
}

/// The time-optimal motion along `pieces` (consecutive parts of one path, each starting and
/// ending at rest; `stops` their start arc lengths after the first) within `limits`.
///
/// # Errors
/// [`PlanError`]: bad options or limits, kinematic or dynamic failures along the path (with
/// $s$), no feasible motion, or limits still exceeded after `max_rounds`.
pub fn plan(
    robot: &Robot,
    pieces: &[Geometry],
    limits: &Limits,
    options: &PlanOptions,
) -> Result<Plan, PlanError> {
    limits.validate()?;
    if !(options.rate.is_finite() && options.rate > 0.0) {
        return Err(PlanError::Option {
            field: "rate",
            reason: format!("must be positive and finite, got {}", options.rate),
        });
    }
    if options.grid < 2 || options.grid > MAX_GRID {
        return Err(PlanError::Option {
            field: "grid",
            reason: format!("must be within 2..={MAX_GRID}, got {}", options.grid),
        });
    }
    if options.max_rounds == 0 {
        return Err(PlanError::Option {
            field: "max_rounds",
            reason: "must be at least 1".into(),
        });
    }
    if pieces.is_empty() {
        return Err(PlanError::Option {
            field: "path",
            reason: "no path to plan".into(),
        });
    }
    let total: f64 = pieces.iter().map(Geometry::length).sum();
    if !(total.is_finite() && total > 0.0) {
        return Err(PlanError::Option {
            field: "path",
            reason: format!("the path's length must be positive and finite, got {total} m"),
        });
    }
    let mut built = Vec::with_capacity(pieces.len());
    let mut offset = 0.0;
    let mut stops = Vec::new();
    for (k, g) in pieces.iter().enumerate() {
        if k > 0 {
            stops.push(offset);
        }
        built.push(build_piece(robot, g, offset, options.grid, total)?);
        offset += g.length();
    }
    let mut excesses = Vec::new();
    let mut durations = Vec::new();
    let mut round = 0;
    let mut check = Check::Screen;
    let friction = limits.friction.is_some_and(|f| !f.is_off());
    loop {
        round += 1;
        if check == Check::Screen {
            for p in &mut built {
                solve_piece(p, limits, round == 1)?;
            }
        }
        excesses.clear();
        let Checked {
            samples,
            worst,
            worst_one,
        } = sample_all(
            robot,
            &mut built,
            limits,
            options.rate,
            check,
            &mut excesses,
        )?;
        let duration: f64 = built.iter().map(Piece::duration).sum();
        let settled = !friction
            || durations
                .last()
                .is_some_and(|d: &f64| (d - duration).abs() <= 1e-6 * duration);
        if check == Check::Screen {
            durations.push(duration);
        }
        match (check, excesses.is_empty()) {
            (Check::Exact, true) => {
                let nodes = node_out(&built, limits);
                return Ok(Plan {
                    duration,
                    samples,
                    nodes,
                    stops,
                    rounds: round,
                    worst,
                    round_durations: durations,
                });
            }
            (Check::Screen, true) if settled => {
                check = Check::Exact;
                continue;
            }
            _ => {}
        }
        if round >= options.max_rounds {
            let (limit, ratio, t_s) = worst_one;
            return Err(PlanError::NotConverged {
                rounds: round,
                what: limit.name(),
                ratio,
                t_s,
            });
        }
        let extra = if check == Check::Exact {
            EXACT_EXTRA
        } else {
            1e-6
        };
        tighten(&mut built, &mut excesses, extra);
        check = Check::Screen;
    }
}

fn node_out(pieces: &[Piece<'_>], limits: &Limits) -> Vec<NodeOut> {
    let mut out = Vec::new();
    for p in pieces {
        let mvc = topp::maximum_velocity_curve(&topp::RowTable::new(&p.nodes, limits));
        for (i, node) in p.nodes.iter().enumerate() {
            out.push(NodeOut {
                s: p.offset + node.point.s,
                sd: p.x[i].max(0.0).sqrt(),
                sd_max: mvc[i].max(0.0).sqrt(),
                active: p.active[i],
            });
        }
    }
    out
}
