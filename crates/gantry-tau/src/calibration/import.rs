//! Measurements as a lab has them: a laser-tracker export of named points and a separate log of
//! the commanded cart positions, in m or mm, joined into a [`MeasurementSet`].
//!
//! - **Columns by header name**, case-insensitive, with a unit suffix in brackets or parentheses
//!   ignored (`X [mm]`, `y(mm)`): TCP `x, y, z`; point name `point`, `name`, `id` or `label`;
//!   cart positions `q1, q2, q3`; optional `sigma` (same unit as the coordinates). Other columns
//!   (time stamps, temperatures, …) are ignored. The delimiter is `,`, `;` or a tab, whichever
//!   the header line uses; `#` starts a comment line.
//! - **The join** ([`join`]): by point name when both files name their points (every point of
//!   the tracker file must have exactly one joint row), otherwise by row order (equal counts).
//! - **Units** ([`LengthUnit`]): every length of both files (coordinates, cart positions,
//!   σ) is in the given unit and converted to m. [`check_units`] refuses values that look like
//!   the other unit.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::data::{DataError, MAX_COORDINATE, Measurement, MeasurementSet, parse_csv};
use crate::columns::{ColumnMap, ColumnsError};
use crate::math::Vec3;

/// The unit of the lengths in a measurement file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// Metres (default).
    #[default]
    M,
    /// Millimetres.
    Mm,
}

impl LengthUnit {
    /// Metres per unit.
    #[must_use]
    pub fn metres(self) -> f64 {
        match self {
            Self::M => 1.0,
            Self::Mm => 1e-3,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::M => "m",
            Self::Mm => "mm",
        }
    }
}

/// Why an import failed. Text from a file (header, cell, point name) is shown with its control
/// characters escaped, so every message is one line.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ImportError {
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
        /// The column.
        column: String,
        /// The header's columns.
        header: String,
    },
    /// A cell is not a finite number within the bounds.
    #[error(
        "line {line}, column `{}`: `{}` is not a finite number within ±1e6 m",
        column.escape_debug(),
        value.escape_debug()
    )]
    InvalidValue {
        /// 1-based line.
        line: u64,
        /// The column.
        column: String,
        /// The cell.
        value: String,
    },
    /// The file has no data rows.
    #[error("no rows")]
    Empty,
    /// A point name occurs twice.
    #[error("line {line}: point `{}` occurs twice in the {file} file", name.escape_debug())]
    DuplicateName {
        /// 1-based line.
        line: u64,
        /// The name.
        name: String,
        /// `tracker` or `joint`.
        file: &'static str,
    },
    /// A tracker point has no joint row.
    #[error(
        "tracker point `{}` (line {line}) has no row in the joint file",
        name.escape_debug()
    )]
    Unmatched {
        /// 1-based line in the tracker file.
        line: u64,
        /// The name.
        name: String,
    },
    /// Joined by row order with different counts.
    #[error(
        "the tracker file has {points} rows, the joint file {joints}: join by row order needs equal counts (or name the points in both)"
    )]
    CountMismatch {
        /// Tracker rows.
        points: usize,
        /// Joint rows.
        joints: usize,
    },
    /// The values look like another unit.
    #[error("{what} look like {likely}, not {given} ({evidence}): pass --units {likely}")]
    WrongUnit {
        /// Which values.
        what: &'static str,
        /// The unit given.
        given: &'static str,
        /// The unit they look like.
        likely: &'static str,
        /// Why.
        evidence: String,
    },
}

/// One row of a table: its line and its values by column role.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// 1-based line in its file.
    pub line: u64,
    /// The point name, if the file has a name column.
    pub name: Option<String>,
    /// The three values (x, y, z or q1, q2, q3), m.
    pub values: Vec3,
    /// σ, m (tracker files with a `sigma` column).
    pub sigma: Option<f64>,
    /// σ per axis, m (tracker files with `U(95)` columns: [`U95_COVERAGE_FACTOR`]).
    pub axis_sigma: Option<Vec3>,
    /// The orientation as a rotation vector, rad (tracker files with a 6-DOF probe's
    /// quaternion `Q0..Q3`, scalar first).
    pub orientation: Option<Vec3>,
}

/// $U(95) = k\sigma$: the coverage factor by which a tracker export's 95 % uncertainty is
/// divided to give σ. 1.96, the normal distribution's 95 % quantile (GUM's $k = 2$ would
/// give σ's 2 % smaller; the weights' ratios, which are what the fits use, are the same).
pub const U95_COVERAGE_FACTOR: f64 = 1.96;

/// The axis of a `U(95)` column by its raw header (`U(95) X [mm]`, `u95_y`, `U(95)`): `Some(None)`
/// for an isotropic one, `Some(Some(axis))` for one axis, `None` for another column.
fn u95_axis(raw: &str) -> Option<Option<usize>> {
    let h = raw.to_lowercase().replace([' ', '_'], "");
    let h = h.split('[').next().unwrap_or("");
    let rest = h.strip_prefix("u(95)").or_else(|| h.strip_prefix("u95"))?;
    match rest.split('(').next().unwrap_or("") {
        "" => Some(None),
        "x" => Some(Some(0)),
        "y" => Some(Some(1)),
        "z" => Some(Some(2)),
        _ => None,
    }
}

/// Which columns of a tracker export's header the import reads (by role) and which it
/// ignores.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ExportColumns {
    /// The columns read, as the header names them.
    pub read: Vec<String>,
    /// The columns ignored (time stamps, temperatures, flags, …).
    pub ignored: Vec<String>,
}

/// The columns of the tracker export `text` that [`parse_points`] reads and ignores.
#[must_use]
pub fn export_columns(text: &str) -> ExportColumns {
    let mut rdr = csv_reader(text);
    let header: Vec<String> = rdr
        .headers()
        .map(|h| h.iter().map(str::to_owned).collect())
        .unwrap_or_default();
    let names: Vec<String> = header.iter().map(|h| normalise(h)).collect();
    let quaternion = ["q0", "q1", "q2", "q3"]
        .iter()
        .all(|q| names.iter().any(|n| n == q));
    let u95 = header.iter().any(|h| u95_axis(h).is_some());
    let mut out = ExportColumns::default();
    for (h, n) in header.iter().zip(&names) {
        let read = u95_axis(h).is_some()
            || [
                "x",
                "y",
                "z",
                "point",
                "name",
                "id",
                "label",
                "pointname",
                "pointid",
            ]
            .contains(&n.as_str())
            || (n == "sigma" && !u95)
            || (quaternion && ["q0", "q1", "q2", "q3"].contains(&n.as_str()));
        if h.is_empty() {
            continue;
        }
        if read {
            out.read.push(h.clone());
        } else {
            out.ignored.push(h.clone());
        }
    }
    out
}

pub(crate) fn normalise(header: &str) -> String {
    let h = header.trim().to_lowercase();
    let h = h.split(['[', '(']).next().unwrap_or("").trim().to_owned();
    h.replace([' ', '_'], "")
}

/// A reader of `text` as the imports read tables: its delimiter ([`delimiter`]), cells
/// trimmed, `#` comment lines, rows of any length.
pub(crate) fn csv_reader(text: &str) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .delimiter(delimiter(text))
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes())
}

fn delimiter(text: &str) -> u8 {
    let header = text
        .lines()
        .find(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .unwrap_or("");
    if header.contains('\t') {
        b'\t'
    } else if header.contains(';') && !header.contains(',') {
        b';'
    } else {
        b','
    }
}

/// Reads the rows of a table in `unit` whose value columns are the first of each of `names`
/// present (normalised header names, in order of preference).
fn parse_table(
    text: &str,
    names: [&[&str]; 3],
    unit: LengthUnit,
    points: bool,
) -> Result<Vec<Row>, ImportError> {
    let mut rdr = csv_reader(text);
    let syntax = |e: csv::Error| ImportError::Syntax {
        line: e.position().map_or(0, csv::Position::line),
        message: e.to_string(),
    };
    let header: Vec<String> = rdr
        .headers()
        .map_err(syntax)?
        .iter()
        .map(str::to_owned)
        .collect();
    let index: HashMap<String, usize> = header
        .iter()
        .enumerate()
        .map(|(i, h)| (normalise(h), i))
        .collect();
    let find = |n: &str| index.get(n).copied();
    let col = |n: &[&str]| {
        n.iter()
            .find_map(|c| find(c))
            .ok_or_else(|| ImportError::MissingColumn {
                column: n.join("` or `"),
                header: header.join(", "),
            })
    };
    let cols = [col(names[0])?, col(names[1])?, col(names[2])?];
    let name_col = ["point", "name", "id", "label", "pointname", "pointid"]
        .iter()
        .find_map(|n| find(n));
    let sigma_col = find("sigma");
    // A tracker export's per-point uncertainty: one isotropic `U(95)` or one per axis.
    let mut u95: [Option<usize>; 4] = [None; 4];
    if points {
        for (i, h) in header.iter().enumerate() {
            match u95_axis(h) {
                Some(None) => u95[3] = Some(i),
                Some(Some(a)) => u95[a] = Some(i),
                None => {}
            }
        }
        if u95[..3].iter().any(Option::is_some) {
            for (a, c) in u95[..3].iter().enumerate() {
                if c.is_none() {
                    return Err(ImportError::MissingColumn {
                        column: format!("U(95) {}", ["X", "Y", "Z"][a]),
                        header: header.join(", "),
                    });
                }
            }
        }
    }
    let quaternion: Option<[usize; 4]> = if points {
        let q = ["q0", "q1", "q2", "q3"].map(find);
        q.iter()
            .all(Option::is_some)
            .then(|| q.map(|c| c.unwrap_or(0)))
    } else {
        None
    };
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(syntax)?;
        let line = rec.position().map_or(0, csv::Position::line);
        let value = |c: usize| -> Result<f64, ImportError> {
            let cell = rec.get(c).unwrap_or("");
            let invalid = || ImportError::InvalidValue {
                line,
                column: header[c].clone(),
                value: cell.to_owned(),
            };
            let v: f64 = cell.parse().map_err(|_| invalid())?;
            let v = v * unit.metres();
            if v.is_finite() && v.abs() <= MAX_COORDINATE {
                Ok(v)
            } else {
                Err(invalid())
            }
        };
        let sigma = sigma_col.map(value).transpose()?;
        if sigma.is_some_and(|s| s <= 0.0 || s > 1.0) {
            return Err(ImportError::InvalidValue {
                line,
                column: "sigma".into(),
                value: rec.get(sigma_col.unwrap_or(0)).unwrap_or("").to_owned(),
            });
        }
        let positive = |c: usize| -> Result<f64, ImportError> {
            let v = value(c)?;
            if v > 0.0 && v <= 1.0 {
                Ok(v / U95_COVERAGE_FACTOR)
            } else {
                Err(ImportError::InvalidValue {
                    line,
                    column: header[c].clone(),
                    value: rec.get(c).unwrap_or("").to_owned(),
                })
            }
        };
        let axis_sigma = match u95 {
            [Some(x), Some(y), Some(z), _] => {
                Some(Vec3::new(positive(x)?, positive(y)?, positive(z)?))
            }
            [_, _, _, Some(u)] => Some(Vec3::repeat(positive(u)?)),
            _ => None,
        };
        let orientation = match quaternion {
            Some(c) => {
                let number = |i: usize| -> Result<f64, ImportError> {
                    let cell = rec.get(c[i]).unwrap_or("");
                    cell.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| ImportError::InvalidValue {
                            line,
                            column: header[c[i]].clone(),
                            value: cell.to_owned(),
                        })
                };
                let q = nalgebra::Quaternion::new(number(0)?, number(1)?, number(2)?, number(3)?);
                if (q.norm() - 1.0).abs() > 1e-3 {
                    return Err(ImportError::InvalidValue {
                        line,
                        column: header[c[0]].clone(),
                        value: format!("|q| = {}", q.norm()),
                    });
                }
                Some(nalgebra::UnitQuaternion::from_quaternion(q).scaled_axis())
            }
            None => None,
        };
        rows.push(Row {
            line,
            name: name_col.and_then(|c| rec.get(c)).map(str::to_owned),
            values: Vec3::new(value(cols[0])?, value(cols[1])?, value(cols[2])?),
            sigma: if axis_sigma.is_some() { None } else { sigma },
            axis_sigma,
            orientation,
        });
    }
    if rows.is_empty() {
        return Err(ImportError::Empty);
    }
    Ok(rows)
}

/// The rows of a tracker export (columns `x, y, z`, optional name and `sigma`), m.
///
/// # Errors
/// [`ImportError`] naming the line and column.
pub fn parse_points(text: &str, unit: LengthUnit) -> Result<Vec<Row>, ImportError> {
    parse_table(text, [&["x"], &["y"], &["z"]], unit, true)
}

/// The names of cart `i`'s column (1-based) a joint log may use, normalised, in order of
/// preference: `q1` (also `q_1`, `Q1 [mm]`), `pos1` (`pos_1`), `position1`.
fn joint_names(i: usize) -> [String; 3] {
    [format!("q{i}"), format!("pos{i}"), format!("position{i}")]
}

/// The rows of a joint log (cart columns `q1, q2, q3`, or `pos_1…`/`position_1…`; optional
/// name), m.
///
/// # Errors
/// [`ImportError`] naming the line and column.
pub fn parse_joints(text: &str, unit: LengthUnit) -> Result<Vec<Row>, ImportError> {
    let names = [joint_names(1), joint_names(2), joint_names(3)];
    let refs = names.each_ref().map(|n| n.each_ref().map(String::as_str));
    parse_table(text, [&refs[0], &refs[1], &refs[2]], unit, false)
}

/// [`parse_joints`] with the cart columns named by `columns` (header names, matched as every
/// header name is: case, spaces, `_` and a unit suffix ignored) in place of the usual names.
///
/// # Errors
/// [`ImportError`] naming the line and column.
pub fn parse_joints_named(
    text: &str,
    unit: LengthUnit,
    columns: [&str; 3],
) -> Result<Vec<Row>, ImportError> {
    let names = columns.map(normalise);
    parse_table(
        text,
        [&[&names[0]], &[&names[1]], &[&names[2]]],
        unit,
        false,
    )
}

/// Joins tracker points with joint rows: by name when both have names, else by row order. The
/// result keeps the tracker file's order.
///
/// # Errors
/// [`ImportError::DuplicateName`], [`ImportError::Unmatched`], [`ImportError::CountMismatch`].
pub fn join(points: &[Row], joints: &[Row]) -> Result<MeasurementSet, ImportError> {
    let measurement = |p: &Row, q: &Row| {
        let mut m = Measurement::new(q.values, p.values);
        if let Some(s) = p.sigma {
            m.weight = (1.0 / s).powi(2);
        }
        if let Some(s) = p.axis_sigma {
            m.axis_sigma = Some(s);
            m.weight = 3.0 / s.norm_squared();
        }
        m.orientation = p.orientation;
        m
    };
    let named = |rows: &[Row]| {
        rows.iter()
            .all(|r| r.name.as_deref().is_some_and(|n| !n.is_empty()))
    };
    let measurements = if named(points) && named(joints) {
        let mut by_name = HashMap::new();
        for j in joints {
            let name = j.name.clone().unwrap_or_default();
            if by_name.insert(name.clone(), j).is_some() {
                return Err(ImportError::DuplicateName {
                    line: j.line,
                    name,
                    file: "joint",
                });
            }
        }
        let mut seen = std::collections::HashSet::new();
        points
            .iter()
            .map(|p| {
                let name = p.name.clone().unwrap_or_default();
                if !seen.insert(name.clone()) {
                    return Err(ImportError::DuplicateName {
                        line: p.line,
                        name,
                        file: "tracker",
                    });
                }
                let j = by_name.get(&name).ok_or_else(|| ImportError::Unmatched {
                    line: p.line,
                    name: name.clone(),
                })?;
                Ok(measurement(p, j))
            })
            .collect::<Result<Vec<_>, _>>()?
    } else {
        if points.len() != joints.len() {
            return Err(ImportError::CountMismatch {
                points: points.len(),
                joints: joints.len(),
            });
        }
        points
            .iter()
            .zip(joints)
            .map(|(p, j)| measurement(p, j))
            .collect()
    };
    Ok(MeasurementSet { measurements })
}

/// Converts a measurement set read in `unit` (a plain measurement file in mm) to m: cart
/// positions and TCPs scaled, weights $1/\sigma^2$ divided by the square of the scale; plate
/// orientations (rad) unchanged.
pub fn to_metres(set: &mut MeasurementSet, unit: LengthUnit) {
    let f = unit.metres();
    if f != 1.0 {
        for m in &mut set.measurements {
            m.q *= f;
            m.tcp *= f;
            m.weight /= f * f;
        }
    }
}

/// Refuses measurements (m, after conversion from `given`) that look like another unit: in m, a
/// TCP or cart coordinate beyond 100 m (a Gantry-Tau spans a few metres; a tracker stands within
/// tens); in mm, TCPs that all lie within 10 mm of each other (metres read as millimetres).
///
/// # Errors
/// [`ImportError::WrongUnit`] with the evidence.
pub fn check_units(set: &MeasurementSet, given: LengthUnit) -> Result<(), ImportError> {
    let ms = &set.measurements;
    let largest =
        |f: &dyn Fn(&Measurement) -> Vec3| ms.iter().map(|m| f(m).amax()).fold(0.0_f64, f64::max);
    match given {
        LengthUnit::M => {
            for (what, v) in [
                ("the TCP coordinates", largest(&|m| m.tcp)),
                ("the cart positions", largest(&|m| m.q)),
            ] {
                if v > 100.0 {
                    return Err(ImportError::WrongUnit {
                        what,
                        given: given.name(),
                        likely: LengthUnit::Mm.name(),
                        evidence: format!("largest |value| {v:.1}"),
                    });
                }
            }
        }
        LengthUnit::Mm => {
            let (lo, hi) = ms.iter().fold(
                (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
                |(lo, hi), m| (lo.inf(&m.tcp), hi.sup(&m.tcp)),
            );
            let spread = (hi - lo).amax();
            if ms.len() > 1 && spread < 0.01 {
                return Err(ImportError::WrongUnit {
                    what: "the TCP coordinates",
                    given: given.name(),
                    likely: LengthUnit::M.name(),
                    evidence: format!("all within {:.3} mm of each other", spread * 1e3),
                });
            }
        }
    }
    Ok(())
}

/// Why the measurements of a calibration could not be read: which input, and the reason.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MeasurementsError {
    /// The measurement file (`q1,q2,q3,x,y,z…`, without a joint log).
    #[error(transparent)]
    Data(DataError),
    /// The tracker export (with a joint log).
    #[error(transparent)]
    Points(ImportError),
    /// The column mapping of the joint log is malformed.
    #[error("columns: {0}")]
    Columns(ColumnsError),
    /// The column mapping of the joint log does not name all three cart columns.
    #[error("columns: name all three cart columns (q1=…,q2=…,q3=…)")]
    ColumnsIncomplete,
    /// A column mapping without a joint log to apply it to.
    #[error("columns: a column mapping needs a joint log")]
    ColumnsWithoutJoints,
    /// The joint log.
    #[error(transparent)]
    Joints(ImportError),
    /// The join of the tracker points with the joint log.
    #[error(transparent)]
    Join(ImportError),
    /// The values look like another unit than the one given.
    #[error(transparent)]
    Units(ImportError),
}

/// The measurements of a calibration from the texts of its files, in m: a measurement file
/// (`data`: CSV `q1,q2,q3,x,y,z[,sigma|weight][,rx,ry,rz]`), or a tracker export `data` of
/// points joined with the joint log `joints` (its cart columns by the usual names, or by
/// `columns`, `q1=…,q2=…,q3=…`). Every length of both files is in `unit`; values that look like
/// the other unit are refused ([`check_units`]).
///
/// # Errors
/// [`MeasurementsError`] naming the input that failed.
pub fn parse_measurements(
    data: &str,
    joints: Option<&str>,
    columns: Option<&str>,
    unit: LengthUnit,
) -> Result<MeasurementSet, MeasurementsError> {
    match joints {
        Some(joints) => {
            let set = join_export(data, joints, columns, unit)?;
            check_units(&set, unit).map_err(MeasurementsError::Units)?;
            Ok(set)
        }
        None if columns.is_some() => Err(MeasurementsError::ColumnsWithoutJoints),
        None => in_metres(parse_csv(data).map_err(MeasurementsError::Data)?, unit),
    }
}

/// A tracker export of points (`points`) joined with the joint log `joints` (its cart columns
/// by the usual names, or by `columns`), lengths in `unit`; the measurements in m (not yet
/// checked for the wrong unit: [`check_units`]).
///
/// # Errors
/// [`MeasurementsError::Points`], `Columns…`, `Joints` or `Join`.
pub fn join_export(
    points: &str,
    joints: &str,
    columns: Option<&str>,
    unit: LengthUnit,
) -> Result<MeasurementSet, MeasurementsError> {
    let points = parse_points(points, unit).map_err(MeasurementsError::Points)?;
    let q = joint_rows(joints, unit, columns)?;
    join(&points, &q).map_err(MeasurementsError::Join)
}

/// `set` (a measurement file's, lengths in `unit`) in m, refused when its values look like the
/// other unit.
///
/// # Errors
/// [`MeasurementsError::Units`].
pub fn in_metres(
    mut set: MeasurementSet,
    unit: LengthUnit,
) -> Result<MeasurementSet, MeasurementsError> {
    to_metres(&mut set, unit);
    check_units(&set, unit).map_err(MeasurementsError::Units)?;
    Ok(set)
}

/// The rows of the joint log `text`: its cart columns by the usual names, or by `columns`.
fn joint_rows(
    text: &str,
    unit: LengthUnit,
    columns: Option<&str>,
) -> Result<Vec<Row>, MeasurementsError> {
    let keys = ["q1", "q2", "q3"];
    let map = ColumnMap::parse(columns, &keys).map_err(MeasurementsError::Columns)?;
    if columns.is_none() {
        return parse_joints(text, unit).map_err(MeasurementsError::Joints);
    }
    let [Some(a), Some(b), Some(c)] = keys.map(|k| map.get(k)) else {
        return Err(MeasurementsError::ColumnsIncomplete);
    };
    parse_joints_named(text, unit, [a, b, c]).map_err(MeasurementsError::Joints)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_are_matched_loosely() {
        assert_eq!(normalise(" X [mm] "), "x");
        assert_eq!(normalise("Point Name"), "pointname");
        assert_eq!(normalise("q_1"), "q1");
    }

    #[test]
    fn named_points_join_in_any_order_and_report_unmatched() {
        let points = parse_points(
            "Point;X [mm];Y [mm];Z [mm];Temp\nP2;1000;2000;-500;20.1\nP1;1100;2100;-600;20.2\n",
            LengthUnit::Mm,
        )
        .unwrap();
        let joints = parse_joints(
            "point,q1,q2,q3\nP1,0.1,0.2,0.3\nP2,0.4,0.5,0.6\n",
            LengthUnit::M,
        )
        .unwrap();
        let set = join(&points, &joints).unwrap();
        assert_eq!(set.measurements[0].q, Vec3::new(0.4, 0.5, 0.6));
        assert!((set.measurements[0].tcp - Vec3::new(1.0, 2.0, -0.5)).norm() < 1e-15);
        let joints = parse_joints("point,q1,q2,q3\nP1,0.1,0.2,0.3\n", LengthUnit::M).unwrap();
        let e = join(&points, &joints).unwrap_err();
        assert!(e.to_string().contains("`P2`"), "{e}");
    }

    /// Drive logs name the carts `pos_1` or `position 1`, or anything (`--columns`); before,
    /// only `q1` (`q_1`) was found.
    #[test]
    fn joint_columns_by_common_names_or_mapped() {
        let q = |text: &str| parse_joints(text, LengthUnit::M).map(|r| r[0].values);
        let want = Vec3::new(0.1, 0.2, 0.3);
        assert_eq!(q("time,pos_1,pos_2,pos_3\n0,0.1,0.2,0.3\n").unwrap(), want);
        assert_eq!(
            q("Position 1,Position 2,Position 3\n0.1,0.2,0.3\n").unwrap(),
            want
        );
        assert_eq!(
            q("q1,q2,q3,pos_1,pos_2,pos_3\n0.1,0.2,0.3,9,9,9\n").unwrap(),
            want
        );
        let e = q("A1,A2,A3\n0.1,0.2,0.3\n").unwrap_err().to_string();
        assert!(e.contains("no column `q1` or `pos1` or `position1`"), "{e}");
        let rows = parse_joints_named(
            "A1,A2,A3\n0.1,0.2,0.3\n",
            LengthUnit::M,
            ["a1", "A2", "a_3"],
        );
        assert_eq!(rows.unwrap()[0].values, want);
    }

    #[test]
    fn values_in_the_wrong_unit_are_refused() {
        let set = MeasurementSet {
            measurements: vec![
                Measurement::new(
                    Vec3::new(100.0, 200.0, 300.0),
                    Vec3::new(2730.1, 2100.0, -600.0),
                ),
                Measurement::new(
                    Vec3::new(110.0, 200.0, 300.0),
                    Vec3::new(2700.0, 2150.0, -650.0),
                ),
            ],
        };
        let e = check_units(&set, LengthUnit::M).unwrap_err();
        assert!(e.to_string().contains("--units mm"), "{e}");
        let metres_as_mm = MeasurementSet {
            measurements: set
                .measurements
                .iter()
                .map(|m| Measurement::new(m.q * 1e-6, m.tcp * 1e-6))
                .collect(),
        };
        assert!(check_units(&metres_as_mm, LengthUnit::Mm).is_err());
        assert!(check_units(&set, LengthUnit::Mm).is_ok());
    }

    #[test]
    fn a_leica_like_export_gives_per_axis_sigmas_and_orientations_and_says_what_it_ignores() {
        let text = "Point;X  [mm];Y  [mm];Z  [mm];U(95) X [mm];U(95) Y [mm];U(95) Z [mm];Q0;Q1;Q2;Q3;Temperature [C];Time;\n\
                    P1;1000;2000;-700;0.0196;0.0392;0.196;1;0;0;0;20.1;'10:00:01;\n\
                    P2;1100;2100;-600;0.0196;0.0196;0.0196;0.70710678;0;0;0.70710678;20.2;'10:00:02;\n";
        let rows = parse_points(text, LengthUnit::Mm).unwrap();
        let s = rows[0].axis_sigma.unwrap();
        assert!((s - Vec3::new(1e-5, 2e-5, 1e-4)).norm() < 1e-15, "{s}");
        assert_eq!(rows[0].sigma, None);
        assert!(rows[0].orientation.unwrap().norm() < 1e-15);
        let r = rows[1].orientation.unwrap();
        assert!(
            (r - Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2)).norm() < 1e-7,
            "{r}"
        );
        let joints = "Point,q1,q2,q3\nP2,0.1,0.2,0.3\nP1,0.4,0.5,0.6\n";
        let set = join(&rows, &parse_joints(joints, LengthUnit::M).unwrap()).unwrap();
        let m = &set.measurements[0];
        assert_eq!(m.axis_sigma, Some(s));
        assert!((m.weight - 3.0 / s.norm_squared()).abs() < 1e-6 * m.weight);
        let c = export_columns(text);
        assert_eq!(
            c.ignored,
            vec!["Temperature [C]".to_owned(), "Time".to_owned()]
        );
        assert_eq!(c.read.len(), 11);
        let partial = "X,Y,Z,U(95) X,U(95) Y\n1,2,3,0.01,0.01\n";
        let e = parse_points(partial, LengthUnit::Mm).unwrap_err();
        assert!(e.to_string().contains("U(95) Z"), "{e}");
        let bad = "X,Y,Z,Q0,Q1,Q2,Q3\n1,2,3,1,1,0,0\n";
        let e = parse_points(bad, LengthUnit::Mm).unwrap_err();
        assert!(e.to_string().contains("line 2, column `Q0`"), "{e}");
        let iso = parse_points("X,Y,Z,U(95)\n1,2,3,0.0392\n", LengthUnit::Mm).unwrap();
        assert!((iso[0].axis_sigma.unwrap() - Vec3::repeat(2e-5)).norm() < 1e-15);
    }
}
