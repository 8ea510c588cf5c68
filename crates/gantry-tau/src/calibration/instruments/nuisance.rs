//! The nuisance parameters of the instruments (pivots, the bar's length, the plates' normals and
//! offsets): their layout after the robot's 69 parameters, and their start from the predictions
//! of the start robot.

use nalgebra::{DMatrix, DVector, Matrix3};

use super::error::InstrumentError;
use super::session::{BallbarSession, ProbeSession};
use crate::calibration::general_params::NUM_PARAMS;
use crate::math::Vec3;

/// One plate's parameters: its normal $n = m/|m|$, $m = n_0 + a\,t_1 + b\,t_2$ (tilts $a, b$
/// about the start normal $n_0$, $t_1, t_2$ orthonormal to it), and per placement the index of
/// its $\delta$ and the known offset added to it (0 for a free $\delta$).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct PlateLayout {
    /// Index of $a$ ($b$ follows).
    pub tilt: usize,
    /// $(n_0, t_1, t_2)$.
    pub basis: [Vec3; 3],
    /// Per placement $(\text{index of }\delta, h_p)$.
    pub delta: Vec<(usize, f64)>,
}

impl PlateLayout {
    /// The unit normal at tilts `(a, b)` and its two derivatives.
    pub(super) fn normal(&self, a: f64, b: f64) -> (Vec3, Vec3, Vec3) {
        let [n0, t1, t2] = self.basis;
        let m = n0 + t1 * a + t2 * b;
        let len = m.norm();
        let n = m / len;
        let d = |t: Vec3| (t - n * n.dot(&t)) / len;
        (n, d(t1), d(t2))
    }
}

/// Where the nuisance parameters sit in the fit's vector (after the [`NUM_PARAMS`] of the robot).
#[derive(Clone, Debug, PartialEq, Default)]
pub(super) struct Layout {
    /// Index of the first pivot (3 per placement).
    pub pivots: usize,
    /// Ballbar placements.
    pub placements: usize,
    /// Index of the bar's length when it is free.
    pub rho: Option<usize>,
    /// The plates.
    pub plates: Vec<PlateLayout>,
    /// Length of the whole vector.
    pub total: usize,
}

impl Layout {
    /// Number of nuisance parameters.
    pub(super) fn count(&self) -> usize {
        self.total - NUM_PARAMS
    }
}

/// The nuisance layout and start of the sessions, from the start robot's TCP predictions
/// `ballbar_y` (per sample) and `probe_y` (per contact), measurement frame.
///
/// Pivots: the linear sphere fit $2y^Tc - |c|^2 = |y|^2 - (\rho + d)^2$ per placement (4
/// unknowns, at least 4 samples not on one plane). Plates: $n_0$ the direction of least
/// scatter of the contacts, each placement centred on its own mean (so that unknown offsets do
/// not matter); with known offsets its sign is the one that the offsets fit best; then
/// $\delta$ the mean of $n_0\cdot y - h_p$.
///
/// # Errors
/// [`InstrumentError::Start`] for a placement or plate whose samples cannot place it.
pub(super) fn start(
    ballbar: Option<&BallbarSession>,
    ballbar_y: &[Vec3],
    probe: Option<&ProbeSession>,
    probe_y: &[Vec3],
) -> Result<(Layout, Vec<f64>), InstrumentError> {
    let mut values = Vec::new();
    let mut layout = Layout {
        pivots: NUM_PARAMS,
        ..Layout::default()
    };
    if let Some(b) = ballbar {
        layout.placements = b.placements;
        for p in 0..b.placements {
            let c = pivot_start(b, ballbar_y, p)?;
            values.extend(c.iter());
        }
        if !b.length_known {
            layout.rho = Some(NUM_PARAMS + values.len());
            values.push(b.length_m);
        }
    }
    if let Some(s) = probe {
        for (j, plate) in s.plates.iter().enumerate() {
            let points: Vec<(usize, Vec3)> = s
                .contacts
                .iter()
                .zip(probe_y)
                .filter(|(c, _)| c.plate == j)
                .map(|(c, y)| (c.placement, *y))
                .collect();
            let n0 = plate_normal(&points, plate.offsets_m.len()).ok_or_else(|| {
                InstrumentError::Start {
                    instrument: "probe",
                    what: format!("plate {j}"),
                    reason:
                        "its contacts do not span a plane (at least 3 not on one line per plate)"
                            .into(),
                }
            })?;
            let offset = |p: usize| plate.offsets_m[p].unwrap_or(0.0);
            let spread = |n: Vec3| {
                let r: Vec<f64> = points.iter().map(|(p, y)| n.dot(y) - offset(*p)).collect();
                let mean = r.iter().sum::<f64>() / r.len() as f64;
                (mean, r.iter().map(|v| (v - mean).powi(2)).sum::<f64>())
            };
            let n0 = if plate.offsets_known() && spread(-n0).1 < spread(n0).1 {
                -n0
            } else {
                n0
            };
            let helper = if n0.x.abs() < 0.8 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let t1 = n0.cross(&helper).normalize();
            let t2 = n0.cross(&t1);
            let tilt = NUM_PARAMS + values.len();
            values.extend([0.0, 0.0]);
            let mut delta = Vec::new();
            if plate.offsets_known() {
                let index = NUM_PARAMS + values.len();
                values.push(spread(n0).0);
                delta.extend(plate.offsets_m.iter().map(|h| (index, h.unwrap_or(0.0))));
            } else {
                for p in 0..plate.offsets_m.len() {
                    let own: Vec<f64> = points
                        .iter()
                        .filter(|(q, _)| *q == p)
                        .map(|(_, y)| n0.dot(y))
                        .collect();
                    if own.is_empty() {
                        return Err(InstrumentError::Start {
                            instrument: "probe",
                            what: format!("plate {j}, placement {p}"),
                            reason: "no contacts".into(),
                        });
                    }
                    delta.push((NUM_PARAMS + values.len(), 0.0));
                    values.push(own.iter().sum::<f64>() / own.len() as f64);
                }
            }
            layout.plates.push(PlateLayout {
                tilt,
                basis: [n0, t1, t2],
                delta,
            });
        }
    }
    layout.total = NUM_PARAMS + values.len();
    Ok((layout, values))
}

/// The sphere fit of placement `p`.
fn pivot_start(b: &BallbarSession, y: &[Vec3], p: usize) -> Result<Vec3, InstrumentError> {
    let rows: Vec<(Vec3, f64)> = b
        .samples
        .iter()
        .zip(y)
        .filter(|(s, _)| s.placement == p)
        .map(|(s, y)| (*y, b.length_m + s.deviation_m))
        .collect();
    let fail = |reason: &str| InstrumentError::Start {
        instrument: "ballbar",
        what: format!("placement {p}"),
        reason: reason.into(),
    };
    if rows.len() < 4 {
        return Err(fail("fewer than 4 samples"));
    }
    let mean = rows.iter().map(|(y, _)| y).sum::<Vec3>() / rows.len() as f64;
    let a = DMatrix::from_fn(rows.len(), 4, |i, c| {
        if c < 3 {
            2.0 * (rows[i].0[c] - mean[c])
        } else {
            1.0
        }
    });
    let rhs = DVector::from_fn(rows.len(), |i, _| {
        (rows[i].0 - mean).norm_squared() - rows[i].1.powi(2)
    });
    let svd = a.svd(true, true);
    let s = &svd.singular_values;
    if !(s.min() > 1e-6 * s.max()) {
        return Err(fail(
            "its samples lie on one plane: the pivot is not determined",
        ));
    }
    let x = svd
        .solve(&rhs, 0.0)
        .map_err(|_| fail("the sphere fit failed"))?;
    let c = Vec3::new(x[0], x[1], x[2]) + mean;
    if c.iter().all(|v| v.is_finite()) {
        Ok(c)
    } else {
        Err(fail("the sphere fit is not finite"))
    }
}

/// The unit direction of least scatter of `points` (placement, point), each placement centred
/// on its own mean; `None` when the points do not span a plane.
fn plate_normal(points: &[(usize, Vec3)], placements: usize) -> Option<Vec3> {
    let mut m = Matrix3::zeros();
    let mut n = 0;
    for p in 0..placements {
        let own: Vec<Vec3> = points
            .iter()
            .filter(|(q, _)| *q == p)
            .map(|(_, y)| *y)
            .collect();
        if own.is_empty() {
            continue;
        }
        let mean = own.iter().sum::<Vec3>() / own.len() as f64;
        for y in &own {
            let d = y - mean;
            m += d * d.transpose();
            n += 1;
        }
    }
    if n < 3 {
        return None;
    }
    let eig = m.symmetric_eigen();
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (small, middle) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
    (middle > 1e-12 && small <= 1e-3 * middle)
        .then(|| eig.eigenvectors.column(order[0]).into_owned())
}
