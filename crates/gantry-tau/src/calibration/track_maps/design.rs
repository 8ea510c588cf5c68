//! The identification Jacobian with the track maps' columns, for the pose design.

use nalgebra::DMatrix;

use super::gauge::track_bases;
use crate::calibration::general_jacobian::{JacobianError, identification_jacobian};
use crate::calibration::general_params::{PER_TRACK, PriorSigmas, TRACK_BASE};
use crate::math::Vec3;
use crate::robot::Robot;
use crate::robot::track_map::track_normals;

/// [`identification_jacobian`] of the cart positions `q` with the gauge-free coordinates of
/// per-track maps of `knots` knots over the range of `q` appended (three maps per track), each
/// scaled by the prior σ `map_sigma_m` (m): the column of map coordinate $i$ of (track $t$,
/// component $c$) at pose $k$ is $(\partial y/\partial o_t\, d_{t,c})\,(N_t^T w(q_{k,t}))_i\,
/// \sigma_{map}$ (see [`super::calibrate_general_with_maps`]). Three rows per pose, m per prior
/// σ, as the 69 columns.
///
/// # Errors
/// As [`identification_jacobian`].
pub fn identification_jacobian_with_maps(
    robot: &Robot,
    q: &[Vec3],
    priors: &PriorSigmas,
    knots: usize,
    map_sigma_m: f64,
) -> Result<DMatrix<f64>, JacobianError> {
    let j = identification_jacobian(robot, q, priors)?;
    let sigma_origin = priors.track_origin_m;
    let per_track = track_bases(q, knots.max(2));
    let extra: usize = per_track.iter().map(|(_, g)| 3 * g.len()).sum();
    let n0 = j.ncols();
    let mut out = DMatrix::zeros(j.nrows(), n0 + extra);
    out.columns_mut(0, n0).copy_from(&j);
    for (k, qk) in q.iter().enumerate() {
        let mut col = n0;
        for (t, (basis, gauge)) in per_track.iter().enumerate() {
            let u = robot.tracks()[t].unit;
            let (v, w) = track_normals(&u);
            let o = TRACK_BASE + PER_TRACK * t;
            let jo = j.view((3 * k, o), (3, 3)) / sigma_origin;
            let (first, weights) = basis.weights(qk[t]);
            let row = gauge.null.rows(first, 4).transpose()
                * nalgebra::DVector::from_column_slice(&weights);
            for d in [u, v, w] {
                let g = &jo * d * map_sigma_m;
                for (i, r) in row.iter().enumerate() {
                    for a in 0..3 {
                        out[(3 * k + a, col + i)] = g[a] * r;
                    }
                }
                col += gauge.len();
            }
        }
    }
    Ok(out)
}
