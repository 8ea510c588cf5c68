//! Measurement data: one laser-tracker measurement per pose, and its CSV format.
//!
//! The CSV format (documented in `docs/calibration.md`): a header row, then one row per pose.
//! Required columns `q1,q2,q3` (cart positions, m — commanded or measured) and `x,y,z` (the
//! measured TCP, m, in the tracker's frame). Optional: `sigma` (the measurement's standard
//! deviation, m; weight $1/\sigma^2$) *or* `weight` (a relative weight > 0), and `rx,ry,rz` (the
//! plate orientation as a rotation vector, rad; all three or none). Columns may come in any
//! order; lines starting with `#` are comments. Unknown, duplicate or missing columns and
//! non-finite values are errors naming the line and column. Bounds (errors naming the line and
//! column): every coordinate (`q*`, `x,y,z`, `rx,ry,rz`) within ±[`MAX_COORDINATE`] (1000 km, or
//! rad); a weight (given, or $1/\sigma^2$ of a `sigma`) within [[`MIN_WEIGHT`], [`MAX_WEIGHT`]],
//! so that every file [`to_csv`] writes reads back.
//!
//! [`MeasurementReader`] streams a file from any [`std::io::Read`] one row at a time (constant
//! memory, the caps of [`Limits`] enforced as it reads); [`parse_csv`] collects it from text.

use serde::Serialize;
use thiserror::Error;

use crate::math::Vec3;

/// One measured pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measurement {
    /// Cart positions $q$ (as recorded: commanded or measured), m.
    pub q: Vec3,
    /// The measured TCP, measurement (tracker) frame, m.
    pub tcp: Vec3,
    /// Relative weight of this pose in the fits (> 0; $1/\sigma^2$ when a `sigma` column is given,
    /// else 1). The fits normalise the weights to mean 1.
    pub weight: f64,
    /// The measured plate orientation as a rotation vector (rad), if recorded.
    pub orientation: Option<Vec3>,
}

impl Measurement {
    /// A measurement with weight 1 and no orientation.
    #[must_use]
    pub fn new(q: Vec3, tcp: Vec3) -> Self {
        Self {
            q,
            tcp,
            weight: 1.0,
            orientation: None,
        }
    }
}

/// An ordered set of measurements (the row order of the file is kept: splits depend on it).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MeasurementSet {
    /// The measurements, in file order.
    pub measurements: Vec<Measurement>,
}

impl MeasurementSet {
    /// Number of measurements.
    #[must_use]
    pub fn len(&self) -> usize {
        self.measurements.len()
    }
    /// `true` when there are no measurements.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.measurements.is_empty()
    }
}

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
    /// The input is larger than the cap [`Limits::max_bytes`].
    #[error("the input is larger than the limit of {max_bytes} bytes")]
    TooLarge {
        /// The cap, bytes.
        max_bytes: u64,
    },
    /// A line is longer than the cap [`Limits::max_line`].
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

/// Largest |coordinate| of a measurement file: m for `q1..q3` and `x,y,z`, rad for `rx,ry,rz`.
pub const MAX_COORDINATE: f64 = 1e6;
/// Smallest weight of a measurement (given, or $1/\sigma^2$).
pub const MIN_WEIGHT: f64 = 1e-100;
/// Largest weight of a measurement (given, or $1/\sigma^2$).
pub const MAX_WEIGHT: f64 = 1e100;

const REQUIRED: [&str; 6] = ["q1", "q2", "q3", "x", "y", "z"];
const ORIENTATION: [&str; 3] = ["rx", "ry", "rz"];

/// Caps on a streamed input: a file without newlines (`/dev/zero`) or a huge file fails at once
/// with the cap in the error instead of filling the memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most bytes read in all. Default 1 GiB.
    pub max_bytes: u64,
    /// Most bytes of one line, its `\n` not counted. Default 64 KiB.
    pub max_line: usize,
}

impl Limits {
    /// No caps (for text that is already in memory).
    pub const NONE: Self = Self {
        max_bytes: u64::MAX,
        max_line: usize::MAX,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_bytes: 1 << 30,
            max_line: 1 << 16,
        }
    }
}

/// A reader that enforces [`Limits`] on the bytes it passes on: a read that would take the total
/// past `max_bytes`, or a line past `max_line`, fails with an [`std::io::Error`] of kind
/// `InvalidData` that wraps [`DataError::TooLarge`] or [`DataError::LineTooLong`] (recovered by
/// [`MeasurementReader`]; its `Display` is the same one line).
#[derive(Debug)]
pub struct LimitedReader<R> {
    inner: R,
    limits: Limits,
    /// Bytes passed on so far.
    total: u64,
    /// 1-based number of the current line.
    line: u64,
    /// Bytes of the current line so far.
    line_len: usize,
}

impl<R> LimitedReader<R> {
    /// Wraps `inner`.
    pub fn new(inner: R, limits: Limits) -> Self {
        Self {
            inner,
            limits,
            total: 0,
            line: 1,
            line_len: 0,
        }
    }

    fn exceeded(e: DataError) -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::InvalidData, e)
    }

    /// Adds `n` bytes to the total: `Ok(n)`, or the byte cap's error.
    fn count(&mut self, n: usize) -> std::io::Result<usize> {
        self.total = self.total.saturating_add(n as u64);
        if self.total > self.limits.max_bytes {
            return Err(Self::exceeded(DataError::TooLarge {
                max_bytes: self.limits.max_bytes,
            }));
        }
        Ok(n)
    }
}

impl<R: std::io::Read> std::io::Read for LimitedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let chunk = &buf[..n];
        if self.line_len.saturating_add(n) <= self.limits.max_line {
            // No line can pass the cap within this chunk: count the lines and keep the last.
            match chunk.iter().rposition(|&b| b == b'\n') {
                Some(last) => {
                    self.line += chunk.iter().filter(|&&b| b == b'\n').count() as u64;
                    self.line_len = n - last - 1;
                }
                None => self.line_len += n,
            }
            return self.count(n);
        }
        let mut lines = chunk.split(|&b| b == b'\n');
        // The first piece continues the current line; each later one starts a new line.
        let mut piece = lines.next().unwrap_or_default();
        loop {
            self.line_len = self.line_len.saturating_add(piece.len());
            if self.line_len > self.limits.max_line {
                return Err(Self::exceeded(DataError::LineTooLong {
                    line: self.line,
                    max_line: self.limits.max_line,
                }));
            }
            let Some(next) = lines.next() else { break };
            self.line += 1;
            self.line_len = 0;
            piece = next;
        }
        self.count(n)
    }
}

/// The columns of a measurement file, from its header row.
#[derive(Debug)]
struct Layout {
    header: Vec<String>,
    /// `q1,q2,q3,x,y,z`.
    required: [usize; 6],
    sigma: Option<usize>,
    weight: Option<usize>,
    orientation: Option<[usize; 3]>,
}

impl Layout {
    fn new(header: Vec<String>) -> Result<Self, DataError> {
        let mut index = std::collections::HashMap::new();
        for (i, h) in header.iter().enumerate() {
            let known = REQUIRED.contains(&h.as_str())
                || ORIENTATION.contains(&h.as_str())
                || h == "sigma"
                || h == "weight";
            if !known {
                return Err(DataError::UnknownColumn { column: h.clone() });
            }
            if index.insert(h.as_str(), i).is_some() {
                return Err(DataError::DuplicateColumn { column: h.clone() });
            }
        }
        let col = |name: &str| {
            index
                .get(name)
                .copied()
                .ok_or_else(|| DataError::MissingColumn {
                    column: name.to_owned(),
                })
        };
        let mut required = [0; 6];
        for (r, name) in required.iter_mut().zip(REQUIRED) {
            *r = col(name)?;
        }
        let sigma = index.get("sigma").copied();
        let weight = index.get("weight").copied();
        if sigma.is_some() && weight.is_some() {
            return Err(DataError::ConflictingColumns);
        }
        let orientation = if ORIENTATION.iter().any(|n| index.contains_key(n)) {
            Some([col("rx")?, col("ry")?, col("rz")?])
        } else {
            None
        };
        Ok(Self {
            header,
            required,
            sigma,
            weight,
            orientation,
        })
    }

    /// The measurement of one data row.
    fn measurement(&self, rec: &csv::StringRecord) -> Result<Measurement, DataError> {
        let line = rec.position().map_or(0, csv::Position::line);
        if rec.len() != self.header.len() {
            return Err(DataError::FieldCount {
                line,
                expected: self.header.len(),
                got: rec.len(),
            });
        }
        let bad = |c: usize, reason| DataError::InvalidValue {
            line,
            column: self.header[c].clone(),
            value: rec[c].to_owned(),
            reason,
        };
        let weight_column = self.sigma.or(self.weight);
        let value = |c: usize| -> Result<f64, DataError> {
            let v: f64 = rec[c].parse().map_err(|_| bad(c, "is not a number"))?;
            if !v.is_finite() {
                Err(bad(c, "is not finite"))
            } else if v.abs() > MAX_COORDINATE && Some(c) != weight_column {
                Err(bad(c, "is beyond ±1e6, the bound of a coordinate"))
            } else {
                Ok(v)
            }
        };
        let v3 = |cols: &[usize]| -> Result<Vec3, DataError> {
            Ok(Vec3::new(value(cols[0])?, value(cols[1])?, value(cols[2])?))
        };
        let in_weight_range = |w: f64| (MIN_WEIGHT..=MAX_WEIGHT).contains(&w);
        let weight = match (self.sigma, self.weight) {
            (Some(c), _) => {
                let s = value(c)?;
                if s <= 0.0 {
                    return Err(bad(c, "must be > 0"));
                }
                let w = (1.0 / s).powi(2);
                if !in_weight_range(w) {
                    return Err(bad(c, "gives a weight 1/sigma² outside [1e-100, 1e100]"));
                }
                w
            }
            (None, Some(c)) => {
                let w = value(c)?;
                if !in_weight_range(w) {
                    return Err(bad(c, "must be in [1e-100, 1e100]"));
                }
                w
            }
            (None, None) => 1.0,
        };
        Ok(Measurement {
            q: v3(&self.required[0..3])?,
            tcp: v3(&self.required[3..6])?,
            weight,
            orientation: self.orientation.as_ref().map(|c| v3(c)).transpose()?,
        })
    }
}

/// The [`DataError`] of a CSV reader error: the cap of a [`LimitedReader`], an I/O error, or a
/// syntax error at its line.
fn csv_error(e: csv::Error) -> DataError {
    if let csv::ErrorKind::Io(io) = e.kind() {
        return match io.get_ref().and_then(|i| i.downcast_ref::<DataError>()) {
            Some(limit) => limit.clone(),
            None => DataError::Io {
                message: io.to_string(),
            },
        };
    }
    DataError::Syntax {
        line: e.position().map_or(0, csv::Position::line),
        message: e.to_string(),
    }
}

/// Streams the measurements of a CSV measurement file (format in the module docs) from any
/// reader, one row at a time in constant memory, with the same line/column errors as
/// [`parse_csv`] and the caps of [`Limits`].
///
/// The header is read by [`MeasurementReader::new`]; the iterator then yields one
/// `Result<Measurement, DataError>` per data row and ends after the first error. A file with a
/// header and no rows yields nothing (it is not [`DataError::Empty`] here; [`parse_csv`] says
/// so).
///
/// ```
/// use gantry_tau::calibration::data::{Limits, MeasurementReader};
/// let text = "q1,q2,q3,x,y,z\n0.9,0.7,0.8,0.75,2.3,-0.7\n";
/// let rows: Vec<_> = MeasurementReader::new(text.as_bytes(), Limits::default())?
///     .collect::<Result<_, _>>()?;
/// assert_eq!(rows.len(), 1);
/// # Ok::<(), gantry_tau::calibration::DataError>(())
/// ```
#[derive(Debug)]
pub struct MeasurementReader<R> {
    reader: csv::Reader<LimitedReader<R>>,
    layout: Layout,
    record: csv::StringRecord,
    done: bool,
}

impl<R: std::io::Read> MeasurementReader<R> {
    /// Reads the header row of `reader` within `limits`.
    ///
    /// # Errors
    /// [`DataError`]: a header without the required columns, an unknown or duplicate column, a
    /// cap exceeded, a read error.
    pub fn new(reader: R, limits: Limits) -> Result<Self, DataError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(LimitedReader::new(reader, limits));
        let header = reader
            .headers()
            .map_err(csv_error)?
            .iter()
            .map(str::to_owned)
            .collect();
        Ok(Self {
            reader,
            layout: Layout::new(header)?,
            record: csv::StringRecord::new(),
            done: false,
        })
    }

    /// The column names of the header row, in file order.
    #[must_use]
    pub fn header(&self) -> &[String] {
        &self.layout.header
    }
}

impl<R: std::io::Read> Iterator for MeasurementReader<R> {
    type Item = Result<Measurement, DataError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let row = match self.reader.read_record(&mut self.record) {
            Ok(false) => {
                self.done = true;
                return None;
            }
            Ok(true) => self.layout.measurement(&self.record),
            Err(e) => Err(csv_error(e)),
        };
        self.done = row.is_err();
        Some(row)
    }
}

/// Parses the CSV text of a measurement file (format in the module docs): all the rows of a
/// [`MeasurementReader`] without caps.
///
/// # Errors
/// [`DataError`] naming the 1-based line and the column; [`DataError::Empty`] for a header
/// without rows.
pub fn parse_csv(text: &str) -> Result<MeasurementSet, DataError> {
    let measurements: Vec<Measurement> =
        MeasurementReader::new(text.as_bytes(), Limits::NONE)?.collect::<Result<_, _>>()?;
    if measurements.is_empty() {
        return Err(DataError::Empty);
    }
    Ok(MeasurementSet { measurements })
}

/// Writes a measurement set as CSV text (`q1,q2,q3,x,y,z`, plus `weight` when any weight is not
/// 1 and `rx,ry,rz` when every measurement has an orientation). Numbers are written in Rust's
/// shortest round-trip form, so [`parse_csv`] reads back exactly the same values.
#[must_use]
pub fn to_csv(set: &MeasurementSet) -> String {
    use std::fmt::Write;
    let ms = &set.measurements;
    let weights = ms.iter().any(|m| m.weight != 1.0);
    let orient = !ms.is_empty() && ms.iter().all(|m| m.orientation.is_some());
    let mut s = String::from("q1,q2,q3,x,y,z");
    if weights {
        s.push_str(",weight");
    }
    if orient {
        s.push_str(",rx,ry,rz");
    }
    s.push('\n');
    for m in ms {
        let _ = write!(
            s,
            "{},{},{},{},{},{}",
            m.q.x, m.q.y, m.q.z, m.tcp.x, m.tcp.y, m.tcp.z
        );
        if weights {
            let _ = write!(s, ",{}", m.weight);
        }
        if let (true, Some(r)) = (orient, m.orientation) {
            let _ = write!(s, ",{},{},{}", r.x, r.y, r.z);
        }
        s.push('\n');
    }
    s
}
