//! Output directories that hold one run (`reproduce --out`, `simulate --out`): the manifest
//! rule, safe against a run killed at any moment.
//!
//! `manifest.txt` in the directory says whose files are there:
//! - **complete** (the run ended, with or without an error): it lists the files that run wrote;
//!   the next run removes exactly those (never any other);
//! - **running** (written before the run removes or writes anything): it lists the files that
//!   are *not* the run's (the user's own, kept); every other file was written by the run. A run
//!   killed at any moment leaves this form, so the next run removes every file of the killed
//!   one (its hidden temporary files included) and keeps the user's.
//!
//! The old run's files are removed before the new run writes any, so a directory never mixes
//! two runs; each file is written atomically (temporary file and rename), so a visible file is
//! never partial. A non-empty directory without a manifest is refused. A file a user adds to
//! the directory of a killed run before the next run is counted as the killed run's.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};
use std::time::SystemTime;

use anyhow::{Context, Result};

/// The manifest of an output directory.
pub const MANIFEST: &str = "manifest.txt";

/// The second line of a manifest of a run in progress (or killed).
const RUNNING: &str = "# state: running";

/// The second line of a manifest of a run that ended.
const COMPLETE: &str = "# state: complete";

/// The files below a directory (relative paths) with their modification times.
pub type Files = BTreeMap<PathBuf, Option<SystemTime>>;

/// The files of `out` before a run of `command`, from [`prepare`]; [`finish`] takes it.
#[derive(Debug)]
pub struct Prepared {
    command: &'static str,
    before: Files,
}

/// Prepares `out` for a run of `command` (`reproduce`, `simulate`): creates it, writes the
/// *running* manifest (listing the files that are not the run's), then removes the files of the
/// previous run (complete: those its manifest lists; running: every file it does not list).
/// Refuses a non-empty `out` without a manifest and a manifest entry that is not a plain
/// relative path.
pub fn prepare(out: &Path, command: &'static str) -> Result<Prepared> {
    if out.exists() {
        anyhow::ensure!(out.is_dir(), "--out {} is not a directory", out.display());
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let manifest = out.join(MANIFEST);
    let present = files_under(out)?;
    // A killed write's temporary files are never a user's: not kept, not counted as content.
    let temporary = |rel: &Path| {
        rel.file_name()
            .is_some_and(|f| gantry_tau_report::is_temporary(&f.to_string_lossy()))
    };
    let keep: Vec<PathBuf> = if manifest.is_file() {
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("reading {}", manifest.display()))?;
        let running = text.lines().any(|l| l.trim() == RUNNING);
        let mut listed = std::collections::BTreeSet::new();
        for line in text.lines().map(str::trim) {
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let rel = Path::new(line);
            // Only plain relative paths inside `out` are ever named.
            anyhow::ensure!(
                rel.components().all(|c| matches!(c, Component::Normal(_))),
                "{}: refusing `{line}` (not a plain path inside the directory)",
                manifest.display()
            );
            listed.insert(rel.to_path_buf());
        }
        present
            .keys()
            .filter(|p| {
                p.as_os_str() != MANIFEST && !temporary(p) && (listed.contains(*p) == running)
            })
            .cloned()
            .collect()
    } else {
        anyhow::ensure!(
            present.keys().all(|p| temporary(p)),
            "--out {} is not empty and has no {MANIFEST} from an earlier `{command}`; \
             choose another directory or empty it",
            out.display()
        );
        Vec::new()
    };
    let mut text = format!(
        "# gantry-tau {command}: a run in progress or killed; every file in this directory \
         except the ones below was written by it, and the next run removes them\n{RUNNING}\n"
    );
    for rel in &keep {
        text.push_str(&rel.to_string_lossy());
        text.push('\n');
    }
    crate::output::write_text(&manifest, &text)?;
    for rel in present.keys() {
        if rel.as_os_str() == MANIFEST || keep.contains(rel) {
            continue;
        }
        let path = out.join(rel);
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.is_file() || m.is_symlink() => std::fs::remove_file(&path)
                .with_context(|| format!("removing {}", path.display()))?,
            _ => {}
        }
    }
    Ok(Prepared {
        command,
        before: files_under(out)?,
    })
}

/// Writes the *complete* manifest of `out`: every file that is new or changed since
/// [`prepare`]. Called whether the run succeeded or not.
pub fn finish(out: &Path, prepared: &Prepared) -> Result<()> {
    if !out.is_dir() {
        return Ok(());
    }
    let mut text = format!(
        "# gantry-tau {}: the files the last run wrote into this directory (relative paths); \
         the next run into it removes exactly these files\n{COMPLETE}\n",
        prepared.command
    );
    for (rel, mtime) in files_under(out)? {
        if rel.as_os_str() != MANIFEST && prepared.before.get(&rel) != Some(&mtime) {
            text.push_str(&rel.to_string_lossy());
            text.push('\n');
        }
    }
    crate::output::write_text(&out.join(MANIFEST), &text)
}

/// The files below `dir` (recursively; relative paths) with their modification times.
pub fn files_under(dir: &Path) -> Result<Files> {
    let mut files = BTreeMap::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let abs = dir.join(&rel);
        for entry in
            std::fs::read_dir(&abs).with_context(|| format!("listing {}", abs.display()))?
        {
            let entry = entry.with_context(|| format!("listing {}", abs.display()))?;
            let meta = std::fs::symlink_metadata(entry.path())
                .with_context(|| format!("reading {}", entry.path().display()))?;
            let rel = rel.join(entry.file_name());
            if meta.is_dir() {
                stack.push(rel);
            } else {
                files.insert(rel, meta.modified().ok());
            }
        }
    }
    Ok(files)
}
