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

use super::error::PlanError;
use super::joint_path::{Geometry, Interpolant, PathEvaluator, PathPoint};
use super::limits::Limits;
use super::topp::{self, Limit, Node, Tightening};
use crate::dynamics::{DynamicsError, Friction, general as gd};
use crate::math::Vec3;
use crate::robot::Robot;

/// A sample over its limit by less than this fraction counts as within.
pub const CHECK_TOLERANCE: f64 = 1e-9;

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
            max_rounds: 12,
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
    pub s: f64,
    /// $\dot s$ of the plan, m/s.
    pub sd: f64,
    /// $\dot s$ of the maximum-velocity curve, m/s.
    pub sd_max: f64,
    /// The limit that bounds the motion here.
    pub active: Limit,
}

/// The largest value over its limit, over all samples.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Worst {
    /// $\max|\dot q_i|/\bar v_i$ per cart.
    pub velocity: [f64; 3],
    /// $\max|\ddot q_i|/\bar a_i$.
    pub acceleration: [f64; 3],
    /// $\max|\tau_i|/\bar\tau_i$.
    pub force: [f64; 3],
    /// $\max|\dot p|/\bar v$ (0 without a TCP limit).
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
struct Piece<'a> {
    geometry: &'a Geometry,
    /// The spline through the nodes, for the samples.
    interp: Interpolant<'a>,
    offset: f64,
    nodes: Vec<Node>,
    /// The nodes' path points (as `nodes[i].point`).
    points: Vec<PathPoint>,
    /// $a$, $b$, $c$ per node (for [`Check::Screen`]).
    coef: [Vec<Vec3>; 3],
    /// $|p'|$ per node.
    rate: Vec<f64>,
    /// The nodes of each node's segment (a joint is the last node of one segment and the
    /// first of the next, at one $s$).
    run_of: Vec<std::ops::Range<usize>>,
    x: Vec<f64>,
    u: Vec<f64>,
    active: Vec<Limit>,
    /// Time at each node from the piece's start, s.
    t: Vec<f64>,
}

impl Piece<'_> {
    fn duration(&self) -> f64 {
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
    for (k, w) in starts.windows(2).enumerate() {
        let share = (grid as f64 * (w[1] - w[0]) / total).ceil() as usize;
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
            let around: Vec<&PathPoint> = points[lo..=hi].iter().collect();
            Node {
                point: points[i],
                coulomb_sign: topp::coulomb_signs(&around),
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

/// A sample's excess over a limit, to tighten.
struct Excess {
    piece: usize,
    interval: usize,
    limit: Limit,
    ratio: f64,
}

/// The samples of one round and what the check found.
struct Checked {
    samples: Vec<Sample>,
    worst: Worst,
    /// The worst sample of all: its limit, value / limit and time (s).
    worst_one: (Limit, f64, f64),
}

/// How a round evaluates the forces (and a cart-space path's TCP speed) at the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Check {
    /// From the nodes' coefficients $a, b, c$ (and $|p'|$), interpolated by cubics through four
    /// nodes: $O(\Delta^4)$, within [`SCREEN_MARGIN`] of the exact values on the default grids.
    /// Samples within the margin of a limit count as over it.
    Screen,
    /// The exact inverse dynamics at the spline's $q, \dot q, \ddot q$ (the written file's).
    Exact,
}

/// The screening rounds hold every limit to this fraction below it, so that the exact pass
/// finds none exceeded.
pub const SCREEN_MARGIN: f64 = 2e-5;

/// The cubic through the values at nodes $j-1..j+2$ of one segment's run (equally spaced;
/// the stencil shifted to stay inside the run), at $s_i + w\Delta$.
fn cubic<T>(v: &[T], run: &std::ops::Range<usize>, i: usize, w: f64) -> T
where
    T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    let v = &v[run.clone()];
    let i = i - run.start;
    let n = v.len();
    if n < 4 {
        return v[i] * (1.0 - w) + v[i + 1] * w;
    }
    let j = i.clamp(1, n - 3);
    let x = w + (i as f64 - j as f64);
    // Lagrange weights at nodes -1, 0, 1, 2 for the local coordinate x.
    let l = [
        -x * (x - 1.0) * (x - 2.0) / 6.0,
        (x + 1.0) * (x - 1.0) * (x - 2.0) / 2.0,
        -(x + 1.0) * x * (x - 2.0) / 2.0,
        (x + 1.0) * x * (x - 1.0) / 6.0,
    ];
    v[j - 1] * l[0] + v[j] * l[1] + v[j + 1] * l[2] + v[j + 2] * l[3]
}

/// The forces and TCP speed of one sample.
#[allow(clippy::too_many_arguments)]
fn sample_dynamics(
    robot: &Robot,
    piece: &mut Piece<'_>,
    check: Check,
    spline: &super::joint_path::SplinePoint,
    (i, w, s): (usize, f64, f64),
    (u, x, sd): (f64, f64, f64),
    friction: &Friction,
    speed_limited: bool,
) -> Result<(Vec3, f64), PlanError> {
    let qd = spline.dq * sd;
    let qdd = spline.dq * u + spline.ddq * x;
    match check {
        Check::Screen => {
            let run = &piece.run_of[i];
            let a = cubic(&piece.coef[0], run, i, w);
            let b = cubic(&piece.coef[1], run, i, w);
            let c = cubic(&piece.coef[2], run, i, w);
            let rate = cubic(&piece.rate, run, i, w);
            Ok((a * u + b * x + c + friction_force(friction, &qd), rate * sd))
        }
        Check::Exact => {
            let state = piece.interp.state(spline, s)?;
            let dynamics = |source| PlanError::Dynamics { s_m: s, source };
            let motion = state
                .motion(robot, &qd)
                .map_err(|e| dynamics(DynamicsError::from(e)))?;
            let tau = gd::inverse(robot, &motion, &qdd).map_err(dynamics)?
                + friction_force(friction, &qd);
            let rate = if speed_limited {
                piece.interp.tcp_rate(spline, &state, s)?
            } else {
                1.0
            };
            Ok((tau, rate * sd))
        }
    }
}

/// The friction force at `qd` (zero without friction, without evaluating its smooth sign).
fn friction_force(friction: &Friction, qd: &Vec3) -> Vec3 {
    if friction.is_off() {
        Vec3::zeros()
    } else {
        friction.force(qd)
    }
}

/// Samples every piece at `rate` and records each sample's ratios.
fn sample_all(
    robot: &Robot,
    pieces: &mut [Piece<'_>],
    limits: &Limits,
    rate: f64,
    check: Check,
    excesses: &mut Vec<Excess>,
) -> Result<Checked, PlanError> {
    let total: f64 = pieces.iter().map(Piece::duration).sum();
    let dt = 1.0 / rate;
    // Saturating: a huge rate (1e308) must fail the check below, not wrap to one sample.
    let count = ((total * rate).floor() as usize).saturating_add(2);
    if count > MAX_SAMPLES {
        return Err(PlanError::TooLarge {
            what: "samples",
            count,
            max: MAX_SAMPLES,
        });
    }
    let threshold = match check {
        Check::Screen => 1.0 - SCREEN_MARGIN,
        Check::Exact => 1.0 + CHECK_TOLERANCE,
    };
    let friction = limits.friction.unwrap_or(Friction {
        viscous: [0.0; 3],
        coulomb: [0.0; 3],
        smoothing_velocity: 1e-3,
    });
    let mut worst = Worst {
        velocity: [0.0; 3],
        acceleration: [0.0; 3],
        force: [0.0; 3],
        tcp_speed: 0.0,
    };
    let mut worst_one = (Limit::Reach, 0.0, 0.0);
    let mut samples = Vec::with_capacity(count);
    let mut start = 0.0;
    let mut k = 0usize;
    let last = pieces.len() - 1;
    for (pi, piece) in pieces.iter_mut().enumerate() {
        piece.interp.restart(&piece.points[0]);
        let limited = speed_limited(limits, piece.geometry);
        let end = start + piece.duration();
        let last_piece = pi == last;
        let mut interval = 0;
        loop {
            let t_global = k as f64 * dt;
            let t = if t_global > end || (last_piece && t_global >= end) {
                if !last_piece {
                    break;
                }
                end
            } else {
                t_global
            };
            let tl = t - start;
            while interval + 2 < piece.t.len() && piece.t[interval + 1] <= tl {
                interval += 1;
            }
            let i = interval;
            let tau_t = (tl - piece.t[i]).max(0.0);
            let sd0 = piece.x[i].max(0.0).sqrt();
            let u = piece.u[i];
            let s_lo = piece.points[i].s;
            let s_hi = piece.points[i + 1].s;
            let sd = (sd0 + u * tau_t).max(0.0);
            let s = (s_lo + sd0 * tau_t + 0.5 * u * tau_t * tau_t).clamp(s_lo, s_hi);
            let x = sd * sd;
            let w = (s - s_lo) / (s_hi - s_lo);
            let p = piece.interp.at(i, s);
            let qd = p.dq * sd;
            let qdd = p.dq * u + p.ddq * x;
            let (tau, tcp_speed) = sample_dynamics(
                robot,
                piece,
                check,
                &p,
                (i, w, s),
                (u, x, sd),
                &friction,
                limited,
            )?;
            let mut note = |limit: Limit, ratio: f64, slot: &mut f64| {
                if ratio > *slot {
                    *slot = ratio;
                }
                if ratio > worst_one.1 {
                    worst_one = (limit, ratio, t);
                }
                if ratio > threshold {
                    excesses.push(Excess {
                        piece: pi,
                        interval: i,
                        limit,
                        ratio: ratio / threshold.min(1.0),
                    });
                }
            };
            for j in 0..3 {
                note(
                    Limit::Velocity(j),
                    qd[j].abs() / limits.velocity[j],
                    &mut worst.velocity[j],
                );
                note(
                    Limit::Acceleration(j),
                    qdd[j].abs() / limits.acceleration[j],
                    &mut worst.acceleration[j],
                );
                note(
                    Limit::Force(j),
                    tau[j].abs() / limits.force[j],
                    &mut worst.force[j],
                );
            }
            if let Some(v) = topp::speed_limit(limits.tcp_speed, p.speed_cap) {
                note(Limit::TcpSpeed, tcp_speed / v, &mut worst.tcp_speed);
            }
            samples.push(Sample {
                t,
                s: piece.offset + s,
                sd,
                q: p.q,
                qd,
                qdd,
                tau,
                tcp_speed,
            });
            if t >= end {
                break;
            }
            k += 1;
        }
        start = end;
    }
    Ok(Checked {
        samples,
        worst,
        worst_one,
    })
}

/// Whether the TCP speed has a limit anywhere on `geometry`.
fn speed_limited(limits: &Limits, geometry: &Geometry) -> bool {
    limits.tcp_speed.is_some()
        || matches!(geometry, Geometry::Tcp { speed, .. } if speed.iter().any(Option::is_some))
}

/// Tightens each limit at the two nodes of every interval with an excess, by the largest
/// excess of that limit in the interval.
fn tighten(pieces: &mut [Piece<'_>], excesses: &mut [Excess]) {
    excesses.sort_by(|a, b| {
        (a.piece, a.interval)
            .cmp(&(b.piece, b.interval))
            .then(b.ratio.total_cmp(&a.ratio))
    });
    // The limits done in the current interval (the excesses come grouped by interval).
    let mut done: Vec<Limit> = Vec::new();
    let mut group = (usize::MAX, usize::MAX);
    for e in excesses.iter() {
        if (e.piece, e.interval) != group {
            group = (e.piece, e.interval);
            done.clear();
        }
        if done.contains(&e.limit) {
            continue;
        }
        done.push(e.limit);
        let factor = 1.0 / (e.ratio * (1.0 + 1e-6));
        let nodes = &mut pieces[e.piece].nodes;
        for node in &mut nodes[e.interval..=e.interval + 1] {
            let t = &mut node.tightening;
            let slot = match e.limit {
                Limit::Velocity(j) => &mut t.velocity[j],
                Limit::Acceleration(j) => &mut t.acceleration[j],
                Limit::Force(j) => &mut t.force[j],
                Limit::TcpSpeed => &mut t.tcp_speed,
                Limit::Reach => continue,
            };
            *slot *= factor.min(1.0);
        }
    }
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
        tighten(&mut built, &mut excesses);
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
