//! `gantry-tau fk`: TCP position (and plate orientation) for cart positions.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use crate::common::{KinArgs, batch_json, map_rows, parse_vec3};
use crate::kin;
use gantry_tau::Model;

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
    // clap's `requires = "csv"` on `--out` is not enforced here, so check it.
    if args.out.is_some() && args.csv.is_none() {
        anyhow::bail!("--out writes the batch output of --csv; give --csv FILE or drop --out");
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
        let outputs = ["x", "y", "z", "rx", "ry", "rz"];
        map_rows(
            path,
            ["q1", "q2", "q3"],
            outputs,
            args.out.as_deref(),
            |q| {
                let s = kin::forward(&model, &q)?;
                let [rx, ry, rz] = s.plate_rotation_vector.unwrap_or([0.0; 3]);
                Ok([s.tcp[0], s.tcp[1], s.tcp[2], rx, ry, rz])
            },
        )?;
        return batch_json(
            args.kin.json,
            &robot,
            args.kin.model,
            path,
            args.out.as_deref(),
        );
    }
    let Some(q) = &args.q else {
        bail!("give --q Q1,Q2,Q3 or --csv FILE")
    };
    let q = parse_vec3(q).context("--q")?;
    let s = kin::forward(&model, &q)?;
    let both = if args.both {
        Some(kin::forward_both(&model, &q)?)
    } else {
        None
    };
    if args.kin.json {
        let mut v = serde_json::to_value(&s)?;
        v["model"] = serde_json::to_value(args.kin.model)?;
        v["robot"] = robot.params().name.clone().into();
        if let Some(b) = both {
            v["solutions"] = serde_json::json!({
                "positive_m": [b[0].x, b[0].y, b[0].z],
                "negative_m": [b[1].x, b[1].y, b[1].z],
            });
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "TCP = ({:.9}, {:.9}, {:.9}) m  [{} model]",
            s.tcp[0], s.tcp[1], s.tcp[2], args.kin.model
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
        if let Some(b) = both {
            for (name, x) in ["positive", "negative"].iter().zip(b) {
                println!("  {name} solution: ({:.9}, {:.9}, {:.9}) m", x.x, x.y, x.z);
            }
        }
    }
    Ok(())
}
