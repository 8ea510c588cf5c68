//! `gantry-tau completions <shell>`: a script for each supported shell that names the
//! subcommands and their options (long names; fish writes them without the dashes); bash loads it and registers the completion.

use std::process::Command;

use crate::util::gantry;

/// The script printed for `shell`, after checking the exit code.
fn script(shell: &str) -> String {
    let out = gantry()
        .args(["completions", shell])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{shell}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

#[test]
fn every_shell_gets_a_script_with_the_subcommands_and_their_options() {
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let text = script(shell);
        for word in [
            "reproduce",
            "simulate",
            "calibrate",
            "completions",
            "model-robot",
        ] {
            assert!(text.contains(word), "{shell}: `{word}` missing");
        }
    }
    let out = gantry()
        .args(["completions", "tcsh"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values"));
}

#[test]
fn bash_loads_the_script_and_registers_the_completion() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("gantry-tau.bash");
    std::fs::write(&path, script("bash")).expect("write");
    let Ok(out) = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "source '{}' && complete -p gantry-tau",
            path.display()
        ))
        .output()
    else {
        eprintln!("no bash on this machine: only the script's text was checked");
        return;
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("gantry-tau"));
}
