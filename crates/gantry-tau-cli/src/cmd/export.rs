//! `gantry-tau export`: the robot as a MuJoCo model (MJCF), a URDF with its loop closures, or a
//! linear delta's Klipper or RepRapFirmware configuration ([`gantry_tau::api::export`]).

use std::path::PathBuf;

use anyhow::{Context, Result};
use gantry_tau::api::export::{ExportOptions, ExportRequest, Format, export};

use crate::common::{RobotArg, parse_vec3};

/// Options of `gantry-tau export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot file or sample.
    #[command(flatten)]
    pub robot: RobotArg,
    /// Output format.
    #[arg(long, value_enum, default_value = "mjcf")]
    pub format: FormatArg,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cart positions `Q1,Q2,Q3` (m) of the reference configuration the model is assembled in
    /// (MuJoCo's `qpos0`; default: every cart at mid-stroke).
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Radius of the spheres that stand for the point masses (their inertia 2/5 m r²), m.
    #[arg(long, default_value_t = ExportOptions::default().point_radius)]
    pub point_radius: f64,
    /// Print one JSON object (robot, format, reference configuration, file) instead of the model;
    /// needs `--out`.
    #[arg(long)]
    pub json: bool,
}

/// The export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// MuJoCo's XML: carts on slide joints, links on ball joints, a free plate, the loops closed
    /// by `connect` equalities, motors on the carts (docs/export.md).
    Mjcf,
    /// URDF of the open tree (spherical joints as three revolute joints, the plate on link 1),
    /// with the five remaining loop closures in `<out stem>.closures.json` (needs `--out`).
    Urdf,
    /// A linear delta's Klipper `[printer] kinematics: delta` and `[stepper_a|b|c]` values
    /// (mm, degrees), fitted to the robot over its build volume; what Klipper's model cannot hold
    /// (tower lean, per-rod lengths, …) is listed with the error it leaves.
    Klipper,
    /// A linear delta's RepRapFirmware `M665`/`M666` lines, fitted likewise.
    Rrf,
}

/// Runs `gantry-tau export`.
pub fn run(args: &Args) -> Result<()> {
    let mut options = ExportOptions {
        format: match args.format {
            FormatArg::Mjcf => Format::Mjcf,
            FormatArg::Urdf => Format::Urdf,
            FormatArg::Klipper => Format::Klipper,
            FormatArg::Rrf => Format::Rrf,
        },
        out: args.out.as_ref().map(|p| p.display().to_string()),
        q: None,
        point_radius: args.point_radius,
    };
    options.check()?;
    if args.json && args.out.is_none() {
        return Err(crate::common::Usage(
            "--json needs --out FILE (the model would take standard output)".into(),
        )
        .into());
    }
    let robot = args.robot.load()?;
    if let Some(s) = &args.q {
        let q = parse_vec3(s).context("--q")?;
        options.q = Some([q.x, q.y, q.z]);
    }
    let result = export(&ExportRequest { robot, options })?;
    if let Some(note) = &result.not_represented {
        eprintln!("note: {note}");
    }
    if args.out.is_none() {
        print!("{}", result.text);
    }
    for f in &result.files {
        crate::output::write_text(std::path::Path::new(&f.path), &f.contents)?;
    }
    if args.json {
        return crate::json::print(&result);
    }
    for f in &result.files {
        eprintln!("wrote {}", f.path);
    }
    Ok(())
}
