//! The user-editable robot description (TOML, serde). SI units.
//!
//! A [`RobotParams`] is what a user writes; [`crate::robot::Robot::new`] validates it into an
//! immutable model. The file format is documented field by field below and in
//! `docs/robot-file.md`.

use serde::{Deserialize, Serialize};

pub use super::track_map::TrackMapParams;
pub use crate::branch::{FkSolution, IkBranch};

/// A general Gantry-Tau robot as written in a robot file [Dressler2007, Sec. II-D].
///
/// World frame: the frame the tracks and measurements are expressed in (z up, gravity along
/// `gravity`). Plate frame: fixed to the end-effector plate; its pose is
/// $(x, R)$ with $x$ the plate-frame origin in world coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotParams {
    /// A short name, e.g. `lth-prototype`.
    pub name: String,
    /// Free text: where the numbers come from and which assumptions were made.
    #[serde(default)]
    pub description: String,
    /// Gravity acceleration in the world frame, m s⁻². Default `[0, 0, -9.81]`.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Exactly three tracks; track `i` carries link cluster `i + 1` (the links whose `chain` is
    /// `i + 1`).
    pub tracks: Vec<TrackParams>,
    /// Exactly six links, at least one per chain, that constrain the plate: 3-2-1 (one on chain 1,
    /// two on chain 2, three on chain 3) for the Gantry-Tau, 2-2-2 for the linear delta, or any
    /// other assignment (see [`crate::robot::check_layout`]).
    pub links: Vec<LinkParams>,
    /// The end-effector plate.
    pub plate: PlateParams,
    /// Which solution of the kinematics the robot is assembled in.
    #[serde(default)]
    pub assembly: AssemblyParams,
    /// Optional cart friction and force offsets (`[friction]`), e.g. identified by
    /// `gantry-tau identify`; absent means none. Used by the feedforward of a controller that
    /// believes in this robot, never by the geometry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionParams>,
}

/// Cart friction of a robot file: the force the drive of cart $i$ must add to move it at
/// $\dot q_i$, $f_i = b_i\dot q_i + F_{c,i}\tanh(\dot q_i/v_s) + f_{0,i}$ (N), per track.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// Viscous coefficients $b_i$, N s m⁻¹, each ≥ 0.
    pub viscous: [f64; 3],
    /// Coulomb levels $F_{c,i}$, N, each ≥ 0.
    pub coulomb: [f64; 3],
    /// Constant force offsets $f_{0,i}$, N (any sign). Default zero.
    #[serde(default)]
    pub offset: [f64; 3],
    /// Smoothing velocity $v_s$ of the Coulomb sign, m s⁻¹, > 0. Default `1e-3`.
    #[serde(default = "default_smoothing_velocity")]
    pub smoothing_velocity: f64,
}

fn default_smoothing_velocity() -> f64 {
    1e-3
}

/// One linear track with its cart: cart reference point $p_i(q_i) = o_i + s_i u_i q_i$
/// [Dressler2007, eq. (3)] with $c_i = s_i u_i$.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackParams {
    /// $o_i$: the cart reference point at $q_i = 0$, world frame, m.
    pub origin: [f64; 3],
    /// $\tilde u_i$, the track direction: direction of positive travel, world frame, any
    /// non-zero length (only its direction is used; each component at most
    /// [`super::MAX_COORDINATE`] in magnitude); normalised to the unit track direction
    /// $u_i = \tilde u_i/|\tilde u_i|$ when the model is built.
    pub direction: [f64; 3],
    /// $s_i$: metres travelled per unit of the articular coordinate (encoder scale), default 1;
    /// in [[`super::MIN_TRACK_SCALE`], [`super::MAX_TRACK_SCALE`]].
    #[serde(default = "one")]
    pub scale: f64,
    /// Stroke limits `[min, max]` of the articular coordinate $q_i$, m.
    pub stroke: [f64; 2],
    /// Cart mass $m_{c,i}$ (including the cart-side joints), kg.
    pub cart_mass: f64,
    /// Optional error map of the track (`[tracks.error_map]`): positioning and straightness
    /// errors as functions of $q_i$ (see [`TrackMapParams`]), e.g. from
    /// `gantry-tau calibrate --model general --track-maps`. Absent means a straight track.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_map: Option<TrackMapParams>,
}

/// One link with a spherical joint at each end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    /// The chain (= link cluster = track) this link belongs to: 1, 2 or 3 as in the paper (the
    /// layout is free; see [`RobotParams::links`]).
    pub chain: usize,
    /// $e_k$: cart-side joint centre relative to the cart reference point, world frame, m.
    /// (Carts translate without rotating, so this offset is constant.)
    pub cart_joint: [f64; 3],
    /// $b_k$: plate-side joint centre in the plate frame, m.
    pub plate_joint: [f64; 3],
    /// $L_k$: distance between the two joint centres, m.
    pub length: f64,
    /// Link mass, kg, modelled as a point mass at the link midpoint.
    pub mass: f64,
}

/// The end-effector plate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateParams {
    /// Plate mass $m_p$ (including the plate-side joints and the tool), kg.
    pub mass: f64,
    /// Centre of mass in the plate frame, m. Default: the plate-frame origin.
    #[serde(default)]
    pub com: [f64; 3],
    /// Optional inertia tensor about the centre of mass, plate frame, kg m² (rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[[f64; 3]; 3]>,
    /// Tool centre point in the plate frame, m.
    #[serde(default)]
    pub tcp: [f64; 3],
}

/// Which solution of the inverse and forward kinematics the robot is assembled in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssemblyParams {
    /// Per chain: is the plate ahead of its cart along the track (`ahead`, $c_i\cdot\Delta_i>0$) or
    /// behind (`behind`)? Selects one of the two roots of each chain's inverse kinematics.
    #[serde(default = "default_branches")]
    pub ik_branch: [IkBranch; 3],
    /// Selects one of the two forward-kinematics solutions: the sign of
    /// $\det[\Delta_1; \Delta_2; \Delta_3]$ (the plate's side of the plane through the carts).
    #[serde(default)]
    pub fk_solution: FkSolution,
}

impl Default for AssemblyParams {
    fn default() -> Self {
        Self {
            ik_branch: default_branches(),
            fk_solution: FkSolution::default(),
        }
    }
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}
fn one() -> f64 {
    1.0
}
fn default_branches() -> [IkBranch; 3] {
    [IkBranch::Ahead; 3]
}
