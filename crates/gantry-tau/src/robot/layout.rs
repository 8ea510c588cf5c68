//! The link layout: which cart each of the six links hangs from, and whether the layout
//! constrains the plate.
//!
//! The Gantry-Tau is 3-2-1 (one link on cart 1, two on cart 2, three on cart 3), the linear delta
//! 2-2-2; any assignment with at least one link per cart is a member of the family when its six
//! links constrain the plate's six degrees of freedom for fixed carts, i.e. when the closure
//! matrix $A$ (rows $[\Delta_k^T, (\rho_k\times\Delta_k)^T]$, [`crate::kinematics::closure`])
//! has full rank. That is a property of the geometry, not only of the counts: four parallel
//! links of equal length on one cart (a 4-1-1 of parallelograms) leave the plate free to move,
//! whatever their attachment points.

use serde::Serialize;

use super::chain_model::ChainModel;
use super::model::Robot;
use crate::error::ModelError;
use crate::kinematics::chain;
use crate::kinematics::closure::{CLOSURE_TOLERANCE, LinkVectors};
use crate::kinematics::general::PlatePose;
use crate::math::{Mat6, Rot3, Vec3};

/// Number of links per cart (`[cart 1, cart 2, cart 3]`); `[1, 2, 3]` is the Gantry-Tau,
/// `[2, 2, 2]` the linear delta.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Layout(pub [usize; 3]);

impl Layout {
    /// The Gantry-Tau's: carts 1, 2, 3 carry 1, 2, 3 links.
    pub const GANTRY_TAU: Self = Self([1, 2, 3]);

    /// The layout of `robot`'s links.
    #[must_use]
    pub fn of(robot: &Robot) -> Self {
        let mut n = [0; 3];
        for l in robot.links() {
            n[l.chain] += 1;
        }
        Self(n)
    }

    /// `"3-2-1"`-style name: the counts in decreasing order, whichever cart carries which
    /// (the Gantry-Tau's `[1, 2, 3]` is "3-2-1").
    #[must_use]
    pub fn name(&self) -> String {
        let mut n = self.0;
        n.sort_unstable_by(|a, b| b.cmp(a));
        format!("{}-{}-{}", n[0], n[1], n[2])
    }

    /// The name with the per-cart counts, e.g. "3-2-1 (carts 1, 2, 3 carry 1, 2, 3 links)".
    #[must_use]
    pub fn described(&self) -> String {
        format!(
            "{} (carts 1, 2, 3 carry {}, {}, {} links)",
            self.name(),
            self.0[0],
            self.0[1],
            self.0[2]
        )
    }
}

/// Fractions of each stroke tried, in this order, for the home pose of the layout check.
const HOME_FRACTIONS: [f64; 3] = [0.5, 0.25, 0.75];

/// The home pose the layout is checked at: the first cart positions (mid-stroke first, then the
/// quarter points of every stroke) where the per-chain model of the representative links
/// assembles, with the plate at its reference orientation. `None` when none assembles.
#[must_use]
pub fn home_pose(robot: &Robot) -> Option<(Vec3, PlatePose)> {
    let model = ChainModel::nonparallel(robot);
    let at = |i: usize, f: f64| {
        let s = robot.tracks()[i].stroke;
        s[0] + f * (s[1] - s[0])
    };
    for &f0 in &HOME_FRACTIONS {
        for &f1 in &HOME_FRACTIONS {
            for &f2 in &HOME_FRACTIONS {
                let q = Vec3::new(at(0, f0), at(1, f1), at(2, f2));
                if let Ok(tcp) = chain::forward(&model, &q) {
                    let pose = PlatePose {
                        position: tcp - robot.plate().tcp,
                        rotation: Rot3::identity(),
                    };
                    return Some((q, pose));
                }
            }
        }
    }
    None
}

/// Checks that every cart carries a link and that the six links constrain the plate at the
/// [`home_pose`].
///
/// # Errors
/// [`ModelError::Invalid`] on `links`: a cart without a link; no home pose (the robot does not
/// assemble at mid-stroke or at any quarter point of the strokes); a closure matrix of
/// Hadamard ratio below [`CLOSURE_TOLERANCE`] (with its rank and the plate motion the links do
/// not resist).
pub fn check_layout(robot: &Robot) -> Result<(), ModelError> {
    let layout = Layout::of(robot);
    if let Some(i) = layout.0.iter().position(|&n| n == 0) {
        return Err(ModelError::invalid(
            "links",
            format!(
                "cart {} carries no link (layout {}): its cart would move freely; every track \
                 needs at least one link",
                i + 1,
                layout.described()
            ),
        ));
    }
    let Some((q, pose)) = home_pose(robot) else {
        return Err(ModelError::invalid(
            "links",
            format!(
                "the robot does not assemble at mid-stroke or at any quarter point of its \
                 strokes (layout {}), so it cannot be checked that the links constrain the plate",
                layout.described()
            ),
        ));
    };
    let vectors = LinkVectors::new(robot, &q, &pose);
    let rows = vectors.rows();
    let norms: [f64; 6] =
        std::array::from_fn(|k| rows[k].iter().map(|v| v * v).sum::<f64>().sqrt());
    let a = Mat6::from_fn(|k, j| rows[k][j] / norms[k].max(f64::MIN_POSITIVE));
    let ratio = a.determinant().abs();
    if ratio >= CLOSURE_TOLERANCE {
        return Ok(());
    }
    let svd = a.svd(false, true);
    let s = svd.singular_values;
    let largest = s.max();
    let rank = s.iter().filter(|v| **v > 1e-8 * largest).count();
    let free = svd
        .v_t
        .map(|vt| {
            let (i, _) = s.argmin();
            let row = vt.row(i);
            describe_motion(
                &Vec3::new(row[0], row[1], row[2]),
                &Vec3::new(row[3], row[4], row[5]),
            )
        })
        .unwrap_or_default();
    Err(ModelError::invalid(
        "links",
        format!(
            "the links do not constrain the plate (layout {}): at the home pose (q = [{:.4}, \
             {:.4}, {:.4}] m) the closure matrix has rank {rank} < 6 (Hadamard ratio {ratio:.1e} \
             < {CLOSURE_TOLERANCE:e}); {free}",
            layout.described(),
            q[0],
            q[1],
            q[2]
        ),
    ))
}

/// "the plate can translate along (…)" / "rotate about (…)" for a unit twist $(v, \omega)$.
fn describe_motion(v: &Vec3, w: &Vec3) -> String {
    let fmt = |u: &Vec3| {
        let u = u / u.norm();
        format!("({:.3}, {:.3}, {:.3})", u.x, u.y, u.z)
    };
    if w.norm() < 1e-6 {
        format!(
            "the plate can translate along {} with the carts fixed",
            fmt(v)
        )
    } else if v.norm() < 1e-6 {
        format!("the plate can rotate about {} with the carts fixed", fmt(w))
    } else {
        format!(
            "the plate can move with the carts fixed: translating along {} while rotating \
             about {}",
            fmt(v),
            fmt(w)
        )
    }
}
