//! Inverse dynamics along a trajectory: `gantry-tau dynamics`.
//!
//! One state ([`DynamicsOptions`]: `q` with `qd` and `qdd` or `tau`, or `x` with `xd`, `xdd`)
//! gives [`Dynamics`] (`dynamics --json`); a trajectory's rows go through [`DynamicsBatch`]
//! (`dynamics --csv`: the CLI streams the file and writes each row's answer).

use serde::{Deserialize, Deserializer, Serialize};

use crate::dynamics::{DynamicsError, general, nonparallel, paper};
use crate::kinematics::{Workspace, chain, general as kin, general_diff};
use crate::math::Vec3;
use crate::robot::{Robot, TrackLayout};
use crate::{KinematicsError, Model, ModelError, ModelKind};

/// `parallel` (alias `paper`), `nonparallel` (alias `non-parallel`), `general`; another name
/// is serde's unknown variant (Python's `ValueError`).
pub(crate) fn model_kind<'de, D: Deserializer<'de>>(d: D) -> Result<ModelKind, D::Error> {
    let s = String::deserialize(d)?;
    s.parse().map_err(|_| {
        serde::de::Error::unknown_variant(
            &s,
            &[
                "parallel",
                "paper",
                "nonparallel",
                "non-parallel",
                "general",
            ],
        )
    })
}

/// The options of `gantry-tau dynamics` for one state (SI units; TCP in the world frame).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamicsOptions {
    /// Dynamic model: `parallel` (the paper's, eqs. (11)–(14)), `nonparallel` or `general`
    /// (default).
    #[serde(deserialize_with = "model_kind")]
    pub model: ModelKind,
    /// Cart positions, m.
    pub q: Option<[f64; 3]>,
    /// Cart velocities, m/s (default 0).
    pub qd: Option<[f64; 3]>,
    /// Cart accelerations, m/s² (default 0): gives the actuator forces.
    pub qdd: Option<[f64; 3]>,
    /// Actuator forces, N: gives the cart accelerations instead (needs `q`).
    pub tau: Option<[f64; 3]>,
    /// TCP position, m.
    pub x: Option<[f64; 3]>,
    /// TCP velocity, m/s (default 0).
    pub xd: Option<[f64; 3]>,
    /// TCP acceleration, m/s² (default 0).
    pub xdd: Option<[f64; 3]>,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            model: ModelKind::General,
            q: None,
            qd: None,
            qdd: None,
            tau: None,
            x: None,
            xd: None,
            xdd: None,
        }
    }
}

/// A `dynamics` request: the robot and the state.
#[derive(Debug, Clone)]
pub struct DynamicsRequest {
    /// The robot.
    pub robot: Robot,
    /// The model and the state.
    pub options: DynamicsOptions,
}

/// Why `dynamics` has no answer.
#[derive(Debug, thiserror::Error)]
pub enum DynamicsCommandError {
    /// Neither `q` nor `x`, or a missing column.
    #[error("{0}")]
    Invalid(String),
    /// The model could not be built.
    #[error("{0}")]
    Model(#[source] ModelError),
    /// The dynamics have no answer.
    #[error("{0}")]
    Dynamics(#[source] DynamicsError),
    /// The inverse kinematics have no answer.
    #[error("{0}")]
    Kinematics(#[source] KinematicsError),
}

/// One state and its answer (`dynamics --json`): what was given and what was computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dynamics {
    /// The robot's name.
    pub robot: String,
    /// The dynamic model.
    pub model: ModelKind,
    /// TCP position, m.
    #[serde(rename = "x_m", skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 3]>,
    /// TCP velocity, m/s.
    #[serde(rename = "xd_m_s", skip_serializing_if = "Option::is_none")]
    pub xd: Option<[f64; 3]>,
    /// TCP acceleration, m/s².
    #[serde(rename = "xdd_m_s2", skip_serializing_if = "Option::is_none")]
    pub xdd: Option<[f64; 3]>,
    /// Cart positions, m.
    #[serde(rename = "q_m")]
    pub q: [f64; 3],
    /// Cart velocities, m/s.
    #[serde(rename = "qd_m_s", skip_serializing_if = "Option::is_none")]
    pub qd: Option<[f64; 3]>,
    /// Cart accelerations, m/s².
    #[serde(rename = "qdd_m_s2", skip_serializing_if = "Option::is_none")]
    pub qdd: Option<[f64; 3]>,
    /// Actuator forces, N.
    #[serde(rename = "tau_n", skip_serializing_if = "Option::is_none")]
    pub tau: Option<[f64; 3]>,
    /// Whether the answer is the accelerations (forward dynamics) rather than the forces.
    #[serde(skip)]
    pub forward: bool,
}

/// (q, τ) for TCP motion `x`, `xd`, `xdd` (world frame; m, m/s, m/s²); `ws` warm-starts the
/// general model's IK along a trajectory.
///
/// # Errors
/// The kinematics' or the dynamics' error.
pub fn tau_tcp(
    model: &Model,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
    ws: &mut Workspace,
) -> Result<(Vec3, Vec3), DynamicsCommandError> {
    use DynamicsCommandError as E;
    Ok(match model {
        Model::Chain(m) if m.layout() == TrackLayout::Parallel => (
            chain::inverse(m, x).map_err(E::Kinematics)?,
            paper::inverse_tcp(m, x, xd, xdd).map_err(E::Dynamics)?,
        ),
        Model::Chain(m) => (
            chain::inverse(m, x).map_err(E::Kinematics)?,
            nonparallel::inverse_tcp(m, x, xd, xdd).map_err(E::Dynamics)?,
        ),
        Model::General(r) => {
            let s = kin::inverse(r, x, ws).map_err(E::Kinematics)?;
            let (qd, qdd) = general_diff::joint_motion(r, &s, xd, xdd).map_err(E::Kinematics)?;
            let motion = s.motion(r, &qd).map_err(E::Kinematics)?;
            (
                *s.q(),
                general::inverse(r, &motion, &qdd).map_err(E::Dynamics)?,
            )
        }
    })
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Runs `gantry-tau dynamics` for one state.
///
/// # Errors
/// [`DynamicsCommandError`]: no state (`Invalid`), the model, the kinematics or the dynamics.
pub fn dynamics(request: &DynamicsRequest) -> Result<Dynamics, DynamicsCommandError> {
    use DynamicsCommandError as E;
    let o = &request.options;
    let model = Model::new(&request.robot, o.model).map_err(E::Model)?;
    let zero = |v: Option<[f64; 3]>| Vec3::from(v.unwrap_or_default());
    let mut out = Dynamics {
        robot: request.robot.params().name.clone(),
        model: o.model,
        x: None,
        xd: None,
        xdd: None,
        q: [0.0; 3],
        qd: None,
        qdd: None,
        tau: None,
        forward: false,
    };
    if let Some(q) = o.q {
        let (qv, qd) = (Vec3::from(q), zero(o.qd));
        out.q = q;
        out.qd = Some(arr(&qd));
        if let Some(tau) = o.tau {
            let qdd = model
                .forward_dynamics(&qv, &qd, &tau.into())
                .map_err(E::Dynamics)?;
            out.tau = Some(tau);
            out.qdd = Some(arr(&qdd));
            out.forward = true;
        } else {
            let qdd = zero(o.qdd);
            let tau = model
                .inverse_dynamics(&qv, &qd, &qdd)
                .map_err(E::Dynamics)?;
            out.qdd = Some(arr(&qdd));
            out.tau = Some(arr(&tau));
        }
    } else if let Some(x) = o.x {
        let (xd, xdd) = (zero(o.xd), zero(o.xdd));
        let (q, tau) = tau_tcp(&model, &x.into(), &xd, &xdd, &mut Workspace::default())?;
        out.x = Some(x);
        out.xd = Some(arr(&xd));
        out.xdd = Some(arr(&xdd));
        out.q = arr(&q);
        out.tau = Some(arr(&tau));
    } else {
        return Err(E::Invalid(
            "give --q Q1,Q2,Q3 [--qd ..] [--qdd .. | --tau ..], --x X,Y,Z [--xd ..] [--xdd ..], or --csv FILE".into(),
        ));
    }
    Ok(out)
}

/// The trajectory rows of `dynamics --csv`: columns `t,x,y,z,xd,yd,zd,xdd,ydd,zdd` (TCP) or
/// `t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3` (carts); each row's answer is
/// `t,q1,q2,q3,tau1,tau2,tau3,status`.
#[derive(Debug)]
pub struct DynamicsBatch {
    model: Model,
    tcp: bool,
    t: usize,
    cols: [usize; 9],
    ws: Workspace,
}

/// The output header of [`DynamicsBatch`].
pub const BATCH_COLUMNS: [&str; 8] = ["t", "q1", "q2", "q3", "tau1", "tau2", "tau3", "status"];

const TCP_COLUMNS: [&str; 9] = ["x", "y", "z", "xd", "yd", "zd", "xdd", "ydd", "zdd"];
const JOINT_COLUMNS: [&str; 9] = [
    "q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3",
];

/// One row's answer: `t`, `q` (the input's for cart rows; `None` for a failed TCP row) and the
/// actuator forces or why there are none.
#[derive(Debug)]
pub struct BatchRow {
    /// Time, s.
    pub t: f64,
    /// Cart positions, m.
    pub q: Option<Vec3>,
    /// Actuator forces (N), or the error.
    pub answer: Result<Vec3, DynamicsCommandError>,
}

impl DynamicsBatch {
    /// The batch for the input's column names `header`; `name` (the file's) starts the
    /// message of a header without `x` or `q1`.
    ///
    /// # Errors
    /// [`DynamicsCommandError::Invalid`]: a missing column; the model's error.
    pub fn new(
        robot: &Robot,
        model: ModelKind,
        header: &[String],
        name: &str,
    ) -> Result<Self, DynamicsCommandError> {
        let model = Model::new(robot, model).map_err(DynamicsCommandError::Model)?;
        let has = |c: &str| header.iter().any(|h| h == c);
        let tcp = has("x");
        if !tcp && !has("q1") {
            return Err(DynamicsCommandError::Invalid(format!(
                "{name}: needs columns t,{} or t,{}",
                TCP_COLUMNS.join(","),
                JOINT_COLUMNS.join(",")
            )));
        }
        let column = |n: &str| {
            header.iter().position(|h| h == n).ok_or_else(|| {
                DynamicsCommandError::Invalid(format!(
                    "missing column `{n}` (have: {})",
                    header.join(",")
                ))
            })
        };
        let t = column("t")?;
        let mut cols = [0; 9];
        for (c, n) in cols
            .iter_mut()
            .zip(if tcp { TCP_COLUMNS } else { JOINT_COLUMNS })
        {
            *c = column(n)?;
        }
        Ok(Self {
            model,
            tcp,
            t,
            cols,
            ws: Workspace::default(),
        })
    }

    /// The answer for one input row (its values in the input's column order).
    pub fn row(&mut self, row: &[f64]) -> BatchRow {
        let c = &self.cols;
        let v = |k: usize| Vec3::new(row[c[3 * k]], row[c[3 * k + 1]], row[c[3 * k + 2]]);
        let (p, pd, pdd) = (v(0), v(1), v(2));
        let t = row[self.t];
        let answer = if self.tcp {
            tau_tcp(&self.model, &p, &pd, &pdd, &mut self.ws)
        } else {
            self.model
                .inverse_dynamics(&p, &pd, &pdd)
                .map(|tau| (p, tau))
                .map_err(DynamicsCommandError::Dynamics)
        };
        match answer {
            Ok((q, tau)) => BatchRow {
                t,
                q: Some(q),
                answer: Ok(tau),
            },
            // Cart rows keep their own positions (inputs, as `ik` keeps its TCP).
            Err(e) => BatchRow {
                t,
                q: (!self.tcp).then_some(p),
                answer: Err(e),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::samples;

    #[test]
    fn one_state_both_ways() {
        let robot = samples::sec2d_test();
        let q = [1.0, 0.8, 0.9];
        let inv = dynamics(&DynamicsRequest {
            robot: robot.clone(),
            options: DynamicsOptions {
                q: Some(q),
                ..DynamicsOptions::default()
            },
        })
        .unwrap();
        let tau = inv.tau.unwrap();
        let fwd = dynamics(&DynamicsRequest {
            robot,
            options: DynamicsOptions {
                q: Some(q),
                tau: Some(tau),
                ..DynamicsOptions::default()
            },
        })
        .unwrap();
        assert!(fwd.forward && fwd.qdd.unwrap().iter().all(|a| a.abs() < 1e-6));
        let json = serde_json::to_value(&inv).unwrap();
        assert!(json.get("x_m").is_none() && json["tau_n"].is_array());
    }
}
