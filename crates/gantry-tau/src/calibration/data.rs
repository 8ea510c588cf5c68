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

/// Why a measurement file could not be read.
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
    #[error("duplicate column `{column}`")]
    DuplicateColumn {
        /// The column's name.
        column: String,
    },
    /// The header has a column this format does not define.
    #[error("unknown column `{column}` (allowed: q1,q2,q3,x,y,z,sigma|weight,rx,ry,rz)")]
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
    #[error("line {line}, column `{column}`: `{value}` {reason}")]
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
}

/// Largest |coordinate| of a measurement file: m for `q1..q3` and `x,y,z`, rad for `rx,ry,rz`.
pub const MAX_COORDINATE: f64 = 1e6;
/// Smallest weight of a measurement (given, or $1/\sigma^2$).
pub const MIN_WEIGHT: f64 = 1e-100;
/// Largest weight of a measurement (given, or $1/\sigma^2$).
pub const MAX_WEIGHT: f64 = 1e100;

const REQUIRED: [&str; 6] = ["q1", "q2", "q3", "x", "y", "z"];
const ORIENTATION: [&str; 3] = ["rx", "ry", "rz"];

/// Parses the CSV text of a measurement file (format in the module docs).
///
/// # Errors
/// [`DataError`] naming the 1-based line and the column.
pub fn parse_csv(text: &str) -> Result<MeasurementSet, DataError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let syntax = |e: csv::Error| DataError::Syntax {
        line: e.position().map_or(0, csv::Position::line),
        message: e.to_string(),
    };
    let header: Vec<String> = rdr
        .headers()
        .map_err(syntax)?
        .iter()
        .map(str::to_owned)
        .collect();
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
    let req: Vec<usize> = REQUIRED.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    let sigma = index.get("sigma").copied();
    let weight = index.get("weight").copied();
    if sigma.is_some() && weight.is_some() {
        return Err(DataError::ConflictingColumns);
    }
    let orient = if ORIENTATION.iter().any(|n| index.contains_key(n)) {
        Some(
            ORIENTATION
                .iter()
                .map(|n| col(n))
                .collect::<Result<Vec<_>, _>>()?,
        )
    } else {
        None
    };
    let mut measurements = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(syntax)?;
        let line = rec.position().map_or(0, csv::Position::line);
        if rec.len() != header.len() {
            return Err(DataError::FieldCount {
                line,
                expected: header.len(),
                got: rec.len(),
            });
        }
        let value = |c: usize| -> Result<f64, DataError> {
            let cell = &rec[c];
            let invalid = |reason| DataError::InvalidValue {
                line,
                column: header[c].clone(),
                value: cell.to_owned(),
                reason,
            };
            let v: f64 = cell.parse().map_err(|_| invalid("is not a number"))?;
            if !v.is_finite() {
                Err(invalid("is not finite"))
            } else if v.abs() > MAX_COORDINATE && c != sigma.or(weight).unwrap_or(usize::MAX) {
                Err(invalid("is beyond ±1e6, the bound of a coordinate"))
            } else {
                Ok(v)
            }
        };
        let v3 = |cols: &[usize]| -> Result<Vec3, DataError> {
            Ok(Vec3::new(value(cols[0])?, value(cols[1])?, value(cols[2])?))
        };
        let in_weight_range = |w: f64| (MIN_WEIGHT..=MAX_WEIGHT).contains(&w);
        let bad = |c: usize, reason| DataError::InvalidValue {
            line,
            column: header[c].clone(),
            value: rec[c].to_owned(),
            reason,
        };
        let w = match (sigma, weight) {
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
        measurements.push(Measurement {
            q: v3(&req[0..3])?,
            tcp: v3(&req[3..6])?,
            weight: w,
            orientation: orient.as_deref().map(v3).transpose()?,
        });
    }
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
