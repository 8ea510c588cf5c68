//! Helpers shared by the CLI specification tests.

use assert_cmd::Command;
use serde_json::Value;

/// The `gantry-tau` binary.
pub fn gantry() -> Command {
    Command::cargo_bin("gantry-tau").expect("binary built")
}

/// Runs `args`, asserts success and parses standard output as one JSON object.
pub fn json(args: &[&str]) -> Value {
    let out = gantry().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// A JSON array of three numbers.
pub fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().expect("array");
    assert_eq!(a.len(), 3);
    std::array::from_fn(|i| a[i].as_f64().expect("number"))
}
