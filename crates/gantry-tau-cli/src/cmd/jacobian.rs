//! `gantry-tau jacobian`: J (eq. 14), J⁻¹ (eq. 12) and singularity measures at a pose
//! ([`gantry_tau::api::jacobian::jacobian`]).

use anyhow::{Context, Result, bail};
use gantry_tau::api::jacobian::{JacobianAt, JacobianOptions, JacobianRequest, jacobian};

use crate::common::{KinArgs, parse_vec3};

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
    // The model is checked before the pose is parsed (the order of the errors).
    gantry_tau::Model::new(&robot, args.kin.model)?;
    let at = match (&args.q, &args.tcp) {
        (Some(q), _) => JacobianAt::Q(parse_vec3(q).context("--q")?),
        (None, Some(t)) => JacobianAt::Tcp(parse_vec3(t).context("--tcp")?),
        (None, None) => bail!("give --q Q1,Q2,Q3 or --tcp X,Y,Z"),
    };
    let out = jacobian(&JacobianRequest {
        robot,
        at,
        options: JacobianOptions {
            model: args.kin.model,
        },
    })?;
    if args.kin.json {
        return crate::json::print(&out);
    }
    println!(
        "q = ({:.6}, {:.6}, {:.6}) m, TCP = ({:.6}, {:.6}, {:.6}) m  [{} model]",
        out.q[0], out.q[1], out.q[2], out.tcp[0], out.tcp[1], out.tcp[2], out.model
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
    let a = out.link_track_angle_deg;
    println!(
        "link-to-track angles: {:.2}, {:.2}, {:.2} deg (90 deg = serial singularity)",
        a[0], a[1], a[2]
    );
    if let Some(c) = out.closure_condition {
        println!("6x6 closure-matrix condition number: {c:.3}");
    }
    Ok(())
}
