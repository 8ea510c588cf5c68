//! The workspace sweep: inverse kinematics and conditioning of one model over a grid of TCP
//! positions (world frame, m) — which points are reachable, how well conditioned, which cart
//! ranges they need.

use thiserror::Error;

use crate::error::KinematicsError;
use crate::kinematics::{Workspace, chain, chain_diff, conditioning, general};
use crate::math::Vec3;
use crate::model::Model;

/// A grid of TCP positions that cannot be swept.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GridError {
    /// A corner is not finite, or `min` is above `max` on an axis.
    #[error(
        "the box corners must be finite with min <= max on every axis (min {min:?}, max {max:?})"
    )]
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m.
        max: [f64; 3],
    },
    /// The points per axis are outside [`Grid::MIN_POINTS`]..=[`Grid::MAX_POINTS`].
    #[error(
        "points per axis must be between {} and {} (got {n})",
        Grid::MIN_POINTS,
        Grid::MAX_POINTS
    )]
    Points {
        /// The requested points per axis.
        n: usize,
    },
}

/// A regular grid of $n^3$ TCP positions spanning the box `[min, max]` (world frame, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    min: Vec3,
    max: Vec3,
    n: usize,
}

impl Grid {
    /// Fewest points per axis.
    pub const MIN_POINTS: usize = 2;
    /// Most points per axis (201³ ≈ 8·10⁶ points).
    pub const MAX_POINTS: usize = 201;

    /// The grid of `n` points per axis over the box `[min, max]`.
    ///
    /// # Errors
    /// [`GridError`] for a non-finite or inverted box, or `n` out of range.
    pub fn new(min: Vec3, max: Vec3, n: usize) -> Result<Self, GridError> {
        let finite = crate::math::all_finite(&min) && crate::math::all_finite(&max);
        if !finite || (0..3).any(|i| min[i] > max[i]) {
            return Err(GridError::Box {
                min: min.into(),
                max: max.into(),
            });
        }
        if !(Self::MIN_POINTS..=Self::MAX_POINTS).contains(&n) {
            return Err(GridError::Points { n });
        }
        Ok(Self { min, max, n })
    }

    /// Points per axis.
    #[must_use]
    pub fn points_per_axis(&self) -> usize {
        self.n
    }

    /// Coordinate `k` (0-based) along `axis` (0 = x, 1 = y, 2 = z), m.
    #[must_use]
    pub fn coordinate(&self, axis: usize, k: usize) -> f64 {
        let t = k as f64 / (self.n - 1) as f64;
        self.min[axis] + (self.max[axis] - self.min[axis]) * t
    }

    /// The z layer (0-based) nearest to `z` (m).
    #[must_use]
    pub fn nearest_layer(&self, z: f64) -> usize {
        (0..self.n)
            .min_by(|&a, &b| {
                (self.coordinate(2, a) - z)
                    .abs()
                    .total_cmp(&(self.coordinate(2, b) - z).abs())
            })
            .unwrap_or(0)
    }

    /// The grid points, x fastest, then y, then z.
    pub fn points(&self) -> impl Iterator<Item = Vec3> + '_ {
        let n = self.n;
        (0..n * n * n).map(move |k| {
            Vec3::new(
                self.coordinate(0, k % n),
                self.coordinate(1, (k / n) % n),
                self.coordinate(2, k / (n * n)),
            )
        })
    }
}

/// The result at one grid point.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPoint {
    /// TCP position, world frame, m.
    pub tcp: Vec3,
    /// Cart positions and conditioning, or why the point is not reachable (unreachable, out of
    /// stroke, singular, not converged).
    pub result: Result<Reach, KinematicsError>,
}

/// A reachable grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// Cart positions of the configured IK branch, m.
    pub q: Vec3,
    /// The link-matrix condition number (see [`conditioning::Conditioning`]).
    pub condition: f64,
    /// Angle between each chain's link and its track, degrees.
    pub link_track_angle_deg: [f64; 3],
}

/// The sweep of one model over a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Reachability {
    /// The grid.
    pub grid: Grid,
    /// One result per grid point, in the order of [`Grid::points`].
    pub points: Vec<GridPoint>,
}

impl Reachability {
    /// The points of z layer `layer` (0-based).
    #[must_use]
    pub fn layer(&self, layer: usize) -> &[GridPoint] {
        let m = self.grid.n * self.grid.n;
        &self.points[layer * m..(layer + 1) * m]
    }

    /// The reachable points.
    pub fn reachable(&self) -> impl Iterator<Item = &Reach> {
        self.points.iter().filter_map(|p| p.result.as_ref().ok())
    }

    /// The `f`-quantile (0 = min, 0.5 = median, 1 = max; nearest rank below) of the condition
    /// number over the reachable points, `None` when no point is reachable.
    #[must_use]
    pub fn condition_quantile(&self, f: f64) -> Option<f64> {
        let mut c: Vec<f64> = self.reachable().map(|r| r.condition).collect();
        if c.is_empty() {
            return None;
        }
        c.sort_by(f64::total_cmp);
        let k = ((c.len() - 1) as f64 * f.clamp(0.0, 1.0)) as usize;
        Some(c[k])
    }

    /// The range `[min, max]` of each cart over the reachable points, m; `None` when no point
    /// is reachable.
    #[must_use]
    pub fn cart_range(&self) -> Option<[[f64; 2]; 3]> {
        let mut range = None::<[[f64; 2]; 3]>;
        for r in self.reachable() {
            let out = range.get_or_insert([[r.q.x; 2], [r.q.y; 2], [r.q.z; 2]]);
            for i in 0..3 {
                out[i][0] = out[i][0].min(r.q[i]);
                out[i][1] = out[i][1].max(r.q[i]);
            }
        }
        range
    }
}

/// Inverse kinematics (configured branch) and conditioning of `model` at `tcp`; a point where
/// the link or closure matrix is singular counts as not reachable.
///
/// # Errors
/// The kinematic failure at this point.
pub fn evaluate(model: &Model, tcp: &Vec3) -> Result<Reach, KinematicsError> {
    let (q, c) = match model {
        Model::Chain(m) => {
            let q = chain::inverse(m, tcp)?;
            chain_diff::link_matrices(m, tcp, &q)?;
            (q, conditioning::chain_conditioning(m, tcp, &q)?)
        }
        Model::General(r) => {
            let s = general::inverse(r, tcp, &mut Workspace::default())?;
            s.velocity_map(r)?;
            (*s.q(), conditioning::general_conditioning(r, &s)?.0)
        }
    };
    Ok(Reach {
        q,
        condition: c.link_matrix_condition,
        link_track_angle_deg: c.link_track_angle_deg,
    })
}

/// [`evaluate`] at every point of `grid`.
#[must_use]
pub fn sweep(model: &Model, grid: &Grid) -> Reachability {
    Reachability {
        grid: *grid,
        points: grid
            .points()
            .map(|tcp| GridPoint {
                tcp,
                result: evaluate(model, &tcp),
            })
            .collect(),
    }
}
