//! The parameter vector $\theta$ of the general model's geometric calibration and the prior
//! standard deviations that scale it.
//!
//! $\theta$ has [`NUM_PARAMS`] = 69 entries, in this order:
//! - per link $k = 1..6$ (7 each, from index `7(k-1)`): $L_k$, $e_k$ (cart-side joint, world
//!   frame, 3), $b_k$ (plate-side joint, plate frame, 3), m;
//! - per track $t = 1..3$ (7 each, from index [`TRACK_BASE`] `+ 7(t-1)`): the origin $o_t$
//!   (world frame, 3, m), the direction's yaw $\psi_t$ and elevation $\varepsilon_t$ (rad,
//!   $u_t = (\cos\varepsilon\cos\psi, \cos\varepsilon\sin\psi, \sin\varepsilon)$, as
//!   [`super::report::yaw_elevation_deg`], for a track within 30° of vertical in a turned frame:
//!   [`DirectionBasis`]), the scale $s_t$ and the encoder zero $z_t$ (m of
//!   the articular coordinate: the cart is at $o_t + s_t u_t (q_t + z_t)$);
//! - the tracker frame (from index [`FRAME_BASE`]): translation $t_f$ (3, m) and rotation vector
//!   $\phi$ (3, rad), $R_f = \exp(S(\phi))$, so that a robot-frame point $x$ is measured at
//!   $R_f x + t_f$ ([`TrackerFrame`]).
//!
//! A robot file has no encoder zero: [`GeneralParams::to_robot`] folds it into the track origin
//! ($o_t + c_t z_t$), which is exact because the two enter the kinematics only as that sum.

use serde::{Deserialize, Serialize};

use super::frame::TrackerFrame;
use crate::error::ModelError;
use crate::math::{Vec3, exp_so3, log_so3};
use crate::robot::{Robot, RobotParams};

/// Number of parameters of the general model's calibration.
pub const NUM_PARAMS: usize = 69;
/// Parameters per link ($L$, $e$, $b$).
pub const PER_LINK: usize = 7;
/// Parameters per track (origin, yaw, elevation, scale, encoder zero).
pub const PER_TRACK: usize = 7;
/// Index of the first track parameter.
pub const TRACK_BASE: usize = 6 * PER_LINK;
/// Index of the first tracker-frame parameter.
pub const FRAME_BASE: usize = TRACK_BASE + 3 * PER_TRACK;

/// The kind of a parameter, for its prior σ and its description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamGroup {
    /// A link length $L_k$, m.
    Length,
    /// A component of a cart-side joint $e_k$, m.
    CartJoint,
    /// A component of a plate-side joint $b_k$, m.
    PlateJoint,
    /// A component of a track origin $o_t$, m.
    TrackOrigin,
    /// A track direction angle (yaw or elevation), rad.
    TrackAngle,
    /// A track scale $s_t$ (dimensionless).
    TrackScale,
    /// An encoder zero $z_t$, m.
    EncoderZero,
    /// A component of the tracker translation $t_f$, m.
    FrameTranslation,
    /// A component of the tracker rotation vector $\phi$, rad.
    FrameRotation,
}

/// Prior standard deviations (tolerances) of the parameter groups: they scale the
/// identification Jacobian's columns and weight the prior of the fit. Serde, so they can come
/// from a TOML file; every field has a default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PriorSigmas {
    /// Link lengths, m. Default 1 mm.
    pub length_m: f64,
    /// Cart-side joints, per component, m. Default 1 mm.
    pub cart_joint_m: f64,
    /// Plate-side joints, per component, m. Default 1 mm.
    pub plate_joint_m: f64,
    /// Track origins, per component, m. Default 1 mm.
    pub track_origin_m: f64,
    /// Track direction angles, rad. Default 0.1° (1.745e-3 rad).
    pub track_angle_rad: f64,
    /// Track scales. Default 1e-3.
    pub track_scale: f64,
    /// Encoder zeros, m. Default 1 mm.
    pub encoder_zero_m: f64,
    /// Tracker translation, per component, m. Default 1 mm.
    pub frame_translation_m: f64,
    /// Tracker rotation, per component, rad. Default 0.1°.
    pub frame_rotation_rad: f64,
}

impl Default for PriorSigmas {
    fn default() -> Self {
        let deg = 0.1_f64.to_radians();
        Self {
            length_m: 1e-3,
            cart_joint_m: 1e-3,
            plate_joint_m: 1e-3,
            track_origin_m: 1e-3,
            track_angle_rad: deg,
            track_scale: 1e-3,
            encoder_zero_m: 1e-3,
            frame_translation_m: 1e-3,
            frame_rotation_rad: deg,
        }
    }
}

/// Range of every prior σ of [`PriorSigmas`] (m, rad or 1, as the field).
pub const PRIOR_SIGMA_RANGE: std::ops::RangeInclusive<f64> = 1e-9..=1e3;

impl PriorSigmas {
    /// The σ of a group.
    #[must_use]
    pub fn of(&self, group: ParamGroup) -> f64 {
        match group {
            ParamGroup::Length => self.length_m,
            ParamGroup::CartJoint => self.cart_joint_m,
            ParamGroup::PlateJoint => self.plate_joint_m,
            ParamGroup::TrackOrigin => self.track_origin_m,
            ParamGroup::TrackAngle => self.track_angle_rad,
            ParamGroup::TrackScale => self.track_scale,
            ParamGroup::EncoderZero => self.encoder_zero_m,
            ParamGroup::FrameTranslation => self.frame_translation_m,
            ParamGroup::FrameRotation => self.frame_rotation_rad,
        }
    }

    /// The σ of every parameter, in parameter order ([`NUM_PARAMS`]).
    #[must_use]
    pub fn per_param(&self) -> Vec<f64> {
        (0..NUM_PARAMS).map(|j| self.of(group(j))).collect()
    }

    /// Checks that every σ is in [`PRIOR_SIGMA_RANGE`] ($10^{-9}$ to $10^3$, in the field's
    /// unit): a σ that is 0, subnormal or so small that its square underflows would scale its
    /// column of the identification Jacobian to nothing and weigh its prior row infinitely.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let fields = [
            ("length_m", self.length_m),
            ("cart_joint_m", self.cart_joint_m),
            ("plate_joint_m", self.plate_joint_m),
            ("track_origin_m", self.track_origin_m),
            ("track_angle_rad", self.track_angle_rad),
            ("track_scale", self.track_scale),
            ("encoder_zero_m", self.encoder_zero_m),
            ("frame_translation_m", self.frame_translation_m),
            ("frame_rotation_rad", self.frame_rotation_rad),
        ];
        for (name, v) in fields {
            if !PRIOR_SIGMA_RANGE.contains(&v) {
                return Err(ModelError::invalid(
                    format!("priors.{name}"),
                    format!("must be in [1e-9, 1e3] (got {v:e})"),
                ));
            }
        }
        Ok(())
    }
}

/// The group of parameter `j` (`j < NUM_PARAMS`).
#[must_use]
pub fn group(j: usize) -> ParamGroup {
    if j < TRACK_BASE {
        match j % PER_LINK {
            0 => ParamGroup::Length,
            1..=3 => ParamGroup::CartJoint,
            _ => ParamGroup::PlateJoint,
        }
    } else if j < FRAME_BASE {
        match (j - TRACK_BASE) % PER_TRACK {
            0..=2 => ParamGroup::TrackOrigin,
            3 | 4 => ParamGroup::TrackAngle,
            5 => ParamGroup::TrackScale,
            _ => ParamGroup::EncoderZero,
        }
    } else if j < FRAME_BASE + 3 {
        ParamGroup::FrameTranslation
    } else {
        ParamGroup::FrameRotation
    }
}

/// The name of parameter `j`: `L1`, `e1_x`, `b1_x`, `o1_x`, `yaw1`, `elev1`, `s1`, `z1`,
/// `tf_x`, `phi_x` (links and tracks counted from 1).
#[must_use]
pub fn name(j: usize) -> String {
    const AXES: [&str; 3] = ["x", "y", "z"];
    if j < TRACK_BASE {
        let (k, i) = (j / PER_LINK + 1, j % PER_LINK);
        match i {
            0 => format!("L{k}"),
            1..=3 => format!("e{k}_{}", AXES[i - 1]),
            _ => format!("b{k}_{}", AXES[i - 4]),
        }
    } else if j < FRAME_BASE {
        let (t, i) = (
            (j - TRACK_BASE) / PER_TRACK + 1,
            (j - TRACK_BASE) % PER_TRACK,
        );
        match i {
            0..=2 => format!("o{t}_{}", AXES[i]),
            3 => format!("yaw{t}"),
            4 => format!("elev{t}"),
            5 => format!("s{t}"),
            _ => format!("z{t}"),
        }
    } else if j < FRAME_BASE + 3 {
        format!("tf_{}", AXES[j - FRAME_BASE])
    } else {
        format!("phi_{}", AXES[j - FRAME_BASE - 3])
    }
}

/// The names of all parameters, in order.
#[must_use]
pub fn names() -> Vec<String> {
    (0..NUM_PARAMS).map(name).collect()
}

/// The frame a track's yaw and elevation are measured in. Yaw and elevation are singular at
/// the poles (a track along $\pm z$), so a track within 30° of vertical (a delta's tower) has
/// them measured in the world turned by −90° about $y$ ($x \to z$), where it lies on the
/// equator; every other track (the Gantry-Tau's) in the world frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DirectionBasis {
    /// $u = (\cos\varepsilon\cos\psi, \cos\varepsilon\sin\psi, \sin\varepsilon)$.
    World,
    /// $u = (-\sin\varepsilon, \cos\varepsilon\sin\psi, \cos\varepsilon\cos\psi)$: the
    /// world-frame formula with $(x, y, z) \to (z, y, -x)$.
    Turned,
}

impl DirectionBasis {
    /// The basis for a track of (not necessarily unit) direction `u`.
    #[must_use]
    pub fn for_direction(u: &Vec3) -> Self {
        if u.z.abs() > 30.0_f64.to_radians().cos() * u.norm() {
            Self::Turned
        } else {
            Self::World
        }
    }

    /// The bases of a robot's three tracks.
    #[must_use]
    pub fn of(robot: &Robot) -> [Self; 3] {
        std::array::from_fn(|t| Self::for_direction(&robot.tracks()[t].unit))
    }

    /// A vector of the parameterisation's frame in the world frame.
    #[must_use]
    pub fn to_world(self, v: Vec3) -> Vec3 {
        match self {
            Self::World => v,
            Self::Turned => Vec3::new(-v.z, v.y, v.x),
        }
    }

    /// A world vector in the parameterisation's frame.
    #[must_use]
    pub fn from_world(self, v: Vec3) -> Vec3 {
        match self {
            Self::World => v,
            Self::Turned => Vec3::new(v.z, v.y, -v.x),
        }
    }

    /// Yaw and elevation (rad) of the unit direction `u` (world frame).
    #[must_use]
    pub fn angles(self, u: &Vec3) -> (f64, f64) {
        let w = self.from_world(*u);
        (w.y.atan2(w.x), w.z.clamp(-1.0, 1.0).asin())
    }
}

/// The unit direction of yaw $\psi$ and elevation $\varepsilon$ in `basis` and its two
/// derivatives $(u, \partial u/\partial\psi, \partial u/\partial\varepsilon)$, world frame.
#[must_use]
pub fn direction(basis: DirectionBasis, yaw: f64, elevation: f64) -> (Vec3, Vec3, Vec3) {
    let (sy, cy) = yaw.sin_cos();
    let (se, ce) = elevation.sin_cos();
    (
        basis.to_world(Vec3::new(ce * cy, ce * sy, se)),
        basis.to_world(Vec3::new(-ce * sy, ce * cy, 0.0)),
        basis.to_world(Vec3::new(-se * cy, -se * sy, ce)),
    )
}

/// A point of the general model's parameter space: $\theta$ (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeneralParams {
    values: Vec<f64>,
}

impl GeneralParams {
    /// The parameters of `robot` measured through `frame` (encoder zeros 0).
    #[must_use]
    pub fn from_robot(robot: &Robot, frame: &TrackerFrame) -> Self {
        let mut v = Vec::with_capacity(NUM_PARAMS);
        for l in robot.links() {
            v.push(l.length);
            v.extend(l.cart_joint.iter());
            v.extend(l.plate_joint.iter());
        }
        for t in robot.tracks() {
            v.extend(t.origin.iter());
            let (yaw, elevation) = DirectionBasis::for_direction(&t.unit).angles(&t.unit);
            v.push(yaw);
            v.push(elevation);
            v.push(t.scale);
            v.push(0.0);
        }
        v.extend(frame.translation.iter());
        v.extend(log_so3(&frame.rotation).iter());
        Self { values: v }
    }

    /// Parameters from a vector of [`NUM_PARAMS`] values; `None` for another length.
    #[must_use]
    pub fn from_values(values: Vec<f64>) -> Option<Self> {
        (values.len() == NUM_PARAMS).then_some(Self { values })
    }

    /// $\theta$, [`NUM_PARAMS`] values.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The tracker frame $(R_f, t_f)$.
    #[must_use]
    pub fn frame(&self) -> TrackerFrame {
        let v = &self.values[FRAME_BASE..];
        TrackerFrame {
            rotation: exp_so3(&Vec3::new(v[3], v[4], v[5])),
            translation: Vec3::new(v[0], v[1], v[2]),
        }
    }

    /// The encoder zero $z_t$ of track `t` (0-based), m.
    #[must_use]
    pub fn encoder_zero(&self, t: usize) -> f64 {
        self.values[TRACK_BASE + PER_TRACK * t + 6]
    }

    /// The robot (robot frame) with these geometric parameters and everything else (masses,
    /// strokes, plate, assembly) from `template`; encoder zeros folded into the track origins.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] when the values do not form a valid robot.
    pub fn to_robot(&self, template: &Robot, name: &str) -> Result<Robot, ModelError> {
        let mut p: RobotParams = template.params().clone();
        self.write_into(&mut p);
        p.name = name.to_owned();
        Robot::new(p)
    }

    /// Writes the geometry into `p` (keeping name and description).
    pub(crate) fn write_into(&self, p: &mut RobotParams) {
        let v = &self.values;
        for (k, l) in p.links.iter_mut().enumerate() {
            let b = PER_LINK * k;
            l.length = v[b];
            l.cart_joint = [v[b + 1], v[b + 2], v[b + 3]];
            l.plate_joint = [v[b + 4], v[b + 5], v[b + 6]];
        }
        for (t, tr) in p.tracks.iter_mut().enumerate() {
            let b = TRACK_BASE + PER_TRACK * t;
            let basis = DirectionBasis::for_direction(&Vec3::from(tr.direction));
            let (u, _, _) = direction(basis, v[b + 3], v[b + 4]);
            let origin = Vec3::new(v[b], v[b + 1], v[b + 2]) + u * (v[b + 5] * v[b + 6]);
            tr.origin = origin.into();
            tr.direction = u.into();
            tr.scale = v[b + 5];
        }
    }
}
