//! Files: every output is written atomically, nothing is written when a command fails, and
//! `reproduce` never mixes runs in one report directory.

use std::path::Path;

use crate::util::gantry;

/// The names of the entries of `dir`, sorted (hidden temporary files included).
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn calibrate_with_a_bad_option_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    gantry()
        .args(["campaign", "--poses", "60", "--layers", "2", "--out"])
        .arg(d.join("c"))
        .assert()
        .success();
    for bad in ["--floor-sigma=0", "--floor-sigma=nan", "--floor-sigma=-1"] {
        let out = gantry()
            .args(["calibrate", "--data"])
            .arg(d.join("c/measurements.csv"))
            .arg("--out")
            .arg(d.join("out/p.toml"))
            .arg(bad)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--floor-sigma"),
            "{bad}"
        );
        assert!(!d.join("out").exists(), "{bad} wrote {:?}", entries(d));
    }
}

#[test]
fn an_existing_output_is_replaced_as_a_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q.csv");
    std::fs::write(
        &out,
        "old content that is longer than the new one\n".repeat(50),
    )
    .unwrap();
    gantry()
        .args(["ik", "--csv"])
        .arg({
            let input = dir.path().join("in.csv");
            std::fs::write(&input, "x,y,z\n0.5,2.3,-0.7\n").unwrap();
            input
        })
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(!text.contains("old content"), "{text}");
    assert_eq!(
        entries(dir.path()),
        ["in.csv", "q.csv"],
        "no temporary file left"
    );
}

#[test]
fn reproduce_with_a_bad_robot_creates_no_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let run = gantry()
        .args(["reproduce", "--quiet", "--robot", "no-such-robot", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(!out.exists());
}

#[test]
fn reproduce_refuses_a_non_empty_directory_without_a_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("mine.txt"), "keep").unwrap();
    let run = gantry()
        .args(["reproduce", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("manifest.txt"));
    assert_eq!(entries(&out), ["mine.txt"]);
}

#[test]
fn reproduce_manifest_that_points_outside_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(dir.path().join("precious.txt"), "keep").unwrap();
    std::fs::write(out.join("manifest.txt"), "../precious.txt\n").unwrap();
    let run = gantry()
        .args(["reproduce", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(dir.path().join("precious.txt").exists());
}

#[test]
fn robot_check_takes_a_sample_name_like_every_robot_option() {
    let out = crate::util::gantry()
        .args(["robot", "check", "lth-prototype"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("valid robot"));
    let out = crate::util::gantry()
        .args(["robot", "check", "no-such-robot.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Every file a command writes (through temporary file and rename) has the mode `File::create`
/// gives under the caller's umask, 0666 & !umask, not the temporary file's 0600.
#[cfg(unix)]
#[test]
fn written_files_get_the_umask_mode_not_0600() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_gantry-tau");
    for (umask, expected) in [("022", 0o644), ("027", 0o640), ("002", 0o664)] {
        let out = dir.path().join(format!("c{umask}"));
        let robot = dir.path().join(format!("r{umask}.toml"));
        let run = |args: &[&std::ffi::OsStr]| {
            let status = std::process::Command::new("sh")
                .arg("-c")
                .arg(format!("umask {umask} && exec \"$0\" \"$@\""))
                .arg(bin)
                .args(args)
                .output()
                .unwrap();
            assert!(status.status.success(), "{args:?}: {status:?}");
        };
        run(&[
            "campaign".as_ref(),
            "--poses".as_ref(),
            "60".as_ref(),
            "--layers".as_ref(),
            "2".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        run(&[
            "calibrate".as_ref(),
            "--data".as_ref(),
            out.join("measurements.csv").as_os_str(),
            "--model".as_ref(),
            "nonparallel".as_ref(),
            "--out".as_ref(),
            robot.as_os_str(),
        ]);
        let mut files: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.push(robot);
        assert!(files.len() >= 3, "{files:?}");
        for f in files {
            let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o7777;
            assert_eq!(mode, expected, "umask {umask}: {} is {mode:o}", f.display());
        }
    }
}
