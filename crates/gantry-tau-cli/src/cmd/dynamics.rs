//! `gantry-tau dynamics`: actuator forces for a motion (inverse dynamics) or cart accelerations
//! for actuator forces (forward dynamics), with the paper's, the non-parallel or the general
//! model: the arguments become a `gantry_tau::api::dynamics` request (one state) or a
//! [`DynamicsBatch`] (a trajectory's rows), this prints and writes the answers.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use gantry_tau::api::dynamics::{
    BATCH_COLUMNS, DynamicsBatch, DynamicsOptions, DynamicsRequest, dynamics,
};
use gantry_tau::robot::Robot;

use crate::common::{
    ModelKind, RobotArg, RowWriter, csv_limits, failed_rows, model_kind, parse_vec3, with_output,
};

/// Options of `gantry-tau dynamics`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot.
    #[command(flatten)]
    pub robot: RobotArg,
    /// Dynamic model: `parallel` (alias `paper`: the paper's model, eqs. (11)–(14) with T1–T4
    /// fixed, along the mean track direction), `nonparallel` (the same point-mass model on each
    /// cart's own track) or `general` (the exact model of the general robot).
    #[arg(long, default_value_t = ModelKind::General, value_parser = model_kind())]
    pub model: ModelKind,
    /// Cart positions `Q1,Q2,Q3` (m).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["x", "csv"])]
    pub q: Option<String>,
    /// Cart velocities (m/s), default 0.
    #[arg(long, allow_hyphen_values = true, requires = "q")]
    pub qd: Option<String>,
    /// Cart accelerations (m/s²), default 0; gives the actuator forces τ.
    #[arg(
        long,
        allow_hyphen_values = true,
        requires = "q",
        conflicts_with = "tau"
    )]
    pub qdd: Option<String>,
    /// Actuator forces (N): compute the cart accelerations q̈ instead (needs `--q`).
    #[arg(long, allow_hyphen_values = true, requires = "q")]
    pub tau: Option<String>,
    /// TCP position `X,Y,Z` (m, world frame).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["csv", "tau"])]
    pub x: Option<String>,
    /// TCP velocity (m/s), default 0.
    #[arg(long, allow_hyphen_values = true, requires = "x")]
    pub xd: Option<String>,
    /// TCP acceleration (m/s²), default 0.
    #[arg(long, allow_hyphen_values = true, requires = "x")]
    pub xdd: Option<String>,
    /// Trajectory CSV with columns `t,x,y,z,xd,yd,zd,xdd,ydd,zdd` or
    /// `t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3`, read and written one row at a time; writes
    /// `t,q1,q2,q3,tau1,tau2,tau3,status`, `status` being `ok` or the reason the row has no
    /// answer (its τ cells empty, and its q cells too for TCP input). Exit 1 if any row failed
    /// (the count on stderr), 2 on a malformed row.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Output CSV for `--csv` (default: standard output).
    #[arg(long, requires = "csv")]
    pub out: Option<PathBuf>,
    /// Print one JSON object (with `tau_n` or `qdd_m_s2`).
    #[arg(long)]
    pub json: bool,
}

/// The rows of the trajectory CSV at `path`, each answered and written as it is read.
fn trajectory(args: &Args, robot: &Robot, path: &Path) -> Result<()> {
    let mut rows = crate::common::open_rows(path, csv_limits())?;
    let name = path.display().to_string();
    let mut batch = DynamicsBatch::new(robot, args.model, rows.header(), &name)?;
    let (total, failed) = with_output(args.out.as_deref(), |sink| {
        let mut w = RowWriter::new(sink);
        w.text(BATCH_COLUMNS)?;
        let (mut total, mut failed) = (0_u64, 0_u64);
        while let Some(row) = rows.next_row()? {
            let answer = batch.row(row);
            total += 1;
            w.numbers(&[answer.t])?;
            match answer.q {
                Some(q) => w.numbers(&[q.x, q.y, q.z])?,
                None => (0..3).try_for_each(|_| w.cell(""))?,
            }
            match answer.answer {
                Ok(tau) => {
                    w.numbers(&[tau.x, tau.y, tau.z])?;
                    w.cell("ok")?;
                }
                Err(e) => {
                    failed += 1;
                    (0..3).try_for_each(|_| w.cell(""))?;
                    w.cell(&crate::output::one_line(&e.into()))?;
                }
            }
            w.end()?;
        }
        w.flush()?;
        Ok((total, failed))
    })?;
    failed_rows(total, failed)
}

/// `X,Y,Z` of option `--name`, if given.
fn vec3(s: Option<&String>, name: &str) -> Result<Option<[f64; 3]>> {
    s.map(|s| {
        parse_vec3(s)
            .map(Into::into)
            .with_context(|| format!("--{name}"))
    })
    .transpose()
}

/// The library's options of `args` (one state).
fn options(args: &Args) -> Result<DynamicsOptions> {
    Ok(DynamicsOptions {
        model: args.model,
        q: vec3(args.q.as_ref(), "q")?,
        qd: vec3(args.qd.as_ref(), "qd")?,
        qdd: vec3(args.qdd.as_ref(), "qdd")?,
        tau: vec3(args.tau.as_ref(), "tau")?,
        x: vec3(args.x.as_ref(), "x")?,
        xd: vec3(args.xd.as_ref(), "xd")?,
        xdd: vec3(args.xdd.as_ref(), "xdd")?,
    })
}

/// Runs `gantry-tau dynamics`.
pub fn run(args: &Args) -> Result<()> {
    // clap's `requires = "csv"` on `--out` is not enforced here, so check it.
    if args.out.is_some() && args.csv.is_none() {
        anyhow::bail!("--out writes the batch output of --csv; give --csv FILE or drop --out");
    }
    if args.json && args.csv.is_some() && args.out.is_none() {
        return Err(crate::common::Usage(
            "--json with --csv needs --out FILE (the CSV would take standard output)".into(),
        )
        .into());
    }
    let robot = args.robot.load()?;
    if let Some(path) = &args.csv {
        trajectory(args, &robot, path)?;
        return crate::common::batch_json(args.json, &robot, args.model, path, args.out.as_deref());
    }
    let options = options(args)?;
    let d = dynamics(&DynamicsRequest { robot, options })?;
    if args.json {
        // In the result's field order (robot, model, the state, the answer), as before.
        println!("{}", serde_json::to_string_pretty(&d)?);
        return Ok(());
    }
    let result = match (d.forward, d.qdd, d.tau) {
        (true, Some(a), _) => format!("qdd = ({:.9}, {:.9}, {:.9}) m/s²", a[0], a[1], a[2]),
        (_, _, Some(t)) => format!("tau = ({:.6}, {:.6}, {:.6}) N", t[0], t[1], t[2]),
        _ => String::new(),
    };
    println!("{result}  [{} model, robot {}]", d.model, d.robot);
    Ok(())
}
