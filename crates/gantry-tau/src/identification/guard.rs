//! The identifiability guard of an identification: do the data determine what an exciting
//! motion would?
//!
//! The reference is the **structural rank** of the parameter set at the data's own positions:
//! the rank of the regressor stacked over up to [`STRUCTURAL_POSITIONS`] of the positions with
//! seeded random velocities and accelerations (so every velocity-, acceleration- and
//! friction-dependent column is excited, and the positions' geometry is that of the data).
//! When the data's rank is lower, the data leave combinations undetermined that another
//! motion through the same positions would determine: the guard fails and names the
//! parameters that the structural analysis identifies alone and the data do not, with the
//! motion's range and peak speed per cart as the explanation (carts that stand still).
//!
//! Calibration's guard (`calibration::guard`) is the model; the command line enforces both
//! unless `--force`.

use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use thiserror::Error;

use super::base::{BaseOptions, BaseParameters, MEMBER_THRESHOLD, base_parameters};
use super::error::IdentificationError;
use super::regressor::Regressor;
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;

/// Most positions of the structural analysis.
pub const STRUCTURAL_POSITIONS: usize = 64;

/// Standard deviation of the random cart velocities of the structural analysis, m/s.
const STRUCTURAL_SPEED: f64 = 0.3;

/// Standard deviation of the random cart accelerations of the structural analysis, m/s².
const STRUCTURAL_ACCELERATION: f64 = 3.0;

/// The motion of the carts in the data, per cart: what explains a failed guard.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CartMotion {
    /// $\max q_i - \min q_i$, m.
    pub range: [f64; 3],
    /// $\max|\dot q_i|$, m/s.
    pub peak_speed: [f64; 3],
}

impl CartMotion {
    /// The range and peak speed of `q`, `qd` (per sample, m and m/s).
    #[must_use]
    pub fn of(q: &[Vec3], qd: &[Vec3]) -> Self {
        Self::from_samples(q.iter().copied().zip(qd.iter().copied()))
    }

    /// The range and peak speed of samples $(q, \dot q)$ (m, m/s).
    #[must_use]
    pub fn from_samples(samples: impl Iterator<Item = (Vec3, Vec3)>) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut m = Self::default();
        for (q, qd) in samples {
            for i in 0..3 {
                lo[i] = lo[i].min(q[i]);
                hi[i] = hi[i].max(q[i]);
                m.peak_speed[i] = m.peak_speed[i].max(qd[i].abs());
            }
        }
        for i in 0..3 {
            m.range[i] = if hi[i] >= lo[i] { hi[i] - lo[i] } else { 0.0 };
        }
        m
    }
}

/// A failed guard: the data determine fewer combinations than exciting motion through the
/// same positions.
#[derive(Clone, Debug, PartialEq, Error)]
#[error(
    "rank {rank} of {parameters} parameters where exciting motion through the same positions gives {structural_rank}: {} not identifiable from these data",
    self.names()
)]
pub struct Unidentifiable {
    /// The data's rank.
    pub rank: usize,
    /// The structural rank at the data's positions.
    pub structural_rank: usize,
    /// Parameters of the regressor.
    pub parameters: usize,
    /// Names of the parameters identified alone structurally but not by the data.
    pub unidentified: Vec<String>,
    /// The carts' motion in the data.
    pub motion: CartMotion,
}

impl Unidentifiable {
    fn names(&self) -> String {
        if self.unidentified.is_empty() {
            format!("{} combinations", self.structural_rank - self.rank)
        } else {
            self.unidentified.join(", ")
        }
    }

    /// The carts' motion in words: what explains the failure.
    #[must_use]
    pub fn hint(&self) -> String {
        let m = &self.motion;
        let carts: Vec<String> = (0..3)
            .map(|i| {
                format!(
                    "cart {} moves {:.1} mm, peak {:.3} m/s",
                    i + 1,
                    m.range[i] * 1e3,
                    m.peak_speed[i]
                )
            })
            .collect();
        format!(
            "{}; excite the robot with `identify design`",
            carts.join("; ")
        )
    }
}

/// The base parameters of `regressor` at `positions` (up to [`STRUCTURAL_POSITIONS`] of them,
/// evenly spread) with seeded random velocities and accelerations; positions without forward
/// kinematics are skipped.
///
/// # Errors
/// As [`base_parameters`].
pub fn structural_base(
    regressor: &Regressor,
    positions: &[Vec3],
    options: &BaseOptions,
) -> Result<BaseParameters, IdentificationError> {
    let p = regressor.parameters().len();
    let robot = regressor.prior();
    let mut rng = StdRng::seed_from_u64(21);
    let mut ws = Workspace::default();
    let mut rows = vec![0.0; 3 * p];
    let mut stacked: Vec<f64> = Vec::new();
    let picks = positions.len().min(STRUCTURAL_POSITIONS);
    let mut random = |scale: f64| Vec3::from_fn(|_, _| scale * rng.random_range(-1.0..1.0));
    for c in 0..picks {
        let q = positions[c * positions.len() / picks];
        let (qd, qdd) = (random(STRUCTURAL_SPEED), random(STRUCTURAL_ACCELERATION));
        let Ok(state) = general::forward(robot, &q, &mut ws) else {
            continue;
        };
        let Ok(motion) = state.motion(robot, &qd) else {
            continue;
        };
        regressor.fill(&motion, &qdd, &mut rows);
        stacked.extend_from_slice(&rows);
    }
    let w = DMatrix::from_row_slice(stacked.len() / p.max(1), p, &stacked);
    base_parameters(&w, options)
}

/// The indices of the parameters `base` identifies alone (independent, no dependent member
/// above [`MEMBER_THRESHOLD`]).
fn alone(base: &BaseParameters) -> Vec<usize> {
    base.independent
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            (0..base.dependent.len()).all(|j| base.normalised[(*i, j)].abs() <= MEMBER_THRESHOLD)
        })
        .map(|(_, &a)| a)
        .collect()
}

/// The guard: `None` when the data's base parameters `data` reach the structural rank of
/// `structural`, else what they leave undetermined.
#[must_use]
pub fn check(
    regressor: &Regressor,
    data: &BaseParameters,
    structural: &BaseParameters,
    motion: CartMotion,
) -> Option<Unidentifiable> {
    if data.rank() >= structural.rank() {
        return None;
    }
    let in_data = alone(data);
    let mut lost: Vec<usize> = alone(structural)
        .into_iter()
        .filter(|j| !in_data.contains(j))
        .collect();
    lost.sort_unstable();
    let names = lost
        .into_iter()
        .map(|j| regressor.parameters()[j].name())
        .collect();
    Some(Unidentifiable {
        rank: data.rank(),
        structural_rank: structural.rank(),
        parameters: regressor.parameters().len(),
        unidentified: names,
        motion,
    })
}
