//! `gantry-tau ik` and `fk`: the kinematic queries on the model selected with
//! `--model` ([`crate::Model`]), and the rows of their batch (`--csv`) runs.
//!
//! Every position is in the robot frame, m; rotation vectors in rad.

use serde::{Deserialize, Serialize};

use super::failure::{Failure, OrFail};
use crate::kinematics::{GeneralState, Workspace, chain, general};
use crate::math::{Mat3, Vec3};
use crate::robot::{ChainModel, IkBranch, Robot};
use crate::{KinematicsError, Model, ModelKind};

/// A `--model` name as the CLI takes it (`parallel` or `paper`, `nonparallel` or
/// `non-parallel`, `general`), for `#[serde(deserialize_with = "model_kind")]`.
///
/// # Errors
/// An unknown name (the message lists the names).
pub fn model_kind<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ModelKind, D::Error> {
    let name = String::deserialize(d)?;
    name.parse::<ModelKind>().map_err(serde::de::Error::custom)
}

/// The solution of one IK or FK query.
#[derive(Debug, Clone, Serialize)]
pub struct PoseOut {
    /// TCP position, m.
    #[serde(rename = "tcp_m")]
    pub tcp: [f64; 3],
    /// Cart positions, m.
    #[serde(rename = "q_m")]
    pub q: [f64; 3],
    /// Plate orientation as a rotation vector, rad (general model only).
    #[serde(
        rename = "plate_rotation_vector_rad",
        skip_serializing_if = "Option::is_none"
    )]
    pub plate_rotation_vector: Option<[f64; 3]>,
    /// Plate orientation matrix (rows), general model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate_rotation: Option<[[f64; 3]; 3]>,
    /// Newton iterations, general model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
}

pub(crate) fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rows of a 3×3 matrix.
#[must_use]
pub fn rows(m: &Mat3) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

fn chain_out(tcp: &Vec3, q: &Vec3) -> PoseOut {
    PoseOut {
        tcp: arr(tcp),
        q: arr(q),
        plate_rotation_vector: None,
        plate_rotation: None,
        iterations: None,
    }
}

fn general_out(robot: &Robot, s: &GeneralState) -> PoseOut {
    PoseOut {
        tcp: arr(&s.tcp(robot)),
        q: arr(s.q()),
        plate_rotation_vector: Some(arr(&s.pose().rotation_vector())),
        plate_rotation: Some(rows(s.pose().rotation.matrix())),
        iterations: Some(s.iterations()),
    }
}

/// Inverse kinematics of the configured branch at `tcp` (m).
///
/// # Errors
/// The kinematic failure (unreachable, out of stroke, singular, not converged).
pub fn inverse(model: &Model, tcp: &Vec3) -> Result<PoseOut, KinematicsError> {
    Ok(match model {
        Model::Chain(m) => chain_out(tcp, &chain::inverse(m, tcp)?),
        Model::General(r) => general_out(r, &general::inverse(r, tcp, &mut Workspace::default())?),
    })
}

/// Forward kinematics of the configured solution at `q` (m).
///
/// # Errors
/// The kinematic failure.
pub fn forward(model: &Model, q: &Vec3) -> Result<PoseOut, KinematicsError> {
    Ok(match model {
        Model::Chain(m) => chain_out(&chain::forward(m, q)?, q),
        Model::General(r) => general_out(r, &general::forward(r, q, &mut Workspace::default())?),
    })
}

/// One row of `ik --csv`: the cart positions q1, q2, q3 (m) for the TCP `tcp` (m).
///
/// # Errors
/// The kinematic failure (the row's `status`).
pub fn ik_row(model: &Model, tcp: &Vec3) -> Result<[f64; 3], KinematicsError> {
    Ok(inverse(model, tcp)?.q)
}

/// One row of `fk --csv`: x, y, z (m) and the plate's rotation vector rx, ry, rz (rad, 0 for
/// the per-chain models) for the cart positions `q` (m).
///
/// # Errors
/// The kinematic failure (the row's `status`).
pub fn fk_row(model: &Model, q: &Vec3) -> Result<[f64; 6], KinematicsError> {
    let s = forward(model, q)?;
    let [rx, ry, rz] = s.plate_rotation_vector.unwrap_or([0.0; 3]);
    Ok([s.tcp[0], s.tcp[1], s.tcp[2], rx, ry, rz])
}

/// Options of `ik`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IkOptions {
    /// Kinematic model (default `nonparallel`).
    #[serde(deserialize_with = "model_kind")]
    pub model: ModelKind,
    /// Report all eight branches instead of the robot's configured one.
    pub all: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            model: ModelKind::Nonparallel,
            all: false,
        }
    }
}

/// `ik --tcp`: the robot, the TCP (m, robot frame) and the options.
#[derive(Debug, Clone)]
pub struct IkRequest {
    /// The robot.
    pub robot: Robot,
    /// TCP position, m.
    pub tcp: Vec3,
    /// Options.
    pub options: IkOptions,
}

/// `ik` of the configured branch.
#[derive(Debug, Clone, Serialize)]
pub struct IkOne {
    /// The configured branch of each chain.
    pub branch: [IkBranch; 3],
    /// The model.
    pub model: ModelKind,
    /// The robot's name.
    pub robot: String,
    /// The solution.
    #[serde(flatten)]
    pub pose: PoseOut,
}

/// One branch of `ik --all`.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum BranchOut {
    /// A solution.
    Solved {
        /// `ahead,behind,ahead`.
        branch: String,
        /// Cart positions, m.
        q_m: [f64; 3],
        /// Whether every cart is within its stroke.
        within_stroke: bool,
        /// Plate rotation vector, rad (general model; `null` otherwise).
        plate_rotation_vector_rad: Option<[f64; 3]>,
    },
    /// No solution of this branch.
    Failed {
        /// `ahead,behind,ahead`.
        branch: String,
        /// Why.
        error: String,
    },
}

/// `ik --all`: every branch.
#[derive(Debug, Clone, Serialize)]
pub struct IkAll {
    /// Every branch.
    pub branches: Vec<BranchOut>,
    /// The model.
    pub model: ModelKind,
    /// The cart positions of the solved branches, m.
    pub q_m: Vec<[f64; 3]>,
    /// The robot's name.
    pub robot: String,
    /// The TCP, m.
    pub tcp_m: [f64; 3],
}

/// The result of `ik`.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Ik {
    /// The configured branch.
    One(IkOne),
    /// `--all`.
    All(IkAll),
}

/// `ik --tcp`.
///
/// # Errors
/// The model cannot be built, or (configured branch) the kinematic failure; `--all` fails only
/// when the chains have no IK at all.
pub fn ik(request: &IkRequest) -> Result<Ik, Failure> {
    let robot = &request.robot;
    let model = Model::new(robot, request.options.model).or_fail()?;
    let tcp = &request.tcp;
    if !request.options.all {
        return Ok(Ik::One(IkOne {
            branch: robot.assembly().ik_branch,
            model: request.options.model,
            robot: robot.params().name.clone(),
            pose: inverse(&model, tcp).or_fail()?,
        }));
    }
    let branches = inverse_all(&model, tcp)?;
    let q_m = branches
        .iter()
        .filter_map(|b| match b {
            BranchOut::Solved { q_m, .. } => Some(*q_m),
            BranchOut::Failed { .. } => None,
        })
        .collect();
    Ok(Ik::All(IkAll {
        branches,
        model: request.options.model,
        q_m,
        robot: robot.params().name.clone(),
        tcp_m: arr(tcp),
    }))
}

/// `ahead,behind,ahead`.
fn branch_name(branch: &[IkBranch; 3]) -> String {
    branch.map(IkBranch::name).join(",")
}

/// All eight IK branches. The general model solves each branch with
/// [`general::inverse_branch`] (strokes lifted, so that out-of-stroke solutions are reported
/// as such).
fn inverse_all(model: &Model, tcp: &Vec3) -> Result<Vec<BranchOut>, Failure> {
    let solved = |branch, q: &Vec3, within_stroke, rot| BranchOut::Solved {
        branch,
        q_m: arr(q),
        within_stroke,
        plate_rotation_vector_rad: rot,
    };
    match model {
        Model::Chain(m) => Ok(chain::inverse_all(m, tcp)
            .or_fail()?
            .iter()
            .map(|s| solved(branch_name(&s.branch), &s.q, s.within_stroke, None))
            .collect()),
        Model::General(r) => {
            let free = unbounded(r)?;
            let mut ws = Workspace::default();
            Ok(chain::inverse_all(&ChainModel::nonparallel(r), tcp)
                .or_fail()?
                .iter()
                .map(|s| {
                    let branch = branch_name(&s.branch);
                    match general::inverse_branch(&free, tcp, s.branch, &mut ws) {
                        Ok(g) => {
                            let ok = (0..3).all(|i| {
                                let [lo, hi] = r.tracks()[i].stroke;
                                (lo..=hi).contains(&g.q()[i])
                            });
                            let rot = arr(&g.pose().rotation_vector());
                            solved(branch, g.q(), ok, Some(rot))
                        }
                        Err(e) => BranchOut::Failed {
                            branch,
                            error: e.to_string(),
                        },
                    }
                })
                .collect())
        }
    }
}

/// The robot with strokes wide enough that IK of every branch can be reported.
fn unbounded(robot: &Robot) -> Result<Robot, Failure> {
    let mut p = robot.params().clone();
    for t in &mut p.tracks {
        t.stroke = [-1e6, 1e6];
    }
    Robot::new(p).or_fail()
}

/// Options of `fk`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FkOptions {
    /// Kinematic model (default `nonparallel`).
    #[serde(deserialize_with = "model_kind")]
    pub model: ModelKind,
    /// Also give the other forward-kinematics solution (of the non-parallel chain model for
    /// the general model).
    pub both: bool,
}

impl Default for FkOptions {
    fn default() -> Self {
        Self {
            model: ModelKind::Nonparallel,
            both: false,
        }
    }
}

/// `fk --q`: the robot, the cart positions (m) and the options.
#[derive(Debug, Clone)]
pub struct FkRequest {
    /// The robot.
    pub robot: Robot,
    /// Cart positions, m.
    pub q: Vec3,
    /// Options.
    pub options: FkOptions,
}

/// Both FK solutions, m.
#[derive(Debug, Clone, Serialize)]
pub struct FkSolutions {
    /// The solution on the negative side.
    pub negative_m: [f64; 3],
    /// The solution on the positive side.
    pub positive_m: [f64; 3],
}

/// The result of `fk`.
#[derive(Debug, Clone, Serialize)]
pub struct Fk {
    /// The model.
    pub model: ModelKind,
    /// The robot's name.
    pub robot: String,
    /// Both solutions (`--both`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solutions: Option<FkSolutions>,
    /// The configured solution.
    #[serde(flatten)]
    pub pose: PoseOut,
}

/// `fk --q`.
///
/// # Errors
/// The model cannot be built, or the kinematic failure.
pub fn fk(request: &FkRequest) -> Result<Fk, Failure> {
    let model = Model::new(&request.robot, request.options.model).or_fail()?;
    let q = &request.q;
    let pose = forward(&model, q).or_fail()?;
    let solutions = if request.options.both {
        let [p, n] = match &model {
            Model::Chain(m) => chain::forward_both(m, q),
            Model::General(r) => chain::forward_both(&ChainModel::nonparallel(r), q),
        }
        .or_fail()?;
        Some(FkSolutions {
            negative_m: arr(&n),
            positive_m: arr(&p),
        })
    } else {
        None
    };
    Ok(Fk {
        model: request.options.model,
        robot: request.robot.params().name.clone(),
        solutions,
        pose,
    })
}

/// What `ik --csv` and `fk --csv` print under `--json` once the output file is written.
#[derive(Debug, Clone, Serialize)]
pub struct BatchRun {
    /// The input CSV, as the user gave it.
    pub input: String,
    /// The model.
    pub model: ModelKind,
    /// The output CSV (`null`: standard output).
    pub out: Option<String>,
    /// The robot's name.
    pub robot: String,
}
