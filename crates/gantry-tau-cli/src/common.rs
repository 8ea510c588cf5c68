//! Helpers shared by the subcommands: loading robots, choosing a model, parsing vectors, CSV.

use std::path::Path;

use anyhow::{Context, Result, bail};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{Robot, samples};

/// `--robot FILE|NAME`: a robot file path, or the name of an embedded sample.
#[derive(Debug, Clone, clap::Args)]
pub struct RobotArg {
    /// Robot file (TOML) or embedded sample name (`lth-prototype`, `ideal`, `sec2d-test`).
    #[arg(long, default_value = samples::DEFAULT)]
    pub robot: String,
}

impl RobotArg {
    /// Loads the robot.
    pub fn load(&self) -> Result<Robot> {
        load_robot(&self.robot)
    }
}

/// Loads a robot from a file path or an embedded sample name.
pub fn load_robot(spec: &str) -> Result<Robot> {
    let path = Path::new(spec);
    if path.exists() {
        let text = read_text(path, MAX_ROBOT_FILE_BYTES, MAX_LINE_BYTES)?;
        Robot::from_toml_str(&text).with_context(|| format!("loading robot file {spec}"))
    } else if spec.ends_with(".toml") {
        bail!("robot file {spec} does not exist")
    } else {
        Ok(samples::load(spec)?)
    }
}

/// The options every kinematics command shares: robot, model, JSON output.
#[derive(Debug, Clone, clap::Args)]
pub struct KinArgs {
    /// Robot.
    #[command(flatten)]
    pub robot: RobotArg,
    /// Kinematic model.
    #[arg(long, default_value_t = ModelKind::Nonparallel, value_parser = model_kind())]
    pub model: ModelKind,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Reads the CSV at `path`, takes the three columns `inputs` of each row as a vector and maps it
/// with `f`; errors name the row.
pub fn map_rows(
    path: &Path,
    inputs: [&str; 3],
    mut f: impl FnMut(Vec3) -> Result<Vec<f64>>,
) -> Result<Vec<Vec<f64>>> {
    let table = read_table(path)?;
    let cols = [
        table.column(inputs[0])?,
        table.column(inputs[1])?,
        table.column(inputs[2])?,
    ];
    table
        .rows
        .iter()
        .enumerate()
        .map(|(r, row)| {
            f(Vec3::new(row[cols[0]], row[cols[1]], row[cols[2]]))
                .with_context(|| format!("{}: row {}", path.display(), r + 2))
        })
        .collect()
}

pub use gantry_tau::ModelKind;

/// The `--model` parser: `parallel` (alias `paper`), `nonparallel`, `general`, listed in
/// `--help`.
pub fn model_kind() -> impl clap::builder::TypedValueParser<Value = ModelKind> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(["parallel", "nonparallel", "general", "paper"]).map(
        |s| {
            s.parse::<ModelKind>()
                .expect("the possible values are model names")
        },
    )
}

/// Parses `X,Y,Z` into a vector.
pub fn parse_vec3(s: &str) -> Result<Vec3> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("expected three comma-separated numbers, got `{s}`");
    }
    let mut v = Vec3::zeros();
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .parse::<f64>()
            .with_context(|| format!("`{p}` in `{s}` is not a number"))?;
        if !v[i].is_finite() {
            bail!("`{p}` in `{s}` is not finite");
        }
    }
    Ok(v)
}

/// A numeric CSV table: header names and rows, every cell parsed as a finite number.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("missing column `{name}` (have: {})", self.header.join(",")))
    }
}

/// Reads a CSV file with a header row; every cell must be a finite number. Errors name the row
/// (1-based, header = row 1) and column.
pub fn read_table(path: &Path) -> Result<Table> {
    let text = read_text(path, MAX_CSV_BYTES, MAX_LINE_BYTES)?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header: Vec<String> = rdr
        .headers()
        .with_context(|| format!("{}: reading the header row", path.display()))?
        .iter()
        .map(str::to_owned)
        .collect();
    for (i, h) in header.iter().enumerate() {
        if header[..i].contains(h) {
            bail!("{}: duplicate column `{h}`", path.display());
        }
    }
    let mut rows = Vec::new();
    for (r, rec) in rdr.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), r + 2))?;
        let mut row = Vec::with_capacity(header.len());
        for (c, cell) in rec.iter().enumerate() {
            let v: f64 = cell.parse().with_context(|| {
                format!(
                    "{}: row {}, column `{}`: `{cell}` is not a number",
                    path.display(),
                    r + 2,
                    header[c]
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}: row {}, column `{}`: value is not finite",
                    path.display(),
                    r + 2,
                    header[c]
                );
            }
            row.push(v);
        }
        rows.push(row);
    }
    Ok(Table { header, rows })
}

/// Exit code for an error: 1 when the library says the computation has no answer, 2 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    use gantry_tau::simulation::SimulationError;
    let no_answer = |c: &(dyn std::error::Error + 'static)| {
        c.downcast_ref::<gantry_tau::KinematicsError>().is_some()
            || c.downcast_ref::<gantry_tau::dynamics::DynamicsError>()
                .is_some()
            || c.downcast_ref::<SimulationError>()
                .is_some_and(|s| !matches!(s, SimulationError::InvalidConfig { .. }))
            || c.downcast_ref::<NoAnswer>().is_some()
            || c.downcast_ref::<gantry_tau::calibration::CalibrationError>()
                .is_some_and(|e| {
                    matches!(
                        e,
                        gantry_tau::calibration::CalibrationError::NotIdentifiable(_)
                    )
                })
    };
    if e.chain().any(no_answer) { 1 } else { 2 }
}

/// Writes a numeric CSV to `path` (atomically: a temporary file renamed over `path`), or to
/// standard output when `None`.
pub fn write_rows(path: Option<&Path>, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    fn write_to<W: std::io::Write>(sink: W, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
        let mut w = csv::Writer::from_writer(sink);
        w.write_record(header)?;
        for row in rows {
            w.write_record(row.iter().map(f64::to_string))?;
        }
        w.flush()?;
        Ok(())
    }
    match path {
        Some(p) => gantry_tau_report::write_atomic(p, |f| write_to(f, header, rows))
            .with_context(|| format!("writing {}", p.display())),
        None => write_to(std::io::stdout().lock(), header, rows),
    }
}

/// The computation ran but has no answer (nothing reachable, every pose failed, every run
/// stopped): exit code 1.
#[derive(Debug)]
pub struct NoAnswer(pub String);

impl std::fmt::Display for NoAnswer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NoAnswer {}

/// Largest robot file read, bytes (1 MiB).
pub const MAX_ROBOT_FILE_BYTES: u64 = 1 << 20;
/// Largest CSV input read, bytes (1 GiB).
pub const MAX_CSV_BYTES: u64 = 1 << 30;
/// Longest line of any text input, bytes (64 KiB).
pub const MAX_LINE_BYTES: usize = 1 << 16;

/// Reads the UTF-8 text file at `path`, streaming and bounded: at most `max_bytes` bytes in
/// all and `max_line` bytes per line (so `/dev/zero` or a huge file fail at once with the cap
/// in the message instead of filling the memory).
pub fn read_text(path: &Path, max_bytes: u64, max_line: usize) -> Result<String> {
    use std::io::{BufRead, Read};
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut reader = std::io::BufReader::new(file).take(max_bytes + 1);
    let mut bytes = Vec::new();
    let mut line = 1_u64;
    loop {
        let start = bytes.len();
        let n = (&mut reader)
            .take(max_line as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .with_context(|| format!("reading {}", path.display()))?;
        if n == 0 {
            break;
        }
        let body = bytes.len() - start - usize::from(bytes.last() == Some(&b'\n'));
        if body > max_line {
            bail!(
                "{}: line {line} is longer than the limit of {max_line} bytes",
                path.display()
            );
        }
        if bytes.len() as u64 > max_bytes {
            bail!(
                "{} is larger than the limit of {max_bytes} bytes",
                path.display()
            );
        }
        line += 1;
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not UTF-8 text (byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// A number as a user reads it at any magnitude: plain in [1e-4, 1e9), else `1e308` style.
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Checks that `v` is finite and within `[lo, hi]`; the error names the option and the bounds.
pub fn check_range(option: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        bail!(
            "{option} must be in [{}, {}] (got {})",
            num(lo),
            num(hi),
            num(v)
        );
    }
    Ok(v)
}
