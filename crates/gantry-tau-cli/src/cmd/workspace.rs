//! `gantry-tau workspace`: sample a box of TCP positions; reachability, conditioning, cart
//! ranges ([`gantry_tau::api::workspace`]); the three views drawn here.

use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::api::workspace::{Workspace, WorkspaceOptions, WorkspaceRequest, workspace};
use gantry_tau_report::write_workspace_views;
use serde::Serialize;

use crate::common::{KinArgs, parse_vec3};

/// Options of `gantry-tau workspace`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot, model, output format.
    #[command(flatten)]
    pub kin: KinArgs,
    /// Lower corner `X,Y,Z` of the box (m) [default: the Gantry-Tau's -0.5,1.2,-1.8; for a
    /// robot of another layout than the Gantry-Tau's 3-2-1 (the linear delta), the box of what
    /// its carts reach, 5 % larger on each side].
    #[arg(long, allow_hyphen_values = true)]
    pub min: Option<String>,
    /// Upper corner `X,Y,Z` of the box (m) [default: the Gantry-Tau's 2.5,3.4,0.2, or the
    /// robot's as for `--min`].
    #[arg(long, allow_hyphen_values = true)]
    pub max: Option<String>,
    /// Grid points per axis.
    #[arg(long, default_value_t = 21)]
    pub n: usize,
    /// z of the plotted slice (m; default: the grid layer nearest the box centre).
    #[arg(long, allow_hyphen_values = true)]
    pub slice_z: Option<f64>,
    /// Output directory for `workspace.csv` and the three views (`workspace_slice`: x-y at
    /// `--slice-z`; `workspace_xz`, `workspace_yz`: through the box centre).
    #[arg(long, default_value = "gantry-tau-workspace")]
    pub out: PathBuf,
    /// Size and resolution of the plots.
    #[command(flatten)]
    pub plot: crate::plot_args::PlotArgs,
}

/// The `--json` summary: the library's, and the plots drawn here.
#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    result: &'a Workspace,
    plot: Vec<PathBuf>,
}

/// Runs `gantry-tau workspace`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.kin.robot.load()?;
    let corner = |v: &Option<String>, option: &str| {
        v.as_deref()
            .map(|v| {
                parse_vec3(v)
                    .context(option.to_owned())
                    .map(<[f64; 3]>::from)
            })
            .transpose()
    };
    let options = WorkspaceOptions {
        model: args.kin.model,
        min: corner(&args.min, "--min")?,
        max: corner(&args.max, "--max")?,
        n: args.n,
        slice_z: args.slice_z,
        out: args.out.display().to_string(),
    };
    let result = workspace(&WorkspaceRequest { robot, options })?;
    for f in &result.files {
        crate::output::write_text(std::path::Path::new(&f.path), &f.contents)?;
    }
    let plot = write_workspace_views(
        &result.sweep,
        result.views,
        (&result.robot, result.model.name()),
        &args.out,
        &args.plot.options()?,
    )?;
    if args.kin.json {
        let summary = Summary {
            result: &result,
            plot,
        };
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    print_summary(args.slice_z, &result, &plot);
    Ok(())
}

fn print_summary(slice_z: Option<f64>, s: &Workspace, plot: &[PathBuf]) {
    let z_used = s.slice_z_used;
    match slice_z {
        Some(z) if (z - z_used).abs() > 1e-12 => println!(
            "x-y view at z = {z_used:.4} m: the grid layer nearest to --slice-z {z} (layers are {:.4} m apart)",
            s.layer_spacing
        ),
        _ => println!("x-y view at z = {z_used:.4} m"),
    }
    println!(
        "{} ({} model): {} of {} grid points reachable ({:.1} %) in the box [{}] to [{}] m",
        s.robot,
        s.model,
        s.reachable,
        s.points,
        100.0 * s.reachable_fraction,
        corner(&s.bounds[0]),
        corner(&s.bounds[1])
    );
    println!(
        "link-matrix condition number: min {:.2}, median {:.2}, max {:.2}",
        s.condition_min, s.condition_median, s.condition_max
    );
    for i in 0..3 {
        println!(
            "cart {}: q in [{:.3}, {:.3}] m, stroke [{:.3}, {:.3}] m",
            i + 1,
            s.cart_range[i][0],
            s.cart_range[i][1],
            s.stroke[i][0],
            s.stroke[i][1]
        );
    }
    println!("wrote {}", s.csv);
    for p in plot {
        println!("wrote {}", p.display());
    }
}

/// `x, y, z` in mm-readable metres.
fn corner(v: &[f64; 3]) -> String {
    format!("{:.3}, {:.3}, {:.3}", v[0], v[1], v[2])
}
