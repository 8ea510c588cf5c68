//! CSV and JSON table writers.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::ReportError;
use crate::atomic::write_atomic;

/// Writes a CSV file with a header and rows of numbers (atomically, creating parent directories).
///
/// Numbers use Rust's shortest round-trip `{}` formatting (`0.1`, `1`, `NaN`,
/// `inf`), so parsing them back with `str::parse::<f64>` is exact. Every row
/// must have as many cells as the header, otherwise [`ReportError::Csv`].
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), ReportError> {
    write_records(
        path,
        header,
        rows.iter().map(|r| r.iter().map(|v| v.to_string())),
    )
}

/// Like [`write_csv`] but with string cells (quoted by the CSV writer as needed).
pub fn write_csv_strings<S: AsRef<str>>(
    path: &Path,
    header: &[&str],
    rows: &[Vec<S>],
) -> Result<(), ReportError> {
    write_records(
        path,
        header,
        rows.iter().map(|r| r.iter().map(AsRef::as_ref)),
    )
}

fn write_records<R, C>(path: &Path, header: &[&str], rows: R) -> Result<(), ReportError>
where
    R: IntoIterator,
    R::Item: IntoIterator<Item = C>,
    C: AsRef<[u8]>,
{
    let csv_err = |source| ReportError::Csv {
        path: path.to_path_buf(),
        source,
    };
    write_atomic(path, |file| {
        let mut w = csv::Writer::from_writer(file);
        w.write_record(header).map_err(csv_err)?;
        for row in rows {
            w.write_record(row).map_err(csv_err)?;
        }
        w.flush().map_err(|source| ReportError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Writes `value` as pretty-printed JSON (atomically, creating parent directories).
///
/// Note that serde_json writes non-finite floats as `null`.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), ReportError> {
    let io_err = |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    };
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(|source| ReportError::Json {
            path: path.to_path_buf(),
            source,
        })?;
        w.write_all(b"\n").map_err(io_err)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{cleanup, temp_dir};

    #[test]
    fn csv_round_trips_floats() {
        let dir = temp_dir("csv");
        let path = dir.join("a/b/table.csv");
        let rows = vec![
            vec![0.1, 1.0, -2.5e-300],
            vec![f64::NAN, f64::INFINITY, 1.0 / 3.0],
        ];
        write_csv(&path, &["t", "x", "y"], &rows).expect("csv");
        let text = std::fs::read_to_string(&path).expect("read");
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,x,y"));
        assert!(text.starts_with("t,x,y\n0.1,1,"));
        for (line, row) in lines.zip(&rows) {
            let parsed: Vec<f64> = line.split(',').map(|c| c.parse().expect("f64")).collect();
            for (p, r) in parsed.iter().zip(row) {
                assert!(p.to_bits() == r.to_bits() || (p.is_nan() && r.is_nan()));
            }
        }
        cleanup(&dir);
    }

    #[test]
    fn csv_strings_and_errors() {
        let dir = temp_dir("csv-str");
        let path = dir.join("s.csv");
        write_csv_strings(
            &path,
            &["name", "note"],
            &[vec!["a", "x, y"], vec!["b", ""]],
        )
        .expect("csv");
        let text = std::fs::read_to_string(&path).expect("read");
        assert_eq!(text, "name,note\na,\"x, y\"\nb,\n");
        let ragged = write_csv(&dir.join("r.csv"), &["a", "b"], &[vec![1.0]]);
        assert!(matches!(ragged, Err(ReportError::Csv { .. })));
        write_csv(&dir.join("empty.csv"), &["a"], &[]).expect("header only");
        cleanup(&dir);
    }

    #[test]
    fn json_writes_and_reports_errors() {
        let dir = temp_dir("json");
        let path = dir.join("x/v.json");
        write_json(&path, &serde_json::json!({"a": [1.0, 2.5], "b": "c"})).expect("json");
        let back: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("parse");
        assert_eq!(back["a"][1], 2.5);
        // A directory cannot be opened as a file.
        assert!(matches!(write_json(&dir, &1), Err(ReportError::Io { .. })));
        cleanup(&dir);
    }
}
