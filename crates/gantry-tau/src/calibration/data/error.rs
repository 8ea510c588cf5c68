//! Why measurements cannot be read ([`DataError`]).

use thiserror::Error;

/// Why a measurement file could not be read. Every message is one line: text taken from the
/// file (a column name, a cell) is shown with its control characters escaped.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DataError {
    /// The CSV syntax is broken at `line` (1-based).
    #[error("line {line}: {message}")]
    Syntax {
        /// 1-based line number.
        line: u64,
        /// The CSV reader's message.
        message: String,
    },
    /// A required column is missing.
    #[error("missing column `{column}` (required: q1,q2,q3,x,y,z)")]
    MissingColumn {
        /// The column's name.
        column: String,
    },
    /// A column appears twice in the header.
    #[error("duplicate column `{}`", column.escape_debug())]
    DuplicateColumn {
        /// The column's name.
        column: String,
    },
    /// The header has a column this format does not define.
    #[error(
        "unknown column `{}` (allowed: q1,q2,q3,x,y,z,sigma|weight,rx,ry,rz)",
        column.escape_debug()
    )]
    UnknownColumn {
        /// The column's name.
        column: String,
    },
    /// Both `sigma` and `weight` are given.
    #[error("columns `sigma` and `weight` exclude each other")]
    ConflictingColumns,
    /// A row has the wrong number of fields.
    #[error("line {line}: {got} fields, the header has {expected}")]
    FieldCount {
        /// 1-based line number.
        line: u64,
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        got: usize,
    },
    /// A cell is not a valid value.
    #[error(
        "line {line}, column `{}`: `{}` {reason}",
        column.escape_debug(),
        value.escape_debug()
    )]
    InvalidValue {
        /// 1-based line number.
        line: u64,
        /// The column's name.
        column: String,
        /// The cell's text.
        value: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The file has a header but no data rows.
    #[error("no measurements")]
    Empty,
    /// The input is larger than the cap [`Limits::max_bytes`](super::Limits::max_bytes).
    #[error("the input is larger than the limit of {max_bytes} bytes")]
    TooLarge {
        /// The cap, bytes.
        max_bytes: u64,
    },
    /// A line is longer than the cap [`Limits::max_line`](super::Limits::max_line).
    #[error("line {line} is longer than the limit of {max_line} bytes")]
    LineTooLong {
        /// 1-based line number.
        line: u64,
        /// The cap, bytes (the line's `\n` not counted).
        max_line: usize,
    },
    /// The reader failed.
    #[error("read error: {message}")]
    Io {
        /// The reader's message.
        message: String,
    },
}
