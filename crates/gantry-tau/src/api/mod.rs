//! One library call per command: a typed request in, a typed result out.
//!
//! Every front-end — the `gantry-tau` CLI, the Python bindings and `reproduce` — is a
//! translation of this module: it turns its arguments into a request, calls the function and
//! shows the result. Nothing a front-end does decides anything the library should decide (which
//! blunder detector, which model, which frame, which file names).
//!
//! The shape of each command (a file per command):
//! - `XxxOptions`: what the user chooses, with the CLI's option names (`snake_case`, the CLI's
//!   `--some-option` is `some_option`). It derives `serde::Deserialize` with
//!   `#[serde(default, deny_unknown_fields)]` and `Default` (the CLI's defaults), so that
//!   Python's keyword arguments become it through `pythonize::depythonize` and a misspelt
//!   option is an error that names it.
//! - `XxxRequest`: the options and the inputs, already parsed (robots, measurement sets, logs,
//!   trajectories) — the library reads no file; a front-end reads the text and calls the
//!   library's parser.
//! - `fn xxx(request: &XxxRequest) -> Result<Xxx, XxxError>`: the whole pipeline.
//! - `Xxx`: the result, every value the command shows or writes (files as [`OutputFile`]s,
//!   named by the library). It implements `serde::Serialize` with the keys and units of
//!   `docs/json.md` (dimensional keys carry their unit as a suffix; [`units`] converts), and
//!   that serialisation is the CLI's `--json`, the Python result and `reproduce`'s JSON.
//!
//! Text output (the CLI's printed lines) and plots are not here: the CLI prints from the
//! result's fields, and `gantry-tau-report` draws from them.

pub mod calibrate;
pub mod campaign;
pub mod delta_study;
pub mod dynamics;
pub mod export;
pub mod failure;
pub mod identify;
pub mod instruments;
pub mod jacobian;
pub mod kinematics;
pub mod plan;
pub mod reproduce;
pub mod robot;
pub mod rows;
pub mod simulate;
pub mod units;
pub mod validate;
pub mod workspace;

use serde::Serialize;

/// A file a command produces, as a value: the front-end decides where (the CLI writes it under
/// the path the user gave, Python returns it).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct OutputFile {
    /// The path, relative to the output the user named (or the name the user gave).
    pub path: String,
    /// The contents (UTF-8 text: TOML, CSV, JSON, XML).
    pub contents: String,
}
