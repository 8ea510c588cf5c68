//! `gantry-tau delta-study`: bed-probe calibration of a linear delta against Klipper's
//! `DELTA_CALIBRATE` ([`gantry_tau::api::delta_study`]).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use gantry_tau::api::delta_study::{DeltaStudyOptions, DeltaStudyRequest, delta_study};
use gantry_tau::calibration::delta::study::KlipperResults;

use crate::common::{MAX_LINE_BYTES, load_robot, read_text};

/// Options of `gantry-tau delta-study`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The nominal delta: robot file or sample.
    #[arg(long, default_value = "linear-delta")]
    pub robot: String,
    /// Tower lean of the true printer, degrees (each tower, towards a random azimuth).
    #[arg(long, default_value_t = 0.2)]
    pub lean_deg: f64,
    /// Rod length errors, uniform in ±this, mm.
    #[arg(long, default_value_t = 0.1)]
    pub rod_mm: f64,
    /// Endstop errors, uniform in ±this, mm.
    #[arg(long, default_value_t = 0.5)]
    pub endstop_mm: f64,
    /// Tower position errors, uniform in ±this per horizontal component, mm.
    #[arg(long, default_value_t = 0.3)]
    pub tower_mm: f64,
    /// Seed of the printer's errors.
    #[arg(long, default_value_t = 26)]
    pub seed: u64,
    /// Probe repeatability σ, µm.
    #[arg(long, default_value_t = 10.0)]
    pub sigma_um: f64,
    /// Klipper's results on this study (written by tools/klipper_delta.py); default: the
    /// embedded ones, which hold for the default study only.
    #[arg(long)]
    pub klipper_results: Option<PathBuf>,
    /// Write Klipper's inputs (for tools/klipper_delta.py) to this file.
    #[arg(long)]
    pub klipper_inputs_out: Option<PathBuf>,
    /// Write the whole probe session (bed and gauge blocks) as a probe file (m) for
    /// `calibrate-instruments --probe`.
    #[arg(long)]
    pub probe_out: Option<PathBuf>,
    /// Write the true printer's robot file.
    #[arg(long)]
    pub true_robot_out: Option<PathBuf>,
    /// Write the calibrated printer's Klipper configuration to this file.
    #[arg(long)]
    pub klipper_out: Option<PathBuf>,
    /// Write the calibrated printer's RepRapFirmware M665/M666 lines to this file.
    #[arg(long)]
    pub rrf_out: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Largest Klipper results file read, bytes.
const MAX_RESULTS_BYTES: u64 = 16 << 20;

/// Runs `gantry-tau delta-study`.
pub fn run(args: &Args) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let mut options = DeltaStudyOptions::default();
    options.errors.lean_deg = args.lean_deg;
    options.errors.rod_m = args.rod_mm * 1e-3;
    options.errors.endstop_m = args.endstop_mm * 1e-3;
    options.errors.tower_m = args.tower_mm * 1e-3;
    options.errors.seed = args.seed;
    options.plan.sigma_m = args.sigma_um * 1e-6;
    let path = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
    options.klipper_inputs_out = path(&args.klipper_inputs_out);
    options.probe_out = path(&args.probe_out);
    options.true_robot_out = path(&args.true_robot_out);
    let klipper = match &args.klipper_results {
        Some(path) => {
            let text = read_text(path, MAX_RESULTS_BYTES, MAX_LINE_BYTES)?;
            Some(
                serde_json::from_str::<KlipperResults>(&text)
                    .with_context(|| format!("{}: not Klipper results", path.display()))?,
            )
        }
        None => None,
    };
    let result = delta_study(&DeltaStudyRequest {
        robot,
        options,
        klipper,
    })?;
    for f in &result.files {
        crate::output::write_text(Path::new(&f.path), &f.contents)?;
    }
    if let Some(p) = &args.klipper_out {
        crate::output::write_text(p, &result.klipper_config)?;
    }
    if let Some(p) = &args.rrf_out {
        crate::output::write_text(p, &result.rrf_config)?;
    }
    if args.json {
        return crate::json::print(&result);
    }
    println!(
        "linear delta `{}`: {} bed and {} gauge-block contacts; effector error over {} grid points of the build volume (RMS, after the best rigid alignment; absolute in the robot frame)",
        result.robot, result.contacts[0], result.contacts[1], result.grid_points
    );
    for r in &result.rows {
        println!(
            "  {:64} {:8.4} mm  (absolute {:.4} mm)",
            r.method,
            r.relative_rms_m * 1e3,
            r.absolute_rms_m * 1e3
        );
    }
    match (&result.klipper_version, result.ours_over_klipper) {
        (Some(v), Some(ratio)) => {
            println!("  ours (whole session) / Klipper (bed heights) = {ratio:.3}; Klipper {v}");
        }
        _ => {
            if let Some(note) = &result.klipper_note {
                println!("  no Klipper rows: {note}");
            }
        }
    }
    let l = &result.lean;
    println!(
        "tower lean σ (prior {:.2}°): shear and twist, which no height on a horizontal plane sees: bed {:.3}°, whole {:.3}°; the other combinations: bed {:.3}°, whole {:.3}°",
        l.prior_deg, l.bed.unseen_deg, l.whole.unseen_deg, l.bed.seen_deg, l.whole.seen_deg
    );
    println!(
        "exported to the firmware's parameters: {:.4} mm RMS ({:.4} mm max) left against our calibration",
        result.export.rms_m * 1e3,
        result.export.max_m * 1e3
    );
    for line in result.export.unheld.lines() {
        println!("  not held: {line}");
    }
    let scale = |v: Option<f64>| v.map_or("not seen".to_owned(), |v| format!("σ {v:.1} ppm"));
    println!(
        "determined better than the priors: bed {} combinations (scale {}), whole session {} (scale {})",
        l.bed.determined,
        scale(l.bed.scale_ppm),
        l.whole.determined,
        scale(l.whole.scale_ppm)
    );
    for f in &result.files {
        eprintln!("wrote {}", f.path);
    }
    for p in [&args.klipper_out, &args.rrf_out].into_iter().flatten() {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
