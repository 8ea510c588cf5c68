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

/// A 2 s log at 1 kHz on sec2d-test: sinusoidal cart motions of `amplitude` (m) about the IK of
/// (0.75, 2.3, −0.7) and the robot's own drive forces (general inverse dynamics, no friction),
/// under the header `names` (time, q1..q3, tau1..tau3) with an unused column after the time.
fn synthetic_log(amplitude: f64, names: [&str; 7]) -> String {
    use gantry_tau::kinematics::{Workspace, general};
    use gantry_tau::math::Vec3;
    let robot = gantry_tau::robot::samples::sec2d_test();
    let mut ws = Workspace::default();
    let q0 = *general::inverse(&robot, &Vec3::new(0.75, 2.3, -0.7), &mut ws)
        .unwrap()
        .q();
    let mut text = format!(
        "# a synthetic drive log\n{},status,{}\n",
        names[0],
        names[1..].join(",")
    );
    let (f, phi) = ([1.0, 1.3, 0.7], [0.0, 1.0, 2.0]);
    let w = |i: usize| 2.0 * std::f64::consts::PI * f[i];
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let q = q0 + amplitude * Vec3::from_fn(|i, _| (w(i) * t + phi[i]).sin());
        let qd = amplitude * Vec3::from_fn(|i, _| w(i) * (w(i) * t + phi[i]).cos());
        let qdd = -amplitude * Vec3::from_fn(|i, _| w(i) * w(i) * (w(i) * t + phi[i]).sin());
        let state = general::forward(&robot, &q, &mut ws).unwrap();
        let motion = state.motion(&robot, &qd).unwrap();
        let tau = gantry_tau::dynamics::general::inverse(&robot, &motion, &qdd).unwrap();
        text.push_str(&format!(
            "{t},0,{},{},{},{},{},{}\n",
            q.x, q.y, q.z, tau.x, tau.y, tau.z
        ));
    }
    text
}

const CANONICAL: [&str; 7] = [
    "t",
    "q_meas_1",
    "q_meas_2",
    "q_meas_3",
    "tau_meas_1",
    "tau_meas_2",
    "tau_meas_3",
];

/// `identify --json` on `text` (written to a file in `dir`) with `extra` options.
fn identify_json(
    dir: &std::path::Path,
    text: &str,
    extra: &[&str],
) -> (Option<i32>, serde_json::Value, String) {
    let path = dir.join("log.csv");
    std::fs::write(&path, text).unwrap();
    let mut args = vec!["identify", "--data", path.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    let out = gantry().args(&args).output().unwrap();
    let v = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (
        out.status.code(),
        v,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Carts that stand still: rank 3 of 19, σ's of 0.00 from a zero residual, a robot file written
/// and exit 0 before. Now the identifiability guard says what the data cannot identify and why
/// (exit 1, nothing written); `--force` writes the file with the failure as a warning; no σ is
/// 0, and the JSON says that the σ's are at round-off.
#[test]
fn standing_carts_fail_the_identifiability_guard() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.toml");
    let out_s = out.to_str().unwrap().to_owned();
    let text = synthetic_log(0.0, CANONICAL);
    let (code, v, err) = identify_json(dir.path(), &text, &["--out", &out_s]);
    assert_eq!(code, Some(1), "{err}");
    assert_eq!(v["error"]["kind"], "no_answer", "{v}");
    assert!(
        err.contains("not identifiable")
            && err.contains("m_c1")
            && err.contains("cart 1 moves 0.0 mm"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
    let (code, v, err) = identify_json(dir.path(), &text, &["--out", &out_s, "--force"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.exists());
    assert!(err.contains("warning:") && err.contains("m_c1"), "{err}");
    assert_eq!(v["rank"], 3);
    assert_eq!(v["structural_rank"], 19);
    assert_eq!(v["sigma_source"], "round_off");
    let names = v["unidentifiable"]["parameters"].as_array().unwrap();
    assert!(names.iter().any(|n| n == "b_1"), "{v}");
    for b in v["base"].as_array().unwrap() {
        assert!(b["sigma"].as_f64().unwrap() > 0.0, "{b}");
    }
    // With a stated force noise the σ's come from it.
    let (_, v, _) = identify_json(dir.path(), &text, &["--force", "--force-noise", "1"]);
    assert_eq!(v["sigma_source"], "force_noise");
    assert!(v["base"][0]["sigma"].as_f64().unwrap() > 1e-6, "{v}");
}

/// The log is streamed row by row into its arrays: the estimates are those of the library on
/// the same numbers (here parsed from the text as the previous reader did).
#[test]
fn the_streamed_log_gives_the_library_estimates() {
    use gantry_tau::identification::{
        EstimationOptions, MotionLog, ParameterSet, Regressor, estimate,
    };
    use gantry_tau::math::Vec3;
    let dir = tempfile::tempdir().unwrap();
    let text = synthetic_log(0.02, CANONICAL);
    let (code, v, err) = identify_json(dir.path(), &text, &["--force", "--no-friction"]);
    assert_eq!(code, Some(0), "{err}");
    let mut log = MotionLog::default();
    for line in text.lines().skip(2) {
        let c: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        log.time.push(c[0]);
        log.q.push(Vec3::new(c[2], c[3], c[4]));
        log.tau.push(Vec3::new(c[5], c[6], c[7]));
    }
    let prior = gantry_tau::robot::samples::sec2d_test();
    let set = ParameterSet {
        friction: false,
        ..ParameterSet::default()
    };
    let regressor = Regressor::new(&prior, set);
    let id = estimate(&regressor, &log, &EstimationOptions::default()).unwrap();
    let base = v["base"].as_array().unwrap();
    assert_eq!(base.len(), id.estimate.len());
    // Equal up to serde_json's reading of the printed number (not correctly rounded without
    // its `float_roundtrip` feature: 1 ulp).
    let same = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
    for (b, (e, s)) in base.iter().zip(id.estimate.iter().zip(&id.sigma)) {
        assert!(same(b["estimate"].as_f64().unwrap(), *e), "{b} {e}");
        assert!(same(b["sigma"].as_f64().unwrap(), *s), "{b} {s}");
    }
    assert_eq!(v["samples"], 2000);
}

/// Drive logs name their columns otherwise: `q1..q3`/`tau1..tau3` and `time, pos_i, force_i`
/// are found by themselves, any other names through `--columns`; the result is the same.
/// A missing column says how to map it; a bad mapping is a usage error.
#[test]
fn columns_are_found_or_mapped() {
    let dir = tempfile::tempdir().unwrap();
    let run = |names: [&str; 7], extra: &[&str]| {
        let mut args = vec!["--force", "--no-friction"];
        args.extend_from_slice(extra);
        let (code, mut v, err) = identify_json(dir.path(), &synthetic_log(0.02, names), &args);
        assert_eq!(code, Some(0), "{names:?}: {err}");
        v.as_object_mut().unwrap().remove("data");
        v
    };
    let reference = run(CANONICAL, &[]);
    let plain = run(["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"], &[]);
    assert_eq!(plain, reference);
    let drive = run(
        [
            "time", "pos_1", "pos_2", "pos_3", "force_1", "force_2", "force_3",
        ],
        &[],
    );
    assert_eq!(drive, reference);
    let odd = ["Zeit", "A1", "A2", "A3", "F1", "F2", "F3"];
    let map = "t=Zeit,q1=A1,q2=A2,q3=A3,tau1=F1,tau2=F2,tau3=F3";
    assert_eq!(run(odd, &["--columns", map]), reference);
    let (code, _, err) = identify_json(dir.path(), &synthetic_log(0.02, odd), &[]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("--columns t=COLUMN") && err.contains("Zeit"),
        "{err}"
    );
    let (code, v, err) = identify_json(
        dir.path(),
        &synthetic_log(0.02, odd),
        &["--columns", "x=Zeit"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(v["error"]["kind"], "usage", "{v}");
}
