//! `gantry-tau export --format mjcf`: a well-formed MuJoCo model with the robot's bodies, loops
//! and motors (MuJoCo itself loads it in the Python suite, `crates/gantry-tau-py/tests/`).

use crate::util::{gantry, json};

/// The element names of `xml` in document order, checking that it is well formed: every start
/// tag closed by its end tag in order, attributes quoted, comments closed.
fn elements(xml: &str) -> Vec<String> {
    let mut open: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        assert!(
            rest[..start].trim().is_empty() || !open.is_empty(),
            "text outside the root element"
        );
        rest = &rest[start..];
        if let Some(comment) = rest.strip_prefix("<!--") {
            let end = comment.find("-->").expect("comment closed");
            rest = &comment[end + 3..];
            continue;
        }
        let end = rest.find('>').expect("tag closed");
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                open.pop().as_deref(),
                Some(name.trim()),
                "end tag </{name}>"
            );
            continue;
        }
        let empty = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name = body
            .split_whitespace()
            .next()
            .expect("element name")
            .to_owned();
        assert_eq!(
            body.matches('"').count() % 2,
            0,
            "attributes quoted in <{body}>"
        );
        for attr in body.split('"').step_by(2).skip(1) {
            let attr = attr.trim();
            assert!(
                attr.is_empty() || attr.ends_with('='),
                "attribute `{attr}` in <{body}>"
            );
        }
        names.push(name.clone());
        if !empty {
            open.push(name);
        }
    }
    assert!(open.is_empty(), "unclosed elements {open:?}");
    assert!(rest.trim().is_empty(), "text after the root element");
    names
}

fn count(names: &[String], name: &str) -> usize {
    names.iter().filter(|n| *n == name).count()
}

#[test]
fn mjcf_is_well_formed_with_the_robot_s_elements() {
    for robot in ["lth-prototype", "sec2d-test", "ideal"] {
        let out = gantry()
            .args(["export", "--format", "mjcf", "--robot", robot])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let xml = String::from_utf8(out.stdout).unwrap();
        let names = elements(&xml);
        assert_eq!(names[0], "mujoco");
        // Three carts, six links, the plate; a slide joint per cart, a ball per link, a free
        // plate; six loops closed; a motor per cart; the TCP and the 2 × 6 loop sites.
        assert_eq!(count(&names, "body"), 10, "{robot}");
        assert_eq!(xml.matches("type=\"slide\"").count(), 3);
        assert_eq!(xml.matches("type=\"ball\"").count(), 6);
        assert_eq!(count(&names, "freejoint"), 1);
        assert_eq!(count(&names, "connect"), 6);
        assert_eq!(count(&names, "motor"), 3);
        assert_eq!(count(&names, "site"), 13);
        assert_eq!(count(&names, "inertial"), 10);
        assert!(xml.contains("<site name=\"tcp\""));
        assert!(xml.contains(&format!("<mujoco model=\"{robot}\">")));
    }
}

#[test]
fn mjcf_to_a_file_with_json_and_a_reference_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("robot.xml");
    let v = json(&[
        "export",
        "--robot",
        "sec2d-test",
        "--q",
        "1.0,1.3,0.9",
        "--out",
        file.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["format"], "mjcf");
    assert_eq!(v["robot"], "sec2d-test");
    assert_eq!(v["q_m"][1].as_f64(), Some(1.3));
    let xml = std::fs::read_to_string(&file).unwrap();
    elements(&xml);
    // MuJoCo's cart coordinate is the travel s q (m): `ref` is it at the reference q.
    assert!(xml.contains("type=\"slide\""));
}

#[test]
fn mjcf_refuses_an_unreachable_reference_and_a_bad_radius() {
    let out = gantry().args(["export", "--q", "40,0,0"]).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("reference configuration"), "{err}");
    let out = gantry()
        .args(["export", "--point-radius=-1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("point_radius"),
        "{err}"
    );
    let out = gantry().args(["export", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn urdf_is_well_formed_and_lists_the_five_other_closures() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("robot.urdf");
    let v = json(&[
        "export",
        "--format",
        "urdf",
        "--robot",
        "sec2d-test",
        "--out",
        file.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["format"], "urdf");
    let closures_file = dir.path().join("robot.closures.json");
    assert_eq!(v["closures"].as_str(), closures_file.to_str());
    let xml = std::fs::read_to_string(&file).unwrap();
    let names = elements(xml.trim_start_matches("<?xml version=\"1.0\"?>"));
    assert_eq!(names[0], "robot");
    // world, 3 carts, 6 links with 2 intermediate links each, the plate with 2, the TCP.
    assert_eq!(count(&names, "link"), 1 + 3 + 6 * 3 + 3 + 1);
    assert_eq!(count(&names, "joint"), 3 + 6 * 3 + 3 + 1);
    assert_eq!(xml.matches("type=\"prismatic\"").count(), 3);
    assert_eq!(xml.matches("type=\"continuous\"").count(), 21);
    assert_eq!(count(&names, "inertial"), 3 + 6 + 1);
    let closures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&closures_file).unwrap()).unwrap();
    let list = closures["closures"].as_array().unwrap();
    assert_eq!(list.len(), 5);
    assert!(list.iter().all(|c| c["frame2"] == "plate"));
    assert_eq!(closures["reference"].as_object().unwrap().len(), 3 + 21);
    assert_eq!(closures["cart_scale"].as_array().unwrap().len(), 3);
    let out = gantry()
        .args(["export", "--format", "urdf"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
}
