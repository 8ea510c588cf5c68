//! The kinematic queries of `ik`, `fk` and `jacobian` on the model selected with `--model`
//! ([`gantry_tau::Model`]), as printed.

use anyhow::Result;
use gantry_tau::Model;
use gantry_tau::kinematics::{
    GeneralState, Workspace, chain, chain_diff, conditioning, general, general_diff,
};
use gantry_tau::math::{Mat3, Vec3};
use gantry_tau::robot::{ChainModel, Robot};
use serde::Serialize;

/// One IK branch: its name, the solution or why there is none, and whether it is in stroke.
pub type BranchOut = (String, Result<PoseOut, String>, bool);

/// The solution of one IK or FK query, as printed.
#[derive(Debug, Serialize)]
pub struct PoseOut {
    /// TCP position, m (JSON `tcp_m`).
    #[serde(rename = "tcp_m")]
    pub tcp: [f64; 3],
    /// Cart positions, m (JSON `q_m`).
    #[serde(rename = "q_m")]
    pub q: [f64; 3],
    /// Plate orientation as a rotation vector (rad), general model only (JSON
    /// `plate_rotation_vector_rad`).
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

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rows of a 3×3 matrix.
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

/// Inverse kinematics of the configured branch.
pub fn inverse(model: &Model, tcp: &Vec3) -> Result<PoseOut> {
    Ok(match model {
        Model::Chain(m) => chain_out(tcp, &chain::inverse(m, tcp)?),
        Model::General(r) => general_out(r, &general::inverse(r, tcp, &mut Workspace::default())?),
    })
}

/// `ahead,behind,ahead`.
fn branch_name(branch: &[gantry_tau::robot::IkBranch; 3]) -> String {
    branch.map(|b| b.name()).join(",")
}

/// All eight IK branches: (branch name, solution or the reason there is none, in stroke). The
/// general model solves each branch with [`general::inverse_branch`] (strokes lifted, so that
/// out-of-stroke solutions are reported as such).
pub fn inverse_all(model: &Model, tcp: &Vec3) -> Result<Vec<BranchOut>> {
    match model {
        Model::Chain(m) => Ok(chain::inverse_all(m, tcp)?
            .iter()
            .map(|s| {
                (
                    branch_name(&s.branch),
                    Ok(chain_out(tcp, &s.q)),
                    s.within_stroke,
                )
            })
            .collect()),
        Model::General(r) => {
            let free = unbounded(r)?;
            let mut ws = Workspace::default();
            Ok(chain::inverse_all(&ChainModel::nonparallel(r), tcp)?
                .iter()
                .map(|s| {
                    let name = branch_name(&s.branch);
                    match general::inverse_branch(&free, tcp, s.branch, &mut ws) {
                        Ok(g) => {
                            let ok = (0..3).all(|i| {
                                let [lo, hi] = r.tracks()[i].stroke;
                                (lo..=hi).contains(&g.q()[i])
                            });
                            (name, Ok(general_out(r, &g)), ok)
                        }
                        Err(e) => (name, Err(e.to_string()), false),
                    }
                })
                .collect())
        }
    }
}

/// Forward kinematics of the configured solution.
pub fn forward(model: &Model, q: &Vec3) -> Result<PoseOut> {
    Ok(match model {
        Model::Chain(m) => chain_out(&chain::forward(m, q)?, q),
        Model::General(r) => general_out(r, &general::forward(r, q, &mut Workspace::default())?),
    })
}

/// Both FK solutions (of the non-parallel chain model for the general model).
pub fn forward_both(model: &Model, q: &Vec3) -> Result<[Vec3; 2]> {
    match model {
        Model::Chain(m) => Ok(chain::forward_both(m, q)?),
        Model::General(r) => Ok(chain::forward_both(&ChainModel::nonparallel(r), q)?),
    }
}

/// J (TCP velocity per cart velocity), J⁻¹, the link-matrix conditioning and, for the
/// general model, the condition number of the 6×6 closure matrix, at cart positions `q`.
pub fn jacobians(model: &Model, q: &Vec3) -> Result<JacobianOut> {
    match model {
        Model::Chain(m) => {
            let x = chain::forward(m, q)?;
            let j = chain_diff::jacobian(m, &x, q)?;
            let jinv = chain_diff::inverse_jacobian(m, &x, q)?;
            let c = conditioning::chain_conditioning(m, &x, q)?;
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
        Model::General(r) => {
            let s = general::forward(r, q, &mut Workspace::default())?;
            let j = general_diff::tcp_jacobian(r, &s)?;
            let jinv = j
                .try_inverse()
                .ok_or(gantry_tau::KinematicsError::ParallelSingularity { rcond: 0.0 })?;
            let (c, c6) = conditioning::general_conditioning(r, &s)?;
            Ok(JacobianOut {
                tcp: arr(&s.tcp(r)),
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
    /// TCP, m (JSON `tcp_m`).
    #[serde(rename = "tcp_m")]
    pub tcp: [f64; 3],
    /// Cart positions, m (JSON `q_m`).
    #[serde(rename = "q_m")]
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
