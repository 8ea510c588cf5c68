//! The CSV reader of measurements ([`MeasurementReader`], [`parse_csv`]): header layout, rows,
//! checks.

use super::error::DataError;
use super::limits::{LimitedReader, Limits};
use super::measurement::{MAX_COORDINATE, MAX_WEIGHT, MIN_WEIGHT, Measurement, MeasurementSet};
use crate::math::Vec3;

const REQUIRED: [&str; 6] = ["q1", "q2", "q3", "x", "y", "z"];

const ORIENTATION: [&str; 3] = ["rx", "ry", "rz"];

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
            axis_sigma: None,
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
