//! The time series of a simulation run and its summary.

use serde::{Deserialize, Serialize};

use crate::math::Vec3;

/// One row of the log, at a control sample $t_k$ (before the force of period $k$ acts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogSample {
    /// Time, s.
    pub t: f64,
    /// Cart reference $q_{ref}$, m.
    pub q_ref: Vec3,
    /// Cart position $q$ of the plant, m.
    pub q: Vec3,
    /// Cart error $q_{ref} - q$, m.
    pub cart_error: Vec3,
    /// Feedforward force $\tau_{ff}$ applied in this period, N.
    pub tau_ff: Vec3,
    /// PID force $\tau_{PID}$, N.
    pub tau_pid: Vec3,
    /// Force applied to the plant (sum, after the force limit), N.
    pub tau: Vec3,
    /// TCP reference, world frame, m.
    pub tcp_ref: Vec3,
    /// TCP of the plant, world frame, m.
    pub tcp: Vec3,
    /// TCP error $|x_{ref} - x|$, m.
    pub tcp_error: f64,
    /// Plate orientation of the plant as a rotation vector (axis times angle, rad, world
    /// frame; zero for plants whose plate does not turn).
    pub plate_rotation: Vec3,
    /// Cart positions as the controller measured them (noise and encoder resolution of
    /// [`super::run::Measurement`]; equal to `q` without), m.
    pub q_measured: Vec3,
    /// The applied force as the drive measures it (`tau` plus the force noise of
    /// [`super::run::Measurement`]), N.
    pub tau_measured: Vec3,
}

/// Number of columns of [`LogSample::values`].
pub const COLUMN_COUNT: usize = 35;

/// Names of the columns of [`LogSample::values`], for a CSV header. The measured positions
/// and forces (`q_meas_i`, `tau_meas_i`) come last: what `gantry-tau identify` reads.
pub const COLUMNS: [&str; COLUMN_COUNT] = [
    "t",
    "q_ref_1",
    "q_ref_2",
    "q_ref_3",
    "q_1",
    "q_2",
    "q_3",
    "e_1",
    "e_2",
    "e_3",
    "tau_ff_1",
    "tau_ff_2",
    "tau_ff_3",
    "tau_pid_1",
    "tau_pid_2",
    "tau_pid_3",
    "tau_1",
    "tau_2",
    "tau_3",
    "tcp_ref_x",
    "tcp_ref_y",
    "tcp_ref_z",
    "tcp_x",
    "tcp_y",
    "tcp_z",
    "plate_rx",
    "plate_ry",
    "plate_rz",
    "tcp_error",
    "q_meas_1",
    "q_meas_2",
    "q_meas_3",
    "tau_meas_1",
    "tau_meas_2",
    "tau_meas_3",
];

impl LogSample {
    /// The row as numbers in the order of [`COLUMNS`] (SI units).
    #[must_use]
    pub fn values(&self) -> [f64; COLUMN_COUNT] {
        let mut v = [0.0; COLUMN_COUNT];
        v[0] = self.t;
        for (j, x) in [
            self.q_ref,
            self.q,
            self.cart_error,
            self.tau_ff,
            self.tau_pid,
            self.tau,
            self.tcp_ref,
            self.tcp,
        ]
        .iter()
        .enumerate()
        {
            for i in 0..3 {
                v[1 + 3 * j + i] = x[i];
            }
        }
        for i in 0..3 {
            v[25 + i] = self.plate_rotation[i];
        }
        v[28] = self.tcp_error;
        for i in 0..3 {
            v[29 + i] = self.q_measured[i];
            v[32 + i] = self.tau_measured[i];
        }
        v
    }

    /// The plate's tilt: the angle of its rotation from the plate frame's nominal orientation,
    /// rad.
    #[must_use]
    pub fn plate_tilt(&self) -> f64 {
        self.plate_rotation.norm()
    }
}

/// Statistics of a run after the settling time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Samples with $t \ge$ this time are counted, s (the paper: 5).
    pub settling_time: f64,
    /// Number of samples counted.
    pub samples: usize,
    /// $\max_k |\tau_{PID,i}|$ per cart after settling, N — the estimate of the feedforward
    /// model's error [Dressler2007, Sec. III-B: 0–60 N].
    pub pid_force_max: [f64; 3],
    /// RMS of $\tau_{PID,i}$ per cart after settling, N.
    pub pid_force_rms: [f64; 3],
    /// Largest of [`Summary::pid_force_max`], N.
    pub pid_force_max_overall: f64,
    /// RMS over the three carts, $\sqrt{\sum_i \mathrm{rms}_i^2/3}$, N.
    pub pid_force_rms_overall: f64,
    /// $\max_k |\tau_{ff,i}|$ per cart after settling, N (for scale).
    pub ff_force_max: [f64; 3],
    /// RMS of the TCP error $|x_{ref} - x|$ after settling, m.
    pub tcp_error_rms: f64,
    /// Maximum TCP error after settling, m.
    pub tcp_error_max: f64,
    /// $\max_k |q_{ref,i} - q_i|$ per cart after settling, m.
    pub cart_error_max: [f64; 3],
    /// Maximum cart error over the whole run (including the start), m.
    pub cart_error_max_total: f64,
}

/// The log of a run: one [`LogSample`] per control sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimulationLog {
    /// The rows, in time order.
    pub samples: Vec<LogSample>,
}

/// The RMS of `values` (`n` of them, their sum of squares `sq`, largest magnitude `max`): the
/// plain `sqrt(sq / n)`, or, when the squares overflow (forces near `f64::MAX`), the same scaled
/// by `max` so that finite values keep a finite RMS.
fn rms(sq: f64, n: f64, max: f64, values: impl Iterator<Item = f64>) -> f64 {
    if sq.is_finite() || !max.is_finite() || max == 0.0 {
        return (sq / n).sqrt();
    }
    let scaled: f64 = values.map(|v| (v / max) * (v / max)).sum();
    max * (scaled / n).sqrt()
}

impl SimulationLog {
    /// The largest plate tilt over the run, rad (see [`LogSample::plate_tilt`]).
    #[must_use]
    pub fn max_plate_tilt(&self) -> f64 {
        self.samples
            .iter()
            .map(LogSample::plate_tilt)
            .fold(0.0, f64::max)
    }

    /// Summary statistics over the samples with $t \ge$ `settling_time` (all zero if none).
    #[must_use]
    pub fn summary(&self, settling_time: f64) -> Summary {
        let after: Vec<&LogSample> = self
            .samples
            .iter()
            .filter(|s| s.t >= settling_time - 1e-12)
            .collect();
        let n = after.len();
        let mut pid_max = [0.0_f64; 3];
        let mut pid_sq = [0.0_f64; 3];
        let mut ff_max = [0.0_f64; 3];
        let mut e_max = [0.0_f64; 3];
        let (mut tcp_sq, mut tcp_max) = (0.0_f64, 0.0_f64);
        for s in &after {
            for i in 0..3 {
                pid_max[i] = pid_max[i].max(s.tau_pid[i].abs());
                pid_sq[i] += s.tau_pid[i] * s.tau_pid[i];
                ff_max[i] = ff_max[i].max(s.tau_ff[i].abs());
                e_max[i] = e_max[i].max(s.cart_error[i].abs());
            }
            tcp_sq += s.tcp_error * s.tcp_error;
            tcp_max = tcp_max.max(s.tcp_error);
        }
        let denom = n.max(1) as f64;
        let pid_rms: [f64; 3] = std::array::from_fn(|i| {
            rms(
                pid_sq[i],
                denom,
                pid_max[i],
                after.iter().map(|s| s.tau_pid[i]),
            )
        });
        let total = self
            .samples
            .iter()
            .map(|s| s.cart_error.amax())
            .fold(0.0_f64, f64::max);
        Summary {
            settling_time,
            samples: n,
            pid_force_max: pid_max,
            pid_force_rms: pid_rms,
            pid_force_max_overall: pid_max.iter().copied().fold(0.0, f64::max),
            pid_force_rms_overall: rms(
                pid_rms.iter().map(|x| x * x).sum::<f64>(),
                3.0,
                pid_max.iter().copied().fold(0.0, f64::max),
                pid_rms.iter().copied(),
            ),
            ff_force_max: ff_max,
            tcp_error_rms: rms(tcp_sq, denom, tcp_max, after.iter().map(|s| s.tcp_error)),
            tcp_error_max: tcp_max,
            cart_error_max: e_max,
            cart_error_max_total: total,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::rms;

    #[test]
    fn an_rms_of_huge_values_is_finite() {
        let v = [1e308, -1e308, 1e308];
        let sq: f64 = v.iter().map(|x| x * x).sum();
        let r = rms(sq, 3.0, 1e308, v.iter().copied());
        assert!((r - 1e308).abs() < 1e293, "{r}");
        assert_eq!(rms(12.0, 3.0, 2.0, [2.0, -2.0, 2.0].into_iter()), 2.0);
    }
}
