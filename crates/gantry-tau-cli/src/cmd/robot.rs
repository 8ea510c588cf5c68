//! `gantry-tau robot`: list, show and check robot files ([`gantry_tau::api::robot`]).

use anyhow::{Context, Result};
use gantry_tau::api::robot::{RobotCheck, RobotShowOptions, robot_check, robot_list, robot_show};
use gantry_tau::robot::{Robot, samples};

/// Options of `gantry-tau robot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub action: Action,
    /// Print one JSON object (`list`: the samples; `show`: the name and the file's text;
    /// `check`: the summary).
    #[arg(long, global = true)]
    pub json: bool,
}

/// `robot` actions.
#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// List the embedded sample robots.
    List,
    /// Print an embedded sample (default: the LTH prototype) as an editable robot file.
    Show {
        /// Sample name.
        #[arg(default_value = samples::DEFAULT)]
        name: String,
        /// Also draw the robot with every cart at mid-stroke (x-y, x-z, y-z views) into this
        /// directory as `robot.svg` and `robot.png`.
        #[arg(long, value_name = "DIR")]
        plot: Option<std::path::PathBuf>,
        /// Size and resolution of the drawing.
        #[command(flatten)]
        plot_args: crate::plot_args::PlotArgs,
    },
    /// Validate a robot file and summarise it.
    Check {
        /// Robot file (TOML).
        file: std::path::PathBuf,
    },
}

/// Runs `gantry-tau robot`.
pub fn run(args: &Args) -> Result<()> {
    match &args.action {
        Action::List => {
            let list = robot_list()?;
            if args.json {
                return crate::json::print(&list);
            }
            for r in &list.robots {
                let mark = if r.default { " (default)" } else { "" };
                println!("{}{mark}: {}", r.name, r.description);
            }
            Ok(())
        }
        Action::Show {
            name,
            plot,
            plot_args,
        } => show(args.json, name, plot.as_deref(), plot_args),
        Action::Check { file } => {
            // A file, or an embedded sample by name (as every `--robot` takes).
            let source = if file.exists() || file.extension().is_some() {
                crate::common::robot_file(file)?
            } else {
                crate::common::robot_source(&file.to_string_lossy())?
            };
            let check = robot_check(&source)?;
            if args.json {
                return crate::json::print(&check);
            }
            print_check(&check);
            Ok(())
        }
    }
}

/// `robot show`: the file's text on standard output (alone), the drawing into `plot`.
fn show(
    json: bool,
    name: &str,
    plot: Option<&std::path::Path>,
    plot_args: &crate::plot_args::PlotArgs,
) -> Result<()> {
    let shown = robot_show(&RobotShowOptions {
        name: name.to_owned(),
    })?;
    let mut drawing = Vec::new();
    if let Some(dir) = plot {
        let robot = Robot::from_toml_str(&shown.toml)?;
        let state = gantry_tau_report::mid_stroke_state(&robot)
            .with_context(|| format!("`{name}` with every cart at mid-stroke"))?;
        drawing = gantry_tau_report::write_robot_drawing(
            &robot,
            &state,
            None,
            &dir.join("robot"),
            &plot_args.options()?,
        )?;
    }
    if json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            plots: Vec<String>,
            #[serde(flatten)]
            shown: &'a gantry_tau::api::robot::RobotShow,
        }
        let plots = drawing.iter().map(|p| p.display().to_string()).collect();
        return crate::json::print(&Out {
            plots,
            shown: &shown,
        });
    }
    // The robot file stays alone on standard output.
    for p in drawing {
        eprintln!("wrote {}", p.display());
    }
    print!("{}", shown.toml);
    Ok(())
}

fn print_check(check: &RobotCheck) {
    println!("{}: valid robot `{}`", check.file, check.robot);
    for (i, c) in check.chains.iter().enumerate() {
        let [a, c3] = [c.offset, c.direction];
        println!(
            "  chain {}: L = {:.6} m, a = ({:.6}, {:.6}, {:.6}) m, c = ({:.6}, {:.6}, {:.6})",
            i + 1,
            c.length,
            a[0],
            a[1],
            a[2],
            c3[0],
            c3[1],
            c3[2]
        );
    }
    let exact = check.parallelogram_clusters;
    println!(
        "  clusters are {}parallelograms{}",
        if exact { "" } else { "not " },
        if exact {
            " (constant plate orientation; the chain models are exact)"
        } else {
            " (the plate tilts; only the general model is exact)"
        }
    );
}
