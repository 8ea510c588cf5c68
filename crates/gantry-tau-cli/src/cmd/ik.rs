//! `gantry-tau ik`: cart positions for TCP positions.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use crate::common::{ModelKind, RobotArg, parse_vec3, read_table, write_rows};
use crate::kin::Kin;

/// Options of `gantry-tau ik`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot.
    #[command(flatten)]
    pub robot: RobotArg,
    /// Kinematic model.
    #[arg(long, value_enum, default_value_t = ModelKind::Nonparallel)]
    pub model: ModelKind,
    /// TCP position `X,Y,Z` (m, world frame).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "csv")]
    pub tcp: Option<String>,
    /// Report all eight branches instead of the robot's configured one.
    #[arg(long)]
    pub all: bool,
    /// Batch mode: CSV with columns `x,y,z` (header row); writes `q1,q2,q3` per row.
    #[arg(long, conflicts_with = "tcp")]
    pub csv: Option<PathBuf>,
    /// Output CSV for batch mode (default: standard output).
    #[arg(long, requires = "csv")]
    pub out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau ik`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.robot.load()?;
    let kin = Kin::new(&robot, args.model);
    if let Some(path) = &args.csv {
        let table = read_table(path)?;
        let cols = [table.column("x")?, table.column("y")?, table.column("z")?];
        let mut out = Vec::with_capacity(table.rows.len());
        for (r, row) in table.rows.iter().enumerate() {
            let tcp = gantry_tau::math::Vec3::new(row[cols[0]], row[cols[1]], row[cols[2]]);
            let s = kin
                .inverse(&tcp)
                .with_context(|| format!("{}: row {}", path.display(), r + 2))?;
            out.push(vec![tcp.x, tcp.y, tcp.z, s.q[0], s.q[1], s.q[2]]);
        }
        return write_rows(
            args.out.as_deref(),
            &["x", "y", "z", "q1", "q2", "q3"],
            &out,
        );
    }
    let Some(tcp) = &args.tcp else {
        bail!("give --tcp X,Y,Z or --csv FILE")
    };
    let tcp = parse_vec3(tcp).context("--tcp")?;
    if args.all {
        let all = kin.inverse_all(&tcp)?;
        if args.json {
            let branches: Vec<_> = all
                .iter()
                .map(|(name, s, ok)| match s {
                    Ok(p) => serde_json::json!({"branch": name, "q": p.q, "within_stroke": ok,
                        "plate_rotation_vector": p.plate_rotation_vector}),
                    Err(e) => serde_json::json!({"branch": name, "error": e}),
                })
                .collect();
            let q: Vec<_> = all
                .iter()
                .filter_map(|(_, s, _)| s.as_ref().ok().map(|p| p.q))
                .collect();
            let v = serde_json::json!({"model": args.model, "robot": robot.params().name,
                "tcp": [tcp.x, tcp.y, tcp.z], "q": q, "branches": branches});
            println!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            println!(
                "TCP ({:.6}, {:.6}, {:.6}) m, {:?} model:",
                tcp.x, tcp.y, tcp.z, args.model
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
    let s = kin.inverse(&tcp)?;
    if args.json {
        let mut v = serde_json::to_value(&s)?;
        v["model"] = serde_json::to_value(args.model)?;
        v["robot"] = robot.params().name.clone().into();
        v["branch"] = serde_json::to_value(robot.assembly().ik_branch)?;
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "q = ({:.9}, {:.9}, {:.9}) m  [{:?} model, branch {:?}]",
            s.q[0],
            s.q[1],
            s.q[2],
            args.model,
            robot.assembly().ik_branch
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
