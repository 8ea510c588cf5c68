//! The firmware parameters closest to a calibrated robot: the least-squares projection of the
//! general model onto the firmware's delta model ([`super::FirmwareDelta`]), and what the
//! firmware cannot hold.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::error::DeltaError;
use super::firmware::{DeltaConvention, FirmwareDelta};
use crate::kinematics::{Workspace, chain, general};
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot};

/// Tracks more than this far from $+z$ are not a firmware delta's towers, degrees.
pub const MAX_TOWER_TILT_DEG: f64 = 10.0;

/// Which features of the robot the firmware's model cannot hold, and their size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Unheld {
    /// Per tower, the angle between its track and $+z$ (tower lean), degrees.
    pub tower_lean_deg: [f64; 3],
    /// Per tower, the largest difference of its rods' lengths, m (per-rod lengths).
    pub rod_length_spread_m: [f64; 3],
    /// Per tower, the horizontal distance of its carriage joints (seen from the effector, at
    /// mid-stroke) from the firmware's tower after the fit (per-tower radius, and a tower
    /// layout off the circle), m.
    pub tower_radius_offset_m: [f64; 3],
    /// Per track, the scale error $s_i - 1$ (steps per mm; Klipper's `rotation_distance`).
    pub track_scale_error: [f64; 3],
    /// The largest effector tilt over the fit's points, degrees (the firmware's effector
    /// translates).
    pub max_effector_tilt_deg: f64,
}

/// The firmware parameters fitted to a robot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirmwareFit {
    /// The fitted parameters.
    pub firmware: FirmwareDelta,
    /// The convention $s_i = q_{end,i} - q_i$ they hold under.
    pub convention: DeltaConvention,
    /// The firmware's origin (the centre of its tower circle) in the robot frame, horizontal,
    /// m: the firmware's effector position is the robot's minus this. Neither a probe nor the
    /// firmware sees where the robot frame's origin is, so the fit chooses it.
    pub origin_m: [f64; 2],
    /// RMS of $|x_{fw}(q) - x_{robot}(q)|$ over the fit's points, m: the error left when only
    /// the firmware's parameters are used.
    pub rms_m: f64,
    /// The largest of these, m.
    pub max_m: f64,
    /// Points used.
    pub points: usize,
    /// Gauss–Newton iterations.
    pub iterations: usize,
    /// What the firmware's model cannot hold.
    pub unheld: Unheld,
}

/// The firmware's 10 parameters and the centre of its tower circle in the robot frame (2).
const PARAMS: usize = 12;

fn unpack(p: &DVector<f64>) -> FirmwareDelta {
    FirmwareDelta {
        radius_m: p[0],
        angles_deg: [p[1], p[2], p[3]],
        arms_m: [p[4], p[5], p[6]],
        endstops_m: [p[7], p[8], p[9]],
    }
}

fn pack(f: &FirmwareDelta) -> DVector<f64> {
    DVector::from_row_slice(&[
        f.radius_m,
        f.angles_deg[0],
        f.angles_deg[1],
        f.angles_deg[2],
        f.arms_m[0],
        f.arms_m[1],
        f.arms_m[2],
        f.endstops_m[0],
        f.endstops_m[1],
        f.endstops_m[2],
        0.0,
        0.0,
    ])
}

/// The residuals $x_{fw}(q_g) - (x_g - c)$ (m, 3 per point) with the firmware's origin $c$
/// (horizontal) in the robot frame, `None` where the firmware's model does not assemble.
fn residuals(
    robot: &Robot,
    convention: &DeltaConvention,
    p: &DVector<f64>,
    q: &[Vec3],
    x: &[Vec3],
) -> Option<DVector<f64>> {
    let model = unpack(p).chain_model(robot, convention).ok()?;
    let c = Vec3::new(p[10], p[11], 0.0);
    let mut r = DVector::zeros(3 * q.len());
    for (g, (q, x)) in q.iter().zip(x).enumerate() {
        let y = chain::forward(&model, q).ok()?;
        r.fixed_rows_mut::<3>(3 * g).copy_from(&(y - (x - c)));
    }
    Some(r)
}

/// Fits the firmware's parameters to `robot` at the cart positions `q` (m): Gauss–Newton on
/// $\sum_g |x_{fw}(q_g) - (x(q_g) - c)|^2$ with $x$ the general model's TCP and $c$ the
/// firmware's origin in the robot frame ([`FirmwareFit::origin_m`]), from
/// [`FirmwareDelta::from_chain_model`] of the robot's per-chain model, with central-difference
/// derivatives (steps $10^{-7}$ m or degree), to a step below $10^{-12}$.
///
/// # Errors
/// [`DeltaError::NotADelta`] for a track more than [`MAX_TOWER_TILT_DEG`] from $+z$;
/// [`DeltaError::NoPoints`] for fewer than 4 points with forward kinematics;
/// [`DeltaError::NoFit`] when the firmware's model does not assemble at the points.
pub fn fit_firmware(robot: &Robot, q: &[Vec3]) -> Result<FirmwareFit, DeltaError> {
    for (i, t) in robot.tracks().iter().enumerate() {
        let tilt = t.unit.z.clamp(-1.0, 1.0).acos().to_degrees();
        if tilt > MAX_TOWER_TILT_DEG {
            return Err(DeltaError::NotADelta {
                reason: format!(
                    "track {} points {tilt:.1}° away from +z (a firmware delta's towers are \
                     vertical, at most {MAX_TOWER_TILT_DEG}° off)",
                    i + 1
                ),
            });
        }
    }
    let convention = DeltaConvention::of(robot);
    let mut ws = Workspace::default();
    let mut qs = Vec::new();
    let mut xs = Vec::new();
    let mut max_tilt: f64 = 0.0;
    for q in q {
        if let Ok(s) = general::forward(robot, q, &mut ws) {
            qs.push(*q);
            xs.push(s.tcp(robot));
            max_tilt = max_tilt.max(s.pose().rotation.angle());
        }
    }
    if qs.len() < 4 {
        return Err(DeltaError::NoPoints { usable: qs.len() });
    }
    let start = FirmwareDelta::from_chain_model(&ChainModel::nonparallel(robot), &convention);
    let mut p = pack(&start);
    let mut r = residuals(robot, &convention, &p, &qs, &xs).ok_or_else(|| DeltaError::NoFit {
        reason: "the firmware model from the robot's per-chain model does not assemble".into(),
    })?;
    let h = 1e-7;
    let mut iterations = 0;
    // Relative cost decrease below which the Gauss–Newton steps stop.
    const COST_FLOOR: f64 = 1e-12;
    for _ in 0..30 {
        iterations += 1;
        let mut jac = DMatrix::zeros(r.len(), PARAMS);
        for j in 0..PARAMS {
            let (mut hi, mut lo) = (p.clone(), p.clone());
            hi[j] += h;
            lo[j] -= h;
            let (Some(rh), Some(rl)) = (
                residuals(robot, &convention, &hi, &qs, &xs),
                residuals(robot, &convention, &lo, &qs, &xs),
            ) else {
                return Err(DeltaError::NoFit {
                    reason: "the firmware model leaves its workspace near the fit".into(),
                });
            };
            jac.set_column(j, &((rh - rl) / (2.0 * h)));
        }
        let step = jac
            .svd(true, true)
            .solve(&(-&r), 1e-12)
            .map_err(|e| DeltaError::NoFit {
                reason: format!("singular normal equations: {e}"),
            })?;
        let mut t = 1.0;
        let cost = r.norm_squared();
        let mut accepted = false;
        for _ in 0..20 {
            let trial = &p + &step * t;
            if let Some(rt) = residuals(robot, &convention, &trial, &qs, &xs)
                && rt.norm_squared() <= cost
            {
                p = trial;
                r = rt;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        // Stop at the round-off floor: a step that no longer lowers the cost by 1e-12 of it.
        // On the delta study the third step lowers it by ~1e-10 and the fourth by ~1e-14;
        // without this test the steps went on at the difference Jacobian's noise, their count
        // (6 or 8) depending on the build.
        let decrease = (cost - r.norm_squared()) / cost.max(f64::MIN_POSITIVE);
        if !accepted || step.norm() * t < 1e-12 || decrease < COST_FLOOR {
            break;
        }
    }
    let firmware = unpack(&p);
    let origin_m = [p[10], p[11]];
    let n = qs.len();
    let norms: Vec<f64> = (0..n).map(|g| r.fixed_rows::<3>(3 * g).norm()).collect();
    let rms_m = (norms.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    let max_m = norms.iter().fold(0.0_f64, |m, v| m.max(*v));
    let unheld = unheld(robot, &firmware, origin_m, max_tilt);
    Ok(FirmwareFit {
        firmware,
        convention,
        origin_m,
        rms_m,
        max_m,
        points: n,
        iterations,
        unheld,
    })
}

fn unheld(robot: &Robot, fw: &FirmwareDelta, origin: [f64; 2], max_tilt_rad: f64) -> Unheld {
    let model = ChainModel::nonparallel(robot);
    let tracks = robot.tracks();
    Unheld {
        tower_lean_deg: std::array::from_fn(|i| {
            tracks[i].unit.z.clamp(-1.0, 1.0).acos().to_degrees()
        }),
        rod_length_spread_m: std::array::from_fn(|i| {
            let (lo, hi) = robot
                .links()
                .iter()
                .filter(|l| l.chain == i)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), l| {
                    (lo.min(l.length), hi.max(l.length))
                });
            hi - lo
        }),
        tower_radius_offset_m: std::array::from_fn(|i| {
            let ch = &model.chains()[i];
            let mid = 0.5 * (ch.stroke[0] + ch.stroke[1]);
            let a = ch.offset + ch.c * mid;
            let [x, y] = fw.tower(i);
            (a.xy() - nalgebra::Vector2::new(x + origin[0], y + origin[1])).norm()
        }),
        track_scale_error: std::array::from_fn(|i| tracks[i].scale - 1.0),
        max_effector_tilt_deg: max_tilt_rad.to_degrees(),
    }
}

impl Unheld {
    /// One line per feature that is not negligible (lean above 0.001°, rods differing by more
    /// than 1 µm, towers off the circle by more than 1 µm, scales off by more than 1 ppm, a
    /// tilt above 0.001°).
    #[must_use]
    pub fn lines(&self) -> Vec<String> {
        let mut v = Vec::new();
        let abc = ["A", "B", "C"];
        let list = |vals: &[f64; 3], f: &dyn Fn(f64) -> String| {
            vals.iter()
                .zip(abc)
                .map(|(v, n)| format!("{n} {}", f(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if self.tower_lean_deg.iter().any(|v| *v > 1e-3) {
            v.push(format!(
                "tower lean: {}",
                list(&self.tower_lean_deg, &|d| format!("{d:.3}°"))
            ));
        }
        if self.rod_length_spread_m.iter().any(|v| *v > 1e-6) {
            v.push(format!(
                "per-rod lengths (the rods of a tower differ by): {}",
                list(&self.rod_length_spread_m, &|d| format!("{:.4} mm", d * 1e3))
            ));
        }
        if self.tower_radius_offset_m.iter().any(|v| *v > 1e-6) {
            v.push(format!(
                "towers off the firmware's circle by: {}",
                list(&self.tower_radius_offset_m, &|d| format!(
                    "{:.4} mm",
                    d * 1e3
                ))
            ));
        }
        if self.track_scale_error.iter().any(|v| v.abs() > 1e-6) {
            v.push(format!(
                "track scale errors (steps per mm): {}",
                list(&self.track_scale_error, &|d| format!("{:.1} ppm", d * 1e6))
            ));
        }
        if self.max_effector_tilt_deg > 1e-3 {
            v.push(format!(
                "effector tilt: up to {:.4}° over the build volume",
                self.max_effector_tilt_deg
            ));
        }
        v
    }
}

/// Cart positions over a delta's build volume, for [`fit_firmware`]: the effector on 5 levels
/// from the height of all carriages at 20 % of their strokes to 80 %, each the centre (the
/// effector's position with all carriages at mid-stroke) and two hexagonal rings out to
/// 0.3 × the shortest link (19 points), where the robot's inverse kinematics has a solution.
#[must_use]
pub fn build_volume_grid(robot: &Robot) -> Vec<Vec3> {
    let mut ws = Workspace::default();
    let at = |f: f64| {
        Vec3::from_fn(|i, _| {
            let s = robot.tracks()[i].stroke;
            s[0] + f * (s[1] - s[0])
        })
    };
    let tcp =
        |q: &Vec3, ws: &mut Workspace| general::forward(robot, q, ws).ok().map(|s| s.tcp(robot));
    let (Some(lo), Some(mid), Some(hi)) = (
        tcp(&at(0.2), &mut ws),
        tcp(&at(0.5), &mut ws),
        tcp(&at(0.8), &mut ws),
    ) else {
        return Vec::new();
    };
    let reach = robot
        .links()
        .iter()
        .map(|l| l.length)
        .fold(f64::INFINITY, f64::min)
        * 0.3;
    let mut q = Vec::new();
    for level in 0..5 {
        let z = lo.z + (hi.z - lo.z) * f64::from(level) / 4.0;
        let mut points = vec![(0.0, 0.0)];
        for ring in 1..=2 {
            let r = reach * f64::from(ring) / 2.0;
            for k in 0..6 * ring {
                let a = std::f64::consts::TAU * f64::from(k) / f64::from(6 * ring);
                points.push((r * a.cos(), r * a.sin()));
            }
        }
        for (dx, dy) in points {
            let x = Vec3::new(mid.x + dx, mid.y + dy, z);
            if let Ok(s) = general::inverse(robot, &x, &mut ws) {
                q.push(*s.q());
            }
        }
    }
    q
}

impl FirmwareFit {
    /// The firmware's model in the robot frame: [`FirmwareDelta::chain_model`] moved by the
    /// firmware's origin [`FirmwareFit::origin_m`].
    ///
    /// # Errors
    /// As [`FirmwareDelta::chain_model`].
    pub fn robot_frame_model(&self, robot: &Robot) -> Result<ChainModel, crate::ModelError> {
        let m = self.firmware.chain_model(robot, &self.convention)?;
        let c = Vec3::new(self.origin_m[0], self.origin_m[1], 0.0);
        let mut chains = *m.chains();
        for ch in &mut chains {
            ch.offset += c;
        }
        ChainModel::new(m.layout(), chains, *m.masses(), m.gravity(), m.assembly())
    }
}
