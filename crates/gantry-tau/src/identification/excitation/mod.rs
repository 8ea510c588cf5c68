//! Excitation design: a periodic TCP trajectory whose regressor is well conditioned.
//!
//! Each Cartesian axis follows a finite Fourier series of the base frequency $f_0$
//! (default 0.2 Hz, period 5 s) with amplitudes $\propto 1/k$,
//! $$x_i(t) = x_{c,i} + s(t)\,\sum_{k=1}^{K} \frac{a_i}{k}\sin(2\pi k f_0 t + \varphi_{ik}),$$
//! faded in by the quintic ramp $s(t)$ over [`DesignOptions::ramp`] so that it starts at rest.
//! [`design`] chooses the phases $\varphi_{ik}$ to minimise the condition number of the
//! column-normalised regressor stacked over one period, each candidate scaled (one factor for
//! all axes) to the largest amplitudes within the limits: strokes with the trajectory check's
//! margins, cart speed and acceleration, and the prior model's drive forces. The search is
//! random restarts followed by coordinate perturbations of decreasing size, seeded.

mod condition;
mod options;
mod search;
mod trajectory;

pub use condition::{condition_number, trajectory_condition_number};
pub use options::{
    DesignOptions, DesignWork, MAX_DESIGN_SAMPLES, MAX_DURATION, MAX_SAMPLES_PER_PERIOD,
};
pub use search::{ExcitationDesign, design};
pub use trajectory::FourierExcitation;
