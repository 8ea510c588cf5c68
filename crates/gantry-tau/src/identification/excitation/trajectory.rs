//! The excitation trajectory: a finite Fourier series per cart ([`FourierExcitation`]).

use crate::identification::error::IdentificationError;
use crate::math::Vec3;
use crate::simulation::trajectory::{Trajectory, TrajectorySample, smootherstep};

/// A Fourier-series TCP trajectory (see the module documentation).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourierExcitation {
    /// $x_c$: the centre, world frame, m.
    pub centre: Vec3,
    /// $f_0$, Hz.
    pub base_frequency: f64,
    /// Per axis: $a_i$, the first harmonic's amplitude, m (harmonic $k$ has $a_i/k$).
    pub amplitude: Vec3,
    /// Per axis, per harmonic $k = 1..K$: the phase $\varphi_{ik}$, rad.
    pub phases: [Vec<f64>; 3],
    /// Duration, s.
    pub duration: f64,
    /// Fade-in time $s(t)$, s (0: none).
    pub ramp: f64,
}

impl Trajectory for FourierExcitation {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn at(&self, t: f64) -> TrajectorySample {
        let w0 = 2.0 * std::f64::consts::PI * self.base_frequency;
        let mut f = [Vec3::zeros(); 3];
        for i in 0..3 {
            for (k, phi) in self.phases[i].iter().enumerate() {
                let kk = (k + 1) as f64;
                let a = self.amplitude[i] / kk;
                let w = kk * w0;
                let arg = w * t + phi;
                f[0][i] += a * arg.sin();
                f[1][i] += a * w * arg.cos();
                f[2][i] -= a * w * w * arg.sin();
            }
        }
        let [s, sd, sdd] = if self.ramp > 0.0 {
            let [s, d, dd] = smootherstep(t / self.ramp);
            [s, d / self.ramp, dd / (self.ramp * self.ramp)]
        } else {
            [1.0, 0.0, 0.0]
        };
        TrajectorySample {
            t,
            x: self.centre + f[0] * s,
            xd: f[1] * s + f[0] * sd,
            xdd: f[2] * s + f[1] * (2.0 * sd) + f[0] * sdd,
        }
    }
}

impl FourierExcitation {
    /// Samples at `rate` (Hz) over $[0, T]$ with exact velocities and accelerations: the data
    /// of a trajectory file (`simulate --trajectory-file`), whose quintic Hermite interpolation
    /// matches position, velocity and acceleration at every sample.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] for a rate or a duration that is not finite and
    /// positive (`rate`, `duration`), or more than
    /// [`MAX_KNOTS`](crate::simulation::sampled::MAX_KNOTS) samples (`rate`).
    pub fn to_sampled(
        &self,
        rate: f64,
    ) -> Result<crate::simulation::SampledData, IdentificationError> {
        use crate::simulation::sampled::MAX_KNOTS;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(IdentificationError::invalid(
                "rate",
                format!("must be > 0 Hz (got {rate})"),
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(IdentificationError::invalid(
                "duration",
                format!("must be > 0 s (got {})", self.duration),
            ));
        }
        let intervals = (self.duration * rate).round().max(1.0);
        if intervals >= MAX_KNOTS as f64 {
            return Err(IdentificationError::invalid(
                "rate",
                format!(
                    "{} s at {rate} Hz is {intervals} samples, more than the limit of {MAX_KNOTS}",
                    self.duration
                ),
            ));
        }
        let n = intervals as usize;
        let samples: Vec<TrajectorySample> = (0..=n)
            .map(|k| self.at(self.duration * k as f64 / n as f64))
            .collect();
        Ok(crate::simulation::SampledData {
            t: samples.iter().map(|s| s.t).collect(),
            position: samples.iter().map(|s| s.x).collect(),
            velocity: Some(samples.iter().map(|s| s.xd).collect()),
            acceleration: Some(samples.iter().map(|s| s.xdd).collect()),
        })
    }
}
