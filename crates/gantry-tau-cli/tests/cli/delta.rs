//! The front-ends on the linear delta (`--robot linear-delta`, 2-2-2, printer-sized): every
//! command that takes a robot runs on it with its defaults, placed by the robot instead of the
//! Gantry-Tau's 4 m scale, and says what a delta is (three vertical towers, two rods each).

use std::path::Path;

use serde_json::Value;

use crate::util::{gantry, json, vec3};

/// The delta's rods, m, and the Gantry-Tau link length the defaults are scaled by.
const ROD: f64 = 0.27;
const GANTRY_TAU_LINK: f64 = 2.06;

/// `s` of a path.
fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The start tags `<name …>` of `xml` (their text between `<name` and `>`).
fn tags<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let open = format!("<{name} ");
    xml.match_indices(&open)
        .map(|(i, _)| {
            let rest = &xml[i + open.len()..];
            &rest[..rest.find('>').unwrap()]
        })
        .collect()
}

/// The value of attribute `key` of a start tag.
fn attr<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let k = format!("{key}=\"");
    tag.match_indices(&k)
        .find(|(i, _)| *i == 0 || tag.as_bytes()[i - 1] == b' ')
        .map(|(i, _)| {
            let rest = &tag[i + k.len()..];
            &rest[..rest.find('"').unwrap()]
        })
}

/// Numbers separated by spaces.
fn numbers(text: &str) -> Vec<f64> {
    text.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn robot_check_shows_three_vertical_towers_of_equal_rods() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("delta.toml");
    let shown = gantry()
        .args(["robot", "show", "linear-delta"])
        .output()
        .unwrap();
    assert!(shown.status.success());
    std::fs::write(&file, &shown.stdout).unwrap();
    let check = json(&["robot", "check", s(&file), "--json"]);
    assert_eq!(check["robot"], "linear-delta");
    let chains = check["chains"].as_array().unwrap();
    assert_eq!(chains.len(), 3);
    for c in chains {
        assert!((c["length_m"].as_f64().unwrap() - ROD).abs() < 1e-12, "{c}");
        assert_eq!(vec3(&c["direction"]), [0.0, 0.0, 1.0], "{c}");
    }
    assert_eq!(check["parallelogram_clusters"], true);
}

#[test]
fn the_mjcf_has_three_vertical_slides_with_two_rods_each_at_the_delta_s_size() {
    let dir = tempfile::tempdir().unwrap();
    let xml_path = dir.path().join("delta.xml");
    let out = json(&[
        "export",
        "--robot",
        "linear-delta",
        "--out",
        s(&xml_path),
        "--json",
    ]);
    // The reference configuration: every carriage at mid-stroke, the nozzle on the axis.
    assert!(
        vec3(&out["q_m"]).iter().all(|q| (q - 0.35).abs() < 1e-12),
        "{out}"
    );
    let tcp = vec3(&out["tcp_m"]);
    assert!(tcp[0].abs() < 1e-12 && tcp[1].abs() < 1e-12, "{tcp:?}");
    let xml = std::fs::read_to_string(&xml_path).unwrap();
    let joints = tags(&xml, "joint");
    let slides: Vec<&&str> = joints
        .iter()
        .filter(|j| attr(j, "type") == Some("slide"))
        .collect();
    assert_eq!(slides.len(), 3, "{slides:?}");
    for j in &slides {
        assert_eq!(attr(j, "axis"), Some("0 0 1"), "{j}");
        assert_eq!(numbers(attr(j, "range").unwrap()), [0.05, 0.65], "{j}");
    }
    let balls = joints
        .iter()
        .filter(|j| attr(j, "type") == Some("ball"))
        .count();
    assert_eq!(balls, 6);
    // Two rods in each carriage's body: the link bodies nest in the cart bodies.
    for (cart, links) in [(1, [1, 2]), (2, [3, 4]), (3, [5, 6])] {
        let start = xml.find(&format!("<body name=\"cart{cart}\"")).unwrap();
        let end = start + xml[start..].find("\n    </body>").unwrap();
        let body = &xml[start..end];
        // The cart's own start tag and its two rods'.
        assert_eq!(tags(body, "body").len(), 3, "cart {cart}");
        for k in links {
            assert!(
                body.contains(&format!("<body name=\"link{k}\"")),
                "link {k}"
            );
        }
    }
    assert_eq!(tags(&xml, "connect").len(), 6);
    assert_eq!(tags(&xml, "motor").len(), 3);
    // The drawn sizes follow the robot: 16 cm cart boxes would swallow the 5 cm rod pairs.
    let boxes: Vec<Vec<f64>> = tags(&xml, "geom")
        .iter()
        .filter(|g| attr(g, "type") == Some("box"))
        .map(|g| numbers(attr(g, "size").unwrap()))
        .collect();
    assert_eq!(boxes.len(), 3);
    let scale = ROD / GANTRY_TAU_LINK;
    for b in &boxes {
        assert!((b[0] - 0.08 * scale).abs() < 1e-12, "{b:?}");
    }
    // … and stay the Gantry-Tau's on the Gantry-Tau.
    let gt = dir.path().join("gt.xml");
    assert!(
        gantry()
            .args(["export", "--out", s(&gt)])
            .output()
            .unwrap()
            .status
            .success()
    );
    let gt = std::fs::read_to_string(&gt).unwrap();
    assert!(gt.contains("<geom type=\"box\" size=\"0.08 0.08 0.04\""));
}

#[test]
fn the_urdf_has_three_vertical_prismatic_joints_and_five_closures() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("delta.urdf");
    let out = gantry()
        .args([
            "export",
            "--format",
            "urdf",
            "--robot",
            "linear-delta",
            "--out",
        ])
        .arg(&urdf)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&urdf).unwrap();
    let prismatic: Vec<&str> = tags(&text, "joint")
        .into_iter()
        .filter(|j| attr(j, "type") == Some("prismatic"))
        .collect();
    assert_eq!(prismatic.len(), 3);
    assert_eq!(
        text.matches("<axis xyz=\"0 0 1\"/><limit lower=\"0.05\"")
            .count(),
        3
    );
    // Each rod's first revolute joint hangs from its carriage: two per cart.
    for cart in 1..=3 {
        let parent = format!("<parent link=\"cart{cart}\"/>");
        assert_eq!(text.matches(&parent).count(), 2, "cart {cart}");
    }
    let closures: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("delta.closures.json")).unwrap(),
    )
    .unwrap();
    let loops = closures["closures"].as_array().unwrap();
    assert_eq!(loops.len(), 5);
    for l in loops {
        assert_eq!(vec3(&l["point1_m"]), [0.0, 0.0, ROD], "{l}");
    }
}

#[test]
fn workspace_sweeps_the_box_of_the_delta_s_reach() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ws");
    let w = json(&[
        "workspace",
        "--robot",
        "linear-delta",
        "--n",
        "11",
        "--json",
        "--out",
        s(&out),
    ]);
    let b = w["box_m"].as_array().unwrap();
    let (lo, hi) = (vec3(&b[0]), vec3(&b[1]));
    // Printer-sized: 0.6 m of carriage travel (and 5 % on each side) in z, about the axis in x.
    assert!((hi[2] - lo[2] - 0.66).abs() < 1e-9, "{lo:?} {hi:?}");
    assert!((lo[0] + hi[0]).abs() < 1e-9 && hi[0] < 0.2, "{lo:?} {hi:?}");
    let fraction = w["reachable_fraction"].as_f64().unwrap();
    assert!(fraction > 0.2 && fraction < 0.8, "{fraction}");
    // Every stroke is used over its whole length somewhere in the box.
    for (range, stroke) in w["cart_range_m"]
        .as_array()
        .unwrap()
        .iter()
        .zip(w["stroke_m"].as_array().unwrap())
    {
        let (r, st) = (range.as_array().unwrap(), stroke.as_array().unwrap());
        assert!(
            r[0].as_f64().unwrap() - st[0].as_f64().unwrap() < 0.05,
            "{r:?}"
        );
        assert!(
            st[1].as_f64().unwrap() - r[1].as_f64().unwrap() < 0.05,
            "{r:?}"
        );
    }
    for view in ["workspace_slice", "workspace_xz", "workspace_yz"] {
        assert!(out.join(format!("{view}.png")).exists(), "{view}");
    }
    // The Gantry-Tau keeps its box.
    let gt = json(&[
        "workspace",
        "--n",
        "3",
        "--json",
        "--out",
        s(&dir.path().join("gt")),
    ]);
    let b = gt["box_m"].as_array().unwrap();
    assert_eq!(
        (vec3(&b[0]), vec3(&b[1])),
        ([-0.5, 1.2, -1.8], [2.5, 3.4, 0.2])
    );
}

#[test]
fn robot_show_plot_draws_the_delta() {
    let dir = tempfile::tempdir().unwrap();
    let out = gantry()
        .args(["robot", "show", "linear-delta", "--plot"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(dir.path().join("robot.svg")).unwrap();
    assert!(svg.contains("linear-delta: q = (0.350, 0.350, 0.350) m"));
    for chain in 1..=3 {
        assert!(
            svg.contains(&format!("links, chain {chain}")),
            "chain {chain}"
        );
    }
    assert!(dir.path().join("robot.png").exists());
}

#[test]
fn simulate_and_plan_follow_the_delta_s_home_pose_and_size() {
    // The default helix (with the calibrated controller model on a campaign of the delta).
    let sim = json(&[
        "simulate",
        "--robot",
        "linear-delta",
        "--duration",
        "3",
        "--json",
    ]);
    assert_eq!(sim["model_robot"], "calibrated-on-plant");
    let tcp = sim["summary"]["tcp_error_rms_mm"].as_f64().unwrap();
    assert!(tcp < 0.05, "{tcp} mm");
    // A point-to-point move with the PID alone, tuned for the delta's carriages (the 30 kg
    // tuning of the Gantry-Tau diverges within 0.1 s on them).
    let p2p = json(&[
        "simulate",
        "--robot",
        "linear-delta",
        "--model-robot",
        "linear-delta",
        "--trajectory",
        "point-to-point",
        "--feedforward",
        "none",
        "--json",
    ]);
    let err = p2p["summary"]["cart_error_max_total_mm"].as_f64().unwrap();
    assert!(err > 0.0 && err < 5.0, "{err} mm");
    // The planned helix: two turns of the paper's helix scaled by the rod length.
    let dir = tempfile::tempdir().unwrap();
    let plan = json(&[
        "plan",
        "--robot",
        "linear-delta",
        "--json",
        "--out",
        s(dir.path()),
    ]);
    let k = ROD / GANTRY_TAU_LINK;
    let turn = (std::f64::consts::TAU * 0.2 * k).hypot(0.1 * k);
    let length = plan["length_m"].as_f64().unwrap();
    assert!(
        (length - 2.0 * turn).abs() < 1e-6 * turn,
        "{length} vs {}",
        2.0 * turn
    );
    let trajectory = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    assert!(trajectory.lines().count() > 100);
}

#[test]
fn identification_recovers_the_cluster_of_two_rods_on_each_carriage() {
    let dir = tempfile::tempdir().unwrap();
    // The plant: heavier rods on carriage 1 (2 × 0.02 kg), a heavier carriage 2, friction.
    let shown = gantry()
        .args(["robot", "show", "linear-delta"])
        .output()
        .unwrap();
    let text = String::from_utf8(shown.stdout).unwrap();
    let mut plant = String::new();
    let mut link = 0;
    let mut track = 0;
    for line in text.lines() {
        if line == "[[links]]" {
            link += 1;
        }
        if line == "[[tracks]]" {
            track += 1;
        }
        if link <= 2 && line == "mass = 0.015" && link > 0 {
            plant.push_str("mass = 0.02\n");
        } else if track == 2 && link == 0 && line == "cart_mass = 0.15" {
            plant.push_str("cart_mass = 0.2\n");
        } else {
            plant.push_str(line);
            plant.push('\n');
        }
    }
    plant.push_str("\n[friction]\nviscous = [0.5, 0.5, 0.5]\ncoulomb = [0.2, 0.2, 0.2]\n");
    let plant = plant.replace("name = \"linear-delta\"", "name = \"delta-plant\"");
    let plant_file = dir.path().join("plant.toml");
    std::fs::write(&plant_file, plant).unwrap();
    let design = json(&[
        "identify",
        "design",
        "--robot",
        "linear-delta",
        "--duration",
        "10",
        "--json",
    ]);
    // Centred on the delta (the paper's helix, placed there, is its comparison).
    assert!(design["helix_condition_number"].as_f64().is_some());
    let log = dir.path().join("log");
    let out = gantry()
        .args(["simulate", "--robot", "linear-delta", "--plant"])
        .arg(&plant_file)
        .args([
            "--model-robot",
            "linear-delta",
            "--trajectory",
            "excitation",
            "--duration",
            "10",
            "--force-noise",
            "0.01",
            "--log-every",
            "1",
            "--out",
        ])
        .arg(&log)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let identified = dir.path().join("identified.toml");
    let id = json(&[
        "identify",
        "--data",
        s(&log.join("simulation.csv")),
        "--robot",
        "linear-delta",
        "--force-noise",
        "0.01",
        "--consistent",
        "--json",
        "--out",
        s(&identified),
    ]);
    // The plate keeps its orientation: its first moment is not identifiable, the rest is.
    assert_eq!(id["rank"], 16, "{id}");
    assert!(id["unidentifiable"].is_null(), "{id}");
    let base = id["base"].as_array().unwrap();
    let value = |name: &str| {
        base.iter()
            .find(|b| b["name"] == name)
            .unwrap_or_else(|| panic!("no base parameter {name}: {id}"))["estimate"]
            .as_f64()
            .unwrap()
    };
    // One cluster per carriage, each its two rods.
    for (name, truth) in [("m_a1", 0.04), ("m_a2", 0.03), ("m_a3", 0.03)] {
        assert!((value(name) - truth).abs() < 2e-3, "{name} {}", value(name));
    }
    assert!((value("m_c2") - 0.2).abs() < 2e-3, "{}", value("m_c2"));
    assert!((value("b_1") - 0.5).abs() < 0.02, "{}", value("b_1"));
    // The robot file: the cluster's mass split over its two rods in the prior's proportion.
    let robot = std::fs::read_to_string(&identified).unwrap();
    let masses: Vec<f64> = robot
        .split("[[links]]")
        .skip(1)
        .map(|l| {
            let line = l.lines().find(|x| x.starts_with("mass = ")).unwrap();
            line["mass = ".len()..].parse().unwrap()
        })
        .collect();
    assert_eq!(masses.len(), 6);
    for pair in masses.chunks(2) {
        assert!((pair[0] - pair[1]).abs() < 1e-12, "{masses:?}");
    }
    assert!((masses[0] - 0.02).abs() < 1e-3, "{masses:?}");
}

#[test]
fn a_campaign_and_its_calibration_run_on_the_delta() {
    let dir = tempfile::tempdir().unwrap();
    let cam = dir.path().join("cam");
    let c = json(&[
        "campaign",
        "--robot",
        "linear-delta",
        "--json",
        "--out",
        s(&cam),
    ]);
    assert_eq!(c["poses"], 779);
    assert_eq!(c["skipped"], 0);
    let cal = json(&[
        "calibrate",
        "--data",
        s(&cam.join("measurements.csv")),
        "--robot",
        "linear-delta",
        "--model",
        "nonparallel",
        "--json",
    ]);
    let np = &cal["nonparallel"];
    let mean = np["validation"]["mean_mm"].as_f64().unwrap();
    // The tracker's 25 µm noise, not a model error.
    assert!(mean < 0.1, "{mean} mm");
    for c in np["parameters"]["chains"].as_array().unwrap() {
        assert!((c["length_m"].as_f64().unwrap() - ROD).abs() < 2e-3, "{c}");
    }
}

/// `export --format klipper|rrf`: the ideal delta's values are its geometry (in mm) with nothing
/// left unheld; a Gantry-Tau is refused with the reason.
#[test]
fn firmware_export_of_the_delta_and_refusal_of_a_gantry_tau() {
    let out = gantry()
        .args(["export", "--robot", "linear-delta", "--format", "klipper"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("kinematics: delta"), "{text}");
    assert!(text.contains("delta_radius: 135.000000000"), "{text}");
    assert!(text.contains("arm_length: 270.000000000"), "{text}");
    assert!(text.contains("holds every feature"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("delta.g");
    let v = json(&[
        "export",
        "--robot",
        "linear-delta",
        "--format",
        "rrf",
        "--out",
        s(&file),
        "--json",
    ]);
    assert_eq!(v["format"], "rrf");
    assert!(v["firmware"]["rms_m"].as_f64().unwrap() < 1e-12);
    let g = std::fs::read_to_string(&file).unwrap();
    assert!(
        g.contains("M665 L270.000000000:270.000000000:270.000000000 R135.000000000"),
        "{g}"
    );
    assert!(g.contains("M666 X"), "{g}");
    let out = gantry()
        .args(["export", "--robot", "lth-prototype", "--format", "klipper"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a firmware delta"), "{err}");
}

/// `delta-study`: the comparison with the embedded Klipper results, ours at most half Klipper's
/// error, the exported configuration written; another study has no Klipper rows and says why.
#[test]
fn delta_study_against_klipper() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("printer.cfg");
    let v = json(&["delta-study", "--klipper-out", s(&cfg), "--json"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    let ratio = v["ours_over_klipper"].as_f64().unwrap();
    assert!(ratio <= 0.5, "{ratio}");
    assert!(v["klipper_version"].as_str().unwrap().starts_with('v'));
    let text = std::fs::read_to_string(&cfg).unwrap();
    assert!(
        text.contains("[stepper_c]") && text.contains("tower lean"),
        "{text}"
    );
    let inputs = dir.path().join("inputs.json");
    let v = json(&[
        "delta-study",
        "--seed",
        "7",
        "--klipper-inputs-out",
        s(&inputs),
        "--json",
    ]);
    assert!(v["ours_over_klipper"].is_null());
    assert!(
        v["klipper_note"]
            .as_str()
            .unwrap()
            .contains("tools/klipper_delta.py")
    );
    assert_eq!(v["rows"].as_array().unwrap().len(), 4);
    let written: Value = serde_json::from_str(&std::fs::read_to_string(&inputs).unwrap()).unwrap();
    assert_eq!(written["heights"].as_array().unwrap().len(), 37);
}

/// A user's pipeline: a probe session of bed and gauge-block heights (written by `delta-study`),
/// calibrated with a printer's priors, exported to Klipper with what it cannot hold.
#[test]
fn bed_probe_calibration_and_klipper_export_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let probe = dir.path().join("probe.csv");
    let cal = dir.path().join("cal.toml");
    let cfg = dir.path().join("printer.cfg");
    let priors =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/delta_priors.toml");
    json(&["delta-study", "--probe-out", s(&probe), "--json"]);
    let args = [
        "calibrate-instruments",
        "--robot",
        "linear-delta",
        "--probe",
        s(&probe),
        "--probe-sigma",
        "1e-5",
        "--priors",
        s(&priors),
    ];
    // With the default gauge limit (10 ppm) the blocks' 39 ppm is not enough: refused.
    let out = gantry().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("ppm"));
    let mut with_limit = args.to_vec();
    with_limit.extend(["--gauge-limit", "1e-4", "--out", s(&cal), "--json"]);
    let v = json(&with_limit);
    assert!(
        v["held"].as_array().unwrap().iter().all(|h| h != "scale"),
        "{v}"
    );
    let rms = v["probe"]["rms_m"].as_f64().unwrap();
    assert!(rms < 15e-6, "{rms}");
    let e = json(&[
        "export",
        "--robot",
        s(&cal),
        "--format",
        "klipper",
        "--out",
        s(&cfg),
        "--json",
    ]);
    let note = e["not_represented"].as_str().unwrap();
    assert!(note.contains("tower lean"), "{note}");
    assert!(
        std::fs::read_to_string(&cfg)
            .unwrap()
            .contains("[stepper_a]")
    );
}

/// `campaign --instrument ballbar|probe` on the delta plans its pivots and plates in the
/// delta's own work region (the Gantry-Tau's plans, moved and scaled), and
/// `calibrate-instruments` fits the sessions it writes to about the readings' σ.
#[test]
fn instrument_campaigns_on_the_delta_are_planned_in_its_work_region_and_calibrate() {
    let dir = tempfile::tempdir().unwrap();
    for instrument in ["ballbar", "probe"] {
        let out = dir.path().join(instrument);
        let v = json(&[
            "campaign",
            "--json",
            "--robot",
            "linear-delta",
            "--instrument",
            instrument,
            "--out",
            s(&out),
        ]);
        let file = out.join(format!("{instrument}.csv"));
        assert!(file.exists(), "{v}");
        let mut args = vec![
            "calibrate-instruments".to_owned(),
            "--json".into(),
            "--robot".into(),
            "linear-delta".into(),
            format!("--{instrument}"),
            s(&file).into(),
        ];
        if instrument == "ballbar" {
            let length = v["ballbar_length_m"].as_f64().expect("the bar's length");
            // Scaled to the delta: the Gantry-Tau's 300 mm bar × its links' length ratio.
            assert!(length > 0.02 && length < 0.1, "{length}");
            args.extend(["--ballbar-length".into(), length.to_string()]);
            args.push("--ballbar-length-known".into());
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let c = json(&refs);
        let rms = c[instrument]["rms_m"].as_f64().unwrap();
        assert!(rms < 1.2e-6, "{instrument}: rms {rms:e}");
    }
}
