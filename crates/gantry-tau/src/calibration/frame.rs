//! The measurement (laser-tracker) frame relative to the robot frame.

use serde::Serialize;

use crate::error::ModelError;
use crate::math::{Mat3, Rot3, Vec3};
use crate::robot::track_map::track_normals;
use crate::robot::{Robot, RobotParams};

/// A rigid transform from the robot frame to the tracker frame: $x_T = R\,x_R + t$.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrackerFrame {
    /// $R$ = `tracker_from_robot`.
    pub rotation: Rot3,
    /// $t$: the robot-frame origin in tracker coordinates, m.
    pub translation: Vec3,
}

impl Default for TrackerFrame {
    /// The identity (the tracker frame is the robot frame).
    fn default() -> Self {
        Self {
            rotation: Rot3::identity(),
            translation: Vec3::zeros(),
        }
    }
}

impl TrackerFrame {
    /// $R = R_z(\psi)\,R_y(-\epsilon)\,R_x(\phi)$: the robot's $x$ axis appears in the tracker frame
    /// at yaw $\psi$ and elevation $\epsilon$ (both in degrees), rolled by $\phi$ degrees about it.
    #[must_use]
    pub fn from_angles_deg(yaw: f64, elevation: f64, roll: f64, translation: Vec3) -> Self {
        Self {
            rotation: Rot3::from_euler_angles(
                roll.to_radians(),
                -elevation.to_radians(),
                yaw.to_radians(),
            ),
            translation,
        }
    }

    /// The paper-like default of the synthetic campaigns: yaw 1.6°, elevation 0.05°, roll 0.02°,
    /// offset (2.0, −0.5, 0.3) m (Table I's directions share a yaw of ~1.6°).
    #[must_use]
    pub fn paper_like() -> Self {
        Self::from_angles_deg(1.6, 0.05, 0.02, Vec3::new(2.0, -0.5, 0.3))
    }

    /// A point, robot frame → tracker frame.
    #[must_use]
    pub fn point(&self, x: &Vec3) -> Vec3 {
        self.rotation * x + self.translation
    }

    /// The robot expressed in the tracker frame: track origins are mapped as points; track
    /// directions, cart joints, gravity and — so that the plate's orientation stays the identity
    /// — the plate-frame vectors (plate joints, TCP, centre of mass, inertia) are rotated.
    /// Kinematics in the new frame are the old ones mapped by [`TrackerFrame::point`].
    ///
    /// # Errors
    /// [`ModelError`] if the transformed description fails validation (it does not for a valid
    /// robot).
    pub fn transform_robot(&self, robot: &Robot) -> Result<Robot, ModelError> {
        let r = self.rotation;
        let rot = |v: [f64; 3]| -> [f64; 3] { (r * Vec3::from(v)).into() };
        let mut p: RobotParams = robot.params().clone();
        p.gravity = rot(p.gravity);
        for t in &mut p.tracks {
            t.origin = self.point(&Vec3::from(t.origin)).into();
            let u = Vec3::from(t.direction).normalize();
            t.direction = rot(t.direction);
            if let Some(map) = &mut t.error_map {
                // The normals of the turned direction span the plane of the turned normals:
                // re-express the two straightness components in them.
                let (v, w) = track_normals(&u);
                let (v2, w2) = track_normals(&(r * u));
                let (rv, rw) = (r * v, r * w);
                let (a, b, c, d) = (rv.dot(&v2), rw.dot(&v2), rv.dot(&w2), rw.dot(&w2));
                for (ev, ew) in map.across_v_m.iter_mut().zip(map.across_w_m.iter_mut()) {
                    (*ev, *ew) = (a * *ev + b * *ew, c * *ev + d * *ew);
                }
            }
        }
        for l in &mut p.links {
            l.cart_joint = rot(l.cart_joint);
            l.plate_joint = rot(l.plate_joint);
        }
        p.plate.tcp = rot(p.plate.tcp);
        p.plate.com = rot(p.plate.com);
        if let Some(i) = p.plate.inertia {
            let m = Mat3::from_fn(|a, b| i[a][b]);
            let m = r.matrix() * m * r.matrix().transpose();
            p.plate.inertia = Some(std::array::from_fn(|a| std::array::from_fn(|b| m[(a, b)])));
        }
        Robot::new(p)
    }
}

impl TrackerFrame {
    /// The frame of a registration of the nominal (robot-frame) model to measurements.
    #[must_use]
    pub fn from_registration(registration: &super::registration::Registration) -> Self {
        Self {
            rotation: registration.rotation,
            translation: registration.translation,
        }
    }

    /// The inverse transform, tracker frame → robot frame: $(R^T, -R^T t)$.
    #[must_use]
    pub fn inverse(&self) -> Self {
        let rotation = self.rotation.inverse();
        Self {
            rotation,
            translation: -(rotation * self.translation),
        }
    }

    /// A point, tracker frame → robot frame: $x_R = R^T (x_T - t)$.
    #[must_use]
    pub fn point_to_robot(&self, x: &Vec3) -> Vec3 {
        self.rotation.inverse() * (x - self.translation)
    }

    /// Yaw, elevation and roll in degrees, the inverse of [`TrackerFrame::from_angles_deg`].
    #[must_use]
    pub fn angles_deg(&self) -> (f64, f64, f64) {
        let (roll, pitch, yaw) = self.rotation.euler_angles();
        (yaw.to_degrees(), -pitch.to_degrees(), roll.to_degrees())
    }

    /// A per-chain model given in the tracker frame, expressed in the robot frame:
    /// $a_i \leftarrow R^T(a_i - t)$, $c_i \leftarrow R^T c_i$ (lengths, strokes, masses, gravity
    /// and assembly unchanged).
    ///
    /// # Errors
    /// [`ModelError`] if the result fails validation (it does not for a valid model).
    pub fn chain_model_to_robot(
        &self,
        model: &crate::robot::ChainModel,
    ) -> Result<crate::robot::ChainModel, ModelError> {
        let inv = self.rotation.inverse();
        let chains = model.chains().map(|c| crate::robot::Chain {
            offset: self.point_to_robot(&c.offset),
            c: inv * c.c,
            ..c
        });
        crate::robot::ChainModel::new(
            model.layout(),
            chains,
            *model.masses(),
            model.gravity(),
            model.assembly(),
        )
    }

    /// The frame as TOML text: `rotation` (rows of $R$), `translation` (m) and the angles, with
    /// a header comment stating $x_T = R x_R + t$.
    #[must_use]
    pub fn to_toml_string(&self) -> String {
        let r = self.rotation.matrix();
        let (yaw, elevation, roll) = self.angles_deg();
        let row = |i: usize| format!("[{:?}, {:?}, {:?}]", r[(i, 0)], r[(i, 1)], r[(i, 2)]);
        format!(
            "# The tracker (measurement) frame relative to the robot frame: x_tracker = R x_robot + t.\n\
             # Written by `gantry-tau calibrate`; map tracker coordinates to the robot frame with\n\
             # x_robot = R^T (x_tracker - t).\n\
             yaw_deg = {yaw:?}\nelevation_deg = {elevation:?}\nroll_deg = {roll:?}\n\
             translation = [{:?}, {:?}, {:?}]\nrotation = [{}, {}, {}]\n",
            self.translation.x,
            self.translation.y,
            self.translation.z,
            row(0),
            row(1),
            row(2)
        )
    }
}
