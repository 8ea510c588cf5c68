//! `gantry-tau jacobian`: J (eq. 14), J⁻¹ (eq. 12) and singularity measures at a pose.

use anyhow::{Context, Result, bail};

use crate::common::{KinArgs, parse_vec3};
use crate::kin;
use gantry_tau::Model;

/// Options of `gantry-tau jacobian`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot, model, output format.
    #[command(flatten)]
    pub kin: KinArgs,
    /// Cart positions `Q1,Q2,Q3` (m).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "tcp")]
    pub q: Option<String>,
    /// TCP position `X,Y,Z` (m); the configured IK branch gives the cart positions.
    #[arg(long, allow_hyphen_values = true)]
    pub tcp: Option<String>,
}

/// Runs `gantry-tau jacobian`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.kin.robot.load()?;
    let model = Model::new(&robot, args.kin.model)?;
    let q = match (&args.q, &args.tcp) {
        (Some(q), _) => parse_vec3(q).context("--q")?,
        (None, Some(t)) => {
            let tcp = parse_vec3(t).context("--tcp")?;
            let s = kin::inverse(&model, &tcp)?;
            gantry_tau::math::Vec3::from(s.q)
        }
        (None, None) => bail!("give --q Q1,Q2,Q3 or --tcp X,Y,Z"),
    };
    let out = kin::jacobians(&model, &q)?;
    if args.kin.json {
        let mut v = serde_json::to_value(&out)?;
        v["model"] = serde_json::to_value(args.kin.model)?;
        v["robot"] = robot.params().name.clone().into();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!(
        "q = ({:.6}, {:.6}, {:.6}) m, TCP = ({:.6}, {:.6}, {:.6}) m  [{} model]",
        out.q[0], out.q[1], out.q[2], out.tcp[0], out.tcp[1], out.tcp[2], args.kin.model
    );
    for (title, m) in [
        ("J = dx/dq (eq. 14)", out.jacobian),
        ("J^-1 = dq/dx (eq. 12)", out.inverse_jacobian),
    ] {
        println!("{title}:");
        for row in m {
            println!("  [{:>12.6} {:>12.6} {:>12.6}]", row[0], row[1], row[2]);
        }
    }
    println!(
        "link-matrix condition number: {:.3}",
        out.link_matrix_condition
    );
    println!(
        "link-to-track angles: {:.2}, {:.2}, {:.2} deg (90 deg = serial singularity)",
        out.link_track_angle_deg[0], out.link_track_angle_deg[1], out.link_track_angle_deg[2]
    );
    if let Some(c) = out.closure_condition {
        println!("6x6 closure-matrix condition number: {c:.3}");
    }
    Ok(())
}
