//! `gantry-tau fk`: TCP position (and plate orientation) for cart positions
//! ([`gantry_tau::api::kinematics::fk`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::api::kinematics::{FkOptions, FkRequest, fk, fk_row};

use crate::common::{KinArgs, kin_batch, parse_vec3};

/// Options of `gantry-tau fk`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot, model, output format.
    #[command(flatten)]
    pub kin: KinArgs,
    /// Cart positions `Q1,Q2,Q3` (m).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "csv")]
    pub q: Option<String>,
    /// Also print the other forward-kinematics solution (per-chain models).
    #[arg(long)]
    pub both: bool,
    /// Batch mode: CSV with columns `q1,q2,q3` (header row), read and written one row at a time;
    /// writes `q1,q2,q3,x,y,z,rx,ry,rz,status` per row (the plate's rotation vector in rad, 0
    /// for the per-chain models), `status` being `ok` or the reason the row has no solution (its
    /// output cells empty). Exit 1 if any row failed (the count on stderr), 2 on a malformed row.
    #[arg(long, conflicts_with = "q")]
    pub csv: Option<PathBuf>,
    /// Output CSV for batch mode (default: standard output).
    #[arg(long, requires = "csv")]
    pub out: Option<PathBuf>,
}

/// Runs `gantry-tau fk`.
pub fn run(args: &Args) -> Result<()> {
    let (json, out) = (args.kin.json, args.out.as_deref());
    let io = (["q1", "q2", "q3"], ["x", "y", "z", "rx", "ry", "rz"]);
    let Some(robot) = kin_batch(&args.kin, args.csv.as_deref(), out, io, fk_row)? else {
        return Ok(());
    };
    let Some(q) = &args.q else {
        bail!("give --q Q1,Q2,Q3 or --csv FILE")
    };
    let request = FkRequest {
        robot,
        q: parse_vec3(q).context("--q")?,
        options: FkOptions {
            model: args.kin.model,
            both: args.both,
        },
    };
    let s = fk(&request)?;
    if json {
        return crate::json::print(&s);
    }
    let t = s.pose.tcp;
    println!(
        "TCP = ({:.9}, {:.9}, {:.9}) m  [{} model]",
        t[0], t[1], t[2], s.model
    );
    super::ik::print_rotation(&s.pose);
    if let Some(b) = &s.solutions {
        for (name, x) in [("positive", b.positive_m), ("negative", b.negative_m)] {
            println!(
                "  {name} solution: ({:.9}, {:.9}, {:.9}) m",
                x[0], x[1], x[2]
            );
        }
    }
    Ok(())
}
