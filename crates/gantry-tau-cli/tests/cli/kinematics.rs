//! Kinematics, robot, workspace and reproduce commands: exit codes, the JSON forms scripts rely
//! on, error messages.

use crate::util::{gantry, json, vec3};

#[test]
fn ik_then_fk_round_trips_through_the_json_forms() {
    for model in ["parallel", "nonparallel", "general"] {
        for robot in ["lth-prototype", "sec2d-test"] {
            let ik = json(&[
                "ik",
                "--tcp",
                "0.6,2.25,-0.8",
                "--json",
                "--model",
                model,
                "--robot",
                robot,
            ]);
            let q = vec3(&ik["q_m"]);
            let qs = format!("{},{},{}", q[0], q[1], q[2]);
            let fk = json(&[
                "fk", "--q", &qs, "--json", "--model", model, "--robot", robot,
            ]);
            let tcp = vec3(&fk["tcp_m"]);
            for (a, b) in tcp.iter().zip([0.6, 2.25, -0.8]) {
                // Shortest round-trip float printing keeps full precision.
                assert!((a - b).abs() < 1e-10, "{model} {robot}: {tcp:?}");
            }
            assert_eq!(fk.get("plate_rotation").is_some(), model == "general");
        }
    }
}

#[test]
fn ik_all_lists_eight_branches() {
    let v = json(&["ik", "--tcp", "0.75,2.3,-0.7", "--all", "--json"]);
    assert_eq!(v["q_m"].as_array().map(Vec::len), Some(8));
    assert_eq!(v["branches"].as_array().map(Vec::len), Some(8));
}

/// `ik --all --model general` solves each of the eight branches: the rows are distinct, and
/// each row's cart positions and plate pose close the six links of the robot (strokes lifted)
/// and are what the general FK of the robot assembled on that branch returns.
#[test]
fn ik_all_of_the_general_model_gives_eight_distinct_branches_that_round_trip() {
    use gantry_tau::kinematics::{GeneralState, Workspace, general};
    use gantry_tau::math::{Rot3, Vec3};
    use gantry_tau::robot::{AssemblyParams, IkBranch, Robot, samples};
    let v = json(&[
        "ik",
        "--tcp",
        "0.75,2.3,-0.7",
        "--all",
        "--json",
        "--model",
        "general",
        "--robot",
        "sec2d-test",
    ]);
    let tcp = Vec3::new(0.75, 2.3, -0.7);
    let mut p = samples::sec2d_test().params().clone();
    for t in &mut p.tracks {
        t.stroke = [-1e6, 1e6];
    }
    let free = Robot::new(p).unwrap();
    let rows = v["branches"].as_array().expect("branches");
    assert_eq!(rows.len(), 8);
    let mut qs: Vec<Vec3> = Vec::new();
    for row in rows {
        let q = Vec3::from(vec3(&row["q_m"]));
        let rotation = Rot3::from_scaled_axis(Vec3::from(vec3(&row["plate_rotation_vector_rad"])));
        let pose = general::PlatePose {
            position: tcp - rotation * free.plate().tcp,
            rotation,
        };
        // Printed to shortest round-trip precision: the closures hold to round-off.
        let state = GeneralState::new(&free, &q, &pose, 1e-12).expect("q and pose belong together");
        let name = row["branch"].as_str().unwrap();
        let branch: Vec<IkBranch> = name
            .split(',')
            .map(|b| {
                if b == "ahead" {
                    IkBranch::Ahead
                } else {
                    IkBranch::Behind
                }
            })
            .collect();
        let branch = [branch[0], branch[1], branch[2]];
        assert_eq!(general::ik_branch_of(&free, &state), branch, "{name}");
        let assembled = free.with_assembly(AssemblyParams {
            ik_branch: branch,
            fk_solution: general::fk_solution_of(&free, &state),
        });
        let start = general::PlatePose {
            position: pose.position + Vec3::repeat(1e-3),
            ..pose
        };
        let fk = general::forward(&assembled, &q, &mut Workspace::starting_at(&q, &start)).unwrap();
        assert!((fk.tcp(&assembled) - tcp).norm() < 1e-9, "{name}");
        assert!(
            qs.iter().all(|other| (other - q).norm() > 1e-3),
            "{name} printed twice"
        );
        qs.push(q);
    }
}

#[test]
fn unreachable_pose_exits_1_with_the_chain() {
    let out = gantry()
        .args(["ik", "--tcp", "0.75,9.0,-0.7"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unreachable") && err.contains("chain"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "one-line reason: {err}");
}

#[test]
fn malformed_input_exits_2() {
    let out = gantry()
        .args(["ik", "--tcp", "0.75,abc,-0.7"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = gantry()
        .args(["fk", "--q", "1,2,3", "--robot", "no-such-robot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no embedded robot named `no-such-robot`"),
        "{err}"
    );
}

#[test]
fn robot_show_prints_a_file_that_check_accepts() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["lth-prototype", "ideal", "sec2d-test"] {
        let out = gantry().args(["robot", "show", name]).output().unwrap();
        assert!(out.status.success());
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, &out.stdout).unwrap();
        let v = json(&["robot", "check", path.to_str().unwrap(), "--json"]);
        assert_eq!(v["valid"], true);
        assert_eq!(v["parallelogram_clusters"], name != "sec2d-test");
        // The track vector c_i (`Chain::c` in code) keeps its JSON key `direction`.
        let c = &v["chains"][0]["direction"];
        assert_eq!(c.as_array().map(Vec::len), Some(3), "{v}");
        assert!(v["chains"][0].get("c").is_none(), "{v}");
    }
}

#[test]
fn robot_check_names_the_bad_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = gantry()
        .args(["robot", "show", "ideal"])
        .output()
        .unwrap()
        .stdout;
    let text = String::from_utf8(text)
        .unwrap()
        .replacen("length = 2.0632", "length = -2.0632", 1);
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out = gantry()
        .args(["robot", "check", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("links[3].length must be > 0"), "{err}");
}

#[test]
fn batch_ik_writes_one_row_per_input_and_names_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("path.csv");
    std::fs::write(&input, "x,y,z\n0.5,2.2,-0.8\n0.7,2.3,-0.7\n").unwrap();
    let output = dir.path().join("q.csv");
    gantry()
        .args([
            "ik",
            "--csv",
            input.to_str().unwrap(),
            "--out",
            output.to_str().unwrap(),
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(&output).unwrap();
    assert_eq!(text.lines().count(), 3);
    assert!(text.starts_with("x,y,z,q1,q2,q3"));
    std::fs::write(&input, "x,y,z\n0.5,2.2,-0.8\n0.7,oops,-0.7\n").unwrap();
    let out = gantry()
        .args(["ik", "--csv", input.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("row 3") && err.contains("`y`"), "{err}");
}

#[test]
fn workspace_reports_and_writes_csv_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ws");
    let v = json(&[
        "workspace",
        "--n",
        "5",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let frac = v["reachable_fraction"].as_f64().unwrap();
    assert!(frac > 0.5 && frac <= 1.0, "{frac}");
    assert!(out.join("workspace.csv").exists());
    assert!(out.join("workspace_slice.svg").exists());
    assert!(out.join("workspace_slice.png").exists());
}

#[test]
fn reproduce_writes_the_report_with_table_one_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    // A previous run's manifest: its files are removed, a file it does not list is kept.
    std::fs::create_dir_all(out.join("control")).unwrap();
    std::fs::write(out.join("control/fig9_stale.svg"), "stale").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(
        out.join("manifest.txt"),
        "# old run\ncontrol/fig9_stale.svg\n",
    )
    .unwrap();
    let run = gantry()
        .args([
            "reproduce",
            "--quiet",
            "--duration",
            "6",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("### Table I, side by side"));
    assert!(
        report.contains(&format!(
            "| L_1 (m) | {:.4} |",
            gantry_tau::calibration::TABLE_I.parallel[0].length
        )),
        "paper values beside ours"
    );
    for f in [
        "calibration/validation_errors.png",
        "calibration/measurements.csv",
        "calibration/calibrated_nonparallel.toml",
        "control/fig7_cart_positions.png",
        "control/fig8_forces.svg",
        "control/sim_paper.csv",
        "control/plant.toml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    assert!(
        !out.join("control/fig9_stale.svg").exists(),
        "stale file kept"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let manifest = std::fs::read_to_string(out.join("manifest.txt")).unwrap();
    let listed: Vec<&str> = manifest.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(listed.contains(&"report.md") && listed.contains(&"control/fig8_forces.svg"));
    assert!(!listed.contains(&"notes.txt") && !listed.contains(&"manifest.txt"));
    for f in &listed {
        assert!(out.join(f).is_file(), "{f} listed but missing");
    }
    let calibrated = out.join("calibration/calibrated_nonparallel.toml");
    let v = json(&["robot", "check", calibrated.to_str().unwrap(), "--json"]);
    assert_eq!(v["valid"], true);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("non-parallel") && stdout.contains("report:"),
        "{stdout}"
    );
}
