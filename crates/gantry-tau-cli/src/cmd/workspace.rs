//! `gantry-tau workspace`: sample a box of TCP positions; reachability, conditioning, cart ranges.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::Model;
use gantry_tau::reachability::{self, Grid, Reachability};
use gantry_tau_report::write_workspace_views;
use serde::Serialize;

use crate::common::{KinArgs, ModelKind, NoAnswer, num, parse_vec3};

/// Options of `gantry-tau workspace`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot, model, output format.
    #[command(flatten)]
    pub kin: KinArgs,
    /// Lower corner `X,Y,Z` of the box (m).
    #[arg(long, allow_hyphen_values = true, default_value = "-0.5,1.2,-1.8")]
    pub min: String,
    /// Upper corner `X,Y,Z` of the box (m).
    #[arg(long, allow_hyphen_values = true, default_value = "2.5,3.4,0.2")]
    pub max: String,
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

/// The summary printed at the end.
#[derive(Debug, Serialize)]
struct Summary {
    model: ModelKind,
    robot: String,
    points: usize,
    reachable: usize,
    reachable_fraction: f64,
    condition_min: f64,
    condition_median: f64,
    condition_max: f64,
    #[serde(rename = "cart_range_m")]
    cart_range: [[f64; 2]; 3],
    #[serde(rename = "stroke_m")]
    stroke: [[f64; 2]; 3],
    csv: PathBuf,
    plot: Vec<PathBuf>,
}

/// Runs `gantry-tau workspace`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.kin.robot.load()?;
    let lo = parse_vec3(&args.min).context("--min")?;
    let hi = parse_vec3(&args.max).context("--max")?;
    if !(hi - lo).iter().all(|d| d.is_finite()) {
        bail!(
            "the box --min {} --max {} is too large (its size is not finite)",
            args.min,
            args.max
        );
    }
    let grid = Grid::new(lo, hi, args.n)?;
    if let Some(z) = args.slice_z
        && !(z.is_finite() && z >= lo.z && z <= hi.z)
    {
        bail!(
            "--slice-z must be a finite z within the box [{}, {}] (got {})",
            num(lo.z),
            num(hi.z),
            num(z)
        );
    }
    let sweep = reachability::sweep(&Model::new(&robot, args.kin.model)?, &grid);
    let reachable = sweep.reachable().count();
    let (Some(cart_range), Some(c_min), Some(c_median), Some(c_max)) = (
        sweep.cart_range(),
        sweep.condition_quantile(0.0),
        sweep.condition_quantile(0.5),
        sweep.condition_quantile(1.0),
    ) else {
        return Err(NoAnswer(format!(
            "no point of the {} grid points in the box is reachable",
            sweep.points.len()
        ))
        .into());
    };
    if ![c_min, c_median, c_max].iter().all(|c| c.is_finite())
        || !cart_range.iter().flatten().all(|q| q.is_finite())
    {
        bail!("the sweep gave non-finite values (box too large for the robot?)");
    }
    let csv_path = args.out.join("workspace.csv");
    write_csv(&csv_path, &sweep)?;

    let n = grid.points_per_axis();
    let iz = grid.nearest_layer(args.slice_z.unwrap_or_else(|| grid.coordinate(2, n / 2)));
    let plot = write_workspace_views(
        &sweep,
        [n / 2, n / 2, iz],
        (&robot.params().name, args.kin.model.name()),
        &args.out,
        &args.plot.options()?,
    )?;
    let summary = Summary {
        model: args.kin.model,
        robot: robot.params().name.clone(),
        points: sweep.points.len(),
        reachable,
        reachable_fraction: reachable as f64 / sweep.points.len() as f64,
        condition_min: c_min,
        condition_median: c_median,
        condition_max: c_max,
        cart_range,
        stroke: robot.strokes(),
        csv: csv_path,
        plot,
    };
    if args.kin.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    let z_used = grid.coordinate(2, iz);
    match args.slice_z {
        Some(z) if (z - z_used).abs() > 1e-12 => println!(
            "x-y view at z = {z_used:.4} m: the grid layer nearest to --slice-z {z} (layers are {:.4} m apart)",
            grid.coordinate(2, 1) - grid.coordinate(2, 0)
        ),
        _ => println!("x-y view at z = {z_used:.4} m"),
    }
    println!(
        "{} ({} model): {} of {} grid points reachable ({:.1} %)",
        summary.robot,
        summary.model,
        summary.reachable,
        summary.points,
        100.0 * summary.reachable_fraction
    );
    println!(
        "link-matrix condition number: min {:.2}, median {:.2}, max {:.2}",
        summary.condition_min, summary.condition_median, summary.condition_max
    );
    for i in 0..3 {
        println!(
            "cart {}: q in [{:.3}, {:.3}] m, stroke [{:.3}, {:.3}] m",
            i + 1,
            cart_range[i][0],
            cart_range[i][1],
            summary.stroke[i][0],
            summary.stroke[i][1]
        );
    }
    println!("wrote {}", summary.csv.display());
    for p in &summary.plot {
        println!("wrote {}", p.display());
    }
    Ok(())
}

/// Writes the sweep as CSV, atomically (creating the directory).
fn write_csv(path: &std::path::Path, sweep: &Reachability) -> Result<()> {
    gantry_tau_report::write_atomic(path, |f| write_records(f, sweep))
        .with_context(|| format!("writing {}", path.display()))
}

fn write_records(f: &mut gantry_tau_report::AtomicFile, sweep: &Reachability) -> Result<()> {
    let mut w = csv::Writer::from_writer(f);
    w.write_record([
        "x",
        "y",
        "z",
        "reachable",
        "q1",
        "q2",
        "q3",
        "condition",
        "angle1_deg",
        "angle2_deg",
        "angle3_deg",
        "reason",
    ])?;
    for p in &sweep.points {
        let mut rec: Vec<String> = vec![
            p.tcp.x.to_string(),
            p.tcp.y.to_string(),
            p.tcp.z.to_string(),
            u8::from(p.result.is_ok()).to_string(),
        ];
        match &p.result {
            Ok(r) => {
                rec.extend(r.q.iter().map(f64::to_string));
                rec.push(r.condition.to_string());
                rec.extend(r.link_track_angle_deg.iter().map(f64::to_string));
                rec.push(String::new());
            }
            Err(e) => {
                rec.extend(std::iter::repeat_n(String::new(), 7));
                rec.push(e.to_string());
            }
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}
