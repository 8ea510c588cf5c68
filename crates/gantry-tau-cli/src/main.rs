//! The `gantry-tau` command-line tool: a thin adapter over the `gantry-tau` library.
//!
//! Exit codes: 0 success; 1 the computation ran but has no answer (unreachable pose, singular,
//! not converged, diverged); 2 usage, file or data errors.

mod cli;
mod cmd;
mod common;
mod kin;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cmd::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(common::exit_code(&e))
        }
    }
}
