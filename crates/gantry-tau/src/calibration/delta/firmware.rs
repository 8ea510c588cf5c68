//! The linear-delta model of printer firmware: Klipper's `[printer] kinematics: delta`
//! (`klippy/kinematics/delta.py`) and RepRapFirmware's `M665`/`M666`
//! (`LinearDeltaKinematics.cpp`), which are the same model.
//!
//! Tower $i$ at angle $\theta_i$ on a circle of radius $r$ (the delta radius: carriage joints to
//! effector joints, horizontally); its carriage's joint-pair centre, seen from the nozzle, at
//! $(r\cos\theta_i,\ r\sin\theta_i,\ H_i - s_i)$ with $s_i$ the travel below the endstop and
//! $H_i = e_i + \sqrt{l_i^2 - r^2}$ (Klipper's `abs_endstops`; $e_i$ is `position_endstop`, the
//! nozzle height with that carriage at its endstop and the effector centred); the nozzle is where
//! the three spheres of radius $l_i$ (the arm lengths) meet, below the carriages. Vertical
//! towers, one radius, parallelogram rods of one length per tower, a translating effector: no
//! tower lean, no per-rod lengths, no per-tower radius, no joint offsets.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::math::Vec3;
use crate::robot::{Chain, ChainModel, Robot, TrackLayout};

/// The firmware's delta parameters, SI units (m, degrees for the tower angles as the firmware
/// writes them).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirmwareDelta {
    /// $r$: the delta radius, m (Klipper `delta_radius`, RRF `M665 R`).
    pub radius_m: f64,
    /// $\theta_i$: tower angles about $z$ from $+x$, degrees (Klipper `angle`; RRF's corrections
    /// `M665 X Y Z` are $\theta_i - (210°, 330°, 90°)$).
    pub angles_deg: [f64; 3],
    /// $l_i$: arm (diagonal rod) lengths, m (Klipper `arm_length`, RRF `M665 L`).
    pub arms_m: [f64; 3],
    /// $e_i$: nozzle height with carriage $i$ at its endstop and the effector centred, m (Klipper
    /// `position_endstop`; RRF `M665 H` + `M666` adjustment).
    pub endstops_m: [f64; 3],
}

/// The towers of the firmware's default layout, degrees (Klipper's and RRF's A, B, C).
pub const DEFAULT_ANGLES_DEG: [f64; 3] = [210.0, 330.0, 90.0];

/// How the robot's articular coordinates relate to the firmware's: the carriage of track $i$
/// moves up ($+z$) with $q_i$ and triggers its endstop at $q_i = $ `endstop_q_m[i]`, so the
/// firmware's travel below the endstop is $s_i = $ `endstop_q_m[i]` $- q_i$ (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeltaConvention {
    /// $q_i$ at the endstop, m.
    pub endstop_q_m: [f64; 3],
}

impl DeltaConvention {
    /// Endstops at the top of each stroke.
    #[must_use]
    pub fn of(robot: &Robot) -> Self {
        Self {
            endstop_q_m: std::array::from_fn(|i| robot.tracks()[i].stroke[1]),
        }
    }

    /// $s = q_{end} - q$, m.
    #[must_use]
    pub fn travel(&self, q: &Vec3) -> Vec3 {
        Vec3::from_fn(|i, _| self.endstop_q_m[i] - q[i])
    }
}

impl FirmwareDelta {
    /// The tower's horizontal position $(r\cos\theta_i, r\sin\theta_i)$, m.
    #[must_use]
    pub fn tower(&self, i: usize) -> [f64; 2] {
        let a = self.angles_deg[i].to_radians();
        [self.radius_m * a.cos(), self.radius_m * a.sin()]
    }

    /// $H_i = e_i + \sqrt{l_i^2 - r^2}$: the height of carriage $i$'s joints (seen from the
    /// nozzle) at its endstop, m (Klipper's `abs_endstops`, RRF's `homedCarriageHeights`).
    #[must_use]
    pub fn carriage_height_at_endstop(&self, i: usize) -> f64 {
        self.endstops_m[i] + (self.arms_m[i].powi(2) - self.radius_m.powi(2)).sqrt()
    }

    /// The firmware's model as a per-chain model of `robot`'s articular coordinates: parallel
    /// vertical tracks $c = e_z$, $L_i = l_i$ and
    /// $a_i = (r\cos\theta_i,\ r\sin\theta_i,\ H_i - q_{end,i})$, so that
    /// $|x - a_i - c\,q_i| = l_i$ is the firmware's sphere of tower $i$ at $s_i = q_{end,i} - q_i$.
    /// Masses, gravity, strokes and the assembly come from `robot`.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] when the values are not a valid model (an arm not longer than the
    /// radius gives `chains[i].offset` non-finite).
    pub fn chain_model(
        &self,
        robot: &Robot,
        convention: &DeltaConvention,
    ) -> Result<ChainModel, ModelError> {
        let template = ChainModel::nonparallel(robot);
        let chains = std::array::from_fn(|i| {
            let [x, y] = self.tower(i);
            Chain {
                length: self.arms_m[i],
                offset: Vec3::new(
                    x,
                    y,
                    self.carriage_height_at_endstop(i) - convention.endstop_q_m[i],
                ),
                c: Vec3::z(),
                stroke: template.chains()[i].stroke,
            }
        });
        ChainModel::new(
            TrackLayout::Parallel,
            chains,
            *template.masses(),
            template.gravity(),
            template.assembly(),
        )
    }

    /// The firmware parameters that reproduce a per-chain model with vertical tracks whose
    /// offsets lie on one circle about the $z$ axis (the start of [`super::fit_firmware`]): $r$
    /// the mean horizontal distance of the $a_i$, $\theta_i$ their angles, $l_i = L_i$,
    /// $e_i = a_{i,z} + q_{end,i} - \sqrt{l_i^2 - r^2}$.
    #[must_use]
    pub fn from_chain_model(model: &ChainModel, convention: &DeltaConvention) -> Self {
        let ch = model.chains();
        let radius_m = ch.iter().map(|c| c.offset.xy().norm()).sum::<f64>() / 3.0;
        let arms_m = std::array::from_fn(|i| ch[i].length);
        Self {
            radius_m,
            angles_deg: std::array::from_fn(|i| {
                let d = ch[i].offset.y.atan2(ch[i].offset.x).to_degrees();
                let nominal = DEFAULT_ANGLES_DEG[i];
                nominal + (d - nominal + 180.0).rem_euclid(360.0) - 180.0
            }),
            arms_m,
            endstops_m: std::array::from_fn(|i| {
                ch[i].offset.z + convention.endstop_q_m[i]
                    - (arms_m[i].powi(2) - radius_m.powi(2)).sqrt()
            }),
        }
    }
}
