//! Numeric CSV input of the batch commands (`ik --csv`, `fk --csv`, `dynamics --csv`): a header
//! row, then rows of finite numbers, read one row at a time from text the front-end opened.

use std::io::Read;

/// Why a numeric CSV input cannot be read; every message names the file (`path`) and, for a
/// row, the row (1-based, header = row 1) and the column.
#[derive(Debug, thiserror::Error)]
pub enum RowsError {
    /// The header row cannot be read.
    #[error("{path}: reading the header row")]
    Header {
        /// The file.
        path: String,
        /// The reader's error.
        #[source]
        source: csv::Error,
    },
    /// Two columns have one name.
    #[error("{path}: duplicate column `{name}`")]
    Duplicate {
        /// The file.
        path: String,
        /// The name.
        name: String,
    },
    /// A column the command needs is not there.
    #[error("missing column `{name}` (have: {have})")]
    Missing {
        /// The column.
        name: String,
        /// The header, comma-separated.
        have: String,
    },
    /// A row cannot be read.
    #[error("{path}: row {row}")]
    Row {
        /// The file.
        path: String,
        /// The row.
        row: u64,
        /// The reader's error.
        #[source]
        source: csv::Error,
    },
    /// A cell is not a number.
    #[error("{path}: row {row}, column `{column}`: `{cell}` is not a number")]
    NotANumber {
        /// The file.
        path: String,
        /// The row.
        row: u64,
        /// The column.
        column: String,
        /// The cell.
        cell: String,
        /// The parser's error.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// A cell is not finite.
    #[error("{path}: row {row}, column `{column}`: value is not finite")]
    NotFinite {
        /// The file.
        path: String,
        /// The row.
        row: u64,
        /// The column.
        column: String,
    },
}

/// A numeric CSV input with a header row (cells trimmed, `#` comment lines skipped), read one
/// row at a time; every cell must be a finite number.
pub struct CsvRows<R: Read> {
    path: String,
    reader: csv::Reader<R>,
    header: Vec<String>,
    record: csv::StringRecord,
    values: Vec<f64>,
    /// Rows read so far, the header included.
    row: u64,
}

impl<R: Read> CsvRows<R> {
    /// Reads the header row of `input` (the file `path`, as the messages name it).
    ///
    /// # Errors
    /// [`RowsError::Header`], [`RowsError::Duplicate`].
    pub fn new(input: R, path: &str) -> Result<Self, RowsError> {
        let path = path.to_owned();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(input);
        let header: Vec<String> = match reader.headers() {
            Ok(h) => h.iter().map(str::to_owned).collect(),
            Err(source) => return Err(RowsError::Header { path, source }),
        };
        for (i, h) in header.iter().enumerate() {
            if header[..i].contains(h) {
                let name = h.clone();
                return Err(RowsError::Duplicate { path, name });
            }
        }
        Ok(Self {
            path,
            reader,
            header,
            record: csv::StringRecord::new(),
            values: Vec::new(),
            row: 1,
        })
    }

    /// Column names.
    #[must_use]
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Index of column `name`.
    ///
    /// # Errors
    /// [`RowsError::Missing`].
    pub fn column(&self, name: &str) -> Result<usize, RowsError> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| RowsError::Missing {
                name: name.to_owned(),
                have: self.header.join(","),
            })
    }

    /// The values of the next row, `None` at the end of the input.
    ///
    /// # Errors
    /// [`RowsError::Row`], [`RowsError::NotANumber`], [`RowsError::NotFinite`].
    pub fn next_row(&mut self) -> Result<Option<&[f64]>, RowsError> {
        let path = || self.path.clone();
        let more = self
            .reader
            .read_record(&mut self.record)
            .map_err(|source| RowsError::Row {
                path: path(),
                row: self.row + 1,
                source,
            })?;
        if !more {
            return Ok(None);
        }
        self.row += 1;
        self.values.clear();
        for (c, cell) in self.record.iter().enumerate() {
            let column = || self.header[c].clone();
            let v: f64 = cell.parse().map_err(|source| RowsError::NotANumber {
                path: path(),
                row: self.row,
                column: column(),
                cell: cell.to_owned(),
                source,
            })?;
            if !v.is_finite() {
                let (path, row, column) = (path(), self.row, column());
                return Err(RowsError::NotFinite { path, row, column });
            }
            self.values.push(v);
        }
        Ok(Some(&self.values))
    }
}
