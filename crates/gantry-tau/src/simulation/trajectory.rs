//! Cartesian TCP trajectories sampled at the control rate: a helix that starts smoothly from
//! rest (the paper's experiment, [Dressler2007, Sec. III-B]), rest-to-rest point-to-point moves
//! and constant-speed straight lines.
//!
//! Smooth starts use the quintic ("smootherstep") ramp $s(u) = 10u^3 - 15u^4 + 6u^5$,
//! $0 \le u \le 1$, with $s(0)=0$, $s(1)=1$ and $s'$, $s''$ zero at both ends, so position, velocity,
//! acceleration and jerk are continuous.

use serde::{Deserialize, Serialize};

use super::error::SimulationError;
use super::sampled::{JointTrajectory, Sampled};
use crate::math::Vec3;

/// One sample of a TCP trajectory (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    /// Time, s.
    pub t: f64,
    /// TCP position $x$, m.
    pub x: Vec3,
    /// TCP velocity $\dot x$, m/s.
    pub xd: Vec3,
    /// TCP acceleration $\ddot x$, m/s².
    pub xdd: Vec3,
}

/// A TCP trajectory defined for $t\in[0, T]$.
pub trait Trajectory {
    /// The duration $T$, s.
    fn duration(&self) -> f64;
    /// Position, velocity and acceleration at time `t` (s), $0 \le t \le T$ (outside, the
    /// formulas are continued and stay finite).
    fn at(&self, t: f64) -> TrajectorySample;
}

/// The quintic ramp $s(u)$ and its first two derivatives with respect to $u$, for $u$ clamped to
/// $[0, 1]$.
#[must_use]
pub fn smootherstep(u: f64) -> [f64; 3] {
    if u <= 0.0 {
        return [0.0, 0.0, 0.0];
    }
    if u >= 1.0 {
        return [1.0, 0.0, 0.0];
    }
    let u2 = u * u;
    [
        u2 * u * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - u) * (1.0 - u),
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
    ]
}

/// $\int_0^u s(v)\ dv = \tfrac52 u^4 - 3u^5 + u^6$ for $0 \le u \le 1$, continued linearly
/// ($\tfrac12 + (u-1)$) beyond 1.
fn smootherstep_integral(u: f64) -> f64 {
    if u <= 0.0 {
        0.0
    } else if u >= 1.0 {
        0.5 + (u - 1.0)
    } else {
        let u4 = u * u * u * u;
        u4 * (2.5 - 3.0 * u + u * u)
    }
}

/// A helix about a vertical (z) axis, starting from rest.
///
/// The phase $\varphi(t)$ has rate $\dot\varphi = \omega s(t/T_r)$ with $\omega = 2\pi/P$
/// (period $P$) and the quintic ramp $s$ over the start time $T_r$, so the TCP starts at rest with
/// zero acceleration. Position:
/// $x = c_x + r\cos\varphi$, $y = c_y + r\sin\varphi$,
/// $z = c_z + h (\varphi - \varphi(T)/2)/(2\pi)$ (pitch $h$ per turn), i.e. the helix is centred
/// vertically on the centre point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Helix {
    /// Centre $c$ of the helix (middle of its axis), world frame, m. Default (0.75, 2.3, −0.7),
    /// the middle of the well-conditioned workspace.
    pub centre: Vec3,
    /// Radius $r$, m. Default 0.2.
    pub radius: f64,
    /// Rise $h$ per turn along +z, m. Default 0.1.
    pub pitch: f64,
    /// Period $P$ of one turn at full speed, s. Default 4.
    pub period: f64,
    /// Duration $T$, s. Default 20.
    pub duration: f64,
    /// Smooth start time $T_r$ from rest to full angular rate, s. Default 2.
    pub ramp: f64,
}

impl Default for Helix {
    fn default() -> Self {
        Self {
            centre: Vec3::new(0.75, 2.3, -0.7),
            radius: 0.2,
            pitch: 0.1,
            period: 4.0,
            duration: 20.0,
            ramp: 2.0,
        }
    }
}

impl Helix {
    /// Phase $\varphi$, rate $\dot\varphi$ and angular acceleration $\ddot\varphi$ at `t`.
    fn phase(&self, t: f64) -> [f64; 3] {
        let omega = std::f64::consts::TAU / self.period;
        if self.ramp > 0.0 {
            let u = t / self.ramp;
            let [s, ds, _] = smootherstep(u);
            [
                omega * self.ramp * smootherstep_integral(u),
                omega * s,
                omega * ds / self.ramp,
            ]
        } else {
            [omega * t, omega, 0.0]
        }
    }
}

impl Trajectory for Helix {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, t: f64) -> TrajectorySample {
        let [phi, w, a] = self.phase(t);
        let phi_end = self.phase(self.duration)[0];
        let (s, c) = phi.sin_cos();
        let r = self.radius;
        let k = self.pitch / std::f64::consts::TAU;
        TrajectorySample {
            t,
            x: self.centre + Vec3::new(r * c, r * s, k * (phi - 0.5 * phi_end)),
            xd: Vec3::new(-r * s * w, r * c * w, k * w),
            xdd: Vec3::new(
                -r * c * w * w - r * s * a,
                -r * s * w * w + r * c * a,
                k * a,
            ),
        }
    }
}

/// A rest-to-rest move along the straight line from `start` to `end` with the quintic
/// (minimum-jerk-like) profile $x = x_0 + (x_1 - x_0) s(t/T)$, then a hold at `end`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointToPoint {
    /// Start point, world frame, m.
    pub start: Vec3,
    /// End point, world frame, m.
    pub end: Vec3,
    /// Duration of the move $T$, s.
    pub move_time: f64,
    /// Time at rest at `end` after the move, s.
    pub hold: f64,
}

impl Trajectory for PointToPoint {
    fn duration(&self) -> f64 {
        self.move_time + self.hold
    }

    fn at(&self, t: f64) -> TrajectorySample {
        let d = self.end - self.start;
        let [s, ds, dds] = smootherstep(t / self.move_time);
        TrajectorySample {
            t,
            x: self.start + d * s,
            xd: d * (ds / self.move_time),
            xdd: d * (dds / (self.move_time * self.move_time)),
        }
    }
}

/// A straight line from `start` to `end` travelled at constant `speed`, with quintic-ramped
/// acceleration from rest over `ramp` seconds and deceleration to rest over the same time.
///
/// The speed profile is $v(t) = v_{max} s(t/T_r)$ at the start and mirrored at the end; the
/// distance covered during each ramp is $v_{max}T_r/2$.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StraightLine {
    /// Start point, world frame, m.
    pub start: Vec3,
    /// End point, world frame, m.
    pub end: Vec3,
    /// Cruise speed, m/s.
    pub speed: f64,
    /// Ramp time at each end, s.
    pub ramp: f64,
}

impl StraightLine {
    /// Time spent at cruise speed, s (negative if the line is too short for the ramps).
    fn cruise_time(&self) -> f64 {
        (self.end - self.start).norm() / self.speed - self.ramp
    }
}

impl Trajectory for StraightLine {
    fn duration(&self) -> f64 {
        self.cruise_time() + 2.0 * self.ramp
    }

    fn at(&self, t: f64) -> TrajectorySample {
        let d = self.end - self.start;
        let len = d.norm();
        let u = if len > 0.0 { d / len } else { Vec3::zeros() };
        let (v, tr) = (self.speed, self.ramp);
        let total = self.duration();
        // Arc length, speed and tangential acceleration: ramp up, cruise, ramp down (mirrored).
        let (s, sd, sdd) = if tr <= 0.0 {
            (v * t, v, 0.0)
        } else if t < total - tr {
            let [r, dr, _] = smootherstep(t / tr);
            (v * tr * smootherstep_integral(t / tr), v * r, v * dr / tr)
        } else {
            let w = (total - t) / tr;
            let [r, dr, _] = smootherstep(w);
            (len - v * tr * smootherstep_integral(w), v * r, -v * dr / tr)
        };
        TrajectorySample {
            t,
            x: self.start + u * s,
            xd: u * sd,
            xdd: u * sdd,
        }
    }
}

/// One of the built-in trajectories, selectable in a configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrajectorySpec {
    /// [`Helix`].
    Helix(Helix),
    /// [`PointToPoint`].
    PointToPoint(PointToPoint),
    /// [`StraightLine`].
    StraightLine(StraightLine),
    /// TCP samples, interpolated ([`Sampled`]).
    Sampled(Sampled),
    /// Cart samples, interpolated in cart space and mapped by a model's forward kinematics
    /// ([`JointTrajectory`]; not serialised: it holds a model).
    #[serde(skip)]
    Joint(Box<JointTrajectory>),
}

impl Default for TrajectorySpec {
    fn default() -> Self {
        Self::Helix(Helix::default())
    }
}

impl Trajectory for TrajectorySpec {
    fn duration(&self) -> f64 {
        match self {
            Self::Helix(h) => h.duration(),
            Self::PointToPoint(p) => p.duration(),
            Self::StraightLine(l) => l.duration(),
            Self::Sampled(s) => s.duration(),
            Self::Joint(j) => j.duration(),
        }
    }
    fn at(&self, t: f64) -> TrajectorySample {
        match self {
            Self::Helix(h) => h.at(t),
            Self::PointToPoint(p) => p.at(t),
            Self::StraightLine(l) => l.at(t),
            Self::Sampled(s) => s.at(t),
            Self::Joint(j) => j.at(t),
        }
    }
}

impl TrajectorySpec {
    /// Checks the parameters (positive durations, speeds, periods; finite values).
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`] naming the parameter.
    pub fn validate(&self) -> Result<(), SimulationError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimulationError::config(
                    field,
                    format!("must be > 0 (got {v})"),
                ))
            }
        };
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SimulationError::config(
                    field,
                    format!("must be >= 0 (got {v})"),
                ))
            }
        };
        let finite = |field: &'static str, v: &Vec3| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(SimulationError::config(field, "must be finite"))
            }
        };
        match self {
            Self::Helix(h) => {
                finite("helix.centre", &h.centre)?;
                nonneg("helix.radius", h.radius)?;
                if !h.pitch.is_finite() {
                    return Err(SimulationError::config("helix.pitch", "must be finite"));
                }
                pos("helix.period", h.period)?;
                pos("helix.duration", h.duration)?;
                nonneg("helix.ramp", h.ramp)
            }
            Self::PointToPoint(p) => {
                finite("point_to_point.start", &p.start)?;
                finite("point_to_point.end", &p.end)?;
                pos("point_to_point.move_time", p.move_time)?;
                nonneg("point_to_point.hold", p.hold)
            }
            Self::StraightLine(l) => {
                finite("straight_line.start", &l.start)?;
                finite("straight_line.end", &l.end)?;
                pos("straight_line.speed", l.speed)?;
                nonneg("straight_line.ramp", l.ramp)?;
                if l.cruise_time() < 0.0 {
                    return Err(SimulationError::config(
                        "straight_line.ramp",
                        format!(
                            "the line ({:.4} m) is shorter than the ramps need ({:.4} m)",
                            (l.end - l.start).norm(),
                            l.speed * l.ramp
                        ),
                    ));
                }
                Ok(())
            }
            // Checked when built.
            Self::Sampled(_) | Self::Joint(_) => Ok(()),
        }
    }
}

/// Most samples [`sample`] produces (5 000 s at 1 kHz; a run keeps about 0.5 kB per sample).
pub const MAX_SAMPLES: usize = 5_000_000;

/// The number of samples [`sample`] produces for `trajectory` at `rate` Hz,
/// $\lfloor T f\rceil + 1$, computed without producing them.
///
/// # Errors
/// [`SimulationError::InvalidConfig`] for a non-positive rate or duration, or more than
/// [`MAX_SAMPLES`] samples.
pub fn sample_count(trajectory: &dyn Trajectory, rate: f64) -> Result<usize, SimulationError> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(SimulationError::config(
            "control_rate",
            format!("must be > 0 (got {rate})"),
        ));
    }
    let duration = trajectory.duration();
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(SimulationError::config(
            "duration",
            format!("must be >= 0 (got {duration})"),
        ));
    }
    let steps = (duration * rate).round();
    if steps >= MAX_SAMPLES as f64 {
        return Err(SimulationError::config(
            "duration",
            format!("{steps} samples exceed the limit of {MAX_SAMPLES}"),
        ));
    }
    Ok(steps as usize + 1)
}

/// Samples `trajectory` at `rate` Hz: $t_k = k/f$ for $k = 0..=\lfloor T f\rceil$.
///
/// # Errors
/// [`SimulationError::InvalidConfig`] for a non-positive rate or duration, or more than
/// [`MAX_SAMPLES`] samples ([`sample_count`]).
pub fn sample(
    trajectory: &dyn Trajectory,
    rate: f64,
) -> Result<Vec<TrajectorySample>, SimulationError> {
    let n = sample_count(trajectory, rate)?;
    Ok((0..n).map(|k| trajectory.at(k as f64 / rate)).collect())
}
