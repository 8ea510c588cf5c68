//! `gantry-tau export`: the robot as a MuJoCo model (MJCF) or a URDF with its loop closures.

use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::export::{MjcfOptions, mjcf, urdf};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::Vec3;

use crate::common::{RobotArg, parse_vec3};

/// The export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// MuJoCo's XML: carts on slide joints, links on ball joints, a free plate, the loops closed
    /// by `connect` equalities, motors on the carts (docs/export.md).
    Mjcf,
    /// URDF of the open tree (spherical joints as three revolute joints, the plate on link 1),
    /// with the five remaining loop closures in `<out stem>.closures.json` (needs `--out`).
    Urdf,
}

impl Format {
    fn name(self) -> &'static str {
        match self {
            Self::Mjcf => "mjcf",
            Self::Urdf => "urdf",
        }
    }
}

/// Options of `gantry-tau export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot file or sample.
    #[command(flatten)]
    pub robot: RobotArg,
    /// Output format.
    #[arg(long, value_enum, default_value = "mjcf")]
    pub format: Format,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cart positions `Q1,Q2,Q3` (m) of the reference configuration the model is assembled in
    /// (MuJoCo's `qpos0`; default: every cart at mid-stroke).
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Radius of the spheres that stand for the point masses (their inertia 2/5 m r²), m.
    #[arg(long, default_value_t = MjcfOptions::default().point_radius)]
    pub point_radius: f64,
    /// Print one JSON object (robot, format, reference configuration, file) instead of the model;
    /// needs `--out`.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau export`.
pub fn run(args: &Args) -> Result<()> {
    if args.format == Format::Urdf && args.out.is_none() {
        return Err(crate::common::Usage(
            "--format urdf needs --out FILE (the closures go to a second file next to it)".into(),
        )
        .into());
    }
    if args.json && args.out.is_none() {
        return Err(crate::common::Usage(
            "--json needs --out FILE (the model would take standard output)".into(),
        )
        .into());
    }
    let robot = args.robot.load()?;
    let q = match &args.q {
        Some(s) => parse_vec3(s).context("--q")?,
        None => {
            let s = robot.strokes();
            Vec3::from_fn(|i, _| 0.5 * (s[i][0] + s[i][1]))
        }
    };
    let state = general::forward(&robot, &q, &mut Workspace::default())
        .with_context(|| format!("the reference configuration q = {q:?} m"))?;
    let options = MjcfOptions {
        point_radius: args.point_radius,
        ..MjcfOptions::default()
    };
    let mut closures = None;
    let text = match args.format {
        Format::Mjcf => mjcf(&robot, &state, &options).context("--point-radius")?,
        Format::Urdf => {
            let u = urdf(&robot, &state, args.point_radius).context("--point-radius")?;
            closures = Some(u.closures);
            u.urdf
        }
    };
    match &args.out {
        Some(path) => crate::output::write_text(path, &text)?,
        None => print!("{text}"),
    }
    let closures_file = match (&closures, &args.out) {
        (Some(json), Some(path)) => {
            let file = path.with_extension("closures.json");
            crate::output::write_text(&file, json)?;
            Some(file)
        }
        _ => None,
    };
    if args.json {
        return crate::json::print(&serde_json::json!({
            "robot": robot.params().name,
            "format": args.format.name(),
            "q_m": [q[0], q[1], q[2]],
            "tcp_m": state.tcp(&robot).as_slice(),
            "out": args.out.as_ref().map(|p| p.display().to_string()),
            "closures": closures_file.as_ref().map(|p| p.display().to_string()),
        }));
    }
    for path in args.out.iter().chain(&closures_file) {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
