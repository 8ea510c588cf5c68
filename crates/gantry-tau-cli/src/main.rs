//! The `gantry-tau` command-line tool: a thin adapter over the `gantry-tau` library.
//!
//! Exit codes: 0 success; 1 the computation ran but has no answer (unreachable pose, singular,
//! not converged, diverged); 2 usage, file or data errors.

mod cli;
mod cmd;
mod common;
mod kin;
mod measurements;
mod output;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    restore_sigpipe();
    let args = cli::Cli::parse();
    match cmd::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(common::exit_code(&e))
        }
    }
}

/// Lets `gantry-tau ... | head` end quietly, as command-line tools do, instead of panicking on
/// the broken pipe.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called once at start-up before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
