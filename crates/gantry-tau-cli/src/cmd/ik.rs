//! `gantry-tau ik`: cart positions for TCP positions.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use crate::common::{KinArgs, batch_json, map_rows, parse_vec3};
use crate::kin;
use gantry_tau::Model;

/// Options of `gantry-tau ik`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot, model, output format.
    #[command(flatten)]
    pub kin: KinArgs,
    /// TCP position `X,Y,Z` (m, world frame).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "csv")]
    pub tcp: Option<String>,
    /// Report all eight branches instead of the robot's configured one.
    #[arg(long)]
    pub all: bool,
    /// Batch mode: CSV with columns `x,y,z` (header row), read and written one row at a time;
    /// writes `x,y,z,q1,q2,q3,status` per row, `status` being `ok` or the reason the row has no
    /// solution (its q cells empty). Exit 1 if any row failed (the count on stderr), 2 on a
    /// malformed row.
    #[arg(long, conflicts_with = "tcp")]
    pub csv: Option<PathBuf>,
    /// Output CSV for batch mode (default: standard output).
    #[arg(long, requires = "csv")]
    pub out: Option<PathBuf>,
}

/// Runs `gantry-tau ik`.
pub fn run(args: &Args) -> Result<()> {
    // clap's `requires = "csv"` on `--out` is not enforced here, so check it.
    if args.out.is_some() && args.csv.is_none() {
        bail!("--out writes the batch output of --csv; give --csv FILE or drop --out");
    }
    if args.kin.json && args.csv.is_some() && args.out.is_none() {
        return Err(crate::common::Usage(
            "--json with --csv needs --out FILE (the CSV would take standard output)".into(),
        )
        .into());
    }
    let robot = args.kin.robot.load()?;
    let model = Model::new(&robot, args.kin.model)?;
    if let Some(path) = &args.csv {
        let outputs = ["q1", "q2", "q3"];
        map_rows(path, ["x", "y", "z"], outputs, args.out.as_deref(), |tcp| {
            Ok(kin::inverse(&model, &tcp)?.q)
        })?;
        return batch_json(
            args.kin.json,
            &robot,
            args.kin.model,
            path,
            args.out.as_deref(),
        );
    }
    let Some(tcp) = &args.tcp else {
        bail!("give --tcp X,Y,Z or --csv FILE")
    };
    let tcp = parse_vec3(tcp).context("--tcp")?;
    if args.all {
        let all = kin::inverse_all(&model, &tcp)?;
        if args.kin.json {
            let branches: Vec<_> = all
                .iter()
                .map(|(name, s, ok)| match s {
                    Ok(p) => serde_json::json!({"branch": name, "q_m": p.q, "within_stroke": ok,
                        "plate_rotation_vector_rad": p.plate_rotation_vector}),
                    Err(e) => serde_json::json!({"branch": name, "error": e}),
                })
                .collect();
            let q: Vec<_> = all
                .iter()
                .filter_map(|(_, s, _)| s.as_ref().ok().map(|p| p.q))
                .collect();
            let v = serde_json::json!({"model": args.kin.model, "robot": robot.params().name,
                "tcp_m": [tcp.x, tcp.y, tcp.z], "q_m": q, "branches": branches});
            println!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            println!(
                "TCP ({:.6}, {:.6}, {:.6}) m, {} model:",
                tcp.x, tcp.y, tcp.z, args.kin.model
            );
            for (name, s, ok) in &all {
                match s {
                    Ok(p) => println!(
                        "  {name:<21} q = ({:>10.6}, {:>10.6}, {:>10.6}) m{}",
                        p.q[0],
                        p.q[1],
                        p.q[2],
                        if *ok { "" } else { "  (out of stroke)" }
                    ),
                    Err(e) => println!("  {name:<21} no solution: {e}"),
                }
            }
        }
        return Ok(());
    }
    let s = kin::inverse(&model, &tcp)?;
    if args.kin.json {
        let mut v = serde_json::to_value(&s)?;
        v["model"] = serde_json::to_value(args.kin.model)?;
        v["robot"] = robot.params().name.clone().into();
        v["branch"] = serde_json::to_value(robot.assembly().ik_branch)?;
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "q = ({:.9}, {:.9}, {:.9}) m  [{} model, branch {}]",
            s.q[0],
            s.q[1],
            s.q[2],
            args.kin.model,
            robot.assembly().ik_branch.map(|b| b.name()).join(",")
        );
        if let Some(r) = s.plate_rotation_vector {
            println!(
                "plate rotation vector = ({:.6}, {:.6}, {:.6}) deg, {} Newton iterations",
                r[0].to_degrees(),
                r[1].to_degrees(),
                r[2].to_degrees(),
                s.iterations.unwrap_or(0)
            );
        }
    }
    Ok(())
}
