//! `gantry-tau campaign | calibrate | validate`, end to end.

use crate::util::gantry;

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
