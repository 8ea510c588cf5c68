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
            eprintln!("{}", readable_numbers(&lines.join(" ")));
            return ExitCode::from(2);
        }
    };
    match cmd::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(common::exit_code(&e))
        }
    }
}

/// The error and its causes on one line: `context: cause: cause`, a cause whose text the
/// message already contains left out (no "X: X"), multi-line parser messages (TOML) reduced to
/// their first line (which has the line and column) and the lines that say what is wrong, with
/// the source excerpt dropped; each part at most 300 characters.
fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        let mut parts: Vec<&str> = Vec::new();
        for (i, l) in text.lines().map(str::trim).enumerate() {
            // The excerpt of a TOML message: `  |`, `1 | a = [`, `  |    ^`.
            let excerpt = l.is_empty()
                || l.starts_with('|')
                || l.split_once('|')
                    .is_some_and(|(n, _)| n.trim().chars().all(|c| c.is_ascii_digit()));
            if i == 0 || !excerpt {
                parts.push(l);
            }
        }
        let mut text = readable_numbers(&parts.join("; "));
        if text.chars().count() > 300 {
            text = text.chars().take(300).collect::<String>() + "…";
        }
        if text.is_empty() || out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// `text` with every decimal number of more than 15 integer digits (`{:.6}` of 1e308 has 309)
/// written as `2.935052e306`.
fn readable_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let int_len = tail
            .find(|c: char| !c.is_ascii_digit())
            .unwrap_or(tail.len());
        let mut end = int_len;
        if tail[end..].starts_with('.') {
            let frac = &tail[end + 1..];
            end += 1 + frac
                .find(|c: char| !c.is_ascii_digit())
                .unwrap_or(frac.len());
        }
        let number = &tail[..end];
        match number.parse::<f64>() {
            Ok(v) if int_len > 15 => out.push_str(&format!("{v:.6e}")),
            _ => out.push_str(number),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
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
