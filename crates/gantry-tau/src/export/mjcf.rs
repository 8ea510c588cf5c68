//! MJCF (MuJoCo's XML model format) of the general model, built as a string.
//!
//! The kinematic tree (world frame = MuJoCo's world frame, SI units, `docs/export.md`):
//!
//! - `cart{i}`: a body on the world with a slide joint `cart{i}` along the unit track direction
//!   $u_i$; MuJoCo's coordinate is the cart's travel in metres, $s_i q_i$ (`ref` is set so that
//!   it is $s_i q_i$ everywhere), so $\ddot q_i = \ddot q^{mj}_i / s_i$; the cart's mass sits at
//!   the cart reference point $p_i(q_i) = o_i + c_i q_i$;
//! - `link{k}`: a child body of its cart at the cart joint $e_k$ with a ball joint, its z axis
//!   along $\Delta_k$ at the reference configuration, its mass at $z = L_k/2$ (the link
//!   midpoint) and a site `link{k}_end` at $z = L_k$ (the plate joint);
//! - `plate`: a body with a free joint at the reference plate pose $(x, R)$, its mass at the
//!   centre of mass with the file's inertia, sites `plate_joint{k}` at $b_k$ and `tcp`;
//! - the six loops are closed by `connect` equalities between `link{k}_end` and
//!   `plate_joint{k}` (3 scalar constraints each: 27 degrees of freedom, 18 constraints, the 3
//!   cart coordinates and the 6 free spins of the links about their own axes remain);
//! - a motor `cart{i}` per cart with gear $1/s_i$, so its control is $\tau_i$ (N), the force
//!   conjugate to $q_i$ (power $\tau_i \dot q_i = F_i s_i \dot q_i$).
//!
//! Point masses become small spheres: a body of mass $m$ has the isotropic inertia
//! $\tfrac25 m r^2$ of a sphere of radius $r$ = [`MjcfOptions::point_radius`] (MuJoCo needs a
//! positive-definite inertia on every moving body), at least [`MIN_INERTIA`]; a zero mass is
//! written as [`MIN_MASS`]. The spin of a link about its axis is decoupled from the rest (its
//! mass is on the axis and the constraint forces act through it), so only the inertia about the
//! two other axes changes the dynamics, by a relative $\tfrac25 (2r/L_k)^2$ of the link's
//! contribution (4e-7 of it for $r$ = 1 mm, $L$ = 2 m). A plate inertia from the robot file is
//! written unchanged when it is positive definite; otherwise the sphere's is added to it.
//!
//! The drawn sizes (the geoms of tracks, carts, links and plate joints, the sites; contacts are
//! off and no inertia comes from them) are the Gantry-Tau's, scaled to the robot by
//! [`WorkRegion::length`] (a printer-sized delta's carts are 1 cm boxes, not 16 cm ones).

use std::fmt::Write;

use nalgebra::UnitQuaternion;

use crate::error::ModelError;
use crate::kinematics::GeneralState;
use crate::math::Vec3;
use crate::robot::{Robot, WorkRegion};

pub use super::text::{MIN_INERTIA, MIN_MASS};
use super::text::{
    escape, full_inertia, mass, num, plate_inertia, quaternion, sphere, triple, vec,
};

/// The settings of the exported model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MjcfOptions {
    /// $r$: radius of the spheres that stand for point masses, m. Default 1 mm.
    pub point_radius: f64,
    /// `option/timestep`, s. Default 1 ms (the simulation's control period).
    pub timestep: f64,
    /// `option/tolerance` of MuJoCo's Newton solver. Default 1e-12.
    pub solver_tolerance: f64,
    /// `option/iterations`. Default 200.
    pub solver_iterations: u32,
    /// The constraint impedance $d$ of the `connect` equalities (`solimp="d d …"`), in
    /// (0, 0.9999]: MuJoCo regularises a constraint by $R = \tfrac{1-d}{d}\,\hat A$ (its
    /// diagonal approximation of the constraint-space inverse inertia), so its constrained
    /// accelerations are those of the hard constraint to a relative $\approx (1-d)/d$ of the
    /// constraint forces. Default 0.9999, MuJoCo's largest (`mjMAXIMP`).
    pub impedance: f64,
}

impl Default for MjcfOptions {
    fn default() -> Self {
        Self {
            point_radius: 1e-3,
            timestep: 1e-3,
            solver_tolerance: 1e-12,
            solver_iterations: 200,
            impedance: 0.9999,
        }
    }
}

impl MjcfOptions {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("point_radius", self.point_radius, 1.0)?;
        positive("timestep", self.timestep, 1.0)?;
        positive("solver_tolerance", self.solver_tolerance, 1.0)?;
        if self.solver_iterations == 0 {
            return Err(ModelError::invalid("solver_iterations", "must be >= 1"));
        }
        positive("impedance", self.impedance, 0.9999)
    }
}

/// `v` finite, > 0 and at most `max`.
fn positive(field: &str, v: f64, max: f64) -> Result<(), ModelError> {
    if v > 0.0 && v <= max {
        Ok(())
    } else {
        Err(ModelError::invalid(
            field,
            format!("must be in (0, {max}] (got {v})"),
        ))
    }
}

/// The MJCF model of `robot`, assembled at `reference` (MuJoCo's `qpos0`, where the XML's body
/// poses close all six loops), as one XML document.
///
/// ```
/// use gantry_tau::export::{MjcfOptions, mjcf};
/// use gantry_tau::kinematics::{Workspace, general};
/// use gantry_tau::math::Vec3;
/// use gantry_tau::robot::samples;
///
/// let robot = samples::lth_prototype();
/// let state = general::forward(&robot, &Vec3::new(1.0, 1.2, 1.1), &mut Workspace::default())?;
/// let xml = mjcf(&robot, &state, &MjcfOptions::default())?;
/// assert_eq!(xml.matches("<connect ").count(), 6);
/// assert_eq!(xml.matches("<motor ").count(), 3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`ModelError::Invalid`] for invalid options.
pub fn mjcf(
    robot: &Robot,
    reference: &GeneralState,
    options: &MjcfOptions,
) -> Result<String, ModelError> {
    options.validate()?;
    let r = options.point_radius;
    // A drawn size of the Gantry-Tau's on this robot.
    let region = WorkRegion::of(robot);
    let size = |gantry_tau: f64| num(region.length(gantry_tau));
    let q = reference.q();
    let pose = reference.pose();
    let g = robot.gravity();
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<mujoco model=\"{}\">\n  <!-- Written by gantry-tau (docs/export.md): carts on slide joints, links on ball \
         joints, a free plate, the six loops closed by connect equalities. -->",
        escape(&robot.params().name)
    );
    let _ = writeln!(
        x,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n  \
         <option timestep=\"{}\" gravity=\"{}\" integrator=\"RK4\" solver=\"Newton\" \
         tolerance=\"{}\" ls_tolerance=\"1e-12\" iterations=\"{}\" jacobian=\"dense\">\n    \
         <flag contact=\"disable\"/>\n  </option>",
        num(options.timestep),
        vec(&g),
        num(options.solver_tolerance),
        options.solver_iterations,
    );
    let d = num(options.impedance);
    let _ = writeln!(
        x,
        "  <default>\n    <geom contype=\"0\" conaffinity=\"0\" rgba=\"0.6 0.6 0.7 1\"/>\n    \
         <equality solref=\"{} 1\" solimp=\"{d} {d} 0.001 0.5 2\"/>\n  </default>",
        num(2.0 * options.timestep),
    );
    x.push_str("  <worldbody>\n");
    let _ = writeln!(
        x,
        "    <light pos=\"0 0 6\" dir=\"0 0 -1\" directional=\"true\"/>"
    );
    for (i, t) in robot.tracks().iter().enumerate() {
        let n = i + 1;
        let _ = writeln!(
            x,
            "    <geom name=\"track{n}\" type=\"capsule\" size=\"{}\" fromto=\"{} {}\" rgba=\"0.3 0.3 0.3 1\"/>",
            size(0.01),
            vec(&t.point(t.stroke[0])),
            vec(&t.point(t.stroke[1])),
        );
    }
    for (i, t) in robot.tracks().iter().enumerate() {
        let n = i + 1;
        let _ = writeln!(
            x,
            "    <body name=\"cart{n}\" pos=\"{}\">\n      \
             <joint name=\"cart{n}\" type=\"slide\" axis=\"{}\" ref=\"{}\" range=\"{} {}\"/>\n      \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{i3}\"/>\n      \
             <geom type=\"box\" size=\"{b} {b} {h}\" rgba=\"0.2 0.4 0.8 1\"/>",
            vec(&t.point(q[i])),
            vec(&t.unit),
            num(t.scale * q[i]),
            num(t.scale * t.stroke[0]),
            num(t.scale * t.stroke[1]),
            num(mass(t.cart_mass)),
            i3 = triple(sphere(t.cart_mass, r)),
            b = size(0.08),
            h = size(0.04),
        );
        for (k, l) in robot.links().iter().enumerate() {
            if l.chain != i {
                continue;
            }
            let m = k + 1;
            let axis = reference.links().delta[k].normalize();
            let quat = UnitQuaternion::rotation_between(&Vec3::z(), &axis).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
            });
            let len = num(l.length);
            let _ = writeln!(
                x,
                "      <body name=\"link{m}\" pos=\"{}\" quat=\"{}\">\n        \
                 <joint name=\"link{m}\" type=\"ball\"/>\n        \
                 <inertial pos=\"0 0 {}\" mass=\"{}\" diaginertia=\"{}\"/>\n        \
                 <geom type=\"capsule\" size=\"{}\" fromto=\"0 0 0 0 0 {len}\" rgba=\"0.85 0.85 0.85 1\"/>\n        \
                 <site name=\"link{m}_end\" pos=\"0 0 {len}\" size=\"{}\"/>\n      </body>",
                vec(&l.cart_joint),
                quaternion(&quat),
                num(0.5 * l.length),
                num(mass(l.mass)),
                triple(sphere(l.mass, r)),
                size(0.012),
                size(0.015),
            );
        }
        x.push_str("    </body>\n");
    }
    let plate = robot.plate();
    let plate_quat = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    let _ = writeln!(
        x,
        "    <body name=\"plate\" pos=\"{}\" quat=\"{}\">\n      <freejoint name=\"plate\"/>\n      \
         <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>\n      \
         <site name=\"tcp\" pos=\"{}\" size=\"{}\" rgba=\"1 0.2 0.2 1\"/>",
        vec(&pose.position),
        quaternion(&plate_quat),
        vec(&plate.com),
        num(mass(plate.mass)),
        full_inertia(&plate_inertia(&plate.inertia, plate.mass, r)),
        vec(&plate.tcp),
        size(0.02),
    );
    for (k, l) in robot.links().iter().enumerate() {
        let m = k + 1;
        let _ = writeln!(
            x,
            "      <site name=\"plate_joint{m}\" pos=\"{p}\" size=\"{}\"/>\n      \
             <geom type=\"sphere\" size=\"{}\" pos=\"{p}\" rgba=\"0.8 0.5 0.2 1\"/>",
            size(0.015),
            size(0.02),
            p = vec(&l.plate_joint),
        );
    }
    x.push_str("    </body>\n  </worldbody>\n  <equality>\n");
    for k in 1..=6 {
        let _ = writeln!(
            x,
            "    <connect name=\"loop{k}\" site1=\"link{k}_end\" site2=\"plate_joint{k}\"/>"
        );
    }
    x.push_str("  </equality>\n  <actuator>\n");
    for (i, t) in robot.tracks().iter().enumerate() {
        let n = i + 1;
        let _ = writeln!(
            x,
            "    <motor name=\"cart{n}\" joint=\"cart{n}\" gear=\"{}\"/>",
            num(1.0 / t.scale)
        );
    }
    x.push_str("  </actuator>\n</mujoco>\n");
    Ok(x)
}
