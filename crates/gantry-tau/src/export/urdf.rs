//! URDF of the general model's open tree, with its loop closures listed in a companion JSON
//! text (for Pinocchio's `RigidConstraintModel`s, or any engine with point constraints).
//!
//! The tree (`docs/export.md`): prismatic joints `cart{i}` from `world` along $u_i$ at $o_i$
//! (URDF coordinate $s_i q_i$, as in the MJCF); each link hangs from its cart by a spherical
//! joint written as three revolute joints `link{k}_x`, `link{k}_y`, `link{k}_z` (axes x, y, z
//! of the link frame; two massless intermediate links), the link frame's z axis along
//! $\Delta_k$ at the reference configuration (where every joint angle is 0), its mass at
//! $z = L_k/2$; the plate hangs from the end of the first link (`link1`, chain 1) by three more
//! revolute joints `plate_x/_y/_z`, its frame at that plate joint with the plate's orientation
//! (so plate-frame points $p$ are at $p - b_1$ in it); a fixed frame `tcp`. The five other
//! links are closed by point constraints `link{k}` $(0, 0, L_k)$ = `plate` $(b_k - b_1)$.
//! Point masses get the sphere inertia of [`super::mjcf()`]. Zero angles at the reference keep the
//! three-revolute spherical joints far from their gimbal singularity (a 90° turn about y).

use std::fmt::Write;

use serde::Serialize;

use super::text::{escape, mass, num, plate_inertia, sphere};
use crate::error::ModelError;
use crate::kinematics::GeneralState;
use crate::math::{Mat3, Rot3, Vec3};
use crate::robot::Robot;

/// A URDF document and the closures it does not express.
#[derive(Clone, Debug, PartialEq)]
pub struct Urdf {
    /// The URDF (XML) of the open tree.
    pub urdf: String,
    /// JSON: `robot`, `closures: [{name, frame1, point1_m, frame2, point2_m}]` (points in the
    /// frames of the URDF links), `reference: {joint: value}` (the assembled configuration,
    /// rad or m of travel) and `cart_scale` ($s_i$: $q_i$ = URDF coordinate / $s_i$; the force
    /// conjugate to $q_i$ is $s_i$ times the URDF joint force).
    pub closures: String,
}

/// The link body's orientation at the reference: z along `delta`.
fn link_rotation(delta: &Vec3) -> Rot3 {
    let n = delta.normalize();
    Rot3::rotation_between(&Vec3::z(), &n)
        .unwrap_or_else(|| Rot3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI))
}

/// `xyz="…" rpy="…"` of a joint origin.
fn origin(xyz: &Vec3, r: &Rot3) -> String {
    let (roll, pitch, yaw) = r.euler_angles();
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        num(xyz.x),
        num(xyz.y),
        num(xyz.z),
        num(roll),
        num(pitch),
        num(yaw)
    )
}

/// `<inertial>` of mass `m` at `at` with inertia `i` (link frame).
fn inertial(m: f64, at: &Vec3, i: &Mat3) -> String {
    format!(
        "<inertial>{}<mass value=\"{}\"/><inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial>",
        origin(at, &Rot3::identity()),
        num(mass(m)),
        num(i[(0, 0)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 1)]),
        num(i[(1, 2)]),
        num(i[(2, 2)])
    )
}

/// Three revolute joints `{name}_x/_y/_z` from `parent` to `child` at `at` (rotation `r`
/// relative to the parent frame), with massless links between them.
fn spherical(x: &mut String, name: &str, parent: &str, child: &str, at: &Vec3, r: &Rot3) {
    let axes = [("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")];
    let mut from = parent.to_owned();
    for (j, (a, axis)) in axes.iter().enumerate() {
        let to = if j == 2 {
            child.to_owned()
        } else {
            format!("{name}_{a}")
        };
        if j < 2 {
            let _ = writeln!(x, "  <link name=\"{to}\"/>");
        }
        let o = if j == 0 {
            origin(at, r)
        } else {
            origin(&Vec3::zeros(), &Rot3::identity())
        };
        let _ = writeln!(
            x,
            "  <joint name=\"{name}_{a}\" type=\"continuous\"><parent link=\"{from}\"/><child link=\"{to}\"/>{o}<axis xyz=\"{axis}\"/></joint>"
        );
        from = to;
    }
}

/// The URDF of `robot`'s open tree and its closures, assembled at `reference` (all joint angles
/// 0 there); `point_radius` as [`super::MjcfOptions::point_radius`].
///
/// # Errors
/// [`ModelError::Invalid`] for a `point_radius` not in (0, 1] m.
pub fn urdf(
    robot: &Robot,
    reference: &GeneralState,
    point_radius: f64,
) -> Result<Urdf, ModelError> {
    super::MjcfOptions {
        point_radius,
        ..super::MjcfOptions::default()
    }
    .validate()?;
    let r = point_radius;
    let q = reference.q();
    let pose = reference.pose();
    let links = robot.links();
    let name = escape(&robot.params().name);
    let mut x = format!(
        "<?xml version=\"1.0\"?>\n<!-- Written by gantry-tau (docs/export.md): the open tree; the loop closures are in the companion JSON. -->\n<robot name=\"{name}\">\n  <link name=\"world\"/>\n"
    );
    let mut reference_values = Vec::new();
    let mut rotations = [Rot3::identity(); 6];
    for (i, t) in robot.tracks().iter().enumerate() {
        let n = i + 1;
        let _ = writeln!(
            x,
            "  <link name=\"cart{n}\">{}</link>",
            inertial(
                t.cart_mass,
                &Vec3::zeros(),
                &(Mat3::identity() * sphere(t.cart_mass, r))
            )
        );
        let _ = writeln!(
            x,
            "  <joint name=\"cart{n}\" type=\"prismatic\"><parent link=\"world\"/><child link=\"cart{n}\"/>{}<axis xyz=\"{} {} {}\"/><limit lower=\"{}\" upper=\"{}\" effort=\"1e6\" velocity=\"100\"/></joint>",
            origin(&t.origin, &Rot3::identity()),
            num(t.unit.x),
            num(t.unit.y),
            num(t.unit.z),
            num(t.scale * t.stroke[0]),
            num(t.scale * t.stroke[1]),
        );
        reference_values.push((format!("cart{n}"), t.scale * q[i]));
        for (k, l) in links.iter().enumerate() {
            if l.chain != i {
                continue;
            }
            let m = k + 1;
            rotations[k] = link_rotation(&reference.links().delta[k]);
            let _ = writeln!(
                x,
                "  <link name=\"link{m}\">{}</link>",
                inertial(
                    l.mass,
                    &Vec3::new(0.0, 0.0, 0.5 * l.length),
                    &(Mat3::identity() * sphere(l.mass, r))
                )
            );
            // The cart joint in the cart frame (world-aligned, at the cart reference point).
            spherical(
                &mut x,
                &format!("link{m}"),
                &format!("cart{n}"),
                &format!("link{m}"),
                &l.cart_joint,
                &rotations[k],
            );
        }
    }
    let plate = robot.plate();
    let b0 = links[0].plate_joint;
    let plate_in_link = rotations[0].inverse() * pose.rotation;
    let _ = writeln!(
        x,
        "  <link name=\"plate\">{}</link>",
        inertial(
            plate.mass,
            &(plate.com - b0),
            &plate_inertia(&plate.inertia, plate.mass, r)
        )
    );
    spherical(
        &mut x,
        "plate",
        "link1",
        "plate",
        &Vec3::new(0.0, 0.0, links[0].length),
        &plate_in_link,
    );
    let _ = writeln!(
        x,
        "  <link name=\"tcp\"/>\n  <joint name=\"tcp\" type=\"fixed\"><parent link=\"plate\"/><child link=\"tcp\"/>{}</joint>\n</robot>",
        origin(&(plate.tcp - b0), &Rot3::identity())
    );
    for k in 0..6 {
        for a in ["x", "y", "z"] {
            reference_values.push((format!("link{}_{a}", k + 1), 0.0));
        }
    }
    for a in ["x", "y", "z"] {
        reference_values.push((format!("plate_{a}"), 0.0));
    }
    let closures: Vec<Closure> = (1..6)
        .map(|k| Closure {
            name: format!("loop{}", k + 1),
            frame1: format!("link{}", k + 1),
            point1_m: Vec3::new(0.0, 0.0, links[k].length).into(),
            frame2: "plate",
            point2_m: (links[k].plate_joint - b0).into(),
        })
        .collect();
    let companion = Companion {
        robot: &robot.params().name,
        closures,
        reference: Ordered(reference_values),
        cart_scale: robot.tracks().iter().map(|t| t.scale).collect(),
    };
    let mut json = serde_json::to_string_pretty(&companion)
        .map_err(|e| ModelError::invalid("robot", format!("cannot be written as JSON: {e}")))?;
    json.push('\n');
    Ok(Urdf {
        urdf: x,
        closures: json,
    })
}

/// The companion JSON of [`urdf()`] (see [`Urdf::closures`]), written by `serde_json`.
#[derive(Serialize)]
struct Companion<'a> {
    robot: &'a str,
    closures: Vec<Closure>,
    reference: Ordered,
    cart_scale: Vec<f64>,
}

/// One point constraint: `point1_m` in `frame1` coincides with `point2_m` in `frame2` (m).
#[derive(Serialize)]
struct Closure {
    name: String,
    frame1: String,
    point1_m: [f64; 3],
    frame2: &'static str,
    point2_m: [f64; 3],
}

/// `{joint: value}` in the order of the tree.
struct Ordered(Vec<(String, f64)>);

impl Serialize for Ordered {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (joint, value) in &self.0 {
            map.serialize_entry(joint, value)?;
        }
        map.end()
    }
}
