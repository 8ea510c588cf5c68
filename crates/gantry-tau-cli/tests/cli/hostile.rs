//! Hostile inputs (issue 10): bounds on work and memory, no inf/NaN in a successful answer,
//! "no answer" is exit 1, options that would be ignored are errors, one-line messages.

use std::path::Path;

use crate::util::gantry;

/// Runs `args`, asserts exit `code` and a one-line `error: ...` on stderr containing every
/// `needle`; returns stderr.
fn fails(args: &[&str], code: i32, needles: &[&str]) -> String {
    let out = gantry().args(args).output().expect("runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(err.len() < 400, "{args:?}: a long message: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
    }
    assert!(!err.contains("NaN ") && !err.contains("inf "), "{err}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A 60-pose campaign in `dir`; returns its header and rows.
fn campaign(dir: &Path) -> (String, Vec<String>) {
    let out = dir.join("campaign");
    let run = gantry()
        .args(["campaign", "--poses", "60", "--out", s(&out)])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(out.join("measurements.csv")).unwrap();
    let mut lines = text.lines().map(str::to_owned);
    let header = lines.next().unwrap();
    (header, lines.collect())
}

#[test]
fn campaign_poses_are_capped() {
    let dir = tempfile::tempdir().unwrap();
    for n in ["1000000000", "18446744073709551615", "0"] {
        fails(
            &["campaign", "--poses", n, "--out", s(dir.path())],
            2,
            &["--poses", "1000000"],
        );
    }
    assert!(!dir.path().join("measurements.csv").exists());
}

#[test]
fn endless_inputs_stop_at_the_line_cap() {
    fails(&["ik", "--csv", "/dev/zero"], 2, &["65536 bytes"]);
    fails(
        &["ik", "--robot", "/dev/zero", "--tcp", "0.6,2.25,-0.8"],
        2,
        &["65536 bytes"],
    );
    fails(
        &["validate", "--data", "/dev/zero"],
        2,
        &["line 1", "65536 bytes"],
    );
    fails(&["robot", "check", "/dev/zero"], 2, &["65536 bytes"]);
}

#[test]
fn robot_files_are_capped_at_one_mebibyte() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.toml");
    std::fs::write(&big, "# padding\n".repeat(200_000)).unwrap();
    fails(
        &["ik", "--robot", s(&big), "--tcp", "0.6,2.25,-0.8"],
        2,
        &["1048576 bytes"],
    );
}

#[test]
fn simulate_bounds_the_integration_work() {
    fails(
        &["simulate", "--substeps", "1000000"],
        2,
        &["--substeps", "1000"],
    );
    fails(&["simulate", "--substeps", "0"], 2, &["--substeps"]);
    fails(
        &["simulate", "--duration", "100000", "--substeps", "1000"],
        2,
        &["integration steps", "10000000"],
    );
}

#[test]
fn simulate_rejects_a_settling_time_outside_the_run() {
    fails(
        &["simulate", "--settling-time", "nan"],
        2,
        &["--settling-time"],
    );
    fails(
        &["simulate", "--duration", "6", "--settling-time", "30"],
        2,
        &["--settling-time", "6", "30"],
    );
}

#[test]
fn simulate_rejects_negative_friction() {
    fails(
        &["simulate", "--friction-viscous=-100"],
        2,
        &["--friction-viscous", ">= 0"],
    );
    fails(
        &["simulate", "--friction-coulomb=1,-1,1"],
        2,
        &["--friction-coulomb"],
    );
}

#[test]
fn workspace_with_nothing_reachable_is_no_answer() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ws");
    for (lo, hi, code) in [
        ("100,100,100", "101,101,101", 1),
        ("-1e308,-1e308,-1e308", "1e308,1e308,1e308", 2),
    ] {
        fails(
            &[
                "workspace",
                "--min",
                lo,
                "--max",
                hi,
                "--n",
                "3",
                "--json",
                "--out",
                s(&out),
            ],
            code,
            &[if code == 1 { "reachable" } else { "too large" }],
        );
    }
    assert!(!out.exists(), "nothing written without an answer");
}

#[test]
fn workspace_rejects_a_slice_outside_the_box() {
    let dir = tempfile::tempdir().unwrap();
    for z in ["nan", "5"] {
        fails(
            &[
                "workspace",
                "--n",
                "3",
                "--slice-z",
                z,
                "--out",
                s(dir.path()),
            ],
            2,
            &["--slice-z"],
        );
    }
}

#[test]
fn measurement_rows_beyond_the_coordinate_bound_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let (header, mut rows) = campaign(dir.path());
    let mut cells: Vec<String> = rows[3].split(',').map(str::to_owned).collect();
    cells[4] = "1e300".into();
    rows[3] = cells.join(",");
    let path = dir.path().join("big.csv");
    std::fs::write(&path, format!("{header}\n{}\n", rows.join("\n"))).unwrap();
    fails(
        &["validate", "--data", s(&path)],
        2,
        &["line 5", "`y`", "1e300"],
    );
}

#[test]
fn sigmas_and_weights_outside_the_weight_range_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let (header, rows) = campaign(dir.path());
    for (col, v) in [
        ("sigma", "1e-200"),
        ("sigma", "1e200"),
        ("weight", "1e-300"),
        ("weight", "0"),
    ] {
        let path = dir.path().join("w.csv");
        std::fs::write(
            &path,
            format!("{header},{col}\n{},1\n{},{v}\n", rows[0], rows[1]),
        )
        .unwrap();
        fails(
            &["validate", "--data", s(&path)],
            2,
            &["line 3", &format!("`{col}`")],
        );
    }
}

#[test]
fn validation_where_every_pose_fails_is_no_answer() {
    let dir = tempfile::tempdir().unwrap();
    let (header, rows) = campaign(dir.path());
    let out: Vec<String> = rows
        .iter()
        .map(|r| {
            let c: Vec<&str> = r.split(',').collect();
            format!("3.6,3.6,3.6,{}", c[3..].join(","))
        })
        .collect();
    let path = dir.path().join("fail.csv");
    std::fs::write(&path, format!("{header}\n{}\n", out.join("\n"))).unwrap();
    fails(&["validate", "--data", s(&path)], 1, &["60 poses"]);
}

#[test]
fn campaign_rejects_absurd_noise_and_an_inverted_box() {
    let dir = tempfile::tempdir().unwrap();
    let out = s(dir.path());
    let e = fails(
        &["campaign", "--sigma", "1e308", "--out", out],
        2,
        &["--sigma", "1e308"],
    );
    assert!(!e.contains("00000000"), "{e}");
    fails(
        &["campaign", "--sigma-per-metre", "2", "--out", out],
        2,
        &["--sigma-per-metre"],
    );
    fails(
        &["campaign", "--min", "1,1,1", "--max", "0,0,0", "--out", out],
        2,
        &["--min", "--max"],
    );
    for (option, v) in [
        ("--tracker-yaw-deg", "1e308"),
        ("--scale-error", "1e308"),
        ("--track-misalignment-deg", "1e308"),
        ("--length-error", "-1"),
    ] {
        fails(
            &["campaign", &format!("{option}={v}"), "--out", out],
            2,
            &[option],
        );
    }
    assert!(!dir.path().join("measurements.csv").exists());
}

#[test]
fn validate_with_a_split_that_leaves_nothing_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    campaign(dir.path());
    let data = dir.path().join("campaign/measurements.csv");
    fails(
        &[
            "validate",
            "--data",
            s(&data),
            "--split",
            "first:0.9999999999",
        ],
        2,
        &["--split", "no poses"],
    );
}

#[test]
fn calibrate_normalises_any_finite_parallel_direction_and_rejects_zero() {
    let dir = tempfile::tempdir().unwrap();
    campaign(dir.path());
    let data = dir.path().join("campaign/measurements.csv");
    let run = |d: &str| {
        let out = gantry()
            .args([
                "calibrate",
                "--data",
                s(&data),
                "--model",
                "parallel",
                "--json",
                "--force",
                "--parallel-direction",
                d,
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{d}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    // 1e308-sized components overflow a plain norm; the direction is the same.
    let big = run("1.7e308,1e306,0");
    assert!(!big.contains("NaN") && !big.contains("inf"), "{big}");
    assert_eq!(big, run("1.7,0.01,0"));
    fails(
        &[
            "calibrate",
            "--data",
            s(&data),
            "--parallel-direction",
            "0,0,0",
        ],
        2,
        &["--parallel-direction", "zero"],
    );
}

#[test]
fn calibrate_rejects_floor_options_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    campaign(dir.path());
    let data = dir.path().join("campaign/measurements.csv");
    let out = dir.path().join("p.toml");
    fails(
        &[
            "calibrate",
            "--data",
            s(&data),
            "--floor-trials",
            "0",
            "--floor-sigma",
            "25e-6",
        ],
        2,
        &["--floor-trials"],
    );
    fails(
        &[
            "calibrate",
            "--data",
            s(&data),
            "--out",
            s(&out),
            "--floor-sigma=0",
        ],
        2,
        &["--floor-sigma"],
    );
    assert!(!out.exists() && !dir.path().join("p-parallel.toml").exists());
}

#[test]
fn reproduce_rejects_a_run_without_duration() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    for d in ["0", "-1", "nan"] {
        fails(
            &[
                "reproduce",
                "--quiet",
                &format!("--duration={d}"),
                "--out",
                s(&out),
            ],
            2,
            &["--duration"],
        );
    }
    assert!(!out.exists());
}

#[test]
fn reproduce_where_every_control_run_stops_is_no_answer() {
    let dir = tempfile::tempdir().unwrap();
    let shown = gantry()
        .args(["robot", "show", "sec2d-test"])
        .output()
        .unwrap();
    let text: String = String::from_utf8(shown.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("mass =") || l.starts_with("cart_mass =") {
                "mass = 0.0".replacen("mass", l.split('=').next().unwrap().trim(), 1)
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let plant = dir.path().join("zero.toml");
    std::fs::write(&plant, text).unwrap();
    fails(
        &[
            "reproduce",
            "--quiet",
            "--duration",
            "0.5",
            "--plant",
            s(&plant),
            "--out",
            s(&dir.path().join("report")),
        ],
        1,
        &["every control run stopped"],
    );
}

#[test]
fn options_that_would_be_ignored_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("f.csv");
    fails(
        &["ik", "--tcp", "0.6,2.25,-0.8", "--out", s(&f)],
        2,
        &["--out", "--csv"],
    );
    assert!(!f.exists());
    fails(
        &["dynamics", "--x", "0.6,2.25,-0.8", "--tau", "1,2,3"],
        2,
        &["--x", "--tau"],
    );
    fails(
        &["fk", "--q", "1,1,1", "--out", s(&f)],
        2,
        &["--out", "--csv"],
    );
    fails(
        &["dynamics", "--q", "1,1,1", "--out", s(&f)],
        2,
        &["--out", "--csv"],
    );
    assert!(!f.exists());
}

#[test]
fn errors_are_one_readable_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\na = [\n").unwrap();
    let e = fails(
        &["ik", "--robot", s(&bad), "--tcp", "0.6,2.25,-0.8"],
        2,
        &["bad.toml", "line 2", "column"],
    );
    assert!(!e.contains(" | "), "no source excerpt: {e}");
    // Clap's usage errors: the first line only.
    fails(&["robot", "check", "--robot", "x"], 2, &["--robot"]);
    // A missing argument is named on the same line.
    fails(&["dynamics", "--qd", "1,1,1"], 2, &["required", "--q"]);
    // A 1e308 coordinate is echoed as 2.935052e306, not in 300 digits.
    let e = fails(&["ik", "--tcp", "1e308,2.3,-0.7"], 1, &["e306"]);
    assert!(!e.contains("0000000000"), "{e}");
}
