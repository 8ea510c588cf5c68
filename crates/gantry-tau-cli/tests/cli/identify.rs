//! `gantry-tau identify` as a specification: design → simulate on a plant with other masses
//! and friction → identify from the simulate log as it is → the identified robot file.

use crate::util::{self, gantry};

const PLANT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/plant-masses-off.toml"
);

/// The whole loop on a 10 s excitation: the identification recovers the plant's cart masses,
/// plate mass and friction within 5σ of 1 N force noise (the cart masses to < 1 %), writes a
/// robot file with them, and that file's feedforward cuts the helix's PID force.
#[test]
fn identifies_the_plant_from_a_simulate_log() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = |name: &str| dir.path().join(name).display().to_string();
    let design = util::json(&[
        "identify",
        "design",
        "--duration",
        "10",
        "--out",
        &path("exc.csv"),
        "--json",
    ]);
    assert!(
        design["condition_number"].as_f64().unwrap()
            < design["helix_condition_number"].as_f64().unwrap()
    );
    let sim = gantry()
        .args([
            "simulate",
            "--robot",
            "sec2d-test",
            "--plant",
            PLANT,
            "--model-robot",
            "sec2d-test",
            "--reference-model",
            "general",
            "--feedforward",
            "general",
            "--trajectory-file",
            &path("exc.csv"),
            "--position-noise",
            "1e-6",
            "--force-noise",
            "1",
            "--out",
            &path("sim"),
            "--log-every",
            "1",
            "--json",
        ])
        .output()
        .expect("runs");
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let id = util::json(&[
        "identify",
        "--data",
        &path("sim/simulation.csv"),
        "--robot",
        "sec2d-test",
        "--force-noise",
        "1",
        "--out",
        &path("identified.toml"),
        "--json",
    ]);
    assert_eq!(id["rank"], 19);
    let truth = [
        ("m_c1", 23.0),
        ("m_c2", 17.0),
        ("m_c3", 22.0),
        ("m_p", 11.2),
        ("b_1", 40.0),
        ("b_2", 55.0),
        ("b_3", 30.0),
        ("Fc_1", 12.0),
        ("Fc_2", 8.0),
        ("Fc_3", 15.0),
    ];
    let base = id["base"].as_array().unwrap();
    for (name, value) in truth {
        let b = base
            .iter()
            .find(|b| b["name"] == name)
            .unwrap_or_else(|| panic!("{name} in {id}"));
        let (est, sigma) = (
            b["estimate"].as_f64().unwrap(),
            b["sigma"].as_f64().unwrap(),
        );
        assert!(
            (est - value).abs() < 5.0 * sigma,
            "{name}: {est} ± {sigma}, truth {value}"
        );
    }
    let robot = std::fs::read_to_string(path("identified.toml")).unwrap();
    assert!(robot.contains("[friction]"), "{robot}");
    // The identified model as the feedforward on the paper's helix (6 s) versus the nominal one.
    let helix = |ff: &str| {
        let v = util::json(&[
            "simulate",
            "--robot",
            "sec2d-test",
            "--plant",
            PLANT,
            "--model-robot",
            "sec2d-test",
            "--reference-model",
            "general",
            "--feedforward",
            "general",
            "--feedforward-robot",
            ff,
            "--duration",
            "6",
            "--json",
        ]);
        v["summary"]["pid_force_rms_overall_n"].as_f64().unwrap()
    };
    let (nominal, identified) = (helix("sec2d-test"), helix(&path("identified.toml")));
    assert!(
        identified < 0.2 * nominal,
        "identified {identified} N, nominal {nominal} N"
    );
}

/// A decimated log (the simulate default, every 20th sample) cannot be filtered at 100 Hz:
/// a usage error (exit 2) that says why; without `--data` likewise.
#[test]
fn refuses_a_decimated_log() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("sim");
    gantry()
        .args([
            "simulate",
            "--duration",
            "3",
            "--out",
            &out.display().to_string(),
        ])
        .assert()
        .success();
    let csv = out.join("simulation.csv").display().to_string();
    let r = gantry()
        .args(["identify", "--data", &csv])
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("position_cutoff") && err.contains("half the sample rate"),
        "{err}"
    );
    let r = gantry().args(["identify"]).output().unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("--data"));
}
