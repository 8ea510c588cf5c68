//! The calibration-pose design target.

use super::{contract, maybe};
use crate::mutate::{extreme, spoil};
use crate::targets::{Ctx, Problem, random_q};
use gantry_tau::calibration::PriorSigmas;
use gantry_tau::calibration::design::{
    DesignOptions as PoseDesignOptions, Observability, design_d_optimal, design_general,
    general_observability, observability, pose_rows,
};
use gantry_tau::math::Vec3;
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A pose-design query.
#[derive(Clone, Debug)]
pub struct PoseDesignInput {
    /// 0 `design_d_optimal`, 1 `observability`, 2 `pose_rows`, 3 `design_general`,
    /// 4 `general_observability`.
    op: u8,
    matrix: MatrixSpec,
    rows_per_pose: usize,
    requested: usize,
    options: PoseDesignOptions,
    /// Basis shape (rows, columns) for `observability` (`None`: the candidates' own).
    basis: Option<(usize, usize)>,
    indices: Vec<usize>,
    robot: usize,
    q: Vec<Vec3>,
    priors: PriorSigmas,
}

/// A seeded random matrix: `rows × cols` uniform in [−0.5, 0.5], `dependent` of the columns
/// copies of others, columns scaled by `scales`, then `cells` set.
#[derive(Clone, Debug)]
pub struct MatrixSpec {
    pub(super) rows: usize,
    pub(super) cols: usize,
    seed: u64,
    dependent: usize,
    pub(super) scales: Vec<f64>,
    pub(super) cells: Vec<(usize, usize, f64)>,
    /// Scale each row by a random power of ten in ±`row_decades` (ill-conditioning).
    row_decades: i32,
}

impl MatrixSpec {
    pub(super) fn generate(
        rng: &mut StdRng,
        rows: usize,
        cols: usize,
        extreme_values: bool,
    ) -> Self {
        let p = if extreme_values { 0.15 } else { 0.0 };
        let scales = (0..cols)
            .map(|_| {
                let v = 10f64.powi(rng.random_range(-3..=3));
                maybe(rng, v, p)
            })
            .collect();
        let mut cells = Vec::new();
        if extreme_values {
            for _ in 0..rng.random_range(0..=3) {
                cells.push((
                    rng.random_range(0..rows.max(1)),
                    rng.random_range(0..cols.max(1)),
                    extreme(rng),
                ));
            }
        }
        Self {
            rows,
            cols,
            seed: rng.random(),
            dependent: rng.random_range(0..=cols),
            scales,
            cells,
            row_decades: rng.random_range(0..=if extreme_values { 12 } else { 2 }),
        }
    }

    pub(super) fn build(&self) -> DMatrix<f64> {
        let mut rng = StdRng::seed_from_u64(self.seed);
        let mut m = DMatrix::from_fn(self.rows, self.cols, |_, _| rng.random_range(-0.5..0.5));
        for d in 0..self.dependent.min(self.cols.saturating_sub(1)) {
            let c = self.cols - 1 - d;
            let src = rng.random_range(0..c);
            let factor = rng.random_range(-2.0..2.0);
            for r in 0..self.rows {
                m[(r, c)] = factor * m[(r, src)];
            }
        }
        for r in 0..self.rows {
            let s = 10f64.powi(rng.random_range(-self.row_decades..=self.row_decades));
            for c in 0..self.cols {
                // Finite scales keep the entries finite (non-finite ones come from `cells`).
                let v = m[(r, c)] * s * self.scales.get(c).copied().unwrap_or(1.0);
                if v.is_finite() || self.scales.get(c).is_some_and(|x| !x.is_finite()) {
                    m[(r, c)] = v;
                }
            }
        }
        for &(r, c, v) in &self.cells {
            if r < self.rows && c < self.cols {
                m[(r, c)] = v;
            }
        }
        m
    }
}

/// `mode`: 0 plausible, 1 extreme values and options, 2 wrong shapes and indices.
pub fn pose_design_input(ctx: &Ctx, rng: &mut StdRng, op: u8, mode: u8) -> PoseDesignInput {
    let m = if mode == 2 {
        rng.random_range(0..=4)
    } else {
        [3, 3, 3, 6, 1, 2][rng.random_range(0..6)]
    };
    let count = rng.random_range(if mode == 2 { 0 } else { 1 }..=40);
    let cols = rng.random_range(if mode == 2 { 0 } else { 1 }..=12);
    let mut rows = count * m;
    if mode == 2 && rng.random_bool(0.3) {
        rows += rng.random_range(1..=2);
    }
    let matrix = MatrixSpec::generate(rng, rows, cols, mode == 1);
    let requested = if mode == 2 {
        rng.random_range(0..=count + 2)
    } else {
        rng.random_range(1..=count.max(1))
    };
    let d = PoseDesignOptions::default();
    let pe = if mode == 1 { 0.3 } else { 0.0 };
    let options = PoseDesignOptions {
        rank_tolerance: maybe(rng, d.rank_tolerance, pe),
        ridge: maybe(rng, d.ridge, pe),
    };
    let basis = (mode == 2 && rng.random_bool(0.7))
        .then(|| (rng.random_range(0..=14), rng.random_range(0..=14)));
    let max_index = if mode == 2 { count + 3 } else { count.max(1) };
    let indices = (0..rng.random_range(0..=12))
        .map(|_| rng.random_range(0..max_index))
        .collect();
    let robot = rng.random_range(0..ctx.robots.len());
    let poses = rng.random_range(if mode == 2 { 0 } else { 8 }..=30);
    let q = (0..poses)
        .map(|_| {
            let v = random_q(rng, &ctx.robots[robot]);
            spoil(rng, v, if mode == 1 { 0.05 } else { 0.0 })
        })
        .collect();
    let mut priors = PriorSigmas::default();
    if mode == 1 {
        priors.length_m = maybe(rng, priors.length_m, 0.3);
        priors.track_scale = maybe(rng, priors.track_scale, 0.3);
        priors.frame_rotation_rad = maybe(rng, priors.frame_rotation_rad, 0.3);
    }
    PoseDesignInput {
        op,
        matrix,
        rows_per_pose: m,
        requested,
        options,
        basis,
        indices,
        robot,
        q,
        priors,
    }
}

/// The documented values of [`Observability`]: o1, o3, o4 finite and ≥ 0; o2 finite, or `inf`
/// with o3 = 0; log det finite, or `-inf` with o3 = 0; no NaN.
fn check_observability(what: &str, o: &Observability, poses: usize) -> Result<(), Problem> {
    let singular = o.o3_min_singular_value == 0.0;
    let ok = [o.o1, o.o3_min_singular_value, o.o4_noise_amplification]
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0)
        && (o.o2_condition_number.is_finite()
            || (o.o2_condition_number == f64::INFINITY && singular))
        && (o.log_det.is_finite() || (o.log_det == f64::NEG_INFINITY && singular));
    if !ok {
        return Err(Problem::NonFinite(format!("{what}: {o:?}")));
    }
    if o.poses != poses {
        return Err(contract(format!(
            "{what}: reports {} poses for {poses}",
            o.poses
        )));
    }
    Ok(())
}

/// Runs a pose-design query.
///
/// # Errors
/// A broken contract of the result.
pub fn run_pose_design(ctx: &Ctx, d: &PoseDesignInput) -> Result<(), Problem> {
    let j = d.matrix.build();
    let check_design = |what: &str,
                        design: &gantry_tau::calibration::design::Design,
                        count: usize|
     -> Result<(), Problem> {
        let mut sorted = design.selected.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if design.selected.len() != d.requested
            || sorted.len() != d.requested
            || sorted.last().is_some_and(|&k| k >= count)
        {
            return Err(contract(format!(
                "{what}: Ok with {} poses {:?} when {} of {count} were asked for",
                design.selected.len(),
                design.selected,
                d.requested
            )));
        }
        check_observability(&format!("{what} (design)"), &design.design, d.requested)?;
        check_observability(&format!("{what} (candidates)"), &design.candidates, count)
    };
    match d.op {
        0 => {
            if let Ok(design) = design_d_optimal(&j, d.rows_per_pose, d.requested, &d.options) {
                let count = j.nrows() / d.rows_per_pose.max(1);
                check_design("design_d_optimal", &design, count)?;
            }
        }
        1 => {
            let basis = match d.basis {
                Some((r, c)) => MatrixSpec {
                    rows: r,
                    cols: c,
                    ..d.matrix.clone()
                }
                .build(),
                None => DMatrix::identity(j.ncols(), j.ncols()),
            };
            let poses = j.nrows() / d.rows_per_pose.max(1);
            if let Ok(o) = observability(&j, &basis, poses) {
                check_observability("observability", &o, poses)?;
            }
        }
        2 => {
            let in_range = d.rows_per_pose > 0
                && j.nrows().is_multiple_of(d.rows_per_pose)
                && d.indices.iter().all(|&k| k < j.nrows() / d.rows_per_pose);
            let rows = match pose_rows(&j, d.rows_per_pose, &d.indices) {
                Ok(rows) => rows,
                Err(_) if !in_range => return Ok(()),
                Err(e) => return Err(contract(format!("pose_rows of indices in range: {e}"))),
            };
            if !in_range {
                return Err(contract("pose_rows: Ok with an index out of range"));
            }
            if rows.nrows() != d.rows_per_pose * d.indices.len() || rows.ncols() != j.ncols() {
                return Err(contract(format!(
                    "pose_rows: a {}×{} matrix for {} poses of {} rows",
                    rows.nrows(),
                    rows.ncols(),
                    d.indices.len(),
                    d.rows_per_pose
                )));
            }
        }
        3 => {
            let robot = &ctx.robots[d.robot];
            if let Ok(design) = design_general(robot, &d.q, d.requested, &d.priors, &d.options) {
                check_design("design_general", &design, d.q.len())?;
            }
        }
        _ => {
            let robot = &ctx.robots[d.robot];
            let half = d.q.len() / 2;
            if let Ok(o) = general_observability(robot, &d.q[..half], &d.q, &d.priors, &d.options) {
                check_observability("general_observability", &o, half)?;
            }
        }
    }
    Ok(())
}
