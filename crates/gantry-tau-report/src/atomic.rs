//! Atomic file writes: a file is written to a temporary file in its target directory and renamed
//! over the target only when the whole content has been written and flushed.
//!
//! An existing output is therefore replaced as a whole or not at all, and a write cut short
//! (an error, a panic, a killed process) leaves no truncated target: at worst a hidden
//! `.<name>.<random>.tmp` file that is removed when the [`AtomicFile`] is dropped without
//! [`AtomicFile::commit`].
//!
//! A new file gets the mode `File::create` would give it (0666 less the umask), a replaced
//! file keeps its mode.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::ReportError;
use crate::error::create_parent;

/// A file being written atomically: a temporary file beside `path`, renamed over `path` by
/// [`commit`](Self::commit). Dropping it without committing removes the temporary file and
/// leaves the target untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    file: BufWriter<tempfile::NamedTempFile>,
}

impl AtomicFile {
    /// Creates the temporary file for `path` (creating the parent directories of `path`).
    ///
    /// # Errors
    /// [`ReportError::Io`] when the directory or the temporary file cannot be created.
    pub fn create(path: &Path) -> Result<Self, ReportError> {
        let tmp = temp_beside(path, "")?;
        Ok(Self {
            target: path.to_path_buf(),
            file: BufWriter::new(tmp),
        })
    }

    /// The target path (where the file appears on [`commit`](Self::commit)).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes and syncs the content and renames the temporary file over the target.
    ///
    /// # Errors
    /// [`ReportError::Io`] when flushing, syncing or renaming fails (the temporary file is then
    /// removed and the target is unchanged).
    pub fn commit(self) -> Result<(), ReportError> {
        let target = self.target;
        let io_err = |source| ReportError::Io {
            path: target.clone(),
            source,
        };
        let tmp = self.file.into_inner().map_err(|e| io_err(e.into_error()))?;
        persist(tmp, &target)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

/// Writes `path` atomically: `write` fills a temporary file in the same directory, which is
/// renamed over `path` only when `write` succeeds. Parent directories are created.
///
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// # let dir = std::env::temp_dir().join(format!("gt-atomic-doc-{}", std::process::id()));
/// use std::io::Write;
/// let path = dir.join("hello.txt");
/// gantry_tau_report::atomic::write_atomic(&path, |w| {
///     w.write_all(b"hello\n")?;
///     Ok::<_, Box<dyn std::error::Error>>(())
/// })?;
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "hello\n");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// # Ok(())
/// # }
/// ```
///
/// # Errors
/// The error of `write` (the target is then unchanged and the temporary file removed), or
/// [`ReportError::Io`] (converted into `E`) when the file cannot be created or renamed.
pub fn write_atomic<T, E, F>(path: &Path, write: F) -> Result<T, E>
where
    F: FnOnce(&mut AtomicFile) -> Result<T, E>,
    E: From<ReportError>,
{
    let mut file = AtomicFile::create(path)?;
    let value = write(&mut file)?;
    file.commit()?;
    Ok(value)
}

/// Writes `bytes` to `path` atomically (see [`write_atomic`]).
///
/// # Errors
/// [`ReportError::Io`] when the file cannot be created, written or renamed.
pub fn write_bytes_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), ReportError> {
    write_atomic(path, |w| {
        w.write_all(bytes.as_ref())
            .map_err(|source| ReportError::Io {
                path: path.to_path_buf(),
                source,
            })
    })
}

/// Like [`write_atomic`] for writers that need a path rather than a `Write` (e.g. image
/// encoders that choose the format from the extension): `write` gets the path of a temporary
/// file in the target directory, with the target's extension, which is renamed over `path`
/// when `write` succeeds.
///
/// # Errors
/// The error of `write`, or [`ReportError::Io`] (converted into `E`) when the temporary file
/// cannot be created or renamed.
pub fn write_atomic_via_path<T, E, F>(path: &Path, write: F) -> Result<T, E>
where
    F: FnOnce(&Path) -> Result<T, E>,
    E: From<ReportError>,
{
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = temp_beside(path, &ext)?;
    let value = write(tmp.path())?;
    persist(tmp, path)?;
    Ok(value)
}

/// Length of the random part of a temporary file's name.
const RANDOM_LEN: usize = 6;

fn is_random_part(s: &str) -> bool {
    s.len() == RANDOM_LEN && s.chars().all(|c| c.is_ascii_alphanumeric())
}

/// Whether the file name `file` is that of a temporary file of an atomic write
/// (`.<name>.<random>.tmp<suffix>`): what a write killed before its rename leaves.
#[must_use]
pub fn is_temporary(file: &str) -> bool {
    let Some(at) = file.rfind(".tmp") else {
        return false;
    };
    let head = &file[..at];
    file.starts_with('.')
        && head.len() > RANDOM_LEN + 1
        && head.is_char_boundary(head.len() - RANDOM_LEN)
        && is_random_part(&head[head.len() - RANDOM_LEN..])
        && head[..head.len() - RANDOM_LEN].ends_with('.')
}

/// A temporary file `.<name>.<random>.tmp<suffix>` in the directory of `path`; a leftover one
/// of the same target and suffix (from a killed write) is removed first.
fn temp_beside(path: &Path, suffix: &str) -> Result<tempfile::NamedTempFile, ReportError> {
    create_parent(path)?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| ReportError::Io {
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "not a file path"),
    })?;
    let io_err = |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let (prefix, suffix) = (
        format!(".{}.", name.to_string_lossy()),
        format!(".tmp{suffix}"),
    );
    // A temporary file of an earlier write of the same target that was killed (SIGKILL runs
    // no destructor) is removed: it is never anything but a partial copy.
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let file = e.file_name();
            let file = file.to_string_lossy();
            if file
                .strip_prefix(&prefix)
                .and_then(|r| r.strip_suffix(&suffix))
                .is_some_and(is_random_part)
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let mut builder = tempfile::Builder::new();
    builder
        .prefix(&prefix)
        .suffix(&suffix)
        .rand_bytes(RANDOM_LEN);
    // The mode `File::create` would give: 0666 less the umask (the kernel applies it to the
    // mode of `open`), not tempfile's private 0600.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir).map_err(io_err)?;
    // A file that is replaced keeps its mode, as with `File::create`.
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(path)
        && m.is_file()
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = m.permissions().mode() & 0o777;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(mode))
            .map_err(io_err)?;
    }
    Ok(tmp)
}

/// Syncs `tmp` and renames it over `target` — or, when `target` is a device or a pipe
/// (`--out /dev/null`), copies it into `target`: a rename would replace the device with a
/// regular file.
fn persist(tmp: tempfile::NamedTempFile, target: &Path) -> Result<(), ReportError> {
    let io_err = |source| ReportError::Io {
        path: target.to_path_buf(),
        source,
    };
    if std::fs::metadata(target).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        let mut src = std::fs::File::open(tmp.path()).map_err(io_err)?;
        let mut dst = std::fs::OpenOptions::new()
            .write(true)
            .open(target)
            .map_err(io_err)?;
        std::io::copy(&mut src, &mut dst).map_err(io_err)?;
        return Ok(());
    }
    // The content of a file written by path (plotters) is reopened here to sync it.
    std::fs::File::open(tmp.path())
        .and_then(|f| f.sync_all())
        .map_err(io_err)?;
    tmp.persist(target).map_err(|e| io_err(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{cleanup, temp_dir};

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .expect("read_dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_whole_file_and_leaves_nothing_on_error() {
        let dir = temp_dir("atomic");
        let path = dir.join("sub/out.txt");
        write_bytes_atomic(&path, "first\n").expect("write");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "first\n");
        // A failing writer after partial output: the old content stays, no temp file is left.
        let r: Result<(), ReportError> = write_atomic(&path, |w| {
            w.write_all(b"partial").expect("write");
            Err(ReportError::Plot("cut short".into()))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "first\n");
        assert_eq!(entries(&dir.join("sub")), vec!["out.txt".to_string()]);
        // A panicking writer: the same.
        let p = std::panic::catch_unwind(|| {
            let _: Result<(), ReportError> = write_atomic(&path, |w| {
                w.write_all(b"partial").expect("write");
                panic!("killed");
            });
        });
        assert!(p.is_err());
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "first\n");
        assert_eq!(entries(&dir.join("sub")), vec!["out.txt".to_string()]);
        // A successful rewrite replaces the whole file.
        write_bytes_atomic(&path, "2\n").expect("write");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "2\n");
        cleanup(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn a_pipe_is_written_in_place_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            return; // no mkfifo on this machine: nothing to test
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(&fifo).unwrap())
        };
        write_bytes_atomic(&fifo, b"through the pipe").unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(entries(dir.path()), ["pipe"]);
    }

    /// The mode of a new file is the umask's (`0666 & !umask`, as `File::create` gives), not
    /// the temporary file's 0600; a replaced file keeps its own mode, as with `File::create`.
    #[cfg(unix)]
    #[test]
    fn a_written_file_has_the_mode_file_create_gives() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o7777;
        let reference = dir.path().join("by-create");
        std::fs::File::create(&reference).unwrap();
        let expected = mode(&reference);
        assert_ne!(expected, 0o600, "this test needs a umask other than 077");
        let path = dir.path().join("new.txt");
        write_bytes_atomic(&path, "x").unwrap();
        assert_eq!(mode(&path), expected, "write_bytes_atomic");
        let png = dir.path().join("fig.png");
        write_atomic_via_path(&png, |tmp| {
            std::fs::write(tmp, b"png").map_err(|source| ReportError::Io {
                path: tmp.to_path_buf(),
                source,
            })
        })
        .unwrap();
        assert_eq!(mode(&png), expected, "write_atomic_via_path");
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_bytes_atomic(&path, "again").unwrap();
        assert_eq!(mode(&path), 0o640, "a replaced file keeps its mode");
    }

    /// What a killed write leaves (a temporary file of the same target) is removed by the next
    /// write of that target; another target's, or a user's hidden file, is not.
    #[test]
    fn a_killed_writes_temporary_file_is_removed_by_the_next_write() {
        let dir = tempfile::tempdir().unwrap();
        for f in [
            ".out.txt.Ab12Cd.tmp",
            ".other.txt.Xy34Zw.tmp",
            ".out.txt.keep",
        ] {
            std::fs::write(dir.path().join(f), "half").unwrap();
        }
        assert!(is_temporary(".out.txt.Ab12Cd.tmp") && is_temporary(".fig.png.a1B2c3.tmp.png"));
        assert!(!is_temporary(".out.txt.keep") && !is_temporary("out.tmp"));
        assert!(!is_temporary(".x.Ab1.tmp") && !is_temporary(".tmp"));
        write_bytes_atomic(&dir.path().join("out.txt"), "x").unwrap();
        assert_eq!(
            entries(dir.path()),
            [".other.txt.Xy34Zw.tmp", ".out.txt.keep", "out.txt"]
        );
    }

    #[test]
    fn via_path_keeps_the_extension_and_renames() {
        let dir = temp_dir("atomic-path");
        let path = dir.join("fig.png");
        write_atomic_via_path(&path, |tmp| {
            assert_eq!(tmp.extension().and_then(|e| e.to_str()), Some("png"));
            assert_eq!(tmp.parent(), Some(dir.as_path()));
            std::fs::write(tmp, b"png").map_err(|source| ReportError::Io {
                path: tmp.to_path_buf(),
                source,
            })
        })
        .expect("write");
        assert_eq!(std::fs::read(&path).expect("read"), b"png");
        assert_eq!(entries(&dir), vec!["fig.png".to_string()]);
        // A directory as the target fails without touching it.
        assert!(write_bytes_atomic(&dir, "x").is_err());
        assert_eq!(entries(&dir), vec!["fig.png".to_string()]);
        cleanup(&dir);
    }
}
