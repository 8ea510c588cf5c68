//! `export::mjcf`: the XML's bodies close the six loops at the reference configuration, the
//! coordinates and gears are the documented ones, bad options are refused. (MuJoCo's dynamics
//! of it: `crates/gantry-tau-py/tests/test_mjcf.py`.)

use gantry_tau::ModelError;
use gantry_tau::export::{MjcfOptions, mjcf};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::Vec3;
use gantry_tau::robot::samples;
use nalgebra::{Quaternion, UnitQuaternion};

/// The numbers of attribute `attr` of the element whose `name` is `name` and tag is `tag`.
fn attr(xml: &str, tag: &str, name: &str, attr: &str) -> Vec<f64> {
    let start = xml
        .find(&format!("<{tag} name=\"{name}\""))
        .unwrap_or_else(|| panic!("<{tag} name=\"{name}\">"));
    let element = &xml[start..start + xml[start..].find('>').expect("closed")];
    let key = format!(" {attr}=\"");
    let from = element
        .find(&key)
        .unwrap_or_else(|| panic!("{attr} of {name}"))
        + key.len();
    let text = &element[from..from + element[from..].find('"').expect("quoted")];
    text.split_whitespace()
        .map(|v| v.parse().expect("a number"))
        .collect()
}

fn v3(v: &[f64]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

fn quat(v: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(v[0], v[1], v[2], v[3]))
}

#[test]
fn the_bodies_close_the_loops_at_the_reference() {
    for robot in [
        samples::lth_prototype(),
        samples::sec2d_test(),
        samples::ideal(),
    ] {
        let q = Vec3::new(1.1, 0.9, 1.3);
        let state = general::forward(&robot, &q, &mut Workspace::default()).expect("assembles");
        let xml = mjcf(&robot, &state, &MjcfOptions::default()).expect("valid options");
        let plate_pos = v3(&attr(&xml, "body", "plate", "pos"));
        let plate_rot = quat(&attr(&xml, "body", "plate", "quat"));
        assert!((plate_pos - state.pose().position).norm() < 1e-15);
        assert!(
            (plate_rot.to_rotation_matrix().matrix() - state.pose().rotation.matrix()).norm()
                < 1e-15
        );
        for (i, t) in robot.tracks().iter().enumerate() {
            let n = i + 1;
            let cart = v3(&attr(&xml, "body", &format!("cart{n}"), "pos"));
            assert!((cart - t.point(q[i])).norm() < 1e-15);
            // MuJoCo's coordinate is the travel s q; the motor's gear makes its control τ.
            let r = attr(&xml, "joint", &format!("cart{n}"), "ref")[0];
            assert!((r - t.scale * q[i]).abs() < 1e-15);
            let gear = attr(&xml, "motor", &format!("cart{n}"), "gear")[0];
            assert!((gear * t.scale - 1.0).abs() < 1e-15);
        }
        for (k, l) in robot.links().iter().enumerate() {
            let m = k + 1;
            let cart = v3(&attr(&xml, "body", &format!("cart{}", l.chain + 1), "pos"));
            let at = v3(&attr(&xml, "body", &format!("link{m}"), "pos"));
            let rot = quat(&attr(&xml, "body", &format!("link{m}"), "quat"));
            let end = v3(&attr(&xml, "site", &format!("link{m}_end"), "pos"));
            let joint = v3(&attr(&xml, "site", &format!("plate_joint{m}"), "pos"));
            let link_end = cart + at + rot * end;
            let plate_end = plate_pos + plate_rot * joint;
            assert!(
                (link_end - plate_end).norm() < 1e-12,
                "{} link {m}",
                robot.params().name
            );
            assert_eq!(end[2], l.length);
        }
    }
}

#[test]
fn masses_and_bad_options() {
    let robot = samples::sec2d_test();
    let state = general::forward(&robot, &Vec3::new(1.0, 1.0, 1.0), &mut Workspace::default())
        .expect("assembles");
    let xml = mjcf(&robot, &state, &MjcfOptions::default()).expect("valid");
    let masses: f64 = xml
        .split("mass=\"")
        .skip(1)
        .map(|s| {
            s[..s.find('"').expect("quoted")]
                .parse::<f64>()
                .expect("number")
        })
        .sum();
    let expected = robot.tracks().iter().map(|t| t.cart_mass).sum::<f64>()
        + robot.links().iter().map(|l| l.mass).sum::<f64>()
        + robot.plate().mass;
    assert!((masses - expected).abs() < 1e-12 * expected);
    for (options, field) in [
        (
            MjcfOptions {
                point_radius: 0.0,
                ..MjcfOptions::default()
            },
            "point_radius",
        ),
        (
            MjcfOptions {
                timestep: f64::NAN,
                ..MjcfOptions::default()
            },
            "timestep",
        ),
        (
            MjcfOptions {
                impedance: 1.0,
                ..MjcfOptions::default()
            },
            "impedance",
        ),
        (
            MjcfOptions {
                solver_iterations: 0,
                ..MjcfOptions::default()
            },
            "solver_iterations",
        ),
    ] {
        let err = mjcf(&robot, &state, &options).expect_err("refused");
        assert!(
            matches!(&err, ModelError::Invalid { field: f, .. } if f == field),
            "{err}"
        );
    }
    // The robot's name is escaped in the attribute.
    let mut params = robot.params().clone();
    params.name = "a<b>&\"c\"".into();
    let odd = gantry_tau::robot::Robot::new(params).expect("any name");
    let xml = mjcf(&odd, &state, &MjcfOptions::default()).expect("valid");
    assert!(xml.contains("model=\"a&lt;b&gt;&amp;&quot;c&quot;\""));
}

/// `xyz` and `rpy` of the origin of joint `name`.
fn joint_origin(xml: &str, name: &str) -> (Vec3, gantry_tau::math::Rot3) {
    let start = xml
        .find(&format!("<joint name=\"{name}\""))
        .unwrap_or_else(|| panic!("joint {name}"));
    let element = &xml[start..start + xml[start..].find("</joint>").expect("closed")];
    let o = &element[element.find("<origin").expect("origin")..];
    let read = |key: &str| -> Vec<f64> {
        let from = o.find(&format!("{key}=\"")).expect("attribute") + key.len() + 2;
        o[from..from + o[from..].find('"').expect("quoted")]
            .split_whitespace()
            .map(|v| v.parse().expect("number"))
            .collect()
    };
    let (xyz, rpy) = (read("xyz"), read("rpy"));
    (
        v3(&xyz),
        gantry_tau::math::Rot3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

#[test]
fn the_urdf_tree_closes_the_listed_loops_at_the_reference() {
    for robot in [samples::lth_prototype(), samples::sec2d_test()] {
        let q = Vec3::new(0.9, 1.2, 1.0);
        let state = general::forward(&robot, &q, &mut Workspace::default()).expect("assembles");
        let u = gantry_tau::export::urdf(&robot, &state, 1e-3).expect("valid");
        let closures: serde_json::Value = serde_json::from_str(&u.closures).expect("JSON");
        // Link frames at the reference (every revolute angle 0).
        let frame = |k: usize| {
            let l = &robot.links()[k];
            let t = &robot.tracks()[l.chain];
            let (cart, _) = joint_origin(&u.urdf, &format!("cart{}", l.chain + 1));
            let value = closures["reference"][format!("cart{}", l.chain + 1)]
                .as_f64()
                .expect("reference");
            let (at, rot) = joint_origin(&u.urdf, &format!("link{}_x", k + 1));
            (cart + t.unit * value + at, rot)
        };
        let (a1, r1) = frame(0);
        let (at, rp) = joint_origin(&u.urdf, "plate_x");
        let (plate_pos, plate_rot) = (a1 + r1 * at, r1 * rp);
        assert!((plate_rot.matrix() - state.pose().rotation.matrix()).norm() < 1e-12);
        let b0 = robot.links()[0].plate_joint;
        assert!((plate_pos - state.pose().position - state.pose().rotation * b0).norm() < 1e-12);
        let (tcp_at, _) = joint_origin(&u.urdf, "tcp");
        assert!((plate_pos + plate_rot * tcp_at - state.tcp(&robot)).norm() < 1e-12);
        let list = closures["closures"].as_array().expect("closures");
        assert_eq!(list.len(), 5);
        for c in list {
            let k: usize = c["frame1"].as_str().expect("name")[4..]
                .parse()
                .expect("link{k}");
            let p = |key: &str| -> Vec3 {
                let a = c[key].as_array().expect("point");
                Vec3::new(
                    a[0].as_f64().unwrap(),
                    a[1].as_f64().unwrap(),
                    a[2].as_f64().unwrap(),
                )
            };
            let (a, r) = frame(k - 1);
            let gap = (a + r * p("point1_m")) - (plate_pos + plate_rot * p("point2_m"));
            assert!(
                gap.norm() < 1e-12,
                "{} loop {k}: {gap}",
                robot.params().name
            );
        }
    }
}

/// `robot` renamed `name` (validated as a robot file would be).
fn named(name: &str) -> Result<gantry_tau::robot::Robot, ModelError> {
    let mut p = samples::lth_prototype().params().clone();
    p.name = name.to_owned();
    gantry_tau::robot::Robot::new(p)
}

#[test]
fn a_robot_name_with_a_control_character_or_a_noncharacter_is_refused() {
    for bad in [
        "a\u{0}b",
        "tab\there",
        "new\nline",
        "cr\r",
        "\u{1b}[31m",
        "del\u{7f}",
        "nel\u{85}",
        "\u{9f}",
        "\u{fffe}",
        "x\u{ffff}",
        "\u{fdd0}",
        "\u{1fffe}",
        "\u{10ffff}",
    ] {
        match named(bad) {
            Err(ModelError::Invalid { field, reason }) => {
                assert_eq!(field, "name", "{bad:?}");
                assert!(reason.contains("control characters"), "{reason}");
            }
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    for good in [
        "",
        " ",
        "lth-prototype",
        "a b",
        "日本語 🤖",
        "\u{fffd}",
        "\u{e000}",
    ] {
        named(good).unwrap_or_else(|e| panic!("{good:?}: {e}"));
    }
}

#[test]
fn the_exports_are_well_formed_xml_and_json_for_names_with_every_special_character() {
    let specials = [
        r#"<robot name="x">"#,
        "a & b; &amp; &#10; &lt;",
        "quotes \" and ' and `",
        "]]> -- <!-- <![CDATA[ x ]]> ?>",
        "back\\slash \\\" \\u0000 {}[],:",
        "  leading and trailing  ",
        "é ß 日本語 🤖 \u{200b} \u{fffd} \u{e000}",
        "",
    ];
    let all: String = specials.concat();
    for name in specials.iter().copied().chain([all.as_str()]) {
        let robot = named(name).unwrap_or_else(|e| panic!("{name:?}: {e}"));
        let state = general::forward(&robot, &Vec3::new(1.0, 1.2, 1.1), &mut Workspace::default())
            .expect("assembles");
        let xml = mjcf(&robot, &state, &MjcfOptions::default()).expect("mjcf");
        let doc = roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("{name:?}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "mujoco");
        assert_eq!(doc.root_element().attribute("model"), Some(name));
        let u = gantry_tau::export::urdf(&robot, &state, 1e-3).expect("urdf");
        let doc = roxmltree::Document::parse(&u.urdf).unwrap_or_else(|e| panic!("{name:?}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "robot");
        assert_eq!(doc.root_element().attribute("name"), Some(name));
        let json: serde_json::Value =
            serde_json::from_str(&u.closures).unwrap_or_else(|e| panic!("{name:?}: {e}"));
        assert_eq!(json["robot"], name);
        assert_eq!(json["closures"].as_array().map(Vec::len), Some(5));
        assert_eq!(
            json["reference"].as_object().map(|m| m.len()),
            Some(3 + 18 + 3)
        );
    }
}
