//! `calibrate` on data as a lab has it: units, named tracker points with a joint log, degenerate
//! pose sets, the robot frame.

use std::path::Path;

use crate::util::gantry;

/// A default campaign (779 poses, tracker frame yawed 1.6° and offset by metres) in `dir/c`.
fn campaign(dir: &Path) -> Vec<Vec<f64>> {
    gantry()
        .args(["campaign", "--out"])
        .arg(dir.join("c"))
        .assert()
        .success();
    let text = std::fs::read_to_string(dir.join("c/measurements.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn json(args: &[&str], dir: &Path) -> serde_json::Value {
    let out = gantry()
        .current_dir(dir)
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn mean(v: &serde_json::Value, model: &str) -> f64 {
    v[model]["validation"]["mean_mm"].as_f64().unwrap()
}

#[test]
fn a_file_in_mm_is_refused_in_m_and_gives_the_same_result_with_units_mm() {
    let dir = tempfile::tempdir().unwrap();
    let rows = campaign(dir.path());
    let mut text = String::from("q1,q2,q3,x,y,z\n");
    for r in &rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{}", v * 1e3)).collect();
        text.push_str(&(cells.join(",") + "\n"));
    }
    std::fs::write(dir.path().join("mm.csv"), text).unwrap();
    let out = gantry()
        .current_dir(dir.path())
        .args(["calibrate", "--data", "mm.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("look like mm") && err.contains("--units mm"),
        "{err}"
    );
    let m = json(&["calibrate", "--data", "c/measurements.csv"], dir.path());
    let mm = json(
        &["calibrate", "--data", "mm.csv", "--units", "mm"],
        dir.path(),
    );
    for model in ["nonparallel", "parallel"] {
        let (a, b) = (mean(&m, model), mean(&mm, model));
        assert!((a - b).abs() < 1e-8 * a, "{model}: {a} vs {b}");
    }
}

#[test]
fn named_tracker_points_with_a_joint_log_give_the_plain_csv_result() {
    let dir = tempfile::tempdir().unwrap();
    let rows = campaign(dir.path());
    // A tracker export: named points, mm, semicolons, an extra column; the joint log in another
    // order, joined by name.
    let mut points = String::from("Point;X [mm];Y [mm];Z [mm];Temperature\n");
    let mut joints = String::from("point,q1,q2,q3\n");
    for (k, r) in rows.iter().enumerate() {
        points.push_str(&format!(
            "P{k};{};{};{};20.5\n",
            r[3] * 1e3,
            r[4] * 1e3,
            r[5] * 1e3
        ));
    }
    for (k, r) in rows.iter().enumerate().rev() {
        joints.push_str(&format!(
            "P{k},{},{},{}\n",
            r[0] * 1e3,
            r[1] * 1e3,
            r[2] * 1e3
        ));
    }
    std::fs::write(dir.path().join("points.csv"), points).unwrap();
    std::fs::write(dir.path().join("joints.csv"), joints).unwrap();
    let plain = json(&["calibrate", "--data", "c/measurements.csv"], dir.path());
    let named = json(
        &[
            "calibrate",
            "--data",
            "points.csv",
            "--joints",
            "joints.csv",
            "--units",
            "mm",
        ],
        dir.path(),
    );
    for model in ["nonparallel", "parallel"] {
        let (a, b) = (mean(&plain, model), mean(&named, model));
        assert!((a - b).abs() < 1e-8 * a, "{model}: {a} vs {b}");
    }
    // A point without a joint row is named.
    std::fs::write(dir.path().join("few.csv"), "point,q1,q2,q3\nP0,1,2,3\n").unwrap();
    let out = gantry()
        .current_dir(dir.path())
        .args([
            "calibrate",
            "--data",
            "points.csv",
            "--joints",
            "few.csv",
            "--units",
            "mm",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`P1`"));
}

#[test]
fn a_one_layer_campaign_is_refused_with_the_reason_and_writes_nothing_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let rows = campaign(dir.path());
    let mut text = String::from("q1,q2,q3,x,y,z\n");
    for r in &rows[..50] {
        let cells: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        text.push_str(&(cells.join(",") + "\n"));
    }
    std::fs::write(dir.path().join("layer.csv"), text).unwrap();
    let run = |force: bool| {
        let mut c = gantry();
        c.current_dir(dir.path())
            .args(["calibrate", "--data", "layer.csv", "--out", "cal.toml"]);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let out = run(false);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("non-parallel model is not identifiable") && err.contains("one plane"),
        "{err}"
    );
    assert!(!dir.path().join("cal-nonparallel.toml").exists());
    let out = run(true);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("WARNING: the non-parallel model"));
    assert!(dir.path().join("cal-nonparallel.toml").exists());
}

#[test]
fn the_robot_frame_model_drives_the_default_helix_and_the_tracker_frame_one_does_not() {
    let dir = tempfile::tempdir().unwrap();
    campaign(dir.path());
    let d = dir.path();
    for (frame, out) in [("robot", "r.toml"), ("tracker", "t.toml")] {
        gantry()
            .current_dir(d)
            .args([
                "calibrate",
                "--model",
                "nonparallel",
                "--data",
                "c/measurements.csv",
            ])
            .args(["--frame", frame, "--out", out])
            .assert()
            .success();
    }
    assert!(d.join("r-tracker.toml").exists() && !d.join("t-tracker.toml").exists());
    let sim = |file: &str| {
        gantry()
            .current_dir(d)
            .args([
                "simulate",
                "--duration",
                "1",
                "--robot",
                file,
                "--model-robot",
                file,
            ])
            .output()
            .unwrap()
    };
    let robot = sim("r.toml");
    assert!(
        robot.status.success(),
        "{}",
        String::from_utf8_lossy(&robot.stderr)
    );
    let tracker = sim("t.toml");
    assert!(!tracker.status.success());
    assert!(String::from_utf8_lossy(&tracker.stderr).contains("out of stroke"));
}

#[test]
fn blunders_are_listed_by_row_and_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let mut rows = campaign(dir.path());
    for k in [10, 11, 500] {
        rows[k][5] += 5e-3;
    }
    let mut text = String::from("q1,q2,q3,x,y,z\n");
    for r in &rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        text.push_str(&(cells.join(",") + "\n"));
    }
    std::fs::write(dir.path().join("b.csv"), text).unwrap();
    let v = json(&["calibrate", "--data", "b.csv"], dir.path());
    let found: Vec<(u64, String)> = v["outliers"]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["row"].as_u64().unwrap(),
                r["set"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    let expect = [
        (11, "calibration"),
        (501, "calibration"),
        (12, "validation"),
    ];
    assert_eq!(found.len(), 3, "{found:?}");
    for e in expect {
        assert!(found.contains(&(e.0, e.1.to_owned())), "{found:?}");
    }
    assert!(mean(&v, "nonparallel") < 0.05);
}

#[test]
fn explicit_writes_the_refit_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    campaign(dir.path());
    let d = dir.path();
    let run = |explicit: bool, out: &str| {
        let mut c = gantry();
        c.current_dir(d).args([
            "calibrate",
            "--model",
            "nonparallel",
            "--data",
            "c/measurements.csv",
            "--out",
            out,
        ]);
        if explicit {
            c.arg("--explicit");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run(true, "ex.toml");
    assert!(
        text.contains(
            "wrote ex.toml (the explicit TCP-residual refit of the non-parallel model, robot frame)"
        ),
        "{text}"
    );
    let plain = run(false, "cl.toml");
    assert!(
        plain.contains("(the closure-residual calibration of the non-parallel model, robot frame)")
    );
    let (a, b) = (
        std::fs::read_to_string(d.join("ex.toml")).unwrap(),
        std::fs::read_to_string(d.join("cl.toml")).unwrap(),
    );
    assert_ne!(a, b, "the explicit refit is a different model");
}

/// Joint logs from drives name the carts `pos_1..3` (found by themselves) or anything else
/// (`--columns q1=…,q2=…,q3=…`); before, only `q1..q3` were found. The result is the same.
#[test]
fn joint_log_columns_by_common_names_or_mapped() {
    let dir = tempfile::tempdir().unwrap();
    let examples = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/examples");
    let points = format!("{examples}/tracker_points.csv");
    let log = std::fs::read_to_string(format!("{examples}/joint_log.csv")).unwrap();
    let renamed = |names: &str| {
        let text = log.replace("point,q1,q2,q3", &format!("point,{names}"));
        let path = dir.path().join(format!("{}.csv", names.replace(',', "-")));
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    let run = |joints: &str, extra: &[&str]| {
        let mut args = vec![
            "calibrate",
            "--data",
            &points,
            "--joints",
            joints,
            "--units",
            "mm",
            "--split",
            "all",
        ];
        args.extend_from_slice(extra);
        json(&args, dir.path())
    };
    let reference = run(&renamed("q1,q2,q3"), &[]);
    let drive = run(&renamed("pos_1,pos_2,pos_3"), &[]);
    let mapped = run(
        &renamed("Achse1,Achse2,Achse3"),
        &["--columns", "q1=Achse1,q2=Achse2,q3=Achse3"],
    );
    for model in ["nonparallel", "parallel"] {
        let a = &reference[model]["errors_mm"];
        assert!(a.as_array().is_some_and(|e| e.len() == 24), "{reference}");
        for v in [&drive, &mapped] {
            assert_eq!(&v[model]["errors_mm"], a, "{model}");
        }
    }
    let out = gantry()
        .current_dir(dir.path())
        .args([
            "calibrate",
            "--data",
            &points,
            "--joints",
            &renamed("A,B,C"),
        ])
        .args(["--units", "mm"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no column `q1` or `pos1` or `position1`"),
        "{err}"
    );
    let out = gantry()
        .current_dir(dir.path())
        .args([
            "calibrate",
            "--data",
            &points,
            "--joints",
            &renamed("A,B,C"),
        ])
        .args(["--units", "mm", "--columns", "q1=A"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("all three"));
}
