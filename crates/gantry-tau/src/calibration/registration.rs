//! Rigid registration of the nominal model to the measurements (the initial guess).
//!
//! Measurements come in the tracker's frame, which may be rotated and offset by metres from the
//! robot frame of the nominal model. The closed-form forward kinematics of the nominal model at
//! the recorded $q_k$ gives $\hat x_k$ (robot frame); the rotation and translation that best map
//! $\hat x_k$ onto the measured $x_k$ (Kabsch/Horn, by SVD) carry the nominal model into the
//! tracker frame, within the model errors (~mm) of the truth.

use serde::Serialize;

use super::data::Measurement;
use crate::kinematics::chain;
use crate::math::{Mat3, Rot3, Vec3};
use crate::robot::{Chain, ChainModel};

/// The rigid transform $x_T = R\hat x + t$ fitted by [`register`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Registration {
    /// $R$, nominal (robot) frame → measurement frame.
    pub rotation: Rot3,
    /// $t$, m. Serialised as `translation_m`.
    #[serde(rename = "translation_m")]
    pub translation: Vec3,
    /// RMS distance $|R\hat x_k + t - x_k|$ after registration, m (the nominal model's error).
    /// Serialised as `rms_m`.
    #[serde(rename = "rms_m")]
    pub rms: f64,
    /// Poses used (those where the nominal forward kinematics has a solution).
    pub used: usize,
}

/// Fits [`Registration`] from the nominal model's FK at the recorded $q$ to the measured TCPs.
/// `None` when fewer than 3 poses have a nominal FK solution, the points are degenerate or a
/// coordinate is not finite.
#[must_use]
pub fn register(data: &[Measurement], nominal: &ChainModel) -> Option<Registration> {
    let pairs: Vec<(Vec3, Vec3)> = data
        .iter()
        .filter_map(|m| chain::forward(nominal, &m.q).ok().map(|x| (x, m.tcp)))
        .collect();
    register_pairs(&pairs)
}

/// [`register`] from the pairs (nominal FK $\hat x_k$, robot frame; measured $x_k$); `None`
/// as [`register`] (no SVD is asked to work on a non-finite matrix).
#[must_use]
pub fn register_pairs(pairs: &[(Vec3, Vec3)]) -> Option<Registration> {
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let cn = pairs.iter().map(|p| p.0).sum::<Vec3>() / n;
    let cm = pairs.iter().map(|p| p.1).sum::<Vec3>() / n;
    let h: Mat3 = pairs
        .iter()
        .map(|(a, b)| (a - cn) * (b - cm).transpose())
        .sum();
    // nalgebra's SVD may not return on NaN or inf.
    if !(crate::math::finite_values(h.as_slice())
        && cn.iter().chain(cm.iter()).all(|v| v.is_finite()))
    {
        return None;
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut d = Mat3::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    if !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let rotation = Rot3::from_matrix_unchecked(r);
    let translation = cm - rotation * cn;
    let rms = (pairs
        .iter()
        .map(|(a, b)| (rotation * a + translation - b).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    Some(Registration {
        rotation,
        translation,
        rms,
        used: pairs.len(),
    })
}

/// The chains of `model` carried by the registration: $a_i \leftarrow R a_i + t$,
/// $c_i \leftarrow R c_i$, $L_i$ and strokes unchanged.
#[must_use]
pub fn transform_chains(model: &ChainModel, reg: &Registration) -> [Chain; 3] {
    model.chains().map(|c| Chain {
        offset: reg.rotation * c.offset + reg.translation,
        c: reg.rotation * c.c,
        ..c
    })
}
