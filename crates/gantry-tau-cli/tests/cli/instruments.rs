//! `gantry-tau campaign --instrument ballbar|probe | calibrate-instruments`, end to end.

use gantry_tau::calibration::instruments::accuracy::relative_error;
use gantry_tau::kinematics::chain;
use gantry_tau::robot::{ChainModel, Robot, samples};

use crate::util::{gantry, json};

fn load(path: &std::path::Path) -> Robot {
    Robot::from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Relative accuracy (m) of the robot file `cal` against `truth` over a grid of the workspace.
fn relative(cal: &std::path::Path, truth: &std::path::Path) -> f64 {
    let nominal = samples::lth_prototype();
    let model = ChainModel::nonparallel(&nominal);
    let mut q = Vec::new();
    for i in 0..6 {
        for j in 0..4 {
            for k in 0..4 {
                let x = gantry_tau::math::Vec3::new(
                    0.1 + 0.25 * i as f64,
                    2.05 + 0.15 * j as f64,
                    -0.95 + 0.15 * k as f64,
                );
                if let Ok(v) = chain::inverse(&model, &x) {
                    q.push(v);
                }
            }
        }
    }
    relative_error(&load(cal), &load(truth), &q).unwrap()
}

#[test]
fn a_ballbar_session_calibrates_to_micrometres_and_an_unknown_length_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = [
        "campaign",
        "--instrument",
        "ballbar",
        "--joint-spread",
        "2e-4",
        "--length-spread",
        "3e-4",
        "--samples",
        "100",
        "--out",
    ];
    gantry().args(args).arg(d.join("known")).assert().success();
    let bb = d.join("known/ballbar.csv");
    let cal = d.join("cal.toml");
    let v = json(&[
        "calibrate-instruments",
        "--json",
        "--ballbar",
        bb.to_str().unwrap(),
        "--ballbar-length",
        "0.3",
        "--ballbar-length-known",
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert_eq!(v["ballbar_samples"].as_u64(), Some(300));
    let gauges = v["identifiability"]["gauges"].as_array().unwrap();
    assert!(
        gauges
            .iter()
            .any(|g| g["name"] == "scale" && g["determined"] == true)
    );
    let rel = relative(&cal, &d.join("known/true_robot.toml"));
    assert!(rel < 3e-6, "relative accuracy {rel:e} m");

    gantry()
        .args(args)
        .arg(d.join("unknown"))
        .arg("--length-unknown")
        .assert()
        .success();
    let bb = d.join("unknown/ballbar.csv");
    let refused = d.join("refused.toml");
    let out = gantry()
        .args([
            "calibrate-instruments",
            "--ballbar-length",
            "0.30004",
            "--ballbar",
        ])
        .arg(&bb)
        .arg("--out")
        .arg(&refused)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("do not determine the scale") && err.contains("nothing written"),
        "{err}"
    );
    assert!(!refused.exists());
    let v = json(&[
        "calibrate-instruments",
        "--json",
        "--force",
        "--ballbar-length",
        "0.30004",
        "--ballbar",
        bb.to_str().unwrap(),
    ]);
    assert!(v["held"].as_array().unwrap().iter().any(|h| h == "scale"));
}

#[test]
fn a_probe_session_at_known_offsets_calibrates_and_a_missing_length_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    gantry()
        .args([
            "campaign",
            "--instrument",
            "probe",
            "--joint-spread",
            "2e-4",
            "--samples",
            "60",
            "--out",
        ])
        .arg(d)
        .assert()
        .success();
    let cal = d.join("cal.toml");
    let v = json(&[
        "calibrate-instruments",
        "--json",
        "--probe",
        d.join("probe.csv").to_str().unwrap(),
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert_eq!(v["probe_contacts"].as_u64(), Some(540));
    assert_eq!(v["plates"].as_array().unwrap().len(), 3);
    let rel = relative(&cal, &d.join("true_robot.toml"));
    assert!(rel < 20e-6, "relative accuracy {rel:e} m");
    let out = gantry()
        .args(["calibrate-instruments", "--ballbar"])
        .arg(d.join("probe.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--ballbar-length"));
}
