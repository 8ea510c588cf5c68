//! Crash safety: `simulate --out`, `calibrate --out` and `reproduce --out` killed with SIGKILL
//! leave no partial file, no directory that mixes two runs and the user's own files untouched,
//! and a rerun into the same place works. A few kills here (seconds); the full count (≥ 50 per
//! command, release binary) is `python3 tools/kill_test.py --kills 50`.

#![cfg(unix)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_gantry-tau");
const NOTES: &str = "notes.txt";
const NOTES_TEXT: &str = "the user's own notes\n";

/// Relative path → content of every file below `dir`.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn hidden(rel: &str) -> bool {
    rel.split('/').any(|c| c.starts_with('.'))
}

/// The visible output files (not the manifest, not the user's notes).
fn outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    files(dir)
        .into_iter()
        .filter(|(k, _)| !hidden(k) && k != NOTES && k != "manifest.txt")
        .collect()
}

fn complete(args: &[String]) {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `args`, kills it with SIGKILL after `delay` unless it ended; `Some(success)` if it
/// ended by itself.
fn kill_after(args: &[String], delay: Duration) -> Option<bool> {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while start.elapsed() < delay {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status.success());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    None
}

/// After a kill: the notes are untouched, every visible output is the complete file of run A
/// or of run B, all from the same run, and any hidden file is a temporary one.
fn check(place: &Path, refs: &[BTreeMap<String, Vec<u8>>; 2], what: &str) {
    let all = files(place);
    assert_eq!(
        all.get(NOTES).map(Vec::as_slice),
        Some(NOTES_TEXT.as_bytes()),
        "{what}"
    );
    for f in all.keys().filter(|f| hidden(f)) {
        assert!(f.contains(".tmp"), "{what}: {f}");
    }
    let outs = outputs(place);
    let from: Vec<usize> = (0..2)
        .filter(|&r| outs.iter().all(|(f, b)| refs[r].get(f) == Some(b)))
        .collect();
    assert!(
        !from.is_empty(),
        "{what}: a partial file or files of two runs: {:?}",
        outs.keys().collect::<Vec<_>>()
    );
}

/// Kills run B at `delays` into a place holding a complete run A and the user's notes, checks
/// each state, then reruns B to completion: exactly B's files, the notes, no temporaries.
fn exercise(place: &Path, args: [Vec<String>; 2], refs: [BTreeMap<String, Vec<u8>>; 2]) {
    complete(&args[0]);
    std::fs::write(place.join(NOTES), NOTES_TEXT).unwrap();
    for (i, ms) in [5_u64, 30, 80, 150, 300].into_iter().enumerate() {
        let run = &args[(i + 1) % 2];
        let ended = kill_after(run, Duration::from_millis(ms));
        assert_ne!(ended, Some(false), "{run:?}: the rerun was refused");
        check(place, &refs, &format!("{run:?} killed after {ms} ms"));
    }
    complete(&args[1]);
    assert_eq!(outputs(place), refs[1]);
    assert!(files(place).keys().all(|f| !hidden(f)));
    assert_eq!(
        std::fs::read_to_string(place.join(NOTES)).unwrap(),
        NOTES_TEXT
    );
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| (*x).to_owned()).collect()
}

#[test]
fn a_killed_simulate_leaves_one_run_and_a_rerun_works() {
    let dir = tempfile::tempdir().unwrap();
    let args = |duration: &str, out: &Path| {
        let mut a = s(&["simulate", "--model-robot", "ideal", "--duration", duration]);
        a.extend(s(&["--settling-time", "0.1", "--out"]));
        a.push(out.display().to_string());
        a
    };
    let refs = ["0.3", "0.4"].map(|d| {
        let out = dir.path().join(format!("ref{d}"));
        complete(&args(d, &out));
        outputs(&out)
    });
    let place = dir.path().join("killed");
    exercise(&place, ["0.3", "0.4"].map(|d| args(d, &place)), refs);
}

#[test]
fn a_killed_calibrate_never_mixes_its_robot_files_with_an_earlier_runs() {
    let dir = tempfile::tempdir().unwrap();
    let data = ["1", "2"].map(|seed| {
        let c = dir.path().join(format!("campaign{seed}"));
        complete(
            &[
                s(&["campaign", "--poses", "60", "--layers", "2", "--seed", seed]),
                vec!["--out".into(), c.display().to_string()],
            ]
            .concat(),
        );
        c.join("measurements.csv").display().to_string()
    });
    let args = |data: &str, out: &Path| {
        let mut a = s(&["calibrate", "--model", "both", "--frame", "robot", "--data"]);
        a.push(data.to_owned());
        a.push("--out".into());
        a.push(out.join("cal.toml").display().to_string());
        a
    };
    let refs = [0, 1].map(|r| {
        let out = dir.path().join(format!("ref{r}"));
        complete(&args(&data[r], &out));
        let o = outputs(&out);
        assert!(o.len() >= 3, "{:?}", o.keys().collect::<Vec<_>>());
        o
    });
    let place = dir.path().join("killed");
    exercise(&place, [0, 1].map(|r| args(&data[r], &place)), refs);
}

/// `reproduce` takes too long in a debug build to finish here: it is killed early, into a
/// directory with an earlier complete run (its manifest) and into one that a killed run left
/// (a *running* manifest, a stale output, a temporary file). Either way the earlier run's files
/// are gone before the new run writes, the user's are kept, and the rerun is not refused.
#[test]
fn a_killed_reproduce_removes_the_earlier_run_first_and_a_rerun_cleans_up_after_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    std::fs::create_dir_all(out.join("control")).unwrap();
    std::fs::write(out.join("report.md"), "old report\n").unwrap();
    std::fs::write(out.join("control/sim_old.csv"), "t\n0\n").unwrap();
    std::fs::write(
        out.join("manifest.txt"),
        "# gantry-tau reproduce: an earlier run\nreport.md\ncontrol/sim_old.csv\n",
    )
    .unwrap();
    std::fs::write(out.join(NOTES), NOTES_TEXT).unwrap();
    let args = s(&["reproduce", "--quiet", "--duration", "0.5", "--out"])
        .into_iter()
        .chain([out.display().to_string()])
        .collect::<Vec<_>>();
    let state = |what: &str| {
        let all = files(&out);
        assert_eq!(
            all.get(NOTES).map(Vec::as_slice),
            Some(NOTES_TEXT.as_bytes()),
            "{what}"
        );
        assert!(!all.contains_key("control/sim_old.csv"), "{what}");
        assert_ne!(
            all.get("report.md").map(Vec::as_slice),
            Some(b"old report\n".as_slice()),
            "{what}"
        );
        let manifest = String::from_utf8(all["manifest.txt"].clone()).unwrap();
        assert!(manifest.contains("# state: running"), "{what}: {manifest}");
        assert!(manifest.lines().any(|l| l == NOTES), "{what}: {manifest}");
    };
    assert_eq!(kill_after(&args, Duration::from_millis(400)), None);
    state("first kill");
    // What a kill in the middle of writing leaves: a stale output and a temporary file.
    std::fs::write(out.join("report.md"), "half a rep").unwrap();
    std::fs::write(out.join(".report.md.Ab12Cd.tmp"), "half").unwrap();
    assert_eq!(kill_after(&args, Duration::from_millis(400)), None);
    state("second kill");
    assert!(!out.join(".report.md.Ab12Cd.tmp").exists());
    assert!(!out.join("report.md").exists());
}
