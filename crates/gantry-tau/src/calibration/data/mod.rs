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

mod error;
mod limits;
mod measurement;
mod reader;
mod write;

pub use error::DataError;
pub use limits::{LimitedReader, Limits};
pub use measurement::{MAX_COORDINATE, MAX_WEIGHT, MIN_WEIGHT, Measurement, MeasurementSet};
pub use reader::{MeasurementReader, parse_csv};
pub use write::to_csv;
