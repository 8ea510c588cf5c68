//! `gantry-tau plan`: the time-optimal motion along a path within the drives' limits
//! ([`gantry_tau::api::plan`]); the phase-plane and force figures drawn here.

use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::api::plan::{LimitOptions, PathSpec, PlanRequest, Planned, plan, read_points};
use gantry_tau::api::simulate::PerCart;
use gantry_tau::motion::PlanOptions;
use gantry_tau::robot::WorkRegion;
use gantry_tau_report::figures::plan::plan_figures;
use serde::Serialize;

use crate::common::{RobotArg, parse_vec3};

/// The kinds of `--path`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PathKind {
    /// The paper's helix (`--centre`, `--radius`, `--pitch`, `--turns`).
    Helix,
    /// A straight line `--from` → `--to`.
    Line,
    /// Lines, arcs and helices from a JSON file (`--file`, a list of segments, docs/motion.md).
    Segments,
    /// Lines through the `x,y,z` rows of a CSV file of TCP points (`--file`, m), corners
    /// blended within `--tolerance`.
    Points,
    /// A G-code program (`--file`; G0/G1/G2/G3 in G17, G20/G21, G90/G91, F), from `--start`,
    /// placed by `--origin`, corners blended within `--tolerance`.
    Gcode,
    /// A C² cart-space spline through the `q1,q2,q3` rows of a CSV file (`--file`, m).
    Joint,
}

/// Options of `gantry-tau plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot: its general model (geometry, masses, `[friction]`) is planned on.
    #[command(flatten)]
    pub robot: RobotArg,
    /// The path.
    #[arg(long, value_enum, default_value_t = PathKind::Helix)]
    pub path: PathKind,
    /// The path's file (`--path segments|points|gcode|joint`).
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// Helix: the middle of its axis `X,Y,Z` (m) [default: the paper's 0.75,2.3,-0.7 on the
    /// Gantry-Tau; on a robot of another layout (the linear delta) the TCP of its home
    /// pose].
    #[arg(long, allow_hyphen_values = true)]
    pub centre: Option<String>,
    /// Helix: radius (m) [default: 0.2 on the Gantry-Tau, scaled by the link length on a robot
    /// of another layout: 0.026 on the linear delta].
    #[arg(long)]
    pub radius: Option<f64>,
    /// Helix: rise per turn (m) [default: 0.1, scaled as `--radius`].
    #[arg(long, allow_hyphen_values = true)]
    pub pitch: Option<f64>,
    /// Helix: turns.
    #[arg(long, default_value_t = 2.0)]
    pub turns: f64,
    /// Line: start `X,Y,Z` (m).
    #[arg(long, allow_hyphen_values = true)]
    pub from: Option<String>,
    /// Line: end `X,Y,Z` (m).
    #[arg(long, allow_hyphen_values = true)]
    pub to: Option<String>,
    /// Points, G-code: largest distance of a corner's blend from the corner (m; 0: sharp
    /// corners, where the motion stops).
    #[arg(long, default_value_t = 5e-4)]
    pub tolerance: f64,
    /// G-code: the TCP position `X,Y,Z` before the program (m) [default: the helix's default
    /// centre].
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// G-code: the robot-frame position `X,Y,Z` of the program's origin (work offset, m).
    #[arg(long, allow_hyphen_values = true, default_value = "0,0,0")]
    pub origin: String,
    /// Cart velocity limit, m/s: one value or `V1,V2,V3`.
    #[arg(long, default_value = "1.5")]
    pub velocity: PerCart,
    /// Cart acceleration limit, m/s²: one value or three.
    #[arg(long, default_value = "15")]
    pub acceleration: PerCart,
    /// Actuator force limit, N: one value or three.
    #[arg(long, default_value = "500")]
    pub force: PerCart,
    /// TCP speed limit, m/s.
    #[arg(long)]
    pub tcp_speed: Option<f64>,
    /// Plan to this fraction of `--force` (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub force_margin: f64,
    /// Include the robot file's `[friction]` (viscous and Coulomb) in the forces.
    #[arg(long)]
    pub friction: bool,
    /// Grid intervals along the whole path.
    #[arg(long, default_value_t = 400)]
    pub grid: usize,
    /// Control rate of the trajectory and of the check, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Most rounds of solve and check.
    #[arg(long, default_value_t = 20)]
    pub max_rounds: usize,
    /// Output directory: `trajectory.csv`, `forces.csv`, `phase.csv`, `plan.json`, figures.
    #[arg(long, default_value = "gantry-tau-plan")]
    pub out: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Size and resolution of the plots.
    #[command(flatten)]
    pub plot: crate::plot_args::PlotArgs,
}

/// The `--json` summary: the library's, and the files written here.
#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    result: &'a Planned,
    files: Vec<PathBuf>,
}

/// The path of `args`; what they leave out of the helix and the G-code start is placed by
/// `region`.
fn path_spec(args: &Args, region: &WorkRegion) -> Result<PathSpec> {
    let file = || {
        let f = args
            .file
            .as_ref()
            .with_context(|| format!("--path {:?} needs --file", args.path))?;
        let text =
            std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        Ok::<_, anyhow::Error>((f.display().to_string(), text))
    };
    Ok(match args.path {
        PathKind::Helix => {
            let PathSpec::Helix {
                centre,
                radius,
                pitch,
                ..
            } = PathSpec::helix_in(region)
            else {
                unreachable!("helix_in is a helix")
            };
            PathSpec::Helix {
                centre: match &args.centre {
                    Some(c) => parse_vec3(c).context("--centre")?.into(),
                    None => centre,
                },
                radius: args.radius.unwrap_or(radius),
                pitch: args.pitch.unwrap_or(pitch),
                turns: args.turns,
            }
        }
        PathKind::Line => {
            let need = |v: &Option<String>, name: &str| {
                v.as_deref()
                    .with_context(|| format!("--path line needs {name}"))
                    .and_then(|s| parse_vec3(s).context(name.to_owned()))
            };
            PathSpec::Line {
                from: need(&args.from, "--from")?.into(),
                to: need(&args.to, "--to")?.into(),
            }
        }
        PathKind::Segments => {
            let (name, text) = file()?;
            PathSpec::Segments {
                segments: serde_json::from_str(&text).with_context(|| name.clone())?,
            }
        }
        PathKind::Points => {
            let (name, text) = file()?;
            PathSpec::Polyline {
                points: read_points(&text, &name, ["x", "y", "z"])?,
                tolerance: args.tolerance,
            }
        }
        PathKind::Gcode => {
            let (_, text) = file()?;
            PathSpec::Gcode {
                text,
                start: match &args.start {
                    Some(s) => parse_vec3(s).context("--start")?.into(),
                    None => region.centre.into(),
                },
                origin: parse_vec3(&args.origin).context("--origin")?.into(),
                tolerance: args.tolerance,
            }
        }
        PathKind::Joint => {
            let (name, text) = file()?;
            PathSpec::Joint {
                waypoints: read_points(&text, &name, ["q1", "q2", "q3"])?,
            }
        }
    })
}

/// Runs `gantry-tau plan`.
pub fn run(args: &Args) -> Result<()> {
    let plot = args.plot.options()?;
    let robot = args.robot.load()?;
    let path = path_spec(args, &WorkRegion::of(&robot))?;
    let request = PlanRequest {
        robot,
        path,
        limits: LimitOptions {
            velocity: args.velocity,
            acceleration: args.acceleration,
            force: args.force,
            tcp_speed: args.tcp_speed,
            force_margin: args.force_margin,
            friction: args.friction,
        },
        options: PlanOptions {
            grid: args.grid,
            rate: args.rate,
            max_rounds: args.max_rounds,
        },
    };
    let started = std::time::Instant::now();
    let result = plan(&request)?;
    let elapsed = started.elapsed();
    let mut files = Vec::new();
    for f in &result.files {
        let p = args.out.join(&f.path);
        crate::output::write_text(&p, &f.contents)?;
        files.push(p);
    }
    let json_path = args.out.join("plan.json");
    crate::output::write_text(&json_path, &serde_json::to_string_pretty(&result)?)?;
    files.push(json_path);
    for (fig, stem) in plan_figures(&result) {
        let written = gantry_tau_report::write_figure_with(&fig, &args.out.join(stem), &plot)?;
        files.extend(written);
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&Summary {
                result: &result,
                files
            })?
        );
        return Ok(());
    }
    print_summary(&result, elapsed, &files);
    Ok(())
}

fn print_summary(p: &Planned, elapsed: std::time::Duration, files: &[PathBuf]) {
    println!(
        "{}: {} ({:.4} m) in {:.4} s, {} samples at {} Hz ({} rounds, {:.1} ms)",
        p.robot,
        p.path,
        p.length_m,
        p.duration_s,
        p.samples,
        p.rate_hz,
        p.rounds,
        elapsed.as_secs_f64() * 1e3
    );
    if !p.stops_m.is_empty() {
        let stops: Vec<String> = p.stops_m.iter().map(|s| format!("{s:.4}")).collect();
        println!("stops at corners: s = {} m", stops.join(", "));
    }
    if let Some(f) = &p.friction {
        println!(
            "friction included: viscous {:?} N s/m, Coulomb {:?} N",
            f.viscous, f.coulomb
        );
    }
    let w = &p.worst;
    for j in 0..3 {
        println!(
            "cart {}: peak |qd| {:.4} m/s ({:.4} of limit), |qdd| {:.3} m/s² ({:.4}), |tau| {:.1} N ({:.4}), jerk {:.0} m/s³",
            j + 1,
            p.peak_velocity_m_s[j],
            w.velocity[j],
            p.peak_acceleration_m_s2[j],
            w.acceleration[j],
            p.peak_force_n[j],
            w.force[j],
            p.peak_jerk_m_s3[j]
        );
    }
    if p.limits.tcp_speed.is_some() || w.tcp_speed > 0.0 {
        println!("TCP speed: {:.4} of its limit", w.tcp_speed);
    }
    for n in &p.notes {
        println!("note: {n}");
    }
    for f in files {
        println!("wrote {}", f.display());
    }
}
