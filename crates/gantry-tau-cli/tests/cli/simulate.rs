//! `gantry-tau simulate` as a specification: the JSON summary, the exact-model check, the
//! output files, exit codes.

use serde_json::Value;

use crate::util::gantry;

/// A short run (6 s, summary over 5–6 s) to keep the test fast.
fn summary(extra: &[&str]) -> Value {
    let mut args = vec!["simulate", "--duration", "6", "--json"];
    args.extend_from_slice(extra);
    let out = gantry().args(&args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    v["summary"].clone()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn paper_feedforward_versus_the_exact_model() {
    let paper = summary(&[]);
    assert_eq!(num(&paper, "settling_time_s"), 5.0);
    assert_eq!(num(&paper, "samples"), 1001.0);
    // Nominal model on the Sec. II-D robot: newtons of model error for the PID.
    let pid = num(&paper, "pid_force_max_overall_n");
    assert!((0.5..20.0).contains(&pid), "{paper}");
    let exact = summary(&[
        "--model-robot",
        "sec2d-test",
        "--reference-model",
        "general",
        "--feedforward",
        "general",
    ]);
    assert!(num(&exact, "pid_force_max_overall_n") <= 0.1, "{exact}");
    assert!(num(&exact, "tcp_error_max_mm") < 1e-5, "{exact}");
}

/// Runs a 1 s `simulate --out DIR` with `extra` options; returns the standard output.
fn simulate_into(dir: &std::path::Path, extra: &[&str]) -> String {
    let out = gantry()
        .args([
            "simulate",
            "--duration",
            "1",
            "--settling-time",
            "0.5",
            "--out",
        ])
        .arg(dir)
        .args(extra)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The `t` column of a time-series CSV.
fn times(csv: &str) -> Vec<f64> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn out_writes_the_time_series_and_the_figures() {
    let dir = tempfile::tempdir().expect("temp dir");
    let stdout = simulate_into(dir.path(), &[]);
    // 1 s at 1 kHz is 1001 samples; by default every 20th is written: t = 0, 0.02, …, 1.
    assert!(
        stdout.contains("simulation.csv (every 20th sample of 1001: 51 rows)"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.path().join("simulation.csv")).expect("csv written");
    let header = csv.lines().next().expect("header");
    assert!(
        header.starts_with("t,q_ref_1,q_ref_2,q_ref_3,q_1"),
        "{header}"
    );
    assert!(header.contains("tau_pid_3") && header.ends_with("tcp_error"));
    let t = times(&csv);
    assert_eq!(t.len(), 51);
    for (k, t) in t.iter().enumerate() {
        assert!((t - 0.02 * k as f64).abs() < 1e-9, "row {k}: t = {t}");
    }
    for stem in ["fig7_cart_positions", "fig8_forces", "tcp_error"] {
        for ext in ["svg", "png"] {
            let p = dir.path().join(format!("{stem}.{ext}"));
            assert!(p.metadata().map(|m| m.len() > 0).unwrap_or(false), "{p:?}");
        }
    }
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary written"),
    )
    .expect("JSON");
    assert_eq!(summary["log_every"], 20);
    // `--log-every 1`: every sample; the figures are drawn from every sample either way.
    let full = tempfile::tempdir().expect("temp dir");
    simulate_into(full.path(), &["--log-every", "1"]);
    let csv = std::fs::read_to_string(full.path().join("simulation.csv")).expect("csv written");
    assert_eq!(times(&csv).len(), 1001);
    for fig in [
        "fig7_cart_positions.svg",
        "fig8_forces.png",
        "tcp_error.svg",
    ] {
        assert!(
            std::fs::read(dir.path().join(fig)).unwrap()
                == std::fs::read(full.path().join(fig)).unwrap(),
            "{fig} depends on --log-every"
        );
    }
}

#[test]
fn log_every_is_checked() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (args, needle) in [
        (vec!["--log-every", "0", "--out", "x"], "--log-every"),
        (vec!["--log-every=-3", "--out", "x"], "--log-every"),
        (vec!["--log-every", "5"], "--log-every needs --out"),
    ] {
        let out = gantry()
            .current_dir(dir.path())
            .arg("simulate")
            .args(&args)
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.path().join("x").exists());
}

#[test]
fn exit_codes() {
    // An unreachable helix: exit 1, naming the first bad sample.
    let out = gantry()
        .args(["simulate", "--radius", "1.5"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("trajectory sample") && err.contains("t = "),
        "{err}"
    );
    // Absurd gains: diverged, with the time.
    let out = gantry()
        .args([
            "simulate",
            "--duration",
            "1",
            "--kp",
            "1e9",
            "--pid-limit",
            "1e12",
            "--force-limit",
            "1e12",
            "--initial-offset",
            "1e-6",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("diverged at t = "));
    // A bad setting is a usage error.
    let out = gantry()
        .args(["simulate", "--control-rate", "0"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let out = gantry()
        .args(["simulate", "--friction-viscous", "1,2"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}
