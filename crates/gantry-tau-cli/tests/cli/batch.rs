//! Batch commands (`ik --csv`, `fk --csv`, `validate --data`): one row at a time in bounded
//! memory, a status per row, exit 1 with the count when rows failed.

use gantry_tau::Model;
use gantry_tau::calibration::{Split, parse_csv, split, validate, validate_robot};
use gantry_tau::robot::samples;

use crate::util::gantry;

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
fn batch_ik_and_fk_write_a_status_per_row_and_go_on_past_a_failed_row() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("tcp.csv");
    std::fs::write(&input, "x,y,z\n0.5,2.2,-0.8\n5,5,5\n0.7,2.3,-0.7\n").unwrap();
    let q = dir.path().join("q.csv");
    let out = gantry()
        .args(["ik", "--csv"])
        .arg(&input)
        .arg("--out")
        .arg(&q)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: 1 of 3 rows failed; see the status column\n"
    );
    let rows = cells(&std::fs::read_to_string(&q).unwrap());
    assert_eq!(rows[0], ["x", "y", "z", "q1", "q2", "q3", "status"]);
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[1][6], "ok");
    assert_eq!(rows[3][6], "ok");
    assert_eq!(rows[2][..6], ["5", "5", "5", "", "", ""]);
    assert!(
        rows[2][6].starts_with("pose unreachable: chain"),
        "{:?}",
        rows[2]
    );

    // The solved rows' q back through fk give the TCPs again; a failed row says why.
    let back = dir.path().join("back.csv");
    let mut q_in = String::from("q1,q2,q3\n");
    for r in [&rows[1], &rows[3]] {
        q_in.push_str(&format!("{},{},{}\n", r[3], r[4], r[5]));
    }
    q_in.push_str("3.6,3.6,3.6\n");
    std::fs::write(&back, q_in).unwrap();
    let out = gantry().args(["fk", "--csv"]).arg(&back).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "error: 1 of 3 rows failed; see the status column"
    );
    let fk = cells(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(
        fk[0],
        ["q1", "q2", "q3", "x", "y", "z", "rx", "ry", "rz", "status"]
    );
    for (f, i) in [(&fk[1], &rows[1]), (&fk[2], &rows[3])] {
        assert_eq!(f[9], "ok");
        for k in 0..3 {
            let (a, b): (f64, f64) = (f[3 + k].parse().unwrap(), i[k].parse().unwrap());
            assert!((a - b).abs() < 1e-9, "{f:?} vs {i:?}");
        }
    }
    assert_eq!(fk[3][3..9], ["", "", "", "", "", ""]);
    assert!(fk[3][9].contains("out of stroke"), "{:?}", fk[3]);
}

#[test]
fn a_batch_where_every_row_succeeds_exits_0_with_ok_statuses() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("tcp.csv");
    std::fs::write(&input, "x,y,z\n0.5,2.2,-0.8\n0.7,2.3,-0.7\n").unwrap();
    for model in ["parallel", "nonparallel", "general"] {
        let out = gantry()
            .args(["ik", "--model", model, "--csv"])
            .arg(&input)
            .output()
            .unwrap();
        assert!(out.status.success(), "{model}");
        assert!(out.stderr.is_empty());
        let rows = cells(&String::from_utf8(out.stdout).unwrap());
        assert!(rows[1..].iter().all(|r| r[6] == "ok"), "{rows:?}");
    }
}

#[test]
fn a_malformed_row_stops_the_batch_and_leaves_the_output_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("tcp.csv");
    let rows = "0.5,2.2,-0.8\n".repeat(5000);
    std::fs::write(&input, format!("x,y,z\n{rows}0.7,oops,-0.7\n")).unwrap();
    let q = dir.path().join("q.csv");
    std::fs::write(&q, "previous\n").unwrap();
    let out = gantry()
        .args(["ik", "--csv"])
        .arg(&input)
        .arg("--out")
        .arg(&q)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("row 5002") && err.contains("`y`"), "{err}");
    assert_eq!(std::fs::read_to_string(&q).unwrap(), "previous\n");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 2, "no temporary file left");
}

#[cfg(unix)]
#[test]
fn a_pipe_as_output_is_written_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("tcp.csv");
    std::fs::write(&input, "x,y,z\n0.5,2.2,-0.8\n").unwrap();
    let fifo = dir.path().join("pipe");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = fifo.clone();
    std::thread::spawn(move || {
        let _ = tx.send(std::fs::read_to_string(reader));
    });
    gantry()
        .args(["ik", "--csv"])
        .arg(&input)
        .arg("--out")
        .arg(&fifo)
        .assert()
        .success();
    assert!(
        std::fs::metadata(&fifo).unwrap().file_type().is_fifo(),
        "the pipe was replaced"
    );
    let text = rx
        .recv_timeout(std::time::Duration::from_secs(30))
        .unwrap()
        .unwrap();
    assert!(
        text.starts_with("x,y,z,q1,q2,q3,status\n0.5,2.2,-0.8,"),
        "{text}"
    );
}

/// Heap (data segment) of the batch runs, bytes: collecting a 200 000-row table needed over
/// 30 MB; streaming needs about 1 MB, plus 8 (text) or 16 (JSON) bytes per validation pose.
#[cfg(target_os = "linux")]
const HEAP_LIMIT: u64 = 12_000_000;

/// Runs `gantry-tau args` with its heap capped at [`HEAP_LIMIT`] (an allocation beyond it
/// aborts the process) and asserts success.
#[cfg(target_os = "linux")]
fn run_with_capped_heap(args: &[std::ffi::OsString]) {
    use std::os::unix::process::CommandExt;
    let mut cmd = std::process::Command::new(assert_cmd::cargo::cargo_bin("gantry-tau"));
    cmd.args(args).stdout(std::process::Stdio::null());
    // SAFETY: `setrlimit` is async-signal-safe and touches no memory of the parent.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: HEAP_LIMIT,
                rlim_max: HEAP_LIMIT,
            };
            if libc::setrlimit(libc::RLIMIT_DATA, &limit) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{args:?} within a {HEAP_LIMIT}-byte heap: {:?} {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
            .lines()
            .next()
            .unwrap_or("")
    );
}

#[cfg(target_os = "linux")]
#[test]
fn batch_commands_run_in_a_heap_that_does_not_grow_with_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let n = 200_000;
    let (mut tcp, mut q, mut meas) = (
        String::from("x,y,z\n"),
        String::from("q1,q2,q3\n"),
        String::from("q1,q2,q3,x,y,z\n"),
    );
    for k in 0..n {
        let t = k as f64 / n as f64;
        tcp.push_str(&format!("{},{},{}\n", 0.6 + 0.2 * t, 2.2 + 0.1 * t, -0.75));
        let qk = format!("{},{},{}", 0.9 + 0.05 * t, 0.6 + 0.05 * t, 0.7 + 0.05 * t);
        q.push_str(&qk);
        q.push('\n');
        meas.push_str(&format!("{qk},0.5,2.2,-0.8\n"));
    }
    let file = |name: &str, text: String| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.into_os_string()
    };
    let (tcp, q, meas) = (file("tcp.csv", tcp), file("q.csv", q), file("m.csv", meas));
    let out = d.join("out.csv").into_os_string();
    let os = |a: &[&str]| -> Vec<std::ffi::OsString> { a.iter().map(Into::into).collect() };
    for (mut args, input) in [
        (os(&["ik", "--csv"]), &tcp),
        (os(&["fk", "--csv"]), &q),
        (os(&["validate", "--model", "parallel", "--data"]), &meas),
        (os(&["validate", "--json", "--data"]), &meas),
    ] {
        args.push(input.clone());
        if args[0] != "validate" {
            args.extend([std::ffi::OsString::from("--out"), out.clone()]);
        }
        run_with_capped_heap(&args);
    }
}

#[test]
fn streamed_validation_is_the_library_validation_for_every_split() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = gantry()
        .args(["campaign", "--poses", "60", "--out"])
        .arg(d)
        .output()
        .unwrap();
    assert!(run.status.success());
    // Every seventh pose out of stroke: its FK fails.
    let text = std::fs::read_to_string(d.join("measurements.csv")).unwrap();
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i > 0 && i % 7 == 0 {
                format!("3.6,{}", l.split_once(',').unwrap().1)
            } else {
                l.to_owned()
            }
        })
        .collect();
    let data = d.join("m.csv");
    std::fs::write(&data, lines.join("\n") + "\n").unwrap();
    let set = parse_csv(&std::fs::read_to_string(&data).unwrap()).unwrap();
    let robot = samples::load(samples::DEFAULT).unwrap();
    for (arg, rule) in [
        ("all", None),
        ("alternate", Some(Split::Alternate)),
        ("first:0.3", Some(Split::FirstFraction(0.3))),
        ("every:4", Some(Split::EveryNth(4))),
    ] {
        let poses = rule.map_or(set.measurements.clone(), |r| split(&set.measurements, r).1);
        for model in ["parallel", "general"] {
            let kind = model.parse().unwrap();
            let expected = match Model::new(&robot, kind).unwrap() {
                Model::Chain(m) => validate(&m, &poses),
                Model::General(r) => validate_robot(&r, &poses),
            };
            let v = crate::util::json(&[
                "validate",
                "--json",
                "--model",
                model,
                "--split",
                arg,
                "--data",
                data.to_str().unwrap(),
            ]);
            let got: Vec<Option<f64>> = v["errors_mm"]
                .as_array()
                .unwrap()
                .iter()
                .map(serde_json::Value::as_f64)
                .collect();
            let want: Vec<Option<f64>> =
                expected.errors.iter().map(|e| e.map(|e| e * 1e3)).collect();
            // serde_json's parser may be one ulp off the printed shortest form.
            assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(&want) {
                match (g, w) {
                    (Some(g), Some(w)) => {
                        assert!((g - w).abs() <= 1e-15 * w.abs(), "{arg}, {model}")
                    }
                    _ => assert_eq!(g, w, "{arg}, {model}"),
                }
            }
            assert!(want.iter().any(Option::is_none), "{arg}: some pose fails");
            for k in ["mean_mm", "median_mm", "p95_mm", "max_mm", "rms_mm"] {
                let got = v["stats"][k].as_f64().unwrap();
                let want = serde_json::to_value(expected.stats).unwrap()[k.trim_end_matches("_mm")]
                    .as_f64()
                    .unwrap()
                    * 1e3;
                assert!(
                    (got - want).abs() <= 1e-15 * want.abs(),
                    "{arg}, {model}, {k}"
                );
            }
            assert_eq!(
                v["stats"]["failed"].as_u64(),
                Some(expected.stats.failed as u64)
            );
        }
    }
}
