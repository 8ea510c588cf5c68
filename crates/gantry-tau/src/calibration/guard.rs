//! The identifiability guard: is a calibration result to be trusted?
//!
//! Before a calibrated model is used, three checks per chain (limits in [`GuardLimits`],
//! documented in `docs/calibration.md`):
//! 1. **Conditioning**: the condition number of the column-scaled identification Jacobian
//!    ([`super::identify::Identifiability::condition_number`]) at most
//!    [`GuardLimits::max_condition_number`].
//! 2. **Precision**: each parameter's standard deviation (from the residual noise of the
//!    non-parallel fit, the measurement noise: the parallel model's systematic misfit is not
//!    counted as imprecision) at most
//!    [`GuardLimits::max_sigma_length_m`] for lengths and offsets and
//!    [`GuardLimits::max_sigma_direction`] for track-vector components and angles.
//! 3. **Plausibility**: the change from the nominal model (registered into the measurement
//!    frame) at most the `max_*_change` limits — a fit that moved a link by 0.9 m has not found
//!    the robot, whatever its residual says.
//!
//! A failure names the parameter, the value and the limit, and says what in the poses would
//! explain it ([`pose_hint`]): all poses within a few mm of one plane or line, a cart that
//! hardly moves, or too few poses.

use serde::Serialize;
use thiserror::Error;

use super::identify::Identifiability;
use super::per_chain::CalibrationError;
use crate::math::{Mat3, Vec3};
use crate::robot::{Chain, TrackLayout};

/// The limits of the guard.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GuardLimits {
    /// Largest condition number of the column-scaled Jacobian. Default $10^6$ (a well-spread
    /// campaign gives $10^3$–$10^4$; one layer of poses $\sim 10^5$–$10^6$ with σ's of 0.1 m).
    pub max_condition_number: f64,
    /// Largest σ of a length $L_i$ or an offset component $a_{i,\cdot}$, m. Default 2 mm (a
    /// robot outside the model's family, e.g. `sec2d-test` with twisted clusters, reaches ~1 mm
    /// at 390 well-spread poses through its misfit; a degenerate pose set 10–100 mm).
    pub max_sigma_length_m: f64,
    /// Largest σ of a track-vector component (m/m) or a direction angle (rad). Default
    /// $10^{-3}$ (0.057°).
    pub max_sigma_direction: f64,
    /// Largest $|L_i - L_i^{\text{nominal}}|$, m. Default 0.05.
    pub max_length_change_m: f64,
    /// Largest $|a_i - a_i^{\text{nominal}}|$ (nominal registered into the measurement
    /// frame), m. Default 0.05.
    pub max_offset_change_m: f64,
    /// Largest angle between $c_i$ and the registered nominal $c_i$, degrees. Default 2.
    pub max_direction_change_deg: f64,
    /// Largest $\big||c_i|/|c_i^{\text{nominal}}| - 1\big|$. Default 0.02.
    pub max_scale_change: f64,
}

impl Default for GuardLimits {
    fn default() -> Self {
        Self {
            max_condition_number: 1e6,
            max_sigma_length_m: 2e-3,
            max_sigma_direction: 1e-3,
            max_length_change_m: 0.05,
            max_offset_change_m: 0.05,
            max_direction_change_deg: 2.0,
            max_scale_change: 0.02,
        }
    }
}

impl GuardLimits {
    /// Checks that every limit is finite and > 0 (an infinite or NaN limit would turn its check
    /// off, or fail every calibration; [`super::CalibrationOptions::enforce_guard`] is the way
    /// to not enforce the guard) and the condition number's at least 1.
    ///
    /// # Errors
    /// [`CalibrationError::InvalidOption`] naming the limit (`guard.max_sigma_length_m`, …).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let limits = [
            ("guard.max_sigma_length_m", self.max_sigma_length_m),
            ("guard.max_sigma_direction", self.max_sigma_direction),
            ("guard.max_length_change_m", self.max_length_change_m),
            ("guard.max_offset_change_m", self.max_offset_change_m),
            (
                "guard.max_direction_change_deg",
                self.max_direction_change_deg,
            ),
            ("guard.max_scale_change", self.max_scale_change),
        ];
        CalibrationError::check_range(
            "guard.max_condition_number",
            self.max_condition_number,
            1.0..=f64::MAX,
        )?;
        for (name, v) in limits {
            CalibrationError::check_range(name, v, f64::MIN_POSITIVE..=f64::MAX)?;
        }
        Ok(())
    }
}

/// Which check failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GuardCheck {
    /// The condition number.
    Conditioning,
    /// A parameter's σ.
    Precision,
    /// The change from the nominal.
    Plausibility,
}

/// A failed check of the guard.
#[derive(Clone, Debug, PartialEq, Error, Serialize)]
#[error("{}", self.message())]
pub struct GuardFailure {
    /// The model.
    pub layout: TrackLayout,
    /// The check.
    pub check: GuardCheck,
    /// The parameter (`L2`, `a1_z`, `c3`, …) or `chain 2` for the conditioning.
    pub parameter: String,
    /// Its value (σ, change or condition number; m, m/m, rad or degrees as the limit).
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// What in the poses explains it, and what would fix it.
    pub hint: String,
}

impl GuardFailure {
    fn message(&self) -> String {
        let model = match self.layout {
            TrackLayout::Parallel => "parallel",
            TrackLayout::Nonparallel => "non-parallel",
        };
        let p = &self.parameter;
        let length = p.starts_with('L') || p.starts_with('a');
        let q = |v: f64| {
            if !v.is_finite() {
                "unbounded".to_owned()
            } else if length {
                format!("{} mm", sci(v * 1e3))
            } else {
                sci(v)
            }
        };
        let what = match self.check {
            GuardCheck::Conditioning => format!(
                "{p}: condition number {} exceeds the limit {}",
                sci(self.value),
                sci(self.limit)
            ),
            GuardCheck::Precision => format!(
                "σ({p}) = {} exceeds the limit {}",
                q(self.value),
                q(self.limit)
            ),
            GuardCheck::Plausibility => format!(
                "{p} moved {} from the nominal (limit {})",
                q(self.value),
                q(self.limit)
            ),
        };
        format!(
            "the {model} model is not identifiable from these poses: {what}; {}",
            self.hint
        )
    }
}

fn sci(v: f64) -> String {
    if !v.is_finite() {
        "unbounded".to_owned()
    } else if v == 0.0 || (1e-2..1e5).contains(&v.abs()) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.3e}")
    }
}

/// What a calibrated chain is checked against.
pub(crate) struct ChainCheck<'a> {
    pub chain: usize,
    pub fitted: &'a Chain,
    pub nominal: &'a Chain,
    pub identifiability: &'a Identifiability,
    /// The factor from the fit's own residual noise to the measurement noise (1 for the
    /// non-parallel model; for the parallel model the non-parallel fit's residual σ over its
    /// own, so that its systematic misfit does not count as imprecision).
    pub noise_ratio: f64,
}

/// All failed checks of one model (empty: trusted). `hint` is computed once for the poses.
pub(crate) fn check(
    layout: TrackLayout,
    chains: &[ChainCheck<'_>],
    limits: &GuardLimits,
    hint: &dyn Fn() -> String,
) -> Vec<GuardFailure> {
    let mut out = Vec::new();
    // The parameter's name is formatted only for a failure.
    let mut fail = |check, parameter: &dyn Fn() -> String, value: f64, limit: f64| {
        if value.is_nan() || value > limit {
            out.push(GuardFailure {
                layout,
                check,
                parameter: parameter(),
                value,
                limit,
                hint: String::new(),
            });
        }
    };
    for c in chains {
        let id = c.identifiability;
        for (name, sigma) in id.names.iter().zip(&id.std_dev) {
            let limit = if name.starts_with('L') || name.starts_with('a') {
                limits.max_sigma_length_m
            } else {
                limits.max_sigma_direction
            };
            fail(
                GuardCheck::Precision,
                &|| name.clone(),
                sigma * c.noise_ratio,
                limit,
            );
        }
    }
    for c in chains {
        let i = c.chain;
        let (f, n) = (c.fitted, c.nominal);
        fail(
            GuardCheck::Plausibility,
            &|| format!("L{i}"),
            (f.length - n.length).abs(),
            limits.max_length_change_m,
        );
        fail(
            GuardCheck::Plausibility,
            &|| format!("a{i}"),
            (f.offset - n.offset).norm(),
            limits.max_offset_change_m,
        );
        let angle = f.c.cross(&n.c).norm().atan2(f.c.dot(&n.c)).to_degrees();
        fail(
            GuardCheck::Plausibility,
            &|| format!("direction c{i} (degrees)"),
            angle,
            limits.max_direction_change_deg,
        );
        fail(
            GuardCheck::Plausibility,
            &|| format!("scale |c{i}| (relative)"),
            (f.c.norm() / n.c.norm() - 1.0).abs(),
            limits.max_scale_change,
        );
    }
    for c in chains {
        fail(
            GuardCheck::Conditioning,
            &|| format!("chain {}", c.chain),
            c.identifiability.condition_number,
            limits.max_condition_number,
        );
    }
    if !out.is_empty() {
        let h = hint();
        for f in &mut out {
            f.hint.clone_from(&h);
        }
    }
    out
}

/// What in the poses (TCPs `x`, measurement frame; cart positions `q`; stroke lengths) would
/// make parameters unidentifiable, with the fix, in words.
#[must_use]
pub fn pose_hint(x: &[Vec3], q: &[Vec3], strokes: [f64; 3]) -> String {
    let n = x.len();
    if n == 0 {
        return "no poses".to_owned();
    }
    let mean = x.iter().sum::<Vec3>() / n as f64;
    let cov: Mat3 = x
        .iter()
        .map(|p| (p - mean) * (p - mean).transpose())
        .sum::<Mat3>()
        / n as f64;
    let eig = cov.symmetric_eigen();
    let mut axes: Vec<Vec3> = (0..3).map(|k| eig.eigenvectors.column(k).into()).collect();
    let values = eig.eigenvalues;
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    axes = order.iter().map(|&k| axes[k]).collect();
    let reach = |u: &Vec3| {
        x.iter()
            .map(|p| (p - mean).dot(u).abs())
            .fold(0.0_f64, f64::max)
    };
    let (span, width, thickness) = (reach(&axes[0]), reach(&axes[1]), reach(&axes[2]));
    let mm = |v: f64| format!("{:.1} mm", v * 1e3);
    if width <= 0.05 * span {
        return format!(
            "all {n} poses lie within {} of one line: measure poses spread in all three directions",
            mm(width.max(thickness))
        );
    }
    if thickness <= 0.05 * span {
        let u = axes[2];
        return format!(
            "all {n} poses lie within {} of one plane (normal ({:.3}, {:.3}, {:.3})): measure poses \
             off that plane (e.g. at several heights)",
            mm(thickness),
            u.x,
            u.y,
            u.z
        );
    }
    for i in 0..3 {
        let (lo, hi) = q
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[i]), hi.max(v[i]))
            });
        if hi - lo < 0.1 * strokes[i] {
            return format!(
                "cart {} moves only {} of its {} stroke: spread the poses along track {}",
                i + 1,
                mm(hi - lo),
                mm(strokes[i]),
                i + 1
            );
        }
    }
    if n < 30 {
        return format!("only {n} poses: measure more, spread over the workspace");
    }
    format!("the {n} poses do not determine it: spread them over the whole workspace")
}
