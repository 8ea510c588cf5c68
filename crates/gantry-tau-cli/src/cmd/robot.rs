//! `gantry-tau robot`: list, show and check robot files.

use anyhow::{Context, Result};
use gantry_tau::robot::{ChainModel, Robot, samples};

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
        Action::List if args.json => {
            let mut list = Vec::new();
            for (name, text) in samples::SAMPLES {
                let robot = Robot::from_toml_str(text)?;
                list.push(serde_json::json!({
                    "name": name,
                    "description": robot.params().description,
                    "default": name == samples::DEFAULT,
                }));
            }
            crate::json::print(&serde_json::json!({"default": samples::DEFAULT, "robots": list}))
        }
        Action::List => {
            for (name, text) in samples::SAMPLES {
                let robot = Robot::from_toml_str(text)?;
                let mark = if name == samples::DEFAULT {
                    " (default)"
                } else {
                    ""
                };
                println!("{name}{mark}: {}", robot.params().description);
            }
            Ok(())
        }
        Action::Show {
            name,
            plot,
            plot_args,
        } => {
            let text = samples::text(name)?;
            let mut drawing = Vec::new();
            if let Some(dir) = plot {
                let robot = Robot::from_toml_str(text)?;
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
            if args.json {
                let plots: Vec<String> = drawing.iter().map(|p| p.display().to_string()).collect();
                return crate::json::print(
                    &serde_json::json!({"robot": name, "toml": text, "plots": plots}),
                );
            }
            // The robot file stays alone on standard output.
            for p in drawing {
                eprintln!("wrote {}", p.display());
            }
            print!("{text}");
            Ok(())
        }
        Action::Check { file } => {
            // A file, or an embedded sample by name (as every `--robot` takes).
            let robot = if file.exists() || file.extension().is_some() {
                let text = crate::common::read_text(
                    file,
                    crate::common::MAX_ROBOT_FILE_BYTES,
                    crate::common::MAX_LINE_BYTES,
                )?;
                Robot::from_toml_str(&text)
                    .with_context(|| format!("{} is not a valid robot file", file.display()))?
            } else {
                crate::common::load_robot(&file.to_string_lossy())?
            };
            let chains = ChainModel::nonparallel(&robot);
            if args.json {
                let value = serde_json::json!({
                    "valid": true,
                    "robot": robot.params().name,
                    "file": file.display().to_string(),
                    "chains": crate::json::chains(chains.chains()),
                    "parallelogram_clusters": parallelogram_clusters(&robot),
                });
                println!("{}", serde_json::to_string_pretty(&value)?);
            } else {
                println!("{}: valid robot `{}`", file.display(), robot.params().name);
                for (i, c) in chains.chains().iter().enumerate() {
                    println!(
                        "  chain {}: L = {:.6} m, a = ({:.6}, {:.6}, {:.6}) m, c = ({:.6}, {:.6}, {:.6})",
                        i + 1,
                        c.length,
                        c.offset.x,
                        c.offset.y,
                        c.offset.z,
                        c.c.x,
                        c.c.y,
                        c.c.z
                    );
                }
                let exact = parallelogram_clusters(&robot);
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
            Ok(())
        }
    }
}

/// Whether every cluster is an exact parallelogram: equal lengths and equal $e_k - b_k$.
fn parallelogram_clusters(robot: &Robot) -> bool {
    let links = robot.links();
    links.iter().all(|l| {
        let rep = &links[robot.representative_link(l.chain)];
        (l.length - rep.length).abs() < 1e-12
            && ((l.cart_joint - l.plate_joint) - (rep.cart_joint - rep.plate_joint)).norm() < 1e-12
    })
}
