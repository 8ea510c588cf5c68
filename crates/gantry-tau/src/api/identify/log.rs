//! The log of `identify`: time, three cart positions and three drive forces (SI units: s, m,
//! N), read from CSV text by header name, streamed row by row (only the seven used columns are
//! kept, as arrays), or given as arrays ([`LogArrays`], Python's dict).

use std::io::{BufRead, BufReader, Read};

use serde::Deserialize;
use thiserror::Error;

use crate::calibration::data::{LimitedReader, Limits};
use crate::columns::ColumnMap;
use crate::identification::MotionLog;
use crate::math::Vec3;

/// Largest log read, bytes (16 GiB: hours of a wide `simulate` log; it is streamed, only the
/// seven used columns are kept).
pub const MAX_LOG_BYTES: u64 = 1 << 34;

/// Most rows of a log (about 5.5 h at 1 kHz; 56 bytes each in memory).
pub const MAX_LOG_ROWS: usize = 20_000_000;

/// Longest line of a log, bytes (64 KiB).
pub const MAX_LOG_LINE_BYTES: usize = 1 << 16;

/// The canonical keys of the column map (`columns`), in the order of the log's columns: time,
/// the three cart positions, the three drive forces.
pub const LOG_KEYS: [&str; 7] = ["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"];

/// Why a log could not be read.
#[derive(Debug, Error)]
pub enum LogError {
    /// The text could not be read (an I/O error, a byte or line cap, bytes that are not UTF-8).
    #[error("reading {name}")]
    Read {
        /// The log's name (its path, as the front-end shows it).
        name: String,
        /// The reader's error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a log: no header, a missing column, a cell that is not a finite
    /// number, too many rows. The message names the log, the line and the column.
    #[error("{0}")]
    Invalid(String),
}

/// A log as arrays (Python's `dict(t=…, q=…, tau=…)`; other keys, e.g. the rest of a
/// simulation log, are ignored): times in s, cart positions `(N, 3)` in m, drive forces
/// `(N, 3)` in N.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct LogArrays {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Cart positions, m, one row per sample.
    pub q: Vec<[f64; 3]>,
    /// Drive forces, N, one row per sample.
    pub tau: Vec<[f64; 3]>,
}

impl From<LogArrays> for MotionLog {
    fn from(a: LogArrays) -> Self {
        Self {
            time: a.t,
            q: a.q.into_iter().map(Vec3::from).collect(),
            tau: a.tau.into_iter().map(Vec3::from).collect(),
        }
    }
}

/// The column indices of a log, in the order of [`LOG_KEYS`].
type LogColumns = [usize; 7];

/// The names a column of `key` may have without a column map, in order of preference.
fn default_names(key: &str) -> Vec<String> {
    match key {
        "t" => vec!["t".into(), "time".into()],
        k => {
            let (stem, i) = k.split_at(k.len() - 1);
            let (meas, alt) = if stem == "q" {
                ("q_meas", "pos")
            } else {
                ("tau_meas", "force")
            };
            vec![
                format!("{meas}_{i}"),
                format!("{stem}_{i}"),
                format!("{stem}{i}"),
                format!("{alt}_{i}"),
            ]
        }
    }
}

/// The columns of `header` for every key: the mapped name, else the first default name
/// present (names compared case-insensitively).
fn log_columns(header: &[String], map: &ColumnMap, name: &str) -> Result<LogColumns, LogError> {
    let find = |n: &str| header.iter().position(|h| h.eq_ignore_ascii_case(n));
    let mut cols = [0; 7];
    for (c, key) in cols.iter_mut().zip(LOG_KEYS) {
        *c = match map.get(key) {
            Some(n) => find(n).ok_or_else(|| {
                LogError::Invalid(format!(
                    "{name}: no column `{}` (--columns {key}=…; the header has: {})",
                    n.escape_debug(),
                    header.join(",").escape_debug()
                ))
            })?,
            None => {
                let names = default_names(key);
                names.iter().find_map(|n| find(n)).ok_or_else(|| {
                    LogError::Invalid(format!(
                        "{name}: no column `{}` (name it with --columns {key}=COLUMN; the header has: {})",
                        names.join("` or `"),
                        header.join(",").escape_debug()
                    ))
                })?
            }
        };
    }
    Ok(cols)
}

/// The lines of a log that are not empty or comments, numbered from 1.
struct Lines<R> {
    reader: R,
    line: String,
    number: u64,
}

impl<R: BufRead> Lines<R> {
    /// The next line that is not empty or a comment (in `self.line`) and its number; `None` at
    /// the end.
    fn next(&mut self, name: &str) -> Result<Option<u64>, LogError> {
        loop {
            self.line.clear();
            let n = self
                .reader
                .read_line(&mut self.line)
                .map_err(|source| LogError::Read {
                    name: name.to_owned(),
                    source,
                })?;
            if n == 0 {
                return Ok(None);
            }
            self.number += 1;
            let t = self.line.trim();
            if !t.is_empty() && !t.starts_with('#') {
                return Ok(Some(self.number));
            }
        }
    }
}

/// Reads the time, positions and forces of the log `reader` (named `name` in messages) row by
/// row, streamed through a line buffer within [`MAX_LOG_BYTES`], [`MAX_LOG_LINE_BYTES`] per
/// line and [`MAX_LOG_ROWS`] rows. Columns by header name: time `t` or `time`; positions
/// `q_meas_i`, `q_i`, `qi` or `pos_i`; forces `tau_meas_i`, `tau_i`, `taui` or `force_i`
/// (i = 1..3; the first present in this order; other columns are ignored), or as `map` names
/// them ([`LOG_KEYS`]). Cells are separated by `,` and trimmed; empty lines and lines starting
/// with `#` are skipped.
///
/// # Errors
/// [`LogError::Read`] when the reader fails or a cap is exceeded; [`LogError::Invalid`] for a
/// missing header or column, a cell that is not a finite number, or too many rows.
pub fn read_log(reader: impl Read, name: &str, map: &ColumnMap) -> Result<MotionLog, LogError> {
    let limits = Limits {
        max_bytes: MAX_LOG_BYTES,
        max_line: MAX_LOG_LINE_BYTES,
    };
    let mut lines = Lines {
        reader: BufReader::with_capacity(1 << 16, LimitedReader::new(reader, limits)),
        line: String::new(),
        number: 0,
    };
    if lines.next(name)?.is_none() {
        return Err(LogError::Invalid(format!("{name}: no header line")));
    }
    let header: Vec<String> = lines
        .line
        .trim()
        .split(',')
        .map(|h| h.trim().to_owned())
        .collect();
    let cols = log_columns(&header, map, name)?;
    let mut log = MotionLog::default();
    let mut values = [0.0; 7];
    let last = cols.iter().copied().max().unwrap_or(0);
    while let Some(at) = lines.next(name)? {
        if log.time.len() >= MAX_LOG_ROWS {
            return Err(LogError::Invalid(format!(
                "{name}: more than {MAX_LOG_ROWS} rows"
            )));
        }
        let mut seen = 0;
        for (i, text) in lines.line.trim().split(',').enumerate().take(last + 1) {
            seen = i + 1;
            for (v, _) in values.iter_mut().zip(&cols).filter(|(_, c)| **c == i) {
                *v = cell(text.trim(), &header[i], at, name)?;
            }
        }
        if seen <= last {
            return Err(LogError::Invalid(format!(
                "{name}: line {at}: missing column `{}`",
                header[last]
            )));
        }
        log.time.push(values[0]);
        log.q.push(Vec3::new(values[1], values[2], values[3]));
        log.tau.push(Vec3::new(values[4], values[5], values[6]));
    }
    Ok(log)
}

/// The finite number `text` of `column` (at `line` of the log `name`).
fn cell(text: &str, column: &str, line: u64, name: &str) -> Result<f64, LogError> {
    let v: f64 = text.parse().map_err(|_| {
        LogError::Invalid(format!(
            "{name}: line {line}, column `{column}`: `{}` is not a number",
            text.escape_debug()
        ))
    })?;
    if !v.is_finite() {
        return Err(LogError::Invalid(format!(
            "{name}: line {line}, column `{column}`: `{text}` is not finite"
        )));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_by_name_and_refuses_bad_cells() {
        let text = "# c\nt,x,q1,q2,q3,tau1,tau2,tau3\n0,9,1,2,3,4,5,6\n\n0.001,9,1,2,3,4,5,6\n";
        let log = read_log(text.as_bytes(), "l", &ColumnMap::default()).unwrap();
        assert_eq!(log.time, vec![0.0, 0.001]);
        assert_eq!(log.q[1], Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(log.tau[0], Vec3::new(4.0, 5.0, 6.0));
        let bad = "t,q1,q2,q3,tau1,tau2,tau3\n0,1,2,x,4,5,6\n";
        let e = read_log(bad.as_bytes(), "l", &ColumnMap::default()).unwrap_err();
        assert_eq!(e.to_string(), "l: line 2, column `q3`: `x` is not a number");
        let e = read_log("".as_bytes(), "l", &ColumnMap::default()).unwrap_err();
        assert_eq!(e.to_string(), "l: no header line");
    }
}
