//! `gantry-tau jacobian`: J, J⁻¹ and the conditioning at a pose, on the model selected with
//! `--model` ([`crate::Model`]).
//!
//! Every position is in the robot frame, m.

use serde::{Deserialize, Serialize};

use super::failure::{Failure, OrFail};
use super::kinematics::{arr, inverse, model_kind, rows};
use crate::kinematics::{Workspace, chain, chain_diff, conditioning, general, general_diff};
use crate::math::{Mat3, Vec3};
use crate::robot::Robot;
use crate::{KinematicsError, Model, ModelKind};

/// Options of `jacobian`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JacobianOptions {
    /// Kinematic model (default `nonparallel`).
    #[serde(deserialize_with = "model_kind")]
    pub model: ModelKind,
}

impl Default for JacobianOptions {
    fn default() -> Self {
        Self {
            model: ModelKind::Nonparallel,
        }
    }
}

/// Where `jacobian` is evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JacobianAt {
    /// Cart positions, m.
    Q(Vec3),
    /// A TCP position, m; the configured IK branch gives the cart positions.
    Tcp(Vec3),
}

/// `jacobian`: the robot, the pose and the options.
#[derive(Debug, Clone)]
pub struct JacobianRequest {
    /// The robot.
    pub robot: Robot,
    /// The pose.
    pub at: JacobianAt,
    /// Options.
    pub options: JacobianOptions,
}

/// The result of `jacobian`.
#[derive(Debug, Clone, Serialize)]
pub struct Jacobian {
    /// TCP, m.
    #[serde(rename = "tcp_m")]
    pub tcp: [f64; 3],
    /// Cart positions, m.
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
    /// The model.
    pub model: ModelKind,
    /// The robot's name.
    pub robot: String,
}

/// `jacobian`: J (TCP velocity per cart velocity), J⁻¹, the link-matrix conditioning and, for
/// the general model, the condition number of the 6×6 closure matrix.
///
/// # Errors
/// The model cannot be built, or the kinematic failure (a singular J is
/// [`KinematicsError::ParallelSingularity`]).
pub fn jacobian(request: &JacobianRequest) -> Result<Jacobian, Failure> {
    let model = Model::new(&request.robot, request.options.model).or_fail()?;
    let q = match request.at {
        JacobianAt::Q(q) => q,
        JacobianAt::Tcp(tcp) => Vec3::from(inverse(&model, &tcp).or_fail()?.q),
    };
    let (tcp, j, jinv, c, c6) = jacobians(&model, &q).or_fail()?;
    Ok(Jacobian {
        tcp: arr(&tcp),
        q: arr(&q),
        jacobian: rows(&j),
        inverse_jacobian: rows(&jinv),
        link_matrix_condition: c.link_matrix_condition,
        link_track_angle_deg: c.link_track_angle_deg,
        closure_condition: c6,
        model: request.options.model,
        robot: request.robot.params().name.clone(),
    })
}

type Jacobians = (Vec3, Mat3, Mat3, conditioning::Conditioning, Option<f64>);

fn jacobians(model: &Model, q: &Vec3) -> Result<Jacobians, KinematicsError> {
    match model {
        Model::Chain(m) => {
            let x = chain::forward(m, q)?;
            let j = chain_diff::jacobian(m, &x, q)?;
            let jinv = chain_diff::inverse_jacobian(m, &x, q)?;
            let c = conditioning::chain_conditioning(m, &x, q)?;
            Ok((x, j, jinv, c, None))
        }
        Model::General(r) => {
            let s = general::forward(r, q, &mut Workspace::default())?;
            let j = general_diff::tcp_jacobian(r, &s)?;
            let jinv = j
                .try_inverse()
                .ok_or(KinematicsError::ParallelSingularity { rcond: 0.0 })?;
            let (c, c6) = conditioning::general_conditioning(r, &s)?;
            Ok((s.tcp(r), j, jinv, c, Some(c6)))
        }
    }
}
