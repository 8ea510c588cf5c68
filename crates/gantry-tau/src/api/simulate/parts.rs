//! The parts of a [`super::Simulation`] as `docs/json.md` and Python show them: the summary
//! (mm, N, s), the termination, the log as columns and as the CSV of `simulation.csv`.

use serde::Serialize;

use crate::simulation::log::COLUMNS;
use crate::simulation::{SimulationLog, Summary, Termination};

/// The summary of a run as `docs/json.md` writes it: forces in N, errors in mm, times in s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryJson {
    /// Largest cart error after the settling time per cart, mm.
    #[serde(rename = "cart_error_max_mm", serialize_with = "mm3")]
    pub cart_error_max: [f64; 3],
    /// Largest cart error of the whole run, mm.
    #[serde(
        rename = "cart_error_max_total_mm",
        serialize_with = "crate::api::units::mm"
    )]
    pub cart_error_max_total: f64,
    /// Largest feedforward force per cart, N.
    #[serde(rename = "ff_force_max_n")]
    pub ff_force_max: [f64; 3],
    /// Largest PID force per cart, N.
    #[serde(rename = "pid_force_max_n")]
    pub pid_force_max: [f64; 3],
    /// Largest PID force of the three, N.
    #[serde(rename = "pid_force_max_overall_n")]
    pub pid_force_max_overall: f64,
    /// RMS PID force per cart, N.
    #[serde(rename = "pid_force_rms_n")]
    pub pid_force_rms: [f64; 3],
    /// RMS PID force of the three, N.
    #[serde(rename = "pid_force_rms_overall_n")]
    pub pid_force_rms_overall: f64,
    /// Samples counted (after the settling time).
    pub samples: usize,
    /// Start of the summary window, s.
    #[serde(rename = "settling_time_s")]
    pub settling_time: f64,
    /// Largest TCP error, mm.
    #[serde(rename = "tcp_error_max_mm", serialize_with = "crate::api::units::mm")]
    pub tcp_error_max: f64,
    /// RMS TCP error, mm.
    #[serde(rename = "tcp_error_rms_mm", serialize_with = "crate::api::units::mm")]
    pub tcp_error_rms: f64,
}

/// Three lengths in m as mm.
fn mm3<S: serde::Serializer>(v: &[f64; 3], s: S) -> Result<S::Ok, S::Error> {
    crate::api::units::mm_seq(v, s)
}

impl From<&Summary> for SummaryJson {
    fn from(s: &Summary) -> Self {
        Self {
            cart_error_max: s.cart_error_max,
            cart_error_max_total: s.cart_error_max_total,
            ff_force_max: s.ff_force_max,
            pid_force_max: s.pid_force_max,
            pid_force_max_overall: s.pid_force_max_overall,
            pid_force_rms: s.pid_force_rms,
            pid_force_rms_overall: s.pid_force_rms_overall,
            samples: s.samples,
            settling_time: s.settling_time,
            tcp_error_max: s.tcp_error_max,
            tcp_error_rms: s.tcp_error_rms,
        }
    }
}

/// How a run ended, as Python shows it: `kind` `completed`, or `diverged` with `time_s` and
/// `reason`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TerminationJson {
    /// `completed` or `diverged`.
    pub kind: &'static str,
    /// When the run was stopped, s.
    #[serde(rename = "time_s", skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Why, in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl From<&Termination> for TerminationJson {
    fn from(t: &Termination) -> Self {
        match t {
            Termination::Completed => Self {
                kind: "completed",
                time: None,
                reason: None,
            },
            Termination::Diverged { time, reason } => Self {
                kind: "diverged",
                time: Some(*time),
                reason: Some(reason.to_string()),
            },
        }
    }
}

/// The log as columns (SI units, world frame), as Python shows it: `t` (N,), the others
/// (N, 3) but `tcp_error` (N,).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogColumns {
    /// Time, s.
    pub t: Vec<f64>,
    /// Cart references, m.
    pub q_ref: Vec<[f64; 3]>,
    /// Cart positions, m.
    pub q: Vec<[f64; 3]>,
    /// `q_ref - q`, m.
    pub cart_error: Vec<[f64; 3]>,
    /// Feedforward forces, N.
    pub tau_ff: Vec<[f64; 3]>,
    /// Controller (PID) forces, N.
    pub tau_pid: Vec<[f64; 3]>,
    /// Applied forces, N.
    pub tau: Vec<[f64; 3]>,
    /// TCP reference, m.
    pub tcp_ref: Vec<[f64; 3]>,
    /// TCP, m.
    pub tcp: Vec<[f64; 3]>,
    /// Plate rotation vector, rad.
    pub plate_rotation: Vec<[f64; 3]>,
    /// TCP error, m.
    pub tcp_error: Vec<f64>,
    /// Measured cart positions, m.
    pub q_measured: Vec<[f64; 3]>,
    /// Measured forces, N.
    pub tau_measured: Vec<[f64; 3]>,
}

impl From<&SimulationLog> for LogColumns {
    fn from(log: &SimulationLog) -> Self {
        let s = &log.samples;
        let col = |f: fn(&crate::simulation::LogSample) -> crate::math::Vec3| {
            s.iter().map(|x| f(x).into()).collect()
        };
        Self {
            t: s.iter().map(|x| x.t).collect(),
            q_ref: col(|x| x.q_ref),
            q: col(|x| x.q),
            cart_error: col(|x| x.cart_error),
            tau_ff: col(|x| x.tau_ff),
            tau_pid: col(|x| x.tau_pid),
            tau: col(|x| x.tau),
            tcp_ref: col(|x| x.tcp_ref),
            tcp: col(|x| x.tcp),
            plate_rotation: col(|x| x.plate_rotation),
            tcp_error: s.iter().map(|x| x.tcp_error).collect(),
            q_measured: col(|x| x.q_measured),
            tau_measured: col(|x| x.tau_measured),
        }
    }
}

/// The time series as CSV text (columns [`COLUMNS`], SI units, Rust's shortest round-trip
/// numbers): the samples `0, every, 2·every, …` (`every` 0 is taken as 1); returns the text and
/// the rows written.
#[must_use]
pub fn log_csv(log: &SimulationLog, every: usize) -> (String, usize) {
    use std::fmt::Write as _;
    let mut out = COLUMNS.join(",");
    out.push('\n');
    let mut rows = 0;
    for s in log.samples.iter().step_by(every.max(1)) {
        for (i, v) in s.values().iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            let _ = write!(out, "{v}");
        }
        out.push('\n');
        rows += 1;
    }
    (out, rows)
}

/// `N` of "every N-th sample" in words: "every sample", "every 20th sample".
#[must_use]
pub fn every_nth(n: std::num::NonZeroUsize) -> String {
    let n = n.get();
    let suffix = match (n % 10, n % 100) {
        _ if n == 1 => return "every sample".to_owned(),
        (1, r) if r != 11 => "st",
        (2, r) if r != 12 => "nd",
        (3, r) if r != 13 => "rd",
        _ => "th",
    };
    format!("every {n}{suffix} sample")
}

/// `#[serde(serialize_with)]` of a [`Summary`] (SI) as its [`SummaryJson`] form.
pub(crate) fn summary_json<S: serde::Serializer>(m: &Summary, s: S) -> Result<S::Ok, S::Error> {
    SummaryJson::from(m).serialize(s)
}

#[cfg(test)]
mod tests {
    use std::num::NonZeroUsize;

    use super::every_nth;

    #[test]
    fn ordinals_in_words() {
        let w = |n: usize| every_nth(NonZeroUsize::new(n).expect("n > 0"));
        assert_eq!(w(1), "every sample");
        assert_eq!(w(2), "every 2nd sample");
        assert_eq!(w(11), "every 11th sample");
        assert_eq!(w(20), "every 20th sample");
        assert_eq!(w(21), "every 21st sample");
        assert_eq!(w(113), "every 113th sample");
    }
}
