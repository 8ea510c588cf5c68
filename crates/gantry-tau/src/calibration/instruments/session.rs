//! The measurement sessions of the instruments besides the tracker: a telescopic ballbar
//! ([`BallbarSession`]) and a touch probe on flat plates ([`ProbeSession`]), and a mix of them
//! with tracker poses ([`InstrumentData`]).

use serde::{Deserialize, Serialize};

use crate::calibration::data::Measurement;
use crate::math::Vec3;

/// One ballbar sample: the cart positions and the bar's reading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallbarSample {
    /// The pivot placement (0-based index into [`BallbarSession::placements`]).
    pub placement: usize,
    /// Cart positions $q$ (as recorded), m.
    pub q: Vec3,
    /// The reading as a deviation from the bar's stated length [`BallbarSession::length_m`], m:
    /// the distance between the balls' centres is $\rho + d$.
    pub deviation_m: f64,
}

/// A ballbar session: samples at one or more pivot placements with one bar.
///
/// Measurement model: $|y(q;\theta) - c_p| = \rho + d$ with $y$ the TCP ball's centre
/// (measurement frame), $c_p$ the pivot of placement $p$ (unknown, 3 nuisance parameters per
/// placement), $\rho$ the bar's length (known, or one more nuisance parameter) and $d$ the
/// reading; residual in m, weighed by $1/\sigma$.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallbarSession {
    /// The samples.
    pub samples: Vec<BallbarSample>,
    /// Number of pivot placements (every sample's placement is below it).
    pub placements: usize,
    /// The bar's stated length $\rho$, m.
    pub length_m: f64,
    /// `true` when the bar was set in a calibrator, so that $\rho$ is known (held); `false`
    /// when it is a nuisance parameter of the fit (then the scale is a gauge).
    pub length_known: bool,
    /// σ of a reading, m.
    pub sigma_m: f64,
}

/// One touch-probe contact: the cart positions at which the probe triggered on a plate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeContact {
    /// The plate (0-based index into [`ProbeSession::plates`]): one orientation of the
    /// reference plate.
    pub plate: usize,
    /// The placement of that plate (0-based index into its [`Plate::offsets_m`]).
    pub placement: usize,
    /// Cart positions $q$ at contact, m.
    pub q: Vec3,
}

/// One orientation of the reference plate and its placements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plate {
    /// Per placement its offset along the plate's normal (m) when it is known (gauge blocks, a
    /// step artifact): placement $p$ lies at $n\cdot y = \delta + h_p$. `None`: each placement's
    /// $\delta_p$ is a nuisance parameter of its own.
    pub offsets_m: Vec<Option<f64>>,
}

impl Plate {
    /// `true` when every placement's offset is known (one $\delta$ for the plate).
    #[must_use]
    pub fn offsets_known(&self) -> bool {
        self.offsets_m.iter().all(Option::is_some)
    }
}

/// A touch-probe session: contacts on one or more plates.
///
/// Measurement model: $n_j\cdot y(q;\theta) - \delta_{j,p} = 0$ for a contact on plate $j$ at
/// placement $p$, with the plate's unit normal $n_j$ (2 nuisance parameters) and
/// $\delta_{j,p} = \delta_j + h_p$ (known offsets: 1 parameter per plate) or free (1 per
/// placement). The probe's radius and trigger offset are constant along a plate's normal and
/// absorbed in $\delta$. Residual in m along the normal, weighed by $1/\sigma$.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeSession {
    /// The contacts.
    pub contacts: Vec<ProbeContact>,
    /// The plates.
    pub plates: Vec<Plate>,
    /// σ of a contact along the normal (trigger repeatability), m.
    pub sigma_m: f64,
}

/// The data of one calibration: tracker poses, a ballbar session and a probe session, any of
/// them empty.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct InstrumentData {
    /// Tracker poses (measurement frame), weighed as in the general fit.
    pub tracker: Vec<Measurement>,
    /// A ballbar session.
    pub ballbar: Option<BallbarSession>,
    /// A probe session.
    pub probe: Option<ProbeSession>,
}

impl InstrumentData {
    /// Number of scalar measurement equations: 3 per tracker pose, 1 per ballbar sample or
    /// probe contact.
    #[must_use]
    pub fn equations(&self) -> usize {
        3 * self.tracker.len()
            + self.ballbar.as_ref().map_or(0, |b| b.samples.len())
            + self.probe.as_ref().map_or(0, |p| p.contacts.len())
    }
}
