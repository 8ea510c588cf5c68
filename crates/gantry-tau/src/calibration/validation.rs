//! Validation: forward kinematics of each validation pose against the measured TCP
//! [Dressler2007, Sec. III-A, Fig. 5].

use serde::Serialize;

use super::data::Measurement;
use crate::kinematics::{Workspace, chain, general};
use crate::robot::{ChainModel, Robot};

/// How to split a measurement set into calibration and validation poses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub enum Split {
    /// Even rows (0, 2, 4, …) calibrate, odd rows validate — the paper's every second pose
    /// (default).
    #[default]
    Alternate,
    /// The first fraction `f` ∈ (0, 1) of the rows calibrates, the rest validates.
    FirstFraction(f64),
    /// Every `n`-th row (`n` ≥ 2, rows `n-1, 2n-1, …`) validates, the rest calibrates.
    EveryNth(usize),
}

/// Splits `data` into `(calibration, validation)`, keeping the order.
#[must_use]
pub fn split(data: &[Measurement], rule: Split) -> (Vec<Measurement>, Vec<Measurement>) {
    let (cal, val) = split_indices(data.len(), rule);
    (
        cal.iter().map(|&k| data[k]).collect(),
        val.iter().map(|&k| data[k]).collect(),
    )
}

/// The 0-based row indices of [`split`]: `(calibration, validation)`.
#[must_use]
pub fn split_indices(n: usize, rule: Split) -> (Vec<usize>, Vec<usize>) {
    let is_validation = |k: usize| match rule {
        Split::Alternate => k % 2 == 1,
        Split::FirstFraction(f) => {
            let f = if f.is_finite() {
                f.clamp(0.0, 1.0)
            } else {
                0.5
            };
            k >= (f * n as f64).round() as usize
        }
        Split::EveryNth(m) => m >= 2 && k % m == m - 1,
    };
    (0..n).partition(|&k| !is_validation(k))
}

/// Summary statistics of the absolute TCP errors, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Poses with an error (forward kinematics solved).
    pub count: usize,
    /// Poses whose forward kinematics failed (not in the statistics).
    pub failed: usize,
    /// Mean, m.
    pub mean: f64,
    /// Median, m.
    pub median: f64,
    /// 95th percentile (linear interpolation between order statistics), m.
    pub p95: f64,
    /// Maximum, m.
    pub max: f64,
    /// Root mean square, m.
    pub rms: f64,
}

/// The quantile `p` ∈ [0, 1] of sorted values (linear interpolation), 0 for none.
#[must_use]
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => 0.0,
        1 => sorted[0],
        n => {
            let h = p.clamp(0.0, 1.0) * (n - 1) as f64;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// Statistics of per-pose errors (`None` = the pose failed). All zero when no pose succeeded.
#[must_use]
pub fn stats(errors: &[Option<f64>]) -> ErrorStats {
    let mut v: Vec<f64> = errors.iter().flatten().copied().collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let nf = n.max(1) as f64;
    ErrorStats {
        count: n,
        failed: errors.len() - n,
        mean: v.iter().sum::<f64>() / nf,
        median: quantile(&v, 0.5),
        p95: quantile(&v, 0.95),
        max: v.last().copied().unwrap_or(0.0),
        rms: (v.iter().map(|e| e * e).sum::<f64>() / nf).sqrt(),
    }
}

/// Per-pose errors and their statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Validation {
    /// $|\mathrm{FK}(q_k) - x_k|$ per validation pose, m (`None` where the FK failed).
    pub errors: Vec<Option<f64>>,
    /// Their statistics.
    pub stats: ErrorStats,
}

/// Validates a per-chain model: closed-form FK ([`chain::forward`]) of each pose's $q$ against
/// its measured TCP (same frame as the model).
#[must_use]
pub fn validate(model: &ChainModel, data: &[Measurement]) -> Validation {
    let errors: Vec<Option<f64>> = data
        .iter()
        .map(|m| chain::forward(model, &m.q).ok().map(|x| (x - m.tcp).norm()))
        .collect();
    Validation {
        stats: stats(&errors),
        errors,
    }
}

/// Validates a general robot: Newton FK ([`general::forward`], warm-started from the previous
/// pose) of each pose's $q$ against its measured TCP.
#[must_use]
pub fn validate_robot(robot: &Robot, data: &[Measurement]) -> Validation {
    let mut workspace = Workspace::default();
    let errors: Vec<Option<f64>> = data
        .iter()
        .map(|m| {
            let state = general::forward(robot, &m.q, &mut workspace).ok()?;
            Some((state.tcp(robot) - m.tcp).norm())
        })
        .collect();
    Validation {
        stats: stats(&errors),
        errors,
    }
}

/// The noise floor of the mean validation error for isotropic Gaussian tracker noise of standard
/// deviation `sigma` (m): even the true model's error $|n|$, $n \sim N(0, \sigma^2 I_3)$, has mean
/// $E|n| = 2\sigma\sqrt{2/\pi} \approx 1.596\,\sigma$ (a Maxwell distribution); its median is
/// $\approx 1.538\,\sigma$ and its 95th percentile $\approx 2.796\,\sigma$.
#[must_use]
pub fn noise_floor_mean(sigma: f64) -> f64 {
    2.0 * sigma * (2.0 / std::f64::consts::PI).sqrt()
}
