//! `gantry-tau campaign | calibrate | validate`, end to end.

use crate::util::{gantry, json};

#[test]
fn campaign_calibrate_validate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    gantry()
        .args(["campaign", "--poses", "200", "--layers", "4", "--out"])
        .arg(d)
        .assert()
        .success();
    let data = d.join("measurements.csv");
    assert!(d.join("true_robot.toml").exists());
    let out = gantry()
        .args([
            "calibrate",
            "--json",
            "--model",
            "both",
            "--frame",
            "tracker",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(d.join("cal.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mean = |k: &str| v[k]["validation"]["mean_mm"].as_f64().unwrap();
    for k in ["parallel", "nonparallel"] {
        for s in ["mean_mm", "median_mm", "p95_mm", "max_mm"] {
            assert!(v[k]["validation"][s].as_f64().unwrap() > 0.0, "{k}.{s}");
        }
        assert_eq!(v[k]["parameters"]["chains"].as_array().unwrap().len(), 3);
    }
    // In mm: the non-parallel model near the 25 µm noise floor (~0.04 mm), the parallel clearly worse.
    assert!(mean("nonparallel") < 0.05, "{}", mean("nonparallel"));
    assert!(mean("parallel") > 2.0 * mean("nonparallel"));
    let np = d.join("cal-nonparallel.toml");
    let out = gantry()
        .args(["validate", "--json", "--split", "alternate", "--robot"])
        .arg(&np)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The robot file reproduces the calibrated model's validation (general FK = per-chain FK).
    let diff = (w["stats"]["mean_mm"].as_f64().unwrap() - mean("nonparallel")).abs();
    assert!(diff < 1e-6, "{diff}");
}

#[test]
fn bad_data_is_a_usage_error_naming_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("m.csv");
    std::fs::write(&f, "q1,q2,q3,x,y,z\n0,0,0,1,2,3\n0,0,0,1,nan,3\n").unwrap();
    let out = gantry()
        .args(["calibrate", "--data"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3") && err.contains("`y`"), "{err}");
}

#[test]
fn calibrate_all_models_side_by_side_and_the_general_robot_file_validates() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Clusters that are not parallelograms: only the general model can represent the robot.
    gantry()
        .args(["campaign", "--length-spread", "0.3e-3", "--out"])
        .arg(d)
        .assert()
        .success();
    let data = d.join("measurements.csv");
    let out = gantry()
        .args([
            "calibrate",
            "--json",
            "--model",
            "all",
            "--frame",
            "tracker",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(d.join("cal.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        v["models"],
        serde_json::json!(["nonparallel", "parallel", "general"])
    );
    let mean = |k: &str| v[k]["validation"]["mean_mm"].as_f64().unwrap();
    // The same statistics for every model; the general one closest to the noise floor.
    for k in ["parallel", "nonparallel", "general"] {
        for s in ["mean_mm", "median_mm", "p95_mm", "max_mm", "rms_mm"] {
            assert!(v[k]["validation"][s].as_f64().unwrap() > 0.0, "{k}.{s}");
        }
        assert_eq!(v[k]["errors_mm"].as_array().unwrap().len(), 389);
        assert_eq!(v[k]["converged"], true);
    }
    assert!(mean("general") < mean("nonparallel"), "{v}");
    let g = &v["general"]["parameters"];
    assert_eq!(g["rank"], 30);
    assert_eq!(g["parameter_count"], 69);
    assert_eq!(g["names"].as_array().unwrap().len(), 69);
    assert!(g["combinations"].as_array().unwrap().iter().any(|c| {
        c["status"] == "not_identifiable"
            && c["words"]
                .as_str()
                .unwrap()
                .contains("encoder zero z2 against the track 2 origin")
    }));
    // The general robot file (tracker frame) validates to the same numbers with `validate`.
    let file = d.join("cal-general.toml");
    assert_eq!(v["general"]["robot_file"], file.display().to_string());
    let w = crate::util::json(&[
        "validate",
        "--json",
        "--split",
        "alternate",
        "--model",
        "general",
        "--robot",
        file.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
    ]);
    let m = w["stats"]["mean_mm"].as_f64().unwrap();
    assert!(
        (m - mean("general")).abs() < 1e-9,
        "{m} vs {}",
        mean("general")
    );
    // The text names the identifiable combinations and what is not identifiable.
    let out = gantry()
        .args(["calibrate", "--model", "general", "--data"])
        .arg(&data)
        .arg("--plots")
        .arg(d.join("plots"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for f in ["validation_errors.svg", "validation_histogram.png"] {
        assert!(d.join("plots").join(f).exists(), "{f}");
    }
    assert!(out.status.success());
    assert!(
        text.contains("identifiable combinations: 30 of 69 parameters"),
        "{text}"
    );
    assert!(
        text.contains("link 4 cart and plate joints moved together along x"),
        "{text}"
    );
    assert!(
        text.contains("parameters identifiable by themselves"),
        "{text}"
    );
    // Priors from a file; a bad one is named.
    let priors = d.join("priors.toml");
    std::fs::write(&priors, "length_m = 0.002\ntrack_angle_rad = 0.0\n").unwrap();
    let out = gantry()
        .args(["calibrate", "--model", "general", "--priors"])
        .arg(&priors)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("priors.track_angle_rad"), "{err}");
}

#[test]
fn campaign_design_writes_the_chosen_poses_and_their_observability() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let v = json(&[
        "campaign", "--poses", "600", "--design", "40", "--out", out, "--json",
    ]);
    assert_eq!(v["poses"], 40);
    let design = &v["design"];
    assert_eq!(design["selected"].as_array().unwrap().len(), 40);
    assert_eq!(design["design"]["poses"], 40);
    assert_eq!(design["candidates"]["poses"], 600);
    let (o1, all) = (
        design["design"]["o1_m"].as_f64().unwrap(),
        design["candidates"]["o1_m"].as_f64().unwrap(),
    );
    assert!(
        o1 > all,
        "a designed set is better per pose than the whole grid: {o1} vs {all}"
    );
    let csv = std::fs::read_to_string(dir.path().join("measurements.csv")).unwrap();
    assert_eq!(csv.lines().count(), 41);
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("campaign.json")).unwrap())
            .unwrap();
    assert_eq!(saved["design"]["selected"], design["selected"]);
    let refused = gantry()
        .args(["campaign", "--poses", "100", "--design", "5", "--out", out])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("ask for at least 10"));
}

/// A 120-pose campaign in `dir/c` whose 6th data row has q1 past the stroke (3.6 m): the
/// forward kinematics has no solution there, and the blunder rule rejects it.
fn campaign_with_a_row_without_fk(dir: &std::path::Path) -> std::path::PathBuf {
    gantry()
        .args(["campaign", "--poses", "120", "--out"])
        .arg(dir.join("c"))
        .assert()
        .success();
    let path = dir.join("c/measurements.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut cells: Vec<String> = lines[6].split(',').map(str::to_owned).collect();
    cells[0] = "3.6".into();
    lines[6] = cells.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    path
}

/// Issue 21: `calibrate --explicit` refitted on every calibration row, the blunder whose
/// forward kinematics fails among them: the refit could not start, printed "rms 0.0000 mm,
/// NOT converged", wrote that refit and exited 0. It refits on the rows the closure fit kept.
#[test]
fn calibrate_explicit_refits_on_the_rows_the_calibration_kept() {
    let dir = tempfile::tempdir().unwrap();
    let data = campaign_with_a_row_without_fk(dir.path());
    let out = dir.path().join("cal.toml");
    let o = gantry()
        .args([
            "calibrate",
            "--model",
            "nonparallel",
            "--split",
            "all",
            "--explicit",
            "--json",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows: Vec<u64> = v["outliers"]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["row"].as_u64().unwrap())
        .collect();
    assert!(rows.contains(&6), "{rows:?}");
    let ex = &v["nonparallel"]["explicit"];
    assert_eq!(ex["converged"], true, "{ex}");
    let rms = ex["rms_tcp_mm"].as_f64().unwrap();
    assert!(rms > 1e-4 && rms < 0.1, "{rms}");
    assert!(out.exists());
}

/// Issue 21: an explicit refit that cannot run (here: the row without forward kinematics is
/// kept, `--outliers keep`) exits 1 with the reason and writes nothing.
#[test]
fn calibrate_explicit_that_cannot_refit_exits_1_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let data = campaign_with_a_row_without_fk(dir.path());
    let out = dir.path().join("cal.toml");
    let o = gantry()
        .args([
            "calibrate",
            "--model",
            "nonparallel",
            "--split",
            "all",
            "--explicit",
            "--outliers",
            "keep",
            "--force",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("explicit") && err.contains("measurement 6"),
        "{err}"
    );
    assert!(!out.exists());
    assert!(!dir.path().join("cal-tracker.toml").exists());
}

/// A campaign whose 6-DOF probe sits on the plate turned by 20°: `calibrate --model general`
/// refuses its orientations as mounted known (naming the offset and the option), and with
/// `--orientation-mount estimated` fits and reports the mounting.
#[test]
fn a_probe_turned_on_the_plate_is_refused_unless_its_mounting_is_estimated() {
    use gantry_tau::calibration::{CampaignOptions, TrackerFrame, generate};
    use gantry_tau::math::{Vec3, exp_so3, log_so3};
    use gantry_tau::robot::{ChainModel, samples};
    let nominal = samples::lth_prototype();
    let campaign = generate(
        &nominal,
        &ChainModel::nonparallel(&nominal),
        &TrackerFrame::paper_like(),
        &CampaignOptions {
            poses: 120,
            layers: 4,
            record_orientation: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mount = exp_so3(&(Vec3::new(0.0, 0.6, 0.8) * 20f64.to_radians()));
    let mut csv = String::from("q1,q2,q3,x,y,z,rx,ry,rz\n");
    for m in &campaign.measurements.measurements {
        let r = log_so3(&(exp_so3(&m.orientation.unwrap()) * mount));
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            m.q.x, m.q.y, m.q.z, m.tcp.x, m.tcp.y, m.tcp.z, r.x, r.y, r.z
        ));
    }
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("six_dof.csv");
    std::fs::write(&data, csv).unwrap();
    let out = gantry()
        .args(["calibrate", "--model", "general", "--data"])
        .arg(&data)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("constant rotation of 20.0") && err.contains("--orientation-mount estimated"),
        "{err}"
    );
    let v = json(&[
        "calibrate",
        "--json",
        "--model",
        "general",
        "--orientation-mount",
        "estimated",
        "--data",
        data.to_str().unwrap(),
    ]);
    let angle = v["general"]["parameters"]["orientation_mount"]["angle_deg"]
        .as_f64()
        .unwrap();
    assert!((angle - 20.0).abs() < 0.05, "{angle}");
}
