//! Trajectories given as samples (a recorded or planned path): piecewise quintic Hermite
//! interpolation of positions, velocities and accelerations at the knots, in TCP space
//! ([`Sampled`] is a [`Trajectory`]) or in cart space ([`JointTrajectory`], mapped to the TCP by
//! the forward kinematics of a model).
//!
//! Knot derivatives a file may leave out are derived, so that the interpolant is always $C^2$:
//! - positions only: the **natural cubic spline** through the positions (second derivative zero
//!   at both ends); its velocities and accelerations at the knots are the Hermite data, and the
//!   quintic Hermite interpolant of a cubic's data is that cubic, so the result *is* the spline;
//! - positions and velocities: accelerations by the three-point (second-order) difference of the
//!   velocities on the non-uniform grid, $a_k = \frac{h_0^2 v_{k+1} - h_1^2 v_{k-1} + (h_1^2 -
//!   h_0^2) v_k}{h_0 h_1 (h_0 + h_1)}$ with $h_0 = t_k - t_{k-1}$, $h_1 = t_{k+1} - t_k$, and the
//!   one-sided first difference at the two ends;
//! - all three given: used as they are.
//!
//! On $[t_k, t_{k+1}]$, $h = t_{k+1} - t_k$, $s = (t - t_k)/h$:
//! $p(s) = \sum_{i=0}^5 c_i s^i$ with $c_0 = p_k$, $c_1 = h v_k$, $c_2 = \tfrac12 h^2 a_k$ and
//! $c_3, c_4, c_5$ such that $p, v, a$ match at $s = 1$.

use serde::{Deserialize, Serialize};

use super::error::SimulationError;
use super::trajectory::{Trajectory, TrajectorySample};
use crate::kinematics::{Workspace, chain, chain_diff, general, general_diff};
use crate::math::Vec3;
use crate::model::Model;

/// Most samples of a [`Sampled`] trajectory (ten hours at 100 Hz).
pub const MAX_KNOTS: usize = 3_600_000;

/// How the knot derivatives of a [`Sampled`] trajectory were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KnotDerivatives {
    /// Velocities and accelerations given with the samples.
    Given,
    /// Velocities given; accelerations by three-point differences of them.
    AccelerationFromVelocity,
    /// Positions only; velocities and accelerations of the natural cubic spline.
    NaturalSpline,
}

/// The data a [`Sampled`] trajectory is built from (its serde form).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampledData {
    /// Sample times, s, strictly increasing; the trajectory's time is $t - t_0$.
    pub t: Vec<f64>,
    /// Positions (TCP in the world frame, m, or cart positions, m).
    pub position: Vec<Vec3>,
    /// Velocities (m/s), one per sample, or none.
    #[serde(default)]
    pub velocity: Option<Vec<Vec3>>,
    /// Accelerations (m/s²), one per sample, or none (needs `velocity`).
    #[serde(default)]
    pub acceleration: Option<Vec<Vec3>>,
}

/// A trajectory through samples, interpolated by quintic Hermite polynomials (module docs);
/// as a [`Trajectory`] it is a TCP trajectory, world frame, m. Time starts at 0 at the first
/// sample; outside $[0, T]$ the value at the nearest end is held (velocity and acceleration of
/// that end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SampledData", into = "SampledData")]
pub struct Sampled {
    /// Knot times from 0, s.
    t: Vec<f64>,
    p: Vec<Vec3>,
    v: Vec<Vec3>,
    a: Vec<Vec3>,
    /// The first time of the data, s.
    t0: f64,
    derivatives: KnotDerivatives,
    /// Whether the given data had velocities / accelerations (for the serde round trip).
    given: (bool, bool),
}

fn finite_all(field: &'static str, v: &[Vec3]) -> Result<(), SimulationError> {
    match v.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
        None => Ok(()),
        Some(k) => Err(SimulationError::config(
            field,
            format!("sample {k} is not finite"),
        )),
    }
}

/// Knot velocities and accelerations of the natural cubic spline through `p` at times `t`
/// (Thomas algorithm on the tridiagonal system of the second derivatives $M_k$, $M_0 = M_n = 0$).
fn natural_spline(t: &[f64], p: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mut m = vec![Vec3::zeros(); n];
    if n > 2 {
        // Rows k = 1..n-2: h_{k-1} M_{k-1} + 2(h_{k-1}+h_k) M_k + h_k M_{k+1} = r_k.
        let mut diag = vec![0.0; n];
        let mut rhs = vec![Vec3::zeros(); n];
        for k in 1..n - 1 {
            diag[k] = 2.0 * (h[k - 1] + h[k]);
            rhs[k] = ((p[k + 1] - p[k]) / h[k] - (p[k] - p[k - 1]) / h[k - 1]) * 6.0;
        }
        for k in 2..n - 1 {
            let w = h[k - 1] / diag[k - 1];
            diag[k] -= w * h[k - 1];
            rhs[k] = rhs[k] - rhs[k - 1] * w;
        }
        for k in (1..n - 1).rev() {
            m[k] = (rhs[k] - m[k + 1] * h[k]) / diag[k];
        }
    }
    let mut v = vec![Vec3::zeros(); n];
    for k in 0..n - 1 {
        v[k] = (p[k + 1] - p[k]) / h[k] - (m[k] * 2.0 + m[k + 1]) * (h[k] / 6.0);
    }
    let l = n - 2;
    v[n - 1] = (p[n - 1] - p[l]) / h[l] + (m[l] + m[n - 1] * 2.0) * (h[l] / 6.0);
    (v, m)
}

/// Knot accelerations by differences of the velocities (module docs).
fn differentiate(t: &[f64], v: &[Vec3]) -> Vec<Vec3> {
    let n = t.len();
    let mut a = vec![Vec3::zeros(); n];
    a[0] = (v[1] - v[0]) / (t[1] - t[0]);
    a[n - 1] = (v[n - 1] - v[n - 2]) / (t[n - 1] - t[n - 2]);
    for k in 1..n - 1 {
        let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
        a[k] = (v[k + 1] * (h0 * h0) - v[k - 1] * (h1 * h1) + v[k] * (h1 * h1 - h0 * h0))
            / (h0 * h1 * (h0 + h1));
    }
    a
}

impl TryFrom<SampledData> for Sampled {
    type Error = SimulationError;
    fn try_from(d: SampledData) -> Result<Self, SimulationError> {
        Self::new(d)
    }
}

impl From<Sampled> for SampledData {
    fn from(s: Sampled) -> Self {
        Self {
            t: s.t.iter().map(|t| t + s.t0).collect(),
            position: s.p,
            velocity: s.given.0.then_some(s.v),
            acceleration: s.given.1.then_some(s.a),
        }
    }
}

impl Sampled {
    /// The interpolant of `data` (at least 2 and at most [`MAX_KNOTS`] samples, strictly
    /// increasing finite times, finite values, one velocity/acceleration per sample if any).
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`] naming the field (`sampled.t`, `sampled.position`, …)
    /// and the 0-based sample.
    pub fn new(data: SampledData) -> Result<Self, SimulationError> {
        let SampledData {
            t,
            position: p,
            velocity,
            acceleration,
        } = data;
        let n = t.len();
        if !(2..=MAX_KNOTS).contains(&n) {
            return Err(SimulationError::config(
                "sampled.t",
                format!("need 2 to {MAX_KNOTS} samples (got {n})"),
            ));
        }
        if let Some(k) = t.iter().position(|x| !x.is_finite()) {
            return Err(SimulationError::config(
                "sampled.t",
                format!("sample {k} is not finite"),
            ));
        }
        if let Some(k) = t.windows(2).position(|w| !(w[1] > w[0])) {
            return Err(SimulationError::config(
                "sampled.t",
                format!(
                    "times must increase strictly: sample {} (t = {} s) is not after sample {k} (t = {} s)",
                    k + 1,
                    t[k + 1],
                    t[k]
                ),
            ));
        }
        let lengths = [
            ("sampled.position", Some(p.len())),
            ("sampled.velocity", velocity.as_ref().map(Vec::len)),
            ("sampled.acceleration", acceleration.as_ref().map(Vec::len)),
        ];
        for (field, len) in lengths {
            if let Some(len) = len.filter(|&l| l != n) {
                return Err(SimulationError::config(
                    field,
                    format!("need one value per sample time ({n}, got {len})"),
                ));
            }
        }
        finite_all("sampled.position", &p)?;
        let given = (velocity.is_some(), acceleration.is_some());
        let t0 = t[0];
        let t: Vec<f64> = t.iter().map(|x| x - t0).collect();
        let (v, a, derivatives) = match (velocity, acceleration) {
            (Some(v), Some(a)) => {
                finite_all("sampled.velocity", &v)?;
                finite_all("sampled.acceleration", &a)?;
                (v, a, KnotDerivatives::Given)
            }
            (Some(v), None) => {
                finite_all("sampled.velocity", &v)?;
                let a = differentiate(&t, &v);
                (v, a, KnotDerivatives::AccelerationFromVelocity)
            }
            (None, None) => {
                let (v, a) = natural_spline(&t, &p);
                (v, a, KnotDerivatives::NaturalSpline)
            }
            (None, Some(_)) => {
                return Err(SimulationError::config(
                    "sampled.acceleration",
                    "accelerations need velocities too",
                ));
            }
        };
        // Times shifted to 0 can collapse (1e20 + 1e3): check the spacing once more.
        if t.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(SimulationError::config(
                "sampled.t",
                "times are too close for their magnitude",
            ));
        }
        finite_all("sampled.velocity", &v)?;
        finite_all("sampled.acceleration", &a)?;
        Ok(Self {
            t,
            p,
            v,
            a,
            t0,
            derivatives,
            given,
        })
    }

    /// How the knot derivatives were obtained.
    #[must_use]
    pub fn derivatives(&self) -> KnotDerivatives {
        self.derivatives
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Always `false`: a trajectory has at least two samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Time of the first sample in the data, s (the trajectory's $t = 0$).
    #[must_use]
    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// Position, velocity and acceleration at `t` (s from the first sample).
    #[must_use]
    pub fn evaluate(&self, t: f64) -> [Vec3; 3] {
        let n = self.t.len();
        if !(t > 0.0) {
            return [self.p[0], self.v[0], self.a[0]];
        }
        if t >= self.t[n - 1] {
            return [self.p[n - 1], self.v[n - 1], self.a[n - 1]];
        }
        let k = self.t.partition_point(|&x| x <= t) - 1;
        let h = self.t[k + 1] - self.t[k];
        quintic_hermite(
            [self.p[k], self.v[k], self.a[k]],
            [self.p[k + 1], self.v[k + 1], self.a[k + 1]],
            h,
            (t - self.t[k]) / h,
        )
    }
}

/// The quintic Hermite polynomial on $[t_0, t_0 + h]$ that matches position, velocity and
/// acceleration `start` $= [p, v, a]$ at $t_0$ and `end` at $t_0 + h$, evaluated at
/// $t_0 + wh$: $[p, \dot p, \ddot p]$.
#[must_use]
pub fn quintic_hermite(start: [Vec3; 3], end: [Vec3; 3], h: f64, w: f64) -> [Vec3; 3] {
    let s = w;
    let (p0, p1) = (start[0], end[0]);
    let (v0, v1) = (start[1] * h, end[1] * h);
    let (a0, a1) = (start[2] * (h * h), end[2] * (h * h));
    let d = p1 - p0;
    let c = [
        p0,
        v0,
        a0 * 0.5,
        d * 10.0 - v0 * 6.0 - v1 * 4.0 - a0 * 1.5 + a1 * 0.5,
        d * -15.0 + v0 * 8.0 + v1 * 7.0 + a0 * 1.5 - a1,
        d * 6.0 - v0 * 3.0 - v1 * 3.0 - a0 * 0.5 + a1 * 0.5,
    ];
    let pos = c[0] + (c[1] + (c[2] + (c[3] + (c[4] + c[5] * s) * s) * s) * s) * s;
    let vel = c[1] + (c[2] * 2.0 + (c[3] * 3.0 + (c[4] * 4.0 + c[5] * (5.0 * s)) * s) * s) * s;
    let acc = c[2] * 2.0 + (c[3] * 6.0 + (c[4] * 12.0 + c[5] * (20.0 * s)) * s) * s;
    [pos, vel / h, acc / (h * h)]
}

impl Trajectory for Sampled {
    fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    fn at(&self, t: f64) -> TrajectorySample {
        let [x, xd, xdd] = self.evaluate(t);
        TrajectorySample { t, x, xd, xdd }
    }
}

/// A cart-space trajectory: [`Sampled`] cart positions $q$ (m) interpolated in cart space and
/// mapped to the TCP by the forward kinematics of `model`, $x = \mathrm{FK}(q)$, with
/// $\dot x, \ddot x$ from the model's velocity and acceleration maps (eqs. (13)–(14) for the
/// per-chain models). Give the controller's reference model: its IK then returns $q$ up to
/// round-off.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTrajectory {
    samples: Sampled,
    model: Model,
}

impl JointTrajectory {
    /// The trajectory of `samples` (cart positions) through `model`; checks that the forward
    /// kinematics is defined at every sample.
    ///
    /// # Errors
    /// [`SimulationError::InvalidConfig`] (`sampled.position`) naming the first sample whose
    /// forward kinematics fails, with the reason.
    pub fn new(samples: Sampled, model: Model) -> Result<Self, SimulationError> {
        let j = Self { samples, model };
        for (k, t) in j.samples.t.iter().enumerate() {
            j.tcp(*t).map_err(|e| {
                SimulationError::config(
                    "sampled.position",
                    format!("cart sample {k}: no forward kinematics: {e}"),
                )
            })?;
        }
        Ok(j)
    }

    /// The cart-space samples.
    #[must_use]
    pub fn samples(&self) -> &Sampled {
        &self.samples
    }

    /// The model that maps carts to the TCP.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The TCP sample at `t` (s).
    ///
    /// # Errors
    /// The forward kinematics' error.
    pub fn tcp(&self, t: f64) -> Result<TrajectorySample, crate::KinematicsError> {
        let [q, qd, qdd] = self.samples.evaluate(t);
        let (x, xd, xdd) = match &self.model {
            Model::Chain(m) => {
                let x = chain::forward(m, &q)?;
                let (xd, xdd) = chain_diff::tcp_motion(m, &x, &q, &qd, &qdd)?;
                (x, xd, xdd)
            }
            Model::General(r) => {
                let s = general::forward(r, &q, &mut Workspace::default())?;
                let (xd, xdd) = general_diff::tcp_motion(r, &s, &qd, &qdd)?;
                (s.tcp(r), xd, xdd)
            }
        };
        Ok(TrajectorySample { t, x, xd, xdd })
    }
}

impl Trajectory for JointTrajectory {
    fn duration(&self) -> f64 {
        self.samples.duration()
    }

    /// The TCP sample; where the forward kinematics fails between the checked samples, a
    /// non-finite sample, which the reference check reports with its index and time.
    fn at(&self, t: f64) -> TrajectorySample {
        self.tcp(t).unwrap_or(TrajectorySample {
            t,
            x: Vec3::repeat(f64::NAN),
            xd: Vec3::repeat(f64::NAN),
            xdd: Vec3::repeat(f64::NAN),
        })
    }
}
