//! Output helpers shared by several subcommands: validation statistics as text, text
//! files, the simulation log as CSV (decimated by `--log-every`), and errors as one readable line.

use std::num::NonZeroUsize;
use std::path::Path;

use anyhow::{Context, Result};
use gantry_tau::calibration::ErrorStats;
use gantry_tau_report::write_bytes_atomic;

/// One line of statistics in mm.
pub fn stats_line(s: &ErrorStats) -> String {
    format!(
        "mean {:.4} mm, median {:.4} mm, p95 {:.4} mm, max {:.4} mm ({} poses{})",
        s.mean * 1e3,
        s.median * 1e3,
        s.p95 * 1e3,
        s.max * 1e3,
        s.count,
        if s.failed > 0 {
            format!(", {} failed", s.failed)
        } else {
            String::new()
        }
    )
}

/// Writes `text` to `path` atomically (a temporary file renamed over `path`; parent directories
/// are created).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_bytes_atomic(path, text).with_context(|| format!("writing {}", path.display()))
}

/// Writes a set of text files that belong together (one run's outputs) so that a run killed at
/// any moment never leaves them mixed with an earlier run's: every content is first written in
/// full to a temporary file beside its target; then, for more than one file, the old targets
/// are removed before the first rename. At any instant the set is the old one, a part of the
/// old one, a part of the new one or the new one; no file is ever partial.
pub fn write_texts(files: &[(&Path, &str)]) -> Result<()> {
    use std::io::Write as _;
    let mut staged = Vec::with_capacity(files.len());
    for (path, text) in files {
        let mut f = gantry_tau_report::AtomicFile::create(path)
            .with_context(|| format!("writing {}", path.display()))?;
        f.write_all(text.as_bytes())
            .and_then(|()| f.flush())
            .with_context(|| format!("writing {}", path.display()))?;
        staged.push(f);
    }
    if staged.len() > 1 {
        for (path, _) in files {
            if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file()) {
                std::fs::remove_file(path)
                    .with_context(|| format!("replacing {}", path.display()))?;
            }
        }
    }
    for f in staged {
        let path = f.target().to_path_buf();
        f.commit()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// The `--log-every` parser: a whole number ≥ 1.
pub fn parse_log_every(s: &str) -> Result<NonZeroUsize, String> {
    s.parse()
        .map_err(|_| "expected a whole number >= 1".to_owned())
}

/// The error and its causes on one line: `context: cause: cause`, a cause whose text the
/// message already contains left out (no "X: X"), multi-line parser messages (TOML) reduced to
/// their first line (which has the line and column) and the lines that say what is wrong, with
/// the source excerpt dropped; each part at most 300 characters.
pub fn one_line(e: &anyhow::Error) -> String {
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
pub fn readable_numbers(text: &str) -> String {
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
