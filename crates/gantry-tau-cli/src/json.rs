//! The JSON forms of `--json` (the schema is `docs/json.md`): the error object, and the objects
//! built from library results. Rule: every dimensional key names its unit as a suffix (`_m`,
//! `_mm`, `_deg`, `_n`, …); dimensionless keys have none.

use serde_json::{Value, json};

use crate::common::{NoAnswer, Usage};

/// Whether the command line asks for JSON: a `--json` before any `--`. Read from the raw
/// arguments, so that a usage error (which clap reports before anything is parsed) is also
/// printed as a JSON error object.
pub fn requested() -> bool {
    std::env::args_os()
        .skip(1)
        .take_while(|a| a != "--")
        .any(|a| a == "--json")
}

/// The kind of an error, as the `error.kind` key says it: `usage` (the command line), `io`
/// (a file could not be read or written), `no_answer` (the computation ran but has no answer,
/// exit 1) or `data` (an input is invalid).
pub fn error_kind(e: &anyhow::Error, exit_code: u8) -> &'static str {
    use gantry_tau::api::failure::Failure;
    let usage = |c: &(dyn std::error::Error + 'static)| {
        c.downcast_ref::<Usage>().is_some()
            || c.downcast_ref::<Failure>()
                .is_some_and(|f| matches!(f, Failure::Usage(_)))
    };
    if e.chain().any(usage) {
        "usage"
    } else if exit_code == 1 || e.chain().any(|c| c.downcast_ref::<NoAnswer>().is_some()) {
        "no_answer"
    } else if e
        .chain()
        .any(|c| c.downcast_ref::<std::io::Error>().is_some())
    {
        "io"
    } else {
        "data"
    }
}

/// `{"error": {"kind": .., "message": .., "exit_code": ..}}`.
pub fn error_object(kind: &str, message: &str, exit_code: u8) -> Value {
    json!({"error": {"kind": kind, "message": message, "exit_code": exit_code}})
}

/// Prints `value` as one pretty-printed JSON object on standard output, the keys of every
/// object in alphabetical order (as a `serde_json::Value` orders them).
pub fn print(value: &impl serde::Serialize) -> anyhow::Result<()> {
    println!(
        "{}",
        serde_json::to_string_pretty(&serde_json::to_value(value)?)?
    );
    Ok(())
}
