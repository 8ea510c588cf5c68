//! The files of a ballbar session and a probe log, as CSV with a header (documented in
//! `docs/instruments.md`).
//!
//! Columns are found by header name as in [`crate::calibration::import`]: case, spaces, `_`
//! and a unit suffix in brackets are ignored (`Q1 [mm]`, `deviation_um` is *not* a unit
//! suffix); the delimiter is `,`, `;` or a tab; `#` starts a comment line; other columns (time
//! stamps, temperatures) are ignored. Every length of a file is in the unit given.
//! - **Ballbar**: `placement` (or `pivot`; any label, numbered in order of first appearance),
//!   `q1, q2, q3`, and the reading as `deviation` (from the bar's stated length, as ballbar
//!   software exports it) or `distance` (between the balls' centres).
//! - **Probe**: `plate` and `placement` (labels, numbered per plate in order of first
//!   appearance), `q1, q2, q3`, optional `offset` (the placement's known offset along the
//!   plate's normal: gauge blocks; the same on every row of a placement, given for every
//!   placement of a plate or for none).

use std::collections::HashMap;

use thiserror::Error;

use super::session::{BallbarSample, BallbarSession, Plate, ProbeContact, ProbeSession};
use crate::calibration::data::MAX_COORDINATE;
use crate::calibration::import::{LengthUnit, csv_reader, normalise};
use crate::math::Vec3;

/// Why an instrument file could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum InstrumentFileError {
    /// The CSV could not be read.
    #[error("line {line}: {}", message.escape_debug())]
    Syntax {
        /// 1-based line.
        line: u64,
        /// The reader's message.
        message: String,
    },
    /// A needed column is missing.
    #[error("no column `{column}` (the header has: {})", header.escape_debug())]
    MissingColumn {
        /// The column (or its alternatives).
        column: String,
        /// The header's columns.
        header: String,
    },
    /// A cell is not a finite number within the bounds.
    #[error("line {line}, column `{}`: `{}` {reason}", column.escape_debug(), value.escape_debug())]
    InvalidValue {
        /// 1-based line.
        line: u64,
        /// The column.
        column: String,
        /// The cell.
        value: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Rows that contradict each other (a placement's offset, offsets of some placements only).
    #[error("line {line}: {reason}")]
    Inconsistent {
        /// 1-based line.
        line: u64,
        /// What is wrong.
        reason: String,
    },
    /// The file has no data rows.
    #[error("no rows")]
    Empty,
}

/// A parsed table: the header and per row its line and cells.
struct Table {
    header: Vec<String>,
    index: HashMap<String, usize>,
    rows: Vec<(u64, Vec<String>)>,
}

impl Table {
    fn parse(text: &str) -> Result<Self, InstrumentFileError> {
        let mut rdr = csv_reader(text);
        let syntax = |e: csv::Error| InstrumentFileError::Syntax {
            line: e.position().map_or(0, csv::Position::line),
            message: e.to_string(),
        };
        let header: Vec<String> = rdr
            .headers()
            .map_err(syntax)?
            .iter()
            .map(str::to_owned)
            .collect();
        let index = header
            .iter()
            .enumerate()
            .map(|(i, h)| (normalise(h), i))
            .collect();
        let mut rows = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(syntax)?;
            let line = rec.position().map_or(0, csv::Position::line);
            rows.push((line, rec.iter().map(str::to_owned).collect()));
        }
        if rows.is_empty() {
            return Err(InstrumentFileError::Empty);
        }
        Ok(Self {
            header,
            index,
            rows,
        })
    }
    fn find(&self, names: &[&str]) -> Option<usize> {
        names.iter().find_map(|n| self.index.get(*n).copied())
    }
    fn column(&self, names: &[&str]) -> Result<usize, InstrumentFileError> {
        self.find(names)
            .ok_or_else(|| InstrumentFileError::MissingColumn {
                column: names.join("` or `"),
                header: self.header.join(", "),
            })
    }
    fn cell<'a>(&self, row: &'a [String], c: usize) -> &'a str {
        row.get(c).map_or("", String::as_str)
    }
    /// The length in cell `c` of `row` (line `line`) in m.
    fn length(
        &self,
        line: u64,
        row: &[String],
        c: usize,
        unit: LengthUnit,
    ) -> Result<f64, InstrumentFileError> {
        let cell = self.cell(row, c);
        let v = cell.parse::<f64>().map(|v| v * unit.metres());
        match v {
            Ok(v) if v.is_finite() && v.abs() <= MAX_COORDINATE => Ok(v),
            _ => Err(InstrumentFileError::InvalidValue {
                line,
                column: self.header[c].clone(),
                value: cell.to_owned(),
                reason: "is not a finite number within ±1e6 m",
            }),
        }
    }
    fn q(
        &self,
        line: u64,
        row: &[String],
        cols: &[usize; 3],
        unit: LengthUnit,
    ) -> Result<Vec3, InstrumentFileError> {
        Ok(Vec3::new(
            self.length(line, row, cols[0], unit)?,
            self.length(line, row, cols[1], unit)?,
            self.length(line, row, cols[2], unit)?,
        ))
    }
    fn q_columns(&self) -> Result<[usize; 3], InstrumentFileError> {
        Ok([
            self.column(&["q1", "pos1", "position1"])?,
            self.column(&["q2", "pos2", "position2"])?,
            self.column(&["q3", "pos3", "position3"])?,
        ])
    }
    /// The label in cell `c`, non-empty.
    fn label(&self, line: u64, row: &[String], c: usize) -> Result<String, InstrumentFileError> {
        let cell = self.cell(row, c);
        if cell.is_empty() {
            return Err(InstrumentFileError::InvalidValue {
                line,
                column: self.header[c].clone(),
                value: String::new(),
                reason: "is empty",
            });
        }
        Ok(cell.to_owned())
    }
}

/// Numbers labels in order of first appearance.
fn number(labels: &mut Vec<String>, label: String) -> usize {
    match labels.iter().position(|l| *l == label) {
        Some(i) => i,
        None => {
            labels.push(label);
            labels.len() - 1
        }
    }
}

/// A ballbar session from its CSV `text` in `unit`; the bar's stated `length_m` (m), whether it
/// is known, and the readings' σ (m) come from the user, not the file.
///
/// # Errors
/// [`InstrumentFileError`] naming the line and column.
pub fn parse_ballbar(
    text: &str,
    unit: LengthUnit,
    length_m: f64,
    length_known: bool,
    sigma_m: f64,
) -> Result<BallbarSession, InstrumentFileError> {
    let t = Table::parse(text)?;
    let placement = t.column(&["placement", "pivot"])?;
    let q = t.q_columns()?;
    let (reading, is_distance) = match (t.find(&["deviation"]), t.find(&["distance"])) {
        (Some(c), _) => (c, false),
        (None, Some(c)) => (c, true),
        (None, None) => {
            return Err(InstrumentFileError::MissingColumn {
                column: "deviation` or `distance".into(),
                header: t.header.join(", "),
            });
        }
    };
    let mut labels = Vec::new();
    let mut samples = Vec::new();
    for (line, row) in &t.rows {
        let p = number(&mut labels, t.label(*line, row, placement)?);
        let r = t.length(*line, row, reading, unit)?;
        samples.push(BallbarSample {
            placement: p,
            q: t.q(*line, row, &q, unit)?,
            deviation_m: if is_distance { r - length_m } else { r },
        });
    }
    Ok(BallbarSession {
        samples,
        placements: labels.len(),
        length_m,
        length_known,
        sigma_m,
    })
}

/// A probe session from its CSV `text` in `unit`, with the contacts' σ (m).
///
/// # Errors
/// [`InstrumentFileError`] naming the line and column, or the line of a contradicting offset.
pub fn parse_probe(
    text: &str,
    unit: LengthUnit,
    sigma_m: f64,
) -> Result<ProbeSession, InstrumentFileError> {
    let t = Table::parse(text)?;
    let plate_col = t.column(&["plate"])?;
    let placement_col = t.column(&["placement"])?;
    let q = t.q_columns()?;
    let offset_col = t.find(&["offset"]);
    let mut plate_labels = Vec::new();
    let mut placement_labels: Vec<Vec<String>> = Vec::new();
    let mut offsets: Vec<Vec<Option<f64>>> = Vec::new();
    let mut contacts = Vec::new();
    for (line, row) in &t.rows {
        let j = number(&mut plate_labels, t.label(*line, row, plate_col)?);
        if j == placement_labels.len() {
            placement_labels.push(Vec::new());
            offsets.push(Vec::new());
        }
        let p = number(
            &mut placement_labels[j],
            t.label(*line, row, placement_col)?,
        );
        let h = match offset_col {
            Some(c) if !t.cell(row, c).is_empty() => Some(t.length(*line, row, c, unit)?),
            _ => None,
        };
        if p == offsets[j].len() {
            offsets[j].push(h);
        } else if offsets[j][p] != h {
            return Err(InstrumentFileError::Inconsistent {
                line: *line,
                reason: format!(
                    "plate `{}`, placement `{}`: its offset differs from its first row's",
                    plate_labels[j], placement_labels[j][p]
                ),
            });
        }
        contacts.push(ProbeContact {
            plate: j,
            placement: p,
            q: t.q(*line, row, &q, unit)?,
        });
    }
    for (j, o) in offsets.iter().enumerate() {
        if o.iter().any(Option::is_some) && !o.iter().all(Option::is_some) {
            return Err(InstrumentFileError::Inconsistent {
                line: 0,
                reason: format!(
                    "plate `{}`: give the offset of every placement or of none",
                    plate_labels[j]
                ),
            });
        }
    }
    Ok(ProbeSession {
        contacts,
        plates: offsets
            .into_iter()
            .map(|offsets_m| Plate { offsets_m })
            .collect(),
        sigma_m,
    })
}

/// A ballbar session as its CSV (m): `placement,q1,q2,q3,deviation`.
#[must_use]
pub fn ballbar_csv(session: &BallbarSession) -> String {
    let mut s = String::from("placement,q1,q2,q3,deviation\n");
    for b in &session.samples {
        s.push_str(&format!(
            "{},{:.12},{:.12},{:.12},{:.12e}\n",
            b.placement + 1,
            b.q.x,
            b.q.y,
            b.q.z,
            b.deviation_m
        ));
    }
    s
}

/// A probe session as its CSV (m): `plate,placement,q1,q2,q3[,offset]`.
#[must_use]
pub fn probe_csv(session: &ProbeSession) -> String {
    let with_offsets = session.plates.iter().any(Plate::offsets_known);
    let mut s = String::from(if with_offsets {
        "plate,placement,q1,q2,q3,offset\n"
    } else {
        "plate,placement,q1,q2,q3\n"
    });
    for c in &session.contacts {
        s.push_str(&format!(
            "{},{},{:.12},{:.12},{:.12}",
            c.plate + 1,
            c.placement + 1,
            c.q.x,
            c.q.y,
            c.q.z
        ));
        if with_offsets {
            if let Some(h) = session.plates[c.plate].offsets_m[c.placement] {
                s.push_str(&format!(",{h:.12}"));
            } else {
                s.push(',');
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ballbar_export_in_mm_reads_by_header_name() {
        let text = "# ballbar\nPivot; Q1 [mm]; Q2 [mm]; Q3 [mm]; Deviation [mm]; Time\n\
                    A;100;200;300;0.012;'10:00\nB;110;210;310;-0.003;'10:01\nA;120;220;320;0.001;x\n";
        let s = parse_ballbar(text, LengthUnit::Mm, 0.3, true, 1e-6).unwrap();
        assert_eq!(s.placements, 2);
        assert_eq!(s.samples[2].placement, 0);
        assert!((s.samples[0].q.y - 0.2).abs() < 1e-15);
        assert!((s.samples[1].deviation_m + 3e-6).abs() < 1e-15);
        let d = parse_ballbar(
            "placement,q1,q2,q3,distance\n1,0,0,0,300.01\n",
            LengthUnit::Mm,
            0.3,
            true,
            1e-6,
        )
        .unwrap();
        assert!((d.samples[0].deviation_m - 1e-5).abs() < 1e-12);
    }

    #[test]
    fn bad_ballbar_files_name_the_line_and_column() {
        let e = parse_ballbar(
            "placement,q1,q2,q3\n1,0,0,0\n",
            LengthUnit::M,
            0.3,
            true,
            1e-6,
        )
        .unwrap_err();
        assert!(e.to_string().contains("deviation` or `distance"), "{e}");
        let e = parse_ballbar(
            "placement,q1,q2,q3,deviation\n1,0,x,0,0\n",
            LengthUnit::M,
            0.3,
            true,
            1e-6,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 2, column `q2`: `x` is not a finite number within ±1e6 m"
        );
        let e = parse_ballbar(
            "placement,q1,q2,q3,deviation\n,0,0,0,0\n",
            LengthUnit::M,
            0.3,
            true,
            1e-6,
        )
        .unwrap_err();
        assert!(e.to_string().contains("is empty"));
    }

    #[test]
    fn probe_logs_number_plates_and_placements_and_check_offsets() {
        let text = "plate,placement,q1,q2,q3,offset\nfloor,low,1,2,3,0\nfloor,high,1,2,3,100\nwall,a,1,2,3,\nfloor,low,4,5,6,0\n";
        let s = parse_probe(text, LengthUnit::Mm, 1e-6).unwrap();
        assert_eq!(s.plates.len(), 2);
        assert_eq!(s.plates[0].offsets_m, vec![Some(0.0), Some(0.1)]);
        assert_eq!(s.plates[1].offsets_m, vec![None]);
        assert_eq!(s.contacts[3].placement, 0);
        let e = parse_probe(
            "plate,placement,q1,q2,q3,offset\n1,1,0,0,0,0\n1,1,0,0,0,1\n",
            LengthUnit::M,
            1e-6,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("line 3:"), "{e}");
        let e = parse_probe(
            "plate,placement,q1,q2,q3,offset\n1,1,0,0,0,0\n1,2,0,0,0,\n",
            LengthUnit::M,
            1e-6,
        )
        .unwrap_err();
        assert!(e.to_string().contains("every placement or of none"), "{e}");
    }

    #[test]
    fn written_sessions_read_back() {
        let b = BallbarSession {
            samples: vec![BallbarSample {
                placement: 1,
                q: Vec3::new(0.1, 0.2, 0.3),
                deviation_m: 1.5e-5,
            }],
            placements: 2,
            length_m: 0.3,
            length_known: true,
            sigma_m: 1e-6,
        };
        let r = parse_ballbar(&ballbar_csv(&b), LengthUnit::M, 0.3, true, 1e-6).unwrap();
        assert_eq!(r.samples[0].q, b.samples[0].q);
        assert!((r.samples[0].deviation_m - b.samples[0].deviation_m).abs() < 1e-18);
        let p = ProbeSession {
            contacts: vec![ProbeContact {
                plate: 0,
                placement: 0,
                q: Vec3::new(0.1, 0.2, 0.3),
            }],
            plates: vec![Plate {
                offsets_m: vec![Some(0.05)],
            }],
            sigma_m: 1e-6,
        };
        let r = parse_probe(&probe_csv(&p), LengthUnit::M, 1e-6).unwrap();
        assert_eq!(r, p);
    }
}
