//! The batch (`--csv`) runs of `ik`, `fk` and `dynamics`: rows streamed through a library
//! function, a `status` per row, and what `--json` prints at the end.

use std::path::Path;

use anyhow::{Result, bail};
use gantry_tau::KinematicsError;
use gantry_tau::math::Vec3;
use gantry_tau::robot::Robot;

use crate::common::{ModelKind, NoAnswer, RowWriter, Usage, csv_limits, with_output};

/// Streams the CSV at `path`, one row at a time: takes the three columns `inputs` of each row
/// as a vector, maps it with `f` and writes the row — the inputs, the `outputs` and a `status`
/// cell, `ok` or the one-line reason why `f` failed (its output cells then empty) — to `out`
/// (standard output when `None`, else a file replaced atomically once every row is written).
///
/// A failed row does not stop the run; if any failed, the result is a [`NoAnswer`] (exit 1)
/// with the count, after the whole output is written. A malformed input row is an error naming
/// the row (exit 2; a file `out` is then left as it was).
pub fn map_rows<const N: usize>(
    path: &Path,
    inputs: [&str; 3],
    outputs: [&str; N],
    out: Option<&Path>,
    mut f: impl FnMut(Vec3) -> Result<[f64; N]>,
) -> Result<()> {
    let mut rows = crate::common::open_rows(path, csv_limits())?;
    let cols = [
        rows.column(inputs[0])?,
        rows.column(inputs[1])?,
        rows.column(inputs[2])?,
    ];
    let (total, failed) = with_output(out, |sink| {
        let mut w = RowWriter::new(sink);
        w.text(inputs.iter().chain(&outputs).chain(&["status"]))?;
        let (mut total, mut failed) = (0_u64, 0_u64);
        while let Some(row) = rows.next_row()? {
            let v = Vec3::new(row[cols[0]], row[cols[1]], row[cols[2]]);
            total += 1;
            w.numbers(&v)?;
            match f(v) {
                Ok(y) => {
                    w.numbers(&y)?;
                    w.cell("ok")?;
                }
                Err(e) => {
                    failed += 1;
                    for _ in 0..N {
                        w.cell("")?;
                    }
                    w.cell(&crate::output::one_line(&e))?;
                }
            }
            w.end()?;
        }
        w.flush()?;
        Ok((total, failed))
    })?;
    failed_rows(total, failed)
}

/// The end of a batch run with a `status` column: [`NoAnswer`] (exit 1) with the count when any
/// of the `total` rows failed.
pub fn failed_rows(total: u64, failed: u64) -> Result<()> {
    if failed > 0 {
        return Err(NoAnswer(format!(
            "{failed} of {total} rows failed; see the status column"
        ))
        .into());
    }
    Ok(())
}

/// Under `--json`, the object a batch run prints once its output file is written
/// ([`gantry_tau::api::kinematics::BatchRun`]).
pub fn batch_json(
    json: bool,
    robot: &Robot,
    model: ModelKind,
    input: &Path,
    out: Option<&Path>,
) -> Result<()> {
    if json {
        crate::json::print(&gantry_tau::api::kinematics::BatchRun {
            input: input.display().to_string(),
            model,
            out: out.map(|p| p.display().to_string()),
            robot: robot.params().name.clone(),
        })?;
    }
    Ok(())
}

/// The checks of `--out` and `--json` of a batch (`--csv`) command: `--out` needs `--csv`, and
/// `--json` with `--csv` needs `--out` (the CSV would take standard output).
pub fn batch_checks(json: bool, csv: Option<&Path>, out: Option<&Path>) -> Result<()> {
    // clap's `requires = "csv"` on `--out` is not enforced here, so check it.
    if out.is_some() && csv.is_none() {
        bail!("--out writes the batch output of --csv; give --csv FILE or drop --out");
    }
    if json && csv.is_some() && out.is_none() {
        return Err(Usage(
            "--json with --csv needs --out FILE (the CSV would take standard output)".into(),
        )
        .into());
    }
    Ok(())
}

/// The start of `fk` and `ik`: the batch checks, the robot and its model (checked before the
/// pose is parsed: the order of the errors); with `csv`, its rows (columns `inputs`) mapped by
/// `row` to `outputs` and the batch JSON (`None`), else the robot, for the single pose.
pub fn kin_batch<const N: usize>(
    kin: &crate::common::KinArgs,
    csv: Option<&Path>,
    out: Option<&Path>,
    (inputs, outputs): ([&str; 3], [&str; N]),
    row: impl Fn(&gantry_tau::Model, &Vec3) -> Result<[f64; N], KinematicsError>,
) -> Result<Option<Robot>> {
    batch_checks(kin.json, csv, out)?;
    let robot = kin.robot.load()?;
    let model = gantry_tau::Model::new(&robot, kin.model)?;
    let Some(path) = csv else {
        return Ok(Some(robot));
    };
    map_rows(path, inputs, outputs, out, |x| Ok(row(&model, &x)?))?;
    batch_json(kin.json, &robot, kin.model, path, out)?;
    Ok(None)
}
