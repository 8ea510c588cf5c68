//! The error type of this crate.

use std::path::PathBuf;

/// Errors raised while writing reports, tables and plots.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or directory could not be created or written.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Plotting failed (invalid input, font or backend error).
    #[error("plot error: {0}")]
    Plot(String),
    /// Writing a CSV file failed.
    #[error("CSV error on {}: {source}", path.display())]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: csv::Error,
    },
    /// An HTML page could not be built (e.g. a figure to inline is not an SVG).
    #[error("HTML report: {0}")]
    Html(String),
    /// Serialising or writing a JSON file failed.
    #[error("JSON error on {}: {source}", path.display())]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
}

impl ReportError {
    /// Wraps any displayable plotting error as [`ReportError::Plot`].
    pub(crate) fn plot(err: impl std::fmt::Display) -> Self {
        Self::Plot(err.to_string())
    }
}

/// Creates the parent directory of `path` (if it has one).
pub(crate) fn create_parent(path: &std::path::Path) -> Result<(), ReportError> {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => {
            std::fs::create_dir_all(parent).map_err(|source| ReportError::Io {
                path: parent.to_path_buf(),
                source,
            })
        }
        _ => Ok(()),
    }
}
