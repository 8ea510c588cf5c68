//! The inputs of an estimation ([`MotionLog`], [`StateSamples`]) and the limits of their values.

use crate::math::Vec3;

/// A log of cart positions and drive forces at a uniform rate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotionLog {
    /// Sample times, s, uniformly spaced.
    pub time: Vec<f64>,
    /// Cart positions $q_k$, m.
    pub q: Vec<Vec3>,
    /// Drive forces $\tau_k$ acting over $[t_k, t_{k+1})$, N.
    pub tau: Vec<Vec3>,
}

/// Exact states and forces (no filtering or hold): for synthetic data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateSamples {
    /// $q$, m.
    pub q: Vec<Vec3>,
    /// $\dot q$, m/s.
    pub qd: Vec<Vec3>,
    /// $\ddot q$, m/s².
    pub qdd: Vec<Vec3>,
    /// $\tau$, N.
    pub tau: Vec<Vec3>,
}

/// Largest $|\tau|$ of a log or of exact states, N: far beyond any drive (a gantry's are
/// kN), and small enough that the weighted equations' squares stay finite.
pub const MAX_FORCE: f64 = 1e9;

/// Largest $|q|$, $|\dot q|$, $|\ddot q|$ of exact states (m, m/s, m/s²), and $|q|$ of a log.
pub const MAX_STATE: f64 = 1e6;

/// Highest sample rate of a log, Hz (a time step of at least 1 µs).
pub const MAX_RATE: f64 = 1e6;
