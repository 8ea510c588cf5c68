//! The estimation from a log of positions and forces ([`estimate`]): filters, hold correction,
//! regressor rows, parallel filtering, decimation.

use super::checks::{check_values, spacing, weights};
use super::input::{MAX_FORCE, MAX_STATE, MotionLog};
use super::options::{EstimationOptions, MAX_STEP, MAX_TRIM, ROW_RATE_PER_POSITION_CUTOFF};
use super::result::Identification;
use super::solve::{Equations, solve};
use crate::identification::error::IdentificationError;
use crate::identification::filter::{Butterworth, central_differences};
use crate::identification::guard::{self, CartMotion};
use crate::identification::regressor::Regressor;
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Estimates the base parameters from a log of positions and forces (see the module
/// documentation for the steps and their defaults).
///
/// # Errors
/// [`IdentificationError::Invalid`] for mismatched lengths, non-uniform or too few samples, a
/// sample rate above [`MAX_RATE`](super::MAX_RATE), values that are not finite or beyond
/// [`MAX_STATE`] (q) or [`MAX_FORCE`] (τ), cutoffs not below half the sample rate, or other options
/// out of their ranges (named by their field);
/// [`IdentificationError::Kinematics`] at a sample whose positions have no forward kinematics;
/// [`IdentificationError::NoExcitation`]; [`IdentificationError::NotFinite`].
pub fn estimate(
    regressor: &Regressor,
    log: &MotionLog,
    options: &EstimationOptions,
) -> Result<Identification, IdentificationError> {
    let n = log.time.len();
    if log.q.len() != n || log.tau.len() != n {
        return Err(IdentificationError::invalid(
            "log",
            format!(
                "t, q and tau need the same length (got {}, {}, {})",
                n,
                log.q.len(),
                log.tau.len()
            ),
        ));
    }
    if n < 10 {
        return Err(IdentificationError::invalid(
            "log",
            format!("needs at least 10 samples (got {n})"),
        ));
    }
    for (k, (q, tau)) in log.q.iter().zip(&log.tau).enumerate() {
        if !(q.iter().chain(tau.iter()).all(|v| v.is_finite())) {
            return Err(IdentificationError::invalid(
                format!("log row {k}"),
                "q and tau must be finite",
            ));
        }
    }
    check_values("log.q", &log.q, MAX_STATE, "m")?;
    check_values("log.tau", &log.tau, MAX_FORCE, "N")?;
    options.validate()?;
    let h = spacing(&log.time)?;
    let rate = 1.0 / h;
    let f = &options.filter;
    let filter = |cutoff: f64, what: &str, rate: f64| {
        Butterworth::low_pass(f.order, cutoff, rate).ok_or_else(|| {
            IdentificationError::invalid(
                format!("filter.{what}"),
                format!(
                    "needs an even order in [2, 16] (got {}) and a cutoff in (0, {}) Hz, half the sample rate (got {cutoff})",
                    f.order,
                    0.5 * rate
                ),
            )
        })
    };
    let position_filter = filter(f.position_cutoff, "position_cutoff", rate)?;
    for (what, v) in [
        ("decimation", f.decimation),
        ("regressor_stride", f.regressor_stride),
    ] {
        if v > MAX_STEP {
            return Err(IdentificationError::invalid(
                format!("filter.{what}"),
                format!("must be at most {MAX_STEP} (got {v})"),
            ));
        }
    }
    let stride = match f.regressor_stride {
        0 => ((rate / (ROW_RATE_PER_POSITION_CUTOFF * f.position_cutoff)).floor() as usize)
            .clamp(1, MAX_STEP),
        s => s,
    };
    let row_rate = rate / stride as f64;
    let parallel_filter = filter(f.parallel_cutoff, "parallel_cutoff", row_rate)?;
    if !(f.trim.is_finite() && (0.0..=MAX_TRIM).contains(&f.trim)) {
        return Err(IdentificationError::invalid(
            "filter.trim",
            format!("must be in [0, {MAX_TRIM}] s (got {})", f.trim),
        ));
    }
    let trim = ((f.trim * row_rate).ceil() as usize).max(1);
    let decimation = if f.decimation == 0 {
        ((row_rate / (10.0 * f.parallel_cutoff)).floor() as usize).clamp(1, MAX_STEP)
    } else {
        f.decimation
    };
    let count = (n - 2).div_ceil(stride);
    // Bounded (rate ≤ MAX_RATE, trim ≤ MAX_TRIM, decimation ≤ MAX_STEP): no overflow.
    if count <= 2 * trim + 3 * decimation {
        return Err(IdentificationError::invalid(
            "log",
            format!(
                "{n} samples leave too few after dropping {} s at each end (filter.trim)",
                f.trim
            ),
        ));
    }
    let weights = weights(options)?;

    // 1. Positions: zero-phase low-pass, central differences; at the same time (rayon) the
    // held forces at every sample with both neighbours (k = 1 … n − 2), low-passed by the
    // position filter like q̈ (step 2).
    let positions = || {
        let mut qf: Vec<f64> = log.q.iter().flat_map(|q| [q.x, q.y, q.z]).collect();
        position_filter.filtfilt(&mut qf, 3, &[true; 3]);
        let derivatives: Vec<(Vec<f64>, Vec<f64>)> = (0..3)
            .map(|i| {
                let qi: Vec<f64> = (0..n).map(|k| qf[3 * k + i]).collect();
                central_differences(&qi, h)
            })
            .collect();
        (qf, derivatives)
    };
    let forces = || {
        let mut held: Vec<f64> = Vec::with_capacity(3 * (n - 2));
        for k in 1..n - 1 {
            let tau = if options.zoh_correction {
                (log.tau[k - 1] + log.tau[k]) * 0.5
            } else {
                log.tau[k]
            };
            held.extend_from_slice(tau.as_slice());
        }
        let active = non_constant(&held, 3);
        position_filter.filtfilt(&mut held, 3, &active);
        held
    };
    let ((qf, derivatives), held) = rayon::join(positions, forces);
    // 2. The Coulomb columns' sign at the same samples, low-passed likewise.
    let mut sign: Vec<f64> = Vec::with_capacity(3 * (n - 2));
    for k in 1..n - 1 {
        for d in &derivatives {
            sign.push(regressor.coulomb_sign(d.0[k]));
        }
    }
    let active = non_constant(&sign, 3);
    position_filter.filtfilt(&mut sign, 3, &active);
    let held_at = |k: usize| {
        let (t, c) = (&held[3 * (k - 1)..3 * k], &sign[3 * (k - 1)..3 * k]);
        (Vec3::new(t[0], t[1], t[2]), Vec3::new(c[0], c[1], c[2]))
    };
    let state_at = |k: usize| {
        (
            Vec3::new(qf[3 * k], qf[3 * k + 1], qf[3 * k + 2]),
            Vec3::from_fn(|i, _| derivatives[i].0[k]),
            Vec3::from_fn(|i, _| derivatives[i].1[k]),
        )
    };

    // 2.–3. Regressor rows and the held forces, sample-major: 3p columns of Y, 3 of y.
    let p = regressor.parameters().len();
    let m = 3 * p + 3;
    // Rows at k = 1, 1 + stride, … < n − 1 (central differences and τ_{k−1} need both
    // neighbours).
    let (first, last) = (1, n - 1);
    let mut block = vec![0.0; count * m];
    let robot = regressor.prior();
    // In chunks on the rayon pool: each chunk starts its forward kinematics cold and then
    // warm-starts from its previous sample; the rows do not depend on the chunking.
    let chunk = count.div_ceil(rayon::current_num_threads().max(1)).max(1);
    block.par_chunks_mut(chunk * m).enumerate().try_for_each(
        |(c, rows)| -> Result<(), IdentificationError> {
            let mut ws = Workspace::default();
            for (row, out) in rows.chunks_exact_mut(m).enumerate() {
                let k = first + (c * chunk + row) * stride;
                let (q, qd, qdd) = state_at(k);
                let kin_error = |reason| IdentificationError::Kinematics {
                    index: k,
                    time: log.time[k],
                    reason,
                };
                let state = general::forward(robot, &q, &mut ws).map_err(kin_error)?;
                let motion = state.motion(robot, &qd).map_err(kin_error)?;
                let (tau, sign) = held_at(k);
                let known = regressor.fill_with_sign(&motion, &qdd, &sign, &mut out[..3 * p]);
                // Newton's start for the next sample: the pose moved along the plate twist,
                // [δx; δθ] = G Δq + ½ A⁻¹γ h² (as the plant predicts its stages).
                if k + stride < last {
                    let dt = h * stride as f64;
                    let dq = state_at(k + stride).0 - q;
                    let step =
                        motion.velocity_map() * dq + motion.bias_acceleration() * (0.5 * dt * dt);
                    if crate::math::all_finite(&step) {
                        let pose = crate::kinematics::general::PlatePose {
                            position: state.pose().position + Vec3::new(step[0], step[1], step[2]),
                            rotation: crate::math::exp_so3(&Vec3::new(step[3], step[4], step[5]))
                                * state.pose().rotation,
                        };
                        ws.start_at(&(q + dq), &pose);
                    }
                }
                for i in 0..3 {
                    out[3 * p + i] = tau[i] - known[i];
                }
            }
            Ok(())
        },
    )?;

    // 4. Parallel filtering of the non-constant signals.
    let active = non_constant(&block, m);
    parallel_filter.filtfilt(&mut block, m, &active);

    // 5. Trim and decimate; weight the rows.
    let kept: Vec<usize> = (trim..count - trim).step_by(decimation).collect();
    let mut w = DMatrix::zeros(3 * kept.len(), p);
    let mut y = DVector::zeros(3 * kept.len());
    for (r, &row) in kept.iter().enumerate() {
        let values = &block[row * m..(row + 1) * m];
        for i in 0..3 {
            for j in 0..p {
                w[(3 * r + i, j)] = values[i * p + j] * weights[i];
            }
            y[3 * r + i] = values[3 * p + i] * weights[i];
        }
    }
    // The guard's positions (those `guard::structural_base` picks) and the carts' motion.
    let picks = kept.len().min(guard::STRUCTURAL_POSITIONS);
    let positions: Vec<Vec3> = (0..picks)
        .map(|c| state_at(first + kept[c * kept.len() / picks] * stride).0)
        .collect();
    let motion = CartMotion::from_samples((first..last).map(|k| {
        let (q, qd, _) = state_at(k);
        (q, qd)
    }));
    // The full-rate signals are not needed any more: free them before the factorisation
    // (about half of the peak memory of a long log).
    drop((block, held, sign, qf, derivatives));
    let data = Equations {
        w: &w,
        y: &y,
        decimation: stride * decimation,
        rate,
        positions: &positions,
        motion,
    };
    solve(regressor, &data, options)
}

/// Which of the `m` interleaved signals of `data` (sample-major) are not constant (bit for
/// bit: a signal mixing 0 and −0 counts as varying, and is filtered to zeros).
fn non_constant(data: &[f64], m: usize) -> Vec<bool> {
    let Some(row0) = data.get(..m) else {
        return vec![false; m];
    };
    let row0: Vec<u64> = row0.iter().map(|v| v.to_bits()).collect();
    let mut differs = vec![0_u64; m];
    for row in data.chunks_exact(m).skip(1) {
        for ((d, v), v0) in differs.iter_mut().zip(row).zip(&row0) {
            *d |= v.to_bits() ^ v0;
        }
    }
    differs.into_iter().map(|d| d != 0).collect()
}
