//! The kinematic model selected on the command line (`--model`), behind one type.

use anyhow::Result;
use gantry_tau::kinematics::{chain, chain_diff, conditioning, general, general_diff};
use gantry_tau::math::{Mat3, Vec3};
use gantry_tau::robot::{ChainModel, Robot};
use serde::Serialize;

use crate::common::ModelKind;

/// A per-chain model or the general model of a robot (one per command: size is irrelevant).
#[allow(clippy::large_enum_variant)]
pub enum Kin {
    /// Parallel or non-parallel per-chain model.
    Chain(ChainModel),
    /// The general model.
    General(Robot),
}

/// One IK branch: its name, the solution or why there is none, and whether it is in stroke.
pub type BranchOut = (String, Result<PoseOut, String>, bool);

/// The solution of one IK or FK query, as printed.
#[derive(Debug, Serialize)]
pub struct PoseOut {
    /// TCP position, m.
    pub tcp: [f64; 3],
    /// Cart positions, m.
    pub q: [f64; 3],
    /// Plate orientation as a rotation vector (rad), general model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate_rotation_vector: Option<[f64; 3]>,
    /// Plate orientation matrix (rows), general model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate_rotation: Option<[[f64; 3]; 3]>,
    /// Newton iterations, general model only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rows of a 3×3 matrix.
pub fn rows(m: &Mat3) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

impl Kin {
    /// The model `kind` of `robot`.
    pub fn new(robot: &Robot, kind: ModelKind) -> Self {
        match crate::common::chain_model(robot, kind) {
            Some(m) => Self::Chain(m),
            None => Self::General(robot.clone()),
        }
    }

    fn general_out(robot: &Robot, s: &general::GeneralSolution) -> PoseOut {
        PoseOut {
            tcp: arr(&s.pose.tcp(robot)),
            q: arr(&s.q),
            plate_rotation_vector: Some(arr(&s.pose.rotation_vector())),
            plate_rotation: Some(rows(s.pose.rotation.matrix())),
            iterations: Some(s.iterations),
        }
    }

    /// Inverse kinematics of the configured branch.
    pub fn inverse(&self, tcp: &Vec3) -> Result<PoseOut> {
        Ok(match self {
            Self::Chain(m) => PoseOut {
                tcp: arr(tcp),
                q: arr(&chain::inverse(m, tcp)?),
                plate_rotation_vector: None,
                plate_rotation: None,
                iterations: None,
            },
            Self::General(r) => {
                let s = general::inverse(r, tcp, None, &general::NewtonOptions::default())?;
                Self::general_out(r, &s)
            }
        })
    }

    /// All eight IK branches: (branch names, solution or the reason there is none).
    pub fn inverse_all(&self, tcp: &Vec3) -> Result<Vec<BranchOut>> {
        let (model, robot) = match self {
            Self::Chain(m) => (m.clone(), None),
            Self::General(r) => (ChainModel::nonparallel(r), Some(r)),
        };
        let all = chain::inverse_all(&model, tcp)?;
        all.iter()
            .map(|s| {
                let name: String = s
                    .branch
                    .iter()
                    .map(|b| format!("{b:?}").to_lowercase())
                    .collect::<Vec<_>>()
                    .join(",");
                let entry = match robot {
                    None => (
                        name,
                        Ok(PoseOut {
                            tcp: arr(tcp),
                            q: arr(&s.q),
                            plate_rotation_vector: None,
                            plate_rotation: None,
                            iterations: None,
                        }),
                        s.within_stroke,
                    ),
                    Some(r) => {
                        let guess = general::GeneralSolution {
                            q: s.q,
                            pose: general::PlatePose {
                                position: tcp - r.plate().tcp,
                                rotation: gantry_tau::math::Rot3::identity(),
                            },
                            iterations: 0,
                            residual: f64::INFINITY,
                        };
                        let opts = general::NewtonOptions::default();
                        match general::inverse(&unbounded(r)?, tcp, Some(&guess), &opts) {
                            Ok(g) => {
                                let ok = (0..3).all(|i| {
                                    let [lo, hi] = r.tracks()[i].stroke;
                                    (lo..=hi).contains(&g.q[i])
                                });
                                (name, Ok(Self::general_out(r, &g)), ok)
                            }
                            Err(e) => (name, Err(e.to_string()), false),
                        }
                    }
                };
                Ok(entry)
            })
            .collect()
    }

    /// Forward kinematics of the configured solution.
    pub fn forward(&self, q: &Vec3) -> Result<PoseOut> {
        Ok(match self {
            Self::Chain(m) => PoseOut {
                tcp: arr(&chain::forward(m, q)?),
                q: arr(q),
                plate_rotation_vector: None,
                plate_rotation: None,
                iterations: None,
            },
            Self::General(r) => {
                let s = general::forward(r, q, None, &general::NewtonOptions::default())?;
                Self::general_out(r, &s)
            }
        })
    }

    /// Both FK solutions (per-chain models only).
    pub fn forward_both(&self, q: &Vec3) -> Result<[Vec3; 2]> {
        match self {
            Self::Chain(m) => Ok(chain::forward_both(m, q)?),
            Self::General(r) => Ok(chain::forward_both(&ChainModel::nonparallel(r), q)?),
        }
    }

    /// J (TCP velocity per cart velocity), J⁻¹, the link-matrix conditioning and, for the
    /// general model, the condition number of the 6×6 closure matrix, at cart positions `q`.
    pub fn jacobians(&self, q: &Vec3) -> Result<JacobianOut> {
        match self {
            Self::Chain(m) => {
                let x = chain::forward(m, q)?;
                let j = chain_diff::jacobian(m, &x, q)?;
                let jinv = chain_diff::inverse_jacobian(m, &x, q)?;
                let c = conditioning::chain_conditioning(m, &x, q);
                Ok(JacobianOut {
                    tcp: arr(&x),
                    q: arr(q),
                    jacobian: rows(&j),
                    inverse_jacobian: rows(&jinv),
                    link_matrix_condition: c.link_matrix_condition,
                    link_track_angle_deg: c.link_track_angle_deg,
                    closure_condition: None,
                })
            }
            Self::General(r) => {
                let s = general::forward(r, q, None, &general::NewtonOptions::default())?;
                let j = general_diff::tcp_jacobian(r, q, &s.pose)?;
                let jinv = j
                    .try_inverse()
                    .ok_or(gantry_tau::KinematicsError::ParallelSingularity { rcond: 0.0 })?;
                let (c, c6) = conditioning::general_conditioning(r, q, &s.pose);
                Ok(JacobianOut {
                    tcp: arr(&s.pose.tcp(r)),
                    q: arr(q),
                    jacobian: rows(&j),
                    inverse_jacobian: rows(&jinv),
                    link_matrix_condition: c.link_matrix_condition,
                    link_track_angle_deg: c.link_track_angle_deg,
                    closure_condition: Some(c6),
                })
            }
        }
    }
}

/// The robot with strokes wide enough that IK of every branch can be reported.
fn unbounded(robot: &Robot) -> Result<Robot> {
    let mut p = robot.params().clone();
    for t in &mut p.tracks {
        t.stroke = [-1e6, 1e6];
    }
    Ok(Robot::new(p)?)
}

/// Output of `jacobian`.
#[derive(Debug, Serialize)]
pub struct JacobianOut {
    /// TCP, m.
    pub tcp: [f64; 3],
    /// Cart positions, m.
    pub q: [f64; 3],
    /// J = ∂x/∂q (eq. 14), rows.
    pub jacobian: [[f64; 3]; 3],
    /// J⁻¹ (eq. 12), rows.
    pub inverse_jacobian: [[f64; 3]; 3],
    /// Condition number of the normalised link matrix.
    pub link_matrix_condition: f64,
    /// Angle between each chain's link and its track, degrees.
    pub link_track_angle_deg: [f64; 3],
    /// Condition number of the general model's normalised 6×6 closure matrix.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closure_condition: Option<f64>,
}
