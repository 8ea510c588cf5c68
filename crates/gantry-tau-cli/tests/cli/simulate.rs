//! `gantry-tau simulate` as a specification: the JSON summary, the exact-model check, the
//! output files, exit codes.

use serde_json::Value;

use crate::util::{self, gantry};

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
    assert!(header.contains("tau_pid_3") && header.contains("tcp_error"));
    assert!(header.ends_with("q_meas_1,q_meas_2,q_meas_3,tau_meas_1,tau_meas_2,tau_meas_3"));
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

#[test]
fn the_default_controller_model_is_calibrated_on_the_plant() {
    // As `reproduce`: the non-parallel model calibrated on the plant leaves a TCP error of a
    // fraction of a millimetre (the nominal `ideal` model: ~30 mm).
    let out = gantry()
        .args(["simulate", "--duration", "6"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("controller model calibrated-on-plant"),
        "{text}"
    );
    assert!(!text.contains("note:"), "{text}");
    let calibrated = summary(&[]);
    assert!(num(&calibrated, "tcp_error_rms_mm") < 1.0, "{calibrated}");
    // The nominal model: the text says why the TCP error is large.
    let out = gantry()
        .args(["simulate", "--duration", "6", "--model-robot", "ideal"])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("note: the carts follow their references") && text.contains("ideal"),
        "{text}"
    );
}

#[test]
fn point_to_point_and_line_moves() {
    let ptp = util::json(&["simulate", "--trajectory", "point-to-point", "--json"]);
    // 2 s move + 1 s hold at 1 kHz, summary over the second half.
    assert_eq!(ptp["trajectory"], "point-to-point move");
    assert_eq!(ptp["duration_s"], 3.0);
    assert_eq!(num(&ptp["summary"], "samples"), 1501.0);
    assert!(num(&ptp["summary"], "tcp_error_max_mm") < 1.0, "{ptp}");
    let line = util::json(&[
        "simulate",
        "--trajectory",
        "line",
        "--start",
        "0.6,2.2,-0.8",
        "--end",
        "0.9,2.4,-0.6",
        "--speed",
        "0.3",
        "--ramp",
        "0.4",
        "--json",
    ]);
    // |end − start| = sqrt(0.09 + 0.04 + 0.04) m at 0.3 m/s, plus one ramp time.
    let expected = 0.17_f64.sqrt() / 0.3 + 0.4;
    assert!(
        (line["duration_s"].as_f64().unwrap() - expected).abs() < 1e-12,
        "{line}"
    );
    assert!(num(&line["summary"], "tcp_error_max_mm") < 1.0, "{line}");
    // --duration belongs to the helix.
    let out = gantry()
        .args(["simulate", "--trajectory", "line", "--duration", "3"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration applies to the helix"));
}

/// Writes `text` into `dir/name` and returns the path as a string.
fn file(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p.to_string_lossy().into_owned()
}

#[test]
fn trajectory_files_of_tcp_and_cart_samples() {
    let dir = tempfile::tempdir().expect("temp dir");
    // A 2 s TCP move sampled at 10 Hz, positions only (natural spline).
    let mut tcp = String::from("# a smooth move\nt,x,y,z\n");
    let mut carts = String::from("t,q1,q2,q3\n");
    for k in 0..=20 {
        let t = 0.1 * f64::from(k);
        let s = 0.5 - 0.5 * (std::f64::consts::PI * t / 2.0).cos();
        tcp.push_str(&format!(
            "{t},{},{},{}\n",
            0.75 + 0.1 * s,
            2.3 + 0.05 * s,
            -0.7 + 0.05 * s
        ));
        carts.push_str(&format!(
            "{t},{},{},{}\n",
            1.0 + 0.01 * s,
            0.8,
            0.9 - 0.01 * s
        ));
    }
    let tcp = file(dir.path(), "tcp.csv", &tcp);
    let v = util::json(&["simulate", "--trajectory-file", &tcp, "--json"]);
    assert_eq!(v["trajectory"], "21 TCP samples");
    assert_eq!(v["duration_s"], 2.0);
    assert!(num(&v["summary"], "tcp_error_max_mm") < 1.0, "{v}");
    // The exact model follows the file's path to round-off.
    let exact = util::json(&[
        "simulate",
        "--trajectory-file",
        &tcp,
        "--model-robot",
        "sec2d-test",
        "--reference-model",
        "general",
        "--feedforward",
        "general",
        "--json",
    ]);
    assert!(num(&exact["summary"], "tcp_error_max_mm") < 1e-5, "{exact}");
    let carts = file(dir.path(), "carts.csv", &carts);
    let v = util::json(&["simulate", "--trajectory-file", &carts, "--json"]);
    assert_eq!(v["trajectory"], "21 cart samples");
    assert!(num(&v["summary"], "cart_error_max_total_mm") < 1.0, "{v}");
}

#[test]
fn bad_trajectory_files_name_line_and_column() {
    let dir = tempfile::tempdir().expect("temp dir");
    let head = "t,x,y,z\n0,0.75,2.3,-0.7\n";
    for (name, text, needles) in [
        (
            "word.csv",
            format!("{head}# comment\n\n1,0.76,abc,-0.7\n"),
            vec!["line 5", "column `y`", "`abc` is not a number"],
        ),
        (
            "nan.csv",
            format!("{head}1,0.76,2.3,NaN\n"),
            vec!["line 3", "column `z`", "not finite"],
        ),
        (
            "time.csv",
            format!("{head}1,0.76,2.3,-0.7\n1,0.77,2.3,-0.7\n"),
            vec!["line 4", "column `t`", "increase strictly"],
        ),
        (
            "short.csv",
            format!("{head}1,0.76,2.3\n"),
            vec!["line 3", "3 fields"],
        ),
        (
            "partial.csv",
            "t,x,y,z,vx,vy\n0,0.75,2.3,-0.7,0,0\n".to_owned(),
            vec!["vx,vy,vz", "missing `vz`"],
        ),
        (
            "unknown.csv",
            "t,x,y,z,speed\n".to_owned(),
            vec!["unknown column `speed`"],
        ),
        (
            "mixed.csv",
            "t,x,y,z,q1,q2,q3\n".to_owned(),
            vec!["both TCP"],
        ),
        ("one.csv", head.to_owned(), vec!["at least 2 samples"]),
        (
            "accel.csv",
            "t,x,y,z,ax,ay,az\n0,0.75,2.3,-0.7,0,0,0\n".to_owned(),
            vec!["need velocities"],
        ),
    ] {
        let path = file(dir.path(), name, &text);
        let out = gantry()
            .args(["simulate", "--trajectory-file", &path])
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        for needle in needles {
            assert!(err.contains(needle), "{name}: `{needle}` not in {err}");
        }
    }
    // A missing file is a usage error too.
    let out = gantry()
        .args(["simulate", "--trajectory-file", "no-such.csv"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
}
