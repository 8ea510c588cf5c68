//! The check at the control rate: samples of a solved profile, their exact (or screened)
//! forces and speeds against the limits, and the tightening of the limits where a sample
//! exceeds one (the rounds of [`super::plan`]).

use super::error::PlanError;
use super::joint_path::{Geometry, SplinePoint};
use super::limits::Limits;
use super::plan::{CHECK_TOLERANCE, MAX_SAMPLES, Piece, Sample, Worst};
use super::topp::{self, Limit};
use crate::dynamics::{DynamicsError, Friction, general as gd};
use crate::math::Vec3;
use crate::robot::Robot;

/// A sample's excess over a limit, to tighten.
pub(super) struct Excess {
    pub(super) piece: usize,
    pub(super) interval: usize,
    pub(super) limit: Limit,
    pub(super) ratio: f64,
}

/// The samples of one round and what the check found.
pub(super) struct Checked {
    pub(super) samples: Vec<Sample>,
    pub(super) worst: Worst,
    /// The worst sample of all: its limit, value / limit and time (s).
    pub(super) worst_one: (Limit, f64, f64),
}

/// How a round evaluates the forces (and a cart-space path's TCP speed) at the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Check {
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
pub(super) fn cubic<T>(v: &[T], run: &std::ops::Range<usize>, i: usize, w: f64) -> T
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

/// Where one sample is on the profile: its grid interval `i`, the fraction `w` of the interval
/// and arc length `s` (m); $u = \ddot s$, $x = \dot s^2$, $\dot s$; and the spline there with
/// $\dot q = q'\dot s$, $\ddot q = q'u + q''x$.
pub(super) struct SampleAt {
    pub(super) i: usize,
    pub(super) w: f64,
    pub(super) s: f64,
    pub(super) u: f64,
    pub(super) x: f64,
    pub(super) sd: f64,
    pub(super) spline: SplinePoint,
    pub(super) qd: Vec3,
    pub(super) qdd: Vec3,
}

/// The forces and TCP speed of one sample. The TCP speed is $|p'|\dot s$: $|p'|$ exact where a
/// TCP speed limit applies, interpolated from the nodes otherwise (1 on a TCP path).
pub(super) fn sample_dynamics(
    robot: &Robot,
    piece: &mut Piece<'_>,
    check: Check,
    at: &SampleAt,
    friction: &Friction,
    speed_limited: bool,
) -> Result<(Vec3, f64), PlanError> {
    let SampleAt {
        i, w, s, u, x, sd, ..
    } = *at;
    let run = &piece.run_of[i];
    let interpolated_rate = || cubic(&piece.rate, run, i, w);
    match check {
        Check::Screen => {
            let a = cubic(&piece.coef[0], run, i, w);
            let b = cubic(&piece.coef[1], run, i, w);
            let c = cubic(&piece.coef[2], run, i, w);
            Ok((
                a * u + b * x + c + friction_force(friction, &at.qd),
                interpolated_rate() * sd,
            ))
        }
        Check::Exact => {
            let rate = interpolated_rate();
            let state = piece.interp.state(&at.spline, s)?;
            let dynamics = |source| PlanError::Dynamics { s_m: s, source };
            let motion = state
                .motion(robot, &at.qd)
                .map_err(|e| dynamics(DynamicsError::from(e)))?;
            let tau = gd::inverse(robot, &motion, &at.qdd).map_err(dynamics)?
                + friction_force(friction, &at.qd);
            let rate = if speed_limited {
                piece.interp.tcp_rate(&at.spline, &state, s)?
            } else {
                rate
            };
            Ok((tau, rate * sd))
        }
    }
}

/// The friction force at `qd` (zero without friction, without evaluating its smooth sign).
pub(super) fn friction_force(friction: &Friction, qd: &Vec3) -> Vec3 {
    if friction.is_off() {
        Vec3::zeros()
    } else {
        friction.force(qd)
    }
}

/// Samples every piece at `rate` and records each sample's ratios.
pub(super) fn sample_all(
    robot: &Robot,
    pieces: &mut [Piece<'_>],
    limits: &Limits,
    rate: f64,
    check: Check,
    excesses: &mut Vec<Excess>,
) -> Result<Checked, PlanError> {
    let total: f64 = pieces.iter().map(Piece::duration).sum();
    if !total.is_finite() {
        return Err(PlanError::Infeasible {
            s_m: 0.0,
            reason: format!("the motion's duration is not finite ({total} s)"),
        });
    }
    let dt = 1.0 / rate;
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
            let at = SampleAt {
                i,
                w,
                s,
                u,
                x,
                sd,
                spline: p,
                qd,
                qdd,
            };
            let (tau, tcp_speed) = sample_dynamics(robot, piece, check, &at, &friction, limited)?;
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
pub(super) fn speed_limited(limits: &Limits, geometry: &Geometry) -> bool {
    limits.tcp_speed.is_some()
        || matches!(geometry, Geometry::Tcp { speed, .. } if speed.iter().any(Option::is_some))
}

/// Tightens each limit at the two nodes of every interval with an excess, by the largest
/// excess of that limit in the interval.
/// `extra` is the relative amount beyond the excess: small after a screening round, larger
/// after the exact pass, whose excess the screening missed (so that one more round settles it).
pub(super) fn tighten(pieces: &mut [Piece<'_>], excesses: &mut [Excess], extra: f64) {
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
        let factor = 1.0 / (e.ratio * (1.0 + extra));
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
