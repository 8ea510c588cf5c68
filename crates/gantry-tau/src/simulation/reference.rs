//! Reference generation: the cart references $q_{ref}$, $\dot q_{ref}$, $\ddot q_{ref}$ for a TCP
//! trajectory by the inverse kinematics of a chosen model [Dressler2007, Sec. III-B, Fig. 6],
//! checked sample by sample against reachability, strokes and singularities.

use super::error::{SampleFault, SimulationError};
use super::trajectory::TrajectorySample;
use crate::kinematics::conditioning::{
    chain_certainly_within, chain_conditioning, general_certainly_within, general_conditioning,
};
use crate::kinematics::general::PlatePose;
use crate::kinematics::{Workspace, chain, chain_diff, general, general_diff};
use crate::math::Vec3;
use crate::model::Model;
use crate::robot::{ChainModel, Robot};

/// The kinematic model the controller uses to turn TCP references into cart references: a
/// per-chain model (parallel, eqs. (1)–(2), or non-parallel tracks, eq. (3): closed-form IK,
/// $\dot q = J^{-1}\dot x$ (eq. (12)), $\ddot q$ from eq. (13)) or the general model
/// (Sec. II-D: Newton IK warm-started from the previous sample, velocity and acceleration from
/// its closure system).
pub type ReferenceModel = Model;

/// The cart reference at one control sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReference {
    /// Time, s.
    pub t: f64,
    /// $q_{ref}$, m.
    pub q: Vec3,
    /// $\dot q_{ref}$, m/s.
    pub qd: Vec3,
    /// $\ddot q_{ref}$, m/s².
    pub qdd: Vec3,
    /// The plate pose of the reference model at this sample (`None` for the per-chain models,
    /// whose plate orientation is constant).
    pub pose: Option<PlatePose>,
}

/// Limits of the trajectory check.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckOptions {
    /// Minimum distance of every cart reference from the ends of its stroke, m. Default 0.01.
    pub stroke_margin: f64,
    /// Maximum 2-norm condition number of the normalised link matrix (rows $\Delta_i/|\Delta_i|$);
    /// larger means close to a parallel singularity. Default 100 (the well-conditioned
    /// workspace box X∈[0,1.5], Y∈[2.0,2.6], Z∈[−1.0,−0.4] m of the `ideal` robot has 2.5–4.2).
    pub max_condition: f64,
    /// Minimum distance of every link-track angle from 90° (serial singularity), degrees.
    /// Default 5.
    pub serial_margin_deg: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            stroke_margin: 0.01,
            max_condition: 100.0,
            serial_margin_deg: 5.0,
        }
    }
}

fn check_conditioning(
    cond: &crate::kinematics::conditioning::Conditioning,
    options: &CheckOptions,
) -> Result<(), SampleFault> {
    if !(cond.link_matrix_condition <= options.max_condition) {
        return Err(SampleFault::IllConditioned {
            condition: cond.link_matrix_condition,
            limit: options.max_condition,
        });
    }
    for (i, &a) in cond.link_track_angle_deg.iter().enumerate() {
        if !((a - 90.0).abs() >= options.serial_margin_deg) {
            return Err(SampleFault::NearSerialSingularity {
                chain: i + 1,
                angle_deg: a,
                margin_deg: options.serial_margin_deg,
            });
        }
    }
    Ok(())
}

fn check_margin(q: &Vec3, strokes: [[f64; 2]; 3], margin: f64) -> Result<(), SampleFault> {
    for i in 0..3 {
        let [min, max] = strokes[i];
        if !(q[i] >= min + margin && q[i] <= max - margin) {
            return Err(SampleFault::StrokeMargin {
                cart: i + 1,
                q: q[i],
                margin,
                min,
                max,
            });
        }
    }
    Ok(())
}

fn finite_sample(s: &TrajectorySample) -> Result<(), SampleFault> {
    let ok = s.t.is_finite()
        && [s.x, s.xd, s.xdd]
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite()));
    if ok {
        Ok(())
    } else {
        Err(SampleFault::NonFinite)
    }
}

/// Cart reference of a per-chain model for one TCP sample:
/// $q = \mathrm{IK}(x)$ (eqs. (1)–(3)), $\dot q = J^{-1}\dot x$ (eq. (12)),
/// $\ddot q = B^{-1}(A\ddot x + |\dot\Delta_i|^2)$ (eq. (13)).
///
/// # Errors
/// The fault of this sample.
pub fn chain_reference(
    model: &ChainModel,
    sample: &TrajectorySample,
    options: &CheckOptions,
) -> Result<JointReference, SampleFault> {
    finite_sample(sample)?;
    let q = chain::inverse(model, &sample.x)?;
    check_margin(
        &q,
        std::array::from_fn(|i| model.chains()[i].stroke),
        options.stroke_margin,
    )?;
    if !chain_certainly_within(
        model,
        &sample.x,
        &q,
        options.max_condition,
        options.serial_margin_deg,
    ) {
        check_conditioning(&chain_conditioning(model, &sample.x, &q)?, options)?;
    }
    let (qd, qdd) = chain_diff::joint_motion(model, &sample.x, &q, &sample.xd, &sample.xdd)?;
    Ok(JointReference {
        t: sample.t,
        q,
        qd,
        qdd,
        pose: None,
    })
}

/// Cart reference of the general model for one TCP sample: Newton IK (warm-started from the
/// workspace, which then holds this sample's solution), then $\dot q = J_{TCP}^{-1}\dot p$,
/// $\ddot q = J_{TCP}^{-1}(\ddot p - \ddot p|_{\ddot q = 0})$.
///
/// # Errors
/// The fault of this sample.
pub fn general_reference(
    robot: &Robot,
    sample: &TrajectorySample,
    workspace: &mut Workspace,
    options: &CheckOptions,
) -> Result<JointReference, SampleFault> {
    finite_sample(sample)?;
    let state = general::inverse(robot, &sample.x, workspace)?;
    check_margin(state.q(), robot.strokes(), options.stroke_margin)?;
    if !general_certainly_within(
        robot,
        &state,
        options.max_condition,
        options.serial_margin_deg,
    ) {
        check_conditioning(&general_conditioning(robot, &state)?.0, options)?;
    }
    let (qd, qdd) = general_diff::joint_motion(robot, &state, &sample.xd, &sample.xdd)?;
    Ok(JointReference {
        t: sample.t,
        q: *state.q(),
        qd,
        qdd,
        pose: Some(*state.pose()),
    })
}

/// Cart references for every sample of a TCP trajectory, checked sample by sample.
///
/// # Errors
/// [`SimulationError::Trajectory`] naming the first bad sample (index, time, reason).
pub fn generate(
    model: &ReferenceModel,
    samples: &[TrajectorySample],
    options: &CheckOptions,
) -> Result<Vec<JointReference>, SimulationError> {
    let mut out = Vec::with_capacity(samples.len());
    let mut workspace = Workspace::default();
    for (index, s) in samples.iter().enumerate() {
        let r = match model {
            Model::Chain(m) => chain_reference(m, s, options),
            Model::General(robot) => general_reference(robot, s, &mut workspace, options),
        };
        out.push(r.map_err(|reason| SimulationError::Trajectory {
            index,
            time: s.t,
            reason,
        })?);
    }
    Ok(out)
}
