//! How close a calibrated robot is to another (the truth): absolutely, in the robot frame, and
//! relatively, after the best rigid alignment (what a ballbar or probe calibration can reach).

use crate::calibration::registration::register_pairs;
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;
use crate::robot::Robot;

/// The TCPs of `a` and `b` at the cart positions `q` where both have forward kinematics.
fn pairs(a: &Robot, b: &Robot, q: &[Vec3]) -> Vec<(Vec3, Vec3)> {
    let (mut wa, mut wb) = (Workspace::default(), Workspace::default());
    q.iter()
        .filter_map(|q| {
            let x = general::forward(a, q, &mut wa).ok()?.tcp(a);
            let y = general::forward(b, q, &mut wb).ok()?.tcp(b);
            Some((x, y))
        })
        .collect()
}

/// RMS $|x_a(q) - x_b(q)|$ over `q` (robot frames), m; `None` when no $q$ has forward kinematics
/// in both.
#[must_use]
pub fn absolute_error(a: &Robot, b: &Robot, q: &[Vec3]) -> Option<f64> {
    let p = pairs(a, b, q);
    (!p.is_empty()).then(|| {
        (p.iter().map(|(x, y)| (x - y).norm_squared()).sum::<f64>() / p.len() as f64).sqrt()
    })
}

/// RMS $|R x_a(q) + t - x_b(q)|$ over `q` after the best rigid alignment $(R, t)$, m: the
/// relative accuracy; `None` with fewer than 3 points or degenerate ones.
#[must_use]
pub fn relative_error(a: &Robot, b: &Robot, q: &[Vec3]) -> Option<f64> {
    register_pairs(&pairs(a, b, q)).map(|r| r.rms)
}
