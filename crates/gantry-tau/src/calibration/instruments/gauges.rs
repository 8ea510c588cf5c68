//! What the instruments' data determine: the information about the robot's parameters with the
//! nuisance parameters eliminated, and the named gauges (the robot's placement, the scale)
//! checked against it numerically rather than by argument.
//!
//! With $F = J^TJ$ of the whitened measurement rows, partitioned into the robot's parameters
//! $\theta$ and the nuisance $\nu$, the information about $\theta$ when $\nu$ is free is the Schur
//! complement $S = F_{\theta\theta} - F_{\theta\nu}F_{\nu\nu}^{+}F_{\nu\theta}$. A motion $g$ of
//! $\theta$ (the nuisance following as best it can) is seen with σ $1/\sqrt{g^TSg}$ from the data
//! alone: zero information is a gauge.
//!
//! The generators, in $\theta$'s units ([`crate::calibration::general_params`]):
//! - **placement**, a translation $a$: $o_t \mathrel{+}= a$; a rotation $\omega$:
//!   $o_t, e_k \mathrel{+}= \omega\times\cdot$, $u_t \mathrel{+}= \omega\times u_t$
//!   ($d\psi = du\cdot\partial_\psi u/\cos^2\varepsilon$, $d\varepsilon = du\cdot\partial_\varepsilon u$);
//!   with a tracker frame in the fit, the frame follows ($dt_f = -R_f a$;
//!   $d\phi = J_l(\phi)^{-1}(-R_f\omega)$) so that the measured points do not move;
//! - **scale**: every length ($L$, $e$, $b$, $o$) and the track scales $s_t$ times
//!   $1 + \varepsilon$ (the encoder zeros $z_t$ are in the encoders' unit and stay).
//!
//! A ballbar's reading is a length too: without a known bar length the scale is still seen,
//! weakly, through the spread of the readings ($\sigma_\varepsilon \approx
//! \sigma_b/(\mathrm{rms}(d)\sqrt n)$, a few 100 ppm for readings spread over the robot's
//! sub-millimetre errors), which is why a gauge counts as determined only below
//! [`InstrumentOptions::gauge_limit`](super::InstrumentOptions::gauge_limit).

use nalgebra::DMatrix;
use serde::Serialize;

use crate::calibration::general_params::{
    DirectionBasis, FRAME_BASE, NUM_PARAMS, PER_LINK, PER_TRACK, ParamGroup, TRACK_BASE, direction,
    group,
};
use crate::math::{Vec3, exp_so3, left_jacobian_inv_so3};

/// The kind of a named gauge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GaugeKind {
    /// A rigid motion of the robot in the world (with the instruments).
    Placement,
    /// A common scale of every length.
    Scale,
}

/// A named motion of the robot's parameters and how well the data see it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gauge {
    /// `translation x`, `rotation about z`, `scale`.
    pub name: String,
    /// Its kind.
    pub kind: GaugeKind,
    /// σ of the motion from the data alone (the nuisance free): m for a translation, rad for a
    /// rotation, relative for the scale; `f64::MAX` when the information is not positive.
    pub data_sigma: f64,
    /// `true` when the data determine it: its σ moves a point 1 m away by at most
    /// [`InstrumentOptions::gauge_limit`](super::InstrumentOptions::gauge_limit).
    pub determined: bool,
}

/// The generator of a placement translation along axis `i`.
pub(super) fn translation(theta: &[f64], i: usize, frame_free: bool) -> Vec<f64> {
    let mut g = vec![0.0; NUM_PARAMS];
    let a = Vec3::from_fn(|r, _| if r == i { 1.0 } else { 0.0 });
    for t in 0..3 {
        g[TRACK_BASE + PER_TRACK * t + i] = 1.0;
    }
    if frame_free {
        let rf = frame_rotation(theta);
        let d = -(rf * a);
        g[FRAME_BASE..FRAME_BASE + 3].copy_from_slice(d.as_slice());
    }
    g
}

fn frame_rotation(theta: &[f64]) -> nalgebra::Matrix3<f64> {
    let phi = Vec3::new(
        theta[FRAME_BASE + 3],
        theta[FRAME_BASE + 4],
        theta[FRAME_BASE + 5],
    );
    *exp_so3(&phi).matrix()
}

/// The generator of a placement rotation about axis `i`.
pub(super) fn rotation(
    theta: &[f64],
    bases: [DirectionBasis; 3],
    i: usize,
    frame_free: bool,
) -> Vec<f64> {
    let mut g = vec![0.0; NUM_PARAMS];
    let w = Vec3::from_fn(|r, _| if r == i { 1.0 } else { 0.0 });
    let point = |base: usize| Vec3::new(theta[base], theta[base + 1], theta[base + 2]);
    for k in 0..6 {
        let b = PER_LINK * k + 1;
        let d = w.cross(&point(b));
        g[b..b + 3].copy_from_slice(d.as_slice());
    }
    for t in 0..3 {
        let b = TRACK_BASE + PER_TRACK * t;
        let d = w.cross(&point(b));
        g[b..b + 3].copy_from_slice(d.as_slice());
        let (u, du_yaw, du_elev) = direction(bases[t], theta[b + 3], theta[b + 4]);
        let du = w.cross(&u);
        let ce = theta[b + 4].cos();
        g[b + 3] = du.dot(&du_yaw) / (ce * ce);
        g[b + 4] = du.dot(&du_elev);
    }
    if frame_free {
        let phi = Vec3::new(
            theta[FRAME_BASE + 3],
            theta[FRAME_BASE + 4],
            theta[FRAME_BASE + 5],
        );
        let d = left_jacobian_inv_so3(&phi) * (-(frame_rotation(theta) * w));
        g[FRAME_BASE + 3..FRAME_BASE + 6].copy_from_slice(d.as_slice());
    }
    g
}

/// The generator of the common scale.
pub(super) fn scale(theta: &[f64]) -> Vec<f64> {
    (0..NUM_PARAMS)
        .map(|j| match group(j) {
            ParamGroup::Length
            | ParamGroup::CartJoint
            | ParamGroup::PlateJoint
            | ParamGroup::TrackOrigin
            | ParamGroup::TrackScale => theta[j],
            _ => 0.0,
        })
        .collect()
}

/// The information about the robot's parameters (columns `0..robot`) of the normal matrix `f`
/// of every column, the others (nuisance) eliminated: the Schur complement with the
/// pseudo-inverse of the nuisance block (eigenvalues below $10^{-12}$ of its largest dropped).
pub(super) fn robot_information(f: &DMatrix<f64>, robot: usize) -> DMatrix<f64> {
    let n = f.ncols();
    let ftt = f.view((0, 0), (robot, robot)).into_owned();
    if n == robot {
        return ftt;
    }
    let ftn = f.view((0, robot), (robot, n - robot)).into_owned();
    let fnn = f.view((robot, robot), (n - robot, n - robot)).into_owned();
    let eig = fnn.symmetric_eigen();
    let top = eig.eigenvalues.amax();
    let mut inv = DMatrix::zeros(n - robot, n - robot);
    for (c, &l) in eig.eigenvalues.iter().enumerate() {
        if l > 1e-12 * top {
            let v = eig.eigenvectors.column(c);
            inv += v * v.transpose() / l;
        }
    }
    let s = ftt - &ftn * inv * ftn.transpose();
    (&s + s.transpose()) * 0.5
}

/// The data σ of the motion `g` (its first `s.ncols()` entries) under the information `s`.
pub(super) fn data_sigma(s: &DMatrix<f64>, g: &[f64]) -> f64 {
    let n = s.ncols();
    let gv = nalgebra::DVector::from_column_slice(&g[..n]);
    let info = (gv.transpose() * s * &gv)[0];
    if info > 0.0 {
        (1.0 / info.sqrt()).min(f64::MAX)
    } else {
        f64::MAX
    }
}

/// The named gauges of `theta` under the information `s` (robot columns only), each
/// determined when its σ at a lever of 1 m is at most `limit_m`.
pub(super) fn named_gauges(
    s: &DMatrix<f64>,
    theta: &[f64],
    bases: [DirectionBasis; 3],
    frame_free: bool,
    limit_m: f64,
) -> Vec<Gauge> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    let mut out = Vec::new();
    let mut push = |name: String, kind, g: Vec<f64>| {
        let data_sigma = data_sigma(s, &g);
        out.push(Gauge {
            name,
            kind,
            data_sigma,
            determined: data_sigma <= limit_m,
        });
    };
    for (i, a) in AXES.iter().enumerate() {
        push(
            format!("translation {a}"),
            GaugeKind::Placement,
            translation(theta, i, frame_free),
        );
    }
    for (i, a) in AXES.iter().enumerate() {
        push(
            format!("rotation about {a}"),
            GaugeKind::Placement,
            rotation(theta, bases, i, frame_free),
        );
    }
    push("scale".into(), GaugeKind::Scale, scale(theta));
    out
}
