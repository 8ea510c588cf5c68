//! Singularity measures: how far a configuration is from a serial or parallel singularity.

use super::chain::link_vectors;
use super::state::GeneralState;
use super::{check_finite, check_result};
use crate::error::KinematicsError;
use crate::math::{Mat3, Mat6, Vec3, finite_values};
use crate::robot::{ChainModel, Robot};

/// Conditioning of one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    /// 2-norm condition number of the link matrix $A$ (rows $\Delta_i/|\Delta_i|$); infinite at
    /// a parallel singularity.
    pub link_matrix_condition: f64,
    /// Per chain, the angle between link and track, degrees (90° = serial singularity).
    pub link_track_angle_deg: [f64; 3],
}

/// Whether unit link directions `link` ($w_i$, rows of the link matrix) and unit track
/// directions `track` ($u_i$) are certainly within `max_condition` and at least `margin_deg`
/// from a serial singularity, decided without singular values or `acos`:
/// $\kappa_2(A) \le \Vert A\Vert_F \Vert A^{-1}\Vert_F$ with $\Vert A\Vert_F = \sqrt3$ and
/// $A^{-1} = [w_1\times w_2,\ w_2\times w_0,\ w_0\times w_1]/\det A$;
/// $|\angle(u_i, w_i) - 90°| \ge m \iff |u_i\cdot w_i| \ge \sin m$ (tested with a margin of
/// 1e-9 so that round-off cannot decide). `false` means "not certain" (or NaN).
fn certainly_within(
    link: &[Vec3; 3],
    track: &[Vec3; 3],
    max_condition: f64,
    margin_deg: f64,
) -> bool {
    let inverse_rows = [
        link[1].cross(&link[2]),
        link[2].cross(&link[0]),
        link[0].cross(&link[1]),
    ];
    let det = link[0].dot(&inverse_rows[0]);
    let inverse_norm2: f64 = inverse_rows.iter().map(|r| r.norm_squared()).sum();
    let bound = (3.0 * inverse_norm2).sqrt() / det.abs();
    let min_cos = margin_deg.to_radians().sin() + 1e-9;
    bound <= max_condition && (0..3).all(|i| track[i].dot(&link[i]).abs() >= min_cos)
}

/// Unit link directions $w_i = \Delta_i/|\Delta_i|$ and unit track directions $u_i$ of a per-chain
/// model at TCP `x` and cart positions `q`.
fn chain_directions(model: &ChainModel, x: &Vec3, q: &Vec3) -> ([Vec3; 3], [Vec3; 3]) {
    let d = link_vectors(model, x, q);
    (
        std::array::from_fn(|i| d[i].normalize()),
        std::array::from_fn(|i| model.chains()[i].c.normalize()),
    )
}

/// Unit directions of the general model's representative links (link vectors `delta`) and
/// of the tracks.
fn general_directions(robot: &Robot, delta: &[Vec3; 6]) -> ([Vec3; 3], [Vec3; 3]) {
    (
        std::array::from_fn(|i| delta[robot.representative_link(i)].normalize()),
        std::array::from_fn(|i| robot.tracks()[i].unit),
    )
}

/// The exact [`Conditioning`] of unit link directions `link` ($w_i$) and unit track
/// directions `track` ($u_i$).
///
/// # Errors
/// [`KinematicsError::NonFinite`] naming `what` when a direction is not finite (a zero or
/// overflowing link vector): the singular value decomposition is never started on it, since
/// it does not terminate on NaN.
fn conditioning_of(
    link: &[Vec3; 3],
    track: &[Vec3; 3],
    what: &'static str,
) -> Result<Conditioning, KinematicsError> {
    let a = Mat3::from_rows(&[
        link[0].transpose(),
        link[1].transpose(),
        link[2].transpose(),
    ]);
    check_result(&a, what)?;
    for t in track {
        check_result(t, what)?;
    }
    Ok(Conditioning {
        link_matrix_condition: condition(&a),
        link_track_angle_deg: std::array::from_fn(|i| {
            track[i].dot(&link[i]).clamp(-1.0, 1.0).acos().to_degrees()
        }),
    })
}

/// A quick sufficient test of a per-chain configuration: `true` when [`chain_conditioning`]
/// would certainly report a link matrix condition within `max_condition` and link–track angles
/// at least `margin_deg` from 90°; `false` when that needs the exact measure (or a value is
/// not finite). About 20 times cheaper than [`chain_conditioning`].
#[must_use]
pub fn chain_certainly_within(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
    max_condition: f64,
    margin_deg: f64,
) -> bool {
    let (link, track) = chain_directions(model, x, q);
    certainly_within(&link, &track, max_condition, margin_deg)
}

/// [`chain_certainly_within`] for the general model (representative links, as
/// [`general_conditioning`]).
#[must_use]
pub fn general_certainly_within(
    robot: &Robot,
    state: &GeneralState,
    max_condition: f64,
    margin_deg: f64,
) -> bool {
    let (link, track) = general_directions(robot, &state.links().delta);
    certainly_within(&link, &track, max_condition, margin_deg)
}

/// The 2-norm condition number of a finite `m` (infinite when `m` is singular). The callers
/// check finiteness first: nalgebra's SVD does not terminate on NaN.
fn condition(m: &Mat3) -> f64 {
    debug_assert!(finite_values(m.as_slice()));
    let sv = m.singular_values();
    let (max, min) = (sv.max(), sv.min());
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// Conditioning of a per-chain model at TCP `x` (m) and cart positions `q` (m).
///
/// # Errors
/// [`KinematicsError::NonFinite`] for a non-finite `x` or `q`, or when a link vector is zero
/// or overflows (no link direction exists).
pub fn chain_conditioning(
    model: &ChainModel,
    x: &Vec3,
    q: &Vec3,
) -> Result<Conditioning, KinematicsError> {
    check_finite(x, "tcp")?;
    check_finite(q, "q")?;
    let (link, track) = chain_directions(model, x, q);
    conditioning_of(&link, &track, "link vectors")
}

/// Conditioning of the general model: the link matrix of the representative links and their
/// angles to the tracks, plus the 2-norm condition number of the 6×6 closure matrix (rows
/// normalised).
///
/// # Errors
/// [`KinematicsError::NonFinite`] naming `q` when a link vector or a row of the closure
/// matrix is zero or not finite (checked before any singular value decomposition, which does
/// not terminate on NaN).
pub fn general_conditioning(
    robot: &Robot,
    state: &GeneralState,
) -> Result<(Conditioning, f64), KinematicsError> {
    check_finite(state.q(), "q")?;
    let links = state.links();
    let (link, track) = general_directions(robot, &links.delta);
    let cond3 = conditioning_of(&link, &track, "q")?;
    let mut full: Mat6 = links.closure_matrix();
    for k in 0..6 {
        let n = full.row(k).norm();
        full.row_mut(k).unscale_mut(n);
    }
    check_result(&full, "q")?;
    let sv = full.singular_values();
    let cond6 = if sv.min() > 0.0 {
        sv.max() / sv.min()
    } else {
        f64::INFINITY
    };
    Ok((cond3, cond6))
}
