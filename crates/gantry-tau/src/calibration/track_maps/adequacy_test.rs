//! The adequacy test of a calibrated model: its weighted TCP residuals against the tracker's
//! stated σ (a χ² test), and their pattern along each track.

use serde::Serialize;

use crate::calibration::data::Measurement;
use crate::calibration::general_fit::GeneralCalibration;
use crate::calibration::robust::normalised_sqrt_axis_weights;
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;
use crate::robot::Robot;

/// Residual bins along one track.
const BINS: usize = 10;

/// The mean residual of the poses whose cart lies in one bin of a track's positions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResidualBin {
    /// Mean cart position of the bin, m.
    #[serde(rename = "q_m")]
    pub q: f64,
    /// Mean weighted residual (model − measured), measurement frame, m.
    #[serde(rename = "mean_m")]
    pub mean: [f64; 3],
    /// Poses in the bin.
    pub count: usize,
}

/// The residuals' pattern along one track: the bin means against their scatter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackPattern {
    /// Track, 1-based.
    pub track: usize,
    /// Equal-count bins of the track's positions.
    pub bins: Vec<ResidualBin>,
    /// $\sum_b n_b |\bar r_b|^2 / s^2$ with $s^2$ the residuals' variance per component
    /// (σ-free: the structure against the scatter, whatever the stated σ).
    pub statistic: f64,
    /// Its degrees of freedom, $3 \times$ bins.
    pub dof: usize,
    /// Its upper tail probability (χ² approximation).
    pub p_value: f64,
    /// Whether the pattern is systematic at the test's level.
    pub systematic: bool,
}

/// The adequacy test of a calibrated model on the poses it was fitted to.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Adequacy {
    /// The stated σ of a TCP coordinate, m.
    #[serde(rename = "sigma_m")]
    pub sigma: f64,
    /// $\chi^2 = \sum_k w_k |r_k|^2/\sigma^2$ over the TCP residuals.
    pub chi2: f64,
    /// Degrees of freedom: residuals less the effective number of parameters.
    pub dof: f64,
    /// $\hat\sigma/\sigma = \sqrt{\chi^2/\text{dof}}$: 1 when the model explains the data to
    /// the noise.
    pub ratio: f64,
    /// Upper tail probability of χ² (Wilson–Hilferty).
    pub p_value: f64,
    /// The level the test was run at.
    pub significance: f64,
    /// Whether the model passes (p ≥ significance).
    pub adequate: bool,
    /// The pattern along each track.
    pub tracks: Vec<TrackPattern>,
    /// The verdict in words.
    pub verdict: String,
}

/// The weighted TCP residuals (model − measured, measurement frame, m) of `robot` (measurement
/// frame) at the poses `data`, with their cart positions; `None` for a pose the forward
/// kinematics cannot solve.
#[must_use]
pub fn residuals(robot: &Robot, data: &[Measurement]) -> Vec<Option<(Vec3, Vec3)>> {
    let sw = normalised_sqrt_axis_weights(data);
    let mut ws = Workspace::default();
    data.iter()
        .zip(&sw)
        .map(|(m, s)| {
            general::forward(robot, &m.q, &mut ws)
                .ok()
                .map(|st| (m.q, (st.tcp(robot) - m.tcp).component_mul(s)))
        })
        .collect()
}

/// The adequacy test of a straight-track general calibration `g` of `data` (the poses its
/// blunder rule kept; effective parameters: its identifiable rank) against the stated σ
/// `sigma` (m) at level `significance`.
#[must_use]
pub fn general_adequacy(
    g: &GeneralCalibration,
    data: &[Measurement],
    sigma: f64,
    significance: f64,
) -> Adequacy {
    let outliers = &g.start.report.outliers;
    let used = outliers.kept(data, &outliers.outliers);
    adequacy(
        &g.robot,
        &used,
        sigma,
        g.report.identifiability.rank as f64,
        significance,
    )
}

/// Upper tail of the standard normal.
fn normal_upper(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// $\operatorname{erfc}$ (W. J. Cody's rational approximation as in Numerical Recipes'
/// `erfcc`, relative error below $1.2\cdot10^{-7}$).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// Upper tail probability of χ² with `dof` degrees of freedom (Wilson–Hilferty: accurate to
/// ~1e-3 in p for dof ≥ 30).
#[must_use]
pub fn chi2_upper(chi2: f64, dof: f64) -> f64 {
    let nu = dof.max(1.0);
    let a = 2.0 / (9.0 * nu);
    let z = ((chi2 / nu).cbrt() - (1.0 - a)) / a.sqrt();
    normal_upper(z)
}

/// The adequacy test of `robot` (measurement frame) on `data` with the stated σ `sigma` (m),
/// `parameters` the effective number of fitted parameters, at level `significance`.
#[must_use]
pub fn adequacy(
    robot: &Robot,
    data: &[Measurement],
    sigma: f64,
    parameters: f64,
    significance: f64,
) -> Adequacy {
    let solved: Vec<(Vec3, Vec3)> = residuals(robot, data).into_iter().flatten().collect();
    let n = solved.len();
    let sum2: f64 = solved.iter().map(|(_, r)| r.norm_squared()).sum();
    let chi2 = sum2 / (sigma * sigma);
    let dof = (3.0 * n as f64 - parameters).max(1.0);
    let p_value = chi2_upper(chi2, dof);
    let scatter = (sum2 / (3.0 * n.max(1) as f64)).max(f64::MIN_POSITIVE);
    let tracks: Vec<TrackPattern> = (0..3)
        .map(|t| pattern(t, &solved, scatter, significance))
        .collect();
    let adequate = p_value >= significance;
    let ratio = (chi2 / dof).sqrt();
    let verdict = verdict(adequate, ratio, p_value, &tracks);
    Adequacy {
        sigma,
        chi2,
        dof,
        ratio,
        p_value,
        significance,
        adequate,
        tracks,
        verdict,
    }
}

fn pattern(t: usize, solved: &[(Vec3, Vec3)], scatter: f64, significance: f64) -> TrackPattern {
    let mut order: Vec<usize> = (0..solved.len()).collect();
    order.sort_by(|&a, &b| solved[a].0[t].total_cmp(&solved[b].0[t]));
    let bins_n = BINS.min(solved.len().max(1));
    let mut bins = Vec::with_capacity(bins_n);
    let mut statistic = 0.0;
    for b in 0..bins_n {
        let idx = &order[b * solved.len() / bins_n..(b + 1) * solved.len() / bins_n];
        if idx.is_empty() {
            continue;
        }
        let c = idx.len() as f64;
        let q = idx.iter().map(|&k| solved[k].0[t]).sum::<f64>() / c;
        let mean: Vec3 = idx.iter().map(|&k| solved[k].1).sum::<Vec3>() / c;
        statistic += c * mean.norm_squared() / scatter;
        bins.push(ResidualBin {
            q,
            mean: mean.into(),
            count: idx.len(),
        });
    }
    let dof = 3 * bins.len();
    let p_value = chi2_upper(statistic, dof as f64);
    TrackPattern {
        track: t + 1,
        bins,
        statistic,
        dof,
        p_value,
        systematic: p_value < significance,
    }
}

fn verdict(adequate: bool, ratio: f64, p: f64, tracks: &[TrackPattern]) -> String {
    let systematic: Vec<&TrackPattern> = tracks.iter().filter(|t| t.systematic).collect();
    let strongest = tracks
        .iter()
        .max_by(|a, b| (a.statistic / a.dof as f64).total_cmp(&(b.statistic / b.dof as f64)));
    let pattern = match (systematic.is_empty(), strongest) {
        (false, Some(s)) => format!(
            "; the residuals are systematic along track{} {} (strongest along track {}: bin means {:.1}× their noise)",
            if systematic.len() > 1 { "s" } else { "" },
            systematic
                .iter()
                .map(|t| t.track.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            s.track,
            (s.statistic / s.dof as f64).sqrt()
        ),
        _ => "; no track shows a systematic pattern".to_owned(),
    };
    if adequate {
        format!(
            "the model explains the data to the stated noise (σ̂/σ = {ratio:.3}, p = {p:.3}){pattern}"
        )
    } else {
        format!(
            "the model, not the tracker, limits the fit: the residuals are {ratio:.2}× the stated noise (p = {p:.1e}){pattern}"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_tail_is_a_half_at_the_median_and_small_far_out() {
        assert!((chi2_upper(1000.0 - 2.0 / 3.0, 1000.0) - 0.5).abs() < 0.01);
        assert!(chi2_upper(1200.0, 1000.0) < 1e-3);
        assert!(chi2_upper(850.0, 1000.0) > 0.999);
        assert!((erfc(0.0) - 1.0).abs() < 1e-7 && (erfc(1.0) - 0.157_299_2).abs() < 1e-7);
        assert!((erfc(-1.0) - 1.842_700_8).abs() < 1e-7);
    }
}
