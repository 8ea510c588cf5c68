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

/// The error and its causes on one line ([`gantry_tau::api::failure::one_line`]).
pub fn one_line(e: &anyhow::Error) -> String {
    gantry_tau::api::failure::one_line(e.as_ref())
}

pub use gantry_tau::api::failure::readable_numbers;
