//! Every command's `--json` against the rules of `docs/json.md`: standard output is one JSON
//! object; every numeric key ends in a unit suffix of the documented list or is a documented
//! dimensionless (or mixed-unit) key; the object names its robot; a failure prints the
//! documented `error` object with the exit code.

use std::path::Path;

use serde_json::Value;

use crate::util::gantry;

/// The schema document.
const SCHEMA: &str = include_str!("../../../../docs/json.md");

/// The backticked first cells of the table rows in the section `## {title}` of the schema.
fn table(title: &str) -> Vec<String> {
    let head = format!("## {title}");
    let section = SCHEMA
        .split("\n## ")
        .find(|s| format!("## {s}").starts_with(&head))
        .unwrap_or_else(|| panic!("docs/json.md has no section `{head}`"));
    section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`').map(|(k, _)| k.to_owned()))
        .collect()
}

/// Whether `v` is a number or an array (of arrays) of numbers and nulls with a number in it.
fn numeric(v: &Value) -> bool {
    match v {
        Value::Number(_) => true,
        Value::Array(a) => {
            a.iter().all(|x| x.is_null() || numeric(x)) && a.iter().any(|x| !x.is_null())
        }
        _ => false,
    }
}

/// The numeric keys of `v` (at any depth) that neither end in a unit suffix nor are listed.
fn violations(v: &Value, path: &str, suffixes: &[String], plain: &[String], out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let at = format!("{path}.{k}");
                if numeric(x)
                    && !suffixes.iter().any(|s| k.ends_with(s.as_str()))
                    && !plain.contains(k)
                {
                    out.push(at.clone());
                }
                violations(x, &at, suffixes, plain, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                violations(x, &format!("{path}[{i}]"), suffixes, plain, out);
            }
        }
        _ => {}
    }
}

/// Runs `args`; asserts exit `code` and that standard output is one JSON object.
fn run(args: &[&str], code: i32) -> Value {
    let out = gantry().args(args).output().expect("runs");
    assert_eq!(
        out.status.code(),
        Some(code),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: stdout is not one JSON value ({e})"));
    assert!(v.is_object(), "{args:?}: not an object: {v}");
    v
}

/// A success: the object follows the unit rule and names the robot (or the samples).
fn success(args: &[&str]) -> Value {
    let v = run(args, 0);
    let suffixes = table("Unit suffixes");
    let mut plain = table("Dimensionless keys");
    plain.extend(table("Mixed-unit keys"));
    assert!(
        suffixes.len() >= 8 && plain.len() >= 10,
        "schema tables read"
    );
    let mut bad = Vec::new();
    violations(&v, "", &suffixes, &plain, &mut bad);
    assert!(
        bad.is_empty(),
        "{args:?}: numeric keys without a unit: {bad:?}"
    );
    let names = ["robot", "default", "shell"];
    assert!(
        names.iter().any(|k| v.get(*k).is_some()),
        "{args:?}: no robot key in {v}"
    );
    v
}

/// A failure: the documented error object, and the same exit code.
fn failure(args: &[&str], code: i32, kind: &str) {
    let v = run(args, code);
    let e = &v["error"];
    assert_eq!(v.as_object().map(serde_json::Map::len), Some(1), "{v}");
    assert_eq!(e["kind"], kind, "{args:?}: {v}");
    assert_eq!(e["exit_code"], code, "{args:?}: {v}");
    assert!(e["message"].as_str().is_some_and(|m| !m.is_empty()), "{v}");
    let kinds = table("Error kinds");
    assert!(kinds.iter().any(|k| k == kind), "{kind} not documented");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn kinematics_and_dynamics_follow_the_schema() {
    for model in ["parallel", "nonparallel", "general"] {
        let m: [&'static str; 5] = ["--model", model, "--robot", "sec2d-test", "--json"];
        let with =
            |a: &[&'static str]| -> Vec<&'static str> { a.iter().chain(&m).copied().collect() };
        success(&with(&["ik", "--tcp", "0.75,2.3,-0.7"]));
        success(&with(&["ik", "--tcp", "0.75,2.3,-0.7", "--all"]));
        success(&with(&["fk", "--q", "1.02,0.76,0.89", "--both"]));
        success(&with(&["jacobian", "--q", "1.02,0.76,0.89"]));
        success(&with(&[
            "dynamics",
            "--x",
            "0.75,2.3,-0.7",
            "--xd",
            "0.1,0,0",
        ]));
        success(&with(&["dynamics", "--q", "1,0.8,0.9", "--tau", "10,0,0"]));
    }
    failure(&["ik", "--tcp", "99,0,0", "--json"], 1, "no_answer");
    failure(&["ik", "--tcp", "1,2", "--json"], 2, "data");
    failure(&["fk", "--json", "--bogus"], 2, "usage");
    failure(
        &[
            "jacobian",
            "--json",
            "--robot",
            "nosuch.toml",
            "--q",
            "1,1,1",
        ],
        2,
        "data",
    );
    failure(
        &["dynamics", "--json", "--q", "1,1,1", "--qd", "x"],
        2,
        "data",
    );
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("tcp.csv");
    std::fs::write(&csv, "x,y,z\n0.75,2.3,-0.7\n").unwrap();
    let out = dir.path().join("q.csv");
    success(&["ik", "--json", "--csv", s(&csv), "--out", s(&out)]);
    failure(&["ik", "--json", "--csv", s(&csv)], 2, "usage");
    let none = dir.path().join("none.csv");
    failure(
        &["ik", "--json", "--csv", s(&none), "--out", s(&out)],
        2,
        "io",
    );
}

#[test]
fn plan_follows_the_schema() {
    let dir = std::env::temp_dir().join(format!("gantry-tau-json-plan-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    let v = success(&[
        "plan",
        "--robot",
        "sec2d-test",
        "--grid",
        "60",
        "--tcp-speed",
        "1",
        "--out",
        out,
        "--json",
    ]);
    assert!(
        v["worst"]["force_ratio"][0].as_f64().unwrap() <= 1.0 + 1e-9,
        "{v}"
    );
    assert!(dir.join("trajectory.csv").exists());
    failure(
        &[
            "plan",
            "--robot",
            "sec2d-test",
            "--friction",
            "--out",
            out,
            "--json",
        ],
        2,
        "usage",
    );
    failure(
        &[
            "plan",
            "--robot",
            "sec2d-test",
            "--path",
            "line",
            "--from",
            "0.75,2.3,-0.7",
            "--to",
            "0.75,2.3,9",
            "--out",
            out,
            "--json",
        ],
        1,
        "no_answer",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn robot_workspace_completions_follow_the_schema() {
    success(&["robot", "list", "--json"]);
    success(&["robot", "show", "ideal", "--json"]);
    failure(&["robot", "show", "nosuch", "--json"], 2, "data");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("r.toml");
    let shown = gantry().args(["robot", "show"]).output().unwrap();
    std::fs::write(&file, shown.stdout).unwrap();
    success(&["robot", "check", s(&file), "--json"]);
    failure(
        &["robot", "check", s(&dir.path().join("none.toml")), "--json"],
        2,
        "io",
    );
    let out = dir.path().join("ws");
    success(&["workspace", "--n", "3", "--json", "--out", s(&out)]);
    let far = ["--min", "50,50,50", "--max", "51,51,51"];
    failure(
        &[
            &["workspace", "--n", "3", "--json", "--out", s(&out)],
            &far[..],
        ]
        .concat(),
        1,
        "no_answer",
    );
    let xml = dir.path().join("robot.xml");
    success(&["export", "--json", "--out", s(&xml)]);
    failure(&["export", "--json"], 2, "usage");
    failure(
        &["export", "--q", "40,0,0", "--json", "--out", s(&xml)],
        1,
        "no_answer",
    );
    success(&["completions", "bash", "--json"]);
    failure(&["completions", "tcsh", "--json"], 2, "usage");
}

#[test]
fn campaign_calibrate_validate_simulate_reproduce_follow_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let camp = d.join("c");
    success(&[
        "campaign",
        "--poses",
        "120",
        "--layers",
        "3",
        "--json",
        "--out",
        s(&camp),
    ]);
    failure(
        &["campaign", "--poses", "0", "--json", "--out", s(&camp)],
        2,
        "data",
    );
    let designed = success(&[
        "campaign",
        "--poses",
        "300",
        "--design",
        "30",
        "--json",
        "--out",
        s(&d.join("designed")),
    ]);
    assert!(
        designed["design"]["design"]["o1_m"].is_number(),
        "{designed}"
    );
    let data = camp.join("measurements.csv");
    let robot = d.join("cal.toml");
    let v = success(&[
        "calibrate",
        "--data",
        s(&data),
        "--json",
        "--floor-sigma",
        "25e-6",
        "--floor-trials",
        "2",
        "--explicit",
        "--out",
        s(&robot),
    ]);
    assert!(v["nonparallel"]["validation"]["mean_mm"].is_number(), "{v}");
    let v = success(&["calibrate", "--data", s(&data), "--json", "--model", "all"]);
    assert!(v["general"]["validation"]["mean_mm"].is_number(), "{v}");
    assert!(v["general"]["adequacy"]["ratio"].is_number(), "{v}");
    let v = success(&[
        "calibrate",
        "--data",
        s(&data),
        "--json",
        "--model",
        "general",
        "--track-maps",
        "8",
        "--track-map-selection",
        "always",
    ]);
    let fitted = &v["general"]["track_maps"]["fitted"];
    assert_eq!(fitted["bands"].as_array().map(Vec::len), Some(9), "{v}");
    failure(
        &["calibrate", "--data", s(&d.join("none.csv")), "--json"],
        2,
        "io",
    );
    success(&[
        "validate",
        "--data",
        s(&data),
        "--robot",
        s(&d.join("cal-nonparallel.toml")),
        "--json",
    ]);
    failure(
        &[
            "validate",
            "--data",
            s(&camp.join("true_robot.toml")),
            "--json",
        ],
        2,
        "data",
    );
    let sim = [
        "simulate",
        "--duration",
        "0.5",
        "--settling-time",
        "0.2",
        "--json",
    ];
    let v = success(&sim);
    assert!(v["summary"]["tcp_error_rms_mm"].is_number(), "{v}");
    failure(&[&sim[..], &["--control-rate", "0"]].concat(), 2, "usage");
    let rep = d.join("report");
    let v = success(&["reproduce", "--duration", "0.5", "--json", "--out", s(&rep)]);
    assert!(
        v["calibration"]["nonparallel"]["mean_mm"].is_number(),
        "{v}"
    );
    failure(
        &["reproduce", "--duration", "0", "--json", "--out", s(&rep)],
        2,
        "usage",
    );
}

#[test]
fn instrument_campaigns_and_their_calibration_follow_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let c = success(&[
        "campaign",
        "--instrument",
        "ballbar",
        "--samples",
        "40",
        "--json",
        "--out",
        s(&d.join("bb")),
    ]);
    assert_eq!(c["instrument"], "ballbar");
    let bb = d.join("bb/ballbar.csv");
    let v = success(&[
        "calibrate-instruments",
        "--json",
        "--ballbar",
        s(&bb),
        "--ballbar-length",
        "0.3",
        "--ballbar-length-known",
    ]);
    assert!(v["identifiability"]["gauges"].is_array(), "{v}");
    failure(
        &[
            "calibrate-instruments",
            "--json",
            "--ballbar",
            s(&bb),
            "--ballbar-length",
            "0.3",
        ],
        1,
        "no_answer",
    );
    success(&[
        "campaign",
        "--instrument",
        "probe",
        "--samples",
        "20",
        "--json",
        "--out",
        s(&d.join("pr")),
    ]);
}

#[test]
fn delta_study_and_firmware_export_follow_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let v = success(&["delta-study", "--json"]);
    assert_eq!(v["robot"], "linear-delta");
    assert!(v["rows"].as_array().is_some_and(|r| r.len() == 6));
    let v = success(&[
        "export",
        "--robot",
        "linear-delta",
        "--format",
        "klipper",
        "--json",
        "--out",
        s(&dir.path().join("printer.cfg")),
    ]);
    assert_eq!(v["format"], "klipper");
    assert!(v["firmware"]["firmware"]["radius_m"].is_number());
    failure(
        &[
            "export",
            "--format",
            "rrf",
            "--json",
            "--out",
            s(&dir.path().join("x.g")),
        ],
        2,
        "data",
    );
}
