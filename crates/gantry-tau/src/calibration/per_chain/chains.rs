//! The separate fits of the three chains of the non-parallel model.

use crate::calibration::closure_fit::{self, ChainFit, Poses, Reference, Track, chain_point};
use crate::calibration::identify::{Identifiability, analyse_normal};
use crate::calibration::lm::{LmOptions, Termination};
use crate::calibration::normal_lm::{NormalReport, minimize_normal};
use crate::calibration::report::{ChainReport, yaw_elevation_deg};
use crate::robot::Chain;
use nalgebra::{DMatrix, SVector};

/// Fewest poses of a per-chain fit.
pub(super) const MIN_POSES: usize = 8;

/// The fitted chains and their reports.
#[derive(Clone)]
pub(super) struct Fitted {
    pub(super) chains: [Chain; 3],
    pub(super) reports: Vec<ChainReport>,
    pub(super) joint: Option<Identifiability>,
    /// Per chain (separate fits only) $J^TJ$ at the solution in its parameters $(L, a, w)$, with
    /// the sign of $L$ taken as reported.
    pub(super) normal: Vec<DMatrix<f64>>,
    /// Per chain, the exact sums at the solution (see `closure_fit::Reference`).
    pub(super) references: [Reference; 3],
}

/// The parameter names of chain `i` (1-based): `L1, a1_x, a1_y, a1_z` and the track's
/// (`c1_x, c1_y, c1_z` or `theta1, phi1`).
pub(super) fn chain_names(i: usize, track: &Track) -> Vec<String> {
    const NAMES: [[&str; 9]; 3] = [
        [
            "L1", "a1_x", "a1_y", "a1_z", "c1_x", "c1_y", "c1_z", "theta1", "phi1",
        ],
        [
            "L2", "a2_x", "a2_y", "a2_z", "c2_x", "c2_y", "c2_z", "theta2", "phi2",
        ],
        [
            "L3", "a3_x", "a3_y", "a3_z", "c3_x", "c3_y", "c3_z", "theta3", "phi3",
        ],
    ];
    let names = &NAMES[i - 1];
    let track_names: &[&str] = match track {
        Track::Given(_) => &[],
        Track::Free => &names[4..7],
        Track::Angles { .. } => &names[7..9],
    };
    names[..4]
        .iter()
        .chain(track_names)
        .map(|n| (*n).to_owned())
        .collect()
}

/// One chain's report. `cost` is its share of $V$ with `residuals` closure residuals.
#[allow(clippy::too_many_arguments)]
pub(super) fn chain_report(
    i: usize,
    chain: &Chain,
    cost: f64,
    residuals: usize,
    iterations: usize,
    termination: Termination,
    identifiability: Identifiability,
) -> ChainReport {
    let (l, c) = (chain.length, chain.c);
    let rms = (cost / residuals.max(1) as f64).sqrt();
    let (yaw, el) = yaw_elevation_deg(&c);
    ChainReport {
        chain: i + 1,
        length: l,
        offset: chain.offset.into(),
        c: c.into(),
        unit: c.normalize().into(),
        scale: c.norm(),
        yaw_deg: yaw,
        elevation_deg: el,
        cost,
        rms_closure: rms,
        rms_length: rms / (2.0 * l.abs().max(f64::MIN_POSITIVE)),
        iterations,
        termination,
        identifiability,
    }
}

/// The relative difference between the cost of the moments' identities and the pose-by-pose
/// sum above which a fit is continued from a new reference (see [`refined`]).
const REFERENCE_DRIFT: f64 = 1e-9;

/// Runs `solve` from `p0` with the exact sums `initial` (taken at `p0` or near it), then sums the
/// poses at the solution (`at`). When that cost differs from the solver's by more than
/// [`REFERENCE_DRIFT`] (the identities' round-off grows with the reference's cost: on
/// noise-free data, where the cost falls by many orders of magnitude, it matters), the solver
/// continues from the solution with the new reference. Returns the solver's report with the
/// pose-by-pose cost, and the references at the solution.
///
/// On the campaigns of the tests the identities' cost is within ~1e-11 of the pose-by-pose one
/// (the features $\varphi$ are strongly collinear, so $\delta\vartheta^T H \delta\vartheta$
/// cancels); the reported costs are always the pose-by-pose sums.
pub(super) fn refined<const N: usize, const R: usize>(
    p0: SVector<f64, N>,
    initial: [Reference; R],
    at: impl Fn(&SVector<f64, N>) -> [Reference; R],
    solve: impl Fn(SVector<f64, N>, [Reference; R]) -> NormalReport<N>,
) -> (NormalReport<N>, [Reference; R]) {
    let mut rep = solve(p0, initial);
    let mut references = initial;
    for round in 0..3 {
        let next = at(&rep.params);
        let exact: f64 = next.iter().map(|r| r.cost).sum();
        let drift = (exact - rep.cost).abs();
        let settled = !(drift > REFERENCE_DRIFT * exact) || !exact.is_finite();
        references = next;
        rep.cost = exact;
        for (part, r) in rep.parts.iter_mut().zip(&references) {
            *part = r.cost;
        }
        if settled || round == 2 {
            break;
        }
        let iterations = rep.iterations;
        rep = solve(rep.params, references);
        rep.iterations += iterations;
    }
    (rep, references)
}

/// Fits chain `i` from `start`; `near` are exact sums near it (else they are taken at `start`).
fn fit_chain_n<const N: usize>(
    poses: &Poses,
    i: usize,
    start: &Chain,
    near: Option<Reference>,
    track: Track,
    lm: &LmOptions,
) -> (Chain, ChainReport, DMatrix<f64>, Reference) {
    let problem = |reference| ChainFit {
        poses,
        chain: i,
        track,
        reference,
    };
    let w = track.start(&start.c);
    let mut p0 = SVector::<f64, N>::zeros();
    p0[0] = start.length;
    for m in 0..3 {
        p0[1 + m] = start.offset[m];
    }
    for m in 4..N {
        p0[m] = w[m - 4];
    }
    let unpack = |p: &SVector<f64, N>| chain_point(&track, p.as_slice());
    let at = |p: &SVector<f64, N>| [closure_fit::reference(poses, i, unpack(p))];
    let initial = near.map_or_else(|| at(&p0), |r| [r]);
    let (rep, [reference]) = refined(p0, initial, at, |p, [r]| {
        minimize_normal(&problem(r), p, lm)
    });
    let (l, a, c) = unpack(&rep.params);
    // $L$ enters squared: its sign is a gauge.
    let fitted = Chain {
        length: l.abs(),
        offset: a,
        c,
        stroke: start.stroke,
    };
    let mut jtj = DMatrix::from_column_slice(N, N, rep.jtj.as_slice());
    if rep.params[0] < 0.0 {
        jtj.row_mut(0).neg_mut();
        jtj.column_mut(0).neg_mut();
    }
    let id = analyse_normal(&jtj, poses.len(), rep.cost, chain_names(i + 1, &track));
    let report = chain_report(
        i,
        &fitted,
        rep.cost,
        poses.len(),
        rep.iterations,
        rep.termination,
        id,
    );
    (fitted, report, jtj, reference)
}

/// Fits the chains separately from `start`; `near` are exact sums near it (else they are
/// taken at `start`).
pub(super) fn fit_chains(
    poses: &Poses,
    start: &[Chain; 3],
    near: Option<&[Reference; 3]>,
    track_of: impl Fn(&Chain) -> Track,
    lm: &LmOptions,
) -> Fitted {
    let fits: [_; 3] = std::array::from_fn(|i| {
        let track = track_of(&start[i]);
        let near = near.map(|r| r[i]);
        match track.dims() {
            0 => fit_chain_n::<4>(poses, i, &start[i], near, track, lm),
            2 => fit_chain_n::<6>(poses, i, &start[i], near, track, lm),
            _ => fit_chain_n::<7>(poses, i, &start[i], near, track, lm),
        }
    });
    let [a, b, c] = fits;
    let (chains, references) = ([a.0, b.0, c.0], [a.3, b.3, c.3]);
    Fitted {
        chains,
        reports: vec![a.1, b.1, c.1],
        joint: None,
        normal: vec![a.2, b.2, c.2],
        references,
    }
}
