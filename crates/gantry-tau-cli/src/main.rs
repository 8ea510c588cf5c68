//! The `gantry-tau` command-line tool: a thin adapter over the `gantry-tau` library.
//!
//! Exit codes: 0 success; 1 the computation ran but has no answer (unreachable pose, singular,
//! not converged, diverged; a row of a batch `ik`/`fk` failed); 2 usage, file or data errors.
//! Under `--json` an error is also printed on standard output as
//! `{"error": {"kind", "message", "exit_code"}}` (`docs/json.md`).

mod batch;
mod cli;
mod cmd;
mod columns;
mod common;
mod json;
mod measurements;
mod out_dir;
mod output;
mod plot_args;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    restore_sigpipe();
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        // Help and version go to standard output in full; a usage error is its first line
        // (`error: ...`), exit 2.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            // The message lines before `Usage:` (clap puts the missing arguments on their own
            // lines), joined.
            let text = e.to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            let message = output::readable_numbers(&lines.join(" "));
            eprintln!("{message}");
            if json::requested() {
                let message = message.strip_prefix("error: ").unwrap_or(&message);
                println!("{}", json::error_object("usage", message, 2));
            }
            return ExitCode::from(2);
        }
    };
    match cmd::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let message = output::one_line(&e);
            let code = common::exit_code(&e);
            eprintln!("error: {message}");
            if json::requested() {
                println!(
                    "{}",
                    json::error_object(json::error_kind(&e, code), &message, code)
                );
            }
            ExitCode::from(code)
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
