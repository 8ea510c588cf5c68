//! `gantry-tau dynamics` as a specification: the JSON form, model agreement on the ideal robot,
//! forward/inverse round trip, trajectory CSV, exit codes.

use crate::util::{gantry, json, vec3};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

const STATE: [&str; 6] = [
    "--x",
    "0.7,2.3,-0.7",
    "--xd",
    "0.5,-0.2,0.3",
    "--xdd",
    "2,1,-3",
];

#[test]
fn the_three_models_agree_on_the_ideal_robot() {
    let tau = |model: &str| {
        let mut a = vec!["dynamics", "--robot", "ideal", "--model", model, "--json"];
        a.extend(STATE);
        vec3(&json(&a)["tau_n"])
    };
    let general = tau("general");
    // The corrected paper model is exact for the ideal robot (printed to 17 digits).
    assert!(dist(tau("paper"), general) < 1e-8, "{general:?}");
    assert!(dist(tau("nonparallel"), general) < 1e-8);
}

#[test]
fn forward_inverts_inverse_through_the_json_forms() {
    let mut a = vec!["dynamics", "--robot", "sec2d-test", "--json"];
    a.extend(STATE);
    let inv = json(&a);
    let q = vec3(&inv["q_m"]);
    let tau = vec3(&inv["tau_n"]);
    let s = |v: [f64; 3]| format!("{},{},{}", v[0], v[1], v[2]);
    let (qs, ts) = (s(q), s(tau));
    // q̈ for τ at the same state, zero velocity: compare with the joint-space inverse.
    let fwd = json(&[
        "dynamics",
        "--robot",
        "sec2d-test",
        "--json",
        "--q",
        &qs,
        "--tau",
        &ts,
    ]);
    let qdd = vec3(&fwd["qdd_m_s2"]);
    let back = json(&[
        "dynamics",
        "--robot",
        "sec2d-test",
        "--json",
        "--q",
        &qs,
        "--qdd",
        &s(qdd),
    ]);
    assert!(dist(vec3(&back["tau_n"]), tau) < 1e-8);
}

/// The cells of a CSV text, header included.
fn cells(text: &str) -> Vec<Vec<String>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes())
        .records()
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect()
}

#[test]
fn trajectory_csv_gives_one_row_per_sample_with_a_status() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("traj.csv");
    std::fs::write(
        &input,
        "t,x,y,z,xd,yd,zd,xdd,ydd,zdd\n0,0.7,2.3,-0.7,0,0,0,0,0,0\n0.1,0.75,2.3,-0.7,0.5,0,0,1,0,0\n",
    )
    .unwrap();
    let out = dir.path().join("tau.csv");
    gantry()
        .args(["dynamics", "--model", "paper", "--csv"])
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let rows = cells(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(
        rows[0],
        ["t", "q1", "q2", "q3", "tau1", "tau2", "tau3", "status"]
    );
    assert_eq!(rows.len(), 3);
    assert!(
        rows[1..]
            .iter()
            .all(|r| r[7] == "ok" && r[..7].iter().all(|c| !c.is_empty()))
    );
}

/// As `ik --csv`/`fk --csv`: a failed row gets its reason in `status` and empty answer cells,
/// the rows after it are computed, and the run exits 1 with the count on stderr.
#[test]
fn trajectory_csv_goes_on_past_a_failed_row_and_exits_1_with_the_count() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("traj.csv");
    std::fs::write(
        &input,
        "t,x,y,z,xd,yd,zd,xdd,ydd,zdd\n0,0.7,2.3,-0.7,0,0,0,0,0,0\n0.1,0.7,2.3,6.0,0,0,0,0,0,0\n\
         0.2,0.75,2.3,-0.7,0.5,0,0,1,0,0\n",
    )
    .unwrap();
    for model in ["paper", "nonparallel", "general"] {
        let o = gantry()
            .args(["dynamics", "--model", model, "--csv"])
            .arg(&input)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{model}: a row without an answer");
        assert_eq!(
            String::from_utf8_lossy(&o.stderr),
            "error: 1 of 3 rows failed; see the status column\n",
            "{model}"
        );
        let rows = cells(&String::from_utf8(o.stdout).unwrap());
        assert_eq!(rows.len(), 4, "{model}");
        assert_eq!(rows[1][7], "ok");
        assert_eq!(rows[3][7], "ok", "{model}: the row after the failed one");
        assert_eq!(rows[2][..7], ["0.1", "", "", "", "", "", ""], "{model}");
        assert!(rows[2][7].contains("unreachable"), "{model}: {:?}", rows[2]);
    }
    // Joint-space input: the cart positions are the row's own, kept; τ is empty.
    std::fs::write(
        &input,
        "t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3\n0,1,1,1,0,0,0,0,0,0\n0.1,1,1,1,0,0,0,1e308,0,0\n",
    )
    .unwrap();
    let out = dir.path().join("tau.csv");
    let o = gantry()
        .args(["dynamics", "--model", "paper", "--csv"])
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let rows = cells(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(rows[1][7], "ok");
    assert_eq!(rows[2][..7], ["0.1", "1", "1", "1", "", "", ""]);
    assert!(!rows[2][7].is_empty() && rows[2][7] != "ok");
}

#[test]
fn a_malformed_trajectory_row_is_a_data_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("traj.csv");
    std::fs::write(
        &input,
        "t,x,y,z,xd,yd,zd,xdd,ydd,zdd\n0,0.7,2.3,-0.7,0,0,0,0,0,0\n0.1,0.7,abc,-0.7,0,0,0,0,0,0\n",
    )
    .unwrap();
    let o = gantry()
        .args(["dynamics", "--csv"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("row 3"));
}

#[test]
fn missing_state_is_a_usage_error() {
    gantry().args(["dynamics"]).assert().code(2);
    gantry().args(["dynamics", "--q", "1,2"]).assert().code(2);
}
