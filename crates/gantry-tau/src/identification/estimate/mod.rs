//! Estimation of the base parameters from a log of cart positions and forces.
//!
//! From a log at the control rate $f_s$ (positions $q_k$, forces $\tau_k$, what a drive
//! gives), [`estimate`]:
//! 1. low-passes $q$ by a zero-phase Butterworth filter ([`super::filter`], order 4 forward and
//!    backward, $f_q$ = 100 Hz by default) and differentiates by central differences for
//!    $\dot q$, $\ddot q$;
//! 2. corrects the zero-order hold: the force logged at $t_k$ acts over $[t_k, t_{k+1})$, and the
//!    central difference at $t_k$ averages the acceleration over $[t_{k-1}, t_{k+1}]$ with a
//!    triangular weight, so the force that belongs to it is $\tfrac12(\tau_{k-1} + \tau_k)$
//!    (regressing $\tau_k$ instead biases the viscous friction by many σ). These forces and the
//!    Coulomb columns $\tanh(\dot q_k/v_s)$ are low-passed at the full rate by the position
//!    filter, as $\ddot q$ was: the acceleration is the filtered one, so the step of the
//!    friction at a velocity reversal is smoothed in $M\ddot q$ and must be in the Coulomb
//!    column too, and the forces' content above $f_q$ (the drive's reaction to what the
//!    filter removed from $\ddot q$, and the noise) is removed alike. Both sides are then
//!    band-limited to about $f_q$; without this, a sharp step sampled at the regressor's
//!    rate misplaces each reversal by up to half a row interval, which biased strided
//!    estimates by up to 2σ;
//! 3. evaluates the regressor $Y(q_k, \dot q_k, \ddot q_k)$ at every $s$-th sample, at
//!    $f_r = f_s/s \ge 2.5 f_q$ ([`FilterOptions::regressor_stride`]; general forward
//!    kinematics warm-started along the log) and subtracts the known term;
//! 4. low-passes every regressor column and the forces by the same zero-phase filter
//!    ("parallel filtering", $f_p$ = 10 Hz by default, at $f_r$): what the $q$ filter and the
//!    differences leave at high frequency, and the force noise, are removed alike from both
//!    sides of $\tau = Y\theta$;
//! 5. drops a margin at each end (0.5 s) and keeps every $D$-th row
//!    ($D = \lfloor f_r/(10 f_p)\rfloor$; the filtered signals have no content above $f_p$);
//! 6. finds the base parameters ([`super::base`]) and solves the weighted least squares with
//!    rows scaled by $1/\sigma_{\tau,i}$ (the force noise of cart $i$);
//! 7. gives each base parameter its σ from the known noise: for white force noise the
//!    covariance of the estimate is $(W^TW)^{-1}$ over the weighted rows at the full rate,
//!    i.e. $(W_D^TW_D)^{-1}/(sD)$ over the decimated filtered rows (the zero-phase filters pass
//!    the band-limited columns unchanged, and the noise low-passed at $f_q$ keeps its density
//!    in the band $f_p$ when it is subsampled at $f_r$). The position noise's share is neglected (after
//!    both filters it is far below the force noise's at 1 µm and 1 N). Without a known noise,
//!    the σ's come from the residual of the filtered equations, which counts the filtered
//!    noise only and understates them;
//! 8. optionally imposes physical consistency — masses ≥ a minimum, $|s_j| \le r_{max}m_p$ for
//!    each component of the plate's first moment, friction ≥ 0 — as a least squares under
//!    these linear inequalities (active set from the prior), never by clipping.
//!
//! [`estimate_from_states`] takes exact $q, \dot q, \ddot q$ (no filtering, no hold): the
//! noise-free check of the regression itself.

mod checks;
mod constrained;
mod from_log;
mod input;
mod options;
mod result;
mod solve;
mod states;

pub use from_log::estimate;
pub use input::{MAX_FORCE, MAX_RATE, MAX_STATE, MotionLog, StateSamples};
pub use options::{
    Consistency, EstimationOptions, FilterOptions, MAX_STEP, MAX_TRIM, MIN_FORCE_NOISE,
    ROW_RATE_PER_POSITION_CUTOFF,
};
pub use result::{Identification, ROUND_OFF, SigmaSource};
pub use states::estimate_from_states;
