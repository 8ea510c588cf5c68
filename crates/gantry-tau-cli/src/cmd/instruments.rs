//! `gantry-tau calibrate-instruments`: the general model from a ballbar, a touch probe and/or
//! tracker poses ([`gantry_tau::api::instruments`]).

use std::path::{Path, PathBuf};

use anyhow::Result;
use gantry_tau::api::instruments::{
    Instruments, InstrumentsOptions, InstrumentsRequest, calibrate_instruments, instrument_data,
};
use gantry_tau::calibration::{LengthUnit, OrientationMount};

use crate::cmd::calibrate::Units;
use crate::common::{MAX_CSV_BYTES, MAX_LINE_BYTES, RobotArg, read_text};
use crate::measurements::read_data;
use crate::output::write_texts;

/// Options of `gantry-tau calibrate-instruments`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Ballbar session (CSV: placement, q1, q2, q3, deviation or distance; by header name).
    #[arg(long)]
    pub ballbar: Option<PathBuf>,
    /// The ballbar's stated length (in --units).
    #[arg(long)]
    pub ballbar_length: Option<f64>,
    /// The ballbar's length is known (set in a calibrator); without it the length is fitted and
    /// the bar does not determine the scale.
    #[arg(long)]
    pub ballbar_length_known: bool,
    /// σ of a ballbar reading, m.
    #[arg(long, default_value_t = 1e-6)]
    pub ballbar_sigma: f64,
    /// Touch-probe log (CSV: plate, placement, q1, q2, q3, optional offset along the plate's
    /// normal).
    #[arg(long)]
    pub probe: Option<PathBuf>,
    /// σ of a probe contact along the plate's normal, m.
    #[arg(long, default_value_t = 1e-6)]
    pub probe_sigma: f64,
    /// Tracker poses (the measurement file of `calibrate`: q1,q2,q3,x,y,z[,sigma][,rx,ry,rz], m),
    /// fitted together with the instruments.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Unit of the lengths in the ballbar and probe files (and of --ballbar-length).
    #[arg(long, value_enum, default_value = "m")]
    pub units: Units,
    /// The nominal robot: start, prior centre and template of the robot file.
    #[command(flatten)]
    pub robot: RobotArg,
    /// σ of a tracker TCP coordinate, m.
    #[arg(long, default_value_t = 25e-6)]
    pub tcp_sigma: f64,
    /// How the tracker's measured orientations (a 6-DOF probe's) sit on the plate.
    #[arg(long, value_enum, default_value = "known")]
    pub orientation_mount: super::calibrate::OrientationMount,
    /// Hold a gauge the data do not determine (the scale) at the nominal and say so, instead
    /// of refusing (exit 1).
    #[arg(long)]
    pub force: bool,
    /// Prior σ's of the parameter groups (TOML, as `calibrate --priors`; a printer's in
    /// docs/examples/delta_priors.toml).
    #[arg(long)]
    pub priors: Option<PathBuf>,
    /// A gauge (the scale) counts as determined when the data's σ of it moves a point 1 m away
    /// by at most this, m (10 ppm by default; 1e-4, 100 ppm, suits a printer's build volume).
    #[arg(long, default_value_t = InstrumentsOptions::default().gauge_limit)]
    pub gauge_limit: f64,
    /// Output robot file (robot frame).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the result as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gantry-tau calibrate-instruments`.
pub fn run(args: &Args) -> Result<()> {
    let options = InstrumentsOptions {
        units: match args.units {
            Units::M => LengthUnit::M,
            Units::Mm => LengthUnit::Mm,
        },
        ballbar_length: args.ballbar_length,
        ballbar_length_known: args.ballbar_length_known,
        ballbar_sigma: args.ballbar_sigma,
        probe_sigma: args.probe_sigma,
        tcp_sigma: args.tcp_sigma,
        orientation_mount: match args.orientation_mount {
            super::calibrate::OrientationMount::Known => OrientationMount::Known,
            super::calibrate::OrientationMount::Estimated => OrientationMount::Estimated,
        },
        force: args.force,
        gauge_limit: args.gauge_limit,
        priors: args
            .priors
            .as_deref()
            .map(super::calibrate::priors_file)
            .transpose()?,
        ..InstrumentsOptions::default()
    };
    let nominal = args.robot.load()?;
    let read = |p: &Path| read_text(p, MAX_CSV_BYTES, MAX_LINE_BYTES);
    let ballbar = args.ballbar.as_deref().map(read).transpose()?;
    let probe = args.probe.as_deref().map(read).transpose()?;
    let tracker = args.data.as_deref().map(read_data).transpose()?;
    let data = instrument_data(&options, ballbar.as_deref(), probe.as_deref(), tracker)?;
    let result = calibrate_instruments(&InstrumentsRequest {
        options,
        nominal,
        data,
        out: args.out.as_ref().map(|p| p.display().to_string()),
    })?;
    let files: Vec<(&Path, &str)> = result
        .files
        .iter()
        .map(|f| (Path::new(&f.path), f.contents.as_str()))
        .collect();
    write_texts(&files)?;
    if args.json {
        return crate::json::print(&result);
    }
    print_text(&result);
    Ok(())
}

fn print_text(r: &Instruments) {
    let c = &r.calibration;
    let rep = &c.report;
    println!(
        "general model of {} from {} tracker poses, {} ballbar samples, {} probe contacts: {} \
         ({} iterations)",
        r.nominal,
        r.tracker_poses,
        r.ballbar_samples,
        r.probe_contacts,
        rep.termination,
        rep.iterations
    );
    for (name, res) in [
        ("tracker", rep.tracker),
        ("ballbar", rep.ballbar),
        ("probe", rep.probe),
    ] {
        if let Some(res) = res {
            println!(
                "  {name:<8} {:>5} equations  rms {:.4} µm  (σ̂/σ {:.3})",
                res.equations,
                res.rms_m * 1e6,
                res.rms_whitened
            );
        }
    }
    for w in &rep.identifiability.words {
        println!("  {w}");
    }
    for g in &rep.identifiability.gauges {
        // A σ beyond 1 m (or rad, or a relative 1) at a lever of 1 m is not seen at all.
        let sigma = if g.data_sigma > 1.0 {
            "unseen".to_owned()
        } else {
            format!("σ {:.3e}", g.data_sigma)
        };
        println!(
            "  gauge {:<18} {:<14} {}",
            g.name,
            sigma,
            if g.determined {
                "determined"
            } else {
                "not determined"
            }
        );
    }
    if !rep.held.is_empty() {
        println!("  held at the nominal: {}", rep.held.join(", "));
    }
    if let Some(l) = c.nuisance.ballbar_length_m {
        println!("  ballbar length {:.6} mm", l * 1e3);
    }
    for (p, pivot) in c.nuisance.pivots.iter().enumerate() {
        println!(
            "  pivot {}: ({:.4}, {:.4}, {:.4}) m",
            p + 1,
            pivot.x,
            pivot.y,
            pivot.z
        );
    }
    for (j, plate) in c.nuisance.plates.iter().enumerate() {
        println!(
            "  plate {}: normal ({:.5}, {:.5}, {:.5}), δ {:?} mm",
            j + 1,
            plate.normal.x,
            plate.normal.y,
            plate.normal.z,
            plate
                .delta_m
                .iter()
                .map(|d| (d * 1e6).round() / 1e3)
                .collect::<Vec<_>>()
        );
    }
    if let Some(out) = &r.out {
        println!("wrote {out} (robot frame)");
    }
}
