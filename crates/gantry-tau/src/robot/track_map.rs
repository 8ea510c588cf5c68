//! Error maps of the tracks (ISO 230-1 straightness, ISO 230-2 positioning): per track three
//! smooth functions of the articular coordinate $q$, added to the straight cart reference point,
//! $$p_i(q) = o_i + c_i q + e_\parallel(q)\,u_i + e_v(q)\,v_i + e_w(q)\,w_i,$$
//! world frame, m. $u_i$ is the unit track direction; $v_i$, $w_i$ are two fixed normals:
//! $v_i = \hat z\times u_i/|\hat z\times u_i|$ (horizontal; $\hat x\times u_i$ for a track within
//! 25.8° of vertical, $|u_z| > 0.9$) and $w_i = u_i\times v_i$ (mostly vertical for a horizontal
//! track).
//!
//! Each function is a uniform cubic B-spline $e(q) = \sum_j \beta_j B_j(q)$ on
//! $[q_{\min}, q_{\max}]$ (the range the calibration's data covered) with `n` coefficients and
//! `n - 3` intervals of width $h = (q_{\max} - q_{\min})/(n - 3)$. Beyond the range, where the
//! data said nothing, it levels off: $e(b + x) = e(b) + e'(b)\,\ell\,(1 - e^{-x/\ell})$ with
//! $\ell = 3h$ (and alike below $a$), $C^1$ at the end, nearly straight just beyond it and
//! bounded by $|e'(b)|\ell$ (a straight continuation of a noisy end slope would grow without
//! bound over the rest of the stroke).

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::math::Vec3;

/// The length over which a map levels off beyond its range, in knot intervals $h$.
pub const LEVEL_OFF_INTERVALS: f64 = 3.0;
/// Fewest coefficients of a map (one cubic interval).
pub const MIN_MAP_COEFFICIENTS: usize = 4;
/// Most coefficients of a map.
pub const MAX_MAP_COEFFICIENTS: usize = 1000;
/// Largest magnitude of a map coefficient, m (a map is a correction of micrometres to
/// millimetres; this bound keeps the kinematics of a valid robot finite).
pub const MAX_MAP_COEFFICIENT: f64 = 0.1;

/// The error map of one track as written in a robot file (`[tracks.error_map]`): the
/// B-spline coefficients of $e_\parallel$, $e_v$, $e_w$ (m), all of the same length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackMapParams {
    /// $[q_{\min}, q_{\max}]$, m of the articular coordinate: the range of the B-spline basis.
    pub q_range: [f64; 2],
    /// Coefficients of the positioning error $e_\parallel$ along $u$, m.
    pub along_m: Vec<f64>,
    /// Coefficients of the straightness error $e_v$ along the horizontal normal $v$, m.
    pub across_v_m: Vec<f64>,
    /// Coefficients of the straightness error $e_w$ along $w = u\times v$, m.
    pub across_w_m: Vec<f64>,
}

/// The values of the cubic B-spline basis on one interval: the first coefficient index and the
/// four nonzero basis functions (value, first and second derivative with respect to $q$).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasisSpan {
    /// Index of the first of the four coefficients.
    pub first: usize,
    /// $B_{first..first+4}(q)$.
    pub value: [f64; 4],
    /// $B'(q)$, 1/m.
    pub d1: [f64; 4],
    /// $B''(q)$, 1/m².
    pub d2: [f64; 4],
}

/// A uniform cubic B-spline basis of `n` functions on `[a, b]`, levelled off beyond (see the
/// module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformBasis {
    a: f64,
    b: f64,
    h: f64,
    n: usize,
}

impl UniformBasis {
    /// The basis of `n ≥ 4` functions on `[a, b]`, `a < b`.
    #[must_use]
    pub fn new(a: f64, b: f64, n: usize) -> Self {
        let n = n.max(MIN_MAP_COEFFICIENTS);
        Self {
            a,
            b,
            h: (b - a) / (n - 3) as f64,
            n,
        }
    }
    /// Number of functions.
    #[must_use]
    pub fn len(&self) -> usize {
        self.n
    }
    /// Always `false` (at least four functions).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }
    /// `[a, b]`.
    #[must_use]
    pub fn range(&self) -> [f64; 2] {
        [self.a, self.b]
    }
    /// The Greville abscissa of coefficient `j` (where it has the most weight): $a + (j-1)h$.
    #[must_use]
    pub fn greville(&self, j: usize) -> f64 {
        self.a + (j as f64 - 1.0) * self.h
    }
    /// The four basis functions that are nonzero at `q` (within `[a, b]`; `q` is clamped).
    #[must_use]
    pub fn span(&self, q: f64) -> BasisSpan {
        let u = ((q - self.a) / self.h).clamp(0.0, (self.n - 3) as f64);
        let i = (u.floor() as usize).min(self.n - 4);
        let t = u - i as f64;
        let s = 1.0 - t;
        let (t2, t3) = (t * t, t * t * t);
        let inv_h = 1.0 / self.h;
        let inv_h2 = inv_h * inv_h;
        BasisSpan {
            first: i,
            value: [
                s * s * s / 6.0,
                (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
                (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
                t3 / 6.0,
            ],
            d1: [
                -0.5 * s * s * inv_h,
                (1.5 * t2 - 2.0 * t) * inv_h,
                (-1.5 * t2 + t + 0.5) * inv_h,
                0.5 * t2 * inv_h,
            ],
            d2: [
                s * inv_h2,
                (3.0 * t - 2.0) * inv_h2,
                (1.0 - 3.0 * t) * inv_h2,
                t * inv_h2,
            ],
        }
    }
    /// Beyond the range by `x` (signed, 0 inside): the factors $(g, g', g'')$ of the end
    /// slope in the value, slope and curvature, $g = \ell(1 - e^{-|x|/\ell})\operatorname{sgn}x$,
    /// $\ell$ = [`LEVEL_OFF_INTERVALS`] $h$.
    #[inline]
    #[must_use]
    pub fn beyond(&self, q: f64) -> (f64, [f64; 3]) {
        let edge = q.clamp(self.a, self.b);
        let x = q - edge;
        if x == 0.0 {
            return (edge, [0.0, 1.0, 0.0]);
        }
        let l = LEVEL_OFF_INTERVALS * self.h;
        let decay = (-x.abs() / l).exp();
        (
            edge,
            [
                l * (1.0 - decay) * x.signum(),
                decay,
                -decay / l * x.signum(),
            ],
        )
    }
    /// The weights of $e$, $e'$ and $e''$ at `q` on the coefficients `first..first + 4`,
    /// including the continuation beyond `[a, b]`: $e^{(d)}(q) = \sum_j w_{d,j}\beta_{first+j}$.
    #[inline]
    #[must_use]
    pub fn derivative_weights(&self, q: f64) -> (usize, [[f64; 4]; 3]) {
        let (edge, [g, g1, g2]) = self.beyond(q);
        let s = self.span(edge);
        if q == edge {
            return (s.first, [s.value, s.d1, s.d2]);
        }
        (
            s.first,
            [
                std::array::from_fn(|j| s.value[j] + s.d1[j] * g),
                s.d1.map(|d| d * g1),
                s.d1.map(|d| d * g2),
            ],
        )
    }
    /// The weights $w_j$ with $e(q) = \sum_j w_j \beta_j$, including the continuation beyond
    /// `[a, b]`: `(first, [w; 4])`.
    #[must_use]
    pub fn weights(&self, q: f64) -> (usize, [f64; 4]) {
        let (first, [w, _, _]) = self.derivative_weights(q);
        (first, w)
    }
    /// $(e, e', e'')$ of coefficients `beta` at `q` (with the continuation beyond the range).
    #[must_use]
    pub fn evaluate(&self, beta: &[f64], q: f64) -> [f64; 3] {
        let (first, w) = self.derivative_weights(q);
        w.map(|wd| dot4(&wd, &beta[first..first + 4]))
    }
}

/// $\sum_{j<4} w_j\beta_j$.
#[inline]
fn dot4(w: &[f64; 4], beta: &[f64]) -> f64 {
    w[0] * beta[0] + w[1] * beta[1] + w[2] * beta[2] + w[3] * beta[3]
}

/// The normals $v$, $w$ of a unit track direction `u` (see the module documentation).
#[must_use]
pub fn track_normals(u: &Vec3) -> (Vec3, Vec3) {
    let axis = if u.z.abs() > 0.9 {
        Vec3::x()
    } else {
        Vec3::z()
    };
    let v = axis.cross(u).normalize();
    (v, u.cross(&v))
}

/// A validated track map: the basis, the coefficients and the directions.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackMap {
    basis: UniformBasis,
    coefficients: [Vec<f64>; 3],
    directions: [Vec3; 3],
}

/// A track map's displacement of the cart reference point and its derivatives, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// $e(q) = e_\parallel u + e_v v + e_w w$, m.
    pub offset: Vec3,
    /// $de/dq$ (dimensionless).
    pub slope: Vec3,
    /// $d^2e/dq^2$, 1/m.
    pub curvature: Vec3,
}

impl TrackMap {
    /// Validates `params` for a track of unit direction `unit`; `field` names the map in errors.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the field.
    pub fn new(params: &TrackMapParams, unit: &Vec3, field: &str) -> Result<Self, ModelError> {
        let [a, b] = params.q_range;
        if !(a.is_finite() && b.is_finite() && a < b && a.abs().max(b.abs()) <= 1e6) {
            return Err(ModelError::invalid(
                format!("{field}.q_range"),
                format!(
                    "must be finite [min, max] with min < max (got {:?})",
                    params.q_range
                ),
            ));
        }
        let n = params.along_m.len();
        let columns = [
            ("along_m", &params.along_m),
            ("across_v_m", &params.across_v_m),
            ("across_w_m", &params.across_w_m),
        ];
        for (name, c) in columns {
            if c.len() != n || !(MIN_MAP_COEFFICIENTS..=MAX_MAP_COEFFICIENTS).contains(&c.len()) {
                return Err(ModelError::invalid(
                    format!("{field}.{name}"),
                    format!(
                        "must have {MIN_MAP_COEFFICIENTS} to {MAX_MAP_COEFFICIENTS} coefficients, as many as along_m ({n}) (got {})",
                        c.len()
                    ),
                ));
            }
            if let Some((j, v)) = c
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_MAP_COEFFICIENT))
            {
                return Err(ModelError::invalid(
                    format!("{field}.{name}[{j}]"),
                    format!(
                        "must be finite and at most {MAX_MAP_COEFFICIENT} m in magnitude (got {v:e})"
                    ),
                ));
            }
        }
        let (v, w) = track_normals(unit);
        Ok(Self {
            basis: UniformBasis::new(a, b, n),
            coefficients: [
                params.along_m.clone(),
                params.across_v_m.clone(),
                params.across_w_m.clone(),
            ],
            directions: [*unit, v, w],
        })
    }
    /// The basis.
    #[must_use]
    pub fn basis(&self) -> &UniformBasis {
        &self.basis
    }
    /// The directions $[u, v, w]$ of the three components.
    #[must_use]
    pub fn directions(&self) -> &[Vec3; 3] {
        &self.directions
    }
    /// The coefficients of $e_\parallel$, $e_v$, $e_w$, m.
    #[must_use]
    pub fn coefficients(&self) -> &[Vec<f64>; 3] {
        &self.coefficients
    }
    /// The three components $(e_\parallel, e_v, e_w)$ at `q`, m.
    #[must_use]
    pub fn components(&self, q: f64) -> Vec3 {
        Vec3::from_fn(|c, _| self.basis.evaluate(&self.coefficients[c], q)[0])
    }
    /// The displacement $e(q)$ alone, m, world frame. Not inlined: the straight tracks' path
    /// of the kinematics stays as small as it was.
    #[inline(never)]
    #[must_use]
    pub fn offset(&self, q: f64) -> Vec3 {
        let (first, w) = self.basis.weights(q);
        self.directions
            .iter()
            .zip(&self.coefficients)
            .map(|(d, beta)| d * dot4(&w, &beta[first..first + 4]))
            .sum()
    }
    /// The displacement and its derivatives at `q` (not inlined, as [`Self::offset`]).
    #[inline(never)]
    #[must_use]
    pub fn at(&self, q: f64) -> MapPoint {
        let (first, [w, w1, w2]) = self.basis.derivative_weights(q);
        let mut p = MapPoint {
            offset: Vec3::zeros(),
            slope: Vec3::zeros(),
            curvature: Vec3::zeros(),
        };
        for (d, beta) in self.directions.iter().zip(&self.coefficients) {
            let beta = &beta[first..first + 4];
            p.offset += d * dot4(&w, beta);
            p.slope += d * dot4(&w1, beta);
            p.curvature += d * dot4(&w2, beta);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_a_partition_of_unity_and_its_derivatives_match_differences() {
        let basis = UniformBasis::new(-0.3, 1.7, 18);
        let beta: Vec<f64> = (0..18).map(|j| (0.7 * j as f64).sin() * 1e-4).collect();
        for k in 0..=200 {
            let q = -0.3 + 2.0 * f64::from(k) / 200.0;
            let s = basis.span(q);
            assert!((s.value.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            assert!(s.d1.iter().sum::<f64>().abs() < 1e-12);
            let h = 1e-6;
            let [_, d1, d2] = basis.evaluate(&beta, q);
            let f = |q: f64| basis.evaluate(&beta, q);
            if q > -0.3 + h && q < 1.7 - h {
                assert!(((f(q + h)[0] - f(q - h)[0]) / (2.0 * h) - d1).abs() < 1e-9);
                assert!(((f(q + h)[1] - f(q - h)[1]) / (2.0 * h) - d2).abs() < 1e-7);
            }
        }
        // Beyond the range: C¹ at the ends, levelling off, its derivatives the differences'.
        let [v, d1, _] = basis.evaluate(&beta, 1.7);
        let just = basis.evaluate(&beta, 1.7 + 1e-12);
        assert!((just[0] - v).abs() < 1e-15 && (just[1] - d1).abs() < 1e-12);
        let far = basis.evaluate(&beta, 50.0);
        assert!((far[0] - (v + d1 * 3.0 * 2.0 / 15.0)).abs() < 1e-15 && far[1].abs() < 1e-12);
        for q in [-0.9, -0.35, 1.75, 2.3] {
            let h = 1e-6;
            let [_, d1, d2] = basis.evaluate(&beta, q);
            let f = |q: f64| basis.evaluate(&beta, q);
            assert!(((f(q + h)[0] - f(q - h)[0]) / (2.0 * h) - d1).abs() < 1e-9);
            assert!(((f(q + h)[1] - f(q - h)[1]) / (2.0 * h) - d2).abs() < 1e-7);
            let (first, w) = basis.weights(q);
            let by_weights: f64 = (0..4).map(|j| w[j] * beta[first + j]).sum();
            assert!((by_weights - f(q)[0]).abs() < 1e-18);
        }
    }

    #[test]
    fn greville_coefficients_reproduce_a_line() {
        let basis = UniformBasis::new(0.0, 2.0, 10);
        let beta: Vec<f64> = (0..10).map(|j| 0.3 + 0.5 * basis.greville(j)).collect();
        for q in [0.0, 0.37, 1.0, 1.99, 2.0] {
            assert!((basis.evaluate(&beta, q)[0] - (0.3 + 0.5 * q)).abs() < 1e-14);
        }
    }

    #[test]
    fn normals_are_orthonormal_for_horizontal_and_vertical_tracks() {
        for u in [Vec3::y(), Vec3::new(0.6, 0.8, 0.0), Vec3::z(), -Vec3::z()] {
            let (v, w) = track_normals(&u);
            assert!(v.dot(&u).abs() < 1e-15 && w.dot(&u).abs() < 1e-15 && v.dot(&w).abs() < 1e-15);
            assert!((v.norm() - 1.0).abs() < 1e-15 && (w.norm() - 1.0).abs() < 1e-15);
        }
        let (v, w) = track_normals(&Vec3::y());
        assert!(v.z == 0.0 && (w - Vec3::z()).norm() < 1e-15);
    }
}
