//! The options of an excitation design ([`DesignOptions`]), their limits and the work they
//! imply ([`DesignWork`]).

use crate::identification::error::IdentificationError;
use crate::math::Vec3;
use crate::simulation::reference::CheckOptions;

/// Limits and search settings of [`design`](super::design).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesignOptions {
    /// Centre, world frame, m. Default (0.75, 2.3, −0.7), the helix's.
    pub centre: Vec3,
    /// $f_0$, Hz. Default 0.2.
    pub base_frequency: f64,
    /// Harmonics $K$ per axis. Default 5.
    pub harmonics: usize,
    /// Largest first-harmonic amplitude per axis before scaling, m. Default (0.35, 0.2, 0.2).
    pub max_amplitude: Vec3,
    /// Duration of the written trajectory, s, at most [`MAX_DURATION`]. Default 20.
    pub duration: f64,
    /// Fade-in, s. Default 1.
    pub ramp: f64,
    /// Largest $|\dot q_i|$, m/s. Default 0.8.
    pub max_cart_speed: f64,
    /// Largest $|\ddot q_i|$, m/s². Default 10.
    pub max_cart_acceleration: f64,
    /// Largest $|\tau_i|$ of the prior model, N. Default 1500.
    pub max_force: f64,
    /// Stroke margin and conditioning limits of the trajectory check.
    pub check: CheckOptions,
    /// Samples per period for the condition number and the limits, 10 to
    /// [`MAX_SAMPLES_PER_PERIOD`]. Default 250.
    pub samples_per_period: usize,
    /// Random candidates before the local search (0 counts as 1). Default 24.
    pub candidates: usize,
    /// Local perturbation steps. Default 120.
    pub iterations: usize,
    /// Seed of the search. Default 1.
    pub seed: u64,
}

impl Default for DesignOptions {
    fn default() -> Self {
        Self {
            centre: Vec3::new(0.75, 2.3, -0.7),
            base_frequency: 0.2,
            harmonics: 5,
            max_amplitude: Vec3::new(0.35, 0.2, 0.2),
            duration: 20.0,
            ramp: 1.0,
            max_cart_speed: 0.8,
            max_cart_acceleration: 10.0,
            max_force: 1500.0,
            check: CheckOptions::default(),
            samples_per_period: 250,
            candidates: 24,
            iterations: 120,
            seed: 1,
        }
    }
}

/// Longest [`DesignOptions::duration`], s (an hour; the written file at 1 kHz is then the
/// simulation's [`MAX_KNOTS`](crate::simulation::sampled::MAX_KNOTS)).
pub const MAX_DURATION: f64 = 3600.0;

/// Most [`DesignOptions::samples_per_period`] (the search stacks a regressor of three rows per
/// sample).
pub const MAX_SAMPLES_PER_PERIOD: usize = 10_000;

/// Most trajectory samples one [`design`](super::design) evaluates ([`DesignOptions::work`]): about
/// 35 times the default design's 298 000 (each sample one inverse kinematics, one inverse dynamics
/// and one regressor row; about a minute).
pub const MAX_DESIGN_SAMPLES: usize = 10_000_000;

/// Bisection steps of the scale of one candidate.
pub(super) const SCALE_STEPS: usize = 8;

/// Amplitude shrinks of the faded-in trajectory.
pub(super) const SHRINK_STEPS: usize = 10;

/// The work a [`design`](super::design) with some [`DesignOptions`] declares
/// ([`DesignOptions::work`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DesignWork {
    /// Trajectory samples evaluated at most: the search's (candidates and iterations, each up
    /// to 8 scales of one period) and the written trajectory's checks (up to 10 shrinks).
    pub samples: usize,
    /// Samples of the written trajectory at the design's rate.
    pub written_samples: usize,
}

impl DesignOptions {
    /// Checks every option and the work of a [`design`](super::design) with them against the caps
    /// ([`MAX_DURATION`], [`MAX_SAMPLES_PER_PERIOD`], [`MAX_DESIGN_SAMPLES`]) without computing
    /// anything: [`design`](super::design) checks it first, so a design beyond a cap fails at once.
    ///
    /// # Errors
    /// [`IdentificationError::Invalid`] naming the option (and the limit it exceeds).
    pub fn work(&self) -> Result<DesignWork, IdentificationError> {
        let o = self;
        for (field, v) in [
            ("base_frequency", o.base_frequency),
            ("duration", o.duration),
            ("max_cart_speed", o.max_cart_speed),
            ("max_cart_acceleration", o.max_cart_acceleration),
            ("max_force", o.max_force),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(IdentificationError::invalid(
                    field,
                    format!("must be > 0 (got {v})"),
                ));
            }
        }
        if o.duration > MAX_DURATION {
            return Err(IdentificationError::invalid(
                "duration",
                format!("must be at most {MAX_DURATION} s (got {} s)", o.duration),
            ));
        }
        if !(1..=50).contains(&o.harmonics) {
            return Err(IdentificationError::invalid(
                "harmonics",
                format!("must be in 1..=50 (got {})", o.harmonics),
            ));
        }
        if !(10..=MAX_SAMPLES_PER_PERIOD).contains(&o.samples_per_period) {
            return Err(IdentificationError::invalid(
                "samples_per_period",
                format!(
                    "must be in 10..={MAX_SAMPLES_PER_PERIOD} (got {})",
                    o.samples_per_period
                ),
            ));
        }
        if !(o.ramp.is_finite() && o.ramp >= 0.0) {
            return Err(IdentificationError::invalid(
                "ramp",
                format!("must be >= 0 s (got {})", o.ramp),
            ));
        }
        if !(o.centre.iter().all(|c| c.is_finite())
            && o.max_amplitude.iter().all(|a| a.is_finite() && *a >= 0.0))
        {
            return Err(IdentificationError::invalid(
                "max_amplitude",
                "the centre must be finite and the amplitudes >= 0 m",
            ));
        }
        // In f64: the counts of absurd options overflow usize.
        let spp = o.samples_per_period as f64;
        // As `design` computes it.
        let written = (o.duration / ((1.0 / o.base_frequency) / spp)).floor() + 1.0;
        let search = (o.candidates.max(1) as f64 + o.iterations as f64) * SCALE_STEPS as f64 * spp;
        let total = search + SHRINK_STEPS as f64 * written + spp;
        if total > MAX_DESIGN_SAMPLES as f64 {
            return Err(IdentificationError::invalid(
                "excitation",
                format!(
                    "the design would evaluate up to {total:e} trajectory samples, more than the limit of {MAX_DESIGN_SAMPLES} (fewer candidates, iterations or samples_per_period, or a shorter duration)"
                ),
            ));
        }
        Ok(DesignWork {
            samples: total as usize,
            written_samples: written as usize,
        })
    }
}
