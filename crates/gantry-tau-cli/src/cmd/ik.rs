//! `gantry-tau ik`: cart positions for TCP positions ([`gantry_tau::api::kinematics::ik`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::api::kinematics::{BranchOut, Ik, IkAll, IkOne, IkOptions, IkRequest, ik, ik_row};

use crate::common::{KinArgs, kin_batch, parse_vec3};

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
    let (json, out) = (args.kin.json, args.out.as_deref());
    let io = (["x", "y", "z"], ["q1", "q2", "q3"]);
    let Some(robot) = kin_batch(&args.kin, args.csv.as_deref(), out, io, ik_row)? else {
        return Ok(());
    };
    let Some(tcp) = &args.tcp else {
        bail!("give --tcp X,Y,Z or --csv FILE")
    };
    let request = IkRequest {
        robot,
        tcp: parse_vec3(tcp).context("--tcp")?,
        options: IkOptions {
            model: args.kin.model,
            all: args.all,
        },
    };
    let result = ik(&request)?;
    if json {
        return crate::json::print(&result);
    }
    match &result {
        Ik::One(one) => print_one(one),
        Ik::All(all) => print_all(all),
    }
    Ok(())
}

fn print_one(s: &IkOne) {
    let q = s.pose.q;
    println!(
        "q = ({:.9}, {:.9}, {:.9}) m  [{} model, branch {}]",
        q[0],
        q[1],
        q[2],
        s.model,
        s.branch.map(|b| b.name()).join(",")
    );
    print_rotation(&s.pose);
}

/// The plate's rotation line of the general model.
pub fn print_rotation(p: &gantry_tau::api::kinematics::PoseOut) {
    if let Some(r) = p.plate_rotation_vector {
        println!(
            "plate rotation vector = ({:.6}, {:.6}, {:.6}) deg, {} Newton iterations",
            r[0].to_degrees(),
            r[1].to_degrees(),
            r[2].to_degrees(),
            p.iterations.unwrap_or(0)
        );
    }
}

fn print_all(all: &IkAll) {
    let t = all.tcp_m;
    println!(
        "TCP ({:.6}, {:.6}, {:.6}) m, {} model:",
        t[0], t[1], t[2], all.model
    );
    for b in &all.branches {
        match b {
            BranchOut::Solved {
                branch,
                q_m: q,
                within_stroke,
                ..
            } => println!(
                "  {branch:<21} q = ({:>10.6}, {:>10.6}, {:>10.6}) m{}",
                q[0],
                q[1],
                q[2],
                if *within_stroke {
                    ""
                } else {
                    "  (out of stroke)"
                }
            ),
            BranchOut::Failed { branch, error } => println!("  {branch:<21} no solution: {error}"),
        }
    }
}
