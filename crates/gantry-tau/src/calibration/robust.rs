//! Blunder detection: standardized TCP residuals against a robust scale, iterated.
//!
//! **The rule.** After a fit, every pose $k$ gets its TCP residual
//! $e_k = s_k\,|\mathrm{FK}(q_k) - x_k|$ (the calibrated model's forward kinematics at the recorded
//! cart positions against the measured TCP, $s_k$ the square root of the pose's normalised
//! weight; a pose where the forward kinematics has no solution has $e_k = \infty$). The robust
//! scale is $\hat\sigma = \max(\operatorname{median}_k e_k / 1.5382,\ \sigma_{\min})$ — for an
//! isotropic Gaussian error of σ per axis, $|e|/\sigma$ is χ-distributed with 3 degrees of
//! freedom, whose median is 1.5382. A pose with $e_k > t\,\hat\sigma$ ($t$ = 5 by default: a
//! clean pose exceeds it with probability $1.4\cdot10^{-5}$) is an outlier. With
//! [`OutlierPolicy::Reject`] the fit is repeated without the outliers and the rule re-applied to
//! *every* pose with the new fit (a pose rejected early can come back), until the set does not
//! change (at most [`OutlierOptions::max_rounds`] fits). Blunders are rare: when more than 5 % of
//! the poses exceed the limit, the residuals are the model's misfit (a robot outside the model's
//! family), and the limit is raised to twice the 95th percentile ([`OutlierOptions::max_fraction`]).
//!
//! **The start.** A gross blunder (a wrong row, a cart position from another pose) can pull the
//! first fit far away. Before it, the nominal model's registration residuals screen the poses
//! with the same rule at $t_0 = 10$ against their own robust scale (the nominal model's error,
//! ~mm), and the registration is repeated without them. The screen only chooses the first fit's
//! poses; every later round judges all poses again.
//!
//! Blunders are found with the non-parallel model, whose residuals on a real Gantry-Tau are
//! tracker noise plus sub-noise model error; the parallel model is fitted on the same poses
//! (its residuals carry the track misalignment, which is systematic, not a blunder).

use serde::Serialize;

use super::data::Measurement;
use super::per_chain::CalibrationError;
use crate::kinematics::chain;
use crate::math::Vec3;
use crate::robot::ChainModel;

/// The median of $|e|/\sigma$ for a 3-D isotropic Gaussian error (χ with 3 degrees of freedom).
pub const CHI3_MEDIAN: f64 = 1.538_172_254_021_6;

/// What to do with outliers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OutlierPolicy {
    /// Find them, fit without them, list them (default).
    #[default]
    Reject,
    /// Find and list them, but fit on every pose.
    Report,
    /// No detection.
    Keep,
}

/// Options of the blunder detection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OutlierOptions {
    /// Policy. Default [`OutlierPolicy::Reject`].
    pub policy: OutlierPolicy,
    /// $t$: a pose is an outlier when $e_k > t\hat\sigma$. Default 5.
    pub threshold: f64,
    /// $\sigma_{\min}$, m: the robust scale is never taken below this (noise-free synthetic
    /// data would otherwise call round-off an outlier). Default 1 µm. Serialised as
    /// `min_sigma_m`.
    #[serde(rename = "min_sigma_m")]
    pub min_sigma: f64,
    /// Most fits. Default 10.
    pub max_rounds: usize,
    /// Blunders are rare: when more than this fraction of the poses exceed $t\hat\sigma$, the
    /// residuals are the model's systematic misfit, not blunders, and the limit becomes
    /// $\max(t\hat\sigma,\ 2\,e_{(1-f)})$ with $e_{(1-f)}$ the $(1-f)$-quantile of the
    /// residuals: a blunder must stand out from the misfit too. Default 0.05.
    pub max_fraction: f64,
}

impl Default for OutlierOptions {
    fn default() -> Self {
        Self {
            policy: OutlierPolicy::Reject,
            threshold: 5.0,
            min_sigma: 1e-6,
            max_rounds: 10,
            max_fraction: 0.05,
        }
    }
}

/// Range of [`OutlierOptions::threshold`]: below 1 σ̂ most clean poses are "blunders", above
/// $10^3$ none ever is.
pub const THRESHOLD_RANGE: std::ops::RangeInclusive<f64> = 1.0..=1e3;
/// Range of [`OutlierOptions::min_sigma`], m: a floor above 1 cm (a limit of 5 cm at the
/// default threshold) turns the rule off as an infinite one would; below 1 pm the standardized
/// residuals $e_k/\hat\sigma$ can overflow.
pub const MIN_SIGMA_RANGE: std::ops::RangeInclusive<f64> = 1e-12..=1e-2;
/// Most fits of [`OutlierOptions::max_rounds`].
pub const MAX_ROUNDS: usize = 1000;

impl OutlierOptions {
    /// Checks the options: [`OutlierOptions::threshold`] in [`THRESHOLD_RANGE`],
    /// [`OutlierOptions::min_sigma`] in [`MIN_SIGMA_RANGE`], [`OutlierOptions::max_rounds`] in
    /// [1, [`MAX_ROUNDS`]], [`OutlierOptions::max_fraction`] in [0, 0.5] (more than half the
    /// poses cannot be blunders: the median would be one).
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the option (`outliers.min_sigma_m`, …).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        CalibrationError::check_range("outliers.threshold", self.threshold, THRESHOLD_RANGE)?;
        CalibrationError::check_range("outliers.min_sigma_m", self.min_sigma, MIN_SIGMA_RANGE)?;
        CalibrationError::check_range("outliers.max_fraction", self.max_fraction, 0.0..=0.5)?;
        if !(1..=MAX_ROUNDS).contains(&self.max_rounds) {
            return Err(CalibrationError::InvalidOption {
                option: "outliers.max_rounds".into(),
                reason: format!("must be in [1, {MAX_ROUNDS}] (got {})", self.max_rounds),
            });
        }
        Ok(())
    }
}

/// The threshold of the screen before the first fit (against the nominal model).
pub(crate) const SCREEN_THRESHOLD: f64 = 10.0;

/// One outlier.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Outlier {
    /// 0-based index into the measurements given to the calibration.
    pub index: usize,
    /// $e_k$, m (`None`: the forward kinematics has no solution at its $q$).
    pub residual_m: Option<f64>,
    /// $e_k/\hat\sigma$ (`None` with `residual_m`).
    pub standardized: Option<f64>,
}

/// The outcome of the blunder detection.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutlierReport {
    /// The options used.
    pub options: OutlierOptions,
    /// $\hat\sigma$ of the last round, m (`None` without detection).
    pub robust_sigma_m: Option<f64>,
    /// The limit of the last round, m: $t\hat\sigma$, or the raised limit when the residuals
    /// are systematic (`None` without detection).
    pub limit_m: Option<f64>,
    /// `true` when more than [`OutlierOptions::max_fraction`] of the poses exceeded
    /// $t\hat\sigma$ (the model does not fit to the noise: see [`OutlierOptions::max_fraction`]).
    pub systematic: bool,
    /// Fits made.
    pub rounds: usize,
    /// The outliers (with [`OutlierPolicy::Reject`]: the poses left out of the fit).
    pub outliers: Vec<Outlier>,
}

/// Per pose the square roots of its three coordinates' weights, normalised to mean 1 over
/// every coordinate of every pose: $1/\sigma_a^2$ for a pose with per-axis σ's
/// ([`Measurement::axis_sigma`]), else its [`Measurement::weight`] on each axis. Without per-axis
/// σ's these are [`normalised_sqrt_weights`] on each axis.
pub(crate) fn normalised_sqrt_axis_weights(data: &[Measurement]) -> Vec<crate::math::Vec3> {
    use crate::math::Vec3;
    if data.iter().all(|m| m.axis_sigma.is_none()) {
        return normalised_sqrt_weights(data)
            .into_iter()
            .map(Vec3::repeat)
            .collect();
    }
    let w: Vec<Vec3> = data
        .iter()
        .map(|m| match m.axis_sigma {
            Some(s) => s.map(|v| 1.0 / (v * v)),
            None => Vec3::repeat(m.weight),
        })
        .collect();
    let mean = w.iter().map(Vec3::sum).sum::<f64>() / (3 * data.len().max(1)) as f64;
    w.iter().map(|v| v.map(|a| (a / mean).sqrt())).collect()
}

impl OutlierReport {
    /// The report of a fit without detection.
    #[must_use]
    pub fn none(options: OutlierOptions) -> Self {
        Self {
            options,
            robust_sigma_m: None,
            limit_m: None,
            systematic: false,
            rounds: 1,
            outliers: Vec::new(),
        }
    }
}

/// $e_k$ of every pose (`None` where the forward kinematics of `model` has no solution), m;
/// `s` the square roots of the normalised weights.
#[must_use]
pub fn tcp_residuals(model: &ChainModel, data: &[Measurement], s: &[f64]) -> Vec<Option<f64>> {
    let q: Vec<Vec3> = data.iter().map(|m| m.q).collect();
    chain::forward_many(model, &q)
        .into_iter()
        .zip(data)
        .zip(s)
        .map(|((x, m), s)| x.map(|x| s * (x - m.tcp).norm()).filter(|e| e.is_finite()))
        .collect()
}

/// $\hat\sigma$ of residuals (`None` counts as infinite), floored at `min_sigma`.
#[must_use]
pub fn robust_sigma(residuals: &[Option<f64>], min_sigma: f64) -> f64 {
    let mut v: Vec<f64> = residuals
        .iter()
        .map(|e| e.unwrap_or(f64::INFINITY))
        .collect();
    if v.is_empty() {
        return min_sigma;
    }
    let mid = v.len() / 2;
    let (_, median, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let median = *median;
    if median.is_finite() {
        (median / CHI3_MEDIAN).max(min_sigma)
    } else {
        f64::INFINITY
    }
}

/// The limit of the rule, m, and whether the residuals are systematic: $t\hat\sigma$, raised to
/// $2\,e_{(1-f)}$ when more than the fraction $f$ of the poses exceed it
/// ([`OutlierOptions::max_fraction`]).
#[must_use]
pub fn limit(residuals: &[Option<f64>], sigma: f64, options: &OutlierOptions) -> (f64, bool) {
    let base = options.threshold * sigma;
    let n = residuals.len();
    let beyond = residuals
        .iter()
        .filter(|e| e.is_none_or(|e| e > base))
        .count();
    if n == 0 || beyond as f64 <= options.max_fraction * n as f64 {
        return (base, false);
    }
    let mut finite: Vec<f64> = residuals.iter().flatten().copied().collect();
    finite.sort_by(f64::total_cmp);
    let k = (((1.0 - options.max_fraction) * finite.len() as f64) as usize)
        .min(finite.len().saturating_sub(1));
    let quantile = finite.get(k).copied().unwrap_or(f64::INFINITY);
    (base.max(2.0 * quantile), true)
}

/// The poses with $e_k >$ `limit_m` (or no forward kinematics), standardized by `sigma`.
#[must_use]
pub fn outliers(residuals: &[Option<f64>], sigma: f64, limit_m: f64) -> Vec<Outlier> {
    residuals
        .iter()
        .enumerate()
        .filter(|(_, e)| e.is_none_or(|e| e > limit_m))
        .map(|(index, e)| Outlier {
            index,
            residual_m: *e,
            standardized: e.map(|e| e / sigma),
        })
        .collect()
}

/// The use-flags of the poses that pass: those not in `outliers`.
pub(crate) fn inliers(n: usize, outliers: &[Outlier]) -> Vec<bool> {
    let mut keep = vec![true; n];
    for o in outliers {
        keep[o.index] = false;
    }
    keep
}

/// The measurements whose flag in `use_it` is set.
pub(crate) fn selected(data: &[Measurement], use_it: &[bool]) -> Vec<Measurement> {
    data.iter()
        .zip(use_it)
        .filter(|(_, u)| **u)
        .map(|(m, _)| *m)
        .collect()
}

/// $s_k = \sqrt{w_k/\bar w}$: the square roots of the weights normalised to mean 1.
pub(crate) fn normalised_sqrt_weights<'a, I>(data: I) -> Vec<f64>
where
    I: IntoIterator<Item = &'a Measurement>,
    I::IntoIter: Clone + ExactSizeIterator,
{
    let data = data.into_iter();
    let first = data.clone().next().map_or(1.0, |m| m.weight);
    if data.clone().all(|m| m.weight == first) {
        // Equal weights (no `sigma` column): exactly 1, without a square root per pose.
        return vec![1.0; data.len()];
    }
    let mean = data.clone().map(|m| m.weight).sum::<f64>() / data.len().max(1) as f64;
    data.map(|m| (m.weight / mean).sqrt()).collect()
}

impl OutlierReport {
    /// The outliers among other poses `data` (e.g. the validation poses) by this report's rule:
    /// the residuals of `model` (the calibration's detector, the non-parallel model) against the
    /// same robust σ and limit. Empty without detection.
    #[must_use]
    pub fn judge(&self, model: &ChainModel, data: &[Measurement]) -> Vec<Outlier> {
        match (self.robust_sigma_m, self.limit_m) {
            (Some(sigma), Some(limit)) => {
                let s = normalised_sqrt_weights(data);
                outliers(&tcp_residuals(model, data, &s), sigma, limit)
            }
            _ => Vec::new(),
        }
    }

    /// The poses of `data` a fit under this report's policy uses: without `outliers` when the
    /// policy is [`OutlierPolicy::Reject`], all of them otherwise.
    #[must_use]
    pub fn kept(&self, data: &[Measurement], outliers: &[Outlier]) -> Vec<Measurement> {
        if self.options.policy == OutlierPolicy::Reject {
            selected(data, &inliers(data.len(), outliers))
        } else {
            data.to_vec()
        }
    }
}
