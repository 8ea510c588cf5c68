//! The six closure equations of the general model [Dressler2007, Sec. II-D] and their
//! linearisation: the one place where link vectors, the closure matrix $A$, the track matrix
//! $B$, the factorisation of $A$ and its conditioning test are built.
//!
//! Link $k$ on track $t = t(k)$: cart joint $A_k = o_t + c_t q_t + e_k$, plate joint
//! $B_k = x + \rho_k$ with the lever arm $\rho_k = R b_k$; closure $|\Delta_k|^2 = L_k^2$ with
//! the link vector $\Delta_k = B_k - A_k$ (world frame, m). Differentiating the closures gives
//! $A [v;\omega] = B\dot q$ with
//! - $A$ (6×6): rows $[\Delta_k^T, (\rho_k\times\Delta_k)^T]$,
//! - $B$ (6×3): $B_{k,t(k)} = \Delta_k\cdot c_{t(k)}$, zero elsewhere (with a track map
//!   ([`crate::robot::track_map`]) the cart point is $p_t(q_t)$ and $c_t$ is its tangent
//!   $p_t'(q_t)$; $\gamma_k$ gains $\Delta_k\cdot p_t''(q_t)\dot q_t^2$),
//!
//! and, once more, $A [a;\alpha] = B\ddot q + \gamma$ with
//! $\gamma_k = -|\dot\Delta_k|^2 - \Delta_k\cdot(\omega\times(\omega\times\rho_k))$,
//! $\dot\Delta_k = v + \omega\times\rho_k - c_t\dot q_t$ (the factor 2 of the derivative
//! cancels on both sides). Newton's method on the closures (forward kinematics) steps with the
//! same $A$.

use super::lu6::{Lu6, PivotHint};
use crate::error::KinematicsError;
use crate::math::{Mat6, Mat6x3, Vec3, Vec6};
use crate::robot::Robot;

use super::general::PlatePose;

/// Below this Hadamard ratio $|\det A| / \prod_k |A_{k,:}|$ the closure matrix is reported as
/// singular (a parallel singularity of the general model).
pub const CLOSURE_TOLERANCE: f64 = 1e-10;

/// The link vectors and lever arms of the general model at one configuration, world frame, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkVectors {
    /// $\Delta_k = x + R b_k - (o_t + c_t q_t + e_k)$: from the cart joint to the plate joint.
    pub delta: [Vec3; 6],
    /// $\rho_k = R b_k$: from the plate origin to the plate joint.
    pub rho: [Vec3; 6],
    /// The cart positions they were built at, m (for the tangents of bent tracks).
    pub q: Vec3,
}

impl LinkVectors {
    /// The link vectors at cart positions `q` (m) and plate pose `pose`.
    #[must_use]
    #[inline]
    pub fn new(robot: &Robot, q: &Vec3, pose: &PlatePose) -> Self {
        let links = robot.links();
        let carts: [Vec3; 3] = std::array::from_fn(|t| robot.cart_point(t, q[t]));
        let rho: [Vec3; 6] = std::array::from_fn(|k| pose.rotation * links[k].plate_joint);
        let delta = std::array::from_fn(|k| {
            let l = &links[k];
            pose.position + rho[k] - carts[l.chain] - l.cart_joint
        });
        Self { delta, rho, q: *q }
    }

    /// Per track the tangent $p_t'(q_t) = c_t + e_t'(q_t)$ of the cart path at [`Self::q`]
    /// (the track vector $c_t$ on a straight track; [`crate::robot::track_map`]).
    #[must_use]
    #[inline]
    pub fn tangents(&self, robot: &Robot) -> [Vec3; 3] {
        std::array::from_fn(|t| match robot.track_map(t) {
            Some(m) => robot.tracks()[t].c + m.at(self.q[t]).slope,
            None => robot.tracks()[t].c,
        })
    }

    /// Per track the curvature vector $p_t''(q_t) = e_t''(q_t)$ (1/m) at [`Self::q`]: zero on
    /// a straight track.
    #[must_use]
    #[inline]
    pub fn curvatures(&self, robot: &Robot) -> [Vec3; 3] {
        std::array::from_fn(|t| {
            robot
                .track_map(t)
                .map_or_else(Vec3::zeros, |m| m.at(self.q[t]).curvature)
        })
    }

    /// The closure residuals $|\Delta_k|^2 - L_k^2$, m².
    #[must_use]
    #[inline]
    pub fn residuals(&self, robot: &Robot) -> Vec6 {
        let links = robot.links();
        Vec6::from_fn(|k, _| self.delta[k].norm_squared() - links[k].length * links[k].length)
    }

    /// The closure matrix $A$ with rows $[\Delta_k^T, (\rho_k\times\Delta_k)^T]$.
    #[must_use]
    pub fn closure_matrix(&self) -> Mat6 {
        let rows = self.rows();
        Mat6::from_fn(|k, j| rows[k][j])
    }

    /// The rows of $A$, as [`Lu6`] factors them.
    #[inline]
    pub(crate) fn rows(&self) -> [[f64; 6]; 6] {
        std::array::from_fn(|k| {
            let d = &self.delta[k];
            let m = self.rho[k].cross(d);
            [d.x, d.y, d.z, m.x, m.y, m.z]
        })
    }

    /// The track matrix $B$ (6×3): $B_{k,t(k)} = \Delta_k\cdot c_{t(k)}$, m.
    #[must_use]
    pub fn track_matrix(&self, robot: &Robot) -> Mat6x3 {
        let cols = self.track_columns(robot);
        Mat6x3::from_fn(|k, t| cols[t][k])
    }

    /// The columns of $B$ (always inlined, as `Lu6::solve_n`).
    #[inline(always)]
    fn track_columns(&self, robot: &Robot) -> [[f64; 6]; 3] {
        let mut b = [[0.0; 6]; 3];
        let tangent = self.tangents(robot);
        for (k, l) in robot.links().iter().enumerate() {
            b[l.chain][k] = self.delta[k].dot(&tangent[l.chain]);
        }
        b
    }

    /// The velocity-product term $\gamma_k = -|\dot\Delta_k|^2 - \Delta_k\cdot(\omega\times(\omega\times\rho_k))
    /// \;+\; \Delta_k\cdot p_t''\dot q_t^2$ (the last term from a track map's curvature)
    /// for cart velocities `qd` (m/s) and plate twist `twist` $= [v;\omega]$, so that
    /// $A[a;\alpha] = B\ddot q + \gamma$; m²/s².
    #[must_use]
    #[inline]
    pub fn gamma(&self, robot: &Robot, qd: &Vec3, twist: &Vec6) -> Vec6 {
        let v = Vec3::new(twist[0], twist[1], twist[2]);
        let w = Vec3::new(twist[3], twist[4], twist[5]);
        let links = robot.links();
        let tangent = self.tangents(robot);
        let bent = robot.has_track_maps();
        let curvature = if bent {
            self.curvatures(robot)
        } else {
            [Vec3::zeros(); 3]
        };
        Vec6::from_fn(|k, _| {
            let t = links[k].chain;
            let wr = w.cross(&self.rho[k]);
            let dd = v + wr - tangent[t] * qd[t];
            let straight = -dd.norm_squared() - self.delta[k].dot(&w.cross(&wr));
            if bent {
                straight + self.delta[k].dot(&curvature[t]) * qd[t] * qd[t]
            } else {
                straight
            }
        })
    }
}

/// The factorised closure matrix $A$ of one configuration with its conditioning, the Hadamard
/// ratio $|\det A| / \prod_k |A_{k,:}|$ (1 for orthogonal rows, 0 at a parallel singularity).
#[derive(Clone, Copy, Debug)]
pub struct Closure {
    lu: Lu6,
    hadamard_ratio: f64,
}

impl Closure {
    /// Factors $A$ at `links`, reusing the pivot order of `pivots` while it is stable (see
    /// [`Lu6::with_hint`]).
    #[inline(always)]
    pub(crate) fn factor(links: &LinkVectors, pivots: &mut PivotHint) -> Self {
        let rows = links.rows();
        // $\prod_k |A_{k,:}|$ with one square root.
        let norms: f64 = rows
            .iter()
            .map(|r| r.iter().map(|v| v * v).sum::<f64>())
            .product::<f64>()
            .sqrt();
        let lu = Lu6::with_hint(rows, pivots);
        let ratio = lu.determinant().abs() / norms;
        Self {
            lu,
            // NaN when the configuration overflows (|q| or |x| ~1e308): report it as singular.
            hadamard_ratio: if ratio.is_nan() { 0.0 } else { ratio },
        }
    }

    /// The Hadamard ratio $|\det A| / \prod_k |A_{k,:}| \in [0, 1]$.
    #[must_use]
    pub fn hadamard_ratio(&self) -> f64 {
        self.hadamard_ratio
    }

    /// $\det A$, m³.
    #[must_use]
    pub fn determinant(&self) -> f64 {
        self.lu.determinant()
    }

    /// `Ok` when the Hadamard ratio is at least [`CLOSURE_TOLERANCE`].
    ///
    /// # Errors
    /// [`KinematicsError::ParallelSingularity`] with the ratio as `rcond`.
    #[inline]
    pub fn check_regular(&self) -> Result<(), KinematicsError> {
        if self.hadamard_ratio >= CLOSURE_TOLERANCE {
            Ok(())
        } else {
            Err(KinematicsError::ParallelSingularity {
                rcond: self.hadamard_ratio,
            })
        }
    }

    /// $A^{-1}r$, `None` when a pivot is zero.
    #[must_use]
    #[inline]
    pub fn solve(&self, r: &Vec6) -> Option<Vec6> {
        self.lu.solve(r)
    }

    /// $G = A^{-1}B$ (plate twist per cart velocity) at `links`, after the conditioning test.
    ///
    /// # Errors
    /// [`KinematicsError::ParallelSingularity`] (see [`Closure::check_regular`]);
    /// [`KinematicsError::NonFinite`] naming `q` when $G$ overflows.
    #[inline(always)]
    pub(crate) fn velocity_map(
        &self,
        robot: &Robot,
        links: &LinkVectors,
    ) -> Result<Mat6x3, KinematicsError> {
        self.check_regular()?;
        let cols = self
            .lu
            .solve_n(links.track_columns(robot))
            .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
        let g = Mat6x3::from_fn(|i, t| cols[t][i]);
        super::check_result(&g, "q")?;
        Ok(g)
    }
}
