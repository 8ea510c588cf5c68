//! `gantry-tau dynamics`: actuator forces for a motion (inverse dynamics) or cart accelerations
//! for actuator forces (forward dynamics), with the paper's, the non-parallel or the general model.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::Model;
use gantry_tau::dynamics::{general, nonparallel, paper};
use gantry_tau::kinematics::{Workspace, chain, general as kin, general_diff};
use gantry_tau::math::Vec3;
use gantry_tau::robot::TrackLayout;
use serde::Serialize;

use crate::common::{
    CsvRows, ModelKind, RobotArg, RowWriter, csv_limits, failed_rows, model_kind, parse_vec3,
    with_output,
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

/// (q, τ) for TCP motion `x`, `xd`, `xdd`; `ws` warm-starts the general model's IK
/// (trajectories).
fn tau_tcp(
    model: &Model,
    x: &Vec3,
    xd: &Vec3,
    xdd: &Vec3,
    ws: &mut Workspace,
) -> Result<(Vec3, Vec3)> {
    Ok(match model {
        Model::Chain(m) if m.layout() == TrackLayout::Parallel => {
            (chain::inverse(m, x)?, paper::inverse_tcp(m, x, xd, xdd)?)
        }
        Model::Chain(m) => (
            chain::inverse(m, x)?,
            nonparallel::inverse_tcp(m, x, xd, xdd)?,
        ),
        Model::General(r) => {
            let s = kin::inverse(r, x, ws)?;
            let (qd, qdd) = general_diff::joint_motion(r, &s, xd, xdd)?;
            (*s.q(), general::inverse(r, &s.motion(r, &qd)?, &qdd)?)
        }
    })
}

fn opt_vec(s: Option<&String>, name: &str) -> Result<Vec3> {
    s.map_or(Ok(Vec3::zeros()), |s| {
        parse_vec3(s).with_context(|| format!("--{name}"))
    })
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The JSON output of one state; each key names its unit (`docs/json.md`).
#[derive(Serialize)]
struct Out {
    robot: String,
    model: ModelKind,
    /// TCP position, m.
    #[serde(rename = "x_m", skip_serializing_if = "Option::is_none")]
    x: Option<[f64; 3]>,
    /// TCP velocity, m/s.
    #[serde(rename = "xd_m_s", skip_serializing_if = "Option::is_none")]
    xd: Option<[f64; 3]>,
    /// TCP acceleration, m/s².
    #[serde(rename = "xdd_m_s2", skip_serializing_if = "Option::is_none")]
    xdd: Option<[f64; 3]>,
    /// Cart positions, m.
    #[serde(rename = "q_m")]
    q: [f64; 3],
    /// Cart velocities, m/s.
    #[serde(rename = "qd_m_s", skip_serializing_if = "Option::is_none")]
    qd: Option<[f64; 3]>,
    /// Cart accelerations, m/s².
    #[serde(rename = "qdd_m_s2", skip_serializing_if = "Option::is_none")]
    qdd: Option<[f64; 3]>,
    /// Actuator forces, N.
    #[serde(rename = "tau_n", skip_serializing_if = "Option::is_none")]
    tau: Option<[f64; 3]>,
}

fn trajectory(args: &Args, model: &Model, path: &std::path::Path) -> Result<()> {
    let mut rows = CsvRows::open(path, csv_limits())?;
    let has = |c: &str| rows.header().iter().any(|h| h == c);
    let tcp_cols = ["x", "y", "z", "xd", "yd", "zd", "xdd", "ydd", "zdd"];
    let joint_cols = [
        "q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3",
    ];
    let tcp = has("x");
    let names = if tcp { tcp_cols } else { joint_cols };
    if !tcp && !has("q1") {
        bail!(
            "{}: needs columns t,{} or t,{}",
            path.display(),
            tcp_cols.join(","),
            joint_cols.join(",")
        );
    }
    let t_col = rows.column("t")?;
    let cols: Vec<usize> = names
        .iter()
        .map(|n| rows.column(n))
        .collect::<Result<_>>()?;
    let mut ws = Workspace::default();
    let (total, failed) = with_output(args.out.as_deref(), |sink| {
        let mut w = RowWriter::new(sink);
        w.text(["t", "q1", "q2", "q3", "tau1", "tau2", "tau3", "status"])?;
        let (mut total, mut failed) = (0_u64, 0_u64);
        while let Some(row) = rows.next_row()? {
            let v =
                |k: usize| Vec3::new(row[cols[3 * k]], row[cols[3 * k + 1]], row[cols[3 * k + 2]]);
            let (p, pd, pdd) = (v(0), v(1), v(2));
            let t = row[t_col];
            total += 1;
            let answer = if tcp {
                tau_tcp(model, &p, &pd, &pdd, &mut ws)
            } else {
                model
                    .inverse_dynamics(&p, &pd, &pdd)
                    .map(|t| (p, t))
                    .map_err(Into::into)
            };
            w.numbers(&[t])?;
            match answer {
                Ok((q, tau)) => {
                    w.numbers(&[q.x, q.y, q.z, tau.x, tau.y, tau.z])?;
                    w.cell("ok")?;
                }
                Err(e) => {
                    failed += 1;
                    // Joint-space rows keep their own cart positions (inputs, as `ik` keeps
                    // its TCP); the answer's cells are empty.
                    if tcp {
                        w.cell("")?;
                        w.cell("")?;
                        w.cell("")?;
                    } else {
                        w.numbers(&[p.x, p.y, p.z])?;
                    }
                    w.cell("")?;
                    w.cell("")?;
                    w.cell("")?;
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
    let model = Model::new(&robot, args.model)?;
    if let Some(path) = &args.csv {
        trajectory(args, &model, path)?;
        return crate::common::batch_json(args.json, &robot, args.model, path, args.out.as_deref());
    }
    let mut out = Out {
        robot: robot.params().name.clone(),
        model: args.model,
        x: None,
        xd: None,
        xdd: None,
        q: [0.0; 3],
        qd: None,
        qdd: None,
        tau: None,
    };
    let result;
    if let Some(q) = &args.q {
        let q = parse_vec3(q).context("--q")?;
        let qd = opt_vec(args.qd.as_ref(), "qd")?;
        out.q = arr(&q);
        out.qd = Some(arr(&qd));
        if let Some(tau) = &args.tau {
            let tau = parse_vec3(tau).context("--tau")?;
            let qdd = model.forward_dynamics(&q, &qd, &tau)?;
            out.tau = Some(arr(&tau));
            out.qdd = Some(arr(&qdd));
            result = format!("qdd = ({:.9}, {:.9}, {:.9}) m/s²", qdd.x, qdd.y, qdd.z);
        } else {
            let qdd = opt_vec(args.qdd.as_ref(), "qdd")?;
            let tau = model.inverse_dynamics(&q, &qd, &qdd)?;
            out.qdd = Some(arr(&qdd));
            out.tau = Some(arr(&tau));
            result = format!("tau = ({:.6}, {:.6}, {:.6}) N", tau.x, tau.y, tau.z);
        }
    } else if let Some(x) = &args.x {
        let x = parse_vec3(x).context("--x")?;
        let xd = opt_vec(args.xd.as_ref(), "xd")?;
        let xdd = opt_vec(args.xdd.as_ref(), "xdd")?;
        let (q, tau) = tau_tcp(&model, &x, &xd, &xdd, &mut Workspace::default())?;
        out.x = Some(arr(&x));
        out.xd = Some(arr(&xd));
        out.xdd = Some(arr(&xdd));
        out.q = arr(&q);
        out.tau = Some(arr(&tau));
        result = format!("tau = ({:.6}, {:.6}, {:.6}) N", tau.x, tau.y, tau.z);
    } else {
        bail!(
            "give --q Q1,Q2,Q3 [--qd ..] [--qdd .. | --tau ..], --x X,Y,Z [--xd ..] [--xdd ..], or --csv FILE"
        );
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("{result}  [{} model, robot {}]", args.model, out.robot);
    }
    Ok(())
}
