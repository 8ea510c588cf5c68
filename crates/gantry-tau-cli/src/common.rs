//! Helpers shared by the subcommands: loading robots, choosing a model, parsing vectors, CSV.

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};
use gantry_tau::api::robot::RobotSource;
use gantry_tau::calibration::data::{LimitedReader, Limits};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{Robot, samples};

/// `--robot FILE|NAME`: a robot file path, or the name of an embedded sample.
#[derive(Debug, Clone, clap::Args)]
pub struct RobotArg {
    /// Robot file (TOML) or embedded sample name (`lth-prototype`, `ideal`, `sec2d-test`,
    /// `linear-delta`).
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
    Ok(gantry_tau::api::robot::load_robot(&robot_source(spec)?)?)
}

/// A robot file path (read here) or the name of an embedded sample, as the library takes it.
pub fn robot_source(spec: &str) -> Result<RobotSource> {
    let path = Path::new(spec);
    if path.exists() {
        robot_file(path)
    } else if spec.ends_with(".toml") {
        bail!("robot file {spec} does not exist")
    } else {
        Ok(RobotSource::Sample(spec.to_owned()))
    }
}

/// The robot file at `path`, read (at most [`MAX_ROBOT_FILE_BYTES`]).
pub fn robot_file(path: &Path) -> Result<RobotSource> {
    Ok(RobotSource::Toml {
        file: path.display().to_string(),
        text: read_text(path, MAX_ROBOT_FILE_BYTES, MAX_LINE_BYTES)?,
    })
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

pub use crate::batch::{batch_json, failed_rows, kin_batch};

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

/// Parses `X,Y,Z` into a vector ([`gantry_tau::api::failure::parse_vec3`]).
pub fn parse_vec3(s: &str) -> Result<Vec3> {
    Ok(gantry_tau::api::failure::parse_vec3(s)?)
}

/// The caps of every CSV input: [`MAX_CSV_BYTES`] in all, [`MAX_LINE_BYTES`] per line.
pub fn csv_limits() -> Limits {
    Limits {
        max_bytes: MAX_CSV_BYTES,
        max_line: MAX_LINE_BYTES,
    }
}

/// A numeric CSV file, read one row at a time ([`gantry_tau::api::rows`]).
pub type CsvRows = gantry_tau::api::rows::CsvRows<LimitedReader<File>>;

/// Opens `path` within `limits` and reads its header row.
pub fn open_rows(path: &Path, limits: Limits) -> Result<CsvRows> {
    let file = File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let input = LimitedReader::new(file, limits);
    Ok(CsvRows::new(input, &path.display().to_string())?)
}

/// Runs `write` on the output: standard output when `path` is `None`, else a temporary file
/// renamed over `path` only when `write` succeeds (an existing file is replaced as a whole or
/// not at all), or, when `path` is a device or a pipe, `path` itself.
pub fn with_output<T>(
    path: Option<&Path>,
    write: impl FnOnce(&mut dyn Write) -> Result<T>,
) -> Result<T> {
    match path {
        // A device or a pipe (`--out /dev/null`) is written in place: a rename would replace it.
        Some(p) if std::fs::metadata(p).is_ok_and(|m| !m.is_file() && !m.is_dir()) => {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(p)
                .with_context(|| format!("writing {}", p.display()))?;
            let mut sink = std::io::BufWriter::new(file);
            let value = write(&mut sink)?;
            sink.flush()
                .with_context(|| format!("writing {}", p.display()))?;
            Ok(value)
        }
        Some(p) => gantry_tau_report::write_atomic(p, |f| write(f)),
        None => write(&mut std::io::stdout().lock()),
    }
}

/// A CSV writer of rows of numbers (Rust's shortest round-trip form) and text cells, without an
/// allocation per cell.
pub struct RowWriter<W: Write> {
    w: csv::Writer<W>,
    cell: String,
}

impl<W: Write> RowWriter<W> {
    /// A writer into `sink`.
    pub fn new(sink: W) -> Self {
        Self {
            w: csv::Writer::from_writer(sink),
            cell: String::new(),
        }
    }

    /// Writes a whole record of text cells (e.g. the header).
    pub fn text<S: AsRef<str>>(&mut self, cells: impl IntoIterator<Item = S>) -> Result<()> {
        self.w
            .write_record(cells.into_iter().map(|c| c.as_ref().to_owned()))
            .context("writing the output")
    }

    /// Appends number cells to the current record.
    pub fn numbers<'a>(&mut self, values: impl IntoIterator<Item = &'a f64>) -> Result<()> {
        for v in values {
            use std::fmt::Write as _;
            self.cell.clear();
            let _ = write!(self.cell, "{v}");
            self.w
                .write_field(&self.cell)
                .context("writing the output")?;
        }
        Ok(())
    }

    /// Appends a text cell to the current record (quoted as needed).
    pub fn cell(&mut self, text: &str) -> Result<()> {
        self.w.write_field(text).context("writing the output")
    }

    /// Ends the current record.
    pub fn end(&mut self) -> Result<()> {
        self.w
            .write_record(None::<&[u8]>)
            .context("writing the output")
    }

    /// Flushes the writer.
    pub fn flush(&mut self) -> Result<()> {
        self.w.flush().context("writing the output")
    }
}

/// Exit code for an error: 1 when the library says the computation has no answer, 2 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    let no_answer = |c: &(dyn std::error::Error + 'static)| {
        gantry_tau::api::failure::is_no_answer(c) || c.downcast_ref::<NoAnswer>().is_some()
    };
    if e.chain().any(no_answer) { 1 } else { 2 }
}

/// The computation ran but has no answer (nothing reachable, every pose failed, every run
/// stopped): exit code 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NoAnswer(pub String);

/// The command line is wrong (an option out of its range, a missing or conflicting option):
/// exit code 2, JSON error kind `usage`.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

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
    let reading = || format!("reading {}", path.display());
    let file = File::open(path).with_context(reading)?;
    let mut bytes = Vec::new();
    LimitedReader::new(
        file,
        Limits {
            max_bytes,
            max_line,
        },
    )
    .read_to_end(&mut bytes)
    .with_context(reading)?;
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{}: not UTF-8 text (byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

/// Checks that `v` is finite and within `[lo, hi]`; the usage error names the option and the
/// bounds ([`gantry_tau::api::failure::check_range`]).
pub fn check_range(option: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    Ok(gantry_tau::api::failure::check_range(option, v, lo, hi)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str, limits: Limits) -> Result<Vec<Vec<f64>>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("t.csv");
        std::fs::write(&path, text)?;
        let mut table = open_rows(&path, limits)?;
        let mut out = Vec::new();
        while let Some(r) = table.next_row()? {
            out.push(r.to_vec());
        }
        Ok(out)
    }

    #[test]
    fn table_rows_stream_within_the_byte_and_line_caps() {
        let text = format!("x,y,z\n{}", "0.5,2.25,-0.8\n".repeat(1000));
        let n = text.len() as u64;
        let caps = |max_bytes, max_line| Limits {
            max_bytes,
            max_line,
        };
        // Each data line is 13 bytes.
        assert_eq!(rows(&text, caps(n, 13)).unwrap().len(), 1000);
        let e = format!("{:#}", rows(&text, caps(n - 1, 13)).unwrap_err());
        assert!(
            e.contains(&format!("larger than the limit of {} bytes", n - 1)),
            "{e}"
        );
        let e = format!("{:#}", rows(&text, caps(n, 12)).unwrap_err());
        assert!(
            e.contains("line 2 is longer than the limit of 12 bytes"),
            "{e}"
        );
        let e = format!("{:#}", rows("x,y,z\n1,2,x\n", csv_limits()).unwrap_err());
        assert!(e.contains("row 2, column `z`: `x` is not a number"), "{e}");
    }
}
