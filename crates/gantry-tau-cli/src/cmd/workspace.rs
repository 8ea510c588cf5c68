//! `gantry-tau workspace`: sample a box of TCP positions; reachability, conditioning, cart ranges.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use gantry_tau::kinematics::{chain, conditioning, general};
use gantry_tau::math::Vec3;
use gantry_tau::robot::Robot;
use gantry_tau_report::{ColorScatter, write_color_scatter};
use serde::Serialize;

use crate::common::{KinArgs, ModelKind, chain_model, parse_vec3};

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
    /// Output directory for `workspace.csv` and the slice plot.
    #[arg(long, default_value = "gantry-tau-workspace")]
    pub out: PathBuf,
}

/// One grid point.
struct Sample {
    tcp: Vec3,
    q: Option<Vec3>,
    condition: f64,
    angles: [f64; 3],
    reason: String,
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
    cart_range: [[f64; 2]; 3],
    stroke: [[f64; 2]; 3],
    csv: PathBuf,
    plot: Vec<PathBuf>,
}

fn evaluate(robot: &Robot, kind: ModelKind, tcp: &Vec3) -> Sample {
    let mut s = Sample {
        tcp: *tcp,
        q: None,
        condition: f64::INFINITY,
        angles: [f64::NAN; 3],
        reason: String::new(),
    };
    let result = match chain_model(robot, kind) {
        Some(m) => chain::inverse(&m, tcp).and_then(|q| {
            gantry_tau::kinematics::chain_diff::link_matrices(&m, tcp, &q)?;
            Ok((q, conditioning::chain_conditioning(&m, tcp, &q)))
        }),
        None => {
            general::inverse(robot, tcp, None, &general::NewtonOptions::default()).and_then(|g| {
                gantry_tau::kinematics::general_diff::closure_system(robot, &g.q, &g.pose)?;
                Ok((
                    g.q,
                    conditioning::general_conditioning(robot, &g.q, &g.pose).0,
                ))
            })
        }
    };
    match result {
        Ok((q, c)) => {
            s.q = Some(q);
            s.condition = c.link_matrix_condition;
            s.angles = c.link_track_angle_deg;
        }
        Err(e) => s.reason = e.to_string(),
    }
    s
}

/// Runs `gantry-tau workspace`.
pub fn run(args: &Args) -> Result<()> {
    let robot = args.kin.robot.load()?;
    let lo = parse_vec3(&args.min).context("--min")?;
    let hi = parse_vec3(&args.max).context("--max")?;
    if (0..3).any(|i| lo[i] > hi[i]) {
        bail!("--min must be below --max on every axis");
    }
    if args.n < 2 || args.n > 201 {
        bail!("--n must be between 2 and 201 (got {})", args.n);
    }
    let n = args.n;
    let coord = |i: usize, k: usize| lo[i] + (hi[i] - lo[i]) * k as f64 / (n - 1) as f64;
    let mut samples = Vec::with_capacity(n * n * n);
    for iz in 0..n {
        for iy in 0..n {
            for ix in 0..n {
                let tcp = Vec3::new(coord(0, ix), coord(1, iy), coord(2, iz));
                samples.push(evaluate(&robot, args.kin.model, &tcp));
            }
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv_path = args.out.join("workspace.csv");
    write_csv(&csv_path, &samples)?;

    let slice_z = args.slice_z.unwrap_or_else(|| coord(2, n / 2));
    let iz = (0..n)
        .min_by(|&a, &b| {
            (coord(2, a) - slice_z)
                .abs()
                .total_cmp(&(coord(2, b) - slice_z).abs())
        })
        .unwrap_or(0);
    let z = coord(2, iz);
    let scatter = ColorScatter {
        title: format!(
            "{} ({:?} model): link-matrix condition number at z = {z:.3} m",
            robot.params().name,
            args.kin.model
        ),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        value_label: "condition number (grey: unreachable)".into(),
        points: samples[iz * n * n..(iz + 1) * n * n]
            .iter()
            .map(|s| (s.tcp.x, s.tcp.y, s.q.map(|_| s.condition)))
            .collect(),
    };
    let plot = write_color_scatter(&scatter, &args.out.join("workspace_slice"))?;

    let reach: Vec<&Sample> = samples.iter().filter(|s| s.q.is_some()).collect();
    let mut conds: Vec<f64> = reach.iter().map(|s| s.condition).collect();
    conds.sort_by(f64::total_cmp);
    let pick = |f: f64| {
        conds
            .get(((conds.len() as f64 - 1.0) * f) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let mut cart_range = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for s in &reach {
        if let Some(q) = s.q {
            for i in 0..3 {
                cart_range[i][0] = cart_range[i][0].min(q[i]);
                cart_range[i][1] = cart_range[i][1].max(q[i]);
            }
        }
    }
    let summary = Summary {
        model: args.kin.model,
        robot: robot.params().name.clone(),
        points: samples.len(),
        reachable: reach.len(),
        reachable_fraction: reach.len() as f64 / samples.len() as f64,
        condition_min: pick(0.0),
        condition_median: pick(0.5),
        condition_max: pick(1.0),
        cart_range,
        stroke: std::array::from_fn(|i| robot.tracks()[i].stroke),
        csv: csv_path,
        plot: plot.to_vec(),
    };
    if args.kin.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    println!(
        "{} ({:?} model): {} of {} grid points reachable ({:.1} %)",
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

fn write_csv(path: &std::path::Path, samples: &[Sample]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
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
    for s in samples {
        let mut rec: Vec<String> = vec![
            s.tcp.x.to_string(),
            s.tcp.y.to_string(),
            s.tcp.z.to_string(),
            u8::from(s.q.is_some()).to_string(),
        ];
        match s.q {
            Some(q) => {
                rec.extend(q.iter().map(f64::to_string));
                rec.push(s.condition.to_string());
                rec.extend(s.angles.iter().map(f64::to_string));
            }
            None => rec.extend(std::iter::repeat_n(String::new(), 7)),
        }
        rec.push(s.reason.clone());
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}
